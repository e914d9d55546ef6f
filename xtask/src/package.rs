//! Building the release libraries and writing the .fmu archives, with the checks that need
//! Rust alone (the model description's parse, the exported symbols, the layout).

use crate::platform::{BuildTarget, Platform};
use crate::{Result, cargo_json, check, root};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What the release build produced.
pub struct Build {
    /// The cdylib (`libieha.so`, `ieha.dll`, `libieha.dylib`).
    pub library: PathBuf,
    /// The platform it was built for.
    pub platform: &'static Platform,
    /// build.rs' output directory: the resolved modelDescription.xml, index.html and
    /// variables.md.
    pub out_dir: PathBuf,
}

/// `cargo build --release -p ieha --lib` for `target`: the FMU's library and its build.rs
/// output.
pub fn build_release(target: &BuildTarget) -> Result<Build> {
    let (library, out_dir) = build_cdylib("ieha", "ieha", target)?;
    let out_dir = out_dir.ok_or("cargo did not report the output directory of ieha's build.rs")?;
    Ok(Build { library, platform: target.platform, out_dir })
}

/// `cargo build --release -p <package> --lib` for `target`, reading cargo's JSON messages:
/// the cdylib of the library target `lib_name` (by the file name the platform gives it), and
/// the output directory of that package's build script if it has one (the build scripts of
/// its dependencies report theirs too: matched by the package id of the library's artifact).
pub fn build_cdylib(package: &str, lib_name: &str, target: &BuildTarget) -> Result<(PathBuf, Option<PathBuf>)> {
    let mut args = vec!["build", "--release", "--package", package, "--lib"];
    args.extend(target.cargo_args());
    let messages = cargo_json(&args)?;
    let file_name = target.platform.cdylib_file(lib_name);
    let is_cdylib = |f: &&str| Path::new(f).file_name().is_some_and(|n| n.to_str() == Some(file_name.as_str()));
    let (library, id) = messages
        .iter()
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == lib_name)
        .filter_map(|m| {
            let cdylib = m["filenames"].as_array()?.iter().filter_map(|f| f.as_str()).find(is_cdylib)?;
            Some((PathBuf::from(cdylib), m["package_id"].clone()))
        })
        .next_back()
        .ok_or_else(|| format!("cargo did not report the cdylib {file_name} of {package}"))?;
    let out_dir = messages
        .iter()
        .filter(|m| m["reason"] == "build-script-executed" && m["package_id"] == id)
        .find_map(|m| m["out_dir"].as_str().map(PathBuf::from));
    Ok((library, out_dir))
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// `xml` with the generation time, which the sources leave out (it would change the GUID).
fn stamped(xml: String) -> Result<String> {
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now());
    let tag = "<fmiModelDescription";
    if !xml.contains(tag) || xml.contains("generationDateAndTime") {
        return Err("unexpected model description: no fmiModelDescription element, or a generation date already".into());
    }
    Ok(xml.replacen(tag, &format!("{tag}\n  generationDateAndTime=\"{now}\""), 1))
}

/// The IEHA FMU: build.rs' model description and documentation page, the library, the
/// licenses; checked, then written to `path`.
pub fn write_fmu(build: &Build, path: &Path) -> Result<()> {
    let xml = String::from_utf8(read(&build.out_dir.join("modelDescription.xml"))?)
        .map_err(|_| "modelDescription.xml is not UTF-8")?;
    let index = read(&build.out_dir.join("index.html"))?;
    write_checked(xml, &build.library, build.platform, index, path)
}

/// The IEHA's FMI 3.0 FMU: build.rs' FMI 3.0 model description, the same library and
/// documentation page under FMI 3.0's platform tuple; checked, then written to `path`.
pub fn write_fmu3(build: &Build, path: &Path) -> Result<()> {
    let xml = String::from_utf8(read(&build.out_dir.join("modelDescription3.xml"))?)
        .map_err(|_| "modelDescription3.xml is not UTF-8")?;
    let xml = stamped(xml)?;
    let identifier = check::model_description3(&xml)?.identifier;
    let binary = read(&build.library)?;
    if build.platform.elf {
        check::exports3(&binary)?;
    }
    let mut entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (build.platform.binary3(&identifier), binary),
        ("documentation/index.html".to_string(), read(&build.out_dir.join("index.html"))?),
    ];
    entries.extend(licenses(&identifier)?);
    let archive = zip_entries(&entries)?;
    check::archive_of(&archive, &identifier, false, true)?;
    write_atomically(path, &archive)
}

/// A small FMU of this workspace on the generic FMI layer (fmus/null, fmus/monopod): its
/// model description (without a generation date), its cdylib and a one-page documentation,
/// through the same checks, written to `path` when they pass.
pub fn write_small_fmu(
    xml: String,
    library: &Path,
    platform: &Platform,
    documentation: &str,
    path: &Path,
) -> Result<()> {
    write_checked(xml, library, platform, documentation.as_bytes().to_vec(), path)
}

/// Stamps the model description, checks it and the library's symbols, zips them with the
/// documentation page and the licenses, checks the layout, and only then writes the archive.
fn write_checked(xml: String, library: &Path, platform: &Platform, index: Vec<u8>, path: &Path) -> Result<()> {
    let xml = stamped(xml)?;
    let described = check::model_description(&xml)?;
    let binary = read(library)?;
    check::binary(platform, &binary, described.model_exchange)?;
    let identifier = described.identifier;
    let mut entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (platform.binary(&identifier), binary),
        ("documentation/index.html".to_string(), index),
    ];
    entries.extend(licenses(&identifier)?);
    let archive = zip_entries(&entries)?;
    check::archive(&archive, &identifier, false)?;
    write_atomically(path, &archive)
}

/// Adds the demo's plot to the documentation of an FMU written by [`write_fmu`]; the rest,
/// the validated model description among it, stays as it is.
pub fn add_plot(fmu: &Path, plot: &Path) -> Result<()> {
    let identifier = check::model_description(&check::read_entry(fmu, "modelDescription.xml")?)?.identifier;
    let mut writer =
        zip::ZipWriter::new_append(std::io::Cursor::new(read(fmu)?)).map_err(|e| format!("{}: {e}", fmu.display()))?;
    writer.start_file("documentation/step_response.png", options()).map_err(|e| format!("zip: {e}"))?;
    writer.write_all(&read(plot)?).map_err(|e| format!("zip: {e}"))?;
    let archive = writer.finish().map_err(|e| format!("zip: {e}"))?.into_inner();
    check::archive(&archive, &identifier, true)?;
    write_atomically(fmu, &archive)
}

/// documentation/licenses: an entry point naming the licenses, then the workspace's two texts
/// (Cargo.toml's `MIT OR Apache-2.0`).
fn licenses(identifier: &str) -> Result<Vec<(String, Vec<u8>)>> {
    let entry = format!(
        "The FMU {identifier} is part of ieha-fmu. Copyright (c) the ieha-fmu developers.\n\n\
         It is licensed under either of\n\n\
         \x20 * the Apache License, Version 2.0 (LICENSE-APACHE in this directory), or\n\
         \x20 * the MIT license (LICENSE-MIT in this directory),\n\n\
         at your option (SPDX: MIT OR Apache-2.0).\n\n\
         Its binary also holds compiled code of the Rust standard library and of the crates it\n\
         depends on (Cargo.lock of ieha-fmu), each under its own license: MIT, Apache-2.0 or Zlib\n\
         terms, as their manifests declare.\n"
    );
    let [entry_name, mit, apache] = check::LICENSE_FILES;
    Ok(vec![
        (entry_name.to_string(), entry.into_bytes()),
        (mit.to_string(), read(&root().join("LICENSE-MIT"))?),
        (apache.to_string(), read(&root().join("LICENSE-APACHE"))?),
    ])
}

pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let partial = path.with_extension("fmu.partial");
    std::fs::write(&partial, bytes).map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    std::fs::rename(&partial, path).map_err(|e| format!("cannot move {} into place: {e}", path.display()))
}

/// The current UTC time as a zip timestamp (zip's default is 1980-01-01).
fn zip_time() -> zip::DateTime {
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
    let field = |range: std::ops::Range<usize>| now.get(range).and_then(|s| s.parse::<u16>().ok()).unwrap_or(0);
    zip::DateTime::from_date_and_time(
        field(0..4),
        field(5..7) as u8,
        field(8..10) as u8,
        field(11..13) as u8,
        field(14..16) as u8,
        field(17..19) as u8,
    )
    .unwrap_or_default()
}

fn options() -> zip::write::SimpleFileOptions {
    zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip_time())
        .unix_permissions(0o644)
}

pub(crate) fn zip_entries(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>> {
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, data) in entries {
        writer.start_file(name.as_str(), options()).map_err(|e| format!("zip: {e}"))?;
        writer.write_all(data).map_err(|e| format!("zip: {e}"))?;
    }
    Ok(writer.finish().map_err(|e| format!("zip: {e}"))?.into_inner())
}

/// Whether `fmu` was written after every file it is made of.
pub fn up_to_date(fmu: &Path, build: &Build) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let Some(written) = modified(fmu) else { return false };
    let sources = [
        build.library.clone(),
        build.out_dir.join("modelDescription.xml"),
        build.out_dir.join("index.html"),
        root().join("LICENSE-MIT"),
        root().join("LICENSE-APACHE"),
    ];
    sources.iter().all(|s| modified(s).is_some_and(|m| m <= written))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{GUID, model_description, names};
    use crate::platform::for_folder;

    #[test]
    fn the_packaged_binary_is_the_model_identifier_with_the_platform_extension() {
        let dir = std::env::temp_dir().join(format!("ieha-xtask-package-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let library = dir.join("t.dll");
        std::fs::write(&library, b"MZ stands for a library built elsewhere").unwrap();
        let xml = model_description(GUID, "", "x");
        for (folder, binary) in [("win64", "binaries/win64/t.dll"), ("darwin64", "binaries/darwin64/t.dylib")] {
            let path = dir.join(format!("{folder}.fmu"));
            write_small_fmu(xml.clone(), &library, for_folder(folder).unwrap(), "<p>t</p>", &path).unwrap();
            let names = names(&std::fs::read(&path).unwrap());
            let binaries: Vec<_> = names.iter().filter(|n| n.starts_with("binaries/")).collect();
            assert_eq!(binaries, [binary]);
        }
        // linux64's binary has its exported symbols checked: these bytes are no ELF library.
        let linux = write_small_fmu(xml, &library, for_folder("linux64").unwrap(), "<p>t</p>", &dir.join("l.fmu"));
        assert!(linux.unwrap_err().contains("not a readable object file"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

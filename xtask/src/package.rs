//! Building the release library and writing the .fmu archive.

use crate::python::Venv;
use crate::{Result, check, root};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// What the release build produced.
pub struct Build {
    /// The cdylib (`libieha.so`).
    pub library: PathBuf,
    /// build.rs' output directory: the resolved modelDescription.xml and index.html.
    pub out_dir: PathBuf,
}

/// `cargo build --release -p ieha --lib`: the FMU's library and its build.rs output.
pub fn build_release() -> Result<Build> {
    let (library, out_dir) = build_cdylib("ieha", "ieha")?;
    let out_dir = out_dir.ok_or("cargo did not report the output directory of ieha's build.rs")?;
    Ok(Build { library, out_dir })
}

/// `cargo build --release -p <package> --lib` alone (so a crate that reuses the FMI layer
/// gets `ieha` without its "export" feature), reading cargo's JSON messages: the cdylib of
/// the library target `lib_name`, and the output directory of that package's build script
/// if it has one (the build scripts of its dependencies report theirs too: matched by the
/// package id of the library's artifact).
pub fn build_cdylib(package: &str, lib_name: &str) -> Result<(PathBuf, Option<PathBuf>)> {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "--release", "--package", package, "--lib", "--message-format=json-render-diagnostics"])
        .current_dir(root())
        .stdout(Stdio::piped());
    eprintln!("xtask: running {cmd:?}");
    let output = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !output.status.success() {
        return Err(format!("cargo build of {package} failed"));
    }
    let messages: Vec<serde_json::Value> =
        String::from_utf8_lossy(&output.stdout).lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    let (library, id) = messages
        .iter()
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == lib_name)
        .filter_map(|m| {
            let so = m["filenames"].as_array()?.iter().filter_map(|f| f.as_str()).find(|f| f.ends_with(".so"))?;
            Some((PathBuf::from(so), m["package_id"].clone()))
        })
        .next_back()
        .ok_or_else(|| format!("cargo did not report the cdylib of {package}"))?;
    let out_dir = messages
        .iter()
        .filter(|m| m["reason"] == "build-script-executed" && m["package_id"] == id)
        .find_map(|m| m["out_dir"].as_str().map(PathBuf::from));
    Ok((library, out_dir))
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// The packaged model description: build.rs' resolved file plus the generation time.
fn model_description(build: &Build) -> Result<String> {
    let xml = String::from_utf8(read(&build.out_dir.join("modelDescription.xml"))?)
        .map_err(|_| "modelDescription.xml is not UTF-8")?;
    stamped(xml)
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

/// Assembles, checks, and only then writes the FMU to `path`.
pub fn write_fmu(build: &Build, plot: Option<&Path>, path: &Path, venv: &Venv) -> Result<()> {
    let xml = model_description(build)?;
    let described = check::model_description(&xml, venv)?;
    let identifier = described.identifier;
    let binary = read(&build.library)?;
    check::exports(&binary, described.model_exchange)?;
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes()),
        (format!("binaries/linux64/{identifier}.so"), binary),
        ("documentation/index.html".into(), read(&build.out_dir.join("index.html"))?),
    ];
    if let Some(plot) = plot {
        entries.push(("documentation/step_response.png".into(), read(plot)?));
    }
    let archive = zip_entries(&entries)?;
    check::archive(&archive, &identifier, plot.is_some())?;
    write_atomically(path, &archive)
}

/// A small FMU of this workspace on the generic FMI layer (fmus/null, fmus/monopod): its
/// model description (without a generation date), its cdylib and a one-page documentation,
/// through the checks every FMU here passes (fmpy's XSD, fmi-schema, the exported symbols,
/// the archive layout), written to `path` only when they pass.
pub fn write_small_fmu(xml: String, library: &Path, documentation: &str, path: &Path, venv: &Venv) -> Result<()> {
    let xml = stamped(xml)?;
    let described = check::model_description(&xml, venv)?;
    let binary = read(library)?;
    check::exports(&binary, described.model_exchange)?;
    let identifier = described.identifier;
    let entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (format!("binaries/linux64/{identifier}.so"), binary),
        ("documentation/index.html".to_string(), documentation.as_bytes().to_vec()),
    ];
    let archive = zip_entries(&entries)?;
    check::archive(&archive, &identifier, false)?;
    write_atomically(path, &archive)
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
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

pub(crate) fn zip_entries(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>> {
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip_time())
        .unix_permissions(0o644);
    for (name, data) in entries {
        writer.start_file(name.as_str(), options).map_err(|e| format!("zip: {e}"))?;
        writer.write_all(data).map_err(|e| format!("zip: {e}"))?;
    }
    Ok(writer.finish().map_err(|e| format!("zip: {e}"))?.into_inner())
}

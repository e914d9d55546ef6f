//! Checks of the FMUs: before one is written, the model description through an independent
//! parser, the exported symbols of the binary and the archive layout (Rust alone); once
//! Python is there, the model description against the FMI 2.0 XSD.

use crate::Result;
use crate::platform::{self, Platform};
use crate::python::{self, Venv};
use fmi_export::fmi2::functions::{CO_SIMULATION_FUNCTIONS, MODEL_EXCHANGE_FUNCTIONS};
use fmi_export::fmi3::functions::FUNCTIONS as FMI3_FUNCTIONS;
use std::collections::BTreeSet;
use std::io::Read;
use std::path::Path;
use std::process::Command;
use std::str::FromStr;

/// What the checks learn from the model description.
pub struct Described {
    pub identifier: String,
    pub guid: String,
    pub model_exchange: bool,
}

/// Parses the XML with rust-fmi's schema crate and checks what build.rs and the packaging
/// fill in.
pub fn model_description(xml: &str) -> Result<Described> {
    let md = fmi_schema::fmi2::Fmi2ModelDescription::from_str(xml)
        .map_err(|e| format!("modelDescription.xml does not parse as FMI 2.0 (fmi-schema): {e}"))?;
    if md.fmi_version != "2.0" {
        return Err(format!("fmiVersion is {}, expected 2.0", md.fmi_version));
    }
    // build.rs writes its GUIDs as `{8-4-4-4-12}`, over the source's `@GUID@`.
    let braced = md.guid.starts_with('{') && md.guid.ends_with('}');
    if !braced || md.guid.contains('@') {
        return Err(format!("GUID '{}' was not filled in by build.rs", md.guid));
    }
    if md.generation_date_and_time.is_none() {
        return Err("generationDateAndTime is missing".into());
    }
    let cs = md.co_simulation.as_ref().ok_or("no CoSimulation element")?;
    let identifier = cs.model_identifier.clone();
    if let Some(me) = &md.model_exchange
        && me.model_identifier != identifier
    {
        return Err("ModelExchange and CoSimulation must share the modelIdentifier: one binary serves both".into());
    }
    Ok(Described { identifier, guid: md.guid.clone(), model_exchange: md.model_exchange.is_some() })
}

/// The FMI 3.0 model description's checks: the token and date filled in, Co-Simulation, and
/// Model Exchange, if declared, on the same binary.
/// Read with quick-xml: rust-fmi's fmi-schema 0.8 refuses the standard's `nominal` on Float64
/// (fmpy's XSD and fmpy's validation check the whole document).
pub fn model_description3(xml: &str) -> Result<Described> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let (mut root, mut identifier, mut model_exchange) = (None, None, None);
    loop {
        match reader.read_event().map_err(|e| format!("the FMI 3.0 modelDescription.xml does not parse: {e}"))? {
            Event::Start(e) | Event::Empty(e) => {
                let attribute = |key: &str| {
                    e.try_get_attribute(key).ok().flatten().and_then(|a| {
                        a.normalized_value(quick_xml::XmlVersion::Implicit1_0).ok().map(|v| v.into_owned())
                    })
                };
                match e.name().as_ref() {
                    "fmiModelDescription" => {
                        root = Some([
                            attribute("fmiVersion"),
                            attribute("instantiationToken"),
                            attribute("generationDateAndTime"),
                        ])
                    }
                    "CoSimulation" => identifier = attribute("modelIdentifier"),
                    "ModelExchange" => model_exchange = Some(attribute("modelIdentifier")),
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let [version, token, date] = root.ok_or("no fmiModelDescription element")?;
    if version.as_deref() != Some("3.0") {
        return Err(format!("fmiVersion is {version:?}, expected 3.0"));
    }
    let token = token.ok_or("no instantiationToken")?;
    if !(token.starts_with('{') && token.ends_with('}')) || token.contains('@') {
        return Err(format!("instantiationToken '{token}' was not filled in by build.rs"));
    }
    if date.is_none() {
        return Err("generationDateAndTime is missing".into());
    }
    let identifier = identifier.ok_or("no CoSimulation element with a modelIdentifier")?;
    if model_exchange.as_ref().is_some_and(|me| me.as_ref() != Some(&identifier)) {
        return Err("ModelExchange and CoSimulation must share the modelIdentifier: one binary serves both".into());
    }
    Ok(Described { identifier, guid: token, model_exchange: model_exchange.is_some() })
}

/// Validates the model descriptions of packaged FMUs against fmpy's copy of the FMI 2.0 XSD
/// (with lxml), in one Python run.
pub fn schema(fmus: &[&Path], venv: &Venv) -> Result<()> {
    schema_of(fmus, venv, "2.0")
}

/// [`schema`] against the XSD of FMI `version` ("2.0" or "3.0").
pub fn schema_of(fmus: &[&Path], venv: &Venv, version: &str) -> Result<()> {
    let schema = venv.schema(version)?;
    let dir = std::env::temp_dir().join(format!("ieha-xtask-xsd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut files = Vec::new();
    for (i, fmu) in fmus.iter().enumerate() {
        let file = dir.join(format!("{i}.xml"));
        std::fs::write(&file, read_entry(fmu, "modelDescription.xml")?).map_err(|e| format!("{e}"))?;
        files.push(file);
    }
    // Arguments: the schema, then pairs of an FMU's name and its extracted model description.
    let script = "import sys, lxml.etree as et\n\
                  schema = et.XMLSchema(et.parse(sys.argv[1]))\n\
                  ok = True\n\
                  for name, path in zip(sys.argv[2::2], sys.argv[3::2]):\n\
                  \x20   if not schema.validate(et.parse(path)):\n\
                  \x20       ok = False\n\
                  \x20       [print(f'{name}: line {e.line}: {e.message}') for e in schema.error_log]\n\
                  sys.exit(0 if ok else 1)\n";
    let mut cmd = Command::new(venv.python());
    cmd.arg("-c").arg(script).arg(&schema);
    for (fmu, file) in fmus.iter().zip(&files) {
        cmd.arg(fmu).arg(file);
    }
    let out = cmd.output();
    let _ = std::fs::remove_dir_all(&dir);
    let out = out.map_err(|e| format!("cannot run the XSD validation: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "a model description does not validate against the FMI {version} XSD:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let names: Vec<String> = fmus.iter().map(|f| f.display().to_string()).collect();
    eprintln!("xtask: {} valid against the FMI {version} XSD", names.join(" and "));
    Ok(())
}

/// One file of an FMU archive, as text.
pub fn read_entry(fmu: &Path, name: &str) -> Result<String> {
    let file = std::fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut text = String::new();
    zip.by_name(name)
        .map_err(|e| format!("{}: {name}: {e}", fmu.display()))?
        .read_to_string(&mut text)
        .map_err(|e| format!("{}: {name}: {e}", fmu.display()))?;
    Ok(text)
}

/// The binary must export exactly the FMI functions: the 34 of Co-Simulation and, with
/// Model Exchange, its 10 more. None missing (importers bind every symbol), nothing else but
/// the Model Exchange functions, which the generic layer always emits.
pub fn exports(binary: &[u8], model_exchange: bool) -> Result<()> {
    let exported = exported_symbols(binary)?;
    let me: &[&str] = if model_exchange { &MODEL_EXCHANGE_FUNCTIONS } else { &[] };
    let wanted: BTreeSet<String> = CO_SIMULATION_FUNCTIONS.iter().chain(me).map(|s| s.to_string()).collect();
    exports_of(&exported, &wanted, "FMI 2.0")
}

/// The binary of an FMI 3.0 FMU: all 75 FMI 3.0 functions, and nothing else but FMI 2.0's.
pub fn exports3(binary: &[u8]) -> Result<()> {
    let wanted: BTreeSet<String> = FMI3_FUNCTIONS.iter().map(|s| s.to_string()).collect();
    exports_of(&exported_symbols(binary)?, &wanted, "FMI 3.0")
}

fn exported_symbols(binary: &[u8]) -> Result<BTreeSet<String>> {
    use object::{Object, ObjectSymbol};
    let file = object::File::parse(binary).map_err(|e| format!("the library is not a readable object file: {e}"))?;
    Ok(file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .filter_map(|s| s.name().ok().map(str::to_string))
        .collect())
}

/// `wanted` all exported, nothing exported beyond the functions of both standards (one
/// library serves the FMI 2.0 and the FMI 3.0 FMU).
fn exports_of(exported: &BTreeSet<String>, wanted: &BTreeSet<String>, standard: &str) -> Result<()> {
    let allowed: BTreeSet<String> = CO_SIMULATION_FUNCTIONS
        .iter()
        .chain(&MODEL_EXCHANGE_FUNCTIONS)
        .chain(&FMI3_FUNCTIONS)
        .map(|s| s.to_string())
        .collect();
    let missing: Vec<_> = wanted.difference(exported).collect();
    let extra: Vec<_> = exported.difference(&allowed).collect();
    if !missing.is_empty() || !extra.is_empty() {
        return Err(format!("exported symbols differ from {standard}: missing {missing:?}, extra {extra:?}"));
    }
    Ok(())
}

/// The checks of a platform's binary that can be made here: for an ELF library (Linux) its
/// exported symbols. For the others nothing is read: that the file is a PE or Mach-O library
/// of the right architecture and what it exports is not checked, as nothing here links or
/// loads one; the archive check sees that it is there under the platform's name.
pub fn binary(platform: &Platform, bytes: &[u8], model_exchange: bool) -> Result<()> {
    if platform.elf { exports(bytes, model_exchange) } else { Ok(()) }
}

/// The platforms whose folder is under `binaries/`, each holding exactly the binary named
/// after the model identifier; at least one. `names` are the archive's entries.
pub fn platforms(names: &BTreeSet<String>, identifier: &str) -> Result<Vec<&'static Platform>> {
    platforms_of(names, identifier, false)
}

/// [`platforms`], in an FMI 3.0 archive (`fmi3`: platform tuples) or an FMI 2.0 one.
fn platforms_of(names: &BTreeSet<String>, identifier: &str, fmi3: bool) -> Result<Vec<&'static Platform>> {
    let mut found = Vec::new();
    for name in names.iter().filter_map(|n| n.strip_prefix("binaries/")) {
        let folder = name.split('/').next().unwrap_or_default();
        let (platform, standard) = if fmi3 {
            (platform::for_fmi3_folder(folder), "FMI 3.0")
        } else {
            (platform::for_folder(folder), "FMI 2.0")
        };
        let platform = platform
            .ok_or_else(|| format!("binaries/{folder} is not an {standard} platform folder the xtask knows"))?;
        let binary = if fmi3 { platform.binary3(identifier) } else { platform.binary(identifier) };
        if format!("binaries/{name}") != binary {
            return Err(format!("unexpected entry binaries/{name}: {folder} holds {binary}"));
        }
        found.push(platform);
    }
    if found.is_empty() {
        return Err(format!("the FMU has no binary (binaries/<platform>/{identifier}.<extension>)"));
    }
    Ok(found)
}

/// The license files every FMU here carries, where FMI 2.0.4 (2.3, FMU Distribution) puts
/// them: `license.txt` is the entry point, the two texts follow it.
pub const LICENSE_FILES: [&str; 3] = [
    "documentation/licenses/license.txt",
    "documentation/licenses/LICENSE-MIT",
    "documentation/licenses/LICENSE-APACHE",
];

/// Layout of the archive: the standard's names, the licenses, nothing outside the archive
/// root, and a binary for one platform or more; returns those platforms.
pub fn archive(bytes: &[u8], identifier: &str, with_plot: bool) -> Result<Vec<&'static Platform>> {
    archive_of(bytes, identifier, with_plot, false)
}

/// [`archive`] for an FMI 3.0 FMU (`fmi3`) or an FMI 2.0 one.
pub fn archive_of(bytes: &[u8], identifier: &str, with_plot: bool, fmi3: bool) -> Result<Vec<&'static Platform>> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| format!("not a zip archive: {e}"))?;
    let names: BTreeSet<String> = zip
        .file_names()
        .map(|n| n.map(|n| n.into_owned()))
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| format!("zip: {e}"))?;
    let mut required = vec!["modelDescription.xml".to_string(), "documentation/index.html".to_string()];
    required.extend(LICENSE_FILES.map(String::from));
    if with_plot {
        required.push("documentation/step_response.png".into());
    }
    for r in &required {
        if !names.contains(r) {
            return Err(format!("the FMU lacks {r}"));
        }
    }
    if let Some(bad) = names.iter().find(|n| n.starts_with('/') || n.split('/').any(|p| p == "..") || n.contains('\\'))
    {
        return Err(format!("archive entry '{bad}' escapes the FMU root"));
    }
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|e| format!("{e}"))?
        .read_to_string(&mut xml)
        .map_err(|e| format!("{e}"))?;
    if !xml.contains(&format!("modelIdentifier=\"{identifier}\"")) {
        return Err("the packaged modelDescription.xml names another modelIdentifier".into());
    }
    platforms_of(&names, identifier, fmi3)
}

/// `cargo xtask check`: re-checks an FMU file.
pub fn fmu(path: &Path) -> Result<()> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let described = model_description(&read_entry(path, "modelDescription.xml")?)?;
    let identifier = described.identifier;
    let platforms = archive(&bytes, &identifier, false)?;
    let mut zip =
        zip::ZipArchive::new(std::io::Cursor::new(&bytes[..])).map_err(|e| format!("not a zip archive: {e}"))?;
    for platform in &platforms {
        let mut library = Vec::new();
        zip.by_name(&platform.binary(&identifier))
            .map_err(|e| format!("{e}"))?
            .read_to_end(&mut library)
            .map_err(|e| format!("{e}"))?;
        binary(platform, &library, described.model_exchange)?;
    }
    let folders: Vec<_> = platforms.iter().map(|p| p.folder).collect();
    eprintln!("xtask: {}: binaries for {}", path.display(), folders.join(", "));
    let venv = python::ensure_venv("demo")?;
    schema(&[path], &venv)?;
    eprintln!("xtask: {} passes the checks", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{GUID, entries, model_description};

    fn names(entries: &[(String, Vec<u8>)]) -> BTreeSet<String> {
        entries.iter().map(|(n, _)| n.clone()).collect()
    }

    #[test]
    fn the_checks_follow_the_platform_folders_present() {
        let xml = model_description(GUID, "2026-12-23T22:00:00Z", "x");
        let both = entries(&xml, &[("darwin64", b"dylib"), ("win32", b"dll")], &[]);
        let folders: Vec<_> = platforms(&names(&both), "t").unwrap().iter().map(|p| p.folder).collect();
        assert_eq!(folders, ["darwin64", "win32"]);
        let none = entries(&xml, &[], &[]);
        assert!(platforms(&names(&none), "t").unwrap_err().contains("has no binary"));
        let mut arm = entries(&xml, &[("linux64", b"so")], &[]);
        arm.push(("binaries/aarch64-linux/t.so".into(), b"so".to_vec()));
        assert!(platforms(&names(&arm), "t").unwrap_err().contains("binaries/aarch64-linux is not"));
    }

    #[test]
    fn only_elf_binaries_have_their_symbols_read() {
        let linux = platform::for_folder("linux64").unwrap();
        assert!(binary(linux, b"MZ not an ELF", true).unwrap_err().contains("not a readable object file"));
        for folder in ["win64", "darwin64", "win32"] {
            assert_eq!(binary(platform::for_folder(folder).unwrap(), b"MZ not an ELF", true), Ok(()));
        }
    }
}

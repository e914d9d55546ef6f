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

/// `cargo build --release -p ieha --lib`, reading cargo's JSON messages for the paths.
pub fn build_release() -> Result<Build> {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "--release", "--package", "ieha", "--lib", "--message-format=json-render-diagnostics"])
        .current_dir(root())
        .stdout(Stdio::piped());
    eprintln!("xtask: running {cmd:?}");
    let output = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !output.status.success() {
        return Err("cargo build of the ieha library failed".into());
    }
    let mut library = None;
    let mut out_dir = None;
    for line in String::from_utf8_lossy(&output.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        let is_ieha = msg["package_id"].as_str().is_some_and(|id| id.contains("ieha"));
        match msg["reason"].as_str() {
            Some("compiler-artifact")
                if is_ieha && msg["target"]["kind"].as_array().is_some_and(|k| k.iter().any(|k| k == "cdylib")) =>
            {
                library = msg["filenames"]
                    .as_array()
                    .and_then(|f| f.iter().filter_map(|f| f.as_str()).find(|f| f.ends_with(".so")))
                    .map(PathBuf::from);
            }
            Some("build-script-executed") if is_ieha => out_dir = msg["out_dir"].as_str().map(PathBuf::from),
            _ => {}
        }
    }
    match (library, out_dir) {
        (Some(library), Some(out_dir)) => Ok(Build { library, out_dir }),
        _ => Err("cargo did not report the ieha cdylib and its build-script output".into()),
    }
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// The packaged model description: build.rs' resolved file plus the generation time.
fn model_description(build: &Build) -> Result<String> {
    let xml = String::from_utf8(read(&build.out_dir.join("modelDescription.xml"))?)
        .map_err(|_| "modelDescription.xml is not UTF-8")?;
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
    let partial = path.with_extension("fmu.partial");
    std::fs::write(&partial, &archive).map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    std::fs::rename(&partial, path).map_err(|e| format!("cannot move the FMU into place: {e}"))?;
    Ok(())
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

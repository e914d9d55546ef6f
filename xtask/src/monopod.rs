//! The second FMU of the workspace: fmus/monopod (the hopping monopod of thesis 4.2 on the
//! generic FMI layer), packaged into target/fmu/monopod.fmu by `cargo xtask fmu` with the
//! same checks as the IEHA FMU (fmpy's FMI 2.0 XSD, rust-fmi's parser, the exported symbols,
//! the archive layout).

use crate::python::Venv;
use crate::{Result, check, package, root};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// `cargo build --release -p monopod-fmu --lib`: the cdylib and build.rs' output directory
/// (the resolved modelDescription.xml). Built alone, so `ieha` has no "export" feature here.
fn build() -> Result<(PathBuf, PathBuf)> {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "--release", "--package", "monopod-fmu", "--lib", "--message-format=json-render-diagnostics"])
        .current_dir(root())
        .stdout(Stdio::piped());
    eprintln!("xtask: running {cmd:?}");
    let output = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !output.status.success() {
        return Err("cargo build of monopod-fmu failed".into());
    }
    let (mut library, mut out_dir) = (None, None);
    for line in String::from_utf8_lossy(&output.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else { continue };
        let ours = msg["package_id"].as_str().is_some_and(|id| id.contains("monopod"));
        match msg["reason"].as_str() {
            Some("compiler-artifact") if ours && msg["target"]["name"] == "monopod" => {
                library = msg["filenames"]
                    .as_array()
                    .and_then(|f| f.iter().filter_map(|f| f.as_str()).find(|f| f.ends_with(".so")))
                    .map(PathBuf::from);
            }
            Some("build-script-executed") if ours => out_dir = msg["out_dir"].as_str().map(PathBuf::from),
            _ => {}
        }
    }
    match (library, out_dir) {
        (Some(l), Some(o)) => Ok((l, o)),
        _ => Err("cargo did not report the monopod cdylib and its build-script output".into()),
    }
}

/// Builds, checks and writes target/fmu/monopod.fmu; returns its path.
pub fn fmu(venv: &Venv) -> Result<PathBuf> {
    let (library, out_dir) = build()?;
    let source = out_dir.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&source).map_err(|e| format!("cannot read {}: {e}", source.display()))?;
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now());
    let tag = "<fmiModelDescription";
    let xml = xml.replacen(tag, &format!("{tag}\n  generationDateAndTime=\"{now}\""), 1);
    let described = check::model_description(&xml, venv)?;
    let binary = std::fs::read(&library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    check::exports(&binary, described.model_exchange)?;
    let identifier = described.identifier;
    let documentation = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>monopod</title></head><body>\
        <h1>Hopping monopod</h1><p>The monopod of thesis section 4.2 (body mass, leg spring in series with the IEHA's \
        rod, massless foot on a unilateral spring-damper ground, a phase-based hop controller), an FMI 2.0 \
        Co-Simulation FMU on the IEHA's generic FMI layer. Couple <code>spring.force</code> to the IEHA's \
        <code>load.force</code>, the IEHA's <code>rod.position</code>, <code>rod.velocity</code> and \
        <code>accumulator.pressure</code> to the inputs of the same names, and <code>spool.position</code>, \
        <code>storage.active</code> back to the IEHA. See <code>examples/monopod.py</code> and \
        <code>examples/monopod/monopod.ssd</code> of the ieha-fmu repository; the variables are in \
        modelDescription.xml.</p></body></html>\n";
    let entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (format!("binaries/linux64/{identifier}.so"), binary),
        ("documentation/index.html".to_string(), documentation.as_bytes().to_vec()),
    ];
    let archive = package::zip_entries(&entries)?;
    check::archive(&archive, &identifier, false)?;
    let path = root().join("target/fmu/monopod.fmu");
    write_atomically(&path, &archive)?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(path)
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let partial = path.with_extension("fmu.partial");
    std::fs::write(&partial, bytes).map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    std::fs::rename(&partial, path).map_err(|e| format!("cannot move {} into place: {e}", path.display()))
}

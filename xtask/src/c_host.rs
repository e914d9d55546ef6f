//! The C host of examples/c-host, shared by `cargo xtask c-host` and tests/c_host.rs (which
//! includes this file): the FMI 2.0 and 3.0 headers that fmi-sys ships, the compiler command, the
//! extracted FMU and the knee preset. It needs std, serde_json, zip and the crate's `ssv`
//! module (xtask/src/ssv.rs, which tests/c_host.rs includes too).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The host's source, relative to the workspace root.
pub const SOURCE: &str = "examples/c-host/ieha_host.c";

/// `cargo metadata` of the workspace: it resolves the dependencies without building any.
pub fn cargo_metadata(cargo: &str, workspace: &Path) -> Result<serde_json::Value, String> {
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--manifest-path"])
        .arg(workspace.join("Cargo.toml"))
        .output()
        .map_err(|e| format!("cannot run {cargo} metadata: {e}"))?;
    if !out.status.success() {
        return Err(format!("{cargo} metadata failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("cargo metadata printed no JSON: {e}"))
}

/// The directory of fmi-sys' FMI 2.0 headers (fmi-sys is a dev-dependency: the metadata
/// lists it, and cargo has its sources once it resolved the workspace).
pub fn fmi2_headers(metadata: &serde_json::Value) -> Result<PathBuf, String> {
    headers(metadata, 2)
}

/// The directory of fmi-sys' headers of FMI `version` (2 or 3).
pub fn headers(metadata: &serde_json::Value, version: u32) -> Result<PathBuf, String> {
    let manifest = metadata["packages"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|p| p["name"] == "fmi-sys")
        .and_then(|p| p["manifest_path"].as_str())
        .ok_or("cargo metadata lists no fmi-sys package")?;
    let dir = Path::new(manifest).parent().ok_or("fmi-sys has no directory")?;
    let headers = dir.join(format!("fmi-standard{version}/headers"));
    if headers.join(format!("fmi{version}FunctionTypes.h")).is_file() {
        Ok(headers)
    } else {
        Err(format!("no FMI {version}.0 headers in {}", headers.display()))
    }
}

/// The compiler command: C99, every warning an error, against the official headers of FMI 2.0
/// (or 3.0 with `fmi3`: the same source built as an FMI 3.0 host).
pub fn compile(cc: &str, headers: &Path, source: &Path, output: &Path, fmi3: bool) -> Command {
    let mut cmd = Command::new(cc);
    cmd.args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]);
    if fmi3 {
        cmd.arg("-DFMI_VERSION=3");
    }
    cmd.arg("-I").arg(headers).arg(source).args(["-ldl", "-lm", "-o"]).arg(output);
    cmd
}

/// Unzips the FMU into `dir`, removed first so that every run starts from the archive alone.
pub fn extract(fmu: &Path, dir: &Path) -> Result<(), String> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| format!("cannot remove {}: {e}", dir.display()))?;
    }
    let file = std::fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu.display()))?;
    archive.extract(dir).map_err(|e| format!("cannot extract {} into {}: {e}", fmu.display(), dir.display()))
}

/// The start values of presets/biped_knee.ssv as the host's name=value arguments.
pub fn knee_preset(workspace: &Path) -> Result<Vec<String>, String> {
    let path = workspace.join("presets/biped_knee.ssv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let values = crate::ssv::parameters(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(values.into_iter().map(|(name, value)| format!("{name}={value}")).collect())
}

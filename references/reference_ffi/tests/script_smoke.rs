//! references/radau_pistons.py on this crate's cdylib for 1 ms of the Fig. 2.9 step with
//! ten pistons: the script, ctypes and SciPy run, and its CSV has the columns and rows the
//! benchmark reads. `cargo test` builds the cdylib beside this test (the crate is a cdylib
//! and an rlib, one compilation); the venv is the one `cargo xtask test` makes from
//! requirements/test.txt. Without a venv the test says so and passes, except under CI (CI set),
//! where a missing venv fails it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// The cdylib of this crate in the target directory this test was built in.
fn cdylib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let name = format!("{}ieha_reference_ffi{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    [deps.join(&name), deps.parent().unwrap().join(&name)]
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("no {name} beside {}", exe.display()))
}

#[test]
fn the_scipy_reference_script_runs_for_a_millisecond() {
    let python = workspace().join(".venv/bin/python");
    if !python.exists() {
        assert!(std::env::var_os("CI").is_none(), "no {} under CI: run cargo xtask test", python.display());
        eprintln!("SKIPPED: no {} (cargo xtask test makes it)", python.display());
        return;
    }
    let out = std::env::temp_dir().join(format!("ieha-reference-smoke-{}", std::process::id()));
    let status = Command::new(&python)
        .arg(workspace().join("references/radau_pistons.py"))
        .arg(cdylib())
        .arg(&out)
        .args(["--pistons", "10", "--stop", "1e-3", "--window", "9e-4", "1e-3"])
        .status()
        .unwrap();
    assert!(status.success(), "radau_pistons.py failed: {status}");
    let text = std::fs::read_to_string(out.join("pistons_10.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..3], ["time", "piston0.pressure", "pump.flow"]);
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 11, "every 10 us over 0.9-1 ms");
    assert!((rows[10][0] - 1e-3).abs() < 1e-12);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    // A millisecond after the step the carriage has moved and the pump delivers.
    assert!(rows[10][2] > 0.0, "pump flow {}", rows[10][2]);
    let timing = std::fs::read_to_string(out.join("pistons_timing.csv")).unwrap();
    assert_eq!(timing.lines().count(), 2);
    let _ = std::fs::remove_dir_all(&out);
}

//! The C host of examples/c-host: compiled with the system's C compiler against the official
//! FMI 2.0 headers that fmi-sys ships, run on the extracted FMU with the biped knee set, as
//! a third-party biped simulator embeds the FMU (dlopen, 1 kHz, kinematic coupling); and the
//! same source built against the FMI 3.0 headers, run on the FMI 3.0 FMU.

mod common;
// The headers, the compiler command, the extraction and the preset, as `cargo xtask c-host`
// has them.
#[path = "../xtask/src/c_host.rs"]
mod c_host;
#[path = "../xtask/src/ssv.rs"]
mod ssv;

use std::path::Path;
use std::process::Command;

#[test]
fn the_c_host_runs_a_knee_gait_cycle_at_1_khz() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("ieha-c-host-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let host = dir.join("ieha_host");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let headers = c_host::fmi2_headers(&c_host::cargo_metadata(&cargo, root).unwrap()).unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let built = c_host::compile(&cc, &headers, &root.join(c_host::SOURCE), &host, false)
        .output()
        .expect("a C compiler (cc) is installed");
    assert!(built.status.success(), "{cc} failed:\n{}", String::from_utf8_lossy(&built.stderr));

    let fmu = dir.join("fmu");
    c_host::extract(&common::fmu_path(), &fmu).unwrap();
    let run = Command::new(&host).arg(&fmu).args(c_host::knee_preset(root).unwrap()).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "the host failed:\n{stdout}\n{}", String::from_utf8_lossy(&run.stderr));

    // time, knee angle, wanted angle, rod position, spool, storage, rod force, p_A, p_Rp
    let rows: Vec<Vec<f64>> = stdout
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 130, "a row every 10 ms over 1.3 s");
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    // The host followed the gait: the knee flexed to the wanted angle's peak (60 degrees,
    // the host's own column) during the swing. 10 % of it guards against a host that does
    // not follow the gait (no motion, the wrong direction, a run on towards the knee's 70
    // degrees of stroke); how closely its controller tracks on the way (up to 6.5 degrees
    // behind in the swing) is the host's tuning, not the FMU's.
    let peak = rows.iter().map(|r| r[1]).fold(f64::MIN, f64::max);
    let wanted = rows.iter().map(|r| r[2]).fold(f64::MIN, f64::max);
    assert!((peak / wanted - 1.0).abs() < 0.1, "peak knee angle {peak} deg, wanted {wanted} deg");
    // Normal mode draws on Rp during the swing (0 to 0.52 s), storage mode refills it in
    // stance: Rp lower at the swing's end than at the start, higher at the end of stance.
    let rp_at = |t: f64| rows.iter().find(|r| (r[0] - t).abs() < 1e-9).map(|r| r[8]).unwrap();
    assert!(rp_at(0.52) < rp_at(0.01), "Rp {} -> {} Pa in the swing", rp_at(0.01), rp_at(0.52));
    assert!(rp_at(1.3) > rp_at(0.53), "Rp {} -> {} Pa in stance", rp_at(0.53), rp_at(1.3));
    // The host stops charging once Rp is back at the set's initial pressure (28 bar): it
    // ends within the last 10 ms of pumping above it (at most about 0.5 bar).
    let target = 2.8e6;
    assert!((target..target + 0.5e5).contains(&rp_at(1.3)), "Rp at the end {} Pa", rp_at(1.3));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The FMI 3.0 FMU beside target/fmu/ieha.fmu (or $IEHA_FMU3).
fn fmi3_fmu() -> std::path::PathBuf {
    std::env::var_os("IEHA_FMU3").map(Into::into).unwrap_or_else(|| common::fmu_path().with_file_name("ieha-fmi3.fmu"))
}

/// Builds the host for `fmi3` or FMI 2.0 into `dir` and runs it on `fmu` with the knee set:
/// its standard output.
fn run_host(root: &Path, dir: &Path, fmu: &Path, fmi3: bool) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let metadata = c_host::cargo_metadata(&cargo, root).unwrap();
    let headers = c_host::headers(&metadata, if fmi3 { 3 } else { 2 }).unwrap();
    let host = dir.join(if fmi3 { "ieha_host3" } else { "ieha_host2" });
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let built = c_host::compile(&cc, &headers, &root.join(c_host::SOURCE), &host, fmi3).output().expect("cc runs");
    assert!(built.status.success(), "{cc} failed:\n{}", String::from_utf8_lossy(&built.stderr));
    let extracted = dir.join(if fmi3 { "fmu3" } else { "fmu2" });
    c_host::extract(fmu, &extracted).unwrap();
    let run = Command::new(&host).arg(&extracted).args(c_host::knee_preset(root).unwrap()).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(run.status.success(), "the host failed:\n{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    stdout
}

#[test]
fn the_c_host_built_against_the_fmi3_headers_runs_the_fmi3_fmu_to_the_same_numbers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("ieha-c-host3-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fmi2 = run_host(root, &dir, &common::fmu_path(), false);
    let fmi3 = run_host(root, &dir, &fmi3_fmu(), true);
    // One library, one model: every printed digit is the same, and the run is the knee's.
    assert_eq!(fmi3, fmi2);
    assert_eq!(fmi3.lines().filter(|l| !l.starts_with('#')).count(), 131, "a header and a row every 10 ms");
    assert!(fmi3.lines().last().unwrap().contains("failed calls 0"));
    let _ = std::fs::remove_dir_all(&dir);
}

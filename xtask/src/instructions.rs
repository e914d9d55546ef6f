//! `cargo xtask bench --instructions [ARGS]`: the instruction counts of the IEHA's stepping
//! under callgrind, by gungraun (`benches/instructions/`): `Ieha::advance` alone for the
//! Fig. 2.9 step of the averaged model (0.2 s) and of 20 pistons (20 ms), each compared with
//! the previous run (gungraun keeps the runs in target/gungraun/). ARGS go to gungraun, e.g.
//! `--save-baseline=before`, then `--baseline=before --callgrind-limits='ir=0%'`, which
//! fails if a count went up. Then the cost in the number of pistons: instructions per
//! simulated second and per step of the per-piston step for N = 10, 20, 40, 80
//! (`examples/probe.rs` under callgrind) and the fitted exponents, into
//! target/bench/instructions_pistons.csv.
//!
//! gungraun's runner binary must be of the library's version: the one pinned in
//! benches/instructions/Cargo.toml is installed once into target/tools/ (`cargo install`,
//! several minutes). Without valgrind the counts are skipped with a message, not failed.

use crate::system::{self, Need};
use crate::{Result, cargo, cargo_json, root, run};
use std::path::{Path, PathBuf};
use std::process::Command;

const MANIFEST: &str = "benches/instructions/Cargo.toml";

pub fn instructions(args: &[&str]) -> Result<()> {
    let Some(valgrind) = system::found(Need::Valgrind) else {
        eprintln!(
            "xtask: valgrind not found: the instruction counts are skipped (they run under callgrind; on Debian: \
             apt-get install valgrind)"
        );
        return Ok(());
    };
    eprintln!("xtask: found {valgrind}");
    let runner = runner(&pinned_version()?)?;
    run(Command::new(cargo())
        .args(["bench", "-p", "instructions", "--bench", "fig_2_9", "--"])
        .args(args)
        .env("GUNGRAUN_RUNNER", &runner))?;
    cost_in_pistons()
}

/// The piston counts of the cost in N, and the simulated span each is counted over (a
/// revolution of the shaft at 3000 rpm: every port event once).
const PISTON_COUNTS: [u32; 4] = [10, 20, 40, 80];
const PISTON_SPAN_MS: u32 = 20;

/// Instructions per simulated second and per internal step of the per-piston Fig. 2.9 step
/// for each of PISTON_COUNTS (`probe pistons N 1 20` less `probe pistons N 1 0`, the
/// instantiation), and the exponents b of the least-squares fits count ~ N^b; at Table 2.1's
/// piston area, where the pump's flow 2 N Sp E f and so the rod's speed grow with N, and at
/// the same displacement.
fn cost_in_pistons() -> Result<()> {
    let probe = cargo_json(&["build", "--release", "--example", "probe"])?
        .iter()
        .filter(|msg| msg["reason"] == "compiler-artifact" && msg["target"]["name"] == "probe")
        .find_map(|msg| msg["executable"].as_str().map(PathBuf::from))
        .ok_or("cargo did not report the probe executable")?;
    let mut csv = String::from(
        "displacement,pistons,instructions_per_simulated_second,steps_per_simulated_second,instructions_per_step\n",
    );
    for (label, option) in
        [("Table 2.1's piston area", None), ("the same displacement (area x 20/N)", Some("--same-displacement"))]
    {
        let (mut per_second, mut per_step) = (Vec::new(), Vec::new());
        println!("cost in the number of pistons, {label} (Fig. 2.9 step, {PISTON_SPAN_MS} ms, defaults):");
        for n in PISTON_COUNTS {
            eprintln!("xtask: instructions of {n} pistons over {PISTON_SPAN_MS} ms, {label} (callgrind)");
            let args = |ms: u32| {
                let mut a: Vec<String> = option.into_iter().map(String::from).collect();
                a.extend(["pistons".into(), n.to_string(), "1".into(), ms.to_string()]);
                a
            };
            let (span, printed) = callgrind_total(&probe, &args(PISTON_SPAN_MS))?;
            let (setup, _) = callgrind_total(&probe, &args(0))?;
            let instructions = span.saturating_sub(setup) as f64 / (f64::from(PISTON_SPAN_MS) * 1e-3);
            let steps = printed
                .split("steps ")
                .nth(1)
                .and_then(|rest| rest.split(',').next()?.trim().parse::<f64>().ok())
                .ok_or_else(|| format!("probe pistons {n} printed no step count"))?;
            println!(
                "  N = {n:>2}: {instructions:.3e} instructions per simulated second, {steps:.0} steps, {:.3e} per step",
                instructions / steps
            );
            csv.push_str(&format!("{label},{n},{instructions:e},{steps},{:e}\n", instructions / steps));
            per_second.push((n, instructions));
            per_step.push((n, instructions / steps));
        }
        let (exponent, step_exponent) = (log_log_slope(&per_second), log_log_slope(&per_step));
        println!(
            "  fitted exponent (count ~ N^b, least squares over N = 10..80): {exponent:.3} per simulated second, \
             {step_exponent:.3} per step"
        );
        csv.push_str(&format!("{label},exponent,{exponent},,{step_exponent}\n"));
    }
    let out = root().join("target/bench/instructions_pistons.csv");
    std::fs::create_dir_all(out.parent().expect("a parent")).map_err(|e| format!("{}: {e}", out.display()))?;
    std::fs::write(&out, csv).map_err(|e| format!("{}: {e}", out.display()))
}

/// The total instruction count callgrind reports for `exe args` ("Collected : X"), and what
/// the program printed.
fn callgrind_total(exe: &Path, args: &[String]) -> Result<(u64, String)> {
    let out = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(exe)
        .args(args)
        .output()
        .map_err(|e| format!("cannot start valgrind: {e}"))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(format!("valgrind {} {} failed: {}", exe.display(), args.join(" "), stderr.trim()));
    }
    let total = stderr
        .lines()
        .find_map(|l| l.split("Collected :").nth(1)?.trim().parse().ok())
        .ok_or_else(|| format!("no \"Collected\" line from callgrind for {}", args.join(" ")))?;
    Ok((total, String::from_utf8_lossy(&out.stdout).into_owned()))
}

/// The slope of ln(y) against ln(x), least squares.
fn log_log_slope(points: &[(u32, f64)]) -> f64 {
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (f64::from(x).ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let (mx, my) = (logs.iter().map(|p| p.0).sum::<f64>() / n, logs.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The version of gungraun that benches/instructions/Cargo.toml pins (`gungraun = "=X"`).
fn pinned_version() -> Result<String> {
    let path = root().join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    text.lines().find_map(|l| l.strip_prefix("gungraun = \"=")?.strip_suffix('"')).map(str::to_string).ok_or_else(
        || format!("{MANIFEST} must pin gungraun exactly (gungraun = \"=X.Y.Z\"): its runner must match it"),
    )
}

/// gungraun-runner of `version` in target/tools/, installed there if it is not yet.
fn runner(version: &str) -> Result<PathBuf> {
    let prefix = root().join("target/tools").join(format!("gungraun-runner-{version}"));
    let exe = prefix.join("bin/gungraun-runner");
    let reports = |exe: &PathBuf| {
        let out = Command::new(exe).arg("--version").output().ok()?;
        String::from_utf8(out.stdout).ok().map(|s| s.trim() == format!("gungraun-runner {version}"))
    };
    if reports(&exe) != Some(true) {
        eprintln!("xtask: installing gungraun-runner {version} into {} (once; several minutes)", prefix.display());
        run(Command::new(cargo())
            .args(["install", "gungraun-runner", "--locked", "--version", &format!("={version}"), "--root"])
            .arg(&prefix))?;
        if reports(&exe) != Some(true) {
            return Err(format!("{} does not report version {version}", exe.display()));
        }
    }
    Ok(exe)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_slope_of_a_power_law_is_its_exponent() {
        let points: Vec<(u32, f64)> = [10u32, 20, 40, 80].iter().map(|&n| (n, 3.0 * f64::from(n).powf(1.25))).collect();
        assert!((super::log_log_slope(&points) - 1.25).abs() < 1e-12);
    }
}

//! `cargo xtask bench --instructions [ARGS]`: the instruction counts of the IEHA's stepping
//! under callgrind, by gungraun (`benches/instructions/`): `Ieha::advance` alone for the
//! Fig. 2.9 step of the averaged model (0.2 s) and of 20 pistons (20 ms), each compared with
//! the previous run (gungraun keeps the runs in target/gungraun/). ARGS go to gungraun, e.g.
//! `--save-baseline=before`, then `--baseline=before --callgrind-limits='ir=0%'`, which
//! fails if a count went up.
//!
//! gungraun's runner binary must be of the library's version: the one pinned in
//! benches/instructions/Cargo.toml is installed once into target/tools/ (`cargo install`,
//! several minutes). Without valgrind the counts are skipped with a message, not failed.

use crate::system::{self, Need};
use crate::{Result, cargo, root, run};
use std::path::PathBuf;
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
        .env("GUNGRAUN_RUNNER", &runner))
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

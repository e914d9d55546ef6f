//! Builds, packages and checks the IEHA FMU. It only builds, packages and checks: the
//! model and the FMI layer live in the `ieha` crate, the variables in modelDescription.xml.
//!
//!   cargo xtask fmu     build the release library, package and check target/fmu/ieha.fmu,
//!                       run the Fig. 2.9 step demo (target/fmu/step_response.png); build,
//!                       package and check the monopod FMU (target/fmu/monopod.fmu)
//!   cargo xtask monopod the hopping-monopod co-simulation (examples/monopod.py, three runs,
//!                       plots into target/monopod/)
//!   cargo xtask test    everything above, then every Rust and Python test, then the
//!                       memcheck below (IEHA_SKIP_MEMCHECK=1 skips it)
//!   cargo xtask memcheck  build the FMU, run the C-ABI attack tests and fmpy tests under
//!                       valgrind (no invalid reads or writes, no definite leaks)
//!   cargo xtask check   check an existing FMU (layout, schema, exported symbols)
//!   cargo xtask readme  rewrite the README's variable table from modelDescription.xml
//!   cargo xtask bench   build what the benchmarks need, run them all, print the table
//!                       (target/bench/results.csv)
//!   cargo xtask plots   the figures of the physics checks (Fig. 2.20-2.22, 3.4, 3.11,
//!                       4.11) from the packaged FMU and the pump bench, into docs/

mod bench;
mod check;
mod memcheck;
mod monopod;
mod package;
mod python;
mod system;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

pub type Result<T> = std::result::Result<T, String>;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => fmu().map(|_| ()),
        Some("test") => test(),
        Some("memcheck") => memcheck::memcheck(),
        Some("bench") => bench::bench(),
        Some("plots") => plots(),
        Some("monopod") => monopod_example(),
        Some("readme") => package::build_release().and_then(|b| readme_table(&b, true)),
        Some("check") => {
            check::fmu(&args.get(1).map(PathBuf::from).unwrap_or_else(|| root().join("target/fmu/ieha.fmu")))
        }
        _ => {
            Err("usage: cargo xtask <fmu | test | memcheck | bench | plots | monopod | check [path.fmu] | readme>"
                .into())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the workspace").to_path_buf()
}

/// Runs a command from the workspace root, echoing it; fails on a non-zero exit.
pub fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("xtask: running {cmd:?}");
    let status = cmd.current_dir(root()).status().map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{cmd:?} failed with {status}")) }
}

/// Builds, packages, checks, runs the demo, and packages again with the demo's plot in the
/// documentation. Returns the path of the FMU.
fn fmu() -> Result<PathBuf> {
    system::ensure_build_prerequisites()?;
    let build = package::build_release()?;
    readme_table(&build, false)?;
    let venv = python::ensure_venv()?;
    let out_dir = root().join("target/fmu");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let fmu = out_dir.join("ieha.fmu");
    let plot = out_dir.join("step_response.png");

    // First without the plot, which the demo makes by running this very FMU.
    package::write_fmu(&build, None, &fmu, &venv)?;
    run(Command::new(venv.python()).arg("examples/step_demo.py").arg(&fmu).arg("--out").arg(&plot))?;
    package::write_fmu(&build, Some(&plot), &fmu, &venv)?;
    eprintln!("xtask: wrote {} and {}", fmu.display(), plot.display());
    monopod::fmu(&venv)?;
    Ok(fmu)
}

/// The full monopod example: both FMUs, then the three runs of examples/monopod.py.
fn monopod_example() -> Result<()> {
    let fmu = fmu()?;
    let venv = python::ensure_venv()?;
    run(Command::new(venv.python())
        .arg("examples/monopod.py")
        .arg("--ieha")
        .arg(&fmu)
        .arg("--monopod")
        .arg(root().join("target/fmu/monopod.fmu"))
        .arg("--out")
        .arg(root().join("target/monopod")))
}

/// The figures of the physics checks: the pump bench (a Rust example, the per-piston model
/// held between two pressures) as CSV, then `docs/figures.py` on the packaged FMU.
fn plots() -> Result<()> {
    let fmu = fmu()?;
    let venv = python::ensure_venv()?;
    let csv = root().join("target/plots/pump_bench.csv");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(Command::new(cargo).args(["run", "--release", "--example", "pump_bench", "--"]).arg(&csv))?;
    run(Command::new(venv.python()).arg("docs/figures.py").arg(&fmu).arg(&csv).arg(root().join("docs")))
}

/// The README's generated blocks: the variable table (build.rs' `variables.md`) and the
/// equation table (`docs/equations.md`). Rewrite them (`update`), or warn when one is stale
/// (tests/readme.rs fails on a stale block).
fn readme_table(build: &package::Build, update: bool) -> Result<()> {
    let path = root().join("README.md");
    let mut readme = std::fs::read_to_string(&path).map_err(|e| format!("cannot read README.md: {e}"))?;
    let sources = [("variables", build.out_dir.join("variables.md")), ("equations", root().join("docs/equations.md"))];
    let mut stale = Vec::new();
    for (name, source) in sources {
        let content = std::fs::read_to_string(&source).map_err(|e| format!("{}: {e}", source.display()))?;
        let (begin, end) = (format!("<!-- {name}:begin -->\n"), format!("<!-- {name}:end -->"));
        let start = readme.find(&begin).ok_or(format!("README.md lacks {begin}"))? + begin.len();
        let stop = start + readme[start..].find(&end).ok_or(format!("README.md lacks {end}"))?;
        if readme[start..stop] != content {
            readme.replace_range(start..stop, &content);
            stale.push(name);
        }
    }
    if stale.is_empty() {
        return Ok(());
    }
    if update {
        std::fs::write(&path, readme).map_err(|e| format!("cannot write README.md: {e}"))?;
        eprintln!("xtask: updated the README's {} block(s)", stale.join(" and "));
    } else {
        eprintln!(
            "xtask: warning: the README's {} block(s) are out of date; run `cargo xtask readme`",
            stale.join(" and ")
        );
    }
    Ok(())
}

fn test() -> Result<()> {
    let fmu = fmu()?;
    let venv = python::ensure_venv()?;
    run(Command::new("cargo").args(["test", "--workspace"]).env("IEHA_FMU", &fmu))?;
    // tests/python includes the monopod and libcosim tests (test_monopod*.py), which find the
    // second FMU through MONOPOD_FMU.
    run(Command::new(venv.python())
        .args(["-m", "pytest", "-q", "tests/python"])
        .env("IEHA_FMU", &fmu)
        .env("MONOPOD_FMU", root().join("target/fmu/monopod.fmu")))?;
    if std::env::var_os("IEHA_SKIP_MEMCHECK").is_some_and(|v| v == "1") {
        eprintln!("xtask: IEHA_SKIP_MEMCHECK=1: memcheck skipped");
    } else {
        memcheck::run(&fmu)?;
    }
    eprintln!("xtask: all tests passed");
    Ok(())
}

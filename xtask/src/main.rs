//! Builds, packages and checks the IEHA FMU. It only builds, packages and checks: the
//! model and the FMI layer live in the `ieha` crate, the variables in modelDescription.xml.
//! The commands are in [`USAGE`]; each checks its system prerequisites first ([`system`]).

mod bench;
mod c_host;
mod check;
#[cfg(test)]
mod fixtures;
mod instructions;
mod memcheck;
mod merge;
mod monopod;
mod package;
mod platform;
mod python;
mod ssp;
mod ssv;
mod system;

use platform::BuildTarget;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use system::Need;

pub type Result<T> = std::result::Result<T, String>;

const USAGE: &str = "usage: cargo xtask <command>

commands:
  fmu            build and check target/fmu/ieha.fmu and target/fmu/monopod.fmu, run the step demo, and
                 pack the monopod system with both FMUs into target/fmu/monopod.ssp (SSP 1.0)
  fmu --target TRIPLE
                 build and check both FMUs for a Rust target (x86_64-pc-windows-msvc, x86_64-apple-darwin,
                 ...) into target/fmu/TRIPLE/, without Python: no XSD check, no demo
  fmu --merge A.fmu B.fmu... [-o OUT]
                 one FMU with the binaries of all (same model description and GUID); OUT defaults to A.fmu
  c-host         build the FMU if needed, compile examples/c-host/ieha_host.c and run it on the knee preset
  monopod        the hopping-monopod co-simulation (examples/monopod.py), plots into target/monopod/
  mujoco         the MuJoCo examples (examples/mujoco/: the monopod against the monopod FMU, the biped
                 knee), plots into target/mujoco/
  test           every Rust and Python test (with the floor FMU for the host benchmark's smoke run; a
                 pytest skip not listed in tests/python/skip_policy.py fails), then memcheck
                 (IEHA_SKIP_MEMCHECK=1 skips it)
  memcheck       the C-ABI attack tests and the fmpy tests under valgrind
  bench          run the benchmarks, print the table, write target/bench/results.csv
  bench --quick  the headline rows in about a minute, into target/bench/quick/results.csv
  bench --instructions [ARGS]
                 instruction counts of the stepping under callgrind (gungraun; ARGS go to it)
  plots [--update-docs]
                 the figures of the physics checks, from the FMU and the pump bench, into
                 target/plots/; --update-docs copies them over the committed ones in docs/
  check [FMU]    check an FMU (default target/fmu/ieha.fmu): layout, licenses, symbols, schema
  docs           rewrite docs/variables.md from modelDescription.xml (build.rs generates it)
  help           print this text
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let result = match args[..] {
        ["help" | "--help" | "-h"] => {
            print!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        ["fmu"] => system::ensure(&[Need::Cc, Need::Python]).and_then(|()| fmu()).map(|_| ()),
        ["fmu", "--target", triple] => fmu_for(triple),
        ["fmu", "--merge", ref rest @ ..] => merge::command(rest),
        ["c-host"] => c_host(),
        ["monopod"] => monopod_example(),
        ["mujoco"] => mujoco_examples(),
        ["test"] => test(),
        ["memcheck"] => memcheck::memcheck(),
        ["bench"] => bench::bench(),
        ["bench", "--quick"] => bench::quick(),
        ["bench", "--instructions", ref rest @ ..] => instructions::instructions(rest),
        ["plots"] => plots(false),
        ["plots", "--update-docs"] => plots(true),
        ["check"] => system::ensure(&[Need::Python]).and_then(|()| check::fmu(&root().join("target/fmu/ieha.fmu"))),
        ["check", path] => system::ensure(&[Need::Python]).and_then(|()| check::fmu(Path::new(path))),
        ["docs"] => docs(),
        _ => {
            eprint!("{USAGE}");
            return ExitCode::from(2);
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

/// The cargo that runs the xtask.
pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// A command as a shell would take it, for the messages.
fn shown(cmd: &Command) -> String {
    let quote = |s: &std::ffi::OsStr| {
        let s = s.to_string_lossy();
        if s.is_empty() || s.contains([' ', '"', '\'']) { format!("'{s}'") } else { s.into_owned() }
    };
    let envs = cmd.get_envs().filter_map(|(k, v)| Some(format!("{}={}", k.to_string_lossy(), quote(v?))));
    let words = std::iter::once(cmd.get_program()).chain(cmd.get_args()).map(quote);
    envs.chain(words).collect::<Vec<_>>().join(" ")
}

/// Runs a command from the workspace root (unless it has its own directory), its output on
/// the terminal; fails on a non-zero exit, naming the command.
pub fn run(cmd: &mut Command) -> Result<()> {
    if cmd.get_current_dir().is_none() {
        cmd.current_dir(root());
    }
    eprintln!("xtask: running {}", shown(cmd));
    let status = cmd.status().map_err(|e| format!("cannot start `{}`: {e}", shown(cmd)))?;
    if status.success() { Ok(()) } else { Err(format!("`{}` failed ({status})", shown(cmd))) }
}

/// Runs cargo with `args` and `--message-format=json-render-diagnostics`: its progress,
/// warnings and errors go to the terminal, its JSON messages (on stdout) are returned.
pub fn cargo_json(args: &[&str]) -> Result<Vec<serde_json::Value>> {
    let mut cmd = Command::new(cargo());
    cmd.args(args).arg("--message-format=json-render-diagnostics").current_dir(root()).stdout(Stdio::piped());
    eprintln!("xtask: running {}", shown(&cmd));
    let mut child = cmd.spawn().map_err(|e| format!("cannot start `{}`: {e}", shown(&cmd)))?;
    let stdout = child.stdout.take().expect("piped");
    let messages =
        BufReader::new(stdout).lines().map_while(|l| l.ok()).filter_map(|l| serde_json::from_str(&l).ok()).collect();
    let status = child.wait().map_err(|e| format!("`{}`: {e}", shown(&cmd)))?;
    if status.success() { Ok(messages) } else { Err(format!("`{}` failed ({status})", shown(&cmd))) }
}

/// The two FMUs of `cargo xtask fmu`.
pub struct Fmus {
    pub ieha: PathBuf,
    pub monopod: PathBuf,
}

/// The FMUs first, with the checks that need Rust alone; then the Python side: the schema
/// check, the step demo, and the demo's plot added to the IEHA FMU's documentation; last the
/// monopod system's .ssp, which packs the finished FMUs.
fn fmu() -> Result<Fmus> {
    let host = BuildTarget::host()?;
    let build = package::build_release(&host)?;
    warn_if_docs_stale(&build);
    let ieha = root().join("target/fmu/ieha.fmu");
    package::write_fmu(&build, &ieha)?;
    let ieha3 = root().join("target/fmu/ieha-fmi3.fmu");
    package::write_fmu3(&build, &ieha3)?;
    eprintln!("xtask: wrote {} and {}", ieha.display(), ieha3.display());
    let monopod = monopod::fmu(&host, &root().join("target/fmu"))?;

    let venv = python::ensure_venv("demo")?;
    check::schema(&[&ieha, &monopod], &venv)?;
    check::schema_of(&[&ieha3], &venv, "3.0")?;
    let plot = root().join("target/fmu/step_response.png");
    run(Command::new(venv.python()).arg("examples/step_demo.py").arg(&ieha).arg("--out").arg(&plot))?;
    package::add_plot(&ieha, &plot)?;
    eprintln!("xtask: wrote {} (with the demo's plot) and {}", ieha.display(), monopod.display());
    ssp::write(&root().join("target/fmu"))?;
    Ok(Fmus { ieha, monopod })
}

/// `cargo xtask fmu --target TRIPLE`: both FMUs built for `triple` into target/fmu/<triple>/,
/// with the checks that need Rust alone. The XSD check and the demo are left to a plain
/// `cargo xtask fmu`: they need Python (set up for Linux), and the demo a binary that loads here.
fn fmu_for(triple: &str) -> Result<()> {
    let target = BuildTarget::named(triple)?;
    let dir = root().join("target/fmu").join(triple);
    let build = package::build_release(&target)?;
    let ieha = dir.join("ieha.fmu");
    package::write_fmu(&build, &ieha)?;
    package::write_fmu3(&build, &dir.join("ieha-fmi3.fmu"))?;
    let monopod = monopod::fmu(&target, &dir)?;
    eprintln!("xtask: wrote {} and {} for {}", ieha.display(), monopod.display(), target.platform.folder);
    Ok(())
}

/// `cargo xtask c-host`: the C host of examples/c-host on the packaged FMU, no Python.
fn c_host() -> Result<()> {
    system::ensure(&[Need::Cc])?;
    let build = package::build_release(&BuildTarget::host()?)?;
    let fmu = root().join("target/fmu/ieha.fmu");
    if package::up_to_date(&fmu, &build) {
        eprintln!("xtask: {} is up to date", fmu.display());
    } else {
        package::write_fmu(&build, &fmu)?;
        eprintln!("xtask: wrote {}", fmu.display());
    }
    let headers = c_host::fmi2_headers(&c_host::cargo_metadata(&cargo(), &root())?)?;
    let dir = root().join("target/c-host");
    let extracted = dir.join("fmu");
    c_host::extract(&fmu, &extracted)?;
    let host = dir.join("ieha_host");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    run(&mut c_host::compile(&cc, &headers, &root().join(c_host::SOURCE), &host, false))?;
    run(Command::new(&host).arg(&extracted).args(c_host::knee_preset(&root())?).current_dir(&dir))
}

/// The full monopod example: both FMUs, then the three runs of examples/monopod.py.
fn monopod_example() -> Result<()> {
    system::ensure(&[Need::Cc, Need::Python])?;
    let fmus = fmu()?;
    let venv = python::ensure_venv("demo")?;
    run(Command::new(venv.python())
        .arg("examples/monopod.py")
        .arg("--ieha")
        .arg(&fmus.ieha)
        .arg("--monopod")
        .arg(&fmus.monopod)
        .arg("--out")
        .arg(root().join("target/monopod")))
}

/// The MuJoCo examples: both FMUs, the venv with MuJoCo, then the monopod (compared with the
/// monopod FMU's run) and the biped knee, their figures into target/mujoco/.
fn mujoco_examples() -> Result<()> {
    system::ensure(&[Need::Cc, Need::Python])?;
    let fmus = fmu()?;
    let venv = python::ensure_venv("mujoco")?;
    let out = root().join("target/mujoco");
    run(Command::new(venv.python())
        .arg("examples/mujoco/hop.py")
        .arg("--ieha")
        .arg(&fmus.ieha)
        .arg("--monopod")
        .arg(&fmus.monopod)
        .arg("--compare")
        .arg("--plot")
        .arg(&out))?;
    run(Command::new(venv.python())
        .arg("examples/mujoco/knee.py")
        .arg("--ieha")
        .arg(&fmus.ieha)
        .arg("--plot")
        .arg(&out))
}

/// The figures of the physics checks into target/plots/: the pump bench (tools/pump-bench,
/// the per-piston model held between two pressures) as CSV, then `examples/thesis_figures.py`
/// on the packaged FMU (`cargo xtask fmu` first if it is stale). `update_docs`: then copied
/// into docs/.
fn plots(update_docs: bool) -> Result<()> {
    system::ensure(&[Need::Cc, Need::Python])?;
    let build = package::build_release(&BuildTarget::host()?)?;
    let mut fmu = root().join("target/fmu/ieha.fmu");
    if !package::up_to_date(&fmu, &build) {
        fmu = self::fmu()?.ieha;
    }
    let venv = python::ensure_venv("demo")?;
    let dir = root().join("target/plots");
    let csv = dir.join("pump_bench.csv");
    run(Command::new(cargo()).args(["run", "--release", "-p", "pump-bench", "--"]).arg(&csv))?;
    run(Command::new(venv.python()).arg("examples/thesis_figures.py").arg(&fmu).arg(&csv).arg(&dir))?;
    if !update_docs {
        eprintln!(
            "xtask: the figures are in {}; `cargo xtask plots --update-docs` copies them into docs/",
            dir.display()
        );
        return Ok(());
    }
    let entries = std::fs::read_dir(&dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    for path in entries.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "png")) {
        let target = root().join("docs").join(path.file_name().expect("a file"));
        std::fs::copy(&path, &target)
            .map_err(|e| format!("cannot copy {} to {}: {e}", path.display(), target.display()))?;
        eprintln!("xtask: wrote {}", target.display());
    }
    Ok(())
}

/// build.rs' `variables.md`, the generated page of docs/variables.md.
fn generated_variables(build: &package::Build) -> Result<String> {
    let source = build.out_dir.join("variables.md");
    std::fs::read_to_string(&source).map_err(|e| format!("build.rs wrote no {} ({e})", source.display()))
}

/// `cargo xtask docs`: docs/variables.md rewritten from build.rs' page.
fn docs() -> Result<()> {
    system::ensure(&[Need::Cc])?;
    let build = package::build_release(&BuildTarget::host()?)?;
    let page = generated_variables(&build)?;
    let path = root().join("docs/variables.md");
    if std::fs::read_to_string(&path).ok().as_deref() == Some(page.as_str()) {
        eprintln!("xtask: {} is up to date", path.display());
        return Ok(());
    }
    std::fs::write(&path, page).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(())
}

/// A warning when docs/variables.md differs from build.rs' page.
fn warn_if_docs_stale(build: &package::Build) {
    let Ok(page) = generated_variables(build) else { return };
    if std::fs::read_to_string(root().join("docs/variables.md")).ok() != Some(page) {
        eprintln!("xtask: warning: docs/variables.md is out of date; run `cargo xtask docs`");
    }
}

fn test() -> Result<()> {
    let memcheck = std::env::var_os("IEHA_SKIP_MEMCHECK").is_none_or(|v| v != "1");
    let needs = [Need::Cc, Need::Python, Need::Libclang, Need::Valgrind];
    system::ensure(if memcheck { &needs } else { &needs[..3] })?;
    let fmus = fmu()?;
    // The floor FMU, so that the smoke run of benches/fmi_host.rs loads both FMUs, not one.
    let null = root().join("target/bench/fmu/null.fmu");
    bench::package_null_fmu(&null)?;
    let reference = reference_cdylib()?;
    let venv = python::ensure_venv("test")?;
    run(Command::new(cargo())
        .args(["test", "--workspace"])
        .env("IEHA_FMU", &fmus.ieha)
        .env("IEHA_BENCH_IEHA_FMU", &fmus.ieha)
        .env("IEHA_BENCH_NULL_FMU", &null))?;
    // tests/python includes the monopod and libcosim tests (test_monopod*.py), which find the
    // second FMU through MONOPOD_FMU. A skip that tests/python/skip_policy.py does not list
    // fails the run. test_scipy_reference.py loads the reference's cdylib.
    run(Command::new(venv.python())
        .args(["-m", "pytest", "-q", "tests/python"])
        .env("IEHA_FMU", &fmus.ieha)
        .env("MONOPOD_FMU", &fmus.monopod)
        .env("IEHA_REFERENCE_FFI", &reference))?;
    if memcheck {
        memcheck::run(&fmus.ieha, &venv)?;
    } else {
        eprintln!("xtask: IEHA_SKIP_MEMCHECK=1: memcheck skipped");
    }
    eprintln!("xtask: all tests passed");
    Ok(())
}

/// The release cdylib of references/reference_ffi (the model's equations for SciPy's Radau in
/// tests/python/test_scipy_reference.py), built, its path from cargo's JSON messages.
fn reference_cdylib() -> Result<PathBuf> {
    cargo_json(&["build", "--release", "-p", "ieha-reference-ffi"])?
        .iter()
        .filter(|msg| msg["reason"] == "compiler-artifact" && msg["target"]["name"] == "ieha_reference_ffi")
        .flat_map(|msg| msg["filenames"].as_array().cloned().unwrap_or_default())
        .filter_map(|f| f.as_str().map(PathBuf::from))
        .find(|f| f.to_string_lossy().ends_with(std::env::consts::DLL_SUFFIX))
        .ok_or_else(|| "cargo did not report the cdylib of ieha-reference-ffi".into())
}

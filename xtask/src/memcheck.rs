//! `cargo xtask memcheck`: the C-ABI attack tests and the fmpy tests under valgrind's
//! memcheck, on the packaged FMU.
//!
//! 1. `tests/c_abi/` (one test binary, a module per subject), built with
//!    `cargo test --release --test c_abi --no-run`, run as
//!
//!        IEHA_FMU=target/fmu/ieha.fmu IEHA_FUZZ_CALLS=20000 \
//!        valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite \
//!                 --track-origins=no --trace-children=no --xml=yes --xml-file=... \
//!                 target/release/deps/c_abi-<hash> --test-threads=1 --nocapture
//!
//!    Every error counts (the harness is ours too). The one test that starts a second
//!    process (a serialized state restored there) runs that process natively. Then
//!    `tests/fmu_import.rs` (rust-fmi's importer, which loads and unloads the library per
//!    test) the same way.
//! 2. pytest on the fmpy tests (all but a few, see [`PYTEST_ARGS`]), under the same valgrind
//!    options (without --error-exitcode) and `PYTHONMALLOC=malloc`. CPython and the
//!    extension modules it loads have reports of their own, so only the errors and definite
//!    leaks with a stack frame in one of the FMUs' binaries ([`OUR_BINARIES`]:
//!    `binaries/linux64/ieha.so` and the monopod's `monopod.so`, on the same FMI layer
//!    `fmi_export::fmi2`, which fmpy loads with ctypes) count; the rest is printed as a number.
//!
//! Fails on any counted error, any counted definite leak, or a failing test. The XML reports
//! stay in target/memcheck/.

use crate::python::{self, Venv};
use crate::system::{self, Need};
use crate::{Result, cargo_json, root};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Random calls of the attack test under valgrind (natively it makes 100 000).
const FUZZ_CALLS: &str = "20000";

/// The fmpy tests run under valgrind: all of them (the state machines, FMU states, stepping,
/// logging, the detailed models, Model Exchange with CVODE, the physics checks, the presets,
/// the schema, the monopod FMU alone and co-simulated with the IEHA), but the one that flips
/// every bit of a serialized state through fmpy: under valgrind it alone takes five minutes,
/// and tests/c_abi/ flips every bit through the C ABI under valgrind too. The libcosim
/// tests are left out as well: libcosim brings its own threads and its own reports, and it
/// calls the FMUs through the same C functions as fmpy. So are the monopod's 3 s runs that
/// pin the docs' energies (the other monopod tests make the same calls; 70 s under
/// valgrind), and the SciPy comparison: its FMU runs are the physics tests' calls, and its
/// Radau integrations (SciPy through ctypes, on the reference's cdylib, which is not an FMU)
/// would take minutes under valgrind. The MuJoCo examples' tests are left out too: MuJoCo's
/// library is not ours, and its FMU calls (kinematic steps, FMU states, output derivatives)
/// are those of the stepping, state and derivative tests. So are the FMI 3.0 Model Exchange
/// runs of the detailed models against Co-Simulation (`test_cvode_on_*`: tens of thousands of
/// derivative calls each, minutes under valgrind), whose calls the short tests of the same file
/// make: the state arrays, their derivatives, the time events, the directional derivatives.
const PYTEST_ARGS: &[&str] = &[
    "tests/python",
    "-k",
    "not test_every_single_bit_flip_is_refused and not test_the_push_costs_the_shaft_what_the_docs_say \
     and not test_cvode_on_the",
    "--ignore=tests/python/test_libcosim.py",
    "--ignore=tests/python/test_libcosim_monopod.py",
    "--ignore=tests/python/test_scipy_reference.py",
    "--ignore=tests/python/test_mujoco.py",
    "--ignore=tests/python/test_mujoco_knee.py",
];

/// The binaries whose frames make a report of the fmpy run count.
/// Counted from the XML, not by `--error-exitcode` and a suppression file: suppressions cannot say "unless a frame
/// is ours", and `... obj:*/libpython3*` also hides our errors (CPython is below every ctypes call).
const OUR_BINARIES: &[&str] = &["ieha.so", "monopod.so"];

/// The options of both runs.
const VALGRIND: &[&str] = &[
    "--leak-check=full",
    "--errors-for-leak-kinds=definite",
    "--track-origins=no",
    "--trace-children=no",
    "--xml=yes",
];

/// What a valgrind XML report holds: distinct errors by kind, definite leaks.
#[derive(Debug, Default)]
struct Report {
    /// Distinct errors (valgrind's `<unique>`), by kind, leaks excluded.
    errors: BTreeMap<String, usize>,
    definite_leaks: usize,
    definite_bytes: u64,
}

impl Report {
    fn error_count(&self) -> usize {
        self.errors.values().sum()
    }

    fn count(&self, kind: &str) -> usize {
        self.errors.get(kind).copied().unwrap_or(0)
    }

    fn describe(&self) -> String {
        let others: usize = self
            .errors
            .iter()
            .filter(|(k, _)| !matches!(k.as_str(), "InvalidRead" | "InvalidWrite"))
            .map(|e| e.1)
            .sum();
        format!(
            "{} invalid reads, {} invalid writes, {others} other errors {:?}, {} definite leaks ({} bytes)",
            self.count("InvalidRead"),
            self.count("InvalidWrite"),
            self.errors
                .iter()
                .filter(|(k, _)| !matches!(k.as_str(), "InvalidRead" | "InvalidWrite"))
                .collect::<Vec<_>>(),
            self.definite_leaks,
            self.definite_bytes
        )
    }

    /// Adds the errors of one XML report; with names in `only`, just those whose stacks name
    /// one of them. Returns how many it skipped.
    fn add(&mut self, xml: &str, only: &[&str]) -> usize {
        let mut skipped = 0;
        for block in xml.split("<error>").skip(1) {
            let block = block.split("</error>").next().unwrap_or(block);
            if !only.is_empty() && !only.iter().any(|obj| block.contains(obj)) {
                skipped += 1;
                continue;
            }
            let kind = between(block, "<kind>", "</kind>").unwrap_or("?");
            match kind {
                "Leak_DefinitelyLost" => {
                    self.definite_leaks += 1;
                    self.definite_bytes += between(block, "<leakedbytes>", "</leakedbytes>")
                        .and_then(|b| b.trim().parse::<u64>().ok())
                        .unwrap_or(0);
                }
                k if k.starts_with("Leak_") => {} // possibly lost, still reachable: not errors
                k => *self.errors.entry(k.to_string()).or_default() += 1,
            }
        }
        skipped
    }
}

fn between<'a>(text: &'a str, open: &str, close: &str) -> Option<&'a str> {
    let start = text.find(open)? + open.len();
    Some(&text[start..start + text[start..].find(close)?])
}

/// Builds the FMU, then runs both parts; fails unless both are clean.
pub fn memcheck() -> Result<()> {
    system::ensure(&[Need::Cc, Need::Python, Need::Libclang, Need::Valgrind])?;
    let fmus = crate::fmu()?;
    let venv = python::ensure_venv("test")?;
    run(&fmus.ieha, &venv)
}

/// Both parts on an already packaged FMU, with the test environment.
pub fn run(fmu: &Path, venv: &Venv) -> Result<()> {
    let out = root().join("target/memcheck");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let started = Instant::now();
    let (c_abi, calls) = attack_tests(fmu, &out)?;
    let importer = importer_tests(fmu, &out)?;
    let (python, not_ours) = fmpy_tests(fmu, venv, &out)?;

    eprintln!("xtask: memcheck summary (valgrind, reports in {}):", out.display());
    eprintln!("xtask:   tests/c_abi, random calls: {}", calls.as_deref().unwrap_or("?"));
    eprintln!("xtask:   tests/c_abi: {}; {:.0} s", c_abi.report.describe(), c_abi.time.as_secs_f64());
    eprintln!("xtask:   tests/fmu_import.rs: {}; {:.0} s", importer.report.describe(), importer.time.as_secs_f64());
    eprintln!(
        "xtask:   fmpy tests, errors involving {}: {}; {not_ours} reports of CPython and its \
         modules not counted; {:.0} s",
        OUR_BINARIES.join(" or "),
        python.report.describe(),
        python.time.as_secs_f64()
    );
    let problems = problems(&c_abi, calls.is_some(), &importer, &python);
    if problems.is_empty() {
        eprintln!("xtask: memcheck clean in {:.0} s", started.elapsed().as_secs_f64());
        Ok(())
    } else {
        Err(format!("memcheck: {}", problems.join("; ")))
    }
}

/// One test run under valgrind: its exit, its counted reports, its time.
struct Run {
    status: ExitStatus,
    report: Report,
    time: Duration,
}

/// Part 1: the attack tests (their build included in the time); also the random calls
/// their summary line reports.
fn attack_tests(fmu: &Path, out: &Path) -> Result<(Run, Option<String>)> {
    let started = Instant::now();
    let exe = rust_test_binary("c_abi")?;
    let (mut run, lines) = rust_tests(&exe, "c_abi.", fmu, out, &[("IEHA_FUZZ_CALLS", FUZZ_CALLS)])?;
    run.time = started.elapsed();
    // The test's own summary line says how many random calls it made.
    let calls = lines.iter().find_map(|line| {
        line.strip_prefix("random calls: ")
            .filter(|count| count.as_bytes().first().is_some_and(u8::is_ascii_digit))
            .map(str::to_string)
    });
    Ok((run, calls))
}

/// Part 1b: rust-fmi's importer on the packaged FMU (`tests/fmu_import.rs`: it loads and
/// unloads the library once per test, and runs instances on two threads).
fn importer_tests(fmu: &Path, out: &Path) -> Result<Run> {
    let started = Instant::now();
    let exe = rust_test_binary("fmu_import")?;
    let (mut run, _) = rust_tests(&exe, "fmu_import.", fmu, out, &[])?;
    run.time = started.elapsed();
    Ok(run)
}

/// A Rust test binary under valgrind on the FMU, one test at a time, every report counted
/// (the harness is ours too); its stderr lines, echoed.
fn rust_tests(exe: &Path, prefix: &str, fmu: &Path, out: &Path, env: &[(&str, &str)]) -> Result<(Run, Vec<String>)> {
    let started = Instant::now();
    let mut cmd = Command::new("valgrind");
    cmd.arg("--error-exitcode=1")
        .args(VALGRIND)
        .arg(format!("--xml-file={}", out.join(format!("{prefix}%p.xml")).display()))
        .arg(exe)
        .args(["--test-threads=1", "--nocapture"])
        .env("IEHA_FMU", fmu)
        .envs(env.iter().copied())
        .current_dir(root())
        .stderr(Stdio::piped());
    eprintln!("xtask: running {cmd:?}");
    let mut child = cmd.spawn().map_err(|e| format!("cannot start valgrind: {e}"))?;
    let mut lines = Vec::new();
    for line in BufReader::new(child.stderr.take().expect("piped")).lines().map_while(|l| l.ok()) {
        eprintln!("{line}");
        lines.push(line);
    }
    let status = child.wait().map_err(|e| format!("valgrind: {e}"))?;
    let mut report = Report::default();
    for xml in reports(out, prefix)? {
        report.add(&xml, &[]);
    }
    Ok((Run { status, report, time: started.elapsed() }, lines))
}

/// Part 2: the fmpy tests, counting only the reports that involve [`OUR_BINARIES`]; also how
/// many reports it left out.
fn fmpy_tests(fmu: &Path, venv: &Venv, out: &Path) -> Result<(Run, usize)> {
    let started = Instant::now();
    let mut cmd = Command::new("valgrind");
    cmd.args(VALGRIND)
        .arg(format!("--xml-file={}", out.join("python.%p.xml").display()))
        .arg(venv.python())
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .args(PYTEST_ARGS)
        .env("IEHA_FMU", fmu)
        .env("PYTHONMALLOC", "malloc")
        .current_dir(root());
    eprintln!("xtask: running {cmd:?}");
    let status = cmd.status().map_err(|e| format!("cannot start valgrind: {e}"))?;
    let time = started.elapsed();
    let mut report = Report::default();
    let mut not_ours = 0;
    for xml in reports(out, "python.")? {
        not_ours += report.add(&xml, OUR_BINARIES);
    }
    Ok((Run { status, report, time }, not_ours))
}

/// What fails the memcheck: a failing run, a missing random-calls line, a counted error or
/// definite leak.
fn problems(c_abi: &Run, calls_reported: bool, importer: &Run, python: &Run) -> Vec<String> {
    let mut problems = Vec::new();
    if !calls_reported {
        problems.push("the random test did not report its calls".to_string());
    }
    for (run, what) in [(c_abi, "the attack tests"), (importer, "the importer tests"), (python, "the fmpy tests")] {
        if !run.status.success() {
            problems.push(format!("{what} under valgrind exited with {}", run.status));
        }
        if run.report.error_count() + run.report.definite_leaks > 0 {
            problems.push(format!("{what}: {}", run.report.describe()));
        }
    }
    problems
}

/// The release build of the test target `name` (tests/NAME), from cargo's JSON messages.
fn rust_test_binary(name: &str) -> Result<PathBuf> {
    cargo_json(&["test", "--release", "--test", name, "--no-run"])?
        .iter()
        .filter(|msg| msg["reason"] == "compiler-artifact" && msg["target"]["name"] == name)
        .find_map(|msg| msg["executable"].as_str().map(PathBuf::from))
        .ok_or_else(|| format!("cargo did not report the {name} test executable"))
}

/// The XML reports in `dir` whose names start with `prefix` (one per process).
fn reports(dir: &Path, prefix: &str) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?.flatten() {
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            out.push(std::fs::read_to_string(entry.path()).map_err(|e| format!("{}: {e}", entry.path().display()))?);
        }
    }
    if out.is_empty() {
        return Err(format!("valgrind wrote no {prefix}*.xml report in {}", dir.display()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = "<valgrindoutput>\
        <error><unique>0x1</unique><kind>InvalidRead</kind><stack><frame><obj>/tmp/x/binaries/linux64/ieha.so</obj></frame></stack></error>\
        <error><unique>0x2</unique><kind>UninitCondition</kind><stack><frame><obj>/usr/lib/libpython3.so</obj></frame></stack></error>\
        <error><unique>0x3</unique><kind>Leak_DefinitelyLost</kind><xwhat><leakedbytes>48</leakedbytes></xwhat>\
        <stack><frame><obj>/tmp/x/binaries/linux64/ieha.so</obj></frame></stack></error>\
        <error><unique>0x4</unique><kind>Leak_PossiblyLost</kind><stack><frame><obj>ieha.so</obj></frame></stack></error>\
        </valgrindoutput>";

    #[test]
    fn reports_count_kinds_and_filter_by_object() {
        let mut all = Report::default();
        assert_eq!(all.add(XML, &[]), 0);
        assert_eq!((all.count("InvalidRead"), all.count("UninitCondition"), all.error_count()), (1, 1, 2));
        assert_eq!((all.definite_leaks, all.definite_bytes), (1, 48));
        let mut ours = Report::default();
        assert_eq!(ours.add(XML, &["ieha.so"]), 1);
        assert_eq!((ours.error_count(), ours.definite_leaks), (1, 1));
        let mut other = Report::default();
        assert_eq!(other.add(XML, &["monopod.so", "libpython3.so"]), 3);
        assert_eq!((other.count("UninitCondition"), other.error_count()), (1, 1));
    }
}

//! `cargo xtask bench`: builds and packages what the benchmarks need, runs them all, prints
//! one table and writes it to target/bench/results.csv.
//!
//! 1. the IEHA FMU (target/bench/fmu/ieha.fmu, the checks of `cargo xtask fmu`) and the
//!    floor FMU (fmus/null, packaged with its hand-written modelDescription.xml through the
//!    same checks; target/bench/fmu/null.fmu);
//! 2. the experiments (`cargo bench --bench work_precision -- --cases`), and the reference
//!    (references/cvode.py: fmpy's CVODE on the Model Exchange interface) if the FMU has
//!    Model Exchange; otherwise the benchmark falls back to its own RK4 and says so. The
//!    per-piston model's reference: references/radau_pistons.py (SciPy's Radau on the
//!    model's equations through the cdylib of references/reference_ffi); if it fails, the
//!    piston rows compare against our own solver at a tighter tolerance and say so;
//! 3. the benchmark targets: work_precision, fmi_host (dlopen host: overhead, real time,
//!    memory), benches/fmpy_overhead.py, and the criterion micro-benchmarks (short
//!    measurement times; their medians go into the table).
//!
//! The results stay in target/bench (parts/*.csv per target, work_precision.csv with every
//! counter, reference/, criterion/). Nothing here asserts a timing.

use crate::platform::BuildTarget;
use crate::python::{self, Venv};
use crate::system::{self, Need};
use crate::{Result, check, package, root, run};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Criterion settings for `cargo xtask bench`: enough for stable medians, short enough
/// for the whole command to stay within a few minutes.
const CRITERION_ARGS: [&str; 5] = ["--warm-up-time", "0.5", "--measurement-time", "2", "--noplot"];

pub fn bench() -> Result<()> {
    let started = Instant::now();
    system::ensure(&[Need::Cc, Need::Python, Need::Libclang])?;
    let out = root().join("target/bench");
    for stale in ["parts", "reference", "criterion"] {
        let _ = std::fs::remove_dir_all(out.join(stale));
    }
    let fmu_dir = out.join("fmu");
    std::fs::create_dir_all(&fmu_dir).map_err(|e| format!("cannot create {}: {e}", fmu_dir.display()))?;
    let load_at_start = load_average();

    let fmus = package_fmus(&fmu_dir)?;
    let venv = python::ensure_venv("bench")?;
    check::schema(&[&fmus.ieha, &fmus.null], &venv)?;
    // Every benchmark target built before anything is timed.
    run(cargo_bench(&out).args(["--bench", "work_precision", "--bench", "fmi_host", "--bench", "micro", "--no-run"]))?;
    references(&out, &fmus, &venv)?;
    run_benchmarks(&out, &fmus, &venv)?;

    let mut rows = table_rows(&out, &["work_precision", "fmi_host", "fmpy"], load_at_start, fmus.model_exchange)?;
    rows.extend(criterion_rows(&out.join("criterion"))?);
    finish(&out, rows, "cargo xtask bench", started, "detail: target/bench/work_precision.csv, target/bench/parts/")
}

/// The last row (the load and the time `command` took), then results.csv in `out` and the
/// printed table.
fn finish(out: &Path, mut rows: Vec<Vec<String>>, command: &str, started: Instant, detail: &str) -> Result<()> {
    let took = format!("{command} took {:.0} s", started.elapsed().as_secs_f64());
    rows.push(machine_row("load average at the end", &load_average(), "", "", &took));
    let csv_path = out.join("results.csv");
    write_csv(&csv_path, &rows)?;
    print_table(&rows);
    eprintln!("xtask: wrote {} ({detail})", csv_path.display());
    Ok(())
}

/// The FMUs the benchmarks time.
struct Packaged {
    ieha: PathBuf,
    null: PathBuf,
    /// The IEHA FMU declares Model Exchange, which the CVODE reference needs.
    model_exchange: bool,
}

/// Step 1: the IEHA FMU and the floor FMU, into `dir`.
fn package_fmus(dir: &Path) -> Result<Packaged> {
    let build = package::build_release(&BuildTarget::host()?)?;
    let ieha = dir.join("ieha.fmu");
    package::write_fmu(&build, &ieha)?;
    let model_exchange = check::read_entry(&ieha, "modelDescription.xml")?.contains("<ModelExchange");
    let null = dir.join("null.fmu");
    package_null_fmu(&null)?;
    eprintln!("xtask: packaged {} and {}", ieha.display(), null.display());
    Ok(Packaged { ieha, null, model_exchange })
}

/// Step 2: the experiments and the independent references, into target/bench/reference; a
/// reference that cannot run leaves a status file saying why, and its rows fall back.
fn references(out: &Path, fmus: &Packaged, venv: &Venv) -> Result<()> {
    let cases = out.join("cases.csv");
    run(cargo_bench(out).args(["--bench", "work_precision", "--", "--cases"]).arg(&cases))?;
    let reference_dir = out.join("reference");
    std::fs::create_dir_all(&reference_dir).map_err(|e| format!("{e}"))?;
    let status = if fmus.model_exchange {
        let result =
            run(Command::new(venv.python()).arg("references/cvode.py").arg(&fmus.ieha).arg(&cases).arg(&reference_dir));
        match result {
            Ok(()) => None,
            Err(e) => Some(format!("references/cvode.py failed: {e}")),
        }
    } else {
        Some("the FMU declares no ModelExchange interface".to_string())
    };
    if let Some(why) = &status {
        eprintln!("xtask: warning: no CVODE reference ({why}); the work-precision part falls back to its own RK4");
        std::fs::write(reference_dir.join("cvode_status.txt"), why).map_err(|e| format!("{e}"))?;
    }

    // The per-piston model's reference (Model Exchange cannot carry it): SciPy's Radau.
    if let Err(why) = piston_reference(&reference_dir, venv) {
        eprintln!("xtask: warning: no SciPy reference for the per-piston model ({why}); its rows fall back");
        std::fs::write(reference_dir.join("pistons_status.txt"), why).map_err(|e| format!("{e}"))?;
    }
    Ok(())
}

/// Step 3: the benchmarks, one after the other (never two timings at once).
fn run_benchmarks(out: &Path, fmus: &Packaged, venv: &Venv) -> Result<()> {
    run(cargo_bench(out).args(["--bench", "work_precision"]))?;
    run(cargo_bench(out)
        .args(["--bench", "fmi_host"])
        .env("IEHA_BENCH_IEHA_FMU", &fmus.ieha)
        .env("IEHA_BENCH_NULL_FMU", &fmus.null))?;
    run(Command::new(venv.python())
        .arg("benches/fmpy_overhead.py")
        .arg(&fmus.ieha)
        .arg(&fmus.null)
        .arg(out.join("parts/fmpy.csv")))?;
    run(cargo_bench(out)
        .args(["--bench", "micro", "--"])
        .args(CRITERION_ARGS)
        .env("CRITERION_HOME", out.join("criterion")))
}

/// `cargo xtask bench --quick`: the headline rows in about a minute once built, into
/// target/bench/quick/: the default configuration on the Fig. 2.9 step, the held sine and 20
/// pistons (`work_precision -- --quick`), the real-time factors and the layer's cost
/// (`fmi_host -- --quick`, a few repetitions); against the references of the last full run
/// where they are (target/bench/reference), else as the rows say. No Python, no memory, no
/// criterion, no fmpy.
pub fn quick() -> Result<()> {
    let started = Instant::now();
    system::ensure(&[Need::Cc])?;
    let out = root().join("target/bench/quick");
    let _ = std::fs::remove_dir_all(out.join("parts"));
    let fmu_dir = out.join("fmu");
    std::fs::create_dir_all(&fmu_dir).map_err(|e| format!("cannot create {}: {e}", fmu_dir.display()))?;
    let load_at_start = load_average();
    let fmus = package_fmus(&fmu_dir)?;
    run(cargo_bench(&out).args(["--bench", "work_precision", "--bench", "fmi_host", "--no-run"]))?;
    let references = root().join("target/bench/reference");
    run(cargo_bench(&out)
        .args(["--bench", "work_precision", "--", "--quick"])
        .env("IEHA_BENCH_REFERENCE", &references))?;
    run(cargo_bench(&out)
        .args(["--bench", "fmi_host", "--", "--quick"])
        .env("IEHA_BENCH_IEHA_FMU", &fmus.ieha)
        .env("IEHA_BENCH_NULL_FMU", &fmus.null))?;
    let rows = table_rows(&out, &["work_precision", "fmi_host"], load_at_start, fmus.model_exchange)?;
    finish(&out, rows, "cargo xtask bench --quick", started, "the whole bench: cargo xtask bench")
}

/// The machine's rows, then the rows of the `parts` by section.
fn table_rows(out: &Path, parts: &[&str], load_at_start: String, model_exchange: bool) -> Result<Vec<Vec<String>>> {
    let mut rows = machine_rows(load_at_start, model_exchange)?;
    let mut read = Vec::new();
    for part in parts {
        read.extend(read_part(&out.join("parts").join(format!("{part}.csv")))?);
    }
    let parts = read;
    let order = ["reference", "work-precision", "realtime", "fmi-overhead", "memory", "pistons"];
    for section in order {
        rows.extend(parts.iter().filter(|r| r[0] == section).cloned());
    }
    rows.extend(parts.iter().filter(|r| !order.contains(&r[0].as_str())).cloned());
    Ok(rows)
}

/// references/radau_pistons.py on the release cdylib of references/reference_ffi, into `dir`
/// (pistons_<N>.csv for N = 10, 20, 40, pistons_timing.csv).
fn piston_reference(dir: &Path, venv: &Venv) -> Result<()> {
    let (library, _) = package::build_cdylib("ieha-reference-ffi", "ieha_reference_ffi", &BuildTarget::host()?)?;
    run(Command::new(venv.python()).arg("references/radau_pistons.py").arg(&library).arg(dir))
        .map_err(|e| format!("references/radau_pistons.py failed: {e}"))
}

fn cargo_bench(out: &Path) -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["bench", "--package", "ieha"]).env("IEHA_BENCH_OUT", out);
    cmd
}

/// The floor FMU: fmus/null's cdylib and its hand-written model description, whose GUID
/// must be NullFmu::GUID in src/lib.rs, packaged like every small FMU here.
pub fn package_null_fmu(path: &Path) -> Result<()> {
    let crate_dir = root().join("fmus/null");
    let host = BuildTarget::host()?;
    let (library, _) = package::build_cdylib("null-fmu", "null", &host)?;
    let source = std::fs::read_to_string(crate_dir.join("modelDescription.xml")).map_err(|e| format!("{e}"))?;
    let guid = source
        .split("guid=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .ok_or("fmus/null/modelDescription.xml has no guid")?;
    let lib_rs = std::fs::read_to_string(crate_dir.join("src/lib.rs")).map_err(|e| format!("{e}"))?;
    if !lib_rs.contains(&format!("const GUID: &'static str = \"{guid}\";")) {
        return Err(format!("fmus/null: the GUID {guid} of modelDescription.xml is not NullFmu::GUID in src/lib.rs"));
    }
    let documentation = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>null</title></head><body>\
        <p>The importer's floor of <code>cargo xtask bench</code>: an FMI 2.0 Co-Simulation FMU on the \
        IEHA's FMI layer, with ten constant Real outputs and an fmi2DoStep that does no work.</p></body></html>\n";
    package::write_small_fmu(source, &library, host.platform, documentation, path)
}

// ---------------------------------------------------------------------------------------------
// The table: the columns of benches/common/mod.rs (HEADER).

const HEADER: [&str; 12] = [
    "section",
    "case",
    "configuration",
    "value",
    "unit",
    "E_err_1ms_pctX",
    "E_err_0.1ms_pctX",
    "rod_end_rel",
    "flow_last50ms_rel",
    "p_cyl_err_pct_range",
    "target",
    "note",
];

fn row(fields: &[&str]) -> Vec<String> {
    fields.iter().map(|s| s.to_string()).collect()
}

/// A row of the section `machine`, the accuracy columns empty.
fn machine_row(case: &str, configuration: &str, value: &str, unit: &str, note: &str) -> Vec<String> {
    row(&["machine", case, configuration, value, unit, "", "", "", "", "", "", note])
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn command_output(program: &str, args: &[&str]) -> String {
    Command::new(program)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "?".into())
}

fn machine_rows(load_at_start: String, model_exchange: bool) -> Result<Vec<Vec<String>>> {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, v)| v.trim().to_string()))
        .unwrap_or_else(|| "?".into());
    let logical = cpuinfo.lines().filter(|l| l.starts_with("processor")).count();
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
    let rustc = command_output("rustc", &["--version"]);
    let commit = command_output("git", &["-C", &root().to_string_lossy(), "rev-parse", "--short", "HEAD"]);
    let dirty = !command_output("git", &["-C", &root().to_string_lossy(), "status", "--porcelain"]).is_empty();
    let reference = if model_exchange {
        "fmpy CVODE on Model Exchange, rtol 1e-10 (unless a reference row says FALLBACK); per-piston rows: SciPy Radau rtol 1e-8 (unless their note says otherwise)"
    } else {
        "FALLBACK: own RK4 at 2.5e-8 s (the FMU has no Model Exchange)"
    };
    let text = |case: &str, note: &str| machine_row(case, "", "", "", note);
    let cores_note = format!("{logical} logical in /proc/cpuinfo; timings pinned to one core");
    Ok(vec![
        text("cpu", &cpu),
        machine_row("cores", "", &cores.to_string(), "usable", &cores_note),
        text("rustc", &rustc),
        text("date (UTC)", &now),
        text("commit", &format!("{commit}{}", if dirty { " + uncommitted changes" } else { "" })),
        text("load average at the start", &load_at_start),
        text("reference", reference),
    ])
}

/// The rows of one part file (a missing part is an error: its target did not run).
fn read_part(path: &Path) -> Result<Vec<Vec<String>>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = parse_csv(&text).into_iter();
    let header = lines.next().ok_or_else(|| format!("{} is empty", path.display()))?;
    if header != HEADER {
        return Err(format!("{}: unexpected columns {header:?}", path.display()));
    }
    let rows: Vec<Vec<String>> = lines.collect();
    if let Some(bad) = rows.iter().find(|r| r.len() != HEADER.len()) {
        return Err(format!("{}: a row with {} fields: {bad:?}", path.display(), bad.len()));
    }
    Ok(rows)
}

/// A small CSV reader: quoted fields with doubled quotes, no line breaks inside fields.
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter(|l| !l.is_empty())
        .map(|line| {
            let mut fields = Vec::new();
            let mut field = String::new();
            let mut quoted = false;
            let mut chars = line.chars().peekable();
            while let Some(c) = chars.next() {
                match (c, quoted) {
                    ('"', true) if chars.peek() == Some(&'"') => {
                        field.push('"');
                        chars.next();
                    }
                    ('"', _) => quoted = !quoted,
                    (',', false) => fields.push(std::mem::take(&mut field)),
                    _ => field.push(c),
                }
            }
            fields.push(field);
            fields
        })
        .collect()
}

/// The medians of the criterion benchmarks, in the order of benches/micro.rs.
fn criterion_rows(dir: &Path) -> Result<Vec<Vec<String>>> {
    let order = ["rhs", "jacobian", "sdirk2", "rk4", "Ieha::advance", "fmi2DoStep", "fmi2GetReal"];
    let mut found = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| format!("no criterion results in {}: {e}", dir.display()))?;
    for entry in entries.flatten() {
        let new = entry.path().join("new");
        let (Ok(meta), Ok(estimates)) =
            (std::fs::read_to_string(new.join("benchmark.json")), std::fs::read_to_string(new.join("estimates.json")))
        else {
            continue;
        };
        let (Ok(meta), Ok(estimates)) =
            (serde_json::from_str::<serde_json::Value>(&meta), serde_json::from_str::<serde_json::Value>(&estimates))
        else {
            continue;
        };
        let title = meta["title"].as_str().unwrap_or("?").to_string();
        let median = &estimates["median"];
        let (Some(point), Some(lo), Some(hi)) = (
            median["point_estimate"].as_f64(),
            median["confidence_interval"]["lower_bound"].as_f64(),
            median["confidence_interval"]["upper_bound"].as_f64(),
        ) else {
            continue;
        };
        let rank = order.iter().position(|p| title.starts_with(p)).unwrap_or(order.len());
        found.push((rank, title, point, lo, hi));
    }
    if found.is_empty() {
        return Err(format!("no criterion estimates under {}", dir.display()));
    }
    found.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.cmp(&b.1)));
    Ok(found
        .into_iter()
        .map(|(_, title, point, lo, hi)| {
            let note = format!("criterion median, 95 % CI {} .. {} ns", short(lo), short(hi));
            row(&["micro", "criterion", &title, &format!("{point:e}"), "ns", "", "", "", "", "", "", &note])
        })
        .collect())
}

fn write_csv(path: &Path, rows: &[Vec<String>]) -> Result<()> {
    let field = |s: &String| {
        if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.clone() }
    };
    let mut text = HEADER.join(",");
    text.push('\n');
    for r in rows {
        text.push_str(&r.iter().map(field).collect::<Vec<_>>().join(","));
        text.push('\n');
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Three significant digits for the printed table (the CSV keeps full precision).
fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}

/// The printed table's width in characters; the notes and the texts cut to fit stay whole in
/// results.csv.
const TABLE_WIDTH: usize = 120;

/// Prints the table as Markdown, a table per section and case (see [`table_lines`]).
fn print_table(rows: &[Vec<String>]) {
    println!();
    for line in table_lines(rows) {
        println!("{line}");
    }
    println!();
}

/// The printed table: per section and case (a machine row's case is its "what"), a table of
/// what was measured (the configuration, cut to fit [`TABLE_WIDTH`]), the value and its unit,
/// the accuracy columns the rows have (units in their titles), and the target's verdict;
/// numbers at three significant figures.
fn table_lines(rows: &[Vec<String>]) -> Vec<String> {
    let mut groups: Vec<(String, Vec<&Vec<String>>)> = Vec::new();
    for r in rows {
        let title = if r[0] == "machine" { r[0].clone() } else { format!("{}, {}", r[0], r[1]) };
        match groups.iter_mut().find(|(t, _)| *t == title) {
            Some((_, members)) => members.push(r),
            None => groups.push((title, vec![r])),
        }
    }
    let mut lines = Vec::new();
    for (title, rows) in groups {
        lines.push(format!("{title}:"));
        lines.extend(group_lines(&rows));
        lines.push(String::new());
    }
    lines.pop();
    lines
}

/// One group's table (see [`table_lines`]).
fn group_lines(rows: &[&Vec<String>]) -> Vec<String> {
    // (column of HEADER, printed title); the unit follows the value.
    let numbers = [(3, "value"), (5, "E 1ms %X"), (6, "E .1ms %X"), (7, "rod rel"), (8, "flow rel"), (9, "p %range")];
    let mut titles = vec!["what".to_string()];
    let mut cells: Vec<Vec<String>> = rows.iter().map(|r| vec![what(r)]).collect();
    let mut add_column = |title: &str, cell: &dyn Fn(&Vec<String>) -> String| {
        let column: Vec<String> = rows.iter().map(|r| cell(r)).collect();
        if column.iter().any(|c| !c.is_empty()) {
            titles.push(title.to_string());
            cells.iter_mut().zip(column).for_each(|(row, c)| row.push(c));
        }
    };
    for (i, title) in numbers {
        add_column(title, &|r: &Vec<String>| r[i].parse::<f64>().map_or_else(|_| r[i].clone(), short));
        if i == 3 {
            add_column("unit", &|r: &Vec<String>| r[4].clone());
        }
    }
    add_column("target", &|r: &Vec<String>| verdict(&r[10]).to_string());
    let mut widths: Vec<usize> = titles.iter().map(|t| t.chars().count()).collect();
    for row in &cells {
        for (w, c) in widths.iter_mut().zip(row) {
            *w = (*w).max(c.chars().count());
        }
    }
    let others: usize = widths[1..].iter().sum::<usize>() + 3 * widths.len() + 1;
    widths[0] = widths[0].min(TABLE_WIDTH.saturating_sub(others).max(12));
    let line = |fields: &[String]| {
        let padded: Vec<String> = fields.iter().zip(&widths).map(|(f, &w)| fit(f, w)).collect();
        format!("| {} |", padded.join(" | "))
    };
    let mut lines = vec![line(&titles), line(&widths.iter().map(|w| "-".repeat(*w)).collect::<Vec<_>>())];
    lines.extend(cells.iter().map(|row| line(row)));
    lines
}

/// What a row measured: its configuration, or a machine row's case with its texts.
fn what(r: &[String]) -> String {
    if r[0] == "machine" {
        [r[1].as_str(), r[2].as_str(), r[11].as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(": ")
    } else {
        r[2].clone()
    }
}

/// A target's verdict: MISSED if any part of it is, met if all are, else nothing.
fn verdict(target: &str) -> &'static str {
    if target.contains("MISSED") {
        "MISSED"
    } else if target.contains("met") {
        "met"
    } else {
        ""
    }
}

/// `text` padded or cut (ending in an ellipsis) to `width` characters, Markdown's `|` as `/`.
fn fit(text: &str, width: usize) -> String {
    let text = text.replace('|', "/");
    let n = text.chars().count();
    if n <= width {
        format!("{text}{}", " ".repeat(width - n))
    } else {
        let cut: String = text.chars().take(width.saturating_sub(1)).collect();
        format!("{cut}\u{2026}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_commas_and_quotes_round_trip() {
        let rows = parse_csv("a,\"b, c\",\"say \"\"x\"\"\",\nplain\n");
        assert_eq!(rows[0], ["a", "b, c", "say \"x\"", ""]);
        assert_eq!(rows[1], ["plain"]);
    }

    #[test]
    fn the_printed_table_fits_its_width_with_three_digits() {
        let long = "x".repeat(300);
        let rows = vec![
            row(&["machine", "cpu", "", "", "", "", "", "", "", "", "", "AMD EPYC"]),
            row(&[
                "realtime",
                "fig2.9 step",
                &long,
                "247.444516753231",
                "x real time",
                "",
                "",
                "",
                "",
                "",
                ">= 1000x: MISSED",
                &long,
            ]),
            row(&[
                "work-precision",
                "fig2.9",
                "SDIRK2, 1e-3",
                "164.2",
                "x real time",
                "0.0155555",
                "0.01",
                "9.689e-7",
                "",
                "",
                "E<1%: accuracy met, speed MISSED",
                "",
            ]),
            row(&[
                "work-precision",
                "held sine",
                "SDIRK2",
                "",
                "",
                "0.0904",
                "",
                "2.59e-5",
                "",
                "",
                "accuracy met",
                "",
            ]),
        ];
        let lines = table_lines(&rows);
        assert!(lines.iter().all(|l| l.chars().count() <= TABLE_WIDTH), "{lines:#?}");
        let text = lines.join("\n");
        for expected in [
            "| 247 ",
            "x real time",
            "| 0.0156 ",
            "9.69e-7",
            "MISSED",
            "cpu: AMD EPYC",
            "\u{2026}",
            "work-precision, fig2.9:",
            "| SDIRK2, 1e-3 ",
        ] {
            assert!(text.contains(expected), "{expected} not in\n{text}");
        }
        assert!(!text.contains("247.44") && !text.contains("| note"), "{text}");
        // A section prints only the columns it has: the machine rows have no accuracy.
        let machine = &lines[1];
        assert!(machine.starts_with("| what") && !machine.contains("rod rel"), "{machine}");
    }

    #[test]
    fn short_numbers_keep_three_digits() {
        assert_eq!(short(1234.6), "1235");
        assert_eq!(short(0.012345), "0.0123");
        assert_eq!(short(3.2e-7), "3.20e-7");
        assert_eq!(short(0.0), "0");
    }
}

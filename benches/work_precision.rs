//! Work-precision of the averaged IEHA, from the `ieha` rlib: for the Fig. 2.9 step and the
//! Fig. 2.22 wall push, each method and setting against a reference, at 1 ms communication
//! points (the biped use case) and at 0.1 ms points, with the wall time of the 1 ms run as a
//! real-time factor and the solver's counters. Also the cost against the number of pistons.
//!
//! The reference: fmpy's CVODE on the FMU's Model Exchange interface at rtol 1e-10
//! (references/cvode.py, run by `cargo xtask bench` when the FMU has Model Exchange; it writes
//! `<out>/reference/cvode_<case>.csv`). Without those files, our own RK4 at 2.5e-8 s, and the
//! table says so. The per-piston model, which Model Exchange cannot carry, has its own
//! independent reference: SciPy's Radau on the same equations (references/radau_pistons.py
//! through references/reference_ffi, `<out>/reference/pistons_<N>.csv`); without it, our own
//! solver at a 1000 times tighter tolerance, and the row says so.
//!
//!   cargo xtask bench                                  (everything, with the table)
//!   cargo bench --bench work_precision                 (this part; rows in target/bench/parts)
//!   cargo bench --bench work_precision -- --cases F    (only write the experiments for cvode.py)
//!   cargo bench --bench work_precision -- --pistons    (only the piston rows, printed; they use
//!                                                       the SciPy reference if it is there)
//!   cargo bench --bench work_precision -- --held-sine  (only the held sine's accuracy, printed)
//!   cargo bench --bench work_precision -- --quick      (the headline rows, for `cargo xtask bench --quick`)

mod common;

use common::*;
use ieha::model::{Ieha, Parameters};
use ieha::solver::{IntegratorStats, Method};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

/// Spacing of the reference samples [s]: every 0.1 ms.
const SAMPLE: f64 = 1e-4;
/// The fallback reference: RK4 at this step.
const RK4_REFERENCE_STEP: f64 = 2.5e-8;
/// RK4 timings run on this shorter horizon (its errors use the full one).
const RK4_TIMING_HORIZON: f64 = 0.02;
/// Mean pump flow over the last 50 ms.
const FLOW_WINDOW: f64 = 0.05;

/// The outputs compared, sampled at communication points k*comm, k = 0..=n.
#[derive(Clone, Debug, Default)]
struct Series {
    e: Vec<f64>,
    y: Vec<f64>,
    q: Vec<f64>,
    pa: Vec<f64>,
    pb: Vec<f64>,
}

impl Series {
    fn push(&mut self, m: &Ieha) {
        let o = m.outputs();
        self.e.push(o.eccentricity);
        self.y.push(o.rod_position);
        self.q.push(o.pump_flow);
        self.pa.push(o.cylinder_p_a);
        self.pb.push(o.cylinder_p_b);
    }
    fn len(&self) -> usize {
        self.e.len()
    }
}

#[derive(Clone, Debug)]
struct Config {
    method: Method,
    step: f64,
    tolerance: f64,
}

impl Config {
    fn name(&self) -> &'static str {
        match self.method {
            Method::Sdirk2 => "SDIRK2",
            Method::Rk4 => "RK4",
            Method::Sdirk3 => "SDIRK3",
        }
    }
    fn label(&self) -> String {
        match self.method {
            Method::Sdirk2 if self.tolerance > 0.0 => format!("SDIRK2 h={:e} tol={:e}", self.step, self.tolerance),
            Method::Sdirk2 => format!("SDIRK2 fixed h={:e}", self.step),
            Method::Sdirk3 if self.tolerance > 0.0 => format!("SDIRK3 h={:e} tol={:e}", self.step, self.tolerance),
            Method::Sdirk3 => format!("SDIRK3 fixed h={:e}", self.step),
            Method::Rk4 => format!("RK4 h={:e}", self.step),
        }
    }
    fn is_default(&self) -> bool {
        let d = Parameters::table_2_1().solver;
        self.method == d.method && self.step == d.step && self.tolerance == d.tolerance
    }
    fn apply(&self, params: &Parameters) -> Parameters {
        let mut p = params.clone();
        p.solver.method = self.method;
        p.solver.step = self.step;
        p.solver.tolerance = self.tolerance;
        p
    }
}

fn configs() -> Vec<Config> {
    let sdirk = |step, tolerance| Config { method: Method::Sdirk2, step, tolerance };
    let sdirk3 = |step, tolerance| Config { method: Method::Sdirk3, step, tolerance };
    let rk4 = |step| Config { method: Method::Rk4, step, tolerance: 0.0 };
    vec![
        sdirk(1e-3, 1e-1),
        sdirk(1e-3, 1e-2),
        sdirk(1e-3, 1e-3), // the default
        sdirk(5e-4, 1e-2),
        sdirk(2e-4, 1e-2),
        sdirk(1e-4, 1e-2),
        sdirk(1e-3, 0.0),
        sdirk(5e-4, 0.0),
        sdirk(2e-4, 0.0),
        sdirk(1e-4, 0.0),
        sdirk3(1e-3, 1e-2),
        sdirk3(1e-3, 1e-3),
        sdirk3(1e-3, 1e-4),
        sdirk3(1e-3, 0.0),
        rk4(5e-8),
        rk4(4e-8),
        rk4(RK4_REFERENCE_STEP),
    ]
}

/// Runs the spool step from rest with communication points every `comm` up to `horizon`.
fn simulate(params: &Parameters, spool: f64, comm: f64, horizon: f64) -> Result<(Series, IntegratorStats), String> {
    let mut m = Ieha::new(params.clone(), 0.0);
    m.inputs.spool_position = spool;
    let n = (horizon / comm).round() as usize;
    let mut s = Series::default();
    s.push(&m);
    for k in 1..=n {
        m.advance(k as f64 * comm).map_err(|e| format!("failed {e}"))?;
        s.push(&m);
    }
    Ok((s, m.solver_stats()))
}

/// The same loop, timed: advance and read the outputs at each point, nothing stored.
fn timed_run(params: &Parameters, spool: f64, comm: f64, horizon: f64) -> Duration {
    let n = (horizon / comm).round() as usize;
    let start = std::time::Instant::now();
    let mut m = Ieha::new(params.clone(), 0.0);
    m.inputs.spool_position = spool;
    for k in 1..=n {
        m.advance(k as f64 * comm).expect("the error run passed");
        std::hint::black_box(m.outputs());
    }
    start.elapsed()
}

#[derive(Clone, Copy, Debug, Default)]
struct Metrics {
    /// max |E - E_ref| over the samples, % of |X|.
    e_pct: f64,
    /// |Y(T) - Y_ref(T)| / |Y_ref(T)|.
    rod_end: f64,
    /// Mean pump flow over the samples of the last 50 ms, relative.
    flow: f64,
    /// max |p - p_ref| over the samples, % of the reference's range (max - min).
    pa_pct: f64,
    pb_pct: f64,
}

/// Compares a run sampled every `comm` with the reference sampled every SAMPLE.
fn compare(run: &Series, comm: f64, reference: &Series, x: f64) -> Metrics {
    let stride = (comm / SAMPLE).round() as usize;
    let n = run.len() - 1;
    assert!(n * stride < reference.len(), "the reference is shorter than the run");
    let at = |k: usize| k * stride;
    let max_err = |a: &[f64], b: &[f64]| (0..=n).map(|k| (a[k] - b[at(k)]).abs()).fold(0.0, f64::max);
    let range = |v: &[f64]| {
        let (lo, hi) = v[..=at(n)].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &p| (l.min(p), h.max(p)));
        (hi - lo).max(f64::MIN_POSITIVE)
    };
    let horizon = n as f64 * comm;
    let window: Vec<usize> = (0..=n).filter(|&k| k as f64 * comm > horizon - FLOW_WINDOW + 1e-9).collect();
    let mean = |v: &[f64], idx: &mut dyn Iterator<Item = usize>| {
        let (sum, count) = idx.fold((0.0, 0usize), |(s, c), i| (s + v[i], c + 1));
        sum / count.max(1) as f64
    };
    let q = mean(&run.q, &mut window.iter().copied());
    let q_ref = mean(&reference.q, &mut window.iter().map(|&k| at(k)));
    let y_ref = reference.y[at(n)];
    Metrics {
        e_pct: 100.0 * max_err(&run.e, &reference.e) / x.abs(),
        rod_end: (run.y[n] - y_ref).abs() / y_ref.abs().max(f64::MIN_POSITIVE),
        flow: (q - q_ref).abs() / q_ref.abs().max(f64::MIN_POSITIVE),
        pa_pct: 100.0 * max_err(&run.pa, &reference.pa) / range(&reference.pa),
        pb_pct: 100.0 * max_err(&run.pb, &reference.pb) / range(&reference.pb),
    }
}

/// The reference of one case and where it comes from.
struct Reference {
    series: Series,
    source: String,
    is_cvode: bool,
    /// CVODE's wall time for the case's stop time [s], when cvode.py recorded it.
    wall: Option<f64>,
}

/// Reads references/cvode.py's CSV: a header naming the outputs, rows every SAMPLE from 0.
fn read_cvode(path: &Path, stop_time: f64) -> Result<Series, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let header: Vec<&str> = lines.next().ok_or("empty file")?.split(',').map(str::trim).collect();
    let column = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| format!("no column {name}"));
    let (ct, ce, cy, cq, ca, cb) = (
        column("time")?,
        column("carriage.eccentricity")?,
        column("rod.position")?,
        column("pump.flow")?,
        column("cylinder.p_a")?,
        column("cylinder.p_b")?,
    );
    let mut s = Series::default();
    for (k, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>().map_err(|e| format!("row {k}: {e}")))
            .collect::<Result<_, _>>()?;
        if v.len() != header.len() {
            return Err(format!("row {k} has {} fields, the header {}", v.len(), header.len()));
        }
        if (v[ct] - k as f64 * SAMPLE).abs() > 1e-9 {
            return Err(format!("row {k} is at t = {} s, expected {} s", v[ct], k as f64 * SAMPLE));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(format!("row {k} holds a value that is not finite"));
        }
        s.e.push(v[ce]);
        s.y.push(v[cy]);
        s.q.push(v[cq]);
        s.pa.push(v[ca]);
        s.pb.push(v[cb]);
    }
    let wanted = (stop_time / SAMPLE).round() as usize + 1;
    if s.len() < wanted {
        return Err(format!("{} rows, the run needs {wanted}", s.len()));
    }
    Ok(s)
}

/// CVODE's wall time for `case` from cvode.py's cvode_timing.csv.
fn cvode_wall_time(dir: &Path, case: &str) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("cvode_timing.csv")).ok()?;
    text.lines().find_map(|l| {
        let f: Vec<&str> = l.split(',').collect();
        (f.first() == Some(&case)).then(|| f.get(2)?.parse().ok()).flatten()
    })
}

/// The CVODE reference if cvode.py produced it, else our RK4 at 2.5e-8 s.
fn reference(case: &Case, dir: &Path) -> Reference {
    let path = dir.join(format!("cvode_{}.csv", case.name));
    let why_not = if path.exists() {
        match read_cvode(&path, case.stop_time) {
            Ok(series) => {
                let seconds = cvode_wall_time(dir, case.name);
                let wall = seconds
                    .map(|w| {
                        format!(
                            "; CVODE took {} s of wall time for {} s (through fmpy's Python callbacks)",
                            sig(w),
                            case.stop_time
                        )
                    })
                    .unwrap_or_default();
                return Reference {
                    series,
                    source: format!("fmpy CVODE (BDF) on the FMU's Model Exchange interface, rtol 1e-10{wall}"),
                    is_cvode: true,
                    wall: seconds,
                };
            }
            Err(e) => format!("{} is unusable: {e}", path.display()),
        }
    } else {
        std::fs::read_to_string(dir.join("cvode_status.txt"))
            .map(|s| s.trim().to_string())
            .unwrap_or_else(|_| "references/cvode.py did not run".into())
    };
    let rk4 = Config { method: Method::Rk4, step: RK4_REFERENCE_STEP, tolerance: 0.0 };
    let (series, _) = simulate(&rk4.apply(&case.params), case.spool, SAMPLE, case.stop_time)
        .unwrap_or_else(|e| panic!("{}: the RK4 reference run failed: {e}", case.name));
    Reference {
        series,
        source: format!("FALLBACK own RK4 h=2.5e-8 s (not independent; CVODE: {why_not})"),
        is_cvode: false,
        wall: None,
    }
}

/// One work-precision result.
struct Point {
    case: usize,
    config: Config,
    /// (metrics, stats) at 1 ms and at 0.1 ms communication points, or why the run failed.
    at_1ms: Result<(Metrics, IntegratorStats), String>,
    at_01ms: Result<(Metrics, IntegratorStats), String>,
    timing: Option<Timing>,
    timing_horizon: f64,
}

fn stats_note(s: &IntegratorStats, method: Method) -> String {
    match method {
        // Newton's failures: each was retried in halves; none reached the caller (the run went on).
        Method::Sdirk2 | Method::Sdirk3 => format!(
            "pieces {} rej {} jac {} lu {} rhs {} newton failures {} (retried in halves)",
            s.pieces,
            s.rejected,
            s.method.jacobians,
            s.method.factorisations,
            s.method.rhs_evaluations,
            s.method.newton_failures
        ),
        Method::Rk4 => format!("pieces {} rhs {}", s.pieces, 4 * s.pieces),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--cases") {
        let path = args.get(i + 1).expect("--cases needs a file name");
        write_cases(Path::new(path));
        return;
    }
    if args.iter().any(|a| a == "--held-sine") {
        let row = held_sine_accuracy();
        println!(
            "{}: E {:?} % of |X|, rod {:?}; {}; {}",
            row.configuration, row.e_err_1ms, row.rod_end, row.target, row.note
        );
        return;
    }
    if args.iter().any(|a| a == "--pistons") {
        // Only the cost against the number of pistons, printed (a quick look).
        for row in pistons(&cases()[0]) {
            println!("{}: {} x real time; {}", row.configuration, row.value.map(sig).unwrap_or_default(), row.note);
        }
        return;
    }
    if quick_mode() {
        quick();
    } else if bench_mode() {
        full()
    } else {
        smoke()
    }
}

/// `--quick`: the headline rows, briefly timed: the default configuration on the Fig. 2.9
/// step (against the stored CVODE reference, else our RK4), the held sine, and 20 pistons
/// (against the stored SciPy reference, else unmeasured), without the other configurations
/// and the tight runs of our own solver.
fn quick() {
    let cases = cases();
    let case = &cases[0];
    let reference = reference(case, &reference_dir());
    let config = configs().into_iter().find(Config::is_default).expect("a default configuration");
    let params = config.apply(&case.params);
    let run = |comm: f64| {
        simulate(&params, case.spool, comm, case.stop_time)
            .map(|(s, stats)| (compare(&s, comm, &reference.series, case.spool), stats))
    };
    let mut point = Point { case: 0, at_1ms: run(1e-3), at_01ms: run(1e-4), config, timing: None, timing_horizon: 0.0 };
    pin_to_one_core();
    point.timing = Some(time_repeated(3, 50, Duration::from_millis(300), || {
        timed_run(&params, case.spool, 1e-3, case.stop_time);
    }));
    point.timing_horizon = case.stop_time;
    let rows = vec![
        Row::new("reference", case.name, case.description).note(reference.source.clone()),
        point_row(case, &point, &reference),
        held_sine_accuracy(),
        per_piston(case, 20, Method::Sdirk2, Effort::Quick),
    ];
    write_rows("work_precision", &rows);
}

/// The experiments for references/cvode.py: case, stop time, variable, start value.
fn write_cases(path: &Path) {
    let cases = cases();
    check_cases(&cases);
    let mut text = String::from("case,stop_time,variable,value\n");
    for c in &cases {
        for (name, value) in &c.start_values {
            let _ = writeln!(text, "{},{:e},{name},{value:e}", c.name, c.stop_time);
        }
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).expect("cannot create the cases' directory");
    }
    std::fs::write(path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    eprintln!("bench: wrote {}", path.display());
}

/// `cargo test`: every piece once on short horizons; no timing, nothing written.
fn smoke() {
    let cases = cases();
    check_cases(&cases);
    let case = &cases[0];
    let rk4 = Config { method: Method::Rk4, step: RK4_REFERENCE_STEP, tolerance: 0.0 };
    let (reference, _) = simulate(&rk4.apply(&case.params), case.spool, SAMPLE, 2e-4).unwrap();
    for config in [
        configs()[1].clone(),
        Config { method: Method::Sdirk2, step: 1e-4, tolerance: 0.0 },
        Config { method: Method::Sdirk3, step: 1e-3, tolerance: 1e-3 },
    ] {
        let (run, stats) = simulate(&config.apply(&case.params), case.spool, SAMPLE, 2e-4).unwrap();
        let m = compare(&run, SAMPLE, &reference, case.spool);
        assert!(m.e_pct.is_finite() && m.rod_end.is_finite() && m.pa_pct.is_finite(), "{m:?}");
        assert!(stats.pieces > 0);
    }
    // The CSV reader on a file shaped like cvode.py's.
    let dir = std::env::temp_dir().join(format!("ieha-wp-smoke-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("cvode_x.csv");
    let mut text = String::from("time,carriage.eccentricity,rod.position,pump.flow,cylinder.p_a,cylinder.p_b\n");
    for k in 0..=3 {
        let _ = writeln!(text, "{:e},{},{},{},{},{}", k as f64 * SAMPLE, -1e-5 * k as f64, 1e-6, 1e-6, 2e5, 1e5);
    }
    std::fs::write(&file, text).unwrap();
    let s = read_cvode(&file, 3e-4).unwrap();
    assert_eq!(s.len(), 4);
    assert!(read_cvode(&file, 1e-3).is_err(), "too short a file must be refused");
    // The reader of radau_pistons.py's CSV, and the metrics of a run against itself.
    let mut text = String::from("time,piston0.pressure,pump.flow,rod.position\n");
    let rows = ((PISTON_WINDOW.1 - PISTON_WINDOW.0) / PISTON_SAMPLE).round() as usize;
    for k in 0..=rows {
        let t = PISTON_WINDOW.0 + k as f64 * PISTON_SAMPLE;
        let _ = writeln!(text, "{t:e},{},{},0", 1e6 * (1e3 * t).sin(), 1e-6 * (2.0 + (2e3 * t).cos()));
    }
    let samples = parse_piston_csv(&text).unwrap();
    assert_eq!(samples.p0.len(), rows + 1);
    assert_eq!(piston_metrics(&samples, &samples), (0.0, 0.0));
    let cut = text.lines().take(rows).collect::<Vec<_>>().join("\n");
    assert!(parse_piston_csv(&cut).is_err(), "a window short of a row must be refused");
    let _ = std::fs::remove_dir_all(&dir);
    println!("work_precision smoke run: 1 passed, 0 failed");
}

fn full() {
    let out = out_dir();
    let ref_dir = reference_dir();
    let cases = cases();
    check_cases(&cases);

    // References (in parallel: untimed), then every error run, then the timings alone.
    eprintln!("bench: references");
    let references: Vec<Reference> =
        parallel(cases.iter().map(|c| Box::new(|| reference(c, &ref_dir)) as Box<dyn FnOnce() -> _ + Send>).collect());
    for (case, r) in cases.iter().zip(&references) {
        if !r.is_cvode {
            eprintln!("bench: WARNING {}: {}", case.name, r.source);
        }
        // Keep the reference used, for plots and checks.
        write_series(&ref_dir.join(format!("used_{}.csv", case.name)), &r.series, SAMPLE);
    }

    eprintln!("bench: work-precision error runs");
    let mut jobs: Vec<Box<dyn FnOnce() -> Point + Send>> = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        for config in configs() {
            let reference = &references[ci].series;
            jobs.push(Box::new(move || {
                let params = config.apply(&case.params);
                let run = |comm: f64| {
                    simulate(&params, case.spool, comm, case.stop_time)
                        .map(|(s, stats)| (compare(&s, comm, reference, case.spool), stats))
                };
                Point { case: ci, at_1ms: run(1e-3), at_01ms: run(1e-4), config, timing: None, timing_horizon: 0.0 }
            }));
        }
    }
    let mut points = parallel(jobs);

    eprintln!("bench: work-precision timings (1 ms communication points, one core)");
    pin_to_one_core();
    for p in &mut points {
        if p.at_1ms.is_err() {
            continue;
        }
        let case = &cases[p.case];
        let params = p.config.apply(&case.params);
        let (horizon, timing) = match p.config.method {
            Method::Rk4 => (
                RK4_TIMING_HORIZON,
                time_repeated(3, 3, Duration::ZERO, || {
                    timed_run(&params, case.spool, 1e-3, RK4_TIMING_HORIZON);
                }),
            ),
            Method::Sdirk2 | Method::Sdirk3 => (
                case.stop_time,
                time_repeated(7, 400, Duration::from_millis(400), || {
                    timed_run(&params, case.spool, 1e-3, case.stop_time);
                }),
            ),
        };
        p.timing = Some(timing);
        p.timing_horizon = horizon;
    }

    let mut rows = Vec::new();
    for (ci, (case, r)) in cases.iter().zip(&references).enumerate() {
        // Two independent solutions of the same equations: how far apart they are.
        let cross = points
            .iter()
            .find(|p| p.case == ci && p.config.method == Method::Rk4 && p.config.step == RK4_REFERENCE_STEP)
            .and_then(|p| p.at_01ms.as_ref().ok())
            .filter(|_| r.is_cvode)
            .map(|(m, _)| {
                format!(
                    "; our RK4 h=2.5e-8 s agrees with it to {} % of |X| in E, {} in the rod position, {} % of the range in p",
                    sig(m.e_pct),
                    sig(m.rod_end),
                    sig(m.pa_pct.max(m.pb_pct))
                )
            })
            .unwrap_or_default();
        rows.push(Row::new("reference", case.name, case.description).note(format!("{}{cross}", r.source)));
    }
    for p in &points {
        rows.push(point_row(&cases[p.case], p, &references[p.case]));
    }
    rows.push(held_sine_accuracy());
    rows.extend(pistons(&cases[0]));
    write_rows("work_precision", &rows);
    write_detail(&out.join("work_precision.csv"), &cases, &points, &references);
}

/// The row of the results table for one point; the verdict against the averaged model's
/// targets (E within 1 % of |X|, rod within 0.1 %, 1000x real time).
fn point_row(case: &Case, p: &Point, reference: &Reference) -> Row {
    let default = if p.config.is_default() { " (default)" } else { "" };
    let mut row = Row::new("work-precision", case.name, &format!("{}{default}", p.config.label()));
    let is_reference = !reference.is_cvode && p.config.method == Method::Rk4 && p.config.step == RK4_REFERENCE_STEP;
    match (&p.at_1ms, &p.at_01ms) {
        (Ok((m1, stats)), at_01) => {
            row.e_err_1ms = Some(m1.e_pct);
            row.rod_end = Some(m1.rod_end);
            row.flow = Some(m1.flow);
            row.pressure = Some(m1.pa_pct.max(m1.pb_pct));
            let mut note = stats_note(stats, p.config.method);
            match at_01 {
                Ok((m01, _)) => row.e_err_01ms = Some(m01.e_pct),
                Err(e) => note = format!("0.1 ms run {e}; {note}"),
            }
            if let Some(t) = p.timing {
                row = row.value(p.timing_horizon / t.best.as_secs_f64(), "x real time");
                if let (Some(wall), true) = (reference.wall, p.config.is_default()) {
                    note = format!(
                        "{} times CVODE's speed on this machine (CVODE at rtol 1e-10 through fmpy: {} x real time); {note}",
                        sig(p.timing_horizon / t.best.as_secs_f64() * wall / case.stop_time),
                        sig(case.stop_time / wall)
                    );
                }
                if p.config.method == Method::Rk4 {
                    note = format!("{note}; timed on {} ms", p.timing_horizon * 1e3);
                }
            }
            if is_reference {
                note = format!("the fallback reference itself (0 up to the grid's rounding); {note}");
            }
            let accurate = m1.e_pct < 1.0 && at_01.as_ref().is_ok_and(|(m, _)| m.e_pct < 1.0) && m1.rod_end < 1e-3;
            let fast = row.value.is_some_and(|v| v >= 1000.0);
            row.target = format!(
                "E<1% rod<0.1% >=1000x: accuracy {}, speed {}",
                if accurate { "met" } else { "MISSED" },
                if fast { "met" } else { "MISSED" }
            );
            row.note = note;
        }
        (Err(e), _) => row.note = format!("1 ms run {e}"),
    }
    row
}

/// The held sine (a 2 Hz sine of 0.8 Emax set every 1 ms for 1 s): E at the 1 ms points and
/// the rod at the end at the defaults, against fmpy's CVODE at rtol 1e-8 on the same held
/// input (references/cvode.py, `<out>/reference/cvode_held-sine.csv`) when it is there,
/// else against our own run at a 1000 times tighter tolerance (not independent).
fn held_sine_accuracy() -> Row {
    let run = |tolerance_factor: f64| -> Result<(Vec<f64>, f64, IntegratorStats), String> {
        let mut params = Parameters::table_2_1();
        params.solver.tolerance *= tolerance_factor;
        let amplitude = 0.8 * params.carriage.e_max;
        let mut m = Ieha::new(params, 0.0);
        let mut e = vec![m.outputs().eccentricity];
        for k in 0..HELD_STEPS {
            let t = k as f64 * 1e-3;
            m.inputs.ramps_at(t);
            m.inputs.spool_position = amplitude * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
            m.advance((k + 1) as f64 * 1e-3).map_err(|e| format!("failed {e}"))?;
            e.push(m.outputs().eccentricity);
        }
        Ok((e, m.outputs().rod_position, m.solver_stats()))
    };
    let dir = reference_dir();
    let row = Row::new("work-precision", "held sine", "SDIRK2 defaults, 2 Hz sine of 0.8 Emax set every 1 ms, 1 s")
        .target("E<1% of |X| rod<0.1%");
    let (reference, source) = match read_held_cvode(&dir) {
        Ok(r) => {
            let wall = cvode_wall_time(&dir, "held-sine")
                .map_or(String::new(), |w| format!(", {} s of wall time for 1 s", sig(w)));
            (Ok(r), format!("fmpy's CVODE at rtol 1e-8 on the same held input (Model Exchange, independent{wall})"))
        }
        Err(why) => (
            run(1e-3).map(|(e, rod, _)| (e, rod)),
            format!("the same held input at tolerance 1e-6 (our solver, not independent; no CVODE reference: {why})"),
        ),
    };
    match (run(1.0), reference) {
        (Ok((e, rod, stats)), Ok((e_ref, rod_ref))) => {
            let x = 0.8 * Parameters::table_2_1().carriage.e_max;
            let e_pct = 100.0 * e.iter().zip(&e_ref).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / x;
            let rod_rel = (rod - rod_ref).abs() / rod_ref.abs();
            let accurate = e_pct < 1.0 && rod_rel < 1e-3;
            let mut row = row.note(format!("against {source}; {}", stats_note(&stats, Method::Sdirk2)));
            row.e_err_1ms = Some(e_pct);
            row.rod_end = Some(rod_rel);
            row.target = format!("{}: accuracy {}", row.target, if accurate { "met" } else { "MISSED" });
            row
        }
        (Err(e), _) | (_, Err(e)) => row.note(format!("run {e}")),
    }
}

/// The held sine's communication steps.
const HELD_STEPS: usize = 1000;

/// references/cvode.py's cvode_held-sine.csv: E at every 1 ms from 0 to 1 s, and the rod at
/// the end.
fn read_held_cvode(dir: &Path) -> Result<(Vec<f64>, f64), String> {
    let path = dir.join("cvode_held-sine.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut e, mut rod) = (Vec::new(), f64::NAN);
    for (k, v) in numeric_rows(&text)?.into_iter().enumerate() {
        if v.len() != 3 || (v[0] - k as f64 * 1e-3).abs() > 1e-9 || !v.iter().all(|x| x.is_finite()) {
            return Err(format!("{} row {k} is not (t = {} s, E, rod)", path.display(), k as f64 * 1e-3));
        }
        e.push(v[1]);
        rod = v[2];
    }
    if e.len() != HELD_STEPS + 1 {
        return Err(format!("{}: {} rows, expected {}", path.display(), e.len(), HELD_STEPS + 1));
    }
    Ok((e, rod))
}

/// Cost against the number of pistons: the averaged model at its defaults (the count only
/// scales the pump flow), and the per-piston model, whose cost grows with the count.
fn pistons(case: &Case) -> Vec<Row> {
    let mut rows = Vec::new();
    for n in [10u32, 20, 40] {
        let mut params = case.params.clone();
        params.pump.pistons = n;
        let label = format!("averaged model, N = {n}, SDIRK2 defaults");
        let row = Row::new("pistons", "fig2.9 step, Table 2.1 otherwise", &label);
        let row = match simulate(&params, case.spool, 1e-3, case.stop_time) {
            Ok((_, stats)) => {
                let t = time_repeated(7, 400, Duration::from_millis(300), || {
                    timed_run(&params, case.spool, 1e-3, case.stop_time);
                });
                row.value(case.stop_time / t.best.as_secs_f64(), "x real time").note(format!(
                    "{}; N only scales the pump flow 2 N Sp E f: same equations and cost per step, the step count follows the faster rod",
                    stats_note(&stats, Method::Sdirk2)
                ))
            }
            Err(e) => row.note(format!("run {e}")),
        };
        rows.push(row);
    }
    for n in [10u32, 20, 40] {
        rows.push(per_piston(case, n, Method::Sdirk2, Effort::Full));
    }
    rows.push(per_piston(case, 20, Method::Sdirk3, Effort::Full));
    rows
}

/// Per-piston pump (`model.pump` = 1) with N pistons on the spool step: the real-time
/// factor at the default solver settings (1 ms communication points, 50 ms), and piston 0's
/// pressure and the pump-flow ripple over 20-40 ms against the independent reference:
/// SciPy's Radau on the same equations (references/radau_pistons.py through the C API of
/// references/reference_ffi; `<out>/reference/pistons_<N>.csv`), when it is there. Also, as a
/// second figure, against the same model at a 1000 times tighter tolerance (our own
/// solver, not independent), and how far that tight run itself is from SciPy's. (Model
/// Exchange cannot carry the per-piston model for CVODE, and explicit RK4 would need
/// steps below 1e-10 s: pressure modes near 1e10 1/s.)
fn per_piston(case: &Case, n: u32, method: Method, effort: Effort) -> Row {
    let mut params = case.params.clone();
    params.model.pump = ieha::model::params::PumpModel::Pistons;
    params.pump.pistons = n;
    params.solver.method = method;
    let default = method == Parameters::table_2_1().solver.method;
    let label = match method {
        Method::Sdirk2 => format!("N = {n}, SDIRK2 defaults"),
        _ => format!(
            "N = {n}, {} at the default step and tolerance",
            Config { method, step: 0.0, tolerance: 0.0 }.name()
        ),
    };
    let row = Row::new("pistons", "per-piston pump model, fig2.9 step", &label).target(if n == 20 && default {
        ">=10x real time, piston 0 pressure within 2 % of its range, ripple within 5 %"
    } else {
        ""
    });
    let mut tight = params.clone();
    tight.solver.tolerance *= 1e-3;
    let run = match piston_samples(&params, case.spool) {
        Ok(r) => r,
        Err(e) => return row.note(format!("run {e}")),
    };
    // The tight run of our own solver: a second, dependent check, left out of a quick run.
    let own = match effort {
        Effort::Full => match piston_samples(&tight, case.spool) {
            Ok(t) => Some(t),
            Err(e) => return row.note(format!("tight run {e}")),
        },
        Effort::Quick => None,
    };
    let scipy = read_piston_reference(&reference_dir(), n);
    let own_metrics = own.as_ref().map(|own| piston_metrics(&run, own));
    let (min_runs, budget) = match effort {
        Effort::Full => (3, Duration::from_secs(3)),
        Effort::Quick => (2, Duration::from_millis(500)),
    };
    let t = time_repeated(min_runs, 20, budget, || {
        timed_run(&params, case.spool, 1e-3, PISTON_HORIZON);
    });
    let factor = PISTON_HORIZON / t.best.as_secs_f64();
    let mut row = row.value(factor, "x real time");
    let own_note = format!("tolerance {:e} (our solver, not independent)", tight.solver.tolerance);
    let (p_pct, ripple_pct, note) = match &scipy {
        Ok(r) => {
            let (p, ripple) = piston_metrics(&run, &r.samples);
            let (own_steps, own_error) = match piston_error_at_own_steps(&params, case.spool, r) {
                Ok((e, count)) => (format!("{} % at its {count} internal step ends in the window", sig(e)), Some(e)),
                Err(e) => (format!("not measured ({e})"), None),
            };
            let peer = r.wall.map_or(String::new(), |(wall, stop)| {
                format!("{} times SciPy's speed on this machine; ", sig(factor * wall / stop))
            });
            let tight_note = match (&own, own_metrics) {
                (Some(own), Some((p_own, ripple_own))) => {
                    let (p_tight, ripple_tight) = piston_metrics(own, &r.samples);
                    format!(
                        "; against {own_note}: {} %, {} %; that tight run itself is {} %, {} % from SciPy",
                        sig(p_own),
                        sig(ripple_own),
                        sig(p_tight),
                        sig(ripple_tight)
                    )
                }
                _ => String::new(),
            };
            let note = format!(
                "{peer}piston 0 pressure error {} % of its range, ripple (peak to peak) {} % off (sampled every 10 us: 10 us communication steps), against {}; \
                 the timed run (1 ms communication steps): {own_steps}{tight_note}",
                sig(p),
                sig(ripple),
                r.source
            );
            // The verdict takes the worse of the sampled run and the timed one.
            (own_error.map_or(p, |e| e.max(p)), ripple, note)
        }
        Err(why) => match own_metrics {
            Some((p_own, ripple_own)) => {
                let note = format!(
                    "piston 0 pressure error {} % of its range, ripple (peak to peak) {} % off, against {own_note}; no SciPy reference: {why}",
                    sig(p_own),
                    sig(ripple_own)
                );
                (p_own, ripple_own, note)
            }
            None => (f64::NAN, f64::NAN, format!("accuracy not measured: no SciPy reference ({why})")),
        },
    };
    if p_pct.is_finite() {
        row.pressure = Some(p_pct);
        row.flow = Some(ripple_pct / 100.0);
    }
    if n == 20 && default {
        let accurate = p_pct < 2.0 && ripple_pct < 5.0;
        row.target = format!(
            "{}: accuracy {}{}, speed {}",
            row.target,
            if !p_pct.is_finite() {
                "not measured"
            } else if accurate {
                "met"
            } else {
                "MISSED"
            },
            if scipy.is_ok() { "" } else { " (against our own solver only)" },
            if factor >= 10.0 { "met" } else { "MISSED" }
        );
    }
    row.note(format!("{note}; {}", stats_note(&run.stats, method)))
}

/// How much a row measures: everything, or the headline figures of `--quick`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Effort {
    Full,
    Quick,
}

/// The per-piston runs' timing horizon, their sampled window and its spacing [s].
const PISTON_HORIZON: f64 = 0.05;
const PISTON_WINDOW: (f64, f64) = (0.02, 0.04);
const PISTON_SAMPLE: f64 = 1e-5;
/// The spacing of the reference's fine rows (radau_pistons.py's FINE_SAMPLE).
const PISTON_FINE_SAMPLE: f64 = 1e-6;

/// Piston 0's pressure and the pump flow at PISTON_WINDOW.0 + k*PISTON_SAMPLE, k = 0..=n.
struct PistonSamples {
    p0: Vec<f64>,
    q: Vec<f64>,
    stats: IntegratorStats,
}

fn piston_samples(params: &Parameters, spool: f64) -> Result<PistonSamples, String> {
    let mut m = Ieha::new(params.clone(), 0.0);
    m.inputs.spool_position = spool;
    m.advance(PISTON_WINDOW.0).map_err(|e| format!("failed {e}"))?;
    let (mut p0, mut q) = (Vec::new(), Vec::new());
    let steps = ((PISTON_WINDOW.1 - PISTON_WINDOW.0) / PISTON_SAMPLE).round() as usize;
    for k in 0..=steps {
        if k > 0 {
            m.advance(PISTON_WINDOW.0 + k as f64 * PISTON_SAMPLE).map_err(|e| format!("failed {e}"))?;
        }
        let o = m.outputs();
        p0.push(o.piston_pressure);
        q.push(o.pump_flow);
    }
    Ok(PistonSamples { p0, q, stats: m.solver_stats() })
}

/// Piston 0's pressure error [% of the reference's range] at every internal step end in the
/// window of a run with 1 ms communication points (the timed run), against the reference's
/// fine rows interpolated linearly; and how many step ends there were.
fn piston_error_at_own_steps(
    params: &Parameters,
    spool: f64,
    reference: &PistonReference,
) -> Result<(f64, usize), String> {
    let fine = reference.fine.as_ref().map_err(Clone::clone)?;
    let mut m = Ieha::new(params.clone(), 0.0);
    m.inputs.spool_position = spool;
    m.record_steps(true);
    let n = m.state().len();
    let last = (PISTON_WINDOW.1 / 1e-3).round() as usize;
    let (mut error, mut count): (f64, usize) = (0.0, 0);
    for k in 1..=last {
        m.advance(k as f64 * 1e-3).map_err(|e| format!("failed {e}"))?;
        for (t, y) in m.take_trail().into_iter().filter(|(t, _)| *t >= PISTON_WINDOW.0 - 1e-12) {
            let at = ((t - PISTON_WINDOW.0) / PISTON_FINE_SAMPLE).max(0.0);
            let i = (at.floor() as usize).min(fine.len() - 2);
            let expected = fine[i] + (at - i as f64) * (fine[i + 1] - fine[i]);
            error = error.max((m.outputs_of(t, &y[..n], &y[n..]).piston_pressure - expected).abs());
            count += 1;
        }
    }
    let range = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min);
    Ok((100.0 * error / range(&reference.samples.p0), count))
}

/// (max |p0 - p0_ref| in % of the reference's range, |peak-to-peak flow / the reference's
/// - 1| in %) over the window.
fn piston_metrics(run: &PistonSamples, reference: &PistonSamples) -> (f64, f64) {
    let range = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min);
    let p_error = run.p0.iter().zip(&reference.p0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    (100.0 * p_error / range(&reference.p0), 100.0 * (range(&run.q) / range(&reference.q) - 1.0).abs())
}

/// SciPy's reference for N pistons and what it was.
struct PistonReference {
    samples: PistonSamples,
    /// SciPy's wall time for the run's stop time [s], and that stop time.
    wall: Option<(f64, f64)>,
    /// Piston 0's pressure every PISTON_FINE_SAMPLE over PISTON_WINDOW.
    fine: Result<Vec<f64>, String>,
    source: String,
}

/// Reads references/radau_pistons.py's pistons_<N>.csv (a header naming the outputs, rows
/// every PISTON_SAMPLE over PISTON_WINDOW) and its line of pistons_timing.csv.
fn read_piston_reference(dir: &Path, n: u32) -> Result<PistonReference, String> {
    let path = dir.join(format!("pistons_{n}.csv"));
    if !path.exists() {
        return Err(std::fs::read_to_string(dir.join("pistons_status.txt"))
            .map(|s| s.trim().to_string())
            .unwrap_or_else(|_| format!("no {} (references/radau_pistons.py did not run)", path.display())));
    }
    let samples = parse_piston_csv(&std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?)
        .map_err(|e| format!("{} is unusable: {e}", path.display()))?;
    let timing = std::fs::read_to_string(dir.join("pistons_timing.csv")).unwrap_or_default();
    let mut lines = timing.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let row = lines.map(|l| l.split(',').collect::<Vec<_>>()).find(|f| f.first() == Some(&n.to_string().as_str()));
    let field = |name: &str| Some(row.as_ref()?.get(header.iter().position(|h| *h == name)?)?.to_string());
    let source = match (field("method"), field("rtol"), field("wall_s"), field("steps"), field("our_jacobian")) {
        (Some(method), Some(rtol), Some(wall), Some(steps), Some(jac)) => format!(
            "SciPy {method} rtol {rtol}, atol rtol x the state scales (independent; {} s of wall time for 40 ms, {steps} steps, Jacobian {})",
            wall.parse::<f64>().map(sig).unwrap_or(wall),
            if jac == "True" { "ours" } else { "SciPy's" }
        ),
        _ => "SciPy (references/radau_pistons.py; no timing line)".to_string(),
    };
    let fine_path = dir.join(format!("pistons_{n}_fine.csv"));
    let fine = std::fs::read_to_string(&fine_path)
        .map_err(|e| format!("{}: {e}", fine_path.display()))
        .and_then(|text| parse_fine_csv(&text).map_err(|e| format!("{} is unusable: {e}", fine_path.display())));
    let wall = field("wall_s").zip(field("stop_time_s")).and_then(|(w, t)| Some((w.parse().ok()?, t.parse().ok()?)));
    Ok(PistonReference { samples, wall, fine, source })
}

/// The rows of a CSV of numbers after its header line, each parsed.
fn numeric_rows(text: &str) -> Result<Vec<Vec<f64>>, String> {
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(k, line)| {
            line.split(',')
                .map(|f| f.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("row {k}: {e}"))
        })
        .collect()
}

/// radau_pistons.py's pistons_<N>_fine.csv: time and piston 0's pressure, a row every
/// PISTON_FINE_SAMPLE over PISTON_WINDOW.
fn parse_fine_csv(text: &str) -> Result<Vec<f64>, String> {
    let mut p0 = Vec::new();
    for (k, v) in numeric_rows(text)?.into_iter().enumerate() {
        let t = PISTON_WINDOW.0 + k as f64 * PISTON_FINE_SAMPLE;
        if v.len() != 2 || !v[1].is_finite() || (v[0] - t).abs() > 1e-10 {
            return Err(format!("row {k} is not (t = {t} s, a finite pressure)"));
        }
        p0.push(v[1]);
    }
    let wanted = ((PISTON_WINDOW.1 - PISTON_WINDOW.0) / PISTON_FINE_SAMPLE).round() as usize + 1;
    if p0.len() != wanted {
        return Err(format!("{} rows, the window has {wanted}", p0.len()));
    }
    Ok(p0)
}

fn parse_piston_csv(text: &str) -> Result<PistonSamples, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines.next().ok_or("empty file")?.split(',').map(str::trim).collect();
    let column = |name: &str| header.iter().position(|h| *h == name).ok_or_else(|| format!("no column {name}"));
    let (ct, cp, cq) = (column("time")?, column("piston0.pressure")?, column("pump.flow")?);
    let (mut p0, mut q) = (Vec::new(), Vec::new());
    for (k, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>().map_err(|e| format!("row {k}: {e}")))
            .collect::<Result<_, _>>()?;
        if v.len() != header.len() || v.iter().any(|x| !x.is_finite()) {
            return Err(format!("row {k} is not {} finite numbers", header.len()));
        }
        let t = PISTON_WINDOW.0 + k as f64 * PISTON_SAMPLE;
        if (v[ct] - t).abs() > 1e-9 {
            return Err(format!("row {k} is at t = {} s, expected {t} s", v[ct]));
        }
        p0.push(v[cp]);
        q.push(v[cq]);
    }
    let wanted = ((PISTON_WINDOW.1 - PISTON_WINDOW.0) / PISTON_SAMPLE).round() as usize + 1;
    if p0.len() != wanted {
        return Err(format!("{} rows, the window has {wanted}", p0.len()));
    }
    Ok(PistonSamples { p0, q, stats: IntegratorStats::default() })
}

fn write_series(path: &Path, s: &Series, dt: f64) {
    let mut text = String::from("time,carriage.eccentricity,rod.position,pump.flow,cylinder.p_a,cylinder.p_b\n");
    for k in 0..s.len() {
        let _ =
            writeln!(text, "{:e},{:e},{:e},{:e},{:e},{:e}", k as f64 * dt, s.e[k], s.y[k], s.q[k], s.pa[k], s.pb[k]);
    }
    if let Some(dir) = path.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    std::fs::write(path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

/// Every metric and counter of every run.
fn write_detail(path: &Path, cases: &[Case], points: &[Point], references: &[Reference]) {
    let mut text = String::from(
        "case,method,step_s,tolerance,comm_s,horizon_s,status,E_err_pctX,rod_end_rel,flow_last50ms_rel,pA_err_pct_range,pB_err_pct_range,\
         wall_best_s,wall_median_s,timed_runs,timing_horizon_s,rtf_best,rtf_median,pieces,rejected,deepest,over_tolerance,\
         sdirk2_steps,newton_iterations,newton_failures,jacobians,factorisations,rhs_evaluations,reference\n",
    );
    for p in points {
        let case = &cases[p.case];
        for (comm, result) in [(1e-3, &p.at_1ms), (1e-4, &p.at_01ms)] {
            let method = p.config.name();
            let _ = write!(
                text,
                "{},{method},{:e},{:e},{comm:e},{:e},",
                case.name, p.config.step, p.config.tolerance, case.stop_time
            );
            match result {
                Ok((m, s)) => {
                    let _ =
                        write!(text, "ok,{:e},{:e},{:e},{:e},{:e},", m.e_pct, m.rod_end, m.flow, m.pa_pct, m.pb_pct);
                    match (comm == 1e-3).then_some(p.timing).flatten() {
                        Some(t) => {
                            let _ = write!(
                                text,
                                "{:e},{:e},{},{:e},{:e},{:e},",
                                t.best.as_secs_f64(),
                                t.median.as_secs_f64(),
                                t.runs,
                                p.timing_horizon,
                                p.timing_horizon / t.best.as_secs_f64(),
                                p.timing_horizon / t.median.as_secs_f64()
                            );
                        }
                        None => text.push_str(",,,,,,"),
                    }
                    let rhs = match p.config.method {
                        Method::Sdirk2 | Method::Sdirk3 => s.method.rhs_evaluations,
                        Method::Rk4 => 4 * s.pieces,
                    };
                    let _ = write!(
                        text,
                        "{},{},{},{},{},{},{},{},{},{},",
                        s.pieces,
                        s.rejected,
                        s.deepest,
                        s.over_tolerance,
                        s.method.steps,
                        s.method.newton_iterations,
                        s.method.newton_failures,
                        s.method.jacobians,
                        s.method.factorisations,
                        rhs
                    );
                }
                Err(e) => {
                    // The status, then 21 empty fields.
                    let _ = write!(text, "{}{}", csv_field(e), ",".repeat(22));
                }
            }
            let _ = writeln!(text, "{}", csv_field(&references[p.case].source));
        }
    }
    std::fs::write(path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    eprintln!("bench: wrote {}", path.display());
}

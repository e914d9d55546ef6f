//! Probes of the solver's cost and accuracy, for docs/performance.md. Counts and
//! instruction totals are deterministic, unlike times on a shared machine: measure a change
//! with them, and time only by interleaving two builds and comparing ratios.
//!
//!   cargo build --release --example probe
//!   target/release/examples/probe averaged [SECONDS] [TOLERANCE]   the Fig. 2.9 step of the
//!       averaged model at the defaults (default 0.5 s; TOLERANCE 0 is the fixed grid) with
//!       the solver's counters; under
//!       `valgrind --tool=callgrind`, SECONDS = 0.5 minus SECONDS = 0 is the stepping's
//!       instruction count without the instantiation
//!   target/release/examples/probe pistons [N] [REPEAT] [MS]   the same step with N pistons
//!       (default 20) for MS ms (default 50), REPEAT times (default 1): counters per
//!       simulated second and the best wall-clock real-time factor
//!   target/release/examples/probe sine [TOLERANCE] [ramped]   the averaged model driven by a 2 Hz
//!       sine of 0.8 Emax set every 1 ms for 1 s (the biped-like case of `cargo xtask
//!       bench`), with the solver's counters and the wall-clock real-time factor; `ramped`:
//!       with the rate to the next sample (fmi2SetRealInputDerivatives)
//!   target/release/examples/probe rtf [REPEATS] [TOLERANCE]   wall-clock real-time factor of
//!       the averaged model's 0.2 s step (best and median of REPEATS, default 100)
//!   target/release/examples/probe distributor [TOLERANCE]   the Fig. 2.20 step with the dynamic
//!       rotary distributor and Rp at atmosphere, outputs every 1 ms for 0.1 s: where a step
//!       fails, and the solver's counters
//!   target/release/examples/probe accuracy FILE [TOLERANCE]  the averaged model against a stored
//!       CVODE reference (references/cvode.py's `cvode_fig2.9-table2.1.csv`, rows every 0.1 ms):
//!       the metrics of benches/work_precision.rs; TOLERANCE 0 is the fixed grid
//!
//!   probe --same-displacement pistons ...   the same with the piston area scaled by 20/N:
//!       Table 2.1's displacement 2 N Sp E whatever N
//!   probe [--method N] [--step S] [--tolerance T] [--comm S] MODE ...   any mode with
//!       solver.method N (0 SDIRK2, the default; 1 RK4; 2 SDIRK3), solver.step S and
//!       solver.tolerance T (a mode's TOLERANCE argument overrides it); `averaged`, `rtf` and
//!       `accuracy` with communication points every S seconds (default 1e-3; `accuracy`
//!       compares at them, on the reference's 0.1 ms rows)
//!
//! To compare commits, copy this file into the older checkout.

use ieha::model::coded::Coded;
use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};
use ieha::solver::{IntegratorStats, Method};
use std::sync::OnceLock;
use std::time::Instant;

/// The solver method of `--method N`, the grid of `--step S`, the communication step of
/// `--comm S`.
static METHOD: OnceLock<Method> = OnceLock::new();
static STEP: OnceLock<f64> = OnceLock::new();
static COMM: OnceLock<f64> = OnceLock::new();
static TOLERANCE: OnceLock<f64> = OnceLock::new();
/// `--same-displacement`: `pistons N` scales the piston area by 20/N, Table 2.1's displacement.
static SAME_DISPLACEMENT: OnceLock<bool> = OnceLock::new();

/// Table 2.1 with the method and step of `--method` and `--step`, if given.
fn base_parameters() -> Parameters {
    let mut params = Parameters::table_2_1();
    if let Some(&method) = METHOD.get() {
        params.solver.method = method;
    }
    if let Some(&step) = STEP.get() {
        params.solver.step = step;
    }
    if let Some(&tolerance) = TOLERANCE.get() {
        params.solver.tolerance = tolerance;
    }
    params
}

/// The communication points of the step-response modes: (spacing, count within `seconds`).
fn points(seconds: f64) -> (f64, usize) {
    let comm = COMM.get().copied().unwrap_or(1e-3);
    (comm, (seconds / comm).round() as usize)
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    while args.first().is_some_and(|a| a.starts_with("--")) {
        if args[0] == "--same-displacement" {
            SAME_DISPLACEMENT.set(true).unwrap();
            args.remove(0);
            continue;
        }
        let value = args.get(1).cloned().unwrap_or_default();
        let seconds = || value.parse::<f64>().ok().filter(|s| *s > 0.0).expect("a time in seconds");
        match args[0].as_str() {
            "--method" => {
                METHOD.set(value.parse().ok().and_then(Method::from_code).expect("--method 0, 1 or 2")).unwrap()
            }
            "--step" => STEP.set(seconds()).unwrap(),
            "--comm" => COMM.set(seconds()).unwrap(),
            "--tolerance" => TOLERANCE.set(value.parse().expect("a tolerance")).unwrap(),
            other => panic!("unknown option {other}"),
        }
        args.drain(..2);
    }
    let arg = |i: usize| args.get(i).map(String::as_str);
    let number = |i: usize, default: f64| arg(i).map_or(default, |a| a.parse().expect("a number"));
    match arg(0) {
        Some("averaged") => averaged(number(1, 0.5), arg(2).map(|t| t.parse().expect("a tolerance"))),
        Some("pistons") => pistons(number(1, 20.0) as u32, number(2, 1.0) as usize, number(3, 50.0) as usize),
        Some("sine") => sine(arg(1).map(|t| t.parse().expect("a tolerance")), arg(2) == Some("ramped")),
        Some("rtf") => rtf(number(1, 100.0) as usize, arg(2).map(|t| t.parse().expect("a tolerance"))),
        Some("distributor") => distributor(arg(1).map(|t| t.parse().expect("a tolerance"))),
        Some("reversal") => reversal(arg(1).map(|t| t.parse().expect("a tolerance"))),
        Some("accuracy") => accuracy(arg(1).expect("the CVODE CSV"), arg(2).map(|t| t.parse().expect("a tolerance"))),
        _ => eprintln!(
            "usage: probe averaged [SECONDS] [TOLERANCE] | pistons [N] [REPEAT] [MS] | sine [TOLERANCE] [ramped] | rtf [REPEATS] [TOLERANCE] | distributor [TOLERANCE] | accuracy FILE [TOLERANCE]"
        ),
    }
}

/// The Fig. 2.9 step: spool at -0.95 Emax from rest.
fn fig_2_9(params: Parameters) -> Ieha {
    let mut model = Ieha::new(params, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model
}

fn print_per_second(s: &IntegratorStats, seconds: f64) {
    let per = |v: u64| v as f64 / seconds;
    println!(
        "per simulated second: pieces {:.0}, rejected {:.0}, steps {:.0}, newton iterations {:.0}, rhs {:.0}, jacobians {:.0}, factorisations {:.0}, newton failures {:.0}, unconverged local solves {}",
        per(s.pieces),
        per(s.rejected),
        per(s.method.steps),
        per(s.method.newton_iterations),
        per(s.method.rhs_evaluations),
        per(s.method.jacobians),
        per(s.method.factorisations),
        per(s.method.newton_failures),
        s.method.local_failures
    );
}

fn averaged(seconds: f64, tolerance: Option<f64>) {
    let mut params = base_parameters();
    if let Some(tolerance) = tolerance {
        params.solver.tolerance = tolerance; // 0: no error control
    }
    let mut model = fig_2_9(params);
    let (comm, n) = points(seconds);
    for k in 1..=n {
        model.advance(k as f64 * comm).unwrap();
        if k == 1 {
            println!("first point: {:?}", model.solver_stats());
        }
    }
    println!("rod {:e}", model.outputs().rod_position);
    if n > 0 {
        print_per_second(&model.solver_stats(), seconds);
    }
}

fn pistons(n: u32, repeat: usize, ms: usize) {
    let mut params = base_parameters();
    params.model.pump = PumpModel::Pistons;
    if SAME_DISPLACEMENT.get().is_some() {
        params.pump.piston_area *= f64::from(params.pump.pistons) / f64::from(n);
    }
    params.pump.pistons = n;
    let horizon = ms as f64 * 1e-3;
    let (mut best, mut last) = (f64::INFINITY, None);
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let mut model = fig_2_9(params.clone());
        for k in 1..=ms {
            model.advance(k as f64 * 1e-3).expect("step");
        }
        best = best.min(start.elapsed().as_secs_f64());
        last = Some(model);
    }
    let model = last.unwrap();
    let o = model.outputs();
    println!(
        "N = {n}: rod {:e}, p_a {:e}; {:.3}x real time (best of {repeat})",
        o.rod_position,
        o.cylinder_p_a,
        horizon / best
    );
    print_per_second(&model.solver_stats(), horizon);
}

fn sine(tolerance: Option<f64>, ramped: bool) {
    let mut params = base_parameters();
    if let Some(tolerance) = tolerance {
        params.solver.tolerance = tolerance;
    }
    let amplitude = 0.8 * params.carriage.e_max;
    let mut model = Ieha::new(params, 0.0);
    let start = Instant::now();
    let command = |k: usize| amplitude * (2.0 * std::f64::consts::PI * 2.0 * k as f64 * 1e-3).sin();
    for k in 0..1000 {
        model.inputs.ramps_at(k as f64 * 1e-3);
        model.inputs.spool_position = command(k);
        if ramped {
            model.inputs.spool_rate = (command(k + 1) - command(k)) / 1e-3;
        }
        model.advance((k + 1) as f64 * 1e-3).unwrap();
    }
    let wall = start.elapsed().as_secs_f64();
    println!("rod {:e}; {:.1}x real time", model.outputs().rod_position, 1.0 / wall);
    print_per_second(&model.solver_stats(), 1.0);
}

fn rtf(repeats: usize, tolerance: Option<f64>) {
    let repeats = repeats.max(1);
    let mut times = Vec::with_capacity(repeats);
    let mut params = base_parameters();
    if let Some(tolerance) = tolerance {
        params.solver.tolerance = tolerance;
    }
    let (comm, n) = points(0.2);
    for _ in 0..repeats {
        let mut model = fig_2_9(params.clone());
        let start = Instant::now();
        for k in 1..=n {
            model.advance(k as f64 * comm).unwrap();
            std::hint::black_box(model.outputs());
        }
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!("real-time factor: best {:.0}x, median {:.0}x", 0.2 / times[0], 0.2 / times[repeats / 2]);
}

fn distributor(tolerance: Option<f64>) {
    let mut params = base_parameters();
    params.model.dynamic_distributor = true;
    params.accumulator.precharge_pressure = 0.0;
    params.accumulator.initial_pressure = 0.0;
    if let Some(tolerance) = tolerance {
        params.solver.tolerance = tolerance;
    }
    let mut model = fig_2_9(params);
    for k in 1..=100 {
        if let Err(e) = model.advance(k as f64 * 1e-3) {
            println!("failed in the interval ending at {k} ms: {e}");
            break;
        }
    }
    let o = model.outputs();
    println!("t {:e}: distributor {:.4}, rod {:e}", model.time(), o.distributor_position, o.rod_position);
    print_per_second(&model.solver_stats(), model.time().max(1e-3));
}

/// The Fig. 2.9 step for 0.2 s, then the spool reversed to +0.95 Emax for 0.05 s, against
/// the same run at a tolerance of 1e-7 (rows every 1 ms): the largest E error after the
/// reversal in % of |X|.
fn reversal(tolerance: Option<f64>) {
    let run = |tolerance: f64| {
        let mut params = base_parameters();
        params.solver.tolerance = tolerance;
        let mut model = fig_2_9(params);
        let mut e = Vec::new();
        for k in 1..=250 {
            if k == 201 {
                model.inputs.spool_position = -model.inputs.spool_position;
            }
            model.advance(k as f64 * 1e-3).unwrap();
            e.push(model.outputs().eccentricity);
        }
        (e, model.solver_stats(), model.inputs.spool_position.abs())
    };
    let (reference, _, x) = run(1e-7);
    let (e, stats, _) = run(tolerance.unwrap_or(base_parameters().solver.tolerance));
    let worst =
        |range: std::ops::Range<usize>| range.map(|k| (e[k] - reference[k]).abs()).fold(0.0, f64::max) * 100.0 / x;
    println!("E error before the reversal {:.3e} %, after {:.3e} % of |X|; {stats:?}", worst(0..200), worst(200..250));
}

fn accuracy(path: &str, tolerance: Option<f64>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap_or_else(|| panic!("no column {n}"));
    let (ce, cy) = (col("carriage.eccentricity"), col("rod.position"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let mut params = base_parameters();
    if let Some(tolerance) = tolerance {
        params.solver.tolerance = tolerance; // 0: no error control
    }
    let mut model = fig_2_9(params);
    let x = model.inputs.spool_position;
    let (mut e_max, mut e_first, mut y_end) = (0.0f64, 0.0, 0.0);
    let (comm, n) = points(0.2);
    for k in 1..=n {
        model.advance(k as f64 * comm).unwrap();
        let o = model.outputs();
        let r = &rows[(k as f64 * comm / 1e-4).round() as usize];
        let e = 100.0 * (o.eccentricity - r[ce]).abs() / x.abs();
        e_max = e_max.max(e);
        if k == 1 {
            e_first = e;
        }
        y_end = (o.rod_position - r[cy]).abs() / r[cy].abs();
    }
    println!(
        "E error {e_max:.3e} % of |X| (at the first point, {comm:e} s: {e_first:.3e} %), rod error at 0.2 s {y_end:.3e}, rod {:e}",
        model.outputs().rod_position
    );
}

//! A Rust host that dlopens the packaged FMU binaries, as a co-simulation master does:
//!
//! - FMI overhead: one fmi2DoStep (1 ms communication step) plus one fmi2GetReal of 10
//!   outputs, on the IEHA and on the floor FMU (fmus/null: the same layer, no work), next to
//!   a bare loop over a trivial dlopened C function and the same IEHA run through the rlib;
//! - real-time factor at the default settings, one core, rlib and FMU side by side: the
//!   Fig. 2.9 step (0.2 s) and 1 s of a 2 Hz sine spool command;
//! - memory per instance and time to instantiate: 1,000 instances in one process (a child
//!   process of this one, so that nothing measured before blurs its RSS).
//!
//! `cargo xtask bench` passes the FMUs in IEHA_BENCH_IEHA_FMU and IEHA_BENCH_NULL_FMU.
//! Without `--bench` (under `cargo test`) it only smoke-runs whatever FMU it finds.

mod common;

use common::*;
use fmi::traits::FmiImport;
use fmi_sys::fmi2 as sys;
use ieha::model::{Ieha, Parameters};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const COMM: f64 = 1e-3;
const INSTANCES: usize = 1000;

/// The functions of one dlopened FMU binary, and what its model description says.
struct Fmu {
    label: &'static str,
    guid: String,
    /// Value references of the first ten Real outputs.
    outputs: Vec<u32>,
    /// Value reference of spool.position (IEHA only).
    spool: Option<u32>,
    get_types_platform: unsafe extern "C" fn() -> *const std::ffi::c_char,
    instantiate: sys::fmi2InstantiateTYPE,
    free_instance: sys::fmi2FreeInstanceTYPE,
    setup_experiment: sys::fmi2SetupExperimentTYPE,
    enter_initialization: sys::fmi2EnterInitializationModeTYPE,
    exit_initialization: sys::fmi2ExitInitializationModeTYPE,
    reset: sys::fmi2ResetTYPE,
    set_real: sys::fmi2SetRealTYPE,
    set_input_derivatives: sys::fmi2SetRealInputDerivativesTYPE,
    get_real: sys::fmi2GetRealTYPE,
    do_step: sys::fmi2DoStepTYPE,
    _library: sys::Fmi2Binding,
}

#[derive(Clone, Copy)]
enum Calls {
    Pair,
    DoStep,
    GetReal,
}

/// The callbacks a master passes; the FMU never allocates through them
/// (canNotUseMemoryManagementFunctions) and logs only errors here (loggingOn false).
fn callbacks() -> &'static sys::fmi2CallbackFunctions {
    Box::leak(Box::new(sys::fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: Some(libc::calloc),
        freeMemory: Some(libc::free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }))
}

/// `attribute="value"` inside one tag.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(&tag[start..start + tag[start..].find('"')?])
}

impl Fmu {
    /// Loads `binaries/linux64/<id>.so` of an unpacked FMU directory.
    fn load(label: &'static str, dir: &Path) -> Result<Self, String> {
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| format!("{label}: {e}"))?;
        let root = &xml[xml.find("<fmiModelDescription").ok_or("no fmiModelDescription")?..];
        let guid = attribute(root, "guid").ok_or("no guid")?.to_string();
        let cs = &xml[xml.find("<CoSimulation").ok_or("no CoSimulation element")?..];
        let identifier = attribute(cs, "modelIdentifier").ok_or("no modelIdentifier")?;
        // The ten named outputs if the FMU has them (the IEHA), else its first ten (the floor).
        let mut named = [None; 10];
        let mut first = Vec::new();
        let mut spool = None;
        for tag in xml.split("<ScalarVariable").skip(1) {
            let tag = &tag[..tag.find('>').unwrap_or(tag.len())];
            let vr: u32 = attribute(tag, "valueReference").and_then(|v| v.parse().ok()).ok_or("bad valueReference")?;
            let name = attribute(tag, "name");
            if attribute(tag, "causality") == Some("output") && first.len() < 10 {
                first.push(vr);
            }
            if let Some(i) = TEN_OUTPUTS.iter().position(|n| Some(*n) == name) {
                named[i] = Some(vr);
            }
            if name == Some("spool.position") {
                spool = Some(vr);
            }
        }
        let outputs: Vec<u32> = match named.iter().copied().collect::<Option<Vec<u32>>>() {
            Some(all) => all,
            None => first,
        };
        if outputs.len() != 10 {
            return Err(format!("{label}: fewer than 10 outputs"));
        }
        let path = dir.join("binaries/linux64").join(format!("{identifier}.so"));
        // SAFETY: loading an FMU binary runs no code but its (Rust) static initialisers.
        let lib = unsafe { sys::Fmi2Binding::new(&path) }.map_err(|e| format!("{}: {e}", path.display()))?;
        macro_rules! sym {
            ($name:ident) => {
                *lib.$name.as_ref().map_err(|e| format!("{label}: {}: {e}", stringify!($name)))?
            };
        }
        Ok(Self {
            label,
            guid,
            outputs,
            spool,
            get_types_platform: sym!(fmi2GetTypesPlatform),
            instantiate: Some(sym!(fmi2Instantiate)),
            free_instance: Some(sym!(fmi2FreeInstance)),
            setup_experiment: Some(sym!(fmi2SetupExperiment)),
            enter_initialization: Some(sym!(fmi2EnterInitializationMode)),
            exit_initialization: Some(sym!(fmi2ExitInitializationMode)),
            reset: Some(sym!(fmi2Reset)),
            set_real: Some(sym!(fmi2SetReal)),
            set_input_derivatives: Some(sym!(fmi2SetRealInputDerivatives)),
            get_real: Some(sym!(fmi2GetReal)),
            do_step: Some(sym!(fmi2DoStep)),
            _library: lib,
        })
    }

    fn instantiate(&self, name: &str) -> Result<sys::fmi2Component, String> {
        let name = std::ffi::CString::new(name).unwrap();
        let guid = std::ffi::CString::new(self.guid.as_str()).unwrap();
        // SAFETY: valid C strings and callbacks that outlive the instance.
        let c = unsafe {
            (self.instantiate.unwrap())(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                callbacks(),
                0,
                0,
            )
        };
        if c.is_null() { Err(format!("{}: fmi2Instantiate returned NULL", self.label)) } else { Ok(c) }
    }

    /// fmi2SetupExperiment (t0 = 0, no stop time) + the spool step + initialization.
    fn initialize(&self, c: sys::fmi2Component, spool: Option<f64>) -> Result<(), String> {
        let ok = sys::fmi2Status_fmi2OK;
        // SAFETY: a live component of this binary; arrays of the stated lengths.
        unsafe {
            let mut status = [(self.setup_experiment.unwrap())(c, 0, 0.0, 0.0, 0, 0.0), ok, ok, ok];
            if let (Some(x), Some(vr)) = (spool, self.spool) {
                status[1] = (self.set_real.unwrap())(c, &vr, 1, &x);
            }
            status[2] = (self.enter_initialization.unwrap())(c);
            status[3] = (self.exit_initialization.unwrap())(c);
            if status.iter().all(|&s| s == ok) {
                Ok(())
            } else {
                Err(format!("{}: initialization returned {status:?}", self.label))
            }
        }
    }

    fn reset(&self, c: sys::fmi2Component, spool: Option<f64>) -> Result<(), String> {
        // SAFETY: a live component of this binary.
        let s = unsafe { (self.reset.unwrap())(c) };
        if s != sys::fmi2Status_fmi2OK {
            return Err(format!("{}: fmi2Reset returned {s}", self.label));
        }
        self.initialize(c, spool)
    }

    /// `n` times fmi2DoStep(t, 1 ms) + fmi2GetReal(10 outputs) from `*t`; the wall time.
    fn pairs(&self, c: sys::fmi2Component, t: &mut f64, n: usize, values: &mut [f64; 10]) -> Duration {
        self.calls(c, t, n, values, Calls::Pair)
    }

    /// `n` times the calls of `what`; the wall time.
    fn calls(&self, c: sys::fmi2Component, t: &mut f64, n: usize, values: &mut [f64; 10], what: Calls) -> Duration {
        let (do_step, get_real) = (self.do_step.unwrap(), self.get_real.unwrap());
        let vrs = self.outputs.as_ptr();
        let (step, get) = match what {
            Calls::Pair => (true, true),
            Calls::DoStep => (true, false),
            Calls::GetReal => (false, true),
        };
        let mut bad = 0;
        let start = Instant::now();
        for _ in 0..n {
            // SAFETY: a live, initialized component; 10 value references and 10 values.
            unsafe {
                if step {
                    bad += (do_step(c, *t, COMM, 1) != sys::fmi2Status_fmi2OK) as usize;
                    *t += COMM;
                }
                if get {
                    bad += (get_real(c, vrs, 10, values.as_mut_ptr()) != sys::fmi2Status_fmi2OK) as usize;
                }
            }
        }
        let elapsed = start.elapsed();
        assert_eq!(bad, 0, "{}: a call failed", self.label);
        black_box(values);
        elapsed
    }

    /// The 1 s sine run through the FMU: fmi2SetReal(spool) + fmi2DoStep + fmi2GetReal(10),
    /// and with `ramped` fmi2SetRealInputDerivatives(spool) before the step (the secant to the
    /// next sample, what a master that interpolates its signals gives).
    /// The run's wall time and the time of each fmi2DoStep.
    fn sine_run(
        &self,
        c: sys::fmi2Component,
        steps: usize,
        command: impl Fn(f64) -> f64,
        ramped: bool,
    ) -> (Duration, Vec<Duration>) {
        let (do_step, get_real, set_real) = (self.do_step.unwrap(), self.get_real.unwrap(), self.set_real.unwrap());
        let set_rate = self.set_input_derivatives.unwrap();
        let vr = self.spool.expect("the IEHA has spool.position");
        let mut values = [0.0; 10];
        let mut bad = 0;
        let mut each = Vec::with_capacity(steps);
        let start = Instant::now();
        for k in 0..steps {
            let t = k as f64 * COMM;
            let x = command(t);
            let rate = (command(t + COMM) - x) / COMM;
            // SAFETY: a live, initialized component; arrays of the stated lengths.
            unsafe {
                bad += (set_real(c, &vr, 1, &x) != sys::fmi2Status_fmi2OK) as usize;
                if ramped {
                    bad += (set_rate(c, &vr, 1, &1, &rate) != sys::fmi2Status_fmi2OK) as usize;
                }
                let step_start = Instant::now();
                bad += (do_step(c, t, COMM, 1) != sys::fmi2Status_fmi2OK) as usize;
                each.push(step_start.elapsed());
                bad += (get_real(c, self.outputs.as_ptr(), 10, values.as_mut_ptr()) != sys::fmi2Status_fmi2OK) as usize;
            }
        }
        let elapsed = start.elapsed();
        assert_eq!(bad, 0, "{}: a call of the sine run failed", self.label);
        black_box(values);
        (elapsed, each)
    }

    fn free(&self, c: sys::fmi2Component) {
        // SAFETY: a live component, not used afterwards.
        unsafe { (self.free_instance.unwrap())(c) }
    }
}

/// The same loop as [`Fmu::pairs`] over a trivial dlopened C function called twice.
fn bare_pairs(f: unsafe extern "C" fn() -> *const std::ffi::c_char, pairs: usize) -> Duration {
    let f = black_box(f);
    let start = Instant::now();
    for _ in 0..pairs {
        // SAFETY: fmi2GetTypesPlatform takes nothing and returns a static string.
        unsafe {
            black_box(f());
            black_box(f());
        }
    }
    start.elapsed()
}

fn spool() -> f64 {
    -0.95 * Parameters::table_2_1().carriage.e_max
}

/// The 2 Hz sine command of amplitude 0.8 Emax.
fn sine(t: f64) -> f64 {
    0.8 * Parameters::table_2_1().carriage.e_max * (2.0 * std::f64::consts::PI * 2.0 * t).sin()
}

/// The wall times of the Fig. 2.9 run through the rlib, the same steps at the same times as
/// the FMU's run in `full` (a master's time, accumulated step by step).
struct RlibRun {
    /// advance + outputs every 1 ms for `steps` (the transient, as the FMU pairs).
    transient: Duration,
    /// Then `steady` more steps of advance + outputs (the model's work of a steady pair).
    steady_pair: Duration,
    /// Then `steady` more steps of advance only.
    steady_step: Duration,
    /// Then `gets` evaluations of the outputs at that one state.
    outputs: Duration,
}

fn rlib_step_run(steps: usize, steady: usize, gets: usize) -> RlibRun {
    let mut m = Ieha::new(Parameters::table_2_1(), 0.0);
    m.inputs.spool_position = spool();
    let mut t = 0.0;
    let mut run = |n: usize, outputs: bool| {
        let start = Instant::now();
        for _ in 0..n {
            m.advance(t + COMM).expect("the rlib run");
            t += COMM;
            if outputs {
                black_box(m.outputs());
            }
        }
        start.elapsed()
    };
    let transient = run(steps, true);
    let steady_pair = run(steady, true);
    let steady_step = run(steady, false);
    let start = Instant::now();
    for _ in 0..gets {
        black_box(black_box(&m).outputs());
    }
    RlibRun { transient, steady_pair, steady_step, outputs: start.elapsed() }
}

/// Where the Fig. 2.9 run's time goes: the first 1 ms, 1..10 ms, 10..200 ms (rlib, with
/// the pieces of each); best of `reps`.
fn rlib_phases(reps: usize) -> ([Duration; 3], [u64; 3]) {
    let mut best = [Duration::MAX; 3];
    let mut pieces = [0; 3];
    for _ in 0..reps {
        let mut m = Ieha::new(Parameters::table_2_1(), 0.0);
        m.inputs.spool_position = spool();
        let mut done = 0;
        for (i, range) in [1..=1, 2..=10, 11..=200].into_iter().enumerate() {
            let start = Instant::now();
            for k in range {
                m.advance(k as f64 * COMM).expect("the rlib run");
                black_box(m.outputs());
            }
            best[i] = best[i].min(start.elapsed());
            let total = m.solver_stats().pieces;
            pieces[i] = total - done;
            done = total;
        }
    }
    (best, pieces)
}

/// A sine run on the model itself: its wall time, the time of each step and the counters.
struct SineRun {
    total: Duration,
    each: Vec<Duration>,
    stats: ieha::solver::IntegratorStats,
}

/// The slowest step of runs that repeat the same steps (`each`: every run's step times),
/// each step timed by the least of its runs: a step's work is the same in every run, and a
/// neighbour's burst on the machine only adds to one run's time.
fn slowest_step<'a>(each: impl IntoIterator<Item = &'a [Duration]>) -> Duration {
    let mut least: Vec<Duration> = Vec::new();
    for run in each {
        if least.is_empty() {
            least = run.to_vec();
        }
        least.iter_mut().zip(run).for_each(|(l, &d)| *l = (*l).min(d));
    }
    least.into_iter().max().unwrap_or_default()
}

/// The sine run on the model itself; `ramped`: the spool follows the secant to the next
/// sample over each step (`Inputs::spool_rate`, what fmi2SetRealInputDerivatives sets).
fn rlib_sine_run(params: &Parameters, steps: usize, ramped: bool) -> SineRun {
    let mut m = Ieha::new(params.clone(), 0.0);
    let mut each = Vec::with_capacity(steps);
    let start = Instant::now();
    for k in 0..steps {
        let t = k as f64 * COMM;
        m.inputs.ramps_at(t);
        m.inputs.spool_position = sine(t);
        if ramped {
            m.inputs.spool_rate = (sine(t + COMM) - sine(t)) / COMM;
        }
        let step_start = Instant::now();
        m.advance((k + 1) as f64 * COMM).expect("the rlib sine run");
        each.push(step_start.elapsed());
        black_box(m.outputs());
    }
    SineRun { total: start.elapsed(), each, stats: m.solver_stats() }
}

/// The per-piston model (20 pistons) on the held sine: (best wall time, the least of the
/// slowest step by [`slowest_step`], the counters) over `reps` runs of `steps` steps.
fn per_piston_sine(reps: usize, steps: usize) -> (Duration, Duration, ieha::solver::IntegratorStats) {
    let mut params = Parameters::table_2_1();
    params.model.pump = ieha::model::params::PumpModel::Pistons;
    let runs: Vec<SineRun> = (0..reps).map(|_| rlib_sine_run(&params, steps, false)).collect();
    let best = runs.iter().map(|r| r.total).min().unwrap_or_default();
    let worst = slowest_step(runs.iter().map(|r| r.each.as_slice()));
    (best, worst, runs[0].stats)
}

/// VmRSS of this process [KiB].
fn rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// Child process: `count` instances, each instantiated, initialized and stepped once.
/// Prints `memory <rss before KiB> <rss after KiB> <instantiate ns> <init ns> <first step ns>`.
fn memory_child(dir: &Path, count: usize) {
    let fmu = Fmu::load("memory-child", dir).unwrap();
    let spool = fmu.spool.map(|_| spool());
    // Warm up the loader and the allocator with one instance, freed before measuring.
    let c = fmu.instantiate("warm-up").unwrap();
    fmu.initialize(c, spool).unwrap();
    fmu.free(c);
    let mut components = Vec::with_capacity(count);
    let names: Vec<String> = (0..count).map(|i| format!("instance-{i}")).collect();
    let before = rss_kib();
    let (mut t_inst, mut t_init, mut t_step) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let mut values = [0.0; 10];
    for name in &names {
        let t = Instant::now();
        let c = fmu.instantiate(name).unwrap();
        t_inst += t.elapsed();
        let t = Instant::now();
        fmu.initialize(c, spool).unwrap();
        t_init += t.elapsed();
        let mut time = 0.0;
        t_step += fmu.pairs(c, &mut time, 1, &mut values);
        components.push(c);
    }
    let after = rss_kib();
    let per = |d: Duration| d.as_nanos() as f64 / count as f64;
    println!("memory {before} {after} {} {} {}", per(t_inst), per(t_init), per(t_step));
    for c in components {
        fmu.free(c);
    }
}

struct MemoryResult {
    bytes_per_instance: f64,
    instantiate_ns: f64,
    init_ns: f64,
    first_step_ns: f64,
}

fn measure_memory(dir: &Path, count: usize) -> Result<MemoryResult, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = std::process::Command::new(exe)
        .arg("--memory-child")
        .arg(dir)
        .arg(count.to_string())
        .output()
        .map_err(|e| format!("cannot start the memory child: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("memory "))
        .ok_or_else(|| format!("the memory child failed: {}{}", text, String::from_utf8_lossy(&out.stderr)))?;
    let v: Vec<f64> = line.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    if v.len() != 5 {
        return Err(format!("unexpected memory line: {line}"));
    }
    Ok(MemoryResult {
        bytes_per_instance: (v[1] - v[0]) * 1024.0 / count as f64,
        instantiate_ns: v[2],
        init_ns: v[3],
        first_step_ns: v[4],
    })
}

/// An FMU file unpacked into a temporary directory that lives as long as the value.
fn unpack(path: &Path) -> Result<fmi::fmi2::import::Fmi2Import, String> {
    fmi::import::from_path::<fmi::fmi2::import::Fmi2Import>(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn fmu_from_env(var: &str) -> Option<PathBuf> {
    std::env::var_os(var).map(PathBuf::from).filter(|p| p.is_file())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--memory-child") {
        memory_child(Path::new(&args[i + 1]), args[i + 2].parse().unwrap());
        return;
    }
    if bench_mode() { full() } else { smoke() }
}

/// `cargo test`: a few calls on whatever FMU exists (none: nothing to do); no timing kept.
fn smoke() {
    let ieha = fmu_from_env("IEHA_BENCH_IEHA_FMU").or_else(|| fmu_from_env("IEHA_FMU")).or_else(|| {
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu/ieha.fmu")).filter(|p| p.is_file())
    });
    let null = fmu_from_env("IEHA_BENCH_NULL_FMU").or_else(|| {
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench/fmu/null.fmu")).filter(|p| p.is_file())
    });
    let mut ran = 0;
    for (label, path) in [("ieha", ieha), ("null", null)] {
        let Some(path) = path else {
            println!("fmi_host smoke run: no {label} FMU to load, skipped");
            continue;
        };
        let unpacked = unpack(&path).unwrap();
        let fmu = Fmu::load(if label == "ieha" { "ieha" } else { "null" }, unpacked.archive_path()).unwrap();
        let spool = fmu.spool.map(|_| spool());
        let c = fmu.instantiate("smoke").unwrap();
        fmu.initialize(c, spool).unwrap();
        let mut t = 0.0;
        let mut values = [0.0; 10];
        fmu.pairs(c, &mut t, 5, &mut values);
        assert!(values.iter().all(|v| v.is_finite()));
        fmu.reset(c, spool).unwrap();
        if fmu.spool.is_some() {
            fmu.sine_run(c, 3, sine, true);
        }
        fmu.free(c);
        let m = measure_memory(unpacked.archive_path(), 3).unwrap();
        assert!(m.instantiate_ns > 0.0);
        ran += 1;
    }
    println!("fmi_host smoke run: {ran} passed, 0 failed");
}

fn full() {
    let (Some(ieha_path), Some(null_path)) = (fmu_from_env("IEHA_BENCH_IEHA_FMU"), fmu_from_env("IEHA_BENCH_NULL_FMU"))
    else {
        panic!("set IEHA_BENCH_IEHA_FMU and IEHA_BENCH_NULL_FMU to the packaged FMUs (cargo xtask bench does)");
    };
    let ieha_dir = unpack(&ieha_path).unwrap();
    let null_dir = unpack(&null_path).unwrap();

    // Memory first, in child processes (nothing else runs meanwhile); not in a quick run.
    let quick = quick_mode();
    let (mem_ieha, mem_null) = if quick {
        (Err("not measured in a quick run".to_string()), Err("not measured in a quick run".to_string()))
    } else {
        eprintln!("bench: memory, {INSTANCES} instances per process");
        (measure_memory(ieha_dir.archive_path(), INSTANCES), measure_memory(null_dir.archive_path(), INSTANCES))
    };

    let ieha = Fmu::load("ieha", ieha_dir.archive_path()).unwrap();
    let null = Fmu::load("null", null_dir.archive_path()).unwrap();
    pin_to_one_core();

    // FMI overhead and the real-time factors, interleaved so that a noisy neighbour hits
    // every variant alike; best of the repetitions.
    eprintln!("bench: fmi2DoStep + fmi2GetReal(10) from a dlopen host, and real-time factors");
    const STEP_RUN: usize = 200; // the Fig. 2.9 run, 0.2 s
    const STEADY: usize = 200; // then 0.2 s more at steady state
    const SINE_RUN: usize = 1000; // 1 s
    const FLOOR_PAIRS: usize = 20_000;
    const GETS: usize = 2_000;
    let ci = ieha.instantiate("bench-ieha").unwrap();
    ieha.initialize(ci, Some(spool())).unwrap();
    let cn = null.instantiate("bench-null").unwrap();
    null.initialize(cn, None).unwrap();
    let mut tn = 0.0;
    let mut values = [0.0; 10];
    let sine_fixed = {
        let mut p = Parameters::table_2_1();
        p.solver.tolerance = 0.0;
        p
    };
    let mut samples: std::collections::BTreeMap<&str, Vec<Duration>> = Default::default();
    let mut push = |key: &'static str, d: Duration| samples.entry(key).or_default().push(d);
    let sine_stats = rlib_sine_run(&Parameters::table_2_1(), SINE_RUN, false).stats;
    let sine_ramped_stats = rlib_sine_run(&Parameters::table_2_1(), SINE_RUN, true).stats;
    let sine_fixed_stats = rlib_sine_run(&sine_fixed, SINE_RUN, false).stats;
    let start = Instant::now();
    let mut reps = 0;
    // Every held sine run's step times through the FMU, for its slowest step.
    let mut sine_steps: Vec<Vec<Duration>> = Vec::new();
    let (min_reps, budget) = if quick { (3, Duration::ZERO) } else { (15, Duration::from_secs(10)) };
    while reps < min_reps || (reps < 200 && start.elapsed() < budget) {
        push("bare", bare_pairs(null.get_types_platform, FLOOR_PAIRS));
        push("floor", null.pairs(cn, &mut tn, FLOOR_PAIRS, &mut values));
        push("floor step", null.calls(cn, &mut tn, FLOOR_PAIRS, &mut values, Calls::DoStep));
        push("floor get", null.calls(cn, &mut tn, FLOOR_PAIRS, &mut values, Calls::GetReal));
        ieha.reset(ci, Some(spool())).unwrap();
        let mut t = 0.0;
        push("fmu transient", ieha.pairs(ci, &mut t, STEP_RUN, &mut values));
        push("fmu steady pair", ieha.pairs(ci, &mut t, STEADY, &mut values));
        push("fmu steady step", ieha.calls(ci, &mut t, STEADY, &mut values, Calls::DoStep));
        push("fmu get", ieha.calls(ci, &mut t, GETS, &mut values, Calls::GetReal));
        let rlib = rlib_step_run(STEP_RUN, STEADY, GETS);
        push("rlib transient", rlib.transient);
        push("rlib steady pair", rlib.steady_pair);
        push("rlib steady step", rlib.steady_step);
        push("rlib outputs", rlib.outputs);
        ieha.reset(ci, None).unwrap();
        let (total, each) = ieha.sine_run(ci, SINE_RUN, sine, false);
        push("fmu sine", total);
        sine_steps.push(each);
        ieha.reset(ci, None).unwrap();
        push("fmu sine ramped", ieha.sine_run(ci, SINE_RUN, sine, true).0);
        push("rlib sine", rlib_sine_run(&Parameters::table_2_1(), SINE_RUN, false).total);
        push("rlib sine ramped", rlib_sine_run(&Parameters::table_2_1(), SINE_RUN, true).total);
        push("rlib sine fixed", rlib_sine_run(&sine_fixed, SINE_RUN, false).total);
        reps += 1;
    }
    ieha.free(ci);
    null.free(cn);
    let (phases, phase_pieces) = rlib_phases(reps);
    let pistons_sine = (!quick).then(|| {
        eprintln!("bench: the per-piston model on the held sine");
        per_piston_sine(3, SINE_RUN)
    });

    // Best and median per call (or per iteration), in ns.
    let ns = |key: &str, n: usize| {
        let t = summarize(samples[key].clone());
        (t.best.as_nanos() as f64 / n as f64, t.median.as_nanos() as f64 / n as f64)
    };
    let (bare_ns, bare_med) = ns("bare", FLOOR_PAIRS);
    let (floor_ns, floor_med) = ns("floor", FLOOR_PAIRS);
    let (floor_step_ns, _) = ns("floor step", FLOOR_PAIRS);
    let (floor_get_ns, _) = ns("floor get", FLOOR_PAIRS);
    let (fmu_ns, fmu_med) = ns("fmu transient", STEP_RUN);
    let (rlib_ns, rlib_med) = ns("rlib transient", STEP_RUN);
    let (fmu_pair_ns, fmu_pair_med) = ns("fmu steady pair", STEADY);
    let (rlib_pair_ns, rlib_pair_med) = ns("rlib steady pair", STEADY);
    let (fmu_steady_ns, fmu_steady_med) = ns("fmu steady step", STEADY);
    let (rlib_steady_ns, rlib_steady_med) = ns("rlib steady step", STEADY);
    let (fmu_get_ns, fmu_get_med) = ns("fmu get", GETS);
    let (rlib_outputs_ns, _) = ns("rlib outputs", GETS);
    let (fmu_sine_ns, _) = ns("fmu sine", SINE_RUN);
    let fmu_sine_worst_ns = slowest_step(sine_steps.iter().map(Vec::as_slice)).as_nanos() as f64;
    let (rlib_sine_ns, _) = ns("rlib sine", SINE_RUN);
    let (fmu_sine_ramped_ns, _) = ns("fmu sine ramped", SINE_RUN);
    let (rlib_sine_ramped_ns, _) = ns("rlib sine ramped", SINE_RUN);
    let (rlib_sine_fixed_ns, _) = ns("rlib sine fixed", SINE_RUN);
    // The layer's share of an IEHA call pair: what fmi2DoStep + fmi2GetReal(10) cost beyond
    // the model's own work for the same pair, Ieha::advance + Ieha::outputs (its evaluation
    // of every output, the ten included), on the same steps at the same times, in the steady
    // state (0.2 .. 0.4 s), where both are short and their difference least noisy.
    let layer_ns = fmu_pair_ns - rlib_pair_ns;
    // The "old definition" row, for comparison: fmi2DoStep beyond advance (0.4 .. 0.6 s) plus
    // the whole fmi2GetReal(10) after a step, physics included (the steady pair less the
    // steady step: the get alone, repeated at one state, reads what the first kept).
    let step_layer_ns = fmu_steady_ns - rlib_steady_ns;
    let get_after_step_ns = fmu_pair_ns - fmu_steady_ns;
    let old_layer_ns = step_layer_ns + get_after_step_ns;
    let layer_transient_ns = fmu_ns - rlib_ns;
    let rtf = |ns_per_ms_step: f64| 1e6 / ns_per_ms_step;
    let spread = |best: f64, median: f64| format!("best of {reps}, median/best {}", sig(median / best));
    let met = layer_ns <= 2.0 * floor_ns;
    let old_met = old_layer_ns <= 2.0 * floor_ns;
    let stats = |s: &ieha::solver::IntegratorStats| {
        format!(
            "pieces {} ({} accepted over the tolerance where halving went no further or was futile), rejected {}, jac {}, rhs {}, newton failures {} (retried in halves)",
            s.pieces,
            s.over_tolerance,
            s.rejected,
            s.method.jacobians,
            s.method.rhs_evaluations,
            s.method.newton_failures
        )
    };

    let dl = "rust-dlopen";
    let mut rows = vec![
        Row::new("fmi-overhead", dl, "bare: 2 calls of a trivial dlopened C function (fmi2GetTypesPlatform)")
            .value(bare_ns, "ns/iteration")
            .note(spread(bare_ns, bare_med)),
        Row::new("fmi-overhead", dl, "floor FMU (fmus/null): fmi2DoStep(1 ms) + fmi2GetReal(10) = the importer floor")
            .value(floor_ns, "ns/pair")
            .note(format!(
                "fmi2DoStep alone {} ns, fmi2GetReal(10) alone {} ns; the layer on a no-op model = floor - bare = {} ns ({}x bare); {}",
                sig(floor_step_ns),
                sig(floor_get_ns),
                sig(floor_ns - bare_ns),
                sig(floor_ns / bare_ns),
                spread(floor_ns, floor_med)
            )),
        Row::new("fmi-overhead", dl, "IEHA FMU: fmi2DoStep(1 ms) + fmi2GetReal(10), Fig. 2.9 run (0.2 s), defaults")
            .value(fmu_ns, "ns/pair")
            .note(format!(
                "IEHA/floor = {}x; IEHA - floor = {} ns (the model's own work); {}",
                sig(fmu_ns / floor_ns),
                sig(fmu_ns - floor_ns),
                spread(fmu_ns, fmu_med)
            )),
        Row::new("fmi-overhead", dl, "IEHA rlib: Ieha::advance(1 ms) + outputs(), same run (the physics)")
            .value(rlib_ns, "ns/step")
            .note(format!(
                "FMU pair - rlib = {} ns on this run (a difference of two noisy numbers); {}",
                sig(layer_transient_ns),
                spread(rlib_ns, rlib_med)
            )),
        Row::new("fmi-overhead", dl, "IEHA FMU fmi2DoStep(1 ms) + fmi2GetReal(10), steady state (0.2 .. 0.4 s)")
            .value(fmu_pair_ns, "ns/pair")
            .note(format!(
                "rlib Ieha::advance(1 ms) + outputs(), the same steps: {} ns ({}); {}",
                sig(rlib_pair_ns),
                spread(rlib_pair_ns, rlib_pair_med),
                spread(fmu_pair_ns, fmu_pair_med)
            )),
        Row::new("fmi-overhead", dl, "IEHA FMU fmi2DoStep(1 ms) alone, steady state (0.4 .. 0.6 s)")
            .value(fmu_steady_ns, "ns/call")
            .note(format!(
                "rlib Ieha::advance(1 ms) alone {} ns ({}): layer part of fmi2DoStep = {} ns; {}",
                sig(rlib_steady_ns),
                spread(rlib_steady_ns, rlib_steady_med),
                sig(step_layer_ns),
                spread(fmu_steady_ns, fmu_steady_med)
            )),
        Row::new("fmi-overhead", dl, "IEHA FMU fmi2GetReal(10) alone, repeated at one state")
            .value(fmu_get_ns, "ns/call")
            .note(format!(
                "after the first call it reads the outputs that call evaluated (kept until the model changes); \
                 right after a step (steady pair - steady step) {} ns; rlib outputs() {} ns; floor FMU's get {} ns; {}",
                sig(get_after_step_ns),
                sig(rlib_outputs_ns),
                sig(floor_get_ns),
                spread(fmu_get_ns, fmu_get_med)
            )),
        Row::new(
            "fmi-overhead",
            dl,
            "IEHA layer overhead per pair = (fmi2DoStep + fmi2GetReal(10)) - (advance + outputs()), steady state",
        )
        .value(layer_ns, "ns/pair")
        .target(format!("<= 2x the importer floor (this definition): {}", if met { "met" } else { "MISSED" }))
        .note(format!(
            "= {}x the floor pair ({} ns); the FMU pair {} ns less the model's own work for it {} ns. \
             Instruction counts: examples/layer_cost.rs under callgrind. Physics = {} % of the FMU pair",
            sig(layer_ns / floor_ns),
            sig(floor_ns),
            sig(fmu_pair_ns),
            sig(rlib_pair_ns),
            sig(100.0 * rlib_pair_ns / fmu_pair_ns)
        )),
        Row::new(
            "fmi-overhead",
            dl,
            "IEHA layer overhead per pair, old definition = (fmi2DoStep - advance) + the whole fmi2GetReal(10)",
        )
        .value(old_layer_ns, "ns/pair")
        .note(format!(
            "= {}x the floor pair ({} against 2x); counts the model's evaluation of the outputs ({} ns in the rlib) \
             as the layer's; of it fmi2GetReal(10) after a step {} ns, fmi2DoStep - advance {} ns",
            sig(old_layer_ns / floor_ns),
            if old_met { "within" } else { "over" },
            sig(rlib_outputs_ns),
            sig(get_after_step_ns),
            sig(step_layer_ns)
        )),
        Row::new("realtime", "fig2.9 step 0.2 s, Table 2.1, defaults", "rlib, 1 ms points")
            .value(rtf(rlib_ns), "x real time")
            .target(format!(">= 1000x: {}", if rtf(rlib_ns) >= 1000.0 { "met" } else { "MISSED" }))
            .note(format!("one core, best of {reps}")),
        Row::new("realtime", "fig2.9 step 0.2 s, Table 2.1, defaults", "rlib, where the time goes: 0-1 ms / 1-10 ms / 10-200 ms")
            .value(phases[0].as_secs_f64() * 1e6, "us in the first 1 ms step")
            .note(format!(
                "{} / {} / {} us wall, {} / {} / {} pieces: {} x real time after the first 10 ms",
                sig(phases[0].as_secs_f64() * 1e6),
                sig(phases[1].as_secs_f64() * 1e6),
                sig(phases[2].as_secs_f64() * 1e6),
                phase_pieces[0],
                phase_pieces[1],
                phase_pieces[2],
                sig(0.19 / phases[2].as_secs_f64())
            )),
        Row::new("realtime", "fig2.9 step 0.2 s, Table 2.1, defaults", "FMU via dlopen, fmi2DoStep(1 ms) + fmi2GetReal(10)")
            .value(rtf(fmu_ns), "x real time")
            .target(format!(">= 1000x: {}", if rtf(fmu_ns) >= 1000.0 { "met" } else { "MISSED" }))
            .note(format!("FMU/rlib cost {}x", sig(fmu_ns / rlib_ns))),
        Row::new("realtime", "2 Hz sine, 0.8 Emax, 1 s, Table 2.1, defaults", "rlib, input set every 1 ms")
            .value(rtf(rlib_sine_ns), "x real time")
            .target(format!(">= 300x: {}", if rtf(rlib_sine_ns) >= 300.0 { "met" } else { "MISSED" }))
            .note(format!("one core, best of {reps}; {}", stats(&sine_stats))),
        Row::new(
            "realtime",
            "2 Hz sine, 0.8 Emax, 1 s, Table 2.1, defaults",
            "FMU via dlopen, fmi2SetReal + fmi2DoStep(1 ms) + fmi2GetReal(10)",
        )
        .value(rtf(fmu_sine_ns), "x real time")
        .target(format!(">= 300x: {}", if rtf(fmu_sine_ns) >= 300.0 { "met" } else { "MISSED" }))
        .note(format!("FMU/rlib cost {}x", sig(fmu_sine_ns / rlib_sine_ns))),
        Row::new("realtime", "2 Hz sine, 0.8 Emax, 1 s, Table 2.1, defaults", "rlib, input set every 1 ms with its rate (a ramp)")
            .value(rtf(rlib_sine_ramped_ns), "x real time")
            .target(format!(">= 300x: {}", if rtf(rlib_sine_ramped_ns) >= 300.0 { "met" } else { "MISSED" }))
            .note(format!("{}x the held input's speed; {}", sig(rlib_sine_ns / rlib_sine_ramped_ns), stats(&sine_ramped_stats))),
        Row::new(
            "realtime",
            "2 Hz sine, 0.8 Emax, 1 s, Table 2.1, defaults",
            "FMU via dlopen, fmi2SetReal + fmi2SetRealInputDerivatives + fmi2DoStep(1 ms) + fmi2GetReal(10)",
        )
        .value(rtf(fmu_sine_ramped_ns), "x real time")
        .target(format!(">= 300x: {}", if rtf(fmu_sine_ramped_ns) >= 300.0 { "met" } else { "MISSED" }))
        .note(format!("FMU/rlib cost {}x", sig(fmu_sine_ramped_ns / rlib_sine_ramped_ns))),
        Row::new(
            "realtime",
            "2 Hz sine, 0.8 Emax, 1 s, Table 2.1, defaults",
            "FMU via dlopen, the slowest fmi2DoStep(1 ms) of the held run",
        )
        .value(fmu_sine_worst_ns / 1e3, "us")
        .target(format!("<= 100 us: {}", if fmu_sine_worst_ns <= 100e3 { "met" } else { "MISSED" }))
        .note(format!("each step the least of its {reps} runs, the slowest of those; the mean step {} us", sig(fmu_sine_ns / 1e3))),
        Row::new("realtime", "2 Hz sine, 0.8 Emax, 1 s, Table 2.1", "rlib, solver.tolerance = 0 (fixed 1 ms grid), for comparison")
            .value(rtf(rlib_sine_fixed_ns), "x real time")
            .note(format!("accuracy not measured for the sine (no reference with a held input); {}", stats(&sine_fixed_stats))),
    ];
    if let Some((pistons_sine, pistons_sine_worst, pistons_sine_stats)) = pistons_sine {
        let row = Row::new("realtime", "2 Hz sine, 0.8 Emax, 1 s, Table 2.1, model.pump = 1 (20 pistons)", "rlib, input set every 1 ms")
        .value(SINE_RUN as f64 * COMM / pistons_sine.as_secs_f64(), "x real time")
        .target(format!(
            ">= 5x: {}; slowest step <= 1 ms: {}",
            if SINE_RUN as f64 * COMM >= 5.0 * pistons_sine.as_secs_f64() { "met" } else { "MISSED" },
            if pistons_sine_worst <= Duration::from_millis(1) { "met" } else { "MISSED" }
        ))
        .note(format!(
            "best of 3; the slowest step {} us (each step the least of its runs), the mean {} us; accuracy not measured (no reference with a held input); {}",
            sig(pistons_sine_worst.as_secs_f64() * 1e6),
            sig(pistons_sine.as_secs_f64() * 1e6 / SINE_RUN as f64),
            stats(&pistons_sine_stats)
        ));
        rows.insert(rows.len() - 1, row);
    }
    for (label, m) in [("IEHA", &mem_ieha), ("floor FMU", &mem_null)].into_iter().filter(|_| !quick) {
        let config = format!("{label}: {INSTANCES} instances, instantiate + setup + init + 1 step each");
        match m {
            Ok(m) => {
                let row = Row::new("memory", "rust-dlopen, one process", &config)
                    .value(m.bytes_per_instance / 1024.0, "KiB/instance (VmRSS)")
                    .note(format!(
                        "fmi2Instantiate {} us, setup + init {} us, first step + get {} us (per instance)",
                        sig(m.instantiate_ns / 1e3),
                        sig(m.init_ns / 1e3),
                        sig(m.first_step_ns / 1e3)
                    ));
                let row = if label == "IEHA" {
                    let ok = m.bytes_per_instance < 64.0 * 1024.0;
                    row.target(format!("< 64 KiB: {}", if ok { "met" } else { "MISSED" }))
                } else {
                    row
                };
                rows.push(row);
                rows.push(
                    Row::new(
                        "memory",
                        "rust-dlopen, one process",
                        &format!("{label}: time to instantiate + initialize"),
                    )
                    .value((m.instantiate_ns + m.init_ns) / 1e3, "us/instance"),
                );
            }
            Err(e) => rows.push(Row::new("memory", "rust-dlopen, one process", &config).note(e.clone())),
        }
    }
    use std::mem::size_of;
    rows.push(
        Row::new("memory", "rlib", "size_of::<ieha::model::Ieha>()")
            .value(size_of::<Ieha>() as f64, "bytes")
            .note("inline size only; its vectors (state, solver workspace) are on the heap"),
    );
    rows.push(
        Row::new("memory", "rlib", "size_of::<ieha::fmu::IehaFmu>()")
            .value(size_of::<ieha::fmu::IehaFmu>() as f64, "bytes"),
    );
    rows.push(
        Row::new("memory", "rlib", "size_of::<ieha::fmi2::Instance<IehaFmu>>()")
            .value(size_of::<ieha::fmi2::Instance<ieha::fmu::IehaFmu>>() as f64, "bytes"),
    );
    write_rows("fmi_host", &rows);
}

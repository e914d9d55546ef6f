//! Bad numbers, concurrency and determinism on the packaged FMU's C API (target/fmu/ieha.fmu
//! or $IEHA_FMU, loaded as tests/c_abi/ loads it: tests/dlopen).
//!
//!     cargo xtask fmu && cargo test --release --test robustness
//!
//! - Every bad number (NaN or infinite inputs, parameters and times, a step size that is not
//!   positive, a communication point off the FMU's time, a step past stopTime, parameters
//!   outside their physical range) is refused with fmi2Error, a message that names the
//!   function and the offending variable and value reaches the logger, and the call changes
//!   nothing: every value and the serialized FMU state are bit-identical before and after,
//!   except the instance's place in the state machine, which fmi2Error moves to the error
//!   state as FMI 2.0 requires. fmi2SetFMUstate back to the state saved before (allowed in
//!   the error state) then continues exactly like an instance that never saw the call.
//!   FMI 2.0 offers fmi2Discard only for a step the FMU attempted and could not complete
//!   (and a status kind a getter does not have); none of these calls is attempted.
//! - Instances in 16 threads at once give the bits of the same runs made one after the other.
//! - Runs are deterministic: again in a fresh instance, after fmi2Reset, and under step
//!   patterns that take the same internal steps; patterns that do not agree to a tolerance.

mod common;
mod dlopen;

use dlopen::{ERROR, Inst, Kind, OK, assert_logged_error, fmu};
use fmi_sys::fmi2 as sys;
use ieha::fmi2::InstanceState;
use std::sync::Barrier;

/// stopTime of the instances that step, and the steps they take before a bad call.
const STOP: f64 = 0.5;
const H: f64 = 1e-3;
const STEPS_BEFORE: usize = 5;

// -------------------------------------------------------------------------------------------
// A standard scenario and the pictures of an instance.

/// Where in its life an instance meets the bad call.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage {
    /// Instantiated, fmi2SetupExperiment(0, STOP) not yet called.
    Instantiated,
    /// fmi2SetupExperiment(0, STOP), fmi2EnterInitializationMode.
    Initialization,
    /// Initialized and stepped STEPS_BEFORE x H with the spool at -0.95 Emax.
    StepComplete,
}

fn e_max() -> f64 {
    fmu().start("carriage.e_max")
}

/// Brings a fresh instance to `stage` (the spool at -0.95 Emax from the start).
fn prepare(i: &Inst, stage: Stage) {
    i.set_ok("spool.position", -0.95 * e_max());
    if stage == Stage::Instantiated {
        return;
    }
    assert_eq!(i.setup(0.0, Some(STOP)), OK);
    assert_eq!(i.enter_initialization(), OK);
    if stage == Stage::Initialization {
        return;
    }
    assert_eq!(i.exit_initialization(), OK);
    for k in 0..STEPS_BEFORE {
        assert_eq!(i.step(k as f64 * H, H), OK, "{}: step {k}", i.name);
    }
}

/// From `stage` to the end of the scenario: initialization completed, then 20 steps of H
/// with the spool reversed at the third and storage mode from the tenth; the outputs after
/// every step, as bits.
fn finish(i: &Inst, stage: Stage) -> Vec<Vec<u64>> {
    if stage == Stage::Instantiated {
        assert_eq!(i.setup(0.0, Some(STOP)), OK, "{}", i.name);
        assert_eq!(i.enter_initialization(), OK, "{}", i.name);
    }
    if stage != Stage::StepComplete {
        assert_eq!(i.exit_initialization(), OK, "{}: fmi2ExitInitializationMode", i.name);
    }
    let t0 = if stage == Stage::StepComplete { STEPS_BEFORE as f64 * H } else { 0.0 };
    let mut trace = Vec::new();
    for k in 0..20 {
        if k == 3 {
            i.set_ok("spool.position", 0.6 * e_max());
        }
        if k == 10 {
            i.set_ok("storage.active", 1.0);
        }
        let t = t0 + k as f64 * H;
        assert_eq!(i.step(t, H), OK, "{}: fmi2DoStep({t}, {H})", i.name);
        trace.push(i.output_bits());
    }
    trace
}

/// What a call may not change: every value (where the getters may be called) and the FMU
/// state, serialized.
struct Picture {
    values: Option<Vec<u64>>,
    bytes: Vec<u8>,
}

fn picture(i: &Inst, readable: bool) -> Picture {
    Picture { values: readable.then(|| i.values()), bytes: i.state_bytes() }
}

/// `after` is `before` but for the instance state, which must have become Error; the
/// serialized states are compared as bytes with that one field set alike.
fn assert_unchanged(before: &Picture, after: &Picture, what: &str) {
    if let (Some(a), Some(b)) = (&before.values, &after.values) {
        assert_eq!(a, b, "{what}: a value changed");
    }
    let (b, mut a) = (dlopen::decode(&before.bytes), dlopen::decode(&after.bytes));
    assert_eq!(dlopen::encode(&b), before.bytes, "the state format does not round-trip");
    assert_eq!(a.state, InstanceState::Error, "{what}: fmi2Error must leave the instance in the error state");
    a.state = b.state;
    assert!(dlopen::encode(&a) == before.bytes, "{what}: the FMU state changed (model, inputs, parameters or times)");
}

// -------------------------------------------------------------------------------------------
// Bad numbers.

type Call = Box<dyn Fn(&Inst) -> sys::fmi2Status>;

struct Case {
    what: String,
    stage: Stage,
    /// Calls that are accepted before the refused one (a parameter fmi2ExitInitializationMode
    /// will refuse); the "before" picture is taken after them.
    setup: Vec<(&'static str, f64)>,
    call: Call,
    /// What the error message must contain: the function, the variable, the value.
    words: Vec<String>,
}

fn set_case(stage: Stage, name: &'static str, value: f64, why: &str) -> Case {
    let function = if fmu().var(name).kind == Kind::Integer { "fmi2SetInteger" } else { "fmi2SetReal" };
    Case {
        what: format!("{function} {name} = {value} in {stage:?}"),
        stage,
        setup: vec![],
        call: Box::new(move |i: &Inst| i.set(name, value)),
        words: vec![format!("{function}: {name} = {value} "), why.to_string(), "no value of this call was set".into()],
    }
}

fn step_case(what: &str, t: f64, h: f64, words: &[String]) -> Case {
    Case {
        what: format!("fmi2DoStep({t}, {h}): {what}"),
        stage: Stage::StepComplete,
        setup: vec![],
        call: Box::new(move |i: &Inst| i.step(t, h)),
        words: [vec!["fmi2DoStep: ".to_string()], words.to_vec()].concat(),
    }
}

fn exit_case(setup: Vec<(&'static str, f64)>, words: &[&str]) -> Case {
    Case {
        what: format!("fmi2ExitInitializationMode after {setup:?}"),
        stage: Stage::Initialization,
        setup,
        call: Box::new(|i: &Inst| i.exit_initialization()),
        words: [vec!["fmi2ExitInitializationMode: invalid parameters: ".to_string()], strings(words)].concat(),
    }
}

fn setup_case(tolerance: Option<f64>, start: f64, stop: Option<f64>, words: &[&str]) -> Case {
    Case {
        what: format!("fmi2SetupExperiment(tolerance {tolerance:?}, start {start}, stop {stop:?})"),
        stage: Stage::Instantiated,
        setup: vec![],
        call: Box::new(move |i: &Inst| i.setup_raw(tolerance, start, stop)),
        words: [vec!["fmi2SetupExperiment: ".to_string()], strings(words)].concat(),
    }
}

fn strings(words: &[&str]) -> Vec<String> {
    words.iter().map(|w| w.to_string()).collect()
}

fn cases() -> Vec<Case> {
    let t = STEPS_BEFORE as f64 * H; // the FMU's time in the step-complete stage
    let not_finite = "is not a finite number";
    let mut cases = Vec::new();
    // NaN and infinite inputs, between steps and before initialization.
    for stage in [Stage::StepComplete, Stage::Initialization, Stage::Instantiated] {
        cases.push(set_case(stage, "spool.position", f64::NAN, not_finite));
        cases.push(set_case(stage, "load.force", f64::INFINITY, not_finite));
        cases.push(set_case(stage, "load.position", f64::NEG_INFINITY, not_finite));
        cases.push(set_case(stage, "load.velocity", f64::NAN, not_finite));
    }
    // One bad value among good ones: nothing of the call is stored.
    cases.push(Case {
        what: "fmi2SetReal of a good spool position and a NaN load force".into(),
        stage: Stage::StepComplete,
        setup: vec![],
        call: Box::new(|i: &Inst| {
            let f = fmu();
            i.set_real(&[f.vr("spool.position"), f.vr("load.force")], &[0.3 * e_max(), f64::NAN])
        }),
        words: strings(&["fmi2SetReal: load.force = NaN ", not_finite, "no value of this call was set"]),
    });
    // NaN and infinite parameters, and parameters outside their declared (physical) range,
    // before and in the initialization mode.
    for stage in [Stage::Instantiated, Stage::Initialization] {
        cases.push(set_case(stage, "load.mass", f64::NAN, not_finite));
        cases.push(set_case(stage, "cylinder.area_a", f64::INFINITY, not_finite));
        cases.push(set_case(stage, "solver.step", f64::NEG_INFINITY, not_finite));
        cases.push(set_case(stage, "pump.clearance", f64::NAN, not_finite));
        cases.push(set_case(stage, "load.mass", -1.0, "is below its minimum 0.001"));
        cases.push(set_case(stage, "carriage.mass", -0.091, "is below its minimum 0.0001"));
        cases.push(set_case(stage, "pump.piston_mass", -4.5e-4, "is below its minimum 0"));
        cases.push(set_case(stage, "cylinder.area_b", -1e-4, "is below its minimum 0.000001"));
        cases.push(set_case(stage, "pump.supply_pressure", -1e5, "is below its minimum 0"));
        cases.push(set_case(stage, "solver.step", 0.0, "is below its minimum 0.00000005"));
        cases.push(set_case(stage, "valve.discharge_coefficient", 1.5, "is above its maximum 1"));
        cases.push(set_case(stage, "pump.pistons", 0.0, "is below its minimum 1"));
        cases.push(set_case(stage, "pump.pistons", -3.0, "is below its minimum 1"));
        // Zero areas and masses, and vanishing ones: below each physical lower bound.
        cases.push(set_case(stage, "cylinder.area_a", 0.0, "is below its minimum 0.000001"));
        cases.push(set_case(stage, "carriage.area", 0.0, "is below its minimum 0.0000001"));
        cases.push(set_case(stage, "pump.piston_area", 0.0, "is below its minimum 0.00000001"));
        cases.push(set_case(stage, "load.mass", 0.0, "is below its minimum 0.001"));
        cases.push(set_case(stage, "fluid.viscosity", 5e-324, "is below its minimum 0.00001"));
    }
    // Physical consistency, checked when the initialization ends: an empty carriage chamber,
    // a clearance as wide as the piston, too few pistons for the per-piston pump, a rod
    // outside its stroke, a tolerance too small for Newton.
    cases.push(exit_case(
        vec![("carriage.volume", 1e-10), ("carriage.dead_volume", 0.0)],
        &["a carriage chamber would be empty at the stop"],
    ));
    cases.push(exit_case(vec![("solver.tolerance", 1e-300)], &["solver.tolerance (1e-300)", "at least 1e-12"]));
    // Within its declared max (1 mm), the clearance can still exceed a small piston's radius
    // (1e-6 m2: 0.56 mm); above the max, fmi2SetReal refuses it at once.
    cases.push(exit_case(
        vec![("pump.piston_area", 1e-6), ("pump.clearance", 9e-4)],
        &["pump.clearance (0.0009 m)", "piston radius"],
    ));
    cases.push(set_case(Stage::Instantiated, "pump.clearance", 3e-3, "is above its maximum 0.001"));
    cases.push(exit_case(vec![("model.pump", 1.0), ("pump.pistons", 2.0)], &["pump.pistons = 2", "at least 3"]));
    cases.push(exit_case(vec![("cylinder.initial_position", 0.3)], &["cylinder.initial_position (0.3 m)"]));
    cases.push(exit_case(
        vec![("pump.supply_pressure", 1e5)],
        &["pump.supply_pressure (100000 Pa)", "accumulator.precharge_pressure (500000 Pa)"],
    ));
    // Bad times of fmi2SetupExperiment.
    cases.push(setup_case(None, f64::NAN, None, &["startTime NaN", not_finite]));
    cases.push(setup_case(None, f64::INFINITY, None, &["startTime inf", not_finite]));
    cases.push(setup_case(None, 0.0, Some(f64::NAN), &["stopTime NaN"]));
    cases.push(setup_case(None, 1.0, Some(0.5), &["stopTime 0.5", "not below startTime 1"]));
    cases.push(setup_case(Some(f64::NAN), 0.0, None, &["tolerance NaN"]));
    cases.push(setup_case(Some(-1e-6), 0.0, None, &["tolerance -0.000001"]));
    // Step sizes that are not positive numbers; communication points off the FMU's time.
    let positive = |got: &str| vec!["communicationStepSize must be positive".to_string(), format!("got {got}")];
    cases.push(step_case("zero step", t, 0.0, &positive("0")));
    cases.push(step_case("negative step", t, -H, &positive("-0.001")));
    cases.push(step_case("negative zero step", t, -0.0, &positive("-0")));
    let finite = |words: &str| vec![words.to_string(), "must be finite".to_string()];
    cases.push(step_case("NaN step", t, f64::NAN, &finite("communicationStepSize NaN")));
    cases.push(step_case("infinite step", t, f64::INFINITY, &finite("communicationStepSize inf")));
    cases.push(step_case("NaN time", f64::NAN, H, &finite("currentCommunicationPoint NaN")));
    cases.push(step_case("infinite time", f64::NEG_INFINITY, H, &finite("currentCommunicationPoint -inf")));
    let mismatch = |point: f64| vec![format!("currentCommunicationPoint {point} s does not match the FMU's time ")];
    cases.push(step_case("time behind the FMU", t - H, H, &mismatch(t - H)));
    cases.push(step_case("time ahead of the FMU", t + H, H, &mismatch(t + H)));
    cases.push(step_case("time at the start", 0.0, H, &mismatch(0.0)));
    let off = t * (1.0 + 1e-6); // 1e-6 relative: a thousand times the FMU's tolerance
    cases.push(step_case("time off by 1e-6 relative", off, H, &mismatch(off)));
    // Steps past stopTime, by far and by a microsecond.
    let past = |end: f64| vec![format!("the step ends at {end} s, past the stopTime {STOP} s")];
    cases.push(step_case("a step past stopTime", t, 1.0, &past(t + 1.0)));
    let just = STOP - t + 1e-6;
    cases.push(step_case("a step just past stopTime", t, just, &past(t + just)));
    cases
}

#[test]
fn bad_numbers_are_errors_that_say_what_and_change_nothing() {
    let mut failures = Vec::new();
    for (n, case) in cases().into_iter().enumerate() {
        let what = &case.what;
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let i = Inst::new(&format!("bad-{n}"));
            prepare(&i, case.stage);
            for &(name, value) in &case.setup {
                i.set_ok(name, value);
            }
            let readable = case.stage != Stage::Instantiated;
            let before = picture(&i, readable);
            let since = i.log_count();
            assert_eq!((case.call)(&i), ERROR, "{what}: the status");
            assert_logged_error(&i, since, &case.words);
            // In the error state the getters answer (for debugging): nothing moved.
            let after = picture(&i, readable);
            assert_unchanged(&before, &after, what);
            // The state saved before the call restores the stage (fmi2SetFMUstate is allowed in
            // the error state), and the run continues as if the call had never been made.
            assert_eq!(i.restore(&before.bytes), OK, "{what}: fmi2SetFMUstate after the error");
            for &(name, _) in &case.setup {
                i.set_ok(name, fmu().start(name));
            }
            let reference = Inst::new(&format!("bad-{n}-reference"));
            prepare(&reference, case.stage);
            assert_eq!(finish(&i, case.stage), finish(&reference, case.stage), "{what}: the run after the restore");
        }));
        if let Err(e) = result {
            let message =
                e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()));
            failures.push(format!("{what}: {}", message.unwrap_or_default()));
        }
    }
    assert!(failures.is_empty(), "{} cases failed:\n{}", failures.len(), failures.join("\n"));
}

/// Every bound of modelDescription.xml is enforced by the setters, and every parameter whose
/// range is physical declares one: the only Real parameters without a min are those whose
/// range depends on other parameters (checked at fmi2ExitInitializationMode) or has none.
#[test]
fn every_declared_bound_is_enforced_and_the_physical_ranges_are_declared() {
    let f = fmu();
    // cylinder.initial_position lies within +/- cylinder.stroke/2; a wall may be anywhere.
    let unbounded = ["cylinder.initial_position", "load.wall_position"];
    for v in f.vars.iter().filter(|v| v.causality == fmi::fmi2::schema::Causality::Parameter) {
        if v.kind == Kind::Real {
            assert_eq!(v.min.is_none(), unbounded.contains(&v.name.as_str()), "{}: min {:?}", v.name, v.min);
        }
    }
    // The spool's position lies within the largest stops the model admits (carriage.e_max's
    // max); forces and a host's motion take either sign, unbounded.
    let spool = f.var("spool.position");
    assert_eq!((spool.min, spool.max), (Some(-0.01), Some(0.01)));
    assert_eq!(f.var("carriage.e_max").max, spool.max);
    for name in ["load.force", "load.position", "load.velocity"] {
        assert_eq!((f.var(name).min, f.var(name).max), (None, None), "{name}");
    }
    let i = Inst::new("bounds");
    let mut checked = 0;
    for v in f.vars.iter().filter(|v| matches!(v.causality, fmi::fmi2::schema::Causality::Parameter)) {
        let below = v.min.map(|min| (min - min.abs().max(1.0), "is below its minimum"));
        let above = v.max.map(|max| (max + max.abs().max(1.0), "is above its maximum"));
        for (value, why) in [below, above].into_iter().flatten() {
            let since = i.log_count();
            assert_eq!(i.set(&v.name, value), ERROR, "{} = {value}", v.name);
            assert_logged_error(&i, since, &[format!("{} = {value} {why}", v.name)]);
            assert_eq!(i.reset(), OK);
            checked += 1;
        }
        // The bounds themselves are valid values.
        for bound in [v.min, v.max].into_iter().flatten() {
            assert_eq!(i.set(&v.name, bound), OK, "{} = {bound}", v.name);
        }
        assert_eq!(i.reset(), OK);
    }
    assert!(checked > 50, "only {checked} bounds");
}

// -------------------------------------------------------------------------------------------
// Concurrency.

/// A run: options and parameters, then `steps` communication steps of `h` with input
/// changes along the way; returns the outputs after every step and the final FMU state.
#[derive(Clone, Debug)]
struct Run {
    settings: Vec<(&'static str, f64)>,
    spool: f64,
    force: f64,
    /// Steps at which storage mode toggles.
    toggles: Vec<usize>,
    h: f64,
    steps: usize,
}

impl Run {
    fn execute(&self, i: &Inst) -> (Vec<Vec<u64>>, Vec<u8>) {
        for &(name, value) in &self.settings {
            i.set_ok(name, value);
        }
        i.set_ok("spool.position", self.spool * e_max());
        i.set_ok("load.force", self.force);
        i.initialize(None);
        let mut storage = false;
        let mut trace = Vec::with_capacity(self.steps);
        let mut t = 0.0;
        for k in 0..self.steps {
            if self.toggles.contains(&k) {
                storage = !storage;
                i.set_ok("storage.active", storage as i32 as f64);
            }
            if k == self.steps / 2 {
                i.set_ok("spool.position", -0.7 * self.spool * e_max());
            }
            assert_eq!(i.step(t, self.h), OK, "{}: fmi2DoStep({t}, {})", i.name, self.h);
            t += self.h;
            trace.push(i.output_bits());
        }
        (trace, i.state_bytes())
    }
}

/// 16 different runs: the averaged model with different inputs, loads and step sizes, the
/// per-piston pump and the dynamic distributors.
fn sixteen_runs() -> Vec<Run> {
    (0..16)
        .map(|k| {
            let x = k as f64;
            let mut settings = vec![("load.mass", 2.0 + x), ("load.viscous_friction", 10.0 * x)];
            let (mut h, mut steps) = (if k % 3 == 0 { 1e-3 } else { 0.37e-3 }, 120);
            match k % 4 {
                1 => {
                    settings.extend([("model.pump", 1.0), ("pump.pistons", 5.0 + x)]);
                    (h, steps) = (1e-3, 25);
                }
                2 => settings.push(("model.distributor", (k % 3) as f64)),
                _ => {}
            }
            Run {
                settings,
                spool: -0.95 + 0.12 * x,
                force: 5.0 * x - 20.0,
                toggles: if k % 2 == 1 { vec![steps / 4, steps * 3 / 4] } else { vec![] },
                h,
                steps,
            }
        })
        .collect()
}

#[test]
fn sixteen_threads_give_the_bits_of_the_same_runs_in_sequence() {
    let runs = sixteen_runs();
    let sequential: Vec<_> =
        runs.iter().enumerate().map(|(k, run)| run.execute(&Inst::new(&format!("sequential-{k}")))).collect();
    // All at once: each thread instantiates, runs and frees its own instance, released together.
    let barrier = Barrier::new(runs.len());
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = runs
            .iter()
            .enumerate()
            .map(|(k, run)| {
                let barrier = &barrier;
                scope.spawn(move || {
                    barrier.wait();
                    run.execute(&Inst::new(&format!("thread-{k}")))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("a thread panicked")).collect()
    });
    for (k, ((trace_s, state_s), (trace_p, state_p))) in sequential.iter().zip(&parallel).enumerate() {
        assert_eq!(trace_s.len(), runs[k].steps);
        assert!(trace_s == trace_p, "run {k} ({:?}): outputs differ between the sequence and the threads", runs[k]);
        assert!(state_s == state_p, "run {k}: the final FMU states differ");
    }
    // The runs really differ from each other (no instance saw another's inputs).
    for a in 0..runs.len() {
        for b in a + 1..runs.len() {
            assert_ne!(sequential[a].0.last(), sequential[b].0.last(), "runs {a} and {b}");
        }
    }
}

/// No global mutable state in the FMU's source: no `static mut`, no thread-locals, no
/// statics of types with interior mutability (test modules, at the end of a file after
/// `#[cfg(test)]`, may keep a log capture).
#[test]
fn the_source_has_no_global_mutable_state() {
    let forbidden = [
        "static mut",
        "thread_local!",
        "lazy_static!",
        "Mutex<",
        "RwLock<",
        "OnceLock<",
        "OnceCell<",
        "LazyLock<",
        "LazyCell<",
        "RefCell<",
        "Cell<",
        "Atomic",
        "UnsafeCell",
    ];
    let mut found = Vec::new();
    let mut files = 0;
    let mut pending = vec![std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/src"))];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                pending.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            files += 1;
            let text = std::fs::read_to_string(&path).unwrap();
            let code = text.split("#[cfg(test)]").next().unwrap();
            for (n, line) in code.lines().enumerate() {
                let line = line.split("//").next().unwrap();
                let is_static = line.contains("static ") && !line.contains("&'static") && !line.contains("'static ");
                if forbidden.iter().any(|w| line.contains(w)) && (is_static || line.contains("thread_local!")) {
                    found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
                }
                if line.contains("static mut") {
                    found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(files > 20, "only {files} source files found");
    assert!(found.is_empty(), "global mutable state:\n{}", found.join("\n"));
}

// -------------------------------------------------------------------------------------------
// Determinism.

/// The outputs at the communication points every `every` seconds of a run in steps
/// `pattern` (repeated), with the inputs changed at fixed times; and the final FMU state.
/// The input times and `every` must be communication points of the pattern.
fn patterned(settings: &[(&'static str, f64)], pattern: &[f64], stop: f64, every: f64, name: &str) -> Patterned {
    // Storage mode with a dynamic distributor is left out here: its determinism, by
    // instance and after fmi2Reset, is `storage_mode_with_a_dynamic_distributor_runs`.
    let storage = !settings.iter().any(|&(n, v)| n == "model.distributor" && v != 0.0);
    let i = Inst::new(name);
    for &(n, value) in settings {
        i.set_ok(n, value);
    }
    i.set_ok("spool.position", -0.95 * e_max());
    i.set_ok("load.force", 15.0);
    i.initialize(None);
    let mut samples = Vec::new();
    let (mut t, mut k) = (0.0f64, 0usize);
    // Input changes at a third and two thirds of the run (rounded onto `every`).
    let first = (stop / 3.0 / every).round() * every;
    let second = (2.0 * stop / 3.0 / every).round() * every;
    let at = |t: f64, mark: f64| (t - mark).abs() < 1e-9 * every;
    while t < stop - 1e-9 * every {
        if at(t, first) {
            i.set_ok("spool.position", 0.8 * e_max());
            i.set_ok("storage.active", storage as i32 as f64);
        }
        if at(t, second) {
            i.set_ok("storage.active", 0.0);
            i.set_ok("load.force", -10.0);
        }
        let h = pattern[k % pattern.len()];
        assert_eq!(i.step(t, h), OK, "{name}: fmi2DoStep({t}, {h})");
        t += h;
        k += 1;
        let n = (t / every).round();
        if (t - n * every).abs() < 1e-9 * every {
            samples.push((n as usize, i.output_bits()));
        }
    }
    Patterned { samples, state: i.state_bytes() }
}

/// A serialized FMU state with the times of the instance (the master's clock) left out.
fn model_state(bytes: &[u8]) -> Vec<u8> {
    let mut s = dlopen::decode(bytes);
    (s.time, s.last_successful_time) = (0.0, 0.0);
    dlopen::encode(&s)
}

struct Patterned {
    /// (index of the point, k*every; the outputs there as bits).
    samples: Vec<(usize, Vec<u64>)>,
    state: Vec<u8>,
}

/// What the patterns of one configuration share: a name, the settings, the patterns, the
/// spacing of their common points and the length of the run.
type Group<'a> = (&'a str, &'a [(&'static str, f64)], Vec<Vec<f64>>, f64, f64);

#[test]
fn patterns_that_take_the_same_internal_steps_are_bit_identical() {
    // (settings, the internal grid step, patterns whose points all lie on that grid, the
    // spacing of the points all patterns share, the length of the run)
    let averaged: &[(&str, f64)] = &[];
    let half_grid: &[(&str, f64)] = &[("solver.step", 5e-4)];
    let pistons: &[(&str, f64)] = &[("model.pump", 1.0), ("pump.pistons", 10.0), ("solver.step", 1e-4)];
    let distributor: &[(&str, f64)] = &[("model.distributor", 1.0), ("solver.step", 5e-4)];
    let groups: [Group; 4] = [
        // The default grid of 1 ms: 1 ms, 2 ms, 4 ms and 1 + 3 + 2 ms meet every 12 ms.
        (
            "averaged, 1 ms grid",
            averaged,
            vec![vec![1e-3], vec![2e-3], vec![4e-3], vec![1e-3, 3e-3, 2e-3]],
            12e-3,
            0.144,
        ),
        // solver.step = 0.5 ms: 1 ms x 100 against 0.5 ms x 200.
        ("averaged, 0.5 ms grid", half_grid, vec![vec![1e-3], vec![5e-4], vec![5e-4, 1.5e-3]], 2e-3, 0.1),
        // The per-piston pump on a grid of 0.1 ms (below its port bound of 0.16 ms).
        (
            "per-piston pump, 0.1 ms grid",
            pistons,
            vec![vec![1e-4], vec![5e-4], vec![1e-3], vec![2e-4, 3e-4]],
            1e-3,
            0.03,
        ),
        ("rotary distributor, 0.5 ms grid", distributor, vec![vec![5e-4], vec![1e-3], vec![2.5e-3]], 5e-3, 0.06),
    ];
    for (what, settings, patterns, every, stop) in groups {
        let runs: Vec<Patterned> = patterns
            .iter()
            .enumerate()
            .map(|(k, p)| patterned(settings, p, stop, every, &format!("{what} {k}")))
            .collect();
        let reference = &runs[0];
        let points = (stop / every).round() as usize;
        assert_eq!(reference.samples.len(), points, "{what}");
        for (k, run) in runs.iter().enumerate().skip(1) {
            let pattern = &patterns[k];
            let shared: Vec<_> =
                run.samples.iter().filter(|(n, _)| reference.samples.iter().any(|(m, _)| m == n)).collect();
            assert_eq!(shared.len(), points, "{what}, pattern {pattern:?}: points on the shared grid");
            for (n, bits) in shared {
                let (_, expected) = reference.samples.iter().find(|(m, _)| m == n).unwrap();
                assert!(bits == expected, "{what}, pattern {pattern:?}: outputs differ at t = {} s", *n as f64 * every);
            }
            // The model's state, bit for bit; the FMU's clock is the master's sum of its steps,
            // which differs in its last bits between patterns.
            assert!(
                model_state(&run.state) == model_state(&reference.state),
                "{what}, pattern {pattern:?}: the final model states differ"
            );
        }
    }
}

#[test]
fn patterns_off_the_internal_grid_agree_to_the_integration_tolerance() {
    // The default grid of 1 ms and solver.tolerance 1e-3. Steps of 0.5 ms and 0.3 ms cut every
    // grid interval into partial steps: other internal steps, the same error control. Each
    // run is within its error bound of the exact solution, so two runs differ by at most the
    // sum of two such errors. The control keeps each step's error below 1e-3 of the states'
    // scales in an RMS norm over the 8 states, which lets one state take up to sqrt(8) times
    // that; two runs, and a few steps of a transient accumulating: bound 2e-2 of each
    // output's range over the run (measured: at most 5e-3, in the carriage velocity). A step
    // that dropped its remainder (0.5 ms of each 1 ms) would be off by half the motion.
    let stop = 0.06;
    let every = 3e-3;
    let reference = patterned(&[], &[1e-3], stop, every, "grid");
    let names: Vec<&str> = fmu()
        .vars
        .iter()
        .filter(|v| v.kind == Kind::Real && v.causality == fmi::fmi2::schema::Causality::Output)
        .map(|v| v.name.as_str())
        .collect();
    for pattern in [vec![5e-4], vec![3e-4], vec![7e-4, 2.3e-3]] {
        let run = patterned(&[], &pattern, stop, every, "off-grid");
        assert_eq!(run.samples.len(), reference.samples.len(), "{pattern:?}");
        let mut worst = (0.0f64, "");
        for (j, name) in names.iter().enumerate() {
            let values = |r: &Patterned| r.samples.iter().map(|(_, b)| f64::from_bits(b[j])).collect::<Vec<_>>();
            let (a, b) = (values(&reference), values(&run));
            let range = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let difference = a.iter().zip(&b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            if range > 0.0 {
                let relative = difference / range;
                if relative > worst.0 {
                    worst = (relative, name);
                }
                assert!(relative <= 2e-2, "{pattern:?}: {name} differs by {relative:.3e} of its range");
            }
        }
        println!("steps {pattern:?} against 1 ms: largest difference {:.2e} of the range, in {}", worst.0, worst.1);
    }
}

#[test]
fn runs_repeat_bit_for_bit_in_new_instances_and_after_reset() {
    for (what, settings) in [
        ("averaged", vec![]),
        ("per-piston pump", vec![("model.pump", 1.0), ("pump.pistons", 7.0)]),
        ("linear distributor", vec![("model.distributor", 2.0)]),
    ] {
        let toggles = if what.contains("distributor") { vec![] } else { vec![8, 20] };
        let run = Run { settings: settings.clone(), spool: -0.9, force: 12.0, toggles, h: 0.7e-3, steps: 40 };
        let first = run.execute(&Inst::new(&format!("{what} first")));
        assert!(first == run.execute(&Inst::new(&format!("{what} second"))), "{what}: a second instance differs");
        // One instance: the run, a different run, an error, each followed by fmi2Reset.
        let i = Inst::new(&format!("{what} reused"));
        assert!(run.execute(&i) == first, "{what}: the first run of the reused instance differs");
        assert_eq!(i.reset(), OK);
        let other = Run { settings: vec![("load.mass", 3.0), ("pump.pistons", 12.0)], spool: 0.5, ..run.clone() };
        assert!(other.execute(&i).0 != first.0, "{what}: another run gives the same outputs");
        assert_eq!(i.reset(), OK);
        assert!(run.execute(&i) == first, "{what}: the run after fmi2Reset from another run differs");
        assert_eq!(i.set("spool.position", f64::NAN), ERROR);
        assert_eq!(i.reset(), OK);
        assert!(run.execute(&i) == first, "{what}: the run after fmi2Reset from the error state differs");
    }
}

/// Storage mode with a dynamic passive distributor: the bypassed butterfly is held
/// (circuit/detailed/mod.rs, "Storage"; tests/physics_distributor.rs checks the hold), since left
/// free between lines joined to Rp and Ratm it would slam into its stop, where no step
/// succeeds. Both pumps, both distributors, through normal, storage and normal again, at the
/// host's 1 ms step; and deterministic: a second instance, and the first after fmi2Reset,
/// give the same bits at every step and the same final FMU state (the runs
/// `patterns_that_take_the_same_internal_steps_are_bit_identical` leaves out).
#[test]
fn storage_mode_with_a_dynamic_distributor_runs() {
    for pump in [0.0, 1.0] {
        for distributor in [1.0, 2.0] {
            let what = format!("model.pump = {pump}, model.distributor = {distributor}");
            let run = |i: &Inst| {
                i.set_ok("model.pump", pump);
                i.set_ok("model.distributor", distributor);
                i.set_ok("spool.position", -0.95 * e_max());
                i.initialize(None);
                let mut trace = Vec::with_capacity(400);
                for k in 0..400 {
                    match k {
                        100 => i.set_ok("storage.active", 1.0),
                        300 => i.set_ok("storage.active", 0.0),
                        _ => {}
                    }
                    assert_eq!(i.step(k as f64 * H, H), OK, "{what}: step {k}");
                    trace.push(i.output_bits());
                }
                (trace, i.state_bytes())
            };
            let i = Inst::new(&what);
            let first = run(&i);
            let (status, outputs) = i.get_real(&fmu().outputs());
            assert_eq!(status, OK);
            assert!(outputs.iter().all(|y| y.is_finite()), "{what}: {outputs:?}");
            assert!(run(&Inst::new(&format!("{what}, again"))) == first, "{what}: a second instance differs");
            assert_eq!(i.reset(), OK);
            assert!(run(&i) == first, "{what}: the run after fmi2Reset differs");
        }
    }
}

/// A zero mass, which would make the rod's acceleration infinite, is below load.mass's
/// physical lower bound: fmi2SetReal refuses it, and no derivative is ever infinite.
#[test]
fn a_value_that_would_make_a_derivative_infinite_is_refused_naming_it() {
    let i = Inst::new("zero mass");
    let since = i.log_count();
    assert_eq!(i.set("load.mass", 0.0), ERROR);
    assert_logged_error(&i, since, &strings(&["fmi2SetReal: load.mass = 0 is below its minimum 0.001"]));
    let i = Inst::new("lightest mass");
    i.set_ok("load.mass", 1e-3);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_initialization(), OK);
    let (status, values) = i.get_real(&[fmu().vr("der(rod.velocity)")]);
    assert_eq!(status, OK);
    assert!(values[0].is_finite());
}

/// Every Real parameter at each end of its declared range (or at +/-1e300 where the XML
/// declares none) either runs the Fig. 2.9 step for 50 ms with finite outputs, or is refused
/// (fmi2SetReal or fmi2ExitInitializationMode: fmi2Error), or ends in fmi2Discard; each
/// refusal and discard with a message. Never a crash, never a NaN: the maxima declared in
/// modelDescription.xml are what keeps the equations from overflowing (accumulator.gas_volume
/// = 1e304 would give an infinite stored energy).
#[test]
fn every_parameter_at_the_ends_of_its_range_runs_or_is_refused_with_a_message() {
    let f = fmu();
    let (mut ran, mut refused, mut discarded) = (Vec::new(), Vec::new(), Vec::new());
    // solver.step and solver.tolerance are the integrator's settings, not physics (their
    // ends only make a run long: 1e-9 s steps): tests/c_abi/ covers them.
    let physical = |v: &&dlopen::Var| !v.name.starts_with("solver.");
    for v in
        f.vars.iter().filter(|v| v.kind == Kind::Real && v.causality == dlopen::Causality::Parameter).filter(physical)
    {
        for value in [v.min.unwrap_or(-1e300), v.max.unwrap_or(1e300)] {
            let what = format!("{} = {value:e}", v.name);
            let i = Inst::new(&what);
            let since = i.log_count();
            let mut status = i.set_real(&[v.vr], &[value]);
            if status == OK {
                // Within the stops of this instance's carriage.e_max.
                let e_max = if v.name == "carriage.e_max" { value } else { e_max() };
                i.set_ok("spool.position", -0.95 * e_max);
                assert_eq!(i.setup(0.0, None), OK, "{what}");
                assert_eq!(i.enter_initialization(), OK, "{what}");
                status = i.exit_initialization();
            }
            if status != OK {
                assert_eq!(status, ERROR, "{what}");
                assert!(!i.log_since(since).is_empty(), "{what}: refused without a message");
                refused.push(what);
                continue;
            }
            let mut k = 0;
            while k < 50 && status == OK {
                status = i.step(k as f64 * H, H);
                k += 1;
            }
            if status == OK {
                let (status, outputs) = i.get_real(&f.outputs());
                assert_eq!(status, OK, "{what}: {:?}", i.log_since(since));
                assert!(outputs.iter().all(|y| y.is_finite()), "{what}: {outputs:?}");
                ran.push(what);
            } else {
                assert_eq!(status, dlopen::DISCARD, "{what}: {:?}", i.log_since(since));
                assert!(i.log_since(since).iter().any(|m| m.text.contains("discarded")), "{what}");
                // Outputs stay readable and finite at the last good communication point.
                let (_, outputs) = i.get_real(&f.outputs());
                assert!(outputs.iter().all(|y| y.is_finite()), "{what}: {outputs:?}");
                discarded.push(what);
            }
        }
    }
    println!("ran {}, refused {}, discarded {}: {discarded:?}", ran.len(), refused.len(), discarded.len());
    assert!(ran.len() > refused.len() + discarded.len());
}

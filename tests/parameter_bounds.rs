//! Every parameter at either end of its declared range, alone, on the packaged FMU's C API
//! (tests/dlopen): a 1 ms step completes within [`STEP_TIME_LIMIT`], with both pump forms.
//!
//!     cargo xtask fmu && cargo test --release --test parameter_bounds -- --nocapture
//!
//! The declared min/max of modelDescription.xml are what the model and its solver can serve;
//! a value inside them must not make a step pathologically slow, nor let a step produce a
//! value that is not finite. `--nocapture` prints the time of every case, the figures of
//! docs/robustness.md.

mod common;
mod dlopen;

use dlopen::{Causality, DISCARD, ERROR, Inst, Kind, OK, fmu};
use std::time::{Duration, Instant};

/// The longest a 1 ms step may take at any parameter bound. Generous: the slowest bound
/// measured (solver.step = 5e-8 s with the per-piston pump) takes 0.56 s, a seventh of it, on
/// the development machine (docs/robustness.md), so a machine several times slower or busy
/// with other work does not trip it; the ranges declared before took 19 s there (a grid of
/// 1e-9 s with the per-piston pump).
const STEP_TIME_LIMIT: Duration = Duration::from_secs(4);
const H: f64 = 1e-3;

/// One case: a parameter at a bound, with one pump form.
struct Outcome {
    what: String,
    /// "ran", "discarded" or "refused" (by fmi2ExitInitializationMode, with a message).
    how: &'static str,
    time: Duration,
}

/// Sets `name` = `value` with `model.pump` = `pump` on a fresh instance, initializes it
/// with the spool at -0.95 Emax (a transient from the first step) and takes one 1 ms step.
fn run_case(name: &str, value: f64, pump: i32) -> Outcome {
    let f = fmu();
    let what = format!("{name} = {value:e}, model.pump = {pump}");
    let i = Inst::new(&what);
    let since = i.log_count();
    i.set_ok("model.pump", f64::from(pump));
    assert_eq!(i.set(name, value), OK, "{what}: a declared bound is a valid value");
    // Within the stops of this instance's carriage.e_max.
    let e_max = if name == "carriage.e_max" { value } else { f.start("carriage.e_max") };
    i.set_ok("spool.position", -0.95 * e_max);
    assert_eq!(i.setup(0.0, None), OK, "{what}");
    assert_eq!(i.enter_initialization(), OK, "{what}");
    let start = Instant::now();
    let status = i.exit_initialization();
    if status != OK {
        assert_eq!(status, ERROR, "{what}");
        let log = i.log_since(since);
        assert!(log.iter().any(|m| m.text.contains("fmi2ExitInitializationMode")), "{what}: refused without a message");
        return Outcome { what, how: "refused", time: start.elapsed() };
    }
    let status = i.step(0.0, H);
    let time = start.elapsed();
    let (read, outputs) = i.get_real(&f.outputs());
    assert_eq!(read, OK, "{what}: the outputs after the step: {:?}", i.log_since(since));
    assert!(outputs.iter().all(|y| y.is_finite()), "{what}: {outputs:?}");
    let how = match status {
        OK => "ran",
        DISCARD => {
            assert!(i.log_since(since).iter().any(|m| m.text.contains("discarded")), "{what}: no message");
            "discarded"
        }
        other => panic!("{what}: fmi2DoStep returned {other}: {:?}", i.log_since(since)),
    };
    Outcome { what, how, time }
}

/// The bounds of every Real and Integer parameter (model.pump's are the two forms), each
/// with both pump forms.
#[test]
fn every_parameter_at_either_bound_completes_a_step_in_bounded_time() {
    let f = fmu();
    let mut outcomes = Vec::new();
    for v in f.vars.iter().filter(|v| v.causality == Causality::Parameter && v.kind != Kind::Boolean) {
        let bounds: Vec<f64> = [v.min, v.max].into_iter().flatten().collect();
        for value in bounds {
            let pumps: &[i32] = if v.name == "model.pump" { &[value as i32] } else { &[0, 1] };
            for &pump in pumps {
                outcomes.push(run_case(&v.name, value, pump));
            }
        }
    }
    outcomes.sort_by_key(|o| std::cmp::Reverse(o.time));
    for o in &outcomes {
        println!("{:>10.3} ms  {:<9}  {}", o.time.as_secs_f64() * 1e3, o.how, o.what);
    }
    let slow: Vec<String> = outcomes
        .iter()
        .filter(|o| o.time > STEP_TIME_LIMIT)
        .map(|o| format!("{}: {:.2} s", o.what, o.time.as_secs_f64()))
        .collect();
    assert!(slow.is_empty(), "steps slower than {STEP_TIME_LIMIT:?}:\n{}", slow.join("\n"));
    let ran = outcomes.iter().filter(|o| o.how == "ran").count();
    assert!(ran > outcomes.len() / 2, "only {ran} of {} cases ran", outcomes.len());
}

/// The smallest positive double (a denormal, 5e-324) of every Real parameter is refused by
/// fmi2SetReal where the parameter has a physical lower bound above it, and otherwise either
/// refused by fmi2ExitInitializationMode with a message (solver.tolerance, which is 0 or at
/// least 1e-12) or run with finite outputs, with both pump forms.
#[test]
fn a_vanishing_parameter_is_refused_with_a_message_or_runs() {
    let f = fmu();
    let tiny = f64::from_bits(1);
    let mut refused_at_set = Vec::new();
    for v in f.vars.iter().filter(|v| v.causality == Causality::Parameter && v.kind == Kind::Real) {
        if v.min.is_some_and(|min| tiny < min) {
            let i = Inst::new(&format!("{} = 5e-324", v.name));
            let since = i.log_count();
            assert_eq!(i.set(&v.name, tiny), ERROR, "{} = 5e-324", v.name);
            dlopen::assert_logged_error(&i, since, &["fmi2SetReal", &v.name, "below its minimum"]);
            refused_at_set.push(v.name.as_str());
        } else {
            for pump in [0, 1] {
                let outcome = run_case(&v.name, tiny, pump);
                println!("{:<9}  {}", outcome.how, outcome.what);
            }
        }
    }
    for name in ["fluid.viscosity", "fluid.density", "fluid.transition_pressure", "carriage.e_max"] {
        assert!(refused_at_set.contains(&name), "{name} = 5e-324 is not refused by fmi2SetReal");
    }
    // solver.tolerance: 0 is no error control; 5e-324 is refused, naming the rule.
    assert_eq!(run_case("solver.tolerance", 0.0, 1).how, "ran");
    let i = Inst::new("solver.tolerance = 5e-324");
    let since = i.log_count();
    i.set_ok("solver.tolerance", tiny);
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_initialization(), OK);
    assert_eq!(i.exit_initialization(), ERROR);
    dlopen::assert_logged_error(&i, since, &["fmi2ExitInitializationMode", "solver.tolerance", "at least 1e-12"]);
}

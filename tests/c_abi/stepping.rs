//! fmi2DoStep over time: the communication point compared with a tolerance, a late start
//! time, the last successful time, and a step the model cannot complete discarded.

use crate::dlopen::{self, DISCARD, ERROR, Inst, OK, assert_logged_error, lib};
use crate::fixture::fmu;
use fmi_sys::fmi2 as sys;

/// Masters accumulate time differently (t += h, k*h, integer nanoseconds as libcosim does):
/// each is the same communication point within rounding, and the FMU accepts all of them.
#[test]
fn communication_points_are_compared_with_a_tolerance() {
    let i = Inst::ready("master-time", -0.95, None);
    let h = 1e-3;
    let mut sum = 0.0;
    for k in 0..1000u64 {
        let candidates = [sum, k as f64 * h, (k * 1_000_000) as f64 * 1e-9];
        let t = candidates[(k % 3) as usize];
        assert_eq!(i.step(t, h), OK, "step {k}: t = {t} ({candidates:?})");
        sum += h;
    }
    // A genuinely different time is still refused.
    assert_eq!(i.step(sum + 1e-6, h), ERROR, "a communication point 1 us off");
}

#[test]
fn last_successful_time_is_the_end_of_the_last_good_step() {
    let i = Inst::ready("last-time", -0.95, None);
    assert_eq!(i.last_successful_time(), (OK, 0.0), "before any step");
    let mut t = 0.0;
    for h in [1e-3, 2.5e-4, 7e-5, 1e-3, 3.3e-3] {
        assert_eq!(i.step(t, h), OK);
        t += h;
        assert_eq!(i.last_successful_time(), (OK, t), "after the step to {t}");
    }
    // Other kinds have no Real value; fmi2Terminated is false.
    let mut v = 0.0;
    let mut b: sys::fmi2Boolean = 7;
    // SAFETY: valid out-pointers.
    unsafe {
        let s = lib().fmi2GetRealStatus(i.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut v);
        assert_eq!(s, DISCARD, "fmi2GetRealStatus(fmi2DoStepStatus)");
        let s = lib().fmi2GetBooleanStatus(i.c, sys::fmi2StatusKind_fmi2Terminated, &mut b);
        assert_eq!((s, b), (OK, 0), "fmi2GetBooleanStatus(fmi2Terminated)");
        assert_eq!(lib().fmi2Terminate(i.c), OK);
    }
    assert_eq!(i.last_successful_time(), (OK, t), "after fmi2Terminate");
    assert_eq!(i.get_real(&fmu().outputs).0, OK, "final values after fmi2Terminate");
    assert_eq!(i.step(t, 1e-3), ERROR, "fmi2DoStep after fmi2Terminate");
    assert_eq!(i.reset(), OK);
}

/// A step the model cannot complete (the explicit RK4 at a step far beyond its stability
/// limit) is discarded: fmi2Discard, the FMU keeps its state at the step's start, and the
/// last successful time says so.
#[test]
fn a_failed_step_is_discarded_and_reported() {
    let f = fmu();
    let i = Inst::new("discard");
    // SAFETY: arrays of one element.
    unsafe {
        assert_eq!(
            lib().fmi2SetInteger(i.c, [f.solver_method_vr].as_ptr(), 1, [1].as_ptr()),
            OK,
            "solver.method = 1 (RK4)"
        );
    }
    assert_eq!(i.set_real(&[f.solver_step_vr], &[1e-3]), OK);
    i.init(-0.95, None);
    let h = 1e-3;
    let mut t = 0.0;
    let mut status = OK;
    let mut before = i.outputs();
    for _ in 0..200 {
        before = i.outputs();
        status = i.step(t, h);
        if status != OK {
            break;
        }
        t += h;
    }
    assert_eq!(status, DISCARD, "RK4 at 1 ms never failed: the test needs another setup");
    assert_eq!(i.last_successful_time(), (OK, t));
    assert_eq!(i.outputs(), before, "a discarded step must leave the state at its start");
    let since = i.log_count();
    let discarded = i.log_since(0);
    assert!(
        discarded.iter().any(|m| m.level == log::Level::Trace && m.text.contains("fmi2DoStep")),
        "the discard is not logged (fmi2Discard arrives at level Trace): {discarded:#?}"
    );
    // SAFETY: a live component.
    assert_eq!(unsafe { lib().fmi2Terminate(i.c) }, OK, "fmi2Terminate after fmi2Discard");
    assert_eq!(i.step(t, h), ERROR, "fmi2DoStep after fmi2Terminate");
    assert_logged_error(&i, since, &["fmi2DoStep"]);
    assert_eq!(i.reset(), OK);
}

/// What docs/fmi.md tells a master to do after fmi2Discard: the instance is in FMI 2.0's
/// stepFailed state, where fmi2DoStep is refused; restoring an FMU state saved before the
/// step returns it to stepComplete at that state, and the run goes on from there (here the
/// same step fails the same way: the discard is the model's, not the call's).
#[test]
fn after_a_discard_a_saved_fmu_state_is_where_the_run_goes_on() {
    let f = fmu();
    let i = Inst::new("discard-restore");
    // SAFETY: arrays of one element.
    unsafe {
        assert_eq!(lib().fmi2SetInteger(i.c, [f.solver_method_vr].as_ptr(), 1, [1].as_ptr()), OK, "RK4");
    }
    assert_eq!(i.set_real(&[f.solver_step_vr], &[1e-3]), OK);
    i.init(-0.95, None);
    let h = 1e-3;
    let (mut t, mut saved) = (0.0, i.get_state());
    let mut saved_outputs = i.outputs();
    let mut status = OK;
    for _ in 0..200 {
        // The state before each step, as a careful master keeps it (the slot is reused).
        i.get_state_into(&mut saved);
        saved_outputs = i.outputs();
        status = i.step(t, h);
        if status != OK {
            break;
        }
        t += h;
    }
    assert_eq!(status, DISCARD, "RK4 at 1 ms never failed: the test needs another setup");
    let since = i.log_count();
    assert_eq!(i.step(t, h), ERROR, "fmi2DoStep in stepFailed");
    assert_logged_error(&i, since, &["fmi2DoStep"]);
    assert_eq!(i.set_state(saved), OK, "fmi2SetFMUstate in stepFailed");
    assert_eq!(i.outputs(), saved_outputs, "the restored state is the one saved before the step");
    assert_eq!(i.step(t, h), DISCARD, "the same step from the same state fails the same way");
    assert_eq!(i.set_state(saved), OK);
    let mut slot = saved;
    assert_eq!(i.free_state(&mut slot), OK);
    assert_eq!(i.reset(), OK);
}

/// A start time far from zero (3e9 s: the time's spacing is 4.8e-7 s) steps as any other:
/// a grid that repeated a point it had reached there would never return from fmi2DoStep.
#[test]
fn a_late_start_time_steps_like_any_other() {
    let f = fmu();
    let position = dlopen::fmu().vr("rod.position");
    let run = |start: f64| {
        let i = Inst::new(&format!("start-{start}"));
        assert_eq!(i.set_real(&[f.spool], &[-0.95 * f.e_max]), OK);
        assert_eq!(i.setup(start, None), OK);
        // SAFETY: a live component.
        unsafe {
            assert_eq!(lib().fmi2EnterInitializationMode(i.c), OK);
            assert_eq!(lib().fmi2ExitInitializationMode(i.c), OK);
        }
        for k in 0..20 {
            assert_eq!(i.step(start + k as f64 * 1e-3, 1e-3), OK, "start {start}, step {k}");
        }
        i.get_real(&[position]).1[0]
    };
    // The same motion as from 0 (the grid's points are rounded to the time's spacing there).
    let (late, early) = (run(3e9), run(0.0));
    assert!(late > 0.0 && (late / early - 1.0).abs() < 1e-3, "rod {late} from 3e9 s against {early} from 0");
}

/// A step the time cannot take is refused with fmi2Error and a message that says why, and
/// changes nothing: at 1e15 s the time's spacing is 0.125 s, so 1e15 + 1e-3 == 1e15; and
/// 5e-324 s at t = 0 is shorter than the resolution of a communication point.
#[test]
fn a_step_that_does_not_advance_the_time_is_refused_and_says_why() {
    let f = fmu();
    let started_at = |start: f64, name: &str| {
        let i = Inst::with_logging(name, false);
        assert_eq!(i.set_real(&[f.spool], &[-0.95 * f.e_max]), OK);
        assert_eq!(i.setup(start, None), OK);
        assert_eq!(i.enter_initialization(), OK);
        assert_eq!(i.exit_initialization(), OK);
        i
    };
    let cases =
        [(1e15, 1e-3, "does not advance the time"), (0.0, 5e-324, "is shorter than"), (0.0, 1e-16, "is shorter than")];
    for (start, h, why) in cases {
        let i = started_at(start, &format!("no-advance-{start}-{h:e}"));
        let before = i.values();
        let since = i.log_count();
        assert_eq!(i.step(start, h), ERROR, "fmi2DoStep({start}, {h:e})");
        assert_logged_error(&i, since, &["fmi2DoStep", why, "communicationStepSize", "take a longer step"]);
        assert_eq!(i.values(), before, "fmi2DoStep({start}, {h:e}) changed a value");
    }
    // A step the time can take, far out and at zero, is taken.
    let far = started_at(1e15, "far-out-long-step");
    assert_eq!(far.step(1e15, 0.25), OK, "a step longer than the spacing at 1e15 s");
    assert_eq!(far.last_successful_time(), (OK, 1e15 + 0.25));
    let near = started_at(0.0, "short-step");
    assert_eq!(near.step(0.0, 1e-9), OK, "a 1 ns step at t = 0");
    assert_eq!(near.step(1e-9, 1e-3), OK);
}

/// A communication step that spans more than 20,000 intervals of the internal grid (20 s at
/// the default 1 ms, 1 ms at the finest grid of 5e-8 s) is refused before any work, with
/// fmi2Error and a message that gives the bound and says what to do; no value changes, and a
/// saved FMU state takes the run on. A step at the bound is taken.
#[test]
fn a_step_longer_than_the_bound_of_internal_steps_is_refused_before_any_work() {
    let f = fmu();
    for (grid, longest) in [(1e-3, 20.0), (5e-8, 1e-3)] {
        let i = Inst::new(&format!("long-step-{grid:e}"));
        assert_eq!(i.set_real(&[f.solver_step_vr], &[grid]), OK);
        i.init(-0.95, None);
        let saved = i.get_state();
        let before = i.values();
        for h in [1e6, longest * 1.001] {
            let since = i.log_count();
            let started = std::time::Instant::now();
            assert_eq!(i.step(0.0, h), ERROR, "fmi2DoStep(0, {h}) at a grid of {grid} s");
            // Generous: the refusal does no work (microseconds); the step itself would take
            // an hour (1e6 s) or 1.001 times the accepted one below.
            assert!(started.elapsed().as_secs_f64() < 1.0, "the refusal took {:?}", started.elapsed());
            assert_logged_error(
                &i,
                since,
                &[
                    "fmi2DoStep",
                    "intervals of the internal grid",
                    "more than the 20000",
                    "take shorter communication steps",
                ],
            );
            assert_eq!(i.values(), before, "fmi2DoStep(0, {h}) changed a value");
            assert_eq!(i.set_state(saved), OK, "fmi2SetFMUstate after the refusal");
        }
        assert_eq!(i.step(0.0, longest), OK, "a step of {longest} s at a grid of {grid} s");
        let mut slot = saved;
        assert_eq!(i.free_state(&mut slot), OK);
    }
}

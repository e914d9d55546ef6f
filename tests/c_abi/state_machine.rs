//! The state machine: an error of every kind, in every state, ends in the error state and
//! fmi2Reset brings a working instance back; the unsupported functions and Model Exchange with
//! the detailed models are errors that say why.

use crate::dlopen::{ERROR, Inst, ME, OK, assert_logged_error, instantiate_raw, lib};
use crate::fixture::{assert_recovers_after_error, fmu, set_integer};
use fmi_sys::fmi2 as sys;
use std::ffi::{CString, c_char};
use std::ptr::null_mut;

#[test]
fn unsupported_functions_are_errors_that_name_themselves() {
    type Case = (&'static str, fn(sys::fmi2Component) -> sys::fmi2Status);
    // SAFETY (all): valid arrays of one element.
    let cases: [Case; 2] = [
        ("fmi2GetDirectionalDerivative", |c| unsafe {
            let (vr, dv) = ([10u32], [1.0]);
            let mut out = [0.0];
            lib().fmi2GetDirectionalDerivative(c, vr.as_ptr(), 1, vr.as_ptr(), 1, dv.as_ptr(), out.as_mut_ptr())
        }),
        ("fmi2CancelStep", |c| unsafe { lib().fmi2CancelStep(c) }),
    ];
    for (name, call) in cases {
        let i = Inst::ready(&format!("unsupported-{name}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        assert_eq!(call(i.c), ERROR, "{name}");
        assert_logged_error(&i, since, &[name]);
        assert_recovers_after_error(&i, name);
    }
}

// -------------------------------------------------------------------------------------------
// Errors of every kind, and the way back.

#[test]
fn after_any_error_reset_restores_a_working_instance() {
    let f = fmu();
    let area_a = f.params.iter().find(|p| p.start == 0.00047124).map(|p| p.vr).unwrap();
    type Case = (&'static str, &'static str, Box<dyn Fn(&Inst) -> sys::fmi2Status>);
    // (what, the function the message must name, the call); the instance has stepped
    // 5 x 1 ms with stopTime 0.5 s.
    let t = 5e-3;
    let cases: Vec<Case> = vec![
        ("time behind the FMU", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t - 1e-3, 1e-3))),
        ("time ahead of the FMU", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t + 1e-3, 1e-3))),
        ("NaN time", "fmi2DoStep", Box::new(|i: &Inst| i.step(f64::NAN, 1e-3))),
        ("NaN step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, f64::NAN))),
        ("infinite step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, f64::INFINITY))),
        ("zero step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, 0.0))),
        ("negative step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, -1e-3))),
        ("a step past stopTime", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, 1.0))),
        ("NaN input", "fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.spool], &[f64::NAN]))),
        ("infinite input", "fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.load_force], &[f64::NEG_INFINITY]))),
        (
            "a fixed parameter after initialization",
            "fmi2SetReal",
            Box::new(move |i: &Inst| i.set_real(&[area_a], &[1e-4])),
        ),
        ("an output", "fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.outputs[0]], &[0.0]))),
        (
            "an Integer parameter after initialization",
            "fmi2SetInteger",
            Box::new(move |i: &Inst| unsafe { lib().fmi2SetInteger(i.c, [f.pistons_vr].as_ptr(), 1, [10].as_ptr()) }),
        ),
        ("fmi2SetupExperiment after initialization", "fmi2SetupExperiment", Box::new(|i: &Inst| i.setup(0.0, None))),
        (
            "fmi2EnterInitializationMode twice",
            "fmi2EnterInitializationMode",
            Box::new(|i: &Inst| unsafe { lib().fmi2EnterInitializationMode(i.c) }),
        ),
        (
            "fmi2ExitInitializationMode twice",
            "fmi2ExitInitializationMode",
            Box::new(|i: &Inst| unsafe { lib().fmi2ExitInitializationMode(i.c) }),
        ),
        (
            "a terminated instance stepped",
            "fmi2DoStep",
            Box::new(move |i: &Inst| unsafe {
                assert_eq!(lib().fmi2Terminate(i.c), OK);
                i.step(t, 1e-3)
            }),
        ),
        (
            "fmi2Terminate twice",
            "fmi2Terminate",
            Box::new(|i: &Inst| unsafe {
                assert_eq!(lib().fmi2Terminate(i.c), OK);
                lib().fmi2Terminate(i.c)
            }),
        ),
        (
            "a serialization buffer too small",
            "fmi2SerializeFMUstate",
            Box::new(|i: &Inst| unsafe {
                let s = i.get_state();
                let mut buf = [0 as c_char; 8];
                lib().fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), buf.len())
            }),
        ),
        (
            "garbage to deserialize",
            "fmi2DeSerializeFMUstate",
            Box::new(|i: &Inst| {
                let mut s = null_mut();
                i.deserialize(b"FMI2STAT garbage", &mut s)
            }),
        ),
        (
            "fmi2CancelStep without a pending step",
            "fmi2CancelStep",
            Box::new(|i: &Inst| unsafe { lib().fmi2CancelStep(i.c) }),
        ),
    ];
    for (what, function, call) in &cases {
        let i = Inst::new(&format!("error-{what}"));
        i.init(-0.95, Some(0.5));
        for k in 0..5 {
            assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
        }
        let since = i.log_count();
        assert_eq!(call(&i), ERROR, "{what}");
        assert_logged_error(&i, since, &[function]);
        assert_recovers_after_error(&i, what);
    }

    // Errors before the step-complete state.
    let i = Inst::new("error-exit-initialization");
    let position = crate::dlopen::fmu().vr("cylinder.initial_position");
    assert_eq!(i.set_real(&[position], &[1.0]), OK, "cylinder.initial_position = 1 m, beyond the stroke's half");
    assert_eq!(i.setup(0.0, None), OK);
    // SAFETY: a live component.
    unsafe {
        assert_eq!(lib().fmi2EnterInitializationMode(i.c), OK);
        let since = i.log_count();
        assert_eq!(lib().fmi2ExitInitializationMode(i.c), ERROR, "invalid parameters");
        assert_logged_error(&i, since, &["fmi2ExitInitializationMode", "cylinder.initial_position"]);
    }
    assert_recovers_after_error(&i, "fmi2ExitInitializationMode with invalid parameters");

    type Early = (&'static str, fn(&Inst) -> sys::fmi2Status);
    // SAFETY (all): a live component.
    let early: [Early; 6] = [
        ("fmi2DoStep before initialization", |i| i.step(0.0, 1e-3)),
        ("fmi2GetReal in the instantiated state", |i| i.get_real(&[fmu().spool]).0),
        ("fmi2Terminate before initialization", |i| unsafe { lib().fmi2Terminate(i.c) }),
        ("fmi2ExitInitializationMode before entering", |i| unsafe { lib().fmi2ExitInitializationMode(i.c) }),
        ("fmi2SetupExperiment with NaN start", |i| i.setup(f64::NAN, None)),
        ("fmi2SetupExperiment with stop < start", |i| i.setup(1.0, Some(0.5))),
    ];
    let i = Inst::new("error-before-initialization");
    for (what, call) in early {
        let since = i.log_count();
        assert_eq!(call(&i), ERROR, "{what}");
        let function = what.split(' ').next().unwrap();
        assert_logged_error(&i, since, &[function]);
        assert_recovers_after_error(&i, what);
        assert_eq!(i.reset(), OK);
    }
}

/// Model Exchange integrates the 13 states of the averaged model: fmi2ExitInitializationMode
/// refuses the per-piston pump, the dynamic distributor and the kinematic load (the host's
/// rod motion comes with communication steps, which Model Exchange has not) with fmi2Error
/// and the reason; the error state's getters still answer, and fmi2Reset brings the
/// averaged model back.
#[test]
fn model_exchange_refuses_the_detailed_models_and_the_kinematic_load() {
    let f = fmu();
    let load_mode = crate::dlopen::fmu().vr("load.mode");
    let states = ["Co-Simulation", "13"];
    for (vr, n, name, words) in [
        (f.model_pump_vr, 1, "model.pump = 1", &states[..]),
        (f.model_distributor_vr, 1, "model.distributor = 1", &states[..]),
        (f.model_distributor_vr, 2, "model.distributor = 2", &states[..]),
        (load_mode, 1, "load.mode = 1", &["kinematic", "needs Co-Simulation"][..]),
    ] {
        let cname = CString::new("me-detailed").unwrap();
        let c = instantiate_raw(cname.as_ptr(), ME, f.guid.as_ptr(), false);
        assert!(!c.is_null());
        let inst = Inst { c, name: "me-detailed".into() };
        assert_eq!(set_integer(&inst, vr, n), OK);
        assert_eq!(inst.setup(0.0, None), OK);
        let since = inst.log_count();
        // SAFETY: a live component, and arrays of the declared sizes.
        unsafe {
            assert_eq!(lib().fmi2EnterInitializationMode(c), OK);
            assert_eq!(inst.get_real(&f.outputs).0, OK, "{name}: initial values");
            assert_eq!(lib().fmi2ExitInitializationMode(c), ERROR, "{name}");
            assert_logged_error(&inst, since, &[&["fmi2ExitInitializationMode", name][..], words].concat());
            let mut x = [0.0; 13];
            assert_eq!(lib().fmi2GetContinuousStates(c, x.as_mut_ptr(), 13), OK, "{name}");
            assert_eq!(lib().fmi2GetDerivatives(c, x.as_mut_ptr(), 13), OK, "{name}");
            assert_eq!(lib().fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), 13), OK, "{name}");
            assert!(inst.log_since(since).iter().all(|m| !m.text.contains("internal error")), "{name}");
            assert_eq!(inst.reset(), OK);
            assert_eq!(inst.setup(0.0, None), OK);
            assert_eq!(lib().fmi2EnterInitializationMode(c), OK);
            assert_eq!(lib().fmi2ExitInitializationMode(c), OK, "{name}: the averaged model after fmi2Reset");
        }
    }
}

//! fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives: inputs that ramp, outputs'
//! rates, and bad arguments refused.

#![expect(clippy::type_complexity, reason = "a test spells out its table of cases where it uses it")]

use crate::dlopen::{self, ERROR, Inst, ME, OK, WARNING, assert_logged_error, instantiate_raw, lib};
use crate::fixture::{assert_recovers_after_error, fmu};
use std::ffi::CString;

/// canInterpolateInputs="true": the spool position and the load force follow the first
/// derivatives fmi2SetRealInputDerivatives gives them, as ramps from the communication
/// point where they were given, until another value or derivative is set.
#[test]
fn input_derivatives_ramp_the_spool_and_the_force() {
    let f = fmu();
    let i = Inst::ready("ramps", 0.0, None);
    let read = || {
        let (s, v) = i.get_real(&[f.spool, f.load_force]);
        assert_eq!(s, OK);
        (v[0], v[1])
    };
    let (rate, force_rate) = (0.2 * f.e_max / 1e-3, 50.0); // 0.2 Emax per ms; 50 N/s
    assert_eq!(i.set_input_derivatives(&[f.spool, f.load_force], &[1, 1], &[rate, force_rate]), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    // fmi2GetReal of an input: what its ramp has reached (to the rounding of X + r*t).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    let (x, force) = read();
    assert!(close(x, rate * 1e-3) && close(force, force_rate * 1e-3), "{x} {force}");
    // The carriage follows the spool: E moved the way X did.
    let (_, e) = i.get_real(&[dlopen::fmu().vr("carriage.eccentricity")]);
    assert!(e[0] > 0.0, "E = {}", e[0]);
    // A value set now restarts the spool's ramp from it; the force's ramp goes on unbroken.
    assert_eq!(i.set_real(&[f.spool], &[0.0]), OK);
    assert_eq!(i.step(1e-3, 1e-3), OK);
    let (x, force) = read();
    assert!(close(x, rate * 1e-3) && close(force, force_rate * 2e-3), "{x} {force}");
    // A rate of zero holds the value reached.
    assert_eq!(i.set_input_derivatives(&[f.spool], &[1], &[0.0]), OK);
    assert_eq!(i.step(2e-3, 1e-3), OK);
    assert!(close(read().0, rate * 1e-3));
    // Derivatives the model does not use: fmi2Warning, logged, nothing changed.
    let since = i.log_count();
    let load_position = dlopen::fmu().vr("load.position");
    assert_eq!(i.set_input_derivatives(&[f.spool], &[2], &[1e3]), WARNING, "order 2");
    assert_eq!(i.set_input_derivatives(&[load_position], &[1], &[1.0]), WARNING, "load.position");
    let warnings = i.log_since(since);
    assert!(
        warnings
            .iter()
            .filter(|m| m.level == log::Level::Warn && m.text.contains("fmi2SetRealInputDerivatives"))
            .count()
            == 2,
        "{warnings:#?}"
    );
    assert_eq!(i.step(3e-3, 1e-3), OK);
    assert!(close(read().0, rate * 1e-3));
    // load.velocity's derivative (kinematic mode's acceleration): its ramp, read back.
    let load_velocity = dlopen::fmu().vr("load.velocity");
    assert_eq!(i.set_input_derivatives(&[load_velocity], &[1], &[2.0]), OK);
    assert_eq!(i.step(4e-3, 1e-3), OK);
    let (_, v) = i.get_real(&[load_velocity]);
    assert!(close(v[0], 2.0 * 1e-3), "load.velocity {}", v[0]);
}

/// maxOutputDerivativeOrder="1": the first derivatives of the outputs after a step, through
/// dlopen: the state's outputs are their rates (rod.position' is rod.velocity, to the bit),
/// the others finite; refused before the first step and for anything but outputs at order 1.
#[test]
fn output_derivatives_are_the_outputs_rates() {
    let f = fmu();
    let md = dlopen::fmu();
    let (position, velocity) = (md.vr("rod.position"), md.vr("rod.velocity"));
    let i = Inst::new("output-derivatives");
    assert_eq!(i.setup(0.0, None), OK);
    // SAFETY: a live component.
    assert_eq!(unsafe { lib().fmi2EnterInitializationMode(i.c) }, OK);
    let since = i.log_count();
    assert_eq!(i.get_output_derivatives(&[position], &[1]).0, ERROR, "initialization mode");
    assert_logged_error(&i, since, &["fmi2GetRealOutputDerivatives"]);
    let i = Inst::ready("output-derivatives", -0.95, None);
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
        let (s, rates) = i.get_output_derivatives(&f.outputs, &vec![1; f.outputs.len()]);
        assert_eq!(s, OK);
        assert!(rates.iter().all(|r| r.is_finite()), "{rates:?}");
        let at = |vr: u32| rates[f.outputs.iter().position(|&o| o == vr).unwrap()];
        assert_eq!(at(position).to_bits(), i.get_real(&[velocity]).1[0].to_bits(), "step {k}");
    }
    // The rod runs out: over the next millisecond its position rises by Simpson's rule on
    // the derivatives at its ends and middle (the velocity grows by a quarter over it; the
    // rule's error, h^4/2880 of the fifth derivative, is far below the 1e-3 asked).
    let (_, y0) = i.get_real(&[position]);
    let mut v = Vec::new();
    for k in 0..3 {
        if k > 0 {
            assert_eq!(i.step(5e-3 + (k - 1) as f64 * 0.5e-3, 0.5e-3), OK);
        }
        v.push(i.get_output_derivatives(&[position], &[1]).1[0]);
    }
    let (_, y1) = i.get_real(&[position]);
    let (mean, simpson) = ((y1[0] - y0[0]) / 1e-3, (v[0] + 4.0 * v[1] + v[2]) / 6.0);
    assert!(v[0] > 0.0 && v[2] > 1.2 * v[0], "{v:?}");
    assert!((mean / simpson - 1.0).abs() < 1e-3, "mean velocity {mean} against {simpson}");
    let cases: [(&str, u32, i32, &str); 4] = [
        ("order 2", position, 2, "this FMU gives the orders 1 to 1"),
        ("order 0", position, 0, "this FMU gives the orders 1 to 1"),
        ("an input", f.spool, 1, "not a continuous Real output"),
        ("an unknown value reference", u32::MAX, 1, "unknown value reference"),
    ];
    for (what, vr, order, words) in cases {
        let i = Inst::ready(&format!("bad-output-derivatives-{what}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        let (s, values) = i.get_output_derivatives(&[vr], &[order]);
        assert_eq!(s, ERROR, "{what}");
        assert!(values[0].is_nan(), "{what}: {values:?} written on an error");
        assert_logged_error(&i, since, &["fmi2GetRealOutputDerivatives", words]);
        assert_recovers_after_error(&i, what);
    }
}

/// fmi2Reset clears the input derivatives (docs/fmi.md): after a reset the instance runs
/// bit for bit as a new one, where a derivative left over would ramp the spool and the force
/// on from their new values.
#[test]
fn reset_clears_the_input_derivatives() {
    let f = fmu();
    let run = |i: &Inst| {
        i.init(-0.5, None);
        let bits: Vec<Vec<u64>> = (0..3)
            .map(|k| {
                assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
                i.output_bits()
            })
            .collect();
        let (s, inputs) = i.get_real(&[f.spool, f.load_force]);
        assert_eq!(s, OK);
        (bits, inputs)
    };
    let fresh = run(&Inst::new("reset-derivatives-fresh"));
    let i = Inst::ready("reset-derivatives", 0.0, None);
    let rate = 0.2 * f.e_max / 1e-3;
    assert_eq!(i.set_input_derivatives(&[f.spool, f.load_force], &[1, 1], &[rate, 50.0]), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    assert_eq!(i.reset(), OK);
    let after = run(&i);
    assert_eq!(after.1, vec![-0.5 * f.e_max, 0.0], "the inputs after the reset do not ramp");
    assert_eq!(after, fresh, "after fmi2Reset the run is a new instance's");
}

/// Bad arguments: fmi2Error, an error message, no derivative of the call set, and the
/// instance recovers through fmi2Reset.
#[test]
fn bad_input_derivatives_are_errors() {
    let f = fmu();
    let output = f.outputs[0];
    let cases: [(&str, Vec<u32>, Vec<i32>, Vec<f64>, &str); 5] = [
        ("order 0", vec![f.spool], vec![0], vec![1.0], "0 is not allowed"),
        ("a NaN", vec![f.spool, f.load_force], vec![1, 1], vec![1.0, f64::NAN], "not a finite number"),
        ("an output", vec![f.spool, output], vec![1, 1], vec![1.0, 1.0], "not a continuous Real input"),
        ("a parameter", vec![f.solver_step_vr], vec![1], vec![1.0], "not a continuous Real input"),
        ("an unknown value reference", vec![u32::MAX], vec![1], vec![1.0], "unknown value reference"),
    ];
    for (what, vrs, orders, values, words) in cases {
        let i = Inst::ready(&format!("bad-derivatives-{what}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        assert_eq!(i.set_input_derivatives(&vrs, &orders, &values), ERROR, "{what}");
        assert_logged_error(&i, since, &["fmi2SetRealInputDerivatives", words, "no derivative of this call was set"]);
        assert_recovers_after_error(&i, what);
    }
    // A Co-Simulation function: refused by a Model Exchange instance.
    let cname = CString::new("me-derivatives").unwrap();
    let c = instantiate_raw(cname.as_ptr(), ME, f.guid.as_ptr(), false);
    assert!(!c.is_null());
    let inst = Inst { c, name: "me-derivatives".into() };
    let since = inst.log_count();
    assert_eq!(inst.set_input_derivatives(&[f.spool], &[1], &[1.0]), ERROR);
    assert_logged_error(&inst, since, &["fmi2SetRealInputDerivatives", "Co-Simulation"]);
}

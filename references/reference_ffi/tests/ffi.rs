//! The C API against the `ieha` rlib: the same rates as the model's own `Dynamics` at a
//! state of a running simulation, the same model from the preset and from start values,
//! the Jacobian against differences, and refused arguments.

use ieha::model::ieha::quadrature;
use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};
use ieha::solver::OdeSystem;
use ieha_reference_ffi::*;
use std::ffi::{CString, c_char};

const N: u32 = 20;
const SPOOL: f64 = -0.95;

fn preset() -> *mut IehaRef {
    let mut error = [0 as c_char; 256];
    let m = unsafe { ieha_ref_new_pistons(N, SPOOL, error.as_mut_ptr(), error.len()) };
    assert!(!m.is_null());
    m
}

/// The rlib's own model of the preset, advanced by our SDIRK2 to `t`: a state of a
/// running simulation (ports open and closed, lines off their initial pressure).
fn advanced(t: f64) -> Ieha {
    let mut p = Parameters::table_2_1();
    p.model.pump = PumpModel::Pistons;
    p.pump.pistons = N;
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = SPOOL * model.params.carriage.e_max;
    model.advance(t).unwrap();
    model
}

#[test]
fn the_ffi_rates_are_the_dynamics_of_the_rlib() {
    let model = advanced(3e-3);
    let (x, q, t) = (model.state(), model.quadratures(), model.time());
    let d = model.dynamics();
    let (mut dx, mut dq) = (vec![0.0; x.len()], vec![0.0; q.len()]);
    d.derivatives(t, x, &mut dx);
    d.quadrature_rates(t, x, &mut dq);

    let m = preset();
    let n = unsafe { ieha_ref_dimension(m) };
    assert_eq!(n, x.len() + quadrature::COUNT);
    assert_eq!(unsafe { ieha_ref_states(m) }, x.len());
    let y: Vec<f64> = x.iter().chain(q).copied().collect();
    let mut dy = vec![f64::NAN; n];
    assert_eq!(unsafe { ieha_ref_derivatives(m, t, y.as_ptr(), dy.as_mut_ptr(), n) }, IEHA_REF_OK);
    let expected: Vec<f64> = dx.iter().chain(&dq).copied().collect();
    // The same code on the same numbers: equal to the bit.
    assert_eq!(dy, expected);
    assert!(dx.iter().any(|v| *v != 0.0) && dq.iter().all(|v| v.is_finite()));

    // The outputs are the model's at its own state.
    let mut out = [f64::NAN; OUTPUT_COUNT];
    assert_eq!(unsafe { ieha_ref_outputs(m, t, y.as_ptr(), n, out.as_mut_ptr(), out.len()) }, IEHA_REF_OK);
    let o = model.outputs();
    assert_eq!(out, [o.piston_pressure, o.pump_flow, o.eccentricity, o.rod_position, o.cylinder_p_a, o.cylinder_p_b]);
    unsafe { ieha_ref_free(m) };
}

#[test]
fn the_preset_is_the_model_of_its_start_values() {
    let e_max = Parameters::table_2_1().carriage.e_max;
    let names: Vec<CString> =
        ["model.pump", "pump.pistons", "spool.position"].iter().map(|s| CString::new(*s).unwrap()).collect();
    let pointers: Vec<*const c_char> = names.iter().map(|s| s.as_ptr()).collect();
    let values = [1.0, N as f64, SPOOL * e_max];
    let mut error = [0 as c_char; 256];
    let by_name = unsafe { ieha_ref_new(pointers.as_ptr(), values.as_ptr(), 3, error.as_mut_ptr(), error.len()) };
    assert!(!by_name.is_null());
    let preset = preset();
    let (a, b) = unsafe { (&*by_name, &*preset) };
    let mut expected = b.model().params.clone();
    expected.solver = a.model().params.solver.clone(); // the FMU's solver start values
    assert_eq!(a.model().params, expected);
    assert_eq!(a.model().inputs, b.model().inputs);
    let n = a.dimension();
    let (mut ya, mut yb) = (vec![0.0; n], vec![0.0; n]);
    unsafe {
        assert_eq!(ieha_ref_initial_state(by_name, ya.as_mut_ptr(), n), IEHA_REF_OK);
        assert_eq!(ieha_ref_initial_state(preset, yb.as_mut_ptr(), n), IEHA_REF_OK);
    }
    assert_eq!(ya, yb);
    unsafe {
        ieha_ref_free(by_name);
        ieha_ref_free(preset);
    }
}

#[test]
fn the_jacobian_predicts_the_rates_of_a_nearby_state() {
    let model = advanced(2e-3);
    let t = model.time();
    let y: Vec<f64> = model.state().iter().chain(model.quadratures()).copied().collect();
    let m = preset();
    let n = y.len();
    let mut jac = vec![0.0; n * n];
    let mut scale = vec![0.0; n];
    unsafe {
        assert_eq!(ieha_ref_jacobian(m, t, y.as_ptr(), jac.as_mut_ptr(), n), IEHA_REF_OK);
        assert_eq!(ieha_ref_scales(m, scale.as_mut_ptr(), n), IEHA_REF_OK);
    }
    assert!(jac.iter().all(|v| v.is_finite()));
    // Central differences column by column, entries relative to the largest of their row
    // (scaled by the states' scales): the size that matters in a Newton step. Forward
    // against central differences on rates that bend sharply (the port flows at small
    // pressure drops: d(line A)/dE differs by 0.3 % of its row between the two here), so a
    // loose bound; a misplaced or transposed block is off by the whole row.
    let rates = |y: &[f64]| {
        let mut dy = vec![0.0; n];
        assert_eq!(unsafe { ieha_ref_derivatives(m, t, y.as_ptr(), dy.as_mut_ptr(), n) }, IEHA_REF_OK);
        dy
    };
    let states = model.state().len();
    for col in (0..states).chain([states + quadrature::ACCUMULATOR_VOLUME]) {
        let h = 1e-8 * scale[col];
        let (mut yp, mut ym) = (y.clone(), y.clone());
        yp[col] += h;
        ym[col] -= h;
        let (fp, fm) = (rates(&yp), rates(&ym));
        for row in 0..n {
            let fd = (fp[row] - fm[row]) / (2.0 * h);
            let row_size = (0..n).map(|c| jac[row * n + c].abs() * scale[c]).fold(1e-300, f64::max);
            assert!(
                (jac[row * n + col] - fd).abs() * scale[col] <= 2e-2 * row_size,
                "d f{row} / d y{col}: {:e} vs differences {fd:e}, {:e} of the row",
                jac[row * n + col],
                (jac[row * n + col] - fd).abs() * scale[col] / row_size
            );
        }
    }
    unsafe { ieha_ref_free(m) };
}

#[test]
fn bad_arguments_are_refused_without_a_crash() {
    let m = preset();
    let n = unsafe { ieha_ref_dimension(m) };
    let y = vec![0.0; n];
    let mut dy = vec![0.0; n];
    unsafe {
        assert_eq!(ieha_ref_dimension(std::ptr::null()), 0);
        assert_eq!(ieha_ref_derivatives(std::ptr::null(), 0.0, y.as_ptr(), dy.as_mut_ptr(), n), IEHA_REF_BAD_ARGUMENT);
        assert_eq!(ieha_ref_derivatives(m, 0.0, std::ptr::null(), dy.as_mut_ptr(), n), IEHA_REF_BAD_ARGUMENT);
        assert_eq!(ieha_ref_derivatives(m, 0.0, y.as_ptr(), dy.as_mut_ptr(), n - 1), IEHA_REF_BAD_ARGUMENT);
        assert_eq!(ieha_ref_jacobian(m, 0.0, y.as_ptr(), std::ptr::null_mut(), n), IEHA_REF_BAD_ARGUMENT);
        assert_eq!(ieha_ref_jacobian(m, 0.0, y.as_ptr(), dy.as_mut_ptr(), usize::MAX), IEHA_REF_BAD_ARGUMENT);
        let mut out = [0.0; OUTPUT_COUNT + 1];
        assert_eq!(ieha_ref_outputs(m, 0.0, y.as_ptr(), n, out.as_mut_ptr(), out.len()), IEHA_REF_BAD_ARGUMENT);
        ieha_ref_free(std::ptr::null_mut());
        ieha_ref_free(m);
    }
    // Refused models: the reason comes back.
    let mut error = [0 as c_char; 128];
    let message = |error: &[c_char]| unsafe { std::ffi::CStr::from_ptr(error.as_ptr()) }.to_string_lossy().into_owned();
    assert!(unsafe { ieha_ref_new_pistons(2, SPOOL, error.as_mut_ptr(), error.len()) }.is_null());
    assert!(message(&error).contains("pistons"), "{}", message(&error));
    let name = CString::new("no.such.variable").unwrap();
    let value = 1.0;
    assert!(unsafe { ieha_ref_new(&name.as_ptr(), &value, 1, error.as_mut_ptr(), error.len()) }.is_null());
    assert!(message(&error).contains("no.such.variable"), "{}", message(&error));
    // Cut to fit a short buffer, still NUL-terminated.
    let mut short = [1 as c_char; 4];
    assert!(unsafe { ieha_ref_new(&name.as_ptr(), &value, 1, short.as_mut_ptr(), short.len()) }.is_null());
    assert_eq!(short[3], 0);
    assert!(unsafe { ieha_ref_new(std::ptr::null(), std::ptr::null(), 1, error.as_mut_ptr(), error.len()) }.is_null());
}

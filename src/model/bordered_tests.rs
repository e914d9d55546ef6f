//! The detailed models' equations as the solver sees them, at the states of running
//! models: the bordered Jacobian (the pistons' columns analytic, `circuit/detailed/pistons.rs`)
//! against differences, and the bordered solve against the dense LU.

use super::params::PumpModel;
use super::{Ieha, Parameters};
use crate::solver::bordered::{BorderedLu, Layout as Bordered};
use crate::solver::dense::DenseLu;
use crate::solver::{JacobianWork, OdeSystem, bordered_jacobian, jacobian};
use nalgebra::DMatrix;

/// Per-piston models on their way through the Fig. 2.9 step: N = 20 with the ideal
/// distributor, N = 10 with the dynamic one, N = 20 in storage mode; states at several
/// times (ports opening and closing, lines swinging), with the model's t and x.
fn running_states() -> Vec<(String, Ieha)> {
    let mut out = Vec::new();
    let base = {
        let mut p = Parameters::table_2_1();
        p.model.pump = PumpModel::Pistons;
        p
    };
    let mut dynamic = base.clone();
    dynamic.pump.pistons = 10;
    dynamic.model.dynamic_distributor = true;
    for (name, params, storage) in
        [("N = 20", base.clone(), false), ("dynamic distributor", dynamic, false), ("storage", base, true)]
    {
        let mut m = Ieha::new(params, 0.0);
        m.inputs.spool_position = -0.95 * m.params.carriage.e_max;
        m.inputs.storage_active = storage;
        for t in [4e-4, 2.1e-3, 7.37e-3, 15.02e-3] {
            m.advance(t).unwrap();
            out.push((format!("{name} at t = {t} s"), m.clone()));
        }
    }
    out
}

#[test]
fn the_bordered_jacobian_is_the_full_forward_difference_one() {
    for (name, m) in running_states() {
        let d = m.dynamics();
        let (t, x) = (m.time(), m.state().to_vec());
        let n = x.len();
        let layout = Bordered { n, locals: d.local_states() };
        assert_eq!(layout.locals, m.params.pump.pistons as usize);
        let mut f = vec![0.0; n];
        d.derivatives(t, &x, &mut f);
        let (mut work, mut structured) = (JacobianWork::default(), Vec::new());
        assert!(bordered_jacobian(&d, t, &x, &f, layout, &mut structured, &mut work));
        let structured = layout.to_dense(&structured);
        // The reference: every column by forward differences (the detailed forms have no
        // dense analytic Jacobian, so `jacobian` differences them all).
        let mut full = DMatrix::zeros(n, n);
        jacobian(&d, t, &x, &f, &mut full, &mut work);
        let mut scale = vec![0.0; n];
        d.scales(&x, &mut scale);
        for col in 0..n {
            for row in 0..n {
                let (a, fd) = (structured[col * n + row], full[(row, col)]);
                if col < layout.leading() {
                    // The same differences: the same bits.
                    assert_eq!(a.to_bits(), fd.to_bits(), "{name}: leading column {col}, row {row}");
                    continue;
                }
                // A piston's column, analytic against forward differences. Their step is
                // delta = sqrt(eps)*|m| on the chamber's whole liquid m = V h(p), a
                // pressure step of delta_p = sqrt(eps)*(beta + p), about 12 Pa; the port
                // law's conductance changes by a relative 1.5*delta_p/p_t over it near its
                // laminar transition p_t = 1 kPa: forward differences are off by up to
                // ~1 % there (truncation), which bounds the tolerance. Entries compared,
                // as in a Newton step, scaled by the column's state scale and relative to
                // the largest scaled entry of their row.
                let fluid = &m.params.fluid;
                let tolerance = 1.5 * f64::EPSILON.sqrt() * (fluid.bulk_modulus + 1e7) / fluid.transition_pressure;
                let row_size = (0..n)
                    .map(|c| full[(row, c)].abs().max(structured[c * n + row].abs()) * scale[c])
                    .fold(1e-300, f64::max);
                assert!(
                    (a - fd).abs() * scale[col] <= tolerance * row_size,
                    "{name}: d f{row} / d x{col}: analytic {a:e}, differences {fd:e} (row size {row_size:e})"
                );
            }
        }
        // The pistons' columns against central differences of a step 1e-7 of their scale
        // (1e-7 of 10 bar: 0.1 Pa): truncation (0.1 Pa/p_t)^2 ~ 1e-8 and
        // rounding eps |f|/h, both far below 1e-6 of a row.
        for col in layout.leading()..n {
            let h = 1e-7 * scale[col];
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[col] += h;
            xm[col] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            d.derivatives(t, &xp, &mut fp);
            d.derivatives(t, &xm, &mut fm);
            for row in 0..n {
                let cd = (fp[row] - fm[row]) / (xp[col] - xm[col]);
                let a = structured[col * n + row];
                let row_size = (0..n).map(|c| structured[c * n + row].abs() * scale[c]).fold(1e-300, f64::max);
                assert!(
                    (a - cd).abs() * scale[col] <= 1e-6 * row_size,
                    "{name}: d f{row} / d x{col}: analytic {a:e}, central differences {cd:e}"
                );
            }
        }
    }
}

#[test]
fn the_bordered_solve_is_the_dense_lu_at_the_models_matrices() {
    for (name, m) in running_states() {
        let d = m.dynamics();
        let (t, x) = (m.time(), m.state().to_vec());
        let n = x.len();
        let layout = Bordered { n, locals: d.local_states() };
        let mut f = vec![0.0; n];
        d.derivatives(t, &x, &mut f);
        let (mut work, mut jac) = (JacobianWork::default(), Vec::new());
        assert!(bordered_jacobian(&d, t, &x, &f, layout, &mut jac, &mut work));
        let mut scale = vec![0.0; n];
        d.scales(&x, &mut scale);
        // gamma*h of SDIRK2 at steps from 1 us to 1 ms: stiff pistons (|c J_kk| >> 1).
        for c in [2.9e-7, 2.9e-5, 2.9e-4] {
            let mut bordered = BorderedLu::default();
            assert!(bordered.factor_iteration_matrix(layout, &jac, c), "{name}");
            let mut dense = DenseLu::default();
            assert!(dense.factor_iteration_matrix(n, &layout.to_dense(&jac), c), "{name}");
            // A right-hand side of the states' sizes, as Newton's residuals are.
            let b: Vec<f64> = (0..n).map(|i| scale[i] * (0.3 + (i as f64 * 1.7).sin())).collect();
            let (mut u, mut v) = (b.clone(), b.clone());
            bordered.solve(&mut u);
            dense.solve(&mut v);
            // The bordered solve is backward stable: its residual in M = I - c J is
            // rounding-sized, entry by entry relative to |M| |u| + |b|: n eps times the
            // growth of an elimination that does not pivot across the pistons (the
            // carriage's row gathers every piston's coupling); up to 1.1e-10 with the
            // dynamic distributor, so 1e-9 holds it with margin, far below Newton's
            // tolerance.
            let dense_j = layout.to_dense(&jac);
            for i in 0..n {
                let (mut r, mut size) = (-b[i], b[i].abs());
                for j in 0..n {
                    let mij = if i == j { 1.0 } else { 0.0 } - c * dense_j[j * n + i];
                    r += mij * u[j];
                    size += (mij * u[j]).abs();
                }
                assert!(r.abs() <= 1e-9 * size, "{name}, c = {c}: residual {r:e} of row {i} ({size:e})");
            }
            // And it agrees with the dense LU to 1e-8 of a state's scale, well within
            // Newton's tolerance, relative to the largest correction: both are backward
            // stable, so they differ by the condition number times rounding (up to ~1e-9
            // with the dynamic distributor's stiff spool).
            let largest = (0..n).map(|i| v[i].abs() / scale[i]).fold(0.0, f64::max);
            for i in 0..n {
                assert!((u[i] - v[i]).abs() / scale[i] <= 1e-8 * largest, "{name}, c = {c}: x{i} {} vs {}", u[i], v[i]);
            }
        }
    }
}

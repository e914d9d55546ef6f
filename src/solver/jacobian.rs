//! Jacobians by forward differences, dense or bordered (the leading columns only).

use super::bordered;
use super::system::OdeSystem;
use nalgebra::DMatrix;

/// The Jacobian of `system` at (t, x): analytic if the system provides it, otherwise by
/// forward differences with perturbations scaled to each state.
pub fn jacobian<S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    x: &[f64],
    f_x: &[f64],
    jac: &mut DMatrix<f64>,
    work: &mut JacobianWork,
) {
    let n = x.len();
    if jac.nrows() != n || jac.ncols() != n {
        *jac = DMatrix::zeros(n, n);
    }
    if system.jacobian(t, x, jac) {
        return;
    }
    work.x.clear();
    work.x.extend_from_slice(x);
    work.f.resize(n, 0.0);
    work.scale.resize(n, 1.0);
    system.scales(x, &mut work.scale);
    for j in 0..n {
        let delta = f64::EPSILON.sqrt() * x[j].abs().max(work.scale[j]);
        work.x[j] = x[j] + delta;
        let delta = work.x[j] - x[j]; // the perturbation actually representable
        system.derivatives(t, &work.x, &mut work.f);
        for i in 0..n {
            jac[(i, j)] = (work.f[i] - f_x[i]) / delta;
        }
        work.x[j] = x[j];
    }
}

/// The bordered Jacobian of a system with `layout.locals` local states into `jac` (the flat
/// storage of [`bordered::Layout`]): the leading columns by forward differences, as
/// [`jacobian`] takes them, the locals' columns from [`OdeSystem::local_partials`]. False
/// if the system does not provide those (`jac` is then undefined).
pub fn bordered_jacobian<S: OdeSystem + ?Sized>(
    system: &S,
    t: f64,
    x: &[f64],
    f_x: &[f64],
    layout: bordered::Layout,
    jac: &mut Vec<f64>,
    work: &mut JacobianWork,
) -> bool {
    let (n, g) = (layout.n, layout.leading());
    debug_assert_eq!(x.len(), n);
    jac.clear();
    jac.resize(layout.len(), 0.0);
    {
        let (head, diagonal) = jac.split_at_mut(layout.diagonal());
        let coupling = &mut head[layout.border()..layout.rows()];
        if !system.local_partials(t, x, diagonal, coupling) {
            return false;
        }
    }
    work.x.clear();
    work.x.extend_from_slice(x);
    work.f.resize(n, 0.0);
    work.scale.resize(n, 1.0);
    system.scales(x, &mut work.scale);
    // The leading block, column by column, and the locals' rows J_LG (row k at k*g), as
    // slices cut once: the loops below then index without bounds checks.
    let (leading, rest) = jac.split_at_mut(layout.border());
    let local_rows = &mut rest[layout.rows() - layout.border()..layout.diagonal() - layout.border()];
    let (f_leading, f_locals) = f_x.split_at(g);
    for (j, column) in leading.chunks_exact_mut(g).enumerate() {
        let delta = f64::EPSILON.sqrt() * x[j].abs().max(work.scale[j]);
        work.x[j] = x[j] + delta;
        let delta = work.x[j] - x[j]; // the perturbation actually representable
        system.derivatives(t, &work.x, &mut work.f);
        let (w_leading, w_locals) = work.f.split_at(g);
        for ((d, w), f) in column.iter_mut().zip(w_leading).zip(f_leading) {
            *d = (w - f) / delta;
        }
        for ((row, w), f) in local_rows.chunks_exact_mut(g).zip(w_locals).zip(f_locals) {
            row[j] = (w - f) / delta;
        }
        work.x[j] = x[j];
    }
    true
}

/// Scratch space for finite-difference Jacobians.
#[derive(Clone, Debug, Default)]
pub struct JacobianWork {
    x: Vec<f64>,
    f: Vec<f64>,
    scale: Vec<f64>,
}

//! Fixed-step integrators, generic over any system of ordinary differential equations.
//! Nothing here knows what the states mean.

#![allow(clippy::needless_range_loop)] // index loops read like the formulas they implement

pub mod bordered;
pub mod dense;
mod grid;
mod integrator;
mod rk4;
pub mod dirk;

pub use grid::StepGrid;
pub use integrator::{Checkpoint, Integrator, IntegratorStats, MAX_DEPTH, Method};
pub use rk4::Rk4;
pub use dirk::Dirk;

use nalgebra::DMatrix;

/// A system x' = f(t, x) of fixed dimension.
pub trait OdeSystem {
    fn dimension(&self) -> usize;

    fn derivatives(&self, t: f64, x: &[f64], dxdt: &mut [f64]);

    /// Typical magnitude of each state, used to weigh Newton corrections and to size
    /// finite-difference perturbations. Defaults to 1.
    fn scales(&self, _x: &[f64], scale: &mut [f64]) {
        scale.iter_mut().for_each(|s| *s = 1.0);
    }

    /// Writes the Jacobian df/dx into `jac` and returns true, or returns false to let the
    /// integrator difference `derivatives` instead.
    fn jacobian(&self, _t: f64, _x: &[f64], _jac: &mut DMatrix<f64>) -> bool {
        false
    }

    /// Quantities integrated along the solution that do not act back on it (fluid volumes
    /// that only accumulate, energies): q' = g(t, x). They stay out of the Newton
    /// iterations and the matrices; the integrator applies its own quadrature weights to
    /// the stage values.
    fn quadratures(&self) -> usize {
        0
    }

    fn quadrature_rates(&self, _t: f64, _x: &[f64], _dq: &mut [f64]) {}

    /// The number of trailing states that are *local*: the rate of each depends only on
    /// itself and on the leading states, and no local state enters another local's rate
    /// (the chambers of a piston pump, each on its port lines). The implicit method has
    /// each local's stage equation solved exactly at every Newton iterate
    /// ([`OdeSystem::solve_locals`]): stiff, strongly nonlinear locals then no longer make
    /// the coupled Newton iteration cycle. 0: none.
    fn local_states(&self) -> usize {
        0
    }

    /// Solves u_i - c*f_i(t, u) = rhs_i for every local state i, in place in `x`, the
    /// leading states held; `scale` as from [`OdeSystem::scales`]. A system with locals
    /// implements it with [`solve_increasing`], computing once what the locals share.
    fn solve_locals(&self, _t: f64, _x: &mut [f64], _c: f64, _rhs: &[f64], _scale: &[f64]) {}

    /// Whether [`OdeSystem::solve_locals`] solves any stage equations: those of the locals,
    /// or, in a system without locals, of states whose rate depends on themselves much more
    /// strongly than on the others (the stiff chambers of a valve: a square-root orifice law
    /// about a pressure near zero makes Newton crawl, a few scalar steps each, when the
    /// coupled iteration has to find it). The implicit method then solves them at every
    /// Newton iterate, the other states held: Newton then iterates on the remaining states
    /// with those eliminated. Default: the system has locals.
    fn solves_locals(&self) -> bool {
        self.local_states() > 0
    }

    /// For a system with locals (g = n - [`OdeSystem::local_states`] leading states): the
    /// partial derivatives with respect to the locals, analytic. For local k (state g + k):
    /// d f_{g+k} / d x_{g+k} into `diagonal[k]`, and d f_j / d x_{g+k} for every leading j
    /// into `coupling[k*g + j]` (both zeroed before the call). Returns true if written; the
    /// integrator then differences only the g leading columns (g evaluations of
    /// `derivatives`, each row of a local read off them) and eliminates the locals from its
    /// linear systems ([`bordered`]), so a Jacobian and a solve cost grow linearly with the
    /// number of locals. False (the default): a dense Jacobian and LU.
    fn local_partials(&self, _t: f64, _x: &[f64], _diagonal: &mut [f64], _coupling: &mut [f64]) -> bool {
        false
    }
}

/// The root of g(u) = u - c*f(u) - rhs, for an `f` that does not increase with u (g then
/// increases), from `start`: Newton's steps kept inside a bracket of the root; the secant
/// through the bracket's ends (false position, Illinois variant: the residual of an end
/// kept twice in a row is halved; kept off the ends, where false position stalls) where
/// Newton leaves the bracket or cycles (the residual changes sign without halving), and
/// bisection if even that falls outside; an outward search of growing reach until the root
/// is bracketed. On the sign-square-root shape of an orifice law about its root Newton
/// cycles between the two sides, each step landing nearly where the last one started,
/// mirrored; the secant through the two lands near the root.
/// `rate` returns f(u) and df/du. Converges whatever the start; stops at a change below
/// `tolerance` or after 60 iterations.
pub fn solve_increasing(mut rate: impl FnMut(f64) -> (f64, f64), c: f64, rhs: f64, start: f64, tolerance: f64) -> f64 {
    let (mut low, mut high) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut g_low, mut g_high) = (0.0, 0.0);
    // Which end the last iterate replaced: -1 low, 1 high, 0 none yet.
    let mut last_end = 0;
    let mut g_previous = 0.0;
    let mut u = start;
    let mut reach = tolerance.max(f64::MIN_POSITIVE) * 1e6;
    for _ in 0..60 {
        let (f, df) = rate(u);
        let g = u - c * f - rhs;
        if g == 0.0 || !g.is_finite() {
            return u;
        }
        if g > 0.0 {
            if u < high {
                (high, g_high) = (u, g);
            }
            if last_end == 1 {
                g_low *= 0.5;
            }
            last_end = 1;
        } else {
            if u > low {
                (low, g_low) = (u, g);
            }
            if last_end == -1 {
                g_high *= 0.5;
            }
            last_end = -1;
        }
        let cycling = g * g_previous < 0.0 && g.abs() > 0.5 * g_previous.abs();
        g_previous = g;
        let slope = 1.0 - c * df;
        let mut next = if slope > 0.0 && !cycling { u - g / slope } else { f64::NAN };
        if !(next > low && next < high) {
            next = if low.is_finite() && high.is_finite() {
                let fraction = (-g_low / (g_high - g_low)).clamp(1.0 / 32.0, 31.0 / 32.0);
                let secant = low + fraction * (high - low);
                if secant > low && secant < high { secant } else { 0.5 * (low + high) }
            } else {
                reach *= 4.0;
                if g > 0.0 { u - reach } else { u + reach }
            };
        }
        if (next - u).abs() <= tolerance {
            return next;
        }
        u = next;
    }
    u
}

/// Why an internal step could not be taken.
#[derive(Clone, Debug, PartialEq)]
pub struct StepError {
    pub time: f64,
    pub reason: String,
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at t = {} s: {}", self.time, self.reason)
    }
}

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
    let rows = layout.rows();
    for j in 0..g {
        let delta = f64::EPSILON.sqrt() * x[j].abs().max(work.scale[j]);
        work.x[j] = x[j] + delta;
        let delta = work.x[j] - x[j]; // the perturbation actually representable
        system.derivatives(t, &work.x, &mut work.f);
        for i in 0..g {
            jac[j * g + i] = (work.f[i] - f_x[i]) / delta;
        }
        for k in 0..layout.locals {
            jac[rows + k * g + j] = (work.f[g + k] - f_x[g + k]) / delta;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_local_solve_does_not_cycle_on_a_square_root_law() {
        // g(u) = u - c*f(u) - rhs with f an orifice-like flow -k*sign(u - 1)*sqrt(|u - 1|)
        // (plus a laminar core of 1e-6): stiff (c*k = 1e4), root near u = 1, where Newton
        // alone mirrors its iterate about the root at every step.
        let (k, c, rhs, core) = (1e4, 1.0, 1.0 + 1e-3, 1e-6);
        let mut evaluations = 0;
        let rate = |u: f64| {
            evaluations += 1;
            let d = u - 1.0;
            let r = (d * d + core * core).sqrt().sqrt();
            (-k * d / r, -k * (0.5 * d * d + core * core) / (r * r * r * r * r))
        };
        let tolerance = 1e-14;
        let root = solve_increasing(rate, c, rhs, 1.2, tolerance);
        // The residual a change of `tolerance` in u makes at the root (slope about
        // 1 + c*k/sqrt(core) = 1e7) bounds it.
        let d = root - 1.0;
        let g = root + c * k * d / (d * d + core * core).sqrt().sqrt() - rhs;
        assert!(g.abs() <= 10.0 * tolerance * (1.0 + c * k / core.sqrt()), "residual {g:e} at {root}");
        // Bisection alone from the first bracket (0.2 wide) to 1e-14 would take 44.
        assert!(evaluations <= 20, "{evaluations} evaluations");
    }
}

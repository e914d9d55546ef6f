//! The interface a system of ordinary differential equations offers the integrators.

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
    /// implements it with [`super::root_increasing`], computing once what the locals share.
    /// Returns the number of those solves that stopped without converging (their last
    /// iterates kept: Newton's test on the whole stage judges them), for the counters.
    fn solve_locals(&self, _t: f64, _x: &mut [f64], _c: f64, _rhs: &[f64], _scale: &[f64]) -> u32 {
        0
    }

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
    /// linear systems ([`super::bordered`]), so a Jacobian and a solve cost grow linearly with the
    /// number of locals. False (the default): a dense Jacobian and LU.
    fn local_partials(&self, _t: f64, _x: &[f64], _diagonal: &mut [f64], _coupling: &mut [f64]) -> bool {
        false
    }
}

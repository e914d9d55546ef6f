//! What the stages of a diagonally implicit step share: each solves
//! Y - gamma*h*f(t + c*h, Y) = rhs by Newton's method on one iteration matrix, from a
//! predicted start. Nothing here knows the tableau.

use super::iteration_matrix::IterationMatrix;
use super::newton::{Newton, NewtonFailure, StageEquation};
use super::system::OdeSystem;

#[derive(Clone, Debug, Default)]
pub struct StageSolver {
    /// The iteration matrix; its Jacobian belongs to the method's saved memory.
    pub matrix: IterationMatrix,
    pub newton: Newton,
    /// The right-hand side of the stage being solved.
    pub rhs: Vec<f64>,
    /// The states' scales at the step's start.
    pub scale: Vec<f64>,
    /// f at the end of the last step, the slope that predicts the next stage 1 (empty
    /// until the first step); part of the saved memory.
    pub slope: Vec<f64>,
}

impl StageSolver {
    /// Sizes the work space for `n` states.
    pub fn resize(&mut self, n: usize) {
        self.newton.resize(n);
        self.rhs.resize(n, 0.0);
        self.scale.resize(n, 0.0);
    }

    /// The start of a first stage at t + c_h (c_h = c*h; its rhs `x` in `rhs`) into `y`: the
    /// last step's final slope carried on from `x`, or `x` itself where that is closer
    /// (after a change of input) or where there is no last step. Returns its residual norm,
    /// the residual in Newton's work space.
    pub fn first_start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        c_h: f64,
        gamma_h: f64,
        x: &[f64],
        y: &mut [f64],
    ) -> f64 {
        let eq = StageEquation { system, t: t + c_h, c: gamma_h, rhs: &self.rhs, scale: &self.scale };
        if self.slope.len() == x.len() {
            for i in 0..x.len() {
                y[i] = x[i] + c_h * self.slope[i];
            }
            self.newton.choose_start(&eq, y, |i| x[i])
        } else {
            y.copy_from_slice(x);
            self.newton.residual(&eq, y)
        }
    }

    /// Whether state i is stiff at this step, |gamma_h*J_ii| > 1 on the Jacobian in use
    /// (already on its slow manifold after a stage: extrapolated, it would overshoot).
    pub fn stiff(&self, gamma_h: f64, n: usize) -> impl Fn(usize) -> bool + '_ {
        let diagonal = self.matrix.diagonal(n);
        move |i| (gamma_h * diagonal(i)).abs() > 1.0
    }

    /// The start of a later stage at `t` from the prediction in `y`: that, or the previous
    /// stage's value `previous` where that has the smaller residual. Returns its residual
    /// norm, as [`StageSolver::first_start`].
    pub fn later_start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        gamma_h: f64,
        y: &mut [f64],
        previous: &[f64],
    ) -> f64 {
        let eq = StageEquation { system, t, c: gamma_h, rhs: &self.rhs, scale: &self.scale };
        self.newton.choose_start(&eq, y, |i| previous[i])
    }

    /// Solves the stage at `t` for `y` from its start (residual norm `start`).
    pub fn solve<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        gamma_h: f64,
        y: &mut [f64],
        start: f64,
    ) -> Result<(), NewtonFailure> {
        let eq = StageEquation { system, t, c: gamma_h, rhs: &self.rhs, scale: &self.scale };
        self.newton.solve(&eq, &mut self.matrix, y, start)
    }
}

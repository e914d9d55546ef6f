//! SDIRK2's two stages and its error estimate, written out ([`super::tableau::SDIRK2`]):
//!   Y1 = y + gamma*h*f(t + gamma*h, Y1)
//!   Y2 = y + (1 - gamma)*h*f(t + gamma*h, Y1) + gamma*h*f(t + h, Y2),   y(t + h) = Y2
//! Each stage is itself L-stable, so the stiff pressure modes of hydraulic chambers
//! (eigenvalues to -1e8 1/s) are damped in every stage; a trapezoidal first stage (TR-BDF2)
//! makes them ring inside the step, which with orifice laws slows Newton down badly.

// Not dirk.rs's tableau loop: that sums a_ij*h*k_j in another order, and its last bits differ.

use super::newton::NewtonFailure;
use super::stage::StageSolver;
use super::system::OdeSystem;
use super::tableau::SDIRK2;

const GAMMA: f64 = SDIRK2.gamma;

/// The two stages of a step from `x` (untouched) over h into `y1` and `y2`, and the slope
/// f(Y2) that predicts the next step.
pub fn stages<S: OdeSystem + ?Sized>(
    solver: &mut StageSolver,
    system: &S,
    t: f64,
    x: &[f64],
    h: f64,
    y1: &mut [f64],
    y2: &mut [f64],
) -> Result<(), NewtonFailure> {
    let n = x.len();
    solver.matrix.factor(n, GAMMA * h)?;
    // Stage 1: Y1 - gamma*h*f(Y1) = x, started from the last step's slope carried on, or
    // from x where that is worse (after a change of input, or at the first step).
    solver.rhs.copy_from_slice(x);
    let start = solver.first_start(system, t, GAMMA * h, GAMMA * h, x, y1);
    solver.solve(system, t + GAMMA * h, GAMMA * h, y1, start)?;
    // Stage 2: Y2 - gamma*h*f(Y2) = x + (1 - gamma)*h*k1, with k1 = (Y1 - x)/(gamma*h) from
    // stage 1's own equation (no extra evaluation, exact for stiff parts). Started from the
    // line through x and Y1 extended to t + h for the slow states, and from Y1 for the stiff
    // ones, already on their slow manifold (extended, they would overshoot by 1/gamma of
    // their jump); or from Y1 throughout where that is closer.
    for i in 0..n {
        solver.rhs[i] = x[i] + (1.0 - GAMMA) / GAMMA * (y1[i] - x[i]);
    }
    {
        let stiff = solver.stiff(GAMMA * h, n);
        for i in 0..n {
            y2[i] = if stiff(i) { y1[i] } else { x[i] + (y1[i] - x[i]) / GAMMA };
        }
    }
    let start = solver.later_start(system, t + h, GAMMA * h, y2, y1);
    solver.solve(system, t + h, GAMMA * h, y2, start)?;
    // f(Y2) = (Y2 - rhs)/(gamma*h) from the converged stage equation.
    solver.slope.resize(n, 0.0);
    for i in 0..n {
        solver.slope[i] = (y2[i] - solver.rhs[i]) / (GAMMA * h);
    }
    Ok(())
}

/// The error estimate err = gamma*h*(k2 - k1) of the embedded first-order solution
/// y + h*k1, with h*k1 = (Y1 - x)/gamma and h*k2 = (Y2 - x - (1 - gamma)*h*k1)/gamma, into
/// `error`.
pub fn error_estimate(x: &[f64], y1: &[f64], y2: &[f64], error: &mut [f64]) {
    for i in 0..x.len() {
        let hk1 = (y1[i] - x[i]) / GAMMA;
        let hk2 = (y2[i] - x[i] - (1.0 - GAMMA) * hk1) / GAMMA;
        error[i] = GAMMA * (hk2 - hk1);
    }
}

//! SDIRK2: the two-stage, second-order, L-stable, stiffly accurate singly diagonally
//! implicit Runge-Kutta method of Alexander (1977), gamma = 1 - sqrt(2)/2:
//!   Y1 = y + gamma*h*f(t + gamma*h, Y1)
//!   Y2 = y + (1 - gamma)*h*f(t + gamma*h, Y1) + gamma*h*f(t + h, Y2),   y(t + h) = Y2
//! Both stages share the iteration matrix I - gamma*h*J. Each stage is itself L-stable, so
//! the stiff pressure modes of hydraulic chambers (eigenvalues to -1e8 1/s) are damped in
//! every stage; a trapezoidal first stage (TR-BDF2) makes them ring inside the step, which
//! with orifice laws slows Newton down badly.
//!
//! Each stage is solved by Newton's method on that matrix. The Jacobian is refreshed at the
//! current iterate whenever the iterations contract slowly (orifice laws bend sharply near
//! zero pressure drop, so the Jacobian at the start of a step can be far off by its end);
//! if they still do not converge the step reports failure and the caller may retry with
//! smaller steps.

use super::{JacobianWork, OdeSystem, jacobian};
use nalgebra::{DMatrix, DVector};

const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// Newton stops when every correction is below this fraction of its state's scale.
const NEWTON_TOLERANCE: f64 = 1e-9;
const MAX_NEWTON_ITERATIONS: usize = 15;
/// A correction larger than this fraction of the previous one triggers a Jacobian refresh.
const SLOW_CONTRACTION: f64 = 0.05;
/// Smallest fraction of a Newton correction the line search tries.
const MIN_DAMPING: f64 = 1.0 / 64.0;

type Lu = nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>;

#[derive(Clone, Debug, Default)]
pub struct Sdirk2 {
    f0: Vec<f64>,
    f: Vec<f64>,
    rhs: Vec<f64>,
    z: Vec<f64>,
    scale: Vec<f64>,
    jac: DMatrix<f64>,
    jac_work: JacobianWork,
    lu: Option<Lu>,
    g: Vec<f64>,
    trial: Vec<f64>,
    /// Newton iterations of the last step (both stages), for diagnostics.
    pub last_iterations: usize,
}

/// Newton's method did not converge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoConvergence;

impl Sdirk2 {
    /// Advances `x` from `t` to `t + h` in place; on failure `x` is left unchanged.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
    ) -> Result<(), NoConvergence> {
        let n = x.len();
        for v in [&mut self.f0, &mut self.f, &mut self.rhs, &mut self.z, &mut self.scale] {
            v.resize(n, 0.0);
        }
        system.derivatives(t, x, &mut self.f0);
        system.scales(x, &mut self.scale);
        let f0 = std::mem::take(&mut self.f0);
        self.factorise(system, t, x, &f0, h);
        self.f0 = f0;
        self.last_iterations = 0;

        // Stage 1: Y1 - gamma*h*f(Y1) = x, started from x (an explicit predictor would
        // throw the stiff pressures far off: f is of order 1e12 Pa/s there).
        self.rhs.copy_from_slice(x);
        self.z.copy_from_slice(x);
        let mut z = std::mem::take(&mut self.z);
        let stage1 = self.newton(system, t + GAMMA * h, h, &mut z);
        if stage1.is_err() {
            self.z = z;
            return stage1;
        }

        // Stage 2: Y2 - gamma*h*f(Y2) = x + (1 - gamma)*h*k1, with k1 = (Y1 - x)/(gamma*h)
        // taken from stage 1's own equation (no extra evaluation, exact for stiff parts);
        // started from Y1, where the stiff components already sit on their slow manifold.
        let mut y = z.clone();
        for i in 0..n {
            let k1 = (z[i] - x[i]) / (GAMMA * h);
            self.rhs[i] = x[i] + (1.0 - GAMMA) * h * k1;
        }
        let result = self.newton(system, t + h, h, &mut y);
        self.z = z;
        result?;
        x.copy_from_slice(&y);
        Ok(())
    }

    /// Factorises the iteration matrix I - gamma*h*J(t, x); `f_x` is f(t, x).
    fn factorise<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, x: &[f64], f_x: &[f64], h: f64) {
        let n = x.len();
        jacobian(system, t, x, f_x, &mut self.jac, &mut self.jac_work);
        let mut m = DMatrix::<f64>::identity(n, n);
        m -= &self.jac * (GAMMA * h);
        self.lu = Some(m.lu());
    }

    /// Residual G(u) = u - gamma*h*f(t, u) - rhs into `self.g`, and its weighted 2-norm.
    fn residual<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, h: f64, u: &[f64]) -> f64 {
        system.derivatives(t, u, &mut self.f);
        let mut sum = 0.0;
        for i in 0..u.len() {
            self.g[i] = u[i] - GAMMA * h * self.f[i] - self.rhs[i];
            let w = self.g[i] / self.scale[i].max(u[i].abs());
            sum += w * w;
        }
        let norm = sum.sqrt();
        if norm.is_finite() { norm } else { f64::INFINITY }
    }

    /// Solves u - gamma*h*f(t, u) = rhs for u, starting from `u`: Newton's method with a
    /// backtracking line search. Orifice flows grow like sqrt(dp), and plain Newton on a
    /// square root overshoots to the other side of zero and oscillates; halving the step
    /// until the residual falls restores convergence.
    fn newton<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        u: &mut [f64],
    ) -> Result<(), NoConvergence> {
        let n = u.len();
        self.g.resize(n, 0.0);
        self.trial.resize(n, 0.0);
        let mut delta = DVector::<f64>::zeros(n);
        let mut norm = self.residual(system, t, h, u);
        let mut previous_step = f64::INFINITY;
        for _ in 0..MAX_NEWTON_ITERATIONS {
            self.last_iterations += 1;
            for i in 0..n {
                delta[i] = -self.g[i];
            }
            let Some(lu) = self.lu.as_ref() else {
                return Err(NoConvergence);
            };
            if !lu.solve_mut(&mut delta) {
                return Err(NoConvergence);
            }
            let step = (0..n).map(|i| delta[i].abs() / self.scale[i].max(u[i].abs())).fold(0.0, f64::max);
            if !step.is_finite() {
                return Err(NoConvergence);
            }
            if step < NEWTON_TOLERANCE {
                for i in 0..n {
                    u[i] += delta[i];
                }
                return Ok(());
            }
            let mut lambda = 1.0;
            let mut trial = std::mem::take(&mut self.trial);
            let trial_norm = loop {
                for i in 0..n {
                    trial[i] = u[i] + lambda * delta[i];
                }
                let trial_norm = self.residual(system, t, h, &trial);
                if trial_norm < norm || lambda <= MIN_DAMPING {
                    break trial_norm;
                }
                lambda *= 0.5;
            };
            u.copy_from_slice(&trial);
            self.trial = trial;
            norm = trial_norm;
            // A damped or slowly contracting iteration means the Jacobian no longer fits.
            if lambda < 1.0 || step > SLOW_CONTRACTION * previous_step {
                let f_u = self.f.clone(); // f(t, u) from the accepted residual
                self.factorise(system, t, u, &f_u, h);
            }
            previous_step = lambda * step;
        }
        Err(NoConvergence)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Linear(f64);
    impl OdeSystem for Linear {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = self.0 * x[0];
        }
    }

    /// The method's stability function for z = lambda*h, derived from the two stages.
    fn stability(z: f64) -> f64 {
        let y1 = 1.0 / (1.0 - GAMMA * z);
        (1.0 + (1.0 - GAMMA) * z * y1) / (1.0 - GAMMA * z)
    }

    #[test]
    fn one_step_on_a_linear_problem_is_the_stability_function() {
        for z in [-0.1, -1.0, -30.0] {
            let mut x = [1.0];
            Sdirk2::default().step(&Linear(z), 0.0, &mut x, 1.0).unwrap();
            assert!((x[0] - stability(z)).abs() < 1e-12, "z={z}");
        }
        // Second order: R(z) = e^z + O(z^3).
        let z: f64 = 1e-2;
        assert!((stability(z) - z.exp()).abs() < z.powi(3));
    }

    #[test]
    fn l_stable_stiff_modes_are_damped_not_reflected() {
        // R(z) ~ (1 - 2*gamma)/(gamma^2 * z) -> 0 (trapezoidal rule: -> -1, ringing).
        let mut x = [1.0];
        Sdirk2::default().step(&Linear(-1e8), 0.0, &mut x, 1e-3).unwrap();
        assert!((x[0] - stability(-1e5)).abs() < 1e-12);
        assert!(x[0].abs() < 1e-4);
        let z = -1e12;
        assert!((stability(z) * GAMMA * GAMMA * z / (1.0 - 2.0 * GAMMA) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn second_order_convergence() {
        let err = |n: usize| {
            let mut x = [1.0];
            let mut m = Sdirk2::default();
            let h = 1.0 / n as f64;
            for i in 0..n {
                m.step(&Linear(-2.0), i as f64 * h, &mut x, h).unwrap();
            }
            (x[0] - (-2.0f64).exp()).abs()
        };
        let ratio = err(40) / err(80);
        assert!((ratio - 4.0).abs() < 0.2, "ratio {ratio}");
    }

    /// Van der Pol at mu = 1000: stiff and nonlinear; Newton must converge at steps far beyond
    /// the explicit limit.
    struct VanDerPol;
    impl OdeSystem for VanDerPol {
        fn dimension(&self) -> usize {
            2
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = 1000.0 * ((1.0 - x[0] * x[0]) * x[1]) - x[0];
        }
    }

    #[test]
    fn stiff_nonlinear_problem_at_large_steps() {
        let mut x = [2.0, 0.0];
        let mut m = Sdirk2::default();
        let h = 1e-2;
        for i in 0..100 {
            m.step(&VanDerPol, i as f64 * h, &mut x, h).unwrap();
        }
        // On the slow manifold x0' = -x0/(mu*(x0^2 - 1)), about -6.7e-4 at x0 = 2: after one
        // time unit x0 is near 2 - 6.7e-4.
        let expected = 2.0 - 2.0 / (1000.0 * 3.0);
        assert!((x[0] - expected).abs() < 1e-4, "{x:?}");
    }
}

//! Diagonally implicit Runge-Kutta steps ([`Scheme`]): the stages of a tableau
//! (`tableau.rs`) solved in turn, each by Newton's method on one shared iteration
//! matrix M = I - gamma*h*J (`stage.rs`), and the embedded error estimate.
//!
//! The Jacobian and the factorisation of M are reused from step to step while Newton
//! converges fast, and refreshed when it slows down or when gamma*h changes. The Jacobian
//! in use is part of the method's [`Memory`], which belongs to the model's saved state: a
//! restored state then continues with the very same matrices, and the results stay
//! bit-identical.
//!
//! The error estimate h*sum (b_i - b^_i)*k_i of the embedded solution is filtered through
//! M^-1 (Shampine), which removes the spurious part of stiff components, and measured in a
//! weighted RMS norm.
//!
//! SDIRK2 steps with its own code (`sdirk2.rs`), SDIRK3 with the tableau loop here.
//! SDIRK3's third-order local error lets the pieces grow faster with the tolerance
//! (h ~ tol^(1/3) against tol^(1/2)) where the solution is smooth, for one stage more. Its
//! first stage is implicit too: an explicit one (an ESDIRK) takes f at the step's start,
//! off the slow manifold after an input step, and its error estimate does not see the
//! error that makes.

use super::newton::NewtonFailure;
use super::sdirk2;
use super::stage::StageSolver;
use super::system::OdeSystem;
use super::tableau::{SDIRK2, SDIRK3, Tableau};
use serde::{Deserialize, Serialize};

/// The diagonally implicit scheme a [`Dirk`] steps with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scheme {
    /// Alexander's two-stage SDIRK, order 2, embedded order 1.
    #[default]
    Sdirk2,
    /// Alexander's three-stage SDIRK, order 3, embedded order 2.
    Sdirk3,
}

impl Scheme {
    /// The diagonal gamma of the Butcher tableau: every implicit stage's M = I - gamma*h*J.
    pub fn gamma(self) -> f64 {
        self.tableau().gamma
    }

    /// How much the error estimate of a step grows when the step doubles: 2^(p + 1) for an
    /// embedded solution of order p.
    pub fn error_growth_per_doubling(self) -> f64 {
        self.tableau().error_growth_per_doubling
    }

    fn tableau(self) -> &'static Tableau {
        match self {
            Scheme::Sdirk2 => &SDIRK2,
            Scheme::Sdirk3 => &SDIRK3,
        }
    }
}

/// What the method carries from one step to the next, as a saved model state holds it: the
/// Jacobian its iteration matrix is built from, and the slope that predicts the next step.
#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    /// The Jacobian the current iteration matrix is built from, empty until the first step:
    /// column-major n*n if `locals` is 0, else the bordered storage of
    /// [`super::bordered::Layout`] (a system with that many local states and their partials).
    jacobian: Vec<f64>,
    /// f at the end of the last step, the slope that predicts the next stage 1 (empty
    /// until the first step).
    slope: Vec<f64>,
    /// The number of local states `jacobian` is stored for (0: dense).
    locals: usize,
}

// By hand for `clone_from`: the derived one allocates both vectors anew, and the model
// takes a checkpoint of the memory at every communication step.
impl Clone for Memory {
    fn clone(&self) -> Self {
        Self { jacobian: self.jacobian.clone(), slope: self.slope.clone(), locals: self.locals }
    }

    fn clone_from(&mut self, source: &Self) {
        self.jacobian.clone_from(&source.jacobian);
        self.slope.clone_from(&source.slope);
        self.locals = source.locals;
    }
}

/// Counters for benchmarks and diagnostics (not part of the saved state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub steps: u64,
    pub newton_iterations: u64,
    pub rhs_evaluations: u64,
    pub jacobians: u64,
    pub factorisations: u64,
    pub newton_failures: u64,
    /// Scalar solves of the local states that stopped without converging (each left to the
    /// stage's Newton test).
    pub local_failures: u64,
}

#[derive(Clone, Debug)]
pub struct Dirk {
    scheme: Scheme,
    solver: StageSolver,
    /// The stage values Y_i of the last step, and h*k_i = h*f(Y_i) (SDIRK2 does without).
    stages: [Vec<f64>; 4],
    slopes: [Vec<f64>; 4],
    /// The error estimate, filtered in place.
    error: Vec<f64>,
    /// Steps tried and steps failed (Newton and the matrix count their own work, see
    /// [`Dirk::stats`]).
    steps: u64,
    failures: u64,
}

impl Default for Dirk {
    fn default() -> Self {
        Self::new(Scheme::default())
    }
}

/// A stage of the last step: (node c_i, weight b_i, the stage's state Y_i).
pub type Stage<'a> = (f64, f64, &'a [f64]);

impl Dirk {
    pub fn new(scheme: Scheme) -> Self {
        Self {
            scheme,
            solver: StageSolver::default(),
            stages: Default::default(),
            slopes: Default::default(),
            error: Vec::new(),
            steps: 0,
            failures: 0,
        }
    }

    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// (node, weight, stage state) of the last successful step: the method's own quadrature.
    pub fn stages(&self) -> impl Iterator<Item = Stage<'_>> {
        let tableau = self.scheme.tableau();
        (0..tableau.stages).map(|i| (tableau.c[i], tableau.b[i], &self.stages[i][..]))
    }

    /// Tightens Newton's tolerance under an error tolerance `tolerance` below 1e-3 (0: no
    /// error control, the default tolerance).
    pub fn set_error_tolerance(&mut self, tolerance: f64) {
        self.solver.newton.set_error_tolerance(tolerance);
    }

    /// The counters since the method was made: its steps and failures, Newton's iterations
    /// and residual evaluations, the matrix's Jacobians (each one evaluation of f, counted
    /// with the residuals') and factorisations.
    pub fn stats(&self) -> Stats {
        let (newton, matrix) = (&self.solver.newton, &self.solver.matrix);
        Stats {
            steps: self.steps,
            newton_iterations: newton.iterations,
            rhs_evaluations: newton.evaluations + matrix.jacobians,
            jacobians: matrix.jacobians,
            factorisations: matrix.factorisations,
            newton_failures: self.failures,
            local_failures: newton.local_failures,
        }
    }

    /// Copies what the next steps continue from into `memory`.
    pub fn save(&self, memory: &mut Memory) {
        self.solver.matrix.save(&mut memory.jacobian, &mut memory.locals);
        memory.slope.clone_from(&self.solver.slope);
    }

    /// The memory to continue from, for a saved state.
    pub fn memory(&self) -> Memory {
        let mut memory = Memory::default();
        self.save(&mut memory);
        memory
    }

    /// Takes `memory` as the memory to continue from, dropping the factorisation of the
    /// Jacobian it replaces.
    pub fn restore(&mut self, memory: &Memory) {
        self.solver.matrix.restore(&memory.jacobian, memory.locals);
        self.solver.slope.clone_from(&memory.slope);
    }

    /// False for a memory that cannot belong to a system of dimension `n` (a forged state
    /// could hold any).
    pub fn fits(&self, n: usize) -> bool {
        let slope = &self.solver.slope;
        self.solver.matrix.fits(n) && (slope.is_empty() || slope.len() == n) && slope.iter().all(|v| v.is_finite())
    }

    /// Advances `x` from `t` to `t + h` in place and returns the filtered error estimate
    /// in the weighted RMS norm with weights `weights` (one per state; 1 means "at the
    /// tolerance"), or 0 without weights. On failure `x` is left unchanged.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        weights: Option<&[f64]>,
    ) -> Result<f64, NewtonFailure> {
        let n = x.len();
        self.resize(n);
        system.scales(x, &mut self.solver.scale);
        self.steps += 1;
        let reused = self.solver.matrix.has_jacobian(n);
        if !reused {
            self.solver.matrix.refresh(system, t, x);
        }
        // With a Jacobian from elsewhere (an earlier step, or an iterate of a failed attempt) a
        // failure may be its fault: retry once with the Jacobian at this step's start.
        match self.try_step(system, t, x, h) {
            Ok(()) => {}
            Err(_) if reused => {
                self.solver.matrix.refresh(system, t, x);
                self.try_step(system, t, x, h).inspect_err(|_| self.failures += 1)?;
            }
            Err(e) => {
                self.failures += 1;
                return Err(e);
            }
        }
        let error = weights.map_or(0.0, |w| self.error_estimate(x, w));
        x.copy_from_slice(&self.stages[self.scheme.tableau().stages - 1]);
        Ok(error)
    }

    fn resize(&mut self, n: usize) {
        self.solver.resize(n);
        let stages = self.scheme.tableau().stages;
        self.stages[..stages].iter_mut().for_each(|v| v.resize(n, 0.0));
        if self.scheme != Scheme::Sdirk2 {
            self.slopes[..stages].iter_mut().for_each(|v| v.resize(n, 0.0));
        }
    }

    /// The stages of one step from `x` (untouched) over h.
    fn try_step<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, x: &[f64], h: f64) -> Result<(), NewtonFailure> {
        match self.scheme {
            Scheme::Sdirk2 => {
                let [y1, y2, ..] = &mut self.stages;
                sdirk2::stages(&mut self.solver, system, t, x, h, y1, y2)
            }
            scheme => self.try_tableau(scheme.tableau(), system, t, x, h),
        }
    }

    /// The stages of a tableau: each Y_i - gamma*h*f(t + c_i*h, Y_i) = x + sum_{j<i} a_ij*h*k_j,
    /// with h*k_i read off the converged stage equation ((Y_i - rhs)/gamma: no extra
    /// evaluation, exact for the stiff parts). The first stage starts from the last step's
    /// slope. A later one starts from the previous stage's slope carried on for the slow
    /// states and from the previous stage for the stiff ones (already on their slow
    /// manifold), or from the previous stage throughout where that is closer.
    fn try_tableau<S: OdeSystem + ?Sized>(
        &mut self,
        tableau: &Tableau,
        system: &S,
        t: f64,
        x: &[f64],
        h: f64,
    ) -> Result<(), NewtonFailure> {
        let n = x.len();
        let gamma = tableau.gamma;
        let solver = &mut self.solver;
        solver.matrix.factor(n, gamma * h)?;
        for stage in 0..tableau.stages {
            let a = &tableau.a[stage];
            for i in 0..n {
                let mut rhs = x[i];
                for j in 0..stage {
                    rhs += a[j] * self.slopes[j][i];
                }
                solver.rhs[i] = rhs;
            }
            let t_stage = t + tableau.c[stage] * h;
            let (done, rest) = self.stages.split_at_mut(stage);
            let y = &mut rest[0];
            let start = match done.last() {
                Some(previous) => {
                    {
                        let (stiff, slope) = (solver.stiff(gamma * h, n), &self.slopes[stage - 1]);
                        for i in 0..n {
                            y[i] = if stiff(i) { previous[i] } else { solver.rhs[i] + gamma * slope[i] };
                        }
                    }
                    solver.later_start(system, t_stage, gamma * h, y, previous)
                }
                None => solver.first_start(system, t, tableau.c[0] * h, gamma * h, x, y),
            };
            let solved = solver.solve(system, t_stage, gamma * h, y, start);
            for i in 0..n {
                self.slopes[stage][i] = (y[i] - solver.rhs[i]) / gamma;
            }
            solved?;
        }
        // f at the end (stiffly accurate: the last stage), the next step's first prediction.
        let last = &self.slopes[tableau.stages - 1];
        solver.slope.resize(n, 0.0);
        for i in 0..n {
            solver.slope[i] = last[i] / h;
        }
        Ok(())
    }

    /// The filtered error estimate M^-1 * err in the weighted RMS norm, with
    /// err = sum (b_i - b^_i)*h*k_i (SDIRK2: [`sdirk2::error_estimate`]).
    fn error_estimate(&mut self, x: &[f64], weights: &[f64]) -> f64 {
        let n = x.len();
        self.error.resize(n, 0.0);
        match self.scheme {
            Scheme::Sdirk2 => sdirk2::error_estimate(x, &self.stages[0], &self.stages[1], &mut self.error),
            scheme => {
                let tableau = scheme.tableau();
                for i in 0..n {
                    self.error[i] =
                        (0..tableau.stages).map(|j| (tableau.b[j] - tableau.b_hat[j]) * self.slopes[j][i]).sum();
                }
            }
        }
        if self.solver.matrix.is_factored() {
            self.solver.matrix.solve(&mut self.error);
        }
        let sum: f64 = (0..n).map(|i| (self.error[i] / weights[i]).powi(2)).sum();
        let e = (sum / n as f64).sqrt();
        if e.is_finite() { e } else { f64::INFINITY }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GAMMA: f64 = SDIRK2.gamma;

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
            Dirk::default().step(&Linear(z), 0.0, &mut x, 1.0, None).unwrap();
            assert!((x[0] - stability(z)).abs() < 1e-12, "z={z}");
        }
        // Second order: R(z) = e^z + O(z^3).
        let z: f64 = 1e-2;
        assert!((stability(z) - z.exp()).abs() < z.powi(3));
    }

    #[test]
    fn sdirk3_converges_at_third_order_and_damps_stiff_modes() {
        let scheme = Scheme::Sdirk3;
        let run = |lambda: f64, n: usize, h: f64| {
            let mut x = [1.0];
            let mut m = Dirk::new(scheme);
            for i in 0..n {
                m.step(&Linear(lambda), i as f64 * h, &mut x, h, None).unwrap();
            }
            x[0]
        };
        let err = |n: usize| (run(-2.0, n, 1.0 / n as f64) - (-2.0f64).exp()).abs();
        let ratio = err(40) / err(80);
        assert!((ratio - 8.0).abs() < 0.5, "{scheme:?}: ratio {ratio}");
        // L-stable: one step at z = -1e5 leaves almost nothing.
        assert!(run(-1e8, 1, 1e-3).abs() < 1e-4, "{scheme:?}");
        // Their error estimates are O(h^3) (embedded second order).
        let estimate = |h: f64| {
            let mut x = [1.0];
            Dirk::new(scheme).step(&Linear(-1.0), 0.0, &mut x, h, Some(&[1.0])).unwrap()
        };
        let ratio = estimate(0.02) / estimate(0.01);
        assert!((ratio - 8.0).abs() < 0.6, "{scheme:?}: estimate ratio {ratio}");
    }

    #[test]
    fn l_stable_stiff_modes_are_damped_not_reflected() {
        // R(z) ~ (1 - 2*gamma)/(gamma^2 * z) -> 0 (trapezoidal rule: -> -1, ringing).
        let mut x = [1.0];
        Dirk::default().step(&Linear(-1e8), 0.0, &mut x, 1e-3, None).unwrap();
        assert!((x[0] - stability(-1e5)).abs() < 1e-12);
        assert!(x[0].abs() < 1e-4);
        let z = -1e12;
        assert!((stability(z) * GAMMA * GAMMA * z / (1.0 - 2.0 * GAMMA) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn second_order_convergence() {
        let err = |n: usize| {
            let mut x = [1.0];
            let mut m = Dirk::default();
            let h = 1.0 / n as f64;
            for i in 0..n {
                m.step(&Linear(-2.0), i as f64 * h, &mut x, h, None).unwrap();
            }
            (x[0] - (-2.0f64).exp()).abs()
        };
        let ratio = err(40) / err(80);
        assert!((ratio - 4.0).abs() < 0.2, "ratio {ratio}");
    }

    #[test]
    fn the_error_estimate_is_second_order_and_filters_stiff_modes() {
        // Non-stiff: the estimate of one step is O(h^2) (the embedded method is first order).
        let estimate = |lambda: f64, h: f64| {
            let mut x = [1.0];
            Dirk::default().step(&Linear(lambda), 0.0, &mut x, h, Some(&[1.0])).unwrap()
        };
        let ratio = estimate(-1.0, 0.02) / estimate(-1.0, 0.01);
        assert!((ratio - 4.0).abs() < 0.3, "ratio {ratio}");
        // Stiff: unfiltered, gamma*h*(k2 - k1) would be of order 1 here; filtered it is small.
        assert!(estimate(-1e8, 1e-3) < 1e-4);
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
        let mut m = Dirk::default();
        let h = 1e-2;
        for i in 0..100 {
            m.step(&VanDerPol, i as f64 * h, &mut x, h, None).unwrap();
        }
        // On the slow manifold x0' = -x0/(mu*(x0^2 - 1)), about -6.7e-4 at x0 = 2: after one
        // time unit x0 is near 2 - 6.7e-4.
        let expected = 2.0 - 2.0 / (1000.0 * 3.0);
        assert!((x[0] - expected).abs() < 1e-4, "{x:?}");
    }

    #[test]
    fn a_restored_memory_continues_bit_for_bit() {
        // Run 30 steps; copy the method at step 10 the way a saved state does (memory only,
        // no workspace) and continue both: the same bits.
        let mut a = Dirk::default();
        let mut x = [2.0, 0.0];
        let h = 1e-2;
        let mut saved = None;
        for i in 0..30 {
            if i == 10 {
                let mut b = Dirk::default();
                b.restore(&a.memory());
                saved = Some((b, x));
            }
            a.step(&VanDerPol, i as f64 * h, &mut x, h, None).unwrap();
        }
        let (mut b, mut y) = saved.unwrap();
        for i in 10..30 {
            b.step(&VanDerPol, i as f64 * h, &mut y, h, None).unwrap();
        }
        assert_eq!(x[0].to_bits(), y[0].to_bits());
        assert_eq!(x[1].to_bits(), y[1].to_bits());
    }
}

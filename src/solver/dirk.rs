//! Diagonally implicit Runge-Kutta methods ([`Scheme`]), sharing one Newton solver.
//!
//! SDIRK2: the two-stage, second-order, L-stable, stiffly accurate singly diagonally
//! implicit Runge-Kutta method of Alexander (1977), gamma = 1 - sqrt(2)/2:
//!   Y1 = y + gamma*h*f(t + gamma*h, Y1)
//!   Y2 = y + (1 - gamma)*h*f(t + gamma*h, Y1) + gamma*h*f(t + h, Y2),   y(t + h) = Y2
//! Both stages share the iteration matrix M = I - gamma*h*J. Each stage is itself
//! L-stable, so the stiff pressure modes of hydraulic chambers (eigenvalues to -1e8 1/s)
//! are damped in every stage; a trapezoidal first stage (TR-BDF2) makes them ring inside
//! the step, which with orifice laws slows Newton down badly.
//!
//! Each stage is solved by Newton's method with a backtracking line search (orifice flows
//! grow like sqrt(dp); plain Newton on a square root overshoots and oscillates). The
//! Jacobian and the factorisation of M are reused from step to step while Newton converges
//! fast, and refreshed when it slows down or when gamma*h changes. The Jacobian in use is
//! part of the method's [`Memory`], which belongs to the model's saved state: a restored
//! state then continues with the very same matrices, and the results stay bit-identical.
//!
//! Error estimate: the embedded first-order solution y + h*k1 differs from y(t + h) by
//! err = gamma*h*(k2 - k1); it is filtered through M^-1 (Shampine), which removes the
//! spurious part of stiff components, and measured in a weighted RMS norm.
//!
//! SDIRK3: Alexander's (1977) three-stage, third-order, L-stable, stiffly accurate SDIRK
//! (gamma = 0.4359), every stage implicit and sharing one iteration matrix, with an
//! embedded second-order solution on its first two stages. Its error estimate
//! h*sum (b_i - b^_i)*k_i is filtered through M^-1 as SDIRK2's. A third-order local error
//! lets the pieces grow faster with the tolerance (h ~ tol^(1/3) against tol^(1/2)) where
//! the solution is smooth, for one stage more. Its first stage is implicit too: an explicit
//! one (an ESDIRK) takes f at the step's start, off the slow manifold after an input step,
//! and its error estimate does not see the error that makes.

use super::iteration_matrix::IterationMatrix;
use super::newton::{Newton, NewtonFailure, StageEquation};
use super::system::OdeSystem;
use super::tableau::{SDIRK2, SDIRK3, Tableau};
use serde::{Deserialize, Serialize};

/// SDIRK2's gamma, which its own step uses throughout.
const GAMMA: f64 = SDIRK2.gamma;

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

    /// The scheme's tableau (SDIRK2 steps with its own code, the others with the tableau's).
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
}

#[derive(Clone, Debug)]
pub struct Dirk {
    /// Steps tried and steps failed (Newton and the matrix count their own work, see
    /// [`Dirk::stats`]).
    steps: u64,
    failures: u64,
    scheme: Scheme,
    /// The iteration matrix; its Jacobian belongs to the [`Memory`].
    matrix: IterationMatrix,
    newton: Newton,
    /// f at the end of the last step, the slope that predicts the next stage 1 (empty
    /// until the first step); part of the [`Memory`].
    slope: Vec<f64>,
    rhs: Vec<f64>,
    stage1: Vec<f64>,
    stage2: Vec<f64>,
    /// SDIRK3: the stage values Y_i and h*k_i = h*f(Y_i).
    stages: [Vec<f64>; 4],
    slopes: [Vec<f64>; 4],
    scale: Vec<f64>,
    /// The error estimate, filtered in place.
    error: Vec<f64>,
}

impl Default for Dirk {
    fn default() -> Self {
        Self::new(Scheme::default())
    }
}

impl Dirk {
    pub fn new(scheme: Scheme) -> Self {
        Self {
            steps: 0,
            failures: 0,
            scheme,
            matrix: IterationMatrix::default(),
            newton: Newton::default(),
            slope: Vec::new(),
            rhs: Vec::new(),
            stage1: Vec::new(),
            stage2: Vec::new(),
            stages: Default::default(),
            slopes: Default::default(),
            scale: Vec::new(),
            error: Vec::new(),
        }
    }
}

/// A stage of the last step: (node c_i, weight b_i, the stage's state Y_i).
pub type Stage<'a> = (f64, f64, &'a [f64]);

impl Dirk {
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// (node, weight, stage state) of the last successful step: the method's own quadrature
    /// (SDIRK2: b = (1 - gamma, gamma), c = (gamma, 1); SDIRK3: its b and c).
    pub fn stages(&self) -> impl Iterator<Item = Stage<'_>> {
        let (stages, count): ([Stage<'_>; 4], usize) = match self.scheme {
            Scheme::Sdirk2 => {
                ([(GAMMA, 1.0 - GAMMA, &self.stage1), (1.0, GAMMA, &self.stage2), (0.0, 0.0, &[]), (0.0, 0.0, &[])], 2)
            }
            scheme => {
                let tableau = scheme.tableau();
                (std::array::from_fn(|i| (tableau.c[i], tableau.b[i], &self.stages[i][..])), tableau.stages)
            }
        };
        stages.into_iter().take(count)
    }

    /// Tightens Newton's tolerance under an error tolerance `tolerance` below 1e-3 (0: no
    /// error control, the default tolerance).
    pub fn set_error_tolerance(&mut self, tolerance: f64) {
        self.newton.set_error_tolerance(tolerance);
    }

    /// The counters since the method was made: its steps and failures, Newton's iterations
    /// and residual evaluations, the matrix's Jacobians (each one evaluation of f, counted
    /// with the residuals') and factorisations.
    pub fn stats(&self) -> Stats {
        Stats {
            steps: self.steps,
            newton_iterations: self.newton.iterations,
            rhs_evaluations: self.newton.evaluations + self.matrix.jacobians,
            jacobians: self.matrix.jacobians,
            factorisations: self.matrix.factorisations,
            newton_failures: self.failures,
        }
    }

    /// Copies what the next steps continue from into `memory`.
    pub fn save(&self, memory: &mut Memory) {
        self.matrix.save(&mut memory.jacobian, &mut memory.locals);
        memory.slope.clone_from(&self.slope);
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
        self.matrix.restore(&memory.jacobian, memory.locals);
        self.slope.clone_from(&memory.slope);
    }

    /// False for a memory that cannot belong to a system of dimension `n` (a forged state
    /// could hold any).
    pub fn fits(&self, n: usize) -> bool {
        self.matrix.fits(n)
            && (self.slope.is_empty() || self.slope.len() == n)
            && self.slope.iter().all(|v| v.is_finite())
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
        system.scales(x, &mut self.scale);
        self.steps += 1;
        let reused = self.matrix.has_jacobian(n);
        if !reused {
            self.matrix.refresh(system, t, x);
        }
        // With a Jacobian from elsewhere (an earlier step, or an iterate of a failed attempt) a
        // failure may be its fault: retry once with the Jacobian at this step's start.
        match self.try_step(system, t, x, h) {
            Ok(()) => {}
            Err(_) if reused => {
                self.matrix.refresh(system, t, x);
                self.try_step(system, t, x, h).inspect_err(|_| self.failures += 1)?;
            }
            Err(e) => {
                self.failures += 1;
                return Err(e);
            }
        }
        let error = weights.map_or(0.0, |w| self.error_estimate(x, w));
        x.copy_from_slice(match self.scheme {
            Scheme::Sdirk2 => &self.stage2,
            scheme => &self.stages[scheme.tableau().stages - 1],
        });
        Ok(error)
    }

    fn resize(&mut self, n: usize) {
        if self.scheme != Scheme::Sdirk2 {
            self.stages.iter_mut().chain(&mut self.slopes).for_each(|v| v.resize(n, 0.0));
        }
        self.newton.resize(n);
        for v in [&mut self.rhs, &mut self.stage1, &mut self.stage2, &mut self.scale] {
            v.resize(n, 0.0);
        }
    }

    /// The stages of one step from `x` (untouched) over h.
    fn try_step<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, x: &[f64], h: f64) -> Result<(), NewtonFailure> {
        match self.scheme {
            Scheme::Sdirk2 => self.try_sdirk2(system, t, x, h),
            scheme => self.try_tableau(scheme.tableau(), system, t, x, h),
        }
    }

    /// SDIRK2's two stages into `stage1`, `stage2`.
    fn try_sdirk2<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &[f64],
        h: f64,
    ) -> Result<(), NewtonFailure> {
        let n = x.len();
        self.matrix.factor(n, GAMMA * h)?;
        // Stage 1: Y1 - gamma*h*f(Y1) = x, started from the last step's slope carried on,
        // or from x where that is worse (after a change of input, or at the first step).
        self.rhs.copy_from_slice(x);
        let mut y1 = std::mem::take(&mut self.stage1);
        let start = self.first_stage_start(system, t, h, GAMMA, x, &mut y1);
        let eq = StageEquation { system, t: t + GAMMA * h, c: GAMMA * h, rhs: &self.rhs, scale: &self.scale };
        let stage1 = self.newton.solve(&eq, &mut self.matrix, &mut y1, start);
        self.stage1 = y1;
        stage1?;
        // Stage 2: Y2 - gamma*h*f(Y2) = x + (1 - gamma)*h*k1, with k1 = (Y1 - x)/(gamma*h)
        // from stage 1's own equation (no extra evaluation, exact for stiff parts). Started
        // from the line through x and Y1 extended to t + h for the slow states, and from Y1
        // for the stiff ones, already on their slow manifold (extended, they would overshoot
        // by 1/gamma of their jump); or from Y1 throughout where that is closer.
        for i in 0..n {
            self.rhs[i] = x[i] + (1.0 - GAMMA) / GAMMA * (self.stage1[i] - x[i]);
        }
        let mut y2 = std::mem::take(&mut self.stage2);
        let stage1 = std::mem::take(&mut self.stage1);
        // Which states are stiff at this step: |gamma*h*J_ii| > 1 (from the Jacobian in use).
        {
            let diagonal = self.matrix.diagonal(n);
            let stiff = |i: usize| (GAMMA * h * diagonal(i)).abs() > 1.0;
            for i in 0..n {
                y2[i] = if stiff(i) { stage1[i] } else { x[i] + (stage1[i] - x[i]) / GAMMA };
            }
        }
        let eq = StageEquation { system, t: t + h, c: GAMMA * h, rhs: &self.rhs, scale: &self.scale };
        let start = self.newton.choose_start(&eq, &mut y2, |i| stage1[i]);
        let stage2 = self.newton.solve(&eq, &mut self.matrix, &mut y2, start);
        self.stage1 = stage1;
        self.stage2 = y2;
        stage2?;
        // f(Y2) = (Y2 - rhs)/(gamma*h) from the converged stage equation.
        self.slope.resize(n, 0.0);
        for i in 0..n {
            self.slope[i] = (self.stage2[i] - self.rhs[i]) / (GAMMA * h);
        }
        Ok(())
    }

    /// The stages of a tableau of three stages or more: each
    /// Y_i - gamma*h*f(t + c_i*h, Y_i) = x + sum_{j<i} a_ij*h*k_j, with h*k_i read off the
    /// converged stage equation ((Y_i - rhs)/gamma: no extra evaluation, exact for the stiff
    /// parts, as in SDIRK2). The first stage starts as SDIRK2's first. A later one starts from
    /// the previous stage's slope carried on for the slow states and from the previous stage
    /// for the stiff ones (|gamma*h*J_ii| > 1, already on their slow manifold), or from the
    /// previous stage throughout where that is closer.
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
        self.matrix.factor(n, gamma * h)?;
        for stage in 0..tableau.stages {
            let a = &tableau.a[stage];
            for i in 0..n {
                let mut rhs = x[i];
                for j in 0..stage {
                    rhs += a[j] * self.slopes[j][i];
                }
                self.rhs[i] = rhs;
            }
            let t_stage = t + tableau.c[stage] * h;
            let mut y = std::mem::take(&mut self.stages[stage]);
            let start = if stage > 0 {
                let previous = std::mem::take(&mut self.stages[stage - 1]);
                {
                    let (diagonal, slope) = (self.matrix.diagonal(n), &self.slopes[stage - 1]);
                    for i in 0..n {
                        let stiff = (gamma * h * diagonal(i)).abs() > 1.0;
                        y[i] = if stiff { previous[i] } else { self.rhs[i] + gamma * slope[i] };
                    }
                }
                let eq = StageEquation { system, t: t_stage, c: gamma * h, rhs: &self.rhs, scale: &self.scale };
                let start = self.newton.choose_start(&eq, &mut y, |i| previous[i]);
                self.stages[stage - 1] = previous;
                start
            } else {
                self.first_stage_start(system, t, h, tableau.c[0], x, &mut y)
            };
            let eq = StageEquation { system, t: t_stage, c: gamma * h, rhs: &self.rhs, scale: &self.scale };
            let solved = self.newton.solve(&eq, &mut self.matrix, &mut y, start);
            for i in 0..n {
                self.slopes[stage][i] = (y[i] - self.rhs[i]) / gamma;
            }
            self.stages[stage] = y;
            solved?;
        }
        // f at the end (stiffly accurate: the last stage), the next step's first prediction.
        let last = &self.slopes[tableau.stages - 1];
        self.slope.resize(n, 0.0);
        for i in 0..n {
            self.slope[i] = last[i] / h;
        }
        Ok(())
    }

    /// The start of a first stage at t + c*h (its rhs `x` in `self.rhs`) into `y`: the last
    /// step's final slope carried on from `x`, or `x` itself where that is closer (after a
    /// change of input) or where there is no last step. Returns its residual norm, the
    /// residual in Newton's work space.
    fn first_stage_start<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        c: f64,
        x: &[f64],
        y: &mut [f64],
    ) -> f64 {
        let eq = StageEquation { system, t: t + c * h, c: self.scheme.gamma() * h, rhs: &self.rhs, scale: &self.scale };
        if self.slope.len() == x.len() {
            for i in 0..x.len() {
                y[i] = x[i] + c * h * self.slope[i];
            }
            self.newton.choose_start(&eq, y, |i| x[i])
        } else {
            y.copy_from_slice(x);
            self.newton.residual(&eq, y)
        }
    }

    /// The filtered error estimate M^-1 * err in the weighted RMS norm. SDIRK2:
    /// err = gamma*h*(k2 - k1), with h*k1 = (Y1 - x)/gamma and
    /// h*k2 = (Y2 - x - (1 - gamma)*h*k1)/gamma. SDIRK3: err = sum (b_i - b^_i)*h*k_i.
    fn error_estimate(&mut self, x: &[f64], weights: &[f64]) -> f64 {
        let n = x.len();
        self.error.resize(n, 0.0);
        match self.scheme {
            Scheme::Sdirk2 => {
                for i in 0..n {
                    let hk1 = (self.stage1[i] - x[i]) / GAMMA;
                    let hk2 = (self.stage2[i] - x[i] - (1.0 - GAMMA) * hk1) / GAMMA;
                    self.error[i] = GAMMA * (hk2 - hk1);
                }
            }
            scheme => {
                let tableau = scheme.tableau();
                for i in 0..n {
                    self.error[i] =
                        (0..tableau.stages).map(|j| (tableau.b[j] - tableau.b_hat[j]) * self.slopes[j][i]).sum();
                }
            }
        }
        if self.matrix.is_factored() {
            self.matrix.solve(&mut self.error);
        }
        let sum: f64 = (0..n).map(|i| (self.error[i] / weights[i]).powi(2)).sum();
        let e = (sum / n as f64).sqrt();
        if e.is_finite() { e } else { f64::INFINITY }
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

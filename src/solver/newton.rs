//! Newton's method on one stage equation G(u) = u - c*f(t, u) - rhs = 0 of an implicit
//! method, on the iteration matrix M = I - c*J: a backtracking line search
//! ([`super::line_search`]), a fresh Jacobian where the iteration slows down or finds no
//! descent, and full steps as the last resort. [`Convergence`] judges each iteration.

use super::iteration_matrix::{IterationMatrix, Singular};
use super::line_search;
use super::system::OdeSystem;

/// Newton stops when the remaining error, predicted from the last correction and the rate
/// of contraction, is below this fraction of every state's scale: far below the truncation
/// error of any useful step (the default error tolerance is 1e-3), and loose enough for one
/// or two iterations per stage. Looser, the conserved fluid drifts beyond what
/// tests/physics_storage.rs and tests/long_run.rs allow.
const NEWTON_TOLERANCE: f64 = 1e-7;
/// Under an error tolerance below 1e-3, the Newton tolerance follows it down, this fraction
/// of it: the integration error falls with the tolerance, and the Newton residue must stay
/// below it (the conserved fluid of tests/physics_storage.rs drifts with the larger of the
/// two).
const NEWTON_PER_ERROR_TOLERANCE: f64 = 1e-4;
const MAX_NEWTON_ITERATIONS: usize = 15;
/// Full Newton steps tried once the line search has failed ([`Newton::undamped`]).
const UNDAMPED_ITERATIONS: usize = 6;
/// A correction above this fraction of the previous one calls for a fresh Jacobian.
const SLOW_CONTRACTION: f64 = 0.05;
/// A step that leaves the residual above this fraction of what it was hardly lowers it.
const STALLING: f64 = 0.9;

/// What an iteration says about the iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The error left after the correction is below the tolerance.
    Converged,
    /// The residual did not fall at all, even damped: the Jacobian no longer describes the
    /// iterate (a port opened, a contact closed since it was taken).
    Diverged,
    /// The residual hardly fell, twice in a row.
    Stalled,
    /// It fell, but only damped or with a slow contraction: time for a fresh Jacobian.
    TooSlow,
    /// It fell at full step, contracting fast.
    Contracting,
}

/// The convergence test of one Newton iteration: its tolerance and iteration limit, and
/// what it has seen so far (the rate of contraction, the stalls).
#[derive(Clone, Copy, Debug)]
pub struct Convergence {
    /// Of the remaining error, in units of each state's max(scale, |u|).
    tolerance: f64,
    max_iterations: usize,
    /// The size of the last full correction, infinite before one or after a damped step.
    previous: f64,
    /// Consecutive steps that hardly lowered the residual.
    stalls: u32,
    /// The Jacobian was refreshed since the last full correction: that correction's size
    /// measures the old matrix, so the next one's ratio to it is no sign of slow contraction.
    refreshed: bool,
}

impl Convergence {
    pub fn new(tolerance: f64, max_iterations: usize) -> Self {
        Self { tolerance, max_iterations, previous: f64::INFINITY, stalls: 0, refreshed: false }
    }

    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// On a correction of size `step`: converged if it leaves an error below the tolerance,
    /// step*theta/(1 - theta) for a linear contraction theta = step/previous (the step itself
    /// before a rate is known), else contracting.
    pub fn on_correction(&self, step: f64) -> Verdict {
        let theta = step / self.previous;
        let remaining = if theta > 0.0 && theta < 1.0 { step * theta / (1.0 - theta) } else { step };
        if step < self.tolerance || remaining < self.tolerance { Verdict::Converged } else { Verdict::Contracting }
    }

    /// On the step lambda times a correction of size `step`, which took the residual norm from
    /// `norm` to `trial_norm`.
    pub fn on_step(&mut self, step: f64, lambda: f64, norm: f64, trial_norm: f64) -> Verdict {
        if trial_norm >= norm {
            return Verdict::Diverged;
        }
        self.stalls = if trial_norm > STALLING * norm { self.stalls + 1 } else { 0 };
        if self.stalls >= 2 {
            return Verdict::Stalled;
        }
        let slow = lambda < 1.0 || (step > SLOW_CONTRACTION * self.previous && !self.refreshed);
        self.refreshed = false;
        // A rate of contraction is only meaningful between full Newton steps.
        self.previous = if lambda < 1.0 { f64::INFINITY } else { step };
        if slow { Verdict::TooSlow } else { Verdict::Contracting }
    }

    /// The Jacobian was refreshed after a slow contraction (see `refreshed`).
    pub fn on_refresh(&mut self) {
        self.refreshed = true;
    }

    /// Records a full correction of size `step` taken without a line search.
    pub fn record(&mut self, step: f64) {
        self.previous = step;
    }

    /// Forgets the rate of contraction (the Jacobian changed).
    pub fn restart(&mut self) {
        self.previous = f64::INFINITY;
    }
}

/// Why Newton's method gave up on a stage. The integrator tries the step in halves whatever
/// the reason; the residual norms (weighted by the states' scales) are for diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NewtonFailure {
    /// The iteration matrix I - gamma*h*J could not be factorised.
    SingularMatrix,
    /// A correction or a residual was not finite.
    NotFinite,
    /// The residual would not fall even on a fresh Jacobian, and full steps from there did
    /// not converge either.
    Diverged { residual: f64 },
    /// The residual hardly fell twice in a row, and full steps from there did not converge.
    Stalled { residual: f64 },
    /// Still above the tolerance after the iteration limit.
    IterationLimit { residual: f64 },
}

impl From<Singular> for NewtonFailure {
    fn from(_: Singular) -> Self {
        NewtonFailure::SingularMatrix
    }
}

/// One stage equation u - c*f(t, u) = rhs, weighted by `scale` (one per state).
pub struct StageEquation<'a, S: ?Sized> {
    pub system: &'a S,
    pub t: f64,
    /// gamma*h.
    pub c: f64,
    pub rhs: &'a [f64],
    pub scale: &'a [f64],
}

/// Newton's tolerance, work space and counters.
#[derive(Clone, Debug)]
pub struct Newton {
    tolerance: f64,
    /// f(t, u) and the residual G(u) of the last evaluation.
    f: Vec<f64>,
    g: Vec<f64>,
    /// The first start's rates and residual while `choose_start` tries the second.
    kept_f: Vec<f64>,
    kept_g: Vec<f64>,
    trial: Vec<f64>,
    delta: Vec<f64>,
    pub iterations: u64,
    /// Evaluations of f for residuals.
    pub evaluations: u64,
    /// Scalar solves of the locals that stopped without converging ([`OdeSystem::solve_locals`]).
    pub local_failures: u64,
}

impl Default for Newton {
    fn default() -> Self {
        Self {
            tolerance: NEWTON_TOLERANCE,
            f: Vec::new(),
            g: Vec::new(),
            kept_f: Vec::new(),
            kept_g: Vec::new(),
            trial: Vec::new(),
            delta: Vec::new(),
            iterations: 0,
            evaluations: 0,
            local_failures: 0,
        }
    }
}

impl Newton {
    /// Tightens the tolerance under an error tolerance `tolerance` below 1e-3 (0: no error
    /// control, the default tolerance).
    pub fn set_error_tolerance(&mut self, tolerance: f64) {
        self.tolerance = if tolerance > 0.0 {
            NEWTON_TOLERANCE.min(NEWTON_PER_ERROR_TOLERANCE * tolerance)
        } else {
            NEWTON_TOLERANCE
        };
    }

    /// Sizes the work space for `n` states.
    pub fn resize(&mut self, n: usize) {
        for v in [&mut self.f, &mut self.g, &mut self.trial, &mut self.delta] {
            v.resize(n, 0.0);
        }
    }

    /// Residual G(u) = u - c*f(t, u) - rhs into the work space, and its weighted 2-norm
    /// (infinite if not finite).
    pub fn residual<S: OdeSystem + ?Sized>(&mut self, eq: &StageEquation<'_, S>, u: &[f64]) -> f64 {
        eq.system.derivatives(eq.t, u, &mut self.f);
        self.evaluations += 1;
        let mut sum = 0.0;
        let c = eq.c;
        // Zipped slices: no bounds checks in the loop that runs at every evaluation.
        for ((g, (&u, &f)), (&rhs, &scale)) in
            self.g.iter_mut().zip(u.iter().zip(&self.f)).zip(eq.rhs.iter().zip(eq.scale))
        {
            *g = u - c * f - rhs;
            let w = *g / scale.max(u.abs());
            sum += w * w;
        }
        let norm = sum.sqrt();
        if norm.is_finite() { norm } else { f64::INFINITY }
    }

    /// Starts Newton from `u` (a prediction), or from `second` if `u` does not look close
    /// and `second` has the smaller residual. Leaves the start in `u`, its residual in the
    /// work space, and returns the residual's norm. A start close to the solution saves
    /// iterations; a bad one can make Newton fail where a shorter step would not.
    pub fn choose_start<S: OdeSystem + ?Sized>(
        &mut self,
        eq: &StageEquation<'_, S>,
        u: &mut [f64],
        second: impl Fn(usize) -> f64,
    ) -> f64 {
        // Below 1e-2 the prediction is almost always the better start: the second is not
        // worth its evaluation.
        const CLOSE: f64 = 1e-2;
        let norm_first = self.residual(eq, u);
        if norm_first < CLOSE {
            return norm_first;
        }
        let mut candidate = std::mem::take(&mut self.trial);
        for (i, v) in candidate.iter_mut().enumerate() {
            *v = second(i);
        }
        // The first's rates and residual kept aside: going back to it costs no evaluation.
        let n = u.len();
        self.kept_f.resize(n, 0.0);
        self.kept_g.resize(n, 0.0);
        std::mem::swap(&mut self.f, &mut self.kept_f);
        std::mem::swap(&mut self.g, &mut self.kept_g);
        let norm_second = self.residual(eq, &candidate);
        let norm = if norm_second < norm_first {
            u.copy_from_slice(&candidate);
            norm_second
        } else {
            std::mem::swap(&mut self.f, &mut self.kept_f);
            std::mem::swap(&mut self.g, &mut self.kept_g);
            norm_first
        };
        self.trial = candidate;
        norm
    }

    /// Solves the stage equation for u from `u`: Newton's method on the current
    /// factorisation of `matrix` with a backtracking line search. A damped or slowly
    /// contracting iteration refreshes the Jacobian at the current iterate. `norm` is the
    /// residual norm of the start `u`, whose residual is in the work space (as
    /// [`Newton::residual`] or [`Newton::choose_start`] leave it).
    pub fn solve<S: OdeSystem + ?Sized>(
        &mut self,
        eq: &StageEquation<'_, S>,
        matrix: &mut IterationMatrix,
        u: &mut [f64],
        mut norm: f64,
    ) -> Result<(), NewtonFailure> {
        let mut convergence = Convergence::new(self.tolerance, MAX_NEWTON_ITERATIONS);
        let mut refreshed_here = false;
        // Locals are solved at every iterate. A system without locals that solves some
        // states alone has them solved only once the iteration shows trouble (a damped step,
        // a slow contraction): where the full iteration converges at once (most steps,
        // once a transient has passed) the scalar solves and the extra residual would cost
        // a third more per step for nothing.
        let mut relaxing = eq.system.local_states() > 0;
        if relaxing {
            self.local_failures += u64::from(eq.system.solve_locals(eq.t, u, eq.c, eq.rhs, eq.scale));
            norm = self.residual(eq, u);
        }
        for _ in 0..convergence.max_iterations() {
            self.iterations += 1;
            if !matrix.is_factored() {
                return Err(NewtonFailure::SingularMatrix);
            }
            let step = self.correction(matrix, eq.scale, u).ok_or(NewtonFailure::NotFinite)?;
            if convergence.on_correction(step) == Verdict::Converged {
                for (u, d) in u.iter_mut().zip(&self.delta) {
                    *u += d;
                }
                return Ok(());
            }
            let mut trial = std::mem::take(&mut self.trial);
            let (lambda, trial_norm) =
                line_search::backtrack(norm, |lambda| self.trial_point(eq, u, lambda, &mut trial, relaxing));
            self.trial = trial;
            match convergence.on_step(step, lambda, norm, trial_norm) {
                // Take the Jacobian again here, once per failure, before giving up.
                Verdict::Diverged if !refreshed_here => {
                    if !relaxing && eq.system.solves_locals() {
                        relaxing = true;
                        self.local_failures += u64::from(eq.system.solve_locals(eq.t, u, eq.c, eq.rhs, eq.scale));
                    }
                    self.refresh(eq, matrix, u)?;
                    norm = self.residual(eq, u);
                    refreshed_here = true;
                    convergence.restart();
                }
                // Give up early: a shorter step does better than more iterations.
                verdict @ (Verdict::Diverged | Verdict::Stalled) => {
                    return self.undamped(eq, matrix, u, relaxing, verdict);
                }
                verdict => {
                    refreshed_here = false;
                    u.copy_from_slice(&self.trial);
                    norm = trial_norm;
                    if verdict == Verdict::TooSlow {
                        let relax_now = !relaxing && eq.system.solves_locals();
                        if relax_now {
                            relaxing = true;
                            self.local_failures += u64::from(eq.system.solve_locals(eq.t, u, eq.c, eq.rhs, eq.scale));
                        }
                        self.refresh(eq, matrix, u)?;
                        convergence.on_refresh();
                        // The residual of `u` is still in the work space (the refresh
                        // evaluates f into the matrix's own), unless its states were just
                        // solved.
                        if relax_now {
                            norm = self.residual(eq, u);
                        }
                    }
                }
            }
        }
        Err(NewtonFailure::IterationLimit { residual: norm })
    }

    /// The Jacobian at `u`, factorised.
    fn refresh<S: OdeSystem + ?Sized>(
        &mut self,
        eq: &StageEquation<'_, S>,
        matrix: &mut IterationMatrix,
        u: &[f64],
    ) -> Result<(), NewtonFailure> {
        matrix.refresh(eq.system, eq.t, u);
        Ok(matrix.factor(u.len(), eq.c)?)
    }

    /// The Newton correction -M^-1 G(u) into `delta` (the residual G(u) in `g`), and its
    /// size: the largest |delta_i| in units of max(scale_i, |u_i|); None if that is not
    /// finite.
    fn correction(&mut self, matrix: &IterationMatrix, scale: &[f64], u: &[f64]) -> Option<f64> {
        for (d, g) in self.delta.iter_mut().zip(&self.g) {
            *d = -g;
        }
        matrix.solve(&mut self.delta);
        let step = self
            .delta
            .iter()
            .zip(scale.iter().zip(u.iter()))
            .map(|(d, (s, u))| d.abs() / s.max(u.abs()))
            .fold(0.0, f64::max);
        step.is_finite().then_some(step)
    }

    /// The iterate u + lambda*delta (its locals solved if `relaxing`) into `trial`; returns
    /// its residual norm, its residual in the work space.
    fn trial_point<S: OdeSystem + ?Sized>(
        &mut self,
        eq: &StageEquation<'_, S>,
        u: &[f64],
        lambda: f64,
        trial: &mut [f64],
        relaxing: bool,
    ) -> f64 {
        for i in 0..u.len() {
            trial[i] = u[i] + lambda * self.delta[i];
        }
        if relaxing {
            self.local_failures += u64::from(eq.system.solve_locals(eq.t, trial, eq.c, eq.rhs, eq.scale));
        }
        self.residual(eq, trial)
    }

    /// The last resort of [`Newton::solve`] once its line search finds no descent
    /// (`verdict`): full Newton steps from `u` on a fresh Jacobian, accepted only if they
    /// converge within [`UNDAMPED_ITERATIONS`]. A residual norm can rise at a full step that
    /// nonetheless leads to the root: where one state's rate curves strongly along the
    /// correction (a butterfly entering its stop at speed, the damper engaged over the first
    /// 0.1 mrad: the step that makes the angle consistent raises the rate's residual a
    /// hundredfold), the next step, the angle fixed, is nearly linear. The line search,
    /// holding the norm down, cannot get there, and every halving of the step fails the same
    /// way.
    fn undamped<S: OdeSystem + ?Sized>(
        &mut self,
        eq: &StageEquation<'_, S>,
        matrix: &mut IterationMatrix,
        u: &mut [f64],
        relaxing: bool,
        verdict: Verdict,
    ) -> Result<(), NewtonFailure> {
        self.refresh(eq, matrix, u)?;
        let mut residual = self.residual(eq, u);
        let mut convergence = Convergence::new(self.tolerance, UNDAMPED_ITERATIONS);
        for _ in 0..convergence.max_iterations() {
            self.iterations += 1;
            let step = self.correction(matrix, eq.scale, u).ok_or(NewtonFailure::NotFinite)?;
            for (u, d) in u.iter_mut().zip(&self.delta) {
                *u += d;
            }
            if convergence.on_correction(step) == Verdict::Converged {
                return Ok(());
            }
            if relaxing {
                self.local_failures += u64::from(eq.system.solve_locals(eq.t, u, eq.c, eq.rhs, eq.scale));
            }
            residual = self.residual(eq, u);
            if residual == f64::INFINITY {
                return Err(NewtonFailure::NotFinite);
            }
            convergence.record(step);
        }
        Err(match verdict {
            Verdict::Stalled => NewtonFailure::Stalled { residual },
            _ => NewtonFailure::Diverged { residual },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body entering a stop at speed, the stop's damper engaged smoothly over the first
    /// `DEPTH` of penetration (w = 3r^2 - 2r^3, r = x/DEPTH): x' = v, v' = -C*w(x)*v.
    struct DampedContact;
    const DEPTH: f64 = 1e-4;
    impl OdeSystem for DampedContact {
        fn dimension(&self) -> usize {
            2
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            let r = (x[0] / DEPTH).clamp(0.0, 1.0);
            dx[0] = x[1];
            dx[1] = -4e4 * r * r * (3.0 - 2.0 * r) * x[1];
        }
        fn scales(&self, _x: &[f64], scale: &mut [f64]) {
            scale.copy_from_slice(&[0.4, 40.0]);
        }
    }

    /// x' = -x with one local state, x[1]' = -x[1], whose solve reports a failure each call.
    struct FailingLocal;
    impl OdeSystem for FailingLocal {
        fn dimension(&self) -> usize {
            2
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
            dx[1] = -x[1];
        }
        fn local_states(&self) -> usize {
            1
        }
        fn solve_locals(&self, _t: f64, x: &mut [f64], c: f64, rhs: &[f64], _scale: &[f64]) -> u32 {
            x[1] = rhs[1] / (1.0 + c);
            1
        }
    }

    #[test]
    fn the_locals_solves_that_do_not_converge_are_counted() {
        let x = [1.0, 1.0];
        let scale = [1.0; 2];
        let eq = StageEquation { system: &FailingLocal, t: 0.0, c: 0.1, rhs: &x, scale: &scale };
        let (mut newton, mut matrix) = (Newton::default(), IterationMatrix::default());
        newton.resize(2);
        matrix.refresh(&FailingLocal, 0.0, &x);
        matrix.factor(2, 0.1).unwrap();
        let mut u = x;
        let norm = newton.residual(&eq, &u);
        newton.solve(&eq, &mut matrix, &mut u, norm).expect("converges");
        // One solve at the start and one at each trial point of the line search.
        assert!(newton.local_failures >= 1, "{}", newton.local_failures);
        assert!(
            newton.local_failures <= newton.iterations + 1,
            "{} in {} iterations",
            newton.local_failures,
            newton.iterations
        );
    }

    #[test]
    fn newton_reaches_a_root_its_line_search_cannot() {
        // Stage equation u - c*f(u) = rhs at 1 us from a start whose position lags the
        // root's by 8.5 um (as the rotary distributor's butterfly entering its stop): the
        // full correction makes the position consistent and raises the velocity's residual
        // tenfold (the damper's force curves as 6*C*v/DEPTH^2 in x); no damped correction
        // lowers the norm by a fair share.
        // Without the fallback this stage fails.
        let gamma = super::super::tableau::SDIRK2.gamma;
        let (h, x) = (1e-6, [1.25e-5, 23.0]);
        let mut scale = [0.0; 2];
        DampedContact.scales(&x, &mut scale);
        let eq = StageEquation { system: &DampedContact, t: 0.0, c: gamma * h, rhs: &x, scale: &scale };
        let (mut newton, mut matrix) = (Newton::default(), IterationMatrix::default());
        newton.resize(2);
        matrix.refresh(&DampedContact, 0.0, &x);
        matrix.factor(2, gamma * h).unwrap();
        let mut u = [4e-6, 23.0];
        let norm = newton.residual(&eq, &u);
        newton.solve(&eq, &mut matrix, &mut u, norm).expect("converges");
        let mut f = [0.0; 2];
        DampedContact.derivatives(0.0, &u, &mut f);
        for i in 0..2 {
            let g = u[i] - gamma * h * f[i] - x[i];
            assert!(g.abs() < 1e-9 * [0.4, 40.0][i], "residual {g:e} in state {i}: {u:?}");
        }
    }

    #[test]
    fn the_convergence_test_predicts_the_remaining_error_from_the_rate() {
        let mut convergence = Convergence::new(1e-7, 15);
        // Before a rate is known the correction itself must be below the tolerance.
        assert_eq!(convergence.on_correction(1e-6), Verdict::Contracting);
        assert_eq!(convergence.on_correction(0.5e-7), Verdict::Converged);
        // A full step of 1e-3 that lowered the residual by half: contracting.
        assert_eq!(convergence.on_step(1e-3, 1.0, 1.0, 0.5), Verdict::Contracting);
        // Then 1e-6 after 1e-3: theta = 1e-3, about 1e-9 left.
        assert_eq!(convergence.on_correction(1e-6), Verdict::Converged);
        // A correction above 0.05 of the previous: too slow, a fresh Jacobian.
        assert_eq!(convergence.on_step(1e-4, 1.0, 0.5, 0.3), Verdict::TooSlow);
        // Damped: too slow too, and the rate is forgotten.
        assert_eq!(convergence.on_step(1e-6, 0.5, 0.3, 0.2), Verdict::TooSlow);
        assert_eq!(convergence.on_correction(1e-6), Verdict::Contracting);
    }

    #[test]
    fn the_first_correction_on_a_fresh_jacobian_is_not_judged_against_the_old_ones() {
        let mut convergence = Convergence::new(1e-7, 15);
        assert_eq!(convergence.on_step(2.5e-3, 1.0, 1.0, 8e-3), Verdict::Contracting);
        // 7e-4 after 2.5e-3 on the same matrix: too slow, and the Jacobian is refreshed.
        assert_eq!(convergence.on_step(7e-4, 1.0, 8e-3, 1e-3), Verdict::TooSlow);
        convergence.on_refresh();
        // The next correction, on the fresh matrix, against one taken on the old: no verdict.
        assert_eq!(convergence.on_step(6e-4, 1.0, 1e-3, 2e-7), Verdict::Contracting);
        // The one after is judged again.
        assert_eq!(convergence.on_step(1e-4, 1.0, 2e-7, 1e-7), Verdict::TooSlow);
    }

    #[test]
    fn no_descent_diverges_and_two_small_decreases_stall() {
        let mut convergence = Convergence::new(1e-7, 15);
        assert_eq!(convergence.on_step(1.0, 1.0, 1.0, 1.0), Verdict::Diverged);
        assert_eq!(convergence.on_step(1.0, 1.0, 1.0, 0.95), Verdict::Contracting);
        assert_eq!(convergence.on_step(1.0, 1.0, 0.95, 0.9), Verdict::Stalled);
        // A real decrease in between resets the count.
        let mut convergence = Convergence::new(1e-7, 15);
        for (norm, trial) in [(1.0, 0.95), (0.95, 0.5), (0.5, 0.48)] {
            assert_ne!(convergence.on_step(1.0, 0.5, norm, trial), Verdict::Stalled);
        }
    }
}

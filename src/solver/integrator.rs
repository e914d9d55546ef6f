//! The integrator a model steps with: method selection, and how an interval of the fixed
//! time grid is covered.
//!
//! Every grid interval of length H (the `solver.step`) is covered by pieces of H/2^k. A
//! piece whose error estimate exceeds the tolerance, whose Newton iterations fail, or whose
//! result leaves the physical range is replaced by its two halves, down to H/2^MAX_DEPTH.
//! The subdivision of an interval depends only on the state at its start and on the depth
//! the previous interval ended with (kept in the saved state), never on where communication
//! points fall: the grid stays fixed, and masters whose points lie on it get bit-identical
//! results whatever their step pattern. With a tolerance of zero every interval is one
//! step (pure fixed step), subdivided only on failure.

use super::dirk::{self, Dirk, Scheme, Stats};
use super::rk4::Rk4;
use super::system::OdeSystem;
use serde::{Deserialize, Serialize};

/// The integration method; its `solver.method` codes are the model's (`model/params.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// L-stable, second order, implicit: for stiff systems at large steps.
    Sdirk2,
    /// Classical explicit Runge-Kutta of order 4: the reference at small steps.
    Rk4,
    /// L-stable, third order, implicit (Alexander's SDIRK3): three stages a step for larger
    /// pieces where the solution is smooth.
    Sdirk3,
}

impl Method {
    /// The implicit scheme of the method (RK4: none; SDIRK2's, unused).
    fn scheme(self) -> Scheme {
        match self {
            Method::Sdirk3 => Scheme::Sdirk3,
            Method::Sdirk2 | Method::Rk4 => Scheme::Sdirk2,
        }
    }
}

/// Pieces are never shorter than H/2^MAX_DEPTH (about 1 us at H = 1 ms).
pub const MAX_DEPTH: u32 = 10;
/// The error estimate refines down to H/2^ERROR_DEPTH only (16 us at H = 1 ms); deeper
/// levels are for failed Newton iterations. Below it, the estimate measures layers the
/// outputs never see: after a step of an input, the chamber pressures jump within tens
/// of nanoseconds, and their estimate stays of order one at any step.
pub const ERROR_DEPTH: u32 = 6;
/// An interval whose last piece had an error below this fraction of the tolerance lets the
/// next interval start one level shallower.
const COARSEN_BELOW: f64 = 0.1;
/// Halving a piece rejected for its error is futile when the halves' error estimates stay
/// above this fraction of the whole's: a converging estimate of a second-order method with
/// a first-order embedded one falls about fourfold (SDIRK3's, second-order embedded, about
/// eightfold). What does not fall is a layer the
/// step cannot resolve (the ringing of a lightly damped stiff mode, re-excited by every
/// step of a held input): the interval stops refining once [`FUTILE_HALVINGS`] halvings in
/// a row were futile, and the following intervals accept at the level found futile instead
/// of refining down to ERROR_DEPTH for nothing, going one level deeper again per interval
/// without futility.
const FUTILE_ABOVE: f64 = 0.5;
/// Within an interval, a piece over the tolerance is accepted once this many halvings in a
/// row on its way down were futile: one or two alone are common where a step meets a stiff
/// mode (h*lambda about 1), where the estimate rises before it falls.
const FUTILE_HALVINGS: u32 = 3;
/// A piece whose error, predicted from the last piece accepted in the same interval at a
/// deeper level (fourfold per level for SDIRK2: local error O(h^2) of the embedded
/// first-order solution; eightfold for SDIRK3, [`Scheme::error_growth_per_doubling`]), is
/// above this is split without being tried: inside a transient the tree
/// otherwise tries every second half at its own level, twice or four times the size just
/// accepted, and rejects it (or its Newton fails, the costliest outcome), for nothing.
const PRESPLIT_ABOVE: f64 = 1.0;

/// A piece's error estimate and, on its way down, how many halvings in a row up to it
/// were futile ([`FUTILE_ABOVE`]); what a piece hands its halves.
#[derive(Clone, Copy, Debug)]
struct Descent {
    error: f64,
    futile_halvings: u32,
}

impl Descent {
    /// A piece of error estimate `error` whose parent, if tried, was `parent`.
    fn of(error: f64, parent: Option<Descent>) -> Descent {
        let futile_halvings = match parent {
            Some(parent) if error > FUTILE_ABOVE * parent.error => parent.futile_halvings + 1,
            _ => 0,
        };
        Descent { error, futile_halvings }
    }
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

/// The model's check of a piece's result: Err(reason) refuses it (a state out of its
/// physical range), and the piece is tried again in halves.
pub type Accept<'a> = &'a dyn Fn(&[f64]) -> Result<(), String>;

/// Why one try of a piece failed; a failed piece is tried again in halves.
#[derive(Clone, Debug, PartialEq)]
enum Failure {
    /// Newton's iterations failed on a stage.
    Newton,
    /// `accept` refused the result, for this reason.
    Refused(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Newton => f.write_str("Newton iterations did not converge"),
            Failure::Refused(reason) => f.write_str(reason),
        }
    }
}

/// Interval statistics (not part of the saved state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IntegratorStats {
    pub method: Stats,
    pub intervals: u64,
    pub pieces: u64,
    pub rejected: u64,
    pub deepest: u32,
    /// Pieces accepted although their error estimate exceeded the tolerance: at the deepest
    /// level the error control refines to, or where halving proved futile (reported rather
    /// than failed).
    pub over_tolerance: u64,
}

/// The part of the integrator a saved state carries.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Saved {
    method: Method,
    tolerance: f64,
    depth_hint: u32,
    error_depth: u32,
    dirk: dirk::Memory,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "Saved", into = "Saved")]
pub struct Integrator {
    method: Method,
    /// Relative to each state's scale; 0 disables the error control.
    tolerance: f64,
    depth_hint: u32,
    /// Pieces at or below this level are accepted whatever their error (at most
    /// ERROR_DEPTH; lowered where refining proved futile, see FUTILE_ABOVE).
    error_depth: u32,
    /// The shallowest level at which refining proved futile in the current interval.
    futile_at: Option<u32>,
    dirk: Dirk,
    rk4: Rk4,
    stats: IntegratorStats,
    weights: Vec<f64>,
    start: Vec<f64>,
    /// One buffer per subdivision level, so that rejecting a piece never allocates.
    before: Vec<Vec<f64>>,
    /// Depth and error of the last accepted piece: where the next interval starts.
    last_piece: (u32, f64),
    /// (depth, error) of the last piece accepted in the current interval, if any.
    accepted_here: Option<(u32, f64)>,
    /// Quadrature rates at a stage, and the quadratures at the start of the interval.
    rates: Vec<f64>,
    q_start: Vec<f64>,
    /// When recording ([`Integrator::record`]): the end (t, x then q) of every piece
    /// accepted since, what a dense output samples between communication points.
    trail: Option<Vec<(f64, Vec<f64>)>>,
}

impl From<Saved> for Integrator {
    fn from(s: Saved) -> Self {
        let mut i = Integrator::new(s.method, s.tolerance);
        i.depth_hint = s.depth_hint.min(MAX_DEPTH);
        i.error_depth = s.error_depth.min(ERROR_DEPTH);
        i.dirk.restore(&s.dirk);
        i
    }
}

impl From<Integrator> for Saved {
    fn from(i: Integrator) -> Self {
        Saved {
            method: i.method,
            tolerance: i.tolerance,
            depth_hint: i.depth_hint,
            error_depth: i.error_depth,
            dirk: i.dirk.memory(),
        }
    }
}

/// What [`Integrator::rollback`] needs to undo steps: the carried memory, kept in reusable
/// buffers so that taking a checkpoint per communication step does not allocate.
#[derive(Clone, Debug, Default)]
pub struct Checkpoint {
    depth_hint: u32,
    error_depth: u32,
    dirk: dirk::Memory,
}

impl Integrator {
    /// Copies what the next steps change into `checkpoint`.
    pub fn checkpoint(&self, checkpoint: &mut Checkpoint) {
        checkpoint.depth_hint = self.depth_hint;
        checkpoint.error_depth = self.error_depth;
        self.dirk.save(&mut checkpoint.dirk);
    }

    /// Returns to `checkpoint`: the next steps are those a run from there would take.
    pub fn rollback(&mut self, checkpoint: &Checkpoint) {
        self.depth_hint = checkpoint.depth_hint;
        self.error_depth = checkpoint.error_depth;
        self.dirk.restore(&checkpoint.dirk);
    }

    pub fn new(method: Method, tolerance: f64) -> Self {
        let tolerance = if tolerance.is_finite() && tolerance > 0.0 { tolerance } else { 0.0 };
        let mut dirk = Dirk::new(method.scheme());
        dirk.set_error_tolerance(tolerance);
        Self {
            method,
            tolerance,
            depth_hint: 0,
            error_depth: ERROR_DEPTH,
            futile_at: None,
            dirk,
            rk4: Rk4::default(),
            stats: IntegratorStats::default(),
            weights: Vec::new(),
            start: Vec::new(),
            before: Vec::new(),
            last_piece: (0, 0.0),
            accepted_here: None,
            rates: Vec::new(),
            q_start: Vec::new(),
            trail: None,
        }
    }

    /// Starts (or, `false`, stops) recording the ends of the accepted pieces.
    pub fn record(&mut self, on: bool) {
        self.trail = on.then(Vec::new);
    }

    /// The piece ends recorded since the last call (empty when not recording).
    pub fn take_trail(&mut self) -> Vec<(f64, Vec<f64>)> {
        self.trail.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// How many piece ends are recorded: a mark to [`Integrator::forget_trail_after`].
    pub fn trail_len(&self) -> usize {
        self.trail.as_ref().map_or(0, Vec::len)
    }

    /// Forgets the piece ends recorded after `mark`, those of steps undone.
    pub fn forget_trail_after(&mut self, mark: usize) {
        if let Some(trail) = &mut self.trail {
            trail.truncate(mark);
        }
    }

    /// This integrator recording as `other` did, its trail included.
    pub fn recording_as(mut self, other: &mut Integrator) -> Self {
        self.trail = other.trail.take();
        self
    }

    pub fn method(&self) -> Method {
        self.method
    }

    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    pub fn stats(&self) -> IntegratorStats {
        IntegratorStats { method: self.dirk.stats(), ..self.stats }
    }

    /// False for a memory that cannot belong to a system of dimension `n`.
    pub fn fits(&self, n: usize) -> bool {
        self.dirk.fits(n) && self.depth_hint <= MAX_DEPTH && self.error_depth <= ERROR_DEPTH
    }

    /// Advances `x` over the grid interval [t, t + h], and the quadratures `q` of
    /// [`OdeSystem::quadratures`] with it. Pieces that fail (Newton, the error estimate, or
    /// `accept`, which refuses states out of their physical range) are split; if a piece
    /// fails at the deepest level, `x` and `q` are back at their values at `t` and the
    /// error says why.
    ///
    /// `full`: the interval is the grid's whole step, not a partial one (up to the next grid
    /// point, or a remainder). The subdivision levels a verdict of futility names are
    /// fractions of the interval: taken from a partial interval or applied to one, such a
    /// verdict would accept pieces of another size than the one it was found at. A partial
    /// interval therefore refines down to ERROR_DEPTH and leaves the verdict of the full
    /// intervals as it was.
    #[allow(clippy::too_many_arguments)]
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        q: &mut [f64],
        h: f64,
        full: bool,
        accept: Accept<'_>,
    ) -> Result<(), StepError> {
        let verdict = self.error_depth;
        if !full {
            self.error_depth = ERROR_DEPTH;
        }
        let n = x.len();
        self.stats.intervals += 1;
        let mut start = std::mem::take(&mut self.start);
        start.clear();
        start.extend_from_slice(x);
        self.q_start.clear();
        self.q_start.extend_from_slice(q);
        self.rates.resize(q.len(), 0.0);
        if self.before.len() <= MAX_DEPTH as usize {
            self.before.resize(MAX_DEPTH as usize + 1, Vec::new());
        }
        if self.tolerance > 0.0 {
            self.weights.resize(n, 1.0);
            system.scales(x, &mut self.weights);
            let tol = self.tolerance;
            self.weights.iter_mut().for_each(|w| *w *= tol);
        }
        let depth = self.depth_hint;
        self.futile_at = None;
        self.accepted_here = None;
        let pieces = 1u64 << depth;
        let piece = h / pieces as f64; // exact: a power of two
        let mut result = Ok(());
        let mark = self.trail_len();
        for k in 0..pieces {
            result = self.piece(system, t + k as f64 * piece, x, q, piece, depth, None, accept).map(|_| ());
            if result.is_err() {
                break;
            }
        }
        match &result {
            Ok(()) => {
                let (depth, error) = self.last_piece;
                self.depth_hint = if error < COARSEN_BELOW { depth.saturating_sub(1) } else { depth };
                self.error_depth = match self.futile_at {
                    Some(level) => level.min(self.error_depth),
                    None => (self.error_depth + 1).min(ERROR_DEPTH),
                };
                self.depth_hint = self.depth_hint.min(self.error_depth);
            }
            Err(_) => {
                x.copy_from_slice(&start);
                q.copy_from_slice(&self.q_start);
                self.forget_trail_after(mark);
            }
        }
        self.start = start;
        if !full {
            self.error_depth = verdict;
        }
        result
    }

    /// One piece [t, t + h] at subdivision level `depth`, split into halves on failure;
    /// `parent`: the descent to the piece it halves, if that was tried. The
    /// quadratures advance with accepted pieces only. Returns the largest error estimate of
    /// the pieces accepted.
    #[allow(clippy::too_many_arguments)]
    fn piece<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        q: &mut [f64],
        h: f64,
        depth: u32,
        parent: Option<Descent>,
        accept: Accept<'_>,
    ) -> Result<f64, StepError> {
        if self.presplit(depth) {
            return self.halves(system, t, x, q, h, depth, None, accept);
        }
        let mut before = std::mem::take(&mut self.before[depth as usize]);
        before.clear();
        before.extend_from_slice(x);
        self.stats.pieces += 1;
        let result = match self.attempt(system, t, x, h, accept) {
            Ok(error)
                if error <= 1.0
                    || depth >= self.error_depth
                    || Descent::of(error, parent).futile_halvings >= FUTILE_HALVINGS =>
            {
                if error > 1.0 && depth < self.error_depth {
                    // Halving stopped helping: the rest of the interval accepts at this level.
                    self.error_depth = depth;
                    let parent = depth.saturating_sub(1);
                    self.futile_at = Some(self.futile_at.map_or(parent, |d| d.min(parent)));
                }
                if error > 1.0 {
                    self.stats.over_tolerance += 1;
                }
                self.stats.deepest = self.stats.deepest.max(depth);
                self.last_piece = (depth, error);
                self.accepted_here = Some((depth, error));
                self.integrate_quadratures(system, t, h, q);
                if let Some(trail) = &mut self.trail {
                    trail.push((t + h, x.iter().chain(q.iter()).copied().collect()));
                }
                Ok(error)
            }
            Err(failure) if depth == MAX_DEPTH => {
                x.copy_from_slice(&before);
                Err(StepError { time: t, reason: format!("{failure} (step {h:e} s, after {depth} halvings)") })
            }
            outcome => {
                self.stats.rejected += 1;
                x.copy_from_slice(&before);
                let descent = outcome.as_ref().ok().map(|&error| Descent::of(error, parent));
                let halves = self.halves(system, t, x, q, h, depth, descent, accept);
                if let (Ok(error), Ok(children)) = (&outcome, &halves)
                    && *children > FUTILE_ABOVE * error
                {
                    self.futile_at = Some(self.futile_at.map_or(depth, |d| d.min(depth)));
                }
                halves
            }
        };
        self.before[depth as usize] = before;
        result
    }

    /// Whether a piece at level `depth` is split without being tried: its error, predicted
    /// from the last piece accepted deeper in the interval, is above [`PRESPLIT_ABOVE`].
    fn presplit(&self, depth: u32) -> bool {
        self.tolerance > 0.0
            && depth < self.error_depth
            && self.accepted_here.is_some_and(|(d, e)| {
                d > depth
                    && e * self.dirk.scheme().error_growth_per_doubling().powi((d - depth) as i32) > PRESPLIT_ABOVE
            })
    }

    /// The piece [t, t + h] at level `depth` as its two halves, one level deeper.
    #[allow(clippy::too_many_arguments)]
    fn halves<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        q: &mut [f64],
        h: f64,
        depth: u32,
        parent: Option<Descent>,
        accept: Accept<'_>,
    ) -> Result<f64, StepError> {
        let half = 0.5 * h;
        let first = self.piece(system, t, x, q, half, depth + 1, parent, accept)?;
        Ok(first.max(self.piece(system, t + half, x, q, half, depth + 1, parent, accept)?))
    }

    /// q += h * sum_i b_i g(t + c_i h, Y_i) over the stages of the step just taken: the
    /// method's own quadrature, of its order.
    fn integrate_quadratures<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, h: f64, q: &mut [f64]) {
        if q.is_empty() {
            return;
        }
        let mut rates = std::mem::take(&mut self.rates);
        let mut add = |c: f64, b: f64, y: &[f64]| {
            system.quadrature_rates(t + c * h, y, &mut rates);
            for (qi, ri) in q.iter_mut().zip(&rates) {
                *qi += h * b * ri;
            }
        };
        match self.method {
            Method::Sdirk2 | Method::Sdirk3 => self.dirk.stages().for_each(|(c, b, y)| add(c, b, y)),
            Method::Rk4 => self.rk4.stages().for_each(|(c, b, y)| add(c, b, y)),
        }
        self.rates = rates;
    }

    /// One try of the method over [t, t + h]: its error estimate (0 without error control),
    /// or why it failed.
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        accept: Accept<'_>,
    ) -> Result<f64, Failure> {
        let error = match self.method {
            Method::Sdirk2 | Method::Sdirk3 => {
                let weights = (self.tolerance > 0.0).then_some(&self.weights[..]);
                self.dirk.step(system, t, x, h, weights).map_err(|_| Failure::Newton)?
            }
            Method::Rk4 => {
                self.rk4.step(system, t, x, h);
                0.0
            }
        };
        accept(x).map_err(Failure::Refused)?;
        Ok(error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl OdeSystem for Decay {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
    }

    #[test]
    fn refused_results_are_retried_in_halves_then_reported() {
        let mut integrator = Integrator::new(Method::Rk4, 0.0);
        let mut x = [1.0];
        // Refuse the first three attempts: the step is taken as 1/8 + 1/8 + 1/4 + 1/2 of h.
        let refusals = std::cell::Cell::new(3);
        let attempts = std::cell::Cell::new(0);
        let ok = integrator.step(&Decay, 0.0, &mut x, &mut [], 0.1, true, &|_: &[f64]| {
            attempts.set(attempts.get() + 1);
            if refusals.get() > 0 {
                refusals.set(refusals.get() - 1);
                Err("refused".into())
            } else {
                Ok(())
            }
        });
        assert!(ok.is_ok());
        assert_eq!(attempts.get(), 3 + 4);
        // RK4 error per piece is about h^5/120 < 3e-9.
        assert!((x[0] - (-0.1f64).exp()).abs() < 1e-8, "{x:?}");

        let mut x = [1.0];
        let err =
            integrator.step(&Decay, 0.0, &mut x, &mut [], 0.1, true, &|_: &[f64]| Err("never".into())).unwrap_err();
        assert!(err.reason.contains("never") && err.reason.contains("halvings"));
        assert_eq!(x, [1.0], "a failed step must leave the state untouched");
    }

    #[test]
    fn the_trail_holds_every_accepted_piece_and_none_of_a_failed_interval() {
        let mut integrator = Integrator::new(Method::Rk4, 0.0);
        integrator.record(true);
        let (mut x, mut q) = ([1.0], [0.0]);
        // Two refusals: the interval is taken as 1/4 + 1/4 + 1/2 of h.
        let refusals = std::cell::Cell::new(2u32);
        let accept = |_: &[f64]| {
            let left = refusals.get();
            refusals.set(left.saturating_sub(1));
            if left > 0 { Err("refused".to_string()) } else { Ok(()) }
        };
        integrator.step(&DecayWithArea, 0.0, &mut x, &mut q, 0.1, true, &accept).unwrap();
        let trail = integrator.take_trail();
        let times: Vec<f64> = trail.iter().map(|(t, _)| *t).collect();
        assert_eq!(times, [0.025, 0.05, 0.1]);
        assert_eq!(trail[2].1, [x[0], q[0]], "the last end is the state, then the quadratures");
        assert!(integrator.take_trail().is_empty(), "taken once");
        // An interval whose first half is accepted and whose second half fails leaves
        // nothing behind, and stopping the recording empties it.
        let attempts = std::cell::Cell::new(0);
        let first_half_only = |_: &[f64]| {
            attempts.set(attempts.get() + 1);
            if attempts.get() == 2 { Ok(()) } else { Err("refused".to_string()) }
        };
        integrator.step(&DecayWithArea, 0.1, &mut x, &mut q, 0.1, true, &first_half_only).unwrap_err();
        assert!(attempts.get() > 2);
        assert!(integrator.take_trail().is_empty());
        integrator.record(false);
        integrator.step(&DecayWithArea, 0.1, &mut x, &mut q, 0.1, true, &|_: &[f64]| Ok(())).unwrap();
        assert_eq!(integrator.trail_len(), 0);
    }

    /// A rate that is never finite: no Newton iteration converges on it.
    struct Undefined;
    impl OdeSystem for Undefined {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, _x: &[f64], dx: &mut [f64]) {
            dx[0] = f64::NAN;
        }
    }

    #[test]
    fn a_newton_failure_at_the_deepest_level_is_reported_with_the_step_and_the_halvings() {
        for method in [Method::Sdirk2, Method::Sdirk3] {
            let mut integrator = Integrator::new(method, 1e-3);
            let mut x = [1.0];
            let err = integrator.step(&Undefined, 0.5, &mut x, &mut [], 1e-3, true, &|_: &[f64]| Ok(())).unwrap_err();
            let h = 1e-3 / (1 << MAX_DEPTH) as f64;
            assert_eq!(err.reason, format!("Newton iterations did not converge (step {h:e} s, after 10 halvings)"));
            assert_eq!(err.time, 0.5);
            assert_eq!(x, [1.0]);
        }
    }

    /// x' = -50*(x - sin(t)): smooth, with a fast initial layer from x(0) = 1.
    struct Layer;
    impl OdeSystem for Layer {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -50.0 * (x[0] - t.sin());
        }
    }

    fn exact_layer(t: f64) -> f64 {
        // x = A e^{-50 t} + (50^2 sin t - 50 cos t)/(50^2 + 1), x(0) = 1.
        let k = 50.0f64;
        let particular = |t: f64| (k * k * t.sin() - k * t.cos()) / (k * k + 1.0);
        (1.0 - particular(0.0)) * (-k * t).exp() + particular(t)
    }

    /// x' = -x with the quadrature q' = x: q(t) = 1 - e^-t exactly.
    struct DecayWithArea;
    impl OdeSystem for DecayWithArea {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
        fn quadratures(&self) -> usize {
            1
        }
        fn quadrature_rates(&self, _t: f64, x: &[f64], dq: &mut [f64]) {
            dq[0] = x[0];
        }
    }

    #[test]
    fn quadratures_follow_with_the_order_of_the_method() {
        for (method, order) in [(Method::Sdirk2, 2.0), (Method::Rk4, 4.0), (Method::Sdirk3, 3.0)] {
            let error = |n: usize| {
                let mut integrator = Integrator::new(method, 0.0);
                let (mut x, mut q) = ([1.0], [0.0]);
                let h = 1.0 / n as f64;
                for k in 0..n {
                    integrator
                        .step(&DecayWithArea, k as f64 * h, &mut x, &mut q, h, true, &|_: &[f64]| Ok(()))
                        .unwrap();
                }
                (q[0] - (1.0 - (-1.0f64).exp())).abs()
            };
            let ratio = error(10) / error(20);
            assert!((ratio.log2() - order).abs() < 0.3, "{method:?}: ratio {ratio}");
        }
    }

    #[test]
    fn error_control_subdivides_the_layer_and_coarsens_after_it() {
        let run = |tolerance: f64| {
            let mut integrator = Integrator::new(Method::Sdirk2, tolerance);
            let mut x = [1.0];
            let h = 0.05;
            let mut worst = 0.0f64;
            for k in 0..40 {
                integrator.step(&Layer, k as f64 * h, &mut x, &mut [], h, true, &|_: &[f64]| Ok(())).unwrap();
                worst = worst.max((x[0] - exact_layer((k + 1) as f64 * h)).abs());
            }
            (worst, integrator.stats())
        };
        let (fixed, fixed_stats) = run(0.0);
        let (controlled, stats) = run(1e-4);
        assert_eq!(fixed_stats.pieces, 40);
        assert!(stats.deepest >= 3, "the initial layer needs small pieces: {stats:?}");
        assert!(controlled < fixed / 10.0, "error {controlled} vs fixed {fixed}");
        // After the layer the pieces grow again: far fewer than the deepest level throughout.
        assert!(stats.pieces < 40 * (1 << stats.deepest) / 4, "coarsens after the layer: {stats:?}");
    }

    /// A lightly damped stiff oscillator (11 kHz, damping ratio 0.008, like the carriage's
    /// oil spring) whose forcing steps at 1 ms: a ringing no piece down to ERROR_DEPTH
    /// resolves within the tolerance.
    struct Ringing;

    impl OdeSystem for Ringing {
        fn dimension(&self) -> usize {
            2
        }
        fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            let (omega, zeta) = (RINGING_OMEGA, 0.008);
            let force = if t > 1e-3 * (1.0 + 1e-9) { 1.0 } else { 0.0 };
            dx[0] = x[1];
            dx[1] = omega * omega * (force - x[0]) - 2.0 * zeta * omega * x[1];
        }
        fn scales(&self, _x: &[f64], scale: &mut [f64]) {
            scale.copy_from_slice(&[1.0, RINGING_OMEGA]);
        }
    }

    const RINGING_OMEGA: f64 = 7e4;

    #[test]
    fn refining_stops_within_the_interval_where_halving_stops_helping() {
        let mut integrator = Integrator::new(Method::Sdirk2, 1e-3);
        let mut x = [0.0, 0.0];
        let mut pieces = Vec::new();
        for k in 0..3 {
            let before = integrator.stats();
            integrator.step(&Ringing, k as f64 * 1e-3, &mut x, &mut [], 1e-3, true, &|_: &[f64]| Ok(())).unwrap();
            let after = integrator.stats();
            pieces.push((after.pieces - before.pieces, after.over_tolerance - before.over_tolerance));
        }
        // The interval of the step: the whole, then its first half, quarter and eighth, each
        // over the tolerance and no better than the piece it halves; the eighth accepted and
        // the rest of the interval in eighths, all over the tolerance (refining to
        // ERROR_DEPTH took 70 pieces, every one of them over it). The next interval starts
        // at the level found futile and accepts there.
        assert_eq!(pieces[0], (1, 0), "{pieces:?}");
        assert_eq!(pieces[1], (11, 8), "{pieces:?}");
        assert_eq!(pieces[2].0, 1, "{pieces:?}");
        assert!((x[0] - 1.0).abs() < 0.1, "settles towards the forcing: {x:?}");
    }
}

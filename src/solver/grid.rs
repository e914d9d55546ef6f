//! The internal time grid of a fixed-step solver.
//!
//! Internal steps end on the grid points t0 + k*h. A communication step [t, t_end] is cut
//! into a partial step up to the next grid point (if t is off the grid), whole steps, and a
//! partial remainder up to t_end, so any communication step size is handled exactly and the
//! grid never drifts. A t_end within a tiny tolerance of a grid point snaps onto it: then
//! masters whose communication points fall on the grid take the very same internal steps
//! whatever their pattern, and the results are bit-identical.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepGrid {
    origin: f64,
    step: f64,
    /// Internal time: a grid point or the end of the last partial step.
    time: f64,
}

impl StepGrid {
    /// Relative size (in steps) below which a remainder counts as rounding noise.
    const SNAP: f64 = 1e-9;

    /// A grid from `origin` with spacing `step`. A step that is not a positive number
    /// (parameters are validated before any stepping) makes each communication step a single
    /// internal step instead of a division by zero.
    pub fn new(origin: f64, step: f64) -> Self {
        let step = if step > 0.0 && step.is_finite() { step } else { f64::INFINITY };
        Self { origin, step, time: origin }
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// False for a grid that `new` cannot make (one decoded from forged bytes).
    pub fn is_valid(&self) -> bool {
        self.origin.is_finite() && self.time.is_finite() && self.step > 0.0
    }

    pub fn step(&self) -> f64 {
        self.step
    }

    /// The grid at `time`, the end of one of its internal steps (a recorded one).
    pub fn at(&self, time: f64) -> Self {
        Self { time, ..self.clone() }
    }

    /// The internal steps (start time, size) that take the grid from its time to `t_end`,
    /// in order; `advance` applies them. Empty if `t_end` is not ahead of the grid time.
    pub fn steps_to(&self, t_end: f64) -> StepIter {
        StepIter { origin: self.origin, step: self.step, time: self.time, end: t_end }
    }

    /// Runs `take_step(t, dt)` for every internal step up to `t_end`, moving the grid time
    /// along after each success; stops at the first error.
    pub fn advance<E>(&mut self, t_end: f64, mut take_step: impl FnMut(f64, f64) -> Result<(), E>) -> Result<(), E> {
        let mut steps = self.steps_to(t_end);
        while let Some((t, dt)) = steps.next() {
            take_step(t, dt)?;
            self.time = steps.time;
        }
        Ok(())
    }
}

/// Iterator over the internal steps of one communication step.
#[derive(Clone, Debug)]
pub struct StepIter {
    origin: f64,
    step: f64,
    time: f64,
    end: f64,
}

impl Iterator for StepIter {
    type Item = (f64, f64);

    fn next(&mut self) -> Option<(f64, f64)> {
        let tol = StepGrid::SNAP * self.step.min(self.end - self.origin).abs();
        if self.end - self.time <= tol {
            return None;
        }
        // Index of the first grid point strictly ahead of the current time.
        let k = ((self.time - self.origin) / self.step + StepGrid::SNAP).floor() + 1.0;
        let mut next_point = self.origin + k * self.step;
        // Far from zero, origin + k*step rounds to the spacing of the time (5e-7 s at 3e9 s),
        // and the time reached can lie a rounding ahead of where k says: that point is then
        // on or behind it, and the next one is taken. The end itself where even that makes
        // no progress (a step below the time's spacing): never a step of length zero.
        if next_point <= self.time {
            next_point = self.origin + (k + 1.0) * self.step;
        }
        let target = if next_point <= self.end + tol && next_point > self.time { next_point } else { self.end };
        let start = self.time;
        self.time = target;
        Some((start, target - start))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collect(grid: &StepGrid, t_end: f64) -> Vec<(f64, f64)> {
        grid.steps_to(t_end).collect()
    }

    #[test]
    fn far_from_zero_every_step_moves_on() {
        // At 3e9 s the time's spacing is 4.8e-7 s; origin + k*step rounds, and a grid that
        // repeated a point it had reached would step by zero forever (fmi2DoStep would hang).
        for origin in [3e9, 1e10, 123_456_789.123] {
            let mut g = StepGrid::new(origin, 1e-3);
            let mut steps = 0;
            g.advance(origin + 0.01, |_, dt| {
                assert!(dt > 0.0, "origin {origin}: a step of {dt}");
                steps += 1;
                Ok::<(), ()>(())
            })
            .unwrap();
            assert!((9..=11).contains(&steps), "origin {origin}: {steps} steps");
            assert_eq!(g.time(), origin + 0.01);
        }
        // A step below the time's spacing (2e-6 s at 1e10 s): the remaining interval at once.
        let steps = collect(&StepGrid::new(1e10, 1e-7), 1e10 + 1e-3);
        assert!(!steps.is_empty() && steps.len() < 20_000 && steps.iter().all(|s| s.1 > 0.0), "{}", steps.len());
    }

    #[test]
    fn whole_steps_then_an_exact_remainder() {
        let g = StepGrid::new(0.0, 0.1);
        let steps = collect(&g, 0.35);
        assert_eq!(steps.len(), 4);
        let total: f64 = steps.iter().map(|s| s.1).sum();
        assert!((total - 0.35).abs() < 1e-15);
        assert!((steps[3].1 - 0.05).abs() < 1e-15);
    }

    #[test]
    fn off_grid_start_first_returns_to_the_grid() {
        let mut g = StepGrid::new(0.0, 0.1);
        g.advance(0.05, |_, _| Ok::<(), ()>(())).unwrap();
        assert_eq!(g.time(), 0.05);
        let steps = collect(&g, 0.3);
        assert_eq!(steps.len(), 3);
        assert!((steps[0].1 - 0.05).abs() < 1e-15);
        assert_eq!(steps[1].0, 0.1);
    }

    #[test]
    fn end_points_within_rounding_of_the_grid_snap_onto_it() {
        let g = StepGrid::new(0.0, 1e-5);
        // 0.001 / 1e-5 is not exactly 100 in binary; the last step must not be a sliver.
        let steps = collect(&g, 0.001);
        assert_eq!(steps.len(), 100);
        assert!(steps.iter().all(|s| (s.1 - 1e-5).abs() < 1e-15));
    }

    #[test]
    fn step_patterns_hitting_grid_points_take_identical_steps() {
        let mut one = StepGrid::new(0.0, 1e-5);
        let mut a = Vec::new();
        one.advance(1e-3, |t, dt| {
            a.push((t, dt));
            Ok::<(), ()>(())
        })
        .unwrap();
        let mut many = StepGrid::new(0.0, 1e-5);
        let mut b = Vec::new();
        let mut t = 0.0;
        for _ in 0..10 {
            t += 1e-4;
            many.advance(t, |t, dt| {
                b.push((t, dt));
                Ok::<(), ()>(())
            })
            .unwrap();
        }
        assert_eq!(a, b);
    }

    #[test]
    fn a_failed_step_leaves_the_time_at_the_last_success() {
        let mut g = StepGrid::new(0.0, 0.1);
        let mut n = 0;
        let r = g.advance(1.0, |_, _| {
            n += 1;
            if n == 4 { Err("boom") } else { Ok(()) }
        });
        assert_eq!(r, Err("boom"));
        assert!((g.time() - 0.3).abs() < 1e-15);
    }
}

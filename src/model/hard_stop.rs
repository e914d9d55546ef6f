//! End stops of a translating body (carriage at +/-Emax, rod at the ends of its stroke,
//! the wall of Fig. 2.22, the distributor's butterfly).
//!
//! Reconstructed: the thesis uses SimHydraulics "Translational Hard Stop" blocks (Fig. 2.10),
//! a penalty spring-damper acting only while the body penetrates the stop. The force never
//! pulls the body back into the stop (no sticking on rebound).
//!
//! With a `smoothing` depth s > 0 the contact builds up over the first s of penetration d:
//! the spring force is k*d^2/(2*s) there and k*(d - s/2) beyond (the same slope k, the
//! value and the slope continuous), and the damper engages smoothly (a smoothstep in d/s,
//! fully from d = s on). The plain law has a kink where contact begins, across which Newton's
//! iterations stall when a stiff stop is hit fast (the distributor's butterfly at the end of
//! its stroke).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HardStop {
    /// Contact stiffness [N/m].
    pub stiffness: f64,
    /// Contact damping [N.s/m].
    pub damping: f64,
    /// Penetration over which the contact builds up [m] (0: at once).
    pub smoothing: f64,
}

impl HardStop {
    /// A stop that acts at once (no smoothing).
    pub const fn new(stiffness: f64, damping: f64) -> Self {
        Self { stiffness, damping, smoothing: 0.0 }
    }

    /// The spring force at penetration `d` >= 0 and its slope, and the damper's engagement
    /// with its slope.
    #[inline]
    fn law(&self, d: f64) -> (f64, f64, f64, f64) {
        let (k, s) = (self.stiffness, self.smoothing);
        if d >= s {
            (k * (d - 0.5 * s), k, 1.0, 0.0)
        } else {
            // The damper engages by a smoothstep 3r^2 - 2r^3 (r = d/s): with a linear ramp
            // the force's slope would jump by c*v/s where contact begins.
            let r = d / s;
            (k * d * d / (2.0 * s), k * r, r * r * (3.0 - 2.0 * r), 6.0 * r * (1.0 - r) / s)
        }
    }

    /// Penetration into the stops (>= 0), the velocity into them and the sign of the force
    /// on the body, or None outside the stops.
    #[inline]
    fn contact(x: f64, v: f64, lower: f64, upper: f64) -> Option<(f64, f64, f64)> {
        if x > upper {
            Some((x - upper, v, -1.0))
        } else if x < lower {
            Some((lower - x, -v, 1.0))
        } else {
            None
        }
    }

    /// Force [N] on a body at `x` moving at `v`, with stops at `lower` and `upper`.
    #[inline]
    pub fn force(&self, x: f64, v: f64, lower: f64, upper: f64) -> f64 {
        self.force_partials(x, v, lower, upper).0
    }

    /// The force with its derivatives with respect to position and velocity.
    #[inline]
    pub fn force_partials(&self, x: f64, v: f64, lower: f64, upper: f64) -> (f64, f64, f64) {
        let Some((d, v_in, sign)) = Self::contact(x, v, lower, upper) else {
            return (0.0, 0.0, 0.0);
        };
        let (spring, spring_slope, w, w_slope) = self.law(d);
        let magnitude = spring + self.damping * w * v_in;
        if magnitude <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        // The penetration and the velocity into the stop grow with -sign*x and -sign*v, so
        // both partials of sign*magnitude carry a minus.
        let dd = spring_slope + self.damping * v_in * w_slope;
        (sign * magnitude, -dd, -self.damping * w)
    }

    /// Energy held by the contact spring [J].
    pub fn stored_energy(&self, x: f64, lower: f64, upper: f64) -> f64 {
        let Some((d, _, _)) = Self::contact(x, 0.0, lower, upper) else {
            return 0.0;
        };
        let (k, s) = (self.stiffness, self.smoothing);
        if d >= s { k * (0.5 * d * d - 0.5 * s * d + s * s / 6.0) } else { k * d * d * d / (6.0 * s) }
    }

    /// Power the contact dissipates [W]: what the body gives it, less the rate of its
    /// spring energy. c*w*v^2 while the damper pushes; while the force is clipped at zero
    /// (a fast rebound) the spring's energy is lost instead of pulling the body back.
    #[inline]
    pub fn dissipated_power(&self, x: f64, v: f64, lower: f64, upper: f64) -> f64 {
        let Some((d, v_in, _)) = Self::contact(x, v, lower, upper) else {
            return 0.0;
        };
        let spring = self.law(d).0;
        (self.force(x, v, lower, upper).abs() - spring) * v_in
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acts_only_inside_the_stops_and_never_pulls() {
        let s = HardStop::new(1e6, 100.0);
        assert_eq!(s.force(0.5, 3.0, -1.0, 1.0), 0.0);
        // 1 mm into the upper stop, at rest: -k*delta.
        assert!((s.force(1.001, 0.0, -1.0, 1.0) + 1e3).abs() < 1e-6);
        // Moving into the stop adds damping; leaving fast never turns it into a pull.
        assert!((s.force(1.001, 1.0, -1.0, 1.0) + 1.1e3).abs() < 1e-6);
        assert_eq!(s.force(1.001, -100.0, -1.0, 1.0), 0.0);
        // Mirror image at the lower stop.
        assert!((s.force(-1.001, -1.0, -1.0, 1.0) - 1.1e3).abs() < 1e-6);
        assert_eq!(s.force(-1.001, 100.0, -1.0, 1.0), 0.0);
    }

    #[test]
    fn contact_energy_is_stored_or_dissipated() {
        let s = HardStop::new(1e6, 100.0);
        // Pushing in at 1 m/s, 1 mm deep: the damper takes c*v^2, the spring k*delta*v.
        let given = -s.force(1.001, 1.0, -1.0, 1.0) * 1.0;
        assert!((s.dissipated_power(1.001, 1.0, -1.0, 1.0) - 100.0).abs() < 1e-9);
        assert!((given - 100.0 - 1e6 * 1e-3).abs() < 1e-6);
        assert!((s.stored_energy(1.001, -1.0, 1.0) - 0.5).abs() < 1e-9);
        assert!((s.stored_energy(-1.002, -1.0, 1.0) - 2.0).abs() < 1e-9);
        // Leaving faster than the spring can push: no force, the spring's power is lost.
        assert!((s.dissipated_power(1.001, -100.0, -1.0, 1.0) - 1e6 * 1e-3 * 100.0).abs() < 1e-6);
        assert!((s.dissipated_power(-1.001, -1.0, -1.0, 1.0) - 100.0).abs() < 1e-9);
        assert_eq!(s.dissipated_power(0.0, 5.0, -1.0, 1.0), 0.0);
    }

    #[test]
    fn a_smoothed_contact_is_continuous_with_its_slope_and_keeps_its_energy_account() {
        let s = HardStop { smoothing: 1e-4, ..HardStop::new(1e6, 100.0) };
        // Beyond the smoothing depth: the plain law shifted by k*s/2.
        assert!((s.force(1.001, 0.0, -1.0, 1.0) + 1e6 * (1e-3 - 0.5e-4)).abs() < 1e-6);
        // Continuous in value and slope across d = s, and zero with a zero slope at d = 0.
        let f = |x: f64| s.force(x, 0.0, -1.0, 1.0);
        let e = 1e-9;
        for d in [1e-4, 5e-5, 1e-5] {
            let (left, right) = (f(1.0 + d - e), f(1.0 + d + e));
            assert!((left - right).abs() < 1e-2 * left.abs().max(1e-6), "d={d}");
            let slope = (right - left) / (2.0 * e);
            let analytic = -s.force_partials(1.0 + d, 0.0, -1.0, 1.0).1;
            assert!((slope + analytic).abs() <= 1e-3 * analytic.abs() + 1.0, "d={d}: {slope} vs {analytic}");
        }
        // The stored energy is the integral of the spring force, and the power balance
        // F*v = dU/dt + dissipation holds, while pushing in and during a clipped rebound.
        let steps = 100_000;
        let dx = 3e-4 / steps as f64;
        let work: f64 = (0..steps).map(|i| -f(1.0 + (i as f64 + 0.5) * dx) * dx).sum();
        assert!((work / s.stored_energy(1.0003, -1.0, 1.0) - 1.0).abs() < 1e-6);
        for (x, v) in [(1.00002, 0.3), (1.0002, 0.3), (1.0002, -100.0), (-1.00005, -0.2)] {
            let given = -s.force(x, v, -1.0, 1.0) * v;
            let h = 1e-9;
            let du = (s.stored_energy(x + v * h, -1.0, 1.0) - s.stored_energy(x - v * h, -1.0, 1.0)) / (2.0 * h);
            let lost = s.dissipated_power(x, v, -1.0, 1.0);
            assert!(lost >= 0.0, "x={x} v={v}");
            assert!((given - du - lost).abs() < 1e-6 * (given.abs() + du.abs() + 1.0), "x={x} v={v}");
        }
    }
}

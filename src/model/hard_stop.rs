//! End stops of a translating body (carriage at +/-Emax, rod at the ends of its stroke).
//!
//! Reconstructed: the thesis uses SimHydraulics "Translational Hard Stop" blocks (Fig. 2.10),
//! a penalty spring-damper acting only while the body penetrates the stop. The force never
//! pulls the body back into the stop (no sticking on rebound).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HardStop {
    /// Contact stiffness [N/m].
    pub stiffness: f64,
    /// Contact damping [N.s/m].
    pub damping: f64,
}

impl HardStop {
    /// Force [N] on a body at `x` moving at `v`, with stops at `lower` and `upper`.
    #[inline]
    pub fn force(&self, x: f64, v: f64, lower: f64, upper: f64) -> f64 {
        if x > upper {
            -(self.stiffness * (x - upper) + self.damping * v).max(0.0)
        } else if x < lower {
            (self.stiffness * (lower - x) - self.damping * v).max(0.0)
        } else {
            0.0
        }
    }

    /// The force with its derivatives with respect to position and velocity.
    #[inline]
    pub fn force_partials(&self, x: f64, v: f64, lower: f64, upper: f64) -> (f64, f64, f64) {
        let f = self.force(x, v, lower, upper);
        if f == 0.0 { (0.0, 0.0, 0.0) } else { (f, -self.stiffness, -self.damping) }
    }
}

impl HardStop {
    /// Penetration into the stops: positive past `upper`, negative past `lower`.
    #[inline]
    fn penetration(x: f64, lower: f64, upper: f64) -> f64 {
        if x > upper {
            x - upper
        } else if x < lower {
            x - lower
        } else {
            0.0
        }
    }

    /// Energy held by the contact spring [J].
    pub fn stored_energy(&self, x: f64, lower: f64, upper: f64) -> f64 {
        0.5 * self.stiffness * Self::penetration(x, lower, upper).powi(2)
    }

    /// Power the contact dissipates [W]: what the body gives it, -F*v, less the rate of its
    /// spring energy. c*v^2 while the damper pushes; while the force is clipped at zero
    /// (a fast rebound) the spring's energy is lost instead of pulling the body back.
    #[inline]
    pub fn dissipated_power(&self, x: f64, v: f64, lower: f64, upper: f64) -> f64 {
        let delta = Self::penetration(x, lower, upper);
        if delta == 0.0 {
            return 0.0;
        }
        -(self.force(x, v, lower, upper) + self.stiffness * delta) * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acts_only_inside_the_stops_and_never_pulls() {
        let s = HardStop { stiffness: 1e6, damping: 100.0 };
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
        let s = HardStop { stiffness: 1e6, damping: 100.0 };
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
}

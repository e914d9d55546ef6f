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
}

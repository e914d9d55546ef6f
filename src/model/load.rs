//! The moving load on the cylinder rod: mass and friction (thesis (2.25)).
//!
//! Ffr in (2.25) gathers "Coulomb and viscous friction" without a law or values; the
//! Coulomb part is reconstructed as Fc*tanh(v/vc), a smooth sign that keeps the equations
//! differentiable (vc is the velocity below which the friction fades out).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Load {
    /// Moving mass m [kg] (Table 2.1: 10 kg).
    pub mass: f64,
    /// Viscous friction coefficient [N.s/m] (not in the thesis; default 0: free load).
    pub viscous_friction: f64,
    /// Coulomb friction force [N] (not in the thesis; default 0: free load).
    pub coulomb_friction: f64,
    /// Velocity scale of the smoothed Coulomb law [m/s].
    pub coulomb_velocity: f64,
}

impl Load {
    pub fn table_2_1() -> Self {
        Self {
            mass: 10.0,
            viscous_friction: 0.0,
            coulomb_friction: 0.0,
            coulomb_velocity: 1e-3,
        }
    }

    /// Friction force Ffr [N] opposing the velocity `v` [m/s].
    #[inline]
    pub fn friction(&self, v: f64) -> f64 {
        self.viscous_friction * v + self.coulomb_friction * (v / self.coulomb_velocity).tanh()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_is_viscous_plus_coulomb() {
        let l = Load {
            mass: 1.0,
            viscous_friction: 20.0,
            coulomb_friction: 5.0,
            coulomb_velocity: 1e-3,
        };
        // Well above vc the Coulomb part is its full value.
        assert!((l.friction(0.1) - (2.0 + 5.0)).abs() < 1e-9);
        assert!((l.friction(-0.1) + 7.0).abs() < 1e-9);
        assert_eq!(l.friction(0.0), 0.0);
    }
}

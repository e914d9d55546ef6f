//! The moving load on the cylinder rod: mass and friction (thesis (2.25)).
//!
//! Ffr in (2.25) gathers "Coulomb and viscous friction" without a law or values; the
//! Coulomb part is reconstructed as Fc*tanh(v/vc), a smooth sign that keeps the equations
//! differentiable (vc is the velocity below which the friction fades out).
//!
//! The load may push against a wall through a spring-damper on its +Y side, the experiment
//! of Fig. 2.22 (1 kg, 5000 N/m, 20 N.s/m); the contact only pushes, never pulls.

use super::hard_stop::HardStop;
use crate::model::coded::coded;
use serde::{Deserialize, Serialize};

/// Who owns the rod's motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LoadMode {
    /// The FMU integrates the load mass (2.25).
    Mass,
    /// A host (a multibody simulator) imposes the rod's position and velocity; the FMU
    /// returns the hydraulic force.
    Kinematic,
}

coded!(LoadMode { 0 => Mass "mass", 1 => Kinematic "kinematic" });

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Load {
    pub mode: LoadMode,
    /// Moving mass m [kg] (Table 2.1: 10 kg).
    pub mass: f64,
    /// Viscous friction coefficient [N.s/m] (not in the thesis; default 0: free load).
    pub viscous_friction: f64,
    /// Coulomb friction force [N] (not in the thesis; default 0: free load).
    pub coulomb_friction: f64,
    /// Velocity scale of the smoothed Coulomb law [m/s].
    pub coulomb_velocity: f64,
    /// Rod position [m] where the load touches the wall (contact for Y above it).
    pub wall_position: f64,
    /// Spring-damper between load and wall (zero stiffness and damping: no wall).
    pub wall: HardStop,
}

impl Load {
    pub fn table_2_1() -> Self {
        Self {
            mode: LoadMode::Mass,
            mass: 10.0,
            viscous_friction: 0.0,
            coulomb_friction: 0.0,
            coulomb_velocity: 1e-3,
            wall_position: 1.0,
            wall: HardStop::new(0.0, 0.0),
        }
    }

    /// Friction force Ffr [N] opposing the velocity `v` [m/s].
    #[inline]
    pub fn friction(&self, v: f64) -> f64 {
        if self.coulomb_friction == 0.0 {
            return self.viscous_friction * v; // tanh is the costliest call of the model
        }
        self.viscous_friction * v + self.coulomb_friction * (v / self.coulomb_velocity).tanh()
    }

    /// dFfr/dv [N.s/m].
    #[inline]
    pub fn friction_slope(&self, v: f64) -> f64 {
        if self.coulomb_friction == 0.0 {
            return self.viscous_friction;
        }
        let t = (v / self.coulomb_velocity).tanh();
        self.viscous_friction + self.coulomb_friction / self.coulomb_velocity * (1.0 - t * t)
    }

    /// The wall force with its derivatives with respect to position and velocity.
    #[inline]
    pub fn wall_force_partials(&self, y: f64, v: f64) -> (f64, f64, f64) {
        self.wall.force_partials(y, v, f64::NEG_INFINITY, self.wall_position)
    }

    /// Force of the wall on the load [N] (towards -Y while in contact).
    #[inline]
    pub fn wall_force(&self, y: f64, v: f64) -> f64 {
        self.wall.force(y, v, f64::NEG_INFINITY, self.wall_position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_is_viscous_plus_coulomb() {
        let l = Load { viscous_friction: 20.0, coulomb_friction: 5.0, ..Load::table_2_1() };
        // Well above vc the Coulomb part is its full value.
        assert!((l.friction(0.1) - (2.0 + 5.0)).abs() < 1e-9);
        assert!((l.friction(-0.1) + 7.0).abs() < 1e-9);
        assert_eq!(l.friction(0.0), 0.0);
    }

    #[test]
    fn the_wall_of_fig_2_22_is_a_spring_damper_that_only_pushes() {
        let l = Load { wall_position: 0.01, wall: HardStop::new(5000.0, 20.0), ..Load::table_2_1() };
        assert_eq!(l.wall_force(0.005, 1.0), 0.0);
        // 2 mm into the wall, moving in at 1 cm/s: -(5000*0.002 + 20*0.01).
        assert!((l.wall_force(0.012, 0.01) + 10.2).abs() < 1e-12);
        assert_eq!(l.wall_force(0.012, -10.0), 0.0);
        assert_eq!(Load::table_2_1().wall_force(0.2, 1.0), 0.0, "no wall by default");
    }
}

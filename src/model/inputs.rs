//! The inputs from the environment, held over a step or ramped from a communication point.

use serde::{Deserialize, Serialize};

/// Inputs from the environment.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Spool position X [m]; the spool's own stops limit it to +/-Emax (2.6.1).
    pub spool_position: f64,
    /// External force Fext on the rod [N], opposing +Y (2.25).
    pub load_force: f64,
    /// The active distributor in the storage position (ST = +1): the cylinder is held and
    /// the pump moves fluid from Ratm into Rp (chapter 4).
    pub storage_active: bool,
    /// Rod position and velocity imposed by a host in kinematic load mode [m, m/s].
    pub load_position: f64,
    pub load_velocity: f64,
    /// Rates [m/s, N/s] at which the spool position and the load force change from
    /// `ramps_from` on (a host's fmi2SetRealInputDerivatives; 0: held): over a step the
    /// model sees X(t) = spool_position + spool_rate*(t - ramps_from), and the same for the
    /// force. A command sampled every millisecond and held makes a step at every sample,
    /// each ringing the carriage's stiff chambers; followed as a ramp it is smooth.
    pub spool_rate: f64,
    pub load_force_rate: f64,
    /// The rate of `load_velocity` [m/s2] in kinematic mode, the same way: the rod then
    /// accelerates over the step instead of jumping to a new velocity at every step, each
    /// jump ringing the cylinder's oil spring.
    pub load_acceleration: f64,
    /// The time [s] at which `spool_position`, `load_force` and `load_velocity` hold.
    pub ramps_from: f64,
}

impl Inputs {
    /// The spool position at `t` (before the spool's stops).
    #[inline]
    pub fn spool_at(&self, t: f64) -> f64 {
        self.spool_position + self.spool_rate * (t - self.ramps_from)
    }

    /// The load force at `t`.
    #[inline]
    pub fn load_force_at(&self, t: f64) -> f64 {
        self.load_force + self.load_force_rate * (t - self.ramps_from)
    }

    /// The velocity a kinematic host imposes at `t`.
    #[inline]
    pub fn load_velocity_at(&self, t: f64) -> f64 {
        self.load_velocity + self.load_acceleration * (t - self.ramps_from)
    }

    /// Moves the ramps' origin to `t`, their values to those at `t`: before a value or a
    /// rate is set at `t`, so that the other inputs' ramps continue unbroken.
    pub fn ramps_at(&mut self, t: f64) {
        if t != self.ramps_from {
            (self.spool_position, self.load_force, self.load_velocity) =
                (self.spool_at(t), self.load_force_at(t), self.load_velocity_at(t));
            self.ramps_from = t;
        }
    }
}

//! Pump carriage: the ring whose offset E from the shaft (the eccentricity) sets the pump
//! stroke, moved by the pressures of its two chambers (thesis 2.2, 2.6.1).
//!
//! Equations (2.13)-(2.14) are lost in the text; reconstructed from (2.30) and (2.32):
//!   m_carr * E'' = Scarr*(pA - pB) + Fp - b*E' + F_stop        (2.13, 2.30)
//!   dpA/dt = beta/VA * (QA - Scarr*E'),  VA = Vdead + Vcarr + Scarr*E   (2.14)
//!   dpB/dt = beta/VB * (QB + Scarr*E'),  VB = Vdead + Vcarr - Scarr*E
//! Vcarr is the chamber volume at E = 0. Table 2.1 gives Vcarr = Scarr*Emax exactly, so a
//! chamber would be empty at the stop: the dead volume Vdead (reconstructed) keeps it finite.
//! Fp, the resultant of the piston pressures on the ring (2.22), averages to zero over a
//! revolution in the averaged pump model (see `pump/averaged.rs`).

use super::fluid::Fluid;
use super::hard_stop::HardStop;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Carriage {
    /// Carriage mass m_carr [kg] (Table 2.1: 0.091 kg).
    pub mass: f64,
    /// Active area of each chamber Scarr [m2] (Table 2.1: 1.644 cm2).
    pub area: f64,
    /// Maximum eccentricity Emax [m] (Table 2.1: 0.05 cm).
    pub e_max: f64,
    /// Chamber volume at E = 0, Vcarr [m3] (Table 2.1: 0.0822 cm3).
    pub volume: f64,
    /// Dead volume added to each chamber [m3] (reconstructed, default 0.01 cm3).
    pub dead_volume: f64,
    /// Viscous damping of the carriage [N.s/m] (reconstructed, default 0).
    pub damping: f64,
    /// Stops at +/-Emax.
    pub stop: HardStop,
}

/// Carriage state derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarriageRates {
    pub acceleration: f64,
    pub p_a_rate: f64,
    pub p_b_rate: f64,
}

impl Carriage {
    pub fn table_2_1() -> Self {
        Self {
            mass: 0.091,
            area: 1.644e-4,
            e_max: 0.05e-2,
            volume: 0.0822e-6,
            dead_volume: 0.01e-6,
            damping: 0.0,
            stop: HardStop { smoothing: 1e-8, ..HardStop::new(1e8, 2e3) },
        }
    }

    /// Volumes [m3] of chambers A and B at eccentricity `e`.
    #[inline]
    pub fn chamber_volumes(&self, e: f64) -> (f64, f64) {
        let v0 = self.dead_volume + self.volume;
        (v0 + self.area * e, v0 - self.area * e)
    }

    /// Smallest physically possible chamber volume, reached beyond the stops only by
    /// penetration; used to reject states that have left the model's range.
    pub fn min_chamber_volume(&self) -> f64 {
        self.dead_volume + self.volume - self.area * self.e_max
    }

    /// Derivatives for eccentricity `e`, its rate `e_dot`, chamber pressures, the valve flows
    /// into the chambers and the pump force `fp` on the ring.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn rates(
        &self,
        fluid: &Fluid,
        e: f64,
        e_dot: f64,
        p_a: f64,
        p_b: f64,
        q_a: f64,
        q_b: f64,
        fp: f64,
    ) -> CarriageRates {
        let (v_a, v_b) = self.chamber_volumes(e);
        let f_stop = self.stop.force(e, e_dot, -self.e_max, self.e_max);
        let force = self.area * (p_a - p_b) + fp - self.damping * e_dot + f_stop;
        CarriageRates {
            acceleration: force / self.mass,
            p_a_rate: fluid.pressure_rate(v_a, q_a, self.area * e_dot),
            p_b_rate: fluid.pressure_rate(v_b, q_b, -self.area * e_dot),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_balance_and_volumes() {
        let (f, c) = (Fluid::table_2_1(), Carriage::table_2_1());
        let r = c.rates(&f, 1e-4, 0.0, 6e5, 4e5, 0.0, 0.0, 0.5);
        // m*E'' = Scarr*(pA - pB) + Fp  (2.13)
        let expected = (1.644e-4 * 2e5 + 0.5) / 0.091;
        assert!((r.acceleration - expected).abs() < 1e-9 * expected.abs());
        let (va, vb) = c.chamber_volumes(1e-4);
        assert!((va + vb - 2.0 * (0.0822e-6 + 0.01e-6)).abs() < 1e-20);
        assert!((va - vb - 2.0 * 1.644e-4 * 1e-4).abs() < 1e-20);
        assert!(c.min_chamber_volume() > 0.0);
    }

    #[test]
    fn moving_carriage_compresses_the_shrinking_chamber() {
        let (f, c) = (Fluid::table_2_1(), Carriage::table_2_1());
        let e_dot = 0.01;
        let r = c.rates(&f, 0.0, e_dot, 5e5, 5e5, 0.0, 0.0, 0.0);
        let v0 = c.volume + c.dead_volume;
        let expected = 800e6 / v0 * 1.644e-4 * e_dot;
        assert!((r.p_a_rate + expected).abs() < 1e-6 * expected);
        assert!((r.p_b_rate - expected).abs() < 1e-6 * expected);
    }

    #[test]
    fn stops_push_back_beyond_emax() {
        let (f, c) = (Fluid::table_2_1(), Carriage::table_2_1());
        let r = c.rates(&f, c.e_max + 1e-6, 0.0, 5e5, 5e5, 0.0, 0.0, 0.0);
        // k*(d - s/2): the contact builds up over its first 10 nm (`hard_stop.rs`).
        let s = c.stop.smoothing;
        assert!((r.acceleration + 1e8 * (1e-6 - 0.5 * s) / 0.091).abs() < 1e-6);
    }
}

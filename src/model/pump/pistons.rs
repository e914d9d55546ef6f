//! The micro-pump piston by piston (the thesis' SimHydraulics model, 2.3.1.1 and 2.6.2;
//! (2.42)-(2.49)): what the averaged pump of `averaged.rs` leaves out, the flow and pressure
//! ripple, the piston chambers' compressibility, and the piston force on the carriage.
//!
//! # Kinematics (2.47)
//! Piston i sits at the shaft angle theta_i = omega*t + 2*pi*i/N and strokes
//! x_i = -E*cos(theta_i) on the eccentric carriage ring. Its chamber holds
//! V_i = V_dead + Sp*(x_i + Emax): empty but for the dead volume at x_i = -Emax, full at +Emax
//! (Fig. 2.21's reference). dV_i/dt = Sp*(-E'*cos(theta_i) + E*omega*sin(theta_i)).
//!
//! # Ports (2.42)-(2.46)
//! The piston's orifice (angle theta_pO on the pintle) passes the inter-channel gaps
//! (angle theta_g) at theta = 0 and pi. With theta_k = (theta_g - theta_pO)/2 and
//! theta_f = (theta_g + theta_pO)/2 (2.43)-(2.44), the thesis writes the openings in sin(theta),
//! (2.45)-(2.46):
//!   opening_A = 1 for sin(theta) > theta_f, linear in between, 0 below theta_k
//!   opening_B = the same for -sin(theta)
//! so the port opens to side A on (0, pi) and to side B on (pi, 2*pi). For E > 0 a piston
//! moves out on (0, pi) and takes in from side A, then delivers into side B; for E < 0 the
//! reverse, as the passive distributor expects (2.3.3.3). The thesis sets theta_g =
//! theta_pO (Fig. 2.21: the piston leaves one channel as it reaches the other), theta_k = 0.
//! Each open port is an orifice (2.10) of area A_pO*opening.
//!
//! # Force on the carriage (2.22), (2.48)-(2.49)
//! The ring pushes each piston in with N_i = p_i*Sp + m_p*omega^2*r_i - m_p*x_i'' (the radial
//! balance in the rotor: pressure, centrifugal force, inertia), and takes N_i back along the
//! piston's axis. By virtual work along E (dx_i/dE = -cos(theta_i)):
//!   F_E = -sum_i N_i*cos(theta_i),   x_i'' = -E''*cos + 2*E'*omega*sin + E*omega^2*cos  (2.49)
//! With N >= 3 pistons evenly spaced, sum cos = sum sin*cos = 0 and sum cos^2 = N/2, which
//! leaves F_E = -Sp*sum_i p_i*cos(theta_i) + N*m_p*omega^2*E - (N/2)*m_p*E'': the pressure
//! ripple, a weak negative spring, and an added mass the carriage carries (5 % of its own
//! with Table 2.1). The contact is taken as never lost (reconstructed: the thesis writes
//! the balance, not a lift-off).
//!
//! # Chamber fluid law
//! The chambers use [`Fluid::chamber_pressure_rate`]: mass-conserving, with the cavitation
//! law that keeps a trapped piston above vacuum.

use crate::model::fluid::Fluid;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PistonPump {
    /// Angle theta_pO of the piston orifice on the pintle [rad] (reconstructed: 0.2 rad).
    pub port_angle: f64,
    /// Angle theta_g of the inter-channel gap [rad] (the thesis: equal to theta_pO).
    pub gap_angle: f64,
    /// Area of a fully open piston orifice [m2] (reconstructed: 1 mm diameter).
    pub port_area: f64,
    /// Discharge coefficient of the piston orifices (Table 2.1's C = 0.62).
    pub discharge_coefficient: f64,
    /// Dead volume of a piston chamber [m3] (reconstructed: Sp times the 0.8 mm of dead
    /// length that chapter 3's carriage radius of 7.5 mm leaves).
    pub dead_volume: f64,
    /// Piston mass m_p [kg] (Table 2.1: 0.45 g).
    pub piston_mass: f64,
    /// Volume of each pump line muPA, muPB between the pump and the dynamic distributor
    /// [m3] (reconstructed: 0.5 cm3). With the ideal distributor the lines are part of the
    /// chambers they connect to.
    pub line_volume: f64,
}

impl PistonPump {
    pub fn table_2_1() -> Self {
        Self {
            port_angle: 0.2,
            gap_angle: 0.2,
            port_area: std::f64::consts::PI * 0.25e-6,
            discharge_coefficient: 0.62,
            dead_volume: 0.197e-4 * 0.8e-3,
            piston_mass: 0.45e-3,
            line_volume: 0.5e-6,
        }
    }

    /// Port openings (side A, side B) in 0..1 for a piston with sin(theta) = `s` (2.45)-(2.46).
    #[inline]
    pub fn openings(&self, s: f64) -> (f64, f64) {
        let k = 0.5 * (self.gap_angle - self.port_angle);
        let f = 0.5 * (self.gap_angle + self.port_angle);
        let ramp = |v: f64| {
            if v <= k {
                0.0
            } else if v >= f {
                1.0
            } else {
                (v - k) / (f - k)
            }
        };
        (ramp(s), ramp(-s))
    }

    /// The angles theta in [0, 2 pi) where a port's opening ramp (2.45)-(2.46) starts or ends,
    /// sorted: where sin(theta) is one of the ramps' ends +-k, +-f.
    pub fn ramp_edges(&self) -> Vec<f64> {
        use std::f64::consts::{PI, TAU};
        let k = 0.5 * (self.gap_angle - self.port_angle);
        let f = 0.5 * (self.gap_angle + self.port_angle);
        let mut edges = Vec::new();
        for s in [k, f, -k, -f].into_iter().filter(|s| s.abs() <= 1.0) {
            for theta in [s.asin(), PI - s.asin()] {
                edges.push(theta.rem_euclid(TAU));
            }
        }
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        edges
    }

    /// Chamber volume [m3] and its rate [m3/s] of a piston at (cos, sin) of its angle.
    #[inline]
    pub fn chamber(
        &self,
        piston_area: f64,
        e_max: f64,
        e: f64,
        e_dot: f64,
        omega: f64,
        (c, s): (f64, f64),
    ) -> (f64, f64) {
        let stroke = -e * c;
        (self.dead_volume + piston_area * (stroke + e_max), piston_area * (-e_dot * c + e * omega * s))
    }

    /// What its parameters' rows cannot check alone (the rows of `params.rs` check each value).
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.gap_angle >= self.port_angle && self.gap_angle < 1.0) {
            out.push(format!(
                "pump.gap_angle ({}) must lie between pump.port_angle ({}) and 1 rad: a gap narrower than the orifice would open both channels at once",
                self.gap_angle, self.port_angle
            ));
        }
        out
    }
}

/// Flow [m3/s] through one piston port from a side at `p_side` into the chamber at `p`,
/// with `gain` the ports' [`Fluid::orifice_gain`] (the same for every piston: computed once).
#[inline]
pub fn port_flow(fluid: &Fluid, pump: &PistonPump, gain: f64, opening: f64, p_side: f64, p: f64) -> f64 {
    if opening == 0.0 { 0.0 } else { fluid.orifice_flow_of_gain(gain, pump.port_area * opening, p_side - p) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The openings bend (their slope in theta jumps) at every ramp edge and nowhere between,
    /// with a dead zone (gap wider than the port) and with an overlap (narrower).
    #[test]
    fn the_ramp_edges_are_where_the_openings_bend() {
        for (port, gap) in [(0.2, 0.2), (0.2, 0.3), (0.3, 0.2)] {
            let p = PistonPump { port_angle: port, gap_angle: gap, ..PistonPump::table_2_1() };
            let slope = |theta: f64, side: f64| {
                let h = 1e-7;
                let (a0, b0) = p.openings((theta + side * h).sin());
                let (a1, b1) = p.openings((theta + side * 2.0 * h).sin());
                (side * (a1 - a0) / h, side * (b1 - b0) / h)
            };
            let bends = |theta: f64| {
                let (before, after) = (slope(theta, -1.0), slope(theta, 1.0));
                (before.0 - after.0).abs() > 1e-3 || (before.1 - after.1).abs() > 1e-3
            };
            let edges = p.ramp_edges();
            assert_eq!(edges.len(), if port == gap { 6 } else { 8 }, "{port} {gap}: {edges:?}");
            assert!(edges.iter().all(|&e| bends(e)), "{port} {gap}: {edges:?}");
            let mut ends = edges.clone();
            ends.push(edges[0] + std::f64::consts::TAU);
            for w in ends.windows(2) {
                assert!(!bends(0.5 * (w[0] + w[1])), "{port} {gap}: bends between {} and {}", w[0], w[1]);
            }
        }
    }

    #[test]
    fn the_port_opens_to_a_on_the_first_half_and_to_b_on_the_second() {
        let p = PistonPump::table_2_1();
        // theta_g = theta_pO: no dead zone, the ramp is the orifice crossing the gap.
        assert_eq!(p.openings(0.0), (0.0, 0.0));
        assert_eq!(p.openings(0.5), (1.0, 0.0));
        assert_eq!(p.openings(-0.5), (0.0, 1.0));
        assert!((p.openings(0.1).0 - 0.5).abs() < 1e-12);
        // A wider gap closes both ports around the dead centres.
        let wide = PistonPump { gap_angle: 0.3, ..p };
        assert_eq!(wide.openings(0.04), (0.0, 0.0));
        assert!((wide.openings(0.15).0 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_chamber_sweeps_two_e_per_revolution() {
        let p = PistonPump::table_2_1();
        let (sp, e_max, e, omega) = (0.197e-4, 5e-4, 3e-4, 314.0);
        let volume = |theta: f64| p.chamber(sp, e_max, e, 0.0, omega, (theta.cos(), theta.sin())).0;
        assert!((volume(std::f64::consts::PI) - volume(0.0) - 2.0 * sp * e).abs() < 1e-18);
        assert!((volume(0.0) - p.dead_volume - sp * (e_max - e)).abs() < 1e-18);
        // The rate is the derivative of the volume along theta (at fixed E).
        let (theta, h) = (0.7f64, 1e-6);
        let rate = p.chamber(sp, e_max, e, 0.0, omega, (theta.cos(), theta.sin())).1;
        let numeric = (volume(theta + h) - volume(theta - h)) / (2.0 * h) * omega;
        assert!((rate / numeric - 1.0).abs() < 1e-8);
    }
}

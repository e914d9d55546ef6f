//! Radial piston micro-pump, averaged over a revolution (the thesis' Simulink model).
//!
//! N pistons at phases phi_i = 2*pi*i/N ride on the carriage ring; piston i strokes
//! x_i = -E*cos(theta_i) (2.47), so each sweeps 2*E per revolution (2.1)-(2.3) and the mean
//! delivered flow is (2.9), implied by (2.27):
//!   Q = 2*N*Sp*E*f,  f = omega/(2*pi)  [rev/s]
//! (with omega in rad/s in (2.27) the flow would be 2*pi too high; the thesis' numbers need
//! rev/s). The pump is a flow source: the averaged model has no leakage.
//!
//! The resultant force of the piston pressures on the ring along E, Fp = sum_i
//! (p_i - p_case)*Sp*cos(theta_i) (2.22, 2.28), averages to zero: the ports split the
//! revolution at theta = 0 and pi, and cos(theta) sums to zero over each half. The averaged
//! model therefore puts no piston force on the carriage (Fp = 0, reconstructed); the ripple
//! it drops belongs to the per-piston model.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pump {
    /// Shaft speed omega [rad/s] (Table 2.1: 3000 rpm).
    pub speed: f64,
    /// Number of pistons N (Table 2.1: 20).
    pub pistons: u32,
    /// Piston area Sp [m2] (Table 2.1: 0.197 cm2, Dp = 5 mm).
    pub piston_area: f64,
}

impl Pump {
    pub fn table_2_1() -> Self {
        Self { speed: 3000.0 * 2.0 * std::f64::consts::PI / 60.0, pistons: 20, piston_area: 0.197e-4 }
    }

    /// Shaft frequency f [rev/s].
    #[inline]
    pub fn frequency(&self) -> f64 {
        self.speed / (2.0 * std::f64::consts::PI)
    }

    /// Signed displacement flow Q = 2*N*Sp*E*f [m3/s] (2.9): positive for E > 0, when the
    /// pump takes in on side A and delivers on side B.
    #[inline]
    pub fn flow(&self, eccentricity: f64) -> f64 {
        2.0 * self.pistons as f64 * self.piston_area * eccentricity * self.frequency()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_is_two_n_sp_e_f() {
        let p = Pump::table_2_1();
        let e = -0.95 * 0.05e-2;
        let f = 3000.0 / 60.0;
        let expected = 2.0 * 20.0 * 0.197e-4 * e * f;
        assert!((p.flow(e) - expected).abs() < 1e-15);
        // Table 2.1 at 0.95*Emax: about 18.7 cm3/s = 1.12 l/min.
        assert!((p.flow(-e) * 60e3 - 1.123).abs() < 0.005);
    }

    #[test]
    fn mean_piston_force_vanishes_over_each_port_half() {
        // The averaged model's Fp = 0 rests on sum cos(theta) = 0 over a half revolution:
        // check it by quadrature rather than trusting the argument.
        let n = 100_000;
        let half: f64 =
            (0..n).map(|i| ((i as f64 + 0.5) * std::f64::consts::PI / n as f64).cos()).sum::<f64>() / n as f64;
        assert!(half.abs() < 1e-9);
    }
}

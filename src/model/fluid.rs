//! Hydraulic fluid: compressibility and the orifice law shared by every restriction.
//!
//! All pressures in the model are gauge pressures in Pa, relative to the atmospheric
//! reservoir Ratm (the thesis writes rod force as `Pcyl*Scyl`, which only holds for gauge
//! pressures with an asymmetric rod).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fluid {
    /// Bulk modulus beta [Pa] (Table 2.1: 800 MPa).
    pub bulk_modulus: f64,
    /// Density rho [kg/m3] (Table 2.1: 850 kg/m3).
    pub density: f64,
    /// Pressure drop [Pa] below which an orifice turns laminar (reconstructed, see
    /// [`Fluid::orifice_flow`]). Not in the thesis; 1e3 Pa changes the flow by less than
    /// 0.02 % above 0.1 bar and keeps the conductance finite at zero drop.
    pub transition_pressure: f64,
    /// Absolute pressure of the atmosphere [Pa], for the gas law of the accumulator.
    pub atmospheric_pressure: f64,
}

impl Fluid {
    /// Table 2.1 values; the transition pressure is ours.
    pub fn table_2_1() -> Self {
        Self { bulk_modulus: 800e6, density: 850.0, transition_pressure: 1e3, atmospheric_pressure: 101_325.0 }
    }

    /// Flow [m3/s] through a sharp-edged orifice of area `area` [m2] and discharge
    /// coefficient `cd` under the pressure drop `dp` [Pa] (positive dp, positive flow).
    ///
    /// Turbulent form: Q = Cd*A*sqrt(2*|dp|/rho)*sign(dp), thesis (2.10) and (2.41).
    /// Reconstructed laminar transition: Q = Cd*A*sqrt(2/rho)*dp/(dp^2 + pt^2)^(1/4), which is
    /// the turbulent law for |dp| >> pt and linear with a finite conductance near dp = 0,
    /// where the square root would give an infinite one (a singular Jacobian, an unstable
    /// explicit step).
    #[inline]
    pub fn orifice_flow(&self, cd: f64, area: f64, dp: f64) -> f64 {
        let pt = self.transition_pressure;
        // Same operation order as `orifice_flow_partials`, so both give the same bits.
        cd * (2.0 / self.density).sqrt() * dp / (dp * dp + pt * pt).sqrt().sqrt() * area
    }

    /// The same for a chamber whose fluid volume must be conserved exactly (the power
    /// circuit, where volumes are checked against each other): the chamber holds
    /// V*(1 + p/beta) of fluid at atmospheric density, whose rate is the net inflow, so
    /// dp/dt = beta/V * (Q - (1 + p/beta)*dV/dt). It differs from (2.26) by p/beta, under
    /// 0.2 % at 10 bar (reconstructed).
    #[inline]
    pub fn pressure_rate_conserving(&self, volume: f64, net_inflow: f64, volume_rate: f64, p: f64) -> f64 {
        self.bulk_modulus / volume * (net_inflow - (1.0 + p / self.bulk_modulus) * volume_rate)
    }

    /// The orifice flow with its partial derivatives (for the analytic Jacobian):
    /// dq/d(dp) = Cd*A*sqrt(2/rho)*(dp^2/2 + pt^2)/(dp^2 + pt^2)^(5/4), dq/dA = q/A.
    #[inline]
    pub fn orifice_flow_partials(&self, cd: f64, area: f64, dp: f64) -> OrificeFlow {
        let pt = self.transition_pressure;
        let r = dp * dp + pt * pt;
        let quarter = r.sqrt().sqrt(); // r^(1/4)
        let k = cd * (2.0 / self.density).sqrt();
        let per_area = k * dp / quarter;
        OrificeFlow {
            flow: per_area * area,
            d_dp: k * area * (0.5 * dp * dp + pt * pt) / (r * quarter),
            d_area: per_area,
        }
    }

    /// Pressure rate [Pa/s] of a chamber of volume `volume` [m3] receiving the net flow
    /// `net_inflow` [m3/s] while its volume grows at `volume_rate` [m3/s]:
    /// dp/dt = beta/V * (Q - dV/dt), thesis (2.26) (and (2.14) for the carriage, reconstructed).
    #[inline]
    pub fn pressure_rate(&self, volume: f64, net_inflow: f64, volume_rate: f64) -> f64 {
        self.bulk_modulus / volume * (net_inflow - volume_rate)
    }
}

/// An orifice flow [m3/s] and its derivatives with respect to the pressure drop [m3/(s.Pa)]
/// and to the area [m/s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrificeFlow {
    pub flow: f64,
    pub d_dp: f64,
    pub d_area: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turbulent(f: &Fluid, cd: f64, a: f64, dp: f64) -> f64 {
        cd * a * (2.0 * dp.abs() / f.density).sqrt() * dp.signum()
    }

    #[test]
    fn orifice_is_turbulent_far_from_zero_and_odd() {
        let f = Fluid::table_2_1();
        let (cd, a) = (0.62, 3.0e-6);
        for dp in [1e5, 4.5e4, 1e6, 1e7] {
            let q = f.orifice_flow(cd, a, dp);
            // Relative deviation from (2.41) is (1 + (pt/dp)^2)^(-1/4) - 1 ~ -(pt/dp)^2/4.
            let expected_dev = (1.0 + (f.transition_pressure / dp).powi(2)).powf(-0.25) - 1.0;
            let rel = q / turbulent(&f, cd, a, dp) - 1.0;
            assert!((rel - expected_dev).abs() < 1e-12, "dp={dp}: {rel} vs {expected_dev}");
            assert!(rel.abs() < 2.5e-4);
            assert_eq!(f.orifice_flow(cd, a, -dp), -q);
        }
    }

    #[test]
    fn orifice_conductance_at_zero_is_finite_and_as_derived() {
        let f = Fluid::table_2_1();
        let (cd, a) = (0.62, 3.0e-6);
        let eps = 1e-3;
        let g = (f.orifice_flow(cd, a, eps) - f.orifice_flow(cd, a, -eps)) / (2.0 * eps);
        let g_expected = cd * a * (2.0 / f.density).sqrt() / f.transition_pressure.sqrt();
        assert!((g / g_expected - 1.0).abs() < 1e-9);
        assert_eq!(f.orifice_flow(cd, a, 0.0), 0.0);
    }

    #[test]
    fn orifice_partials_match_the_law_and_its_differences() {
        let f = Fluid::table_2_1();
        let (cd, a) = (0.62, 3.0e-6);
        for dp in [-2e5, -800.0, -1.0, 0.0, 3.0, 950.0, 4.5e4, 1e7] {
            let o = f.orifice_flow_partials(cd, a, dp);
            assert_eq!(o.flow, f.orifice_flow(cd, a, dp));
            let h = 1e-6 * dp.abs().max(f.transition_pressure);
            let fd = (f.orifice_flow(cd, a, dp + h) - f.orifice_flow(cd, a, dp - h)) / (2.0 * h);
            assert!((o.d_dp - fd).abs() <= 1e-7 * fd.abs(), "dp={dp}: {} vs {fd}", o.d_dp);
            let fa = (f.orifice_flow(cd, a * (1.0 + 1e-6), dp) - f.orifice_flow(cd, a * (1.0 - 1e-6), dp)) / (2e-6 * a);
            assert!((o.d_area - fa).abs() <= 1e-7 * fa.abs().max(1e-30));
        }
    }

    #[test]
    fn pressure_rate_is_bulk_modulus_over_volume_times_net_flow() {
        let f = Fluid::table_2_1();
        // 1 cm3 chamber, 1 cm3/s in, volume growing at 0.25 cm3/s: 0.75 cm3/s compresses oil.
        let r = f.pressure_rate(1e-6, 1e-6, 0.25e-6);
        assert!((r - 800e6 * 0.75).abs() < 1e-3);
    }
}

//! Servo micro-valve: 4-way, 3-position spool valve that feeds the two carriage chambers
//! (thesis 2.2, 2.6.1; equation (2.10), lost in the text, reconstructed from (2.32)).
//!
//! The valve body rides on the carriage, so the opening is u = X - E (mechanical feedback:
//! the valve closes when the eccentricity E has reached the spool position X).
//! For u > 0 the paths P->A and B->T open, chamber A fills and E grows (2.6.1).
//! Port width w = 2*pi*r_tig (annular port), orifice flow by [`Fluid::orifice_flow`].
//!
//! Reconstructed: an underlap u0 opens all four edges by u0 at null. An ideal zero-lap,
//! zero-leak spool has no flow-pressure coefficient at null and the carriage loop is then
//! unstable (its oil-spring mode has no damping); about 1 um of underlap is enough.

use super::fluid::Fluid;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ServoValve {
    /// Supply pressure Ps [Pa] (Table 2.1: 10 bar).
    pub supply_pressure: f64,
    /// Valve radius r_tig [m] (Table 2.1: 0.25 cm); port width 2*pi*r_tig.
    pub radius: f64,
    /// Discharge (vena contracta) coefficient C (Table 2.1: 0.62).
    pub discharge_coefficient: f64,
    /// Underlap u0 [m] of each control edge (reconstructed, default 1 um).
    pub underlap: f64,
}

/// Net flows [m3/s] into the two carriage chambers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveFlows {
    pub into_a: f64,
    pub into_b: f64,
}

impl ServoValve {
    pub fn table_2_1() -> Self {
        Self { supply_pressure: 10e5, radius: 0.25e-2, discharge_coefficient: 0.62, underlap: 1e-6 }
    }

    /// Port width w = 2*pi*r_tig [m].
    #[inline]
    pub fn port_width(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.radius
    }

    /// Flows into carriage chambers A and B for the opening `u` = X - E [m] and the chamber
    /// pressures `p_a`, `p_b` [Pa]; the return T is the atmospheric reservoir (0 Pa gauge).
    #[inline]
    pub fn flows(&self, fluid: &Fluid, u: f64, p_a: f64, p_b: f64) -> ValveFlows {
        let w = self.port_width();
        let cd = self.discharge_coefficient;
        let ps = self.supply_pressure;
        let positive_edges = w * (self.underlap + u).max(0.0); // P->A and B->T
        let negative_edges = w * (self.underlap - u).max(0.0); // P->B and A->T
        let q_pa = fluid.orifice_flow(cd, positive_edges, ps - p_a);
        let q_at = fluid.orifice_flow(cd, negative_edges, p_a);
        let q_pb = fluid.orifice_flow(cd, negative_edges, ps - p_b);
        let q_bt = fluid.orifice_flow(cd, positive_edges, p_b);
        ValveFlows { into_a: q_pa - q_at, into_b: q_pb - q_bt }
    }
}

impl ServoValve {
    /// The net flow into carriage chamber A at pressure `p_a` (P->A less A->T, as in
    /// [`ServoValve::flows`]) and its derivative with respect to `p_a`, for the chamber's
    /// own stage equation.
    #[inline]
    pub fn into_a_partials(&self, fluid: &Fluid, u: f64, p_a: f64) -> (f64, f64) {
        let (w, cd) = (self.port_width(), self.discharge_coefficient);
        let pa = fluid.orifice_flow_partials(cd, w * (self.underlap + u).max(0.0), self.supply_pressure - p_a);
        let at = fluid.orifice_flow_partials(cd, w * (self.underlap - u).max(0.0), p_a);
        (pa.flow - at.flow, -pa.d_dp - at.d_dp)
    }

    /// The same for chamber B (P->B less B->T).
    #[inline]
    pub fn into_b_partials(&self, fluid: &Fluid, u: f64, p_b: f64) -> (f64, f64) {
        let (w, cd) = (self.port_width(), self.discharge_coefficient);
        let pb = fluid.orifice_flow_partials(cd, w * (self.underlap - u).max(0.0), self.supply_pressure - p_b);
        let bt = fluid.orifice_flow_partials(cd, w * (self.underlap + u).max(0.0), p_b);
        (pb.flow - bt.flow, -pb.d_dp - bt.d_dp)
    }
}

/// Derivatives of the valve flows with respect to the opening u and the chamber pressures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValvePartials {
    pub a_du: f64,
    pub a_dpa: f64,
    pub b_du: f64,
    pub b_dpb: f64,
}

impl ServoValve {
    /// The flows of [`ServoValve::flows`] with their partial derivatives.
    #[inline]
    pub fn flows_partials(&self, fluid: &Fluid, u: f64, p_a: f64, p_b: f64) -> (ValveFlows, ValvePartials) {
        let w = self.port_width();
        let cd = self.discharge_coefficient;
        let ps = self.supply_pressure;
        let (positive, negative) = (self.underlap + u, self.underlap - u);
        let area_pos = w * positive.max(0.0);
        let area_neg = w * negative.max(0.0);
        // d(area)/du: +w on the P->A, B->T edges while open, -w on the others.
        let da_pos = if positive > 0.0 { w } else { 0.0 };
        let da_neg = if negative > 0.0 { -w } else { 0.0 };
        let pa = fluid.orifice_flow_partials(cd, area_pos, ps - p_a);
        let at = fluid.orifice_flow_partials(cd, area_neg, p_a);
        let pb = fluid.orifice_flow_partials(cd, area_neg, ps - p_b);
        let bt = fluid.orifice_flow_partials(cd, area_pos, p_b);
        let flows = ValveFlows { into_a: pa.flow - at.flow, into_b: pb.flow - bt.flow };
        let partials = ValvePartials {
            a_du: pa.d_area * da_pos - at.d_area * da_neg,
            a_dpa: -pa.d_dp - at.d_dp,
            b_du: pb.d_area * da_neg - bt.d_area * da_pos,
            b_dpb: -pb.d_dp - bt.d_dp,
        };
        (flows, partials)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_position_with_equal_pressures_passes_no_net_flow() {
        let (f, v) = (Fluid::table_2_1(), ServoValve::table_2_1());
        let q = v.flows(&f, 0.0, v.supply_pressure / 2.0, v.supply_pressure / 2.0);
        assert!(q.into_a.abs() < 1e-18 && q.into_b.abs() < 1e-18);
    }

    #[test]
    fn positive_opening_fills_a_and_drains_b_by_the_orifice_law() {
        let (f, v) = (Fluid::table_2_1(), ServoValve::table_2_1());
        let (u, pa, pb) = (1e-4, 4e5, 6e5);
        let q = v.flows(&f, u, pa, pb);
        let w = 2.0 * std::f64::consts::PI * 0.25e-2;
        let a = w * (u + v.underlap);
        // Far from the laminar region: (2.10) Q = C*w*u*sqrt(2*dp/rho).
        let q_pa = 0.62 * a * (2.0 * (10e5 - pa) / 850.0).sqrt();
        let q_bt = 0.62 * a * (2.0 * pb / 850.0).sqrt();
        assert!((q.into_a / q_pa - 1.0).abs() < 1e-5, "{} vs {}", q.into_a, q_pa);
        assert!((q.into_b / -q_bt - 1.0).abs() < 1e-5);
    }

    #[test]
    fn opening_is_antisymmetric() {
        let (f, v) = (Fluid::table_2_1(), ServoValve::table_2_1());
        let q1 = v.flows(&f, 2e-5, 3e5, 7e5);
        let q2 = v.flows(&f, -2e-5, 7e5, 3e5);
        assert!((q1.into_a - q2.into_b).abs() < 1e-15);
        assert!((q1.into_b - q2.into_a).abs() < 1e-15);
    }
}

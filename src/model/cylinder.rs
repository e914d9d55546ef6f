//! Asymmetric output cylinder (thesis 2.3.3.4, 2.4; equations (2.25), (2.26), (2.41)).
//!
//! The rod position Y is measured from mid-stroke, Y in [-stroke/2, stroke/2]. Chamber A
//! (area ScylA, the smaller) pushes towards +Y, chamber B (ScylB) towards -Y:
//!   m*Y'' = pA*ScylA - pB*ScylB - Fext - Ffr + F_wall + F_stop             (2.25)
//!   dmA/dt = QA - Qleak - h0*ScylA*Y',  VA = VdA + ScylA*(stroke/2 + Y)     (2.26)
//!   dmB/dt = QB + Qleak + h0*ScylB*Y',  VB = VdB + ScylB*(stroke/2 - Y)
//!   pA = p(mA/VA), pB = p(mB/VB)
//!   (the mass-conserving form of (2.26) with the cavitation law of `Fluid::content`: the
//!   state of a chamber is the liquid it holds beyond what its volume holds at atmospheric
//!   pressure, m = V*(h(p) - h0) as a volume at atmospheric density (h0 = h(0) =
//!   1/(1 + alpha)), and its pressure `Fluid::pressure_of_excess(m/V)`; the liquid itself,
//!   m + h0*V, changes by the net inflow only. In pressure form this is
//!   dp/dt = (Q - h(p)*dV/dt)/(V*h'(p)), far above vacuum beta/V*(Q - (1 + p/beta)*dV/dt).
//!   A chamber pulled open by its load approaches vacuum instead of crossing it, and the
//!   implicit stage equations stay monotone in m where, in p, the compliance changes by
//!   orders of magnitude within a few kPa of vacuum. V*(h - h0) rather than V*h keeps the
//!   state's digits on the pressure (V*h is V to 1e-4 at 10 bar, and Newton's iterations
//!   stop at a relative correction of 1e-8, which would be kilopascals) and makes
//!   atmospheric pressure exactly 0)
//!   Qleak = k_leak*(pA - pB)   (inter-chamber leakage Qf12 of Fig. 2.7, linear law)
//! The chamber the distributor does not feed vents to Ratm through the orifice (2.41):
//!   Q = C*pi*r_cyl^2*sqrt(2*(p - p_atm)/rho)
//! (in the detailed circuit after the passive distributor's return orifice, in series:
//! `distributor/dynamic.rs`, `series_gain`).
//! Each chamber has a relief valve to Ratm (reconstructed, the usual protection of a
//! hydraulic circuit; the thesis has none): Q = g*(p - p_relief) above its cracking
//! pressure. Without it a rod held at an end stop by the pump builds pressure without bound.
//! Dead volumes, leakage coefficient, vent radius, relief valve and stop values are not in
//! Table 2.1 (reconstructed defaults).

use super::fluid::Fluid;
use super::hard_stop::HardStop;
use super::load::Load;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// Piston area of chamber A, ScylA [m2] (Table 2.1: 4.7124 cm2).
    pub area_a: f64,
    /// Piston area of chamber B, ScylB [m2] (Table 2.1: 9.6211 cm2).
    pub area_b: f64,
    /// Stroke [m] (Table 2.1: 58 cm).
    pub stroke: f64,
    /// Dead volume of each chamber and its line [m3] (reconstructed, default 2 cm3).
    pub dead_volume: f64,
    /// Radius r_cyl of the vent orifice to Ratm [m] (reconstructed, default 1 mm).
    pub vent_radius: f64,
    /// Discharge coefficient of the vent orifice (the thesis uses C = 0.62 in (2.41)).
    pub vent_discharge_coefficient: f64,
    /// Inter-chamber leakage coefficient [m3/(s.Pa)] (reconstructed, default 1e-13).
    pub leakage_coefficient: f64,
    /// Rod position at the start [m] from mid-stroke.
    pub initial_position: f64,
    /// Cracking pressure of the chambers' relief valves [Pa] (reconstructed: 100 bar).
    pub relief_pressure: f64,
    /// Flow gain of the relief valves above their cracking pressure [m3/(s.Pa)]
    /// (reconstructed: 2e-11, the full pump flow of Table 2.1 at 10 bar over cracking).
    pub relief_gain: f64,
    /// Stops at the ends of the stroke.
    pub stop: HardStop,
}

/// Cylinder state derivatives: the rod's acceleration and the rates of the chambers' liquid
/// beyond h0 times their volumes (net inflow less h0 times the volume growth) [m3/s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderRates {
    pub acceleration: f64,
    pub excess_a_rate: f64,
    pub excess_b_rate: f64,
}

impl Cylinder {
    pub fn table_2_1() -> Self {
        Self {
            area_a: 4.7124e-4,
            area_b: 9.6211e-4,
            stroke: 0.58,
            dead_volume: 2e-6,
            vent_radius: 1e-3,
            vent_discharge_coefficient: 0.62,
            leakage_coefficient: 1e-13,
            initial_position: 0.0,
            relief_pressure: 100e5,
            relief_gain: 2e-11,
            stop: HardStop { smoothing: 1e-6, ..HardStop::new(1e7, 2e3) },
        }
    }

    /// Chamber volumes [m3] at rod position `y`.
    #[inline]
    pub fn chamber_volumes(&self, y: f64) -> (f64, f64) {
        let half = 0.5 * self.stroke;
        (self.dead_volume + self.area_a * (half + y), self.dead_volume + self.area_b * (half - y))
    }

    /// Hydraulic force on the rod [N], towards +Y: pA*ScylA - pB*ScylB (2.25).
    #[inline]
    pub fn hydraulic_force(&self, p_a: f64, p_b: f64) -> f64 {
        p_a * self.area_a - p_b * self.area_b
    }

    /// Area pi*r_cyl^2 of the vent orifice [m2] (2.41).
    #[inline]
    pub fn vent_area(&self) -> f64 {
        std::f64::consts::PI * self.vent_radius * self.vent_radius
    }

    /// Vent flow [m3/s] from a chamber at gauge pressure `p` to Ratm (2.41).
    #[inline]
    pub fn vent_flow(&self, fluid: &Fluid, p: f64) -> f64 {
        fluid.orifice_flow(self.vent_discharge_coefficient, self.vent_area(), p)
    }

    /// The vent flow (2.41) and its derivative with respect to the chamber pressure.
    #[inline]
    pub fn vent_flow_partials(&self, fluid: &Fluid, p: f64) -> (f64, f64) {
        let o = fluid.orifice_flow_partials(self.vent_discharge_coefficient, self.vent_area(), p);
        (o.flow, o.d_dp)
    }

    /// Flow [m3/s] through a chamber's relief valve to Ratm at its pressure `p`, and its
    /// derivative.
    #[inline]
    pub fn relief_flow(&self, p: f64) -> (f64, f64) {
        if p > self.relief_pressure {
            (self.relief_gain * (p - self.relief_pressure), self.relief_gain)
        } else {
            (0.0, 0.0)
        }
    }

    /// Gauge pressures [Pa] of the chambers holding `m_a`, `m_b` of liquid beyond what
    /// their volumes hold at atmospheric pressure [m3 at atmospheric density] with the rod
    /// at `y` (the states, see the module doc).
    #[inline]
    pub fn pressures(&self, fluid: &Fluid, y: f64, m_a: f64, m_b: f64) -> (f64, f64) {
        let (v_a, v_b) = self.chamber_volumes(y);
        (fluid.pressure_of_excess(m_a / v_a).0, fluid.pressure_of_excess(m_b / v_b).0)
    }

    /// The liquid beyond what their volumes hold at atmospheric pressure [m3 at atmospheric
    /// density] the chambers hold at the pressures `p_a`, `p_b` with the rod at `y`: the
    /// inverse of [`Cylinder::pressures`].
    #[inline]
    pub fn excess_contents(&self, fluid: &Fluid, y: f64, p_a: f64, p_b: f64) -> (f64, f64) {
        let (v_a, v_b) = self.chamber_volumes(y);
        (v_a * fluid.excess_content(p_a), v_b * fluid.excess_content(p_b))
    }

    /// Derivatives of the rod and of the chambers' states (liquid beyond h0 times their
    /// volumes), at the chamber pressures `p_a`, `p_b`.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn rates(
        &self,
        fluid: &Fluid,
        load: &Load,
        y: f64,
        y_dot: f64,
        p_a: f64,
        p_b: f64,
        q_a: f64,
        q_b: f64,
        external_force: f64,
    ) -> CylinderRates {
        let half = 0.5 * self.stroke;
        let h0 = fluid.atmospheric_content();
        let q_leak = self.leakage_coefficient * (p_a - p_b);
        let force = self.hydraulic_force(p_a, p_b) - external_force - load.friction(y_dot)
            + load.wall_force(y, y_dot)
            + self.stop.force(y, y_dot, -half, half);
        CylinderRates {
            acceleration: force / load.mass,
            excess_a_rate: q_a - q_leak - h0 * self.area_a * y_dot,
            excess_b_rate: q_b + q_leak + h0 * self.area_b * y_dot,
        }
    }

    /// The chamber pressure rates [Pa/s] of the rates `rates` (Model Exchange, whose states
    /// are the pressures): with m = V*(h - h0), dp/dt = (dm/dt - (h(p) - h0)*dV/dt)/(V*h'(p)),
    /// the (Q - h*dV/dt)/(V*h') of the module doc.
    #[inline]
    pub fn pressure_rates(
        &self,
        fluid: &Fluid,
        y: f64,
        y_dot: f64,
        p_a: f64,
        p_b: f64,
        rates: &CylinderRates,
    ) -> (f64, f64) {
        let (v_a, v_b) = self.chamber_volumes(y);
        let rate = |v: f64, excess_rate: f64, v_dot: f64, p: f64| {
            (excess_rate - fluid.excess_content(p) * v_dot) / (v * fluid.content(p).1)
        };
        (
            rate(v_a, rates.excess_a_rate, self.area_a * y_dot, p_a),
            rate(v_b, rates.excess_b_rate, -self.area_b * y_dot, p_b),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts() -> (Fluid, Load, Cylinder) {
        (Fluid::table_2_1(), Load::table_2_1(), Cylinder::table_2_1())
    }

    #[test]
    fn force_balance_of_2_25() {
        let (f, l, c) = parts();
        let r = c.rates(&f, &l, 0.0, 0.0, 2e5, 1e5, 0.0, 0.0, 10.0);
        let expected = (2e5 * 4.7124e-4 - 1e5 * 9.6211e-4 - 10.0) / 10.0;
        assert!((r.acceleration - expected).abs() < 1e-12);
    }

    #[test]
    fn feeding_a_at_the_rod_speed_q_over_sa_keeps_pressure_constant() {
        // Steady motion: a fluid volume Q enters as much as the chamber grows, measured at
        // atmospheric density: Q = (1 + p/beta)*ScylA*Y' leaves nothing to compress (2.26).
        let (f, mut l, mut c) = parts();
        c.leakage_coefficient = 0.0;
        l.mass = 10.0;
        let (pa, pb) = (1e5, 0.5e5);
        let v = 18.7e-6 / c.area_a;
        let qa = f.content(pa).0 * c.area_a * v;
        let qb = -f.content(pb).0 * c.area_b * v;
        let r = c.rates(&f, &l, 0.1, v, pa, pb, qa, qb, 0.0);
        let (ra, rb) = c.pressure_rates(&f, 0.1, v, pa, pb, &r);
        assert!(ra.abs() < 1e-6 && rb.abs() < 1e-6, "{r:?}");
        // The liquid beyond the volumes: the flows less the volume rates; the pressures follow
        // from it over the volumes.
        let h0 = f.atmospheric_content();
        assert_eq!((r.excess_a_rate, r.excess_b_rate), (qa - h0 * c.area_a * v, qb + h0 * c.area_b * v));
        let (ma, mb) = c.excess_contents(&f, 0.1, pa, pb);
        let (back_a, back_b) = c.pressures(&f, 0.1, ma, mb);
        assert!((back_a - pa).abs() < 1e-6 && (back_b - pb).abs() < 1e-6);
    }

    #[test]
    fn vent_follows_2_41() {
        let (f, _, c) = parts();
        let p = 0.45e5;
        let q = c.vent_flow(&f, p);
        let expected = 0.62 * std::f64::consts::PI * 1e-6 * (2.0 * p / 850.0).sqrt();
        assert!((q / expected - 1.0).abs() < 1e-3);
    }

    #[test]
    fn the_relief_valve_opens_above_its_cracking_pressure() {
        let c = Cylinder::table_2_1();
        assert_eq!(c.relief_flow(0.99 * c.relief_pressure), (0.0, 0.0));
        let (q, slope) = c.relief_flow(c.relief_pressure + 10e5);
        assert!((q - 2e-11 * 10e5).abs() < 1e-18 && slope == c.relief_gain);
        // 10 bar over cracking passes the full pump flow of Table 2.1 (19.7 cm3/s at Emax).
        assert!(q > 19.7e-6);
    }

    #[test]
    fn leakage_moves_oil_from_high_to_low_pressure() {
        let (f, l, c) = parts();
        let r = c.rates(&f, &l, 0.0, 0.0, 2e5, 0.0, 0.0, 0.0, 0.0);
        let (va, vb) = c.chamber_volumes(0.0);
        let q = 1e-13 * 2e5;
        assert_eq!((r.excess_a_rate, r.excess_b_rate), (-q, q));
        // dp/dt = Q/(V*h'(p)): 800 MPa/V far above vacuum.
        let (ra, rb) = c.pressure_rates(&f, 0.0, 0.0, 2e5, 0.0, &r);
        assert!((ra + q / (va * f.content(2e5).1)).abs() < 1e-6);
        assert!((rb - q / (vb * f.content(0.0).1)).abs() < 1e-6);
        assert!((ra / (-800e6 / va * q) - 1.0).abs() < 1e-3);
    }
}

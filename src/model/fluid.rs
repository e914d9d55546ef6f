//! Hydraulic fluid: compressibility and the orifice law shared by every restriction.
//!
//! All pressures in the model are gauge pressures in Pa, relative to the atmospheric
//! reservoir Ratm (the thesis writes rod force as `Pcyl*Scyl`, which only holds for gauge
//! pressures with an asymmetric rod).

use serde::{Deserialize, Serialize};

/// The absolute pressure, as a fraction of the atmosphere's, below which the cavitation law
/// of [`Fluid::content`] continues as a positive rational function instead.
const CAVITATION_FLOOR: f64 = 1e-9;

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
    /// Absolute pressure of the atmosphere [Pa], for the gas law of the accumulator and the
    /// cavitation law.
    pub atmospheric_pressure: f64,
    /// Volume fraction of undissolved air at atmospheric pressure (reconstructed, 1e-6):
    /// the cavitation law of the piston chambers and pump lines, see [`Fluid::content`].
    pub air_fraction: f64,
    /// Dynamic viscosity mu [Pa.s] (not in the thesis; 0.0208 derived from Fig. 3.4 in
    /// `pump/leakage.rs`): the laminar leaks past the pistons.
    pub viscosity: f64,
}

impl Fluid {
    /// Table 2.1 values; the transition pressure is ours.
    pub fn table_2_1() -> Self {
        Self {
            bulk_modulus: 800e6,
            density: 850.0,
            transition_pressure: 1e3,
            atmospheric_pressure: 101_325.0,
            air_fraction: 1e-6,
            viscosity: 0.0208,
        }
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
        self.orifice_flow_of_gain(self.orifice_gain(cd), area, dp)
    }

    /// The gain Cd*sqrt(2/rho) of an orifice of discharge coefficient `cd`: the flow is
    /// gain*A*dp/(dp^2 + pt^2)^(1/4).
    #[inline]
    pub fn orifice_gain(&self, cd: f64) -> f64 {
        cd * (2.0 / self.density).sqrt()
    }

    /// [`Fluid::orifice_flow`] with its [`Fluid::orifice_gain`] given, computed once for many
    /// orifices of one discharge coefficient (the piston ports): the same bits.
    #[inline]
    pub fn orifice_flow_of_gain(&self, gain: f64, area: f64, dp: f64) -> f64 {
        let pt = self.transition_pressure;
        // Same operation order as `orifice_flow_partials`, so both give the same bits.
        gain * dp / (dp * dp + pt * pt).sqrt().sqrt() * area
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

    /// Liquid held per unit volume of a chamber at the gauge pressure `p`, as a volume at
    /// atmospheric density, and its derivative [1/Pa] (reconstructed cavitation law). Oil
    /// of bulk modulus beta carrying a volume fraction alpha of free air at atmospheric
    /// pressure, the air isothermal: h = (1 + p/beta)/(1 + a), a = alpha*p_atm/p_abs.
    /// Far above vacuum h = 1 + p/beta (the mass-conserving form of the cylinder chambers,
    /// 0.8 % softer at 1 bar absolute with alpha = 1e-6, 0.01 % at 10 bar); near vacuum the
    /// air takes the volume, h falls to 0 and an expanding chamber that nothing feeds
    /// approaches vacuum without crossing it (p_abs decays like exp(-integral V'/V)).
    /// Below 1e-9 of an atmosphere (where the air holds all but 1e-3 of the volume) h
    /// continues as h_f/(1 + k*depth), positive with a positive slope, so that Newton's
    /// iterates that overshoot stay defined and a compressed chamber still gains pressure.
    #[inline]
    pub fn content(&self, p: f64) -> (f64, f64) {
        let (h, slope, _) = self.content_partials(p);
        (h, slope)
    }

    /// [`Fluid::content`] with its second derivative h'' [1/Pa2] (for analytic Jacobians).
    #[inline]
    pub fn content_partials(&self, p: f64) -> (f64, f64, f64) {
        let floor = CAVITATION_FLOOR * self.atmospheric_pressure;
        let p_abs = p + self.atmospheric_pressure;
        let q = p_abs.max(floor);
        let beta = self.bulk_modulus;
        let liquid = 1.0 + (q - self.atmospheric_pressure) / beta;
        let a = self.air_fraction * self.atmospheric_pressure / q;
        let inv = 1.0 / (1.0 + a);
        let h = liquid * inv;
        // d(1/(1 + a))/dp = a/(q*(1 + a)^2), since da/dp = -a/q.
        let d_inv = a / q * inv * inv;
        let slope = inv / beta + liquid * d_inv;
        // d(d_inv)/dp = d_inv*(-2/q + 2*a/(q*(1 + a))).
        let dd_inv = d_inv * (-2.0 + 2.0 * a * inv) / q;
        let second = 2.0 * d_inv / beta + liquid * dd_inv;
        if p_abs >= floor {
            (h, slope, second)
        } else {
            // h/(1 + k*depth) below the floor: positive, with h and h' continuous there, and
            // never rounding to zero (an exponential would, 0.1 Pa below vacuum).
            let k = slope / h;
            let r = 1.0 / (1.0 + k * (floor - p_abs));
            (h * r, slope * r * r, 2.0 * k * slope * r * r * r)
        }
    }

    /// The gauge pressure [Pa] of a chamber holding `c` times its volume of liquid (as a
    /// volume at atmospheric density): the inverse of [`Fluid::content`] above its floor.
    /// (1 + (p_abs - p_atm)/beta)*p_abs = c*(p_abs + alpha*p_atm) is a quadratic in p_abs
    /// whose positive root is taken in the form that does not cancel. Chambers whose state
    /// is their liquid content use it: the pressure then follows the state smoothly through
    /// cavitation and its collapse, where Newton's method on the pressure itself fails
    /// (its compliance changes by orders of magnitude within a few hundred pascals).
    #[inline]
    pub fn pressure_of_content(&self, c: f64) -> f64 {
        let (beta, p_atm) = (self.bulk_modulus, self.atmospheric_pressure);
        // p_abs^2/beta + b*p_abs - c*alpha*p_atm = 0
        let b = 1.0 - p_atm / beta - c;
        let k = c * self.air_fraction * p_atm;
        let root = (b * b + 4.0 * k / beta).max(0.0).sqrt();
        let p_abs = if b < 0.0 { 0.5 * beta * (root - b) } else { 2.0 * k / (b + root) };
        p_abs - p_atm
    }

    /// The lowest gauge pressure [Pa] a chamber whose state is its liquid content can hold
    /// as given: the floor of [`Fluid::content`], 1e-9 of an atmosphere absolute, below
    /// which the law is a continuation that [`Fluid::pressure_of_excess`] does not invert.
    #[inline]
    pub fn lowest_pressure(&self) -> f64 {
        CAVITATION_FLOOR * self.atmospheric_pressure - self.atmospheric_pressure
    }

    /// h(0) = 1/(1 + alpha): the liquid a chamber holds per unit volume at atmospheric
    /// pressure (`Fluid::content`).
    #[inline]
    pub fn atmospheric_content(&self) -> f64 {
        1.0 / (1.0 + self.air_fraction)
    }

    /// h(p) - h(0) [-]: the liquid a chamber holds per unit volume beyond what it holds at
    /// atmospheric pressure (`Fluid::content`), without the cancellation of the difference:
    /// with g the gauge pressure and P = p_atm, h(g) - h(0) = g*(alpha + (1 + alpha)*(g +
    /// P)/beta)/((1 + alpha)*(g + P*(1 + alpha))) above the law's floor, exactly 0 at g = 0.
    /// Chambers whose state is V*(h - h(0)) keep the digits of their pressure (the cylinder
    /// chambers).
    #[inline]
    pub fn excess_content(&self, p: f64) -> f64 {
        let (beta, p_atm, alpha) = (self.bulk_modulus, self.atmospheric_pressure, self.air_fraction);
        let p_abs = p + p_atm;
        if p_abs < CAVITATION_FLOOR * p_atm {
            return self.content(p).0 - self.atmospheric_content();
        }
        p * (alpha + (1.0 + alpha) * p_abs / beta) / ((1.0 + alpha) * (p_abs + alpha * p_atm))
    }

    /// The gauge pressure g [Pa] of a chamber holding h(0) + `d` times its volume of liquid,
    /// and its derivative dg/dd [Pa]: the inverse of [`Fluid::excess_content`] above the
    /// law's floor. With c = h(0) + d, the law (1 + g/beta)*(g + P) = c*(g + P*(1 + alpha))
    /// is the quadratic g^2/beta + B*g - K = 0, B = alpha/(1 + alpha) + P/beta - d,
    /// K = d*P*(1 + alpha), whose root is taken in the form that does not cancel (exactly 0
    /// at d = 0). Differentiating it, dg/dd = (g + P*(1 + alpha))/(2*g/beta + B), whose
    /// denominator is the square root already taken (1/h'(g) wherever the law holds).
    #[inline]
    pub fn pressure_of_excess(&self, d: f64) -> (f64, f64) {
        let (beta, p_atm, alpha) = (self.bulk_modulus, self.atmospheric_pressure, self.air_fraction);
        let b = alpha / (1.0 + alpha) + p_atm / beta - d;
        let k = d * p_atm * (1.0 + alpha);
        let root = (b * b + 4.0 * k / beta).max(0.0).sqrt();
        let g = if b < 0.0 { 0.5 * beta * (root - b) } else { 2.0 * k / (b + root) };
        let slope = if root > 0.0 { (g + p_atm * (1.0 + alpha)) / root } else { beta };
        (g, slope)
    }

    /// Pressure rate [Pa/s] of a chamber under the cavitation law of [`Fluid::content`]:
    /// d(V*h(p))/dt = Q, so dp/dt = (Q - h*dV/dt)/(V*h'(p)).
    #[inline]
    pub fn chamber_pressure_rate(&self, volume: f64, net_inflow: f64, volume_rate: f64, p: f64) -> f64 {
        let (h, slope) = self.content(p);
        (net_inflow - h * volume_rate) / (volume * slope)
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
    fn the_cavitation_law_is_oil_above_vacuum_and_keeps_the_pressure_above_it() {
        let f = Fluid::table_2_1();
        // Far above vacuum: the mass-conserving oil law, to the air's share.
        let (h, slope) = f.content(50e5);
        assert!((h / (1.0 + 50e5 / f.bulk_modulus) - 1.0).abs() < 1e-7);
        assert!((slope * f.bulk_modulus - 1.0).abs() < 1e-3);
        let rate = f.chamber_pressure_rate(1e-6, 1e-6, 0.25e-6, 50e5);
        assert!((rate / f.pressure_rate_conserving(1e-6, 1e-6, 0.25e-6, 50e5) - 1.0).abs() < 1e-3);
        // Near vacuum the mixture is soft: at 1 % of an atmosphere, 80 times the oil alone.
        let near = f.content(-0.99 * f.atmospheric_pressure).1;
        assert!(near * f.bulk_modulus > 50.0, "{near:e}");
        // h' is the derivative of h, across the continuation below 1e-9 atm too.
        for p in [-101_000.0, -101_324.95, -101_325.0 - 1e-5, -5e4, 0.0, 2e6] {
            let dp = (1e-3 * (p + f.atmospheric_pressure).abs()).max(1e-6);
            let numeric = (f.content(p + dp).0 - f.content(p - dp).0) / (2.0 * dp);
            let (_, slope) = f.content(p);
            assert!((numeric / slope - 1.0).abs() < 1e-4, "p={p}: {numeric:e} vs {slope:e}");
        }
        // A chamber growing 50-fold that nothing feeds, by implicit Euler steps from 1 bar:
        // the liquid decompresses at once, then the air takes the volume and the absolute
        // pressure falls like 1/V, towards vacuum without crossing it.
        let (v0, v_dot, dt) = (1e-8, 1e-8 / 1e-3, 1e-3);
        let mut p = 0.0;
        for k in 0..50 {
            let v = v0 + v_dot * dt * (k + 1) as f64;
            // The implicit Euler equation is monotonic in the new pressure: bisection.
            let g = |next: f64| next - p - dt * f.chamber_pressure_rate(v, 0.0, v_dot, next);
            let (mut low, mut high) = (-f.atmospheric_pressure - 1.0, p);
            assert!(g(low) < 0.0 && g(high) >= 0.0);
            for _ in 0..200 {
                let mid = 0.5 * (low + high);
                if g(mid) < 0.0 { low = mid } else { high = mid }
            }
            p = high;
            assert!(p + f.atmospheric_pressure > -1e-3, "step {k}: {p}");
        }
        assert!(p + f.atmospheric_pressure < 1.0, "reached {p} Pa");
    }

    #[test]
    fn the_second_derivative_of_the_content_is_the_slope_of_its_first() {
        let f = Fluid::table_2_1();
        // (Below the floor, 1e-4 Pa absolute, the differences lose digits to rounding at
        // 1e5 Pa: 1e-3 there.)
        for (p, tolerance) in
            [(-101_325.01, 1e-3), (-101_320.0, 1e-5), (-101_000.0, 1e-5), (-5e4, 1e-5), (0.0, 1e-5), (2e6, 1e-5)]
        {
            let dp = (1e-4 * (p + f.atmospheric_pressure).abs()).max(1e-6);
            let numeric = (f.content(p + dp).1 - f.content(p - dp).1) / (2.0 * dp);
            let (_, _, second) = f.content_partials(p);
            assert!((numeric - second).abs() <= tolerance * second.abs() + 1e-30, "p={p}: {numeric:e} vs {second:e}");
        }
    }

    #[test]
    fn the_pressure_of_a_content_inverts_the_content_law() {
        let f = Fluid::table_2_1();
        for p in [-101_325.0 + 1e-3, -101_000.0, -1e5, -5e4, 0.0, 1e5, 5e6, 3e7] {
            let back = f.pressure_of_content(f.content(p).0);
            assert!((back - p).abs() < 1e-9 * f.bulk_modulus * 1e-7 + 1e-9 * p.abs(), "p={p}: {back}");
        }
        // Without air the law is the oil's alone, and vacuum the floor.
        let oil = Fluid { air_fraction: 0.0, ..Fluid::table_2_1() };
        assert!((oil.pressure_of_content(1.0 + 1e6 / oil.bulk_modulus) - 1e6).abs() < 1e-6);
        assert_eq!(oil.pressure_of_content(0.5), -oil.atmospheric_pressure);
        // With air, an empty chamber sits at vacuum and a little liquid lifts it smoothly.
        assert!((f.pressure_of_content(0.0) + f.atmospheric_pressure).abs() < 1e-9);
        assert!(f.pressure_of_content(1e-3) > f.pressure_of_content(0.0));
    }

    #[test]
    fn the_pressure_of_an_excess_inverts_it_with_its_slope() {
        let f = Fluid::table_2_1();
        let h0 = f.atmospheric_content();
        assert_eq!((f.excess_content(0.0), f.pressure_of_excess(0.0).0), (0.0, 0.0));
        for p in [-101_325.0 + 1e-3, -101_320.0, -101_000.0, -5e4, -1.0, 1e-3, 1e5, 5e6, 3e7] {
            let d = f.excess_content(p);
            assert!((d - (f.content(p).0 - h0)).abs() < 1e-15, "p={p}");
            let (back, _) = f.pressure_of_excess(d);
            // Without the cancellation of h - h(0): to the digits of the pressure itself.
            assert!((back - p).abs() <= 1e-14 * p.abs().max(1.0), "p={p}: {back}");
        }
        // From a chamber a tenth full of liquid (the air at a few pascals) to 300 bar, and
        // an empty chamber (a Newton iterate beyond it).
        for d in [-1.001, -0.9, -0.1, -2e-4, -1.25e-4, -1e-9, 0.0, 1e5 / f.bulk_modulus, 3e7 / f.bulk_modulus] {
            let (p, slope) = f.pressure_of_excess(d);
            // (Near vacuum the pressure is -p_atm plus pascals: a wider step for its rounding.)
            let (dd, tolerance) = if d < -1e-3 { (1e-6, 1e-3) } else { (1e-10, 1e-5) };
            let numeric = (f.pressure_of_excess(d + dd).0 - f.pressure_of_excess(d - dd).0) / (2.0 * dd);
            assert!((numeric / slope - 1.0).abs() < tolerance, "d={d}: {numeric:e} vs {slope:e}");
            if p + f.atmospheric_pressure > 1.0 {
                assert!((slope * f.content(p).1 - 1.0).abs() < 1e-9, "d={d}");
            }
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

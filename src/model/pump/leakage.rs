//! Leakage past the pump pistons and through the passive distributor (thesis 3.2). The
//! derivations of the passage length, the viscosity and the distributor's gap are in
//! docs/model.md.
//!
//! Past one piston, laminar annular flow through the radial clearance cl between the piston
//! and its slot, (3.2) (the SimHydraulics annular-orifice law):
//!
//!   Q_leak = pi*r_slot*cl^3/(6*mu*L_pass) * (1 + 1.5*(e/cl)^2) * dp
//!
//! from the piston chamber to the pump case, at the atmospheric reservoir (0 Pa gauge). The
//! eccentricity ratio e/cl = 1, the thesis' worst case (factor 2.5, (3.3)), is the default.
//!
//! Passage length, Fig. 3.3: the piston stands out of the rotor by lp_out = x_p + Emax
//! (x_p = -E*cos(theta), (2.47); flush at x_p = -Emax, reconstructed from "completely inside"),
//! and its rounded tip, of axial length ltip, does not seal:
//!
//!   L_pass = lp - ltip              while lp_out <= ltip
//!   L_pass = lp - lp_out(x_p)       beyond (slope -1; continuous at the knee)
//!   L_pass >= L_min
//!
//! ltip = rpt - sqrt(rpt^2 - r^2) = 0.546 mm, the cap of the 6 mm tip on the 2.5 mm piston
//! (reconstructed: the thesis gives no ltip; Fig. 3.3 puts it between 0.5 and 0.75 mm). L_min
//! (reconstructed, 0.2 mm) keeps the conductance finite where a parameter set lets the piston
//! reach the mouth of its slot; Table 2.1's shortest passage is 1.7 mm.
//!
//! Viscosity: the thesis gives none. mu = 0.0208 Pa.s, derived from Fig. 3.4, makes the
//! volumetric efficiency 80 % at cl = 10 um and 50 bar; the cube law then gives the figure's
//! "about 90 %" at 8 um (89.8 %).
//!
//! Passive distributor, (3.4): plane Poiseuille flow through the gaps between its body and its
//! butterfly, Q = w*h^3/(12*mu*d)*dp. The thesis gives no dimensions: h = 10 um, d = 1 mm and
//! w = 30 mm (all reconstructed) give Fig. 3.5's 97 % at 50 bar for the Table 2.1 pump flow.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PistonLeakage {
    /// Radial clearance cl [m] between piston and slot (chapter 3: 10 um, first prototype).
    pub clearance: f64,
    /// Dynamic viscosity mu [Pa.s] (derived from Fig. 3.4, see the module doc: 0.0208).
    pub viscosity: f64,
    /// Slot (piston) radius r_slot [m] (Dp = 5 mm: 2.5 mm).
    pub slot_radius: f64,
    /// Piston length lp [m] (Table 2.1: 0.27 cm).
    pub piston_length: f64,
    /// Axial length ltip [m] of the rounded tip (reconstructed: cap of radius 6 mm, 0.546 mm).
    pub tip_length: f64,
    /// Eccentricity ratio e/cl (3.2); 1 is the thesis' worst case (factor 2.5, (3.3)).
    pub eccentricity_ratio: f64,
    /// Maximum carriage eccentricity Emax [m] (Table 2.1: 0.05 cm): the piston is flush with
    /// the rotor at x_p = -Emax.
    pub max_eccentricity: f64,
    /// Shortest passage length L_min [m] (reconstructed, 0.2 mm; inactive for Table 2.1).
    pub min_passage_length: f64,
}

/// A leak flow [m3/s] with its partial derivatives with respect to the pressure drop
/// [m3/(s.Pa)] and to the piston position x_p [m2/s].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeakageFlow {
    pub flow: f64,
    pub d_dp: f64,
    pub d_xp: f64,
}

impl PistonLeakage {
    /// Chapter 3 prototype with Table 2.1 geometry; viscosity from Fig. 3.4 (module doc).
    pub fn table_2_1() -> Self {
        let (r, tip_radius) = (2.5e-3, 6e-3);
        Self {
            clearance: 10e-6,
            viscosity: 0.0208,
            slot_radius: r,
            piston_length: 2.7e-3,
            tip_length: tip_radius - (tip_radius * tip_radius - r * r).sqrt(),
            eccentricity_ratio: 1.0,
            max_eccentricity: 0.05e-2,
            min_passage_length: 0.2e-3,
        }
    }

    /// Piston area Sp = pi*r_slot^2 [m2] (Table 2.1 rounds it to 0.197 cm2).
    #[inline]
    pub fn piston_area(&self) -> f64 {
        PI * self.slot_radius * self.slot_radius
    }

    /// Passage length L_pass(x_p) [m] (Fig. 3.3; minimum reconstructed).
    #[inline]
    pub fn passage_length(&self, x_p: f64) -> f64 {
        let out = (x_p + self.max_eccentricity).max(self.tip_length);
        (self.piston_length - out).max(self.min_passage_length)
    }

    /// dL_pass/dx_p: 0 on the constant branch and at the minimum, -1 on the shrinking one
    /// (at a knee, the value of the branch on the side of smaller x_p).
    #[inline]
    pub fn passage_length_slope(&self, x_p: f64) -> f64 {
        let out = x_p + self.max_eccentricity;
        if out > self.tip_length && self.piston_length - out > self.min_passage_length { -1.0 } else { 0.0 }
    }

    /// pi*r*cl^3*(1 + 1.5*(e/cl)^2)/(6*mu) [m4/(Pa.s)]: the conductance times L_pass.
    #[inline]
    fn conductance_length(&self) -> f64 {
        let cl = self.clearance;
        let eps = self.eccentricity_ratio;
        PI * self.slot_radius * cl * cl * cl * (1.0 + 1.5 * eps * eps) / (6.0 * self.viscosity)
    }

    /// Leak conductance Q/dp [m3/(s.Pa)] at the piston position x_p (3.2).
    #[inline]
    pub fn conductance(&self, x_p: f64) -> f64 {
        self.conductance_length() / self.passage_length(x_p)
    }

    /// Leak [m3/s] from the piston chamber to the case for dp = p_chamber - p_case [Pa] at the
    /// piston position x_p [m] (3.2).
    #[inline]
    pub fn leakage(&self, x_p: f64, dp: f64) -> f64 {
        self.conductance_length() / self.passage_length(x_p) * dp
    }

    /// The leak of [`PistonLeakage::leakage`] with dQ/d(dp) = G and
    /// dQ/dx_p = -Q/L_pass * dL_pass/dx_p (= Q/L_pass on the shrinking branch).
    #[inline]
    pub fn leakage_partials(&self, x_p: f64, dp: f64) -> LeakageFlow {
        let length = self.passage_length(x_p);
        let g = self.conductance_length() / length;
        let flow = g * dp;
        LeakageFlow { flow, d_dp: g, d_xp: -flow / length * self.passage_length_slope(x_p) }
    }

    /// Mean conductance [m3/(s.Pa)] of one piston over half a revolution at eccentricity E,
    /// x_p = -|E|*cos(theta), theta in (0, pi). The other half sweeps the same positions in
    /// reverse, so this is also the delivery-half mean. Composite Simpson on the pieces
    /// between the knees of L_pass (where the integrand is smooth); not for the hot path.
    pub fn mean_conductance(&self, e: f64) -> f64 {
        let e = e.abs();
        if e == 0.0 {
            return self.conductance(0.0);
        }
        // Knees in x_p: start of the shrinking branch, start of the minimum.
        let x_knee = self.tip_length - self.max_eccentricity;
        let x_min = self.piston_length - self.max_eccentricity - self.min_passage_length;
        let angle = |x: f64| (-x / e).clamp(-1.0, 1.0).acos();
        let breaks = [0.0, angle(x_knee), angle(x_min).max(angle(x_knee)), PI];
        const INTERVALS: usize = 64; // even
        let mut integral = 0.0;
        for w in breaks.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b <= a {
                continue;
            }
            let h = (b - a) / INTERVALS as f64;
            let f = |t: f64| self.conductance(-e * t.cos());
            let mut s = f(a) + f(b);
            for i in 1..INTERVALS {
                s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            integral += s * h / 3.0;
        }
        integral / PI
    }

    /// Volumetric efficiency of an N-piston pump at eccentricity E [m] and shaft speed omega
    /// [rad/s], between an intake at p_in and an output at p_out (gauge, relative to the case,
    /// [Pa]): the test arrangement of Fig. 3.4.
    ///
    /// Each piston leaks to the case at p_out during its delivery half and at p_in during its
    /// intake half, with the mean conductance <G> of [`PistonLeakage::mean_conductance`]:
    /// the delivered flow is Qg - (N/2)*<G>*p_out and the flow drawn from the intake is
    /// Qg + (N/2)*<G>*p_in, Qg = 2*N*Sp*|E|*f, f = |omega|/(2*pi) (2.9). The efficiency is their
    /// ratio, "the system output flow to the input flow" (3.2). N cancels; E must be nonzero.
    pub fn volumetric_efficiency(&self, pistons: u32, e: f64, omega: f64, p_out: f64, p_in: f64) -> f64 {
        let n = pistons as f64;
        let q_geo = 2.0 * n * self.piston_area() * e.abs() * omega.abs() / (2.0 * PI);
        let g = self.mean_conductance(e);
        (q_geo - 0.5 * n * g * p_out) / (q_geo + 0.5 * n * g * p_in)
    }
}

/// Plane Poiseuille leak [m3/s] through a rectangular gap of height `gap`, width `width` and
/// length (depth, in the flow direction) `length` [m] under the pressure drop `dp` [Pa]:
/// Q = w*h^3/(12*mu*d)*dp (3.4).
#[inline]
pub fn distributor_leak(gap: f64, width: f64, length: f64, viscosity: f64, dp: f64) -> f64 {
    width * gap * gap * gap / (12.0 * viscosity * length) * dp
}

/// The passive distributor's leakage gaps, lumped into one rectangular gap (3.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DistributorLeakage {
    /// Gap height h [m] (the thesis writes cl; reconstructed 10 um, the pump's clearance).
    pub gap: f64,
    /// Total sealing width w_rectangle [m] (reconstructed, 30 mm: 97 % at 50 bar, Fig. 3.5).
    pub width: f64,
    /// Land length d_rectangle [m] in the flow direction (reconstructed, 1 mm).
    pub length: f64,
    /// Dynamic viscosity mu [Pa.s] (the pump's, 0.0208).
    pub viscosity: f64,
}

impl DistributorLeakage {
    pub fn table_2_1() -> Self {
        Self { gap: 10e-6, width: 30e-3, length: 1e-3, viscosity: PistonLeakage::table_2_1().viscosity }
    }

    /// Leak conductance [m3/(s.Pa)].
    #[inline]
    pub fn conductance(&self) -> f64 {
        distributor_leak(self.gap, self.width, self.length, self.viscosity, 1.0)
    }

    /// Leak [m3/s] under the pressure drop dp [Pa] (3.4).
    #[inline]
    pub fn leak(&self, dp: f64) -> f64 {
        distributor_leak(self.gap, self.width, self.length, self.viscosity, dp)
    }

    /// Volumetric efficiency 1 - Q_leak/Q for the flow Q [m3/s] through the distributor
    /// under dp [Pa] (Fig. 3.5).
    #[inline]
    pub fn volumetric_efficiency(&self, flow: f64, dp: f64) -> f64 {
        1.0 - self.leak(dp) / flow
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OMEGA: f64 = 3000.0 * 2.0 * PI / 60.0; // Table 2.1
    const EMAX: f64 = 0.05e-2;

    #[test]
    fn leak_is_the_annular_law_with_the_worst_case_factor() {
        let l = PistonLeakage::table_2_1();
        let (x, dp) = (0.2e-3, 30e5);
        let length = l.passage_length(x);
        let concentric = PI * 2.5e-3 * 1e-15 / (6.0 * 0.0208 * length) * dp;
        assert!((l.leakage(x, dp) / concentric - 2.5).abs() < 1e-12); // (3.3)
        let centred = PistonLeakage { eccentricity_ratio: 0.0, ..l.clone() };
        assert!((centred.leakage(x, dp) / concentric - 1.0).abs() < 1e-12);
        assert_eq!(l.leakage(x, -dp), -l.leakage(x, dp));
        assert_eq!(l.leakage(x, 0.0), 0.0);
    }

    #[test]
    fn tip_length_is_the_cap_and_lies_where_fig_3_3_puts_the_knee() {
        let l = PistonLeakage::table_2_1();
        // Cap height of a 6 mm sphere on a 2.5 mm radius: 6 - sqrt(36 - 6.25) mm.
        assert!((l.tip_length - (6.0 - 29.75f64.sqrt()) * 1e-3).abs() < 1e-15);
        // Fig. 3.3 orders the knee -Emax + ltip between x_p = 0 and x_p = Emax/2.
        let knee = -EMAX + l.tip_length;
        assert!(knee > 0.0 && knee < EMAX / 2.0, "knee at {knee}");
    }

    #[test]
    fn passage_length_is_constant_then_shrinks_linearly_and_is_continuous() {
        let l = PistonLeakage::table_2_1();
        let (lp, ltip) = (l.piston_length, l.tip_length);
        let knee = -EMAX + ltip;
        // Constant lp - ltip from fully inside up to the knee (points 1 to 4 of Fig. 3.3).
        for x in [-EMAX, -EMAX / 2.0, 0.0, knee] {
            assert!((l.passage_length(x) - (lp - ltip)).abs() < 1e-15, "x={x}");
            assert_eq!(l.passage_length_slope(x), 0.0);
        }
        // Then lp - lp_out with lp_out = x_p + Emax (points 5, 6), slope -1.
        for x in [knee + 1e-6, EMAX / 2.0, EMAX] {
            assert!((l.passage_length(x) - (lp - (x + EMAX))).abs() < 1e-15, "x={x}");
            assert_eq!(l.passage_length_slope(x), -1.0);
        }
        assert!((l.passage_length(EMAX) - 1.7e-3).abs() < 1e-15); // lp - 2*Emax
        // Continuity at the knee, monotonic decrease over the stroke.
        let d = 1e-12;
        assert!((l.passage_length(knee + d) - l.passage_length(knee - d)).abs() < 2e-12);
        let mut last = f64::INFINITY;
        for i in 0..=200 {
            let x = -EMAX + 2.0 * EMAX * i as f64 / 200.0;
            let length = l.passage_length(x);
            assert!(length <= last && length >= 1.7e-3 - 1e-15);
            last = length;
        }
    }

    #[test]
    fn passage_length_never_falls_below_its_minimum() {
        // A short piston (1.2 mm) would run out of its slot at x_p = 0.7 mm: the minimum holds.
        let l = PistonLeakage { piston_length: 1.2e-3, ..PistonLeakage::table_2_1() };
        let x_clamp = l.piston_length - EMAX - l.min_passage_length;
        assert_eq!(l.passage_length(x_clamp + 1e-4), l.min_passage_length);
        assert_eq!(l.passage_length(1.0), l.min_passage_length);
        assert_eq!(l.passage_length_slope(x_clamp + 1e-4), 0.0);
        assert!((l.passage_length(x_clamp - 1e-9) - l.min_passage_length - 1e-9).abs() < 1e-15);
        assert!(l.leakage(1.0, 1e7).is_finite());
    }

    #[test]
    fn partials_match_central_differences() {
        let l = PistonLeakage::table_2_1();
        let knee = -EMAX + l.tip_length;
        // Away from the knee (the slope jumps there): both branches and beyond the stroke.
        for x in [-EMAX, -0.2e-3, knee - 1e-5, knee + 1e-5, 0.3e-3, EMAX, 0.6e-3] {
            for dp in [-3e5, 1e5, 50e5] {
                let o = l.leakage_partials(x, dp);
                assert_eq!(o.flow, l.leakage(x, dp));
                let hp = 1e-3 * dp.abs();
                let fd_p = (l.leakage(x, dp + hp) - l.leakage(x, dp - hp)) / (2.0 * hp);
                assert!((o.d_dp - fd_p).abs() <= 1e-9 * fd_p.abs(), "x={x} dp={dp}");
                let hx = 1e-7;
                let fd_x = (l.leakage(x + hx, dp) - l.leakage(x - hx, dp)) / (2.0 * hx);
                assert!((o.d_xp - fd_x).abs() <= 1e-6 * o.flow.abs() / 1e-3, "x={x} dp={dp}: {} vs {fd_x}", o.d_xp);
            }
        }
        // On the shrinking branch d/dx_p = Q/L_pass > 0 (the leak grows as the piston leaves).
        let o = l.leakage_partials(0.3e-3, 50e5);
        assert!(o.d_xp > 0.0 && (o.d_xp - o.flow / l.passage_length(0.3e-3)).abs() < 1e-18);
    }

    #[test]
    fn mean_conductance_matches_a_fine_midpoint_rule() {
        for l in [PistonLeakage::table_2_1(), PistonLeakage { piston_length: 1.2e-3, ..PistonLeakage::table_2_1() }] {
            for e in [EMAX, 0.3 * EMAX, -0.8 * EMAX] {
                let n = 200_000;
                let mid: f64 =
                    (0..n).map(|i| l.conductance(-e.abs() * (PI * (i as f64 + 0.5) / n as f64).cos())).sum::<f64>()
                        / n as f64;
                assert!((l.mean_conductance(e) / mid - 1.0).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn viscosity_follows_from_80_percent_at_10_um_and_50_bar() {
        // Fig. 3.4 with E = Emax, 3000 rpm, intake at the case pressure:
        // 1 - eta = <G>*p_out/(4*Sp*E*f) = 0.2 fixes mu (module doc).
        let unit = PistonLeakage { viscosity: 1.0, ..PistonLeakage::table_2_1() };
        let f = OMEGA / (2.0 * PI);
        let mu = unit.mean_conductance(EMAX) * 50e5 / (4.0 * unit.piston_area() * EMAX * f * 0.2);
        let l_eff = 1.0 / (unit.mean_conductance(EMAX) / unit.conductance_length());
        assert!((l_eff - 2.0013e-3).abs() < 1e-7, "harmonic mean passage length {l_eff}");
        assert!((mu * l_eff - 4.17e-5).abs() < 0.01e-5, "mu*L = {}", mu * l_eff);
        // The default is this value rounded to three digits.
        assert!((PistonLeakage::table_2_1().viscosity / mu - 1.0).abs() < 1e-3, "mu = {mu}");
    }

    #[test]
    fn volumetric_efficiency_reproduces_fig_3_4() {
        let l = PistonLeakage::table_2_1();
        // The calibration point: only the rounding of mu (0.1 %) separates it from 80 %.
        let eta10 = l.volumetric_efficiency(20, EMAX, OMEGA, 50e5, 0.0);
        assert!((eta10 - 0.80).abs() < 0.002, "{eta10}");
        // The check: "about 90 %" at 8 um. The figure's grid is 10 %, a reading is good to about
        // 2 points; the cube law predicts 89.8 %.
        let l8 = PistonLeakage { clearance: 8e-6, ..l.clone() };
        let eta8 = l8.volumetric_efficiency(20, EMAX, OMEGA, 50e5, 0.0);
        assert!((eta8 - 0.90).abs() < 0.02, "{eta8}");
        // The literal "1 bar" intake read as gauge moves eta by well under a point.
        let eta_1bar = l.volumetric_efficiency(20, EMAX, OMEGA, 50e5, 1e5);
        assert!(eta_1bar < eta10 && eta10 - eta_1bar < 0.005);
        // The number of pistons cancels.
        assert!((l.volumetric_efficiency(10, EMAX, OMEGA, 50e5, 0.0) - eta10).abs() < 1e-14);
        // The loss is linear in the output pressure (Fig. 3.4 right): twice at 100 bar.
        let eta100 = l.volumetric_efficiency(20, EMAX, OMEGA, 100e5, 0.0);
        assert!(((1.0 - eta100) / (1.0 - eta10) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn efficiency_loss_scales_with_the_cube_of_the_clearance() {
        let base = PistonLeakage::table_2_1();
        let loss = |cl: f64| {
            1.0 - PistonLeakage { clearance: cl, ..base.clone() }.volumetric_efficiency(20, EMAX, OMEGA, 50e5, 0.0)
        };
        for (a, b) in [(4e-6, 8e-6), (8e-6, 10e-6), (10e-6, 12e-6)] {
            assert!((loss(b) / loss(a) - (b / a).powi(3)).abs() < 1e-12 * (b / a).powi(3));
        }
    }

    #[test]
    fn distributor_leak_is_plane_poiseuille_and_gives_97_percent_at_50_bar() {
        assert!(
            (distributor_leak(1e-5, 2e-2, 1e-3, 0.02, 1e6) - 2e-2 * 1e-15 / (12.0 * 0.02 * 1e-3) * 1e6).abs() < 1e-20
        );
        // Doubling the gap multiplies the leak by 8, doubling the length halves it.
        let q = distributor_leak(1e-5, 2e-2, 1e-3, 0.02, 1e6);
        assert!((distributor_leak(2e-5, 2e-2, 1e-3, 0.02, 1e6) / q - 8.0).abs() < 1e-12);
        assert!((distributor_leak(1e-5, 2e-2, 2e-3, 0.02, 1e6) / q - 0.5).abs() < 1e-12);
        // Fig. 3.5: about 97 % at 50 bar for the Table 2.1 pump flow at Emax (2.9). The figure's
        // axis has a 1 % grid over 93..100 %: a reading is good to about half a point.
        let d = DistributorLeakage::table_2_1();
        let q_pump = 2.0 * 20.0 * 0.197e-4 * EMAX * 50.0;
        let eta50 = d.volumetric_efficiency(q_pump, 50e5);
        assert!((eta50 - 0.97).abs() < 0.005, "{eta50}");
        // And it falls linearly with dp, to about 94 % at 100 bar (the figure's end point).
        let eta100 = d.volumetric_efficiency(q_pump, 100e5);
        assert!(((1.0 - eta100) / (1.0 - eta50) - 2.0).abs() < 1e-12);
        // Negligible beside the pump's own leak at the same point (3.2.3).
        let pump = PistonLeakage::table_2_1();
        assert!(1.0 - eta50 < 0.2 * (1.0 - pump.volumetric_efficiency(20, EMAX, OMEGA, 50e5, 0.0)));
    }
}

//! The gas-charged accumulator Rp, the pump's supply reservoir and the energy store of the
//! storage mode (thesis chapter 4, known from the summary and the captions of Fig. 4.8-4.11
//! and 4.18: reconstructed).
//!
//! A gas volume V0 at the precharge pressure p0 when the accumulator holds no fluid; with a
//! fluid volume Vf the gas is compressed polytropically, (p + p_atm)*(V0 - Vf)^n =
//! (p0 + p_atm)*V0^n (absolute pressures in the gas law, gauge pressures everywhere else).
//! n = 1 is isothermal (slow charging), n = 1.4 adiabatic (fast charging of nitrogen).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Accumulator {
    /// Precharge pressure p0 [Pa, gauge], the pressure of the empty accumulator.
    pub precharge_pressure: f64,
    /// Gas volume V0 [m3] at the precharge pressure.
    pub gas_volume: f64,
    /// Polytropic exponent n of the gas.
    pub polytropic_exponent: f64,
    /// Pressure [Pa, gauge] at the start; it sets the initial fluid volume.
    pub initial_pressure: f64,
}

impl Accumulator {
    /// Reconstructed defaults: the pump's supply of Table 2.1 (Prp = 1 MPa) from a small
    /// accumulator, precharged to half of it, that holds about 35 cm3 at the start.
    pub fn table_2_1() -> Self {
        Self { precharge_pressure: 5e5, gas_volume: 100e-6, polytropic_exponent: 1.4, initial_pressure: 1e6 }
    }

    /// Gauge pressure [Pa] at the fluid volume `vf` [m3].
    #[inline]
    pub fn pressure(&self, vf: f64, atmospheric_pressure: f64) -> f64 {
        let gas = (self.gas_volume - vf).max(1e-3 * self.gas_volume);
        (self.precharge_pressure + atmospheric_pressure) * (self.gas_volume / gas).powf(self.polytropic_exponent)
            - atmospheric_pressure
    }

    /// The fluid volume [m3] at the gauge pressure `p`: the inverse of [`Accumulator::pressure`].
    pub fn fluid_volume(&self, p: f64, atmospheric_pressure: f64) -> f64 {
        let ratio = (self.precharge_pressure + atmospheric_pressure) / (p + atmospheric_pressure);
        self.gas_volume * (1.0 - ratio.powf(1.0 / self.polytropic_exponent))
    }

    /// The energy [J] the fluid has stored in the gas from the fluid volume `from` to `to`:
    /// the integral of the gauge pressure over the fluid volume (the atmosphere's share is
    /// given back by the reservoir the fluid comes from).
    pub fn stored_energy(&self, from: f64, to: f64, atmospheric_pressure: f64) -> f64 {
        let (p0, v0, n) = (self.precharge_pressure + atmospheric_pressure, self.gas_volume, self.polytropic_exponent);
        // Antiderivative of (p0*(v0/(v0 - v))^n - p_atm) dv.
        let primitive = |v: f64| {
            let gas = v0 - v;
            let absolute = if (n - 1.0).abs() < 1e-12 {
                -p0 * v0 * gas.ln()
            } else {
                p0 * v0.powf(n) * gas.powf(1.0 - n) / (n - 1.0)
            };
            absolute - atmospheric_pressure * v
        };
        primitive(to) - primitive(from)
    }

    /// What its parameters' rows cannot check alone (the rows of `params.rs` check each value).
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !(self.initial_pressure >= self.precharge_pressure && self.initial_pressure.is_finite()) {
            out.push(format!(
                "pump.supply_pressure ({} Pa), the accumulator's initial pressure, must not be below accumulator.precharge_pressure ({} Pa): the accumulator would hold less than no fluid",
                self.initial_pressure, self.precharge_pressure
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P_ATM: f64 = 101_325.0;

    #[test]
    fn the_polytropic_law_holds_and_inverts() {
        let a = Accumulator::table_2_1();
        let vf = a.fluid_volume(a.initial_pressure, P_ATM);
        assert!((a.pressure(vf, P_ATM) - a.initial_pressure).abs() < 1e-6);
        // (p + p_atm)*(V0 - Vf)^n is the same at two fluid volumes.
        let invariant = |v: f64| (a.pressure(v, P_ATM) + P_ATM) * (a.gas_volume - v).powf(a.polytropic_exponent);
        assert!((invariant(0.0) / invariant(60e-6) - 1.0).abs() < 1e-12);
        assert_eq!(a.pressure(0.0, P_ATM), a.precharge_pressure);
        // Table 2.1's 10 bar from a 100 cm3 accumulator precharged to 5 bar: about 35 cm3.
        assert!((vf - 35e-6).abs() < 1e-6, "{vf}");
    }

    #[test]
    fn stored_energy_is_the_integral_of_the_pressure() {
        for n in [1.0, 1.4] {
            let a = Accumulator { polytropic_exponent: n, ..Accumulator::table_2_1() };
            let (from, to) = (20e-6, 50e-6);
            let steps = 10_000;
            let dv = (to - from) / steps as f64;
            let numeric: f64 = (0..steps).map(|i| a.pressure(from + (i as f64 + 0.5) * dv, P_ATM) * dv).sum();
            let exact = a.stored_energy(from, to, P_ATM);
            assert!((exact / numeric - 1.0).abs() < 1e-7, "n={n}: {exact} vs {numeric}");
            assert!((a.stored_energy(to, from, P_ATM) + exact).abs() < 1e-12);
        }
    }

    #[test]
    fn an_initial_pressure_below_the_precharge_is_refused() {
        let a = Accumulator { initial_pressure: 1e5, ..Accumulator::table_2_1() };
        assert!(a.problems().join(" ").contains("precharge"));
        assert!(Accumulator::table_2_1().problems().is_empty());
    }
}

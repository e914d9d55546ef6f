//! The pump lines muPA, muPB (reconstructed): chambers of `pump.line_volume` between the pump
//! and the distributor, their liquid beyond h(0) times their volumes the states, as the
//! cylinder chambers'. The dynamic distributor's moving part sweeps volume from one to the
//! other.

use crate::model::fluid::Fluid;
use crate::model::params::Parameters;
use crate::model::state::Layout;

/// Volumes of the pump lines A and B [m3] at the state `x`: the distributor's moving part
/// takes D*s from A and gives it to B at its displacement s
/// ([`crate::model::distributor::dynamic::PassiveDistributor::volume_rate`]).
pub fn line_volumes(p: &Parameters, layout: Layout, x: &[f64]) -> (f64, f64) {
    let v0 = p.pistons.line_volume;
    if !layout.dynamic_distributor {
        return (v0, v0);
    }
    let swept = p.distributor.actuator().displacement * x[Layout::SPOOL];
    (v0 - swept, v0 + swept)
}

/// Gauge pressures [Pa] of the pump lines A and B at the state `x` (layouts with lines):
/// their liquid over their volumes through the cavitation law (`Fluid::pressure_of_excess`).
#[inline]
pub fn line_pressures(p: &Parameters, layout: Layout, x: &[f64]) -> (f64, f64) {
    let (va, vb) = line_volumes(p, layout, x);
    let fluid = &p.fluid;
    (fluid.pressure_of_excess(x[layout.line_a()] / va).0, fluid.pressure_of_excess(x[layout.line_b()] / vb).0)
}

/// The lines' states holding them at the pressures `p_a`, `p_b` at the state `x`: the
/// inverse of [`line_pressures`].
pub fn line_states(p: &Parameters, layout: Layout, x: &[f64], p_a: f64, p_b: f64) -> (f64, f64) {
    let (va, vb) = line_volumes(p, layout, x);
    (va * p.fluid.excess_content(p_a), vb * p.fluid.excess_content(p_b))
}

/// Writes the rates of the lines' states: the inflows `into` less h(0) times the rates at
/// which their volumes grow.
#[inline]
pub fn write_rates(
    fluid: &Fluid,
    layout: Layout,
    (into_a, into_b): (f64, f64),
    (rate_a, rate_b): (f64, f64),
    dx: &mut [f64],
) {
    let h0 = fluid.atmospheric_content();
    dx[layout.line_a()] = into_a - h0 * rate_a;
    dx[layout.line_b()] = into_b - h0 * rate_b;
}

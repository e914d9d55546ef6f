//! The cylinder's own ways to Ratm, applied in one place for every form of the circuit: each
//! chamber's relief valve (reconstructed) and the vent orifice (2.41) of the chamber the pump
//! does not feed (`cylinder.rs` holds both laws).

use super::ports::{Circuit, Flows, IDEAL_SWITCH_BAND};
use crate::model::cylinder::Cylinder;
use crate::model::fluid::Fluid;

/// Open fractions of the vents (2.41) of chambers A and B at the eccentricity `e`, in the
/// ideal form: the chamber the pump does not feed vents, A for E > 0 and B for E < 0, fully
/// beyond 1 % of Emax ([`IDEAL_SWITCH_BAND`]) and in proportion below (reconstructed: the
/// ideal switch at exactly E = 0 would move a loaded chamber's vent across in no time, and
/// no Newton iteration converges across that jump).
#[inline]
pub fn vent_openings(e: f64, e_max: f64) -> (f64, f64) {
    let s = (e / (IDEAL_SWITCH_BAND * e_max)).clamp(-1.0, 1.0);
    (s.max(0.0), (-s).max(0.0))
}

/// The relief valves of both chambers, at their pressures `p_a`, `p_b`, in every form and mode.
#[inline]
pub fn reliefs(cylinder: &Cylinder, (p_a, p_b): (f64, f64), flows: &mut Flows) {
    for (pressure, from_a) in [(p_a, true), (p_b, false)] {
        let q = cylinder.relief_flow(pressure).0;
        if q > 0.0 {
            flows.to_atmosphere(from_a, q, pressure);
        }
    }
}

/// The vents (2.41) of both chambers, open by the fractions `(open_a, open_b)`.
#[inline]
pub fn vents(
    cylinder: &Cylinder,
    fluid: &Fluid,
    (p_a, p_b): (f64, f64),
    (open_a, open_b): (f64, f64),
    flows: &mut Flows,
) {
    for (open, pressure, from_a) in [(open_a, p_a, true), (open_b, p_b, false)] {
        if open > 0.0 {
            flows.to_atmosphere(from_a, open * cylinder.vent_flow(fluid, pressure), pressure);
        }
    }
}

/// Partial derivatives of the net flows into the chambers q_A, q_B: d q_A/d p_A,
/// d q_B/d p_B, d q_A/d E, d q_B/d E.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlowPartials {
    pub dqa_dpa: f64,
    pub dqb_dpb: f64,
    pub dqa_de: f64,
    pub dqb_de: f64,
}

/// The [`FlowPartials`] of what [`reliefs`] and [`vents`] take from the chambers in the ideal
/// form, at the eccentricity `e` and the chambers' pressures: the vents act in normal mode
/// only, opened with |E| over the switch band ([`vent_openings`]); the relief valves always.
#[inline]
pub fn partials(c: &Circuit, e: f64, (p_a, p_b): (f64, f64)) -> FlowPartials {
    let (cylinder, fluid, e_max) = (&c.params.cylinder, &c.params.fluid, c.params.carriage.e_max);
    let mut d = FlowPartials::default();
    if !c.storage {
        let (open_a, open_b) = vent_openings(e, e_max);
        let band = IDEAL_SWITCH_BAND * e_max;
        let inside = e.abs() < band;
        let (vent_a, dvent_a) = cylinder.vent_flow_partials(fluid, p_a);
        let (vent_b, dvent_b) = cylinder.vent_flow_partials(fluid, p_b);
        d.dqa_dpa -= open_a * dvent_a;
        d.dqb_dpb -= open_b * dvent_b;
        if inside && e > 0.0 {
            d.dqa_de -= vent_a / band;
        } else if inside && e < 0.0 {
            d.dqb_de += vent_b / band;
        }
    }
    d.dqa_dpa -= cylinder.relief_flow(p_a).1;
    d.dqb_dpb -= cylinder.relief_flow(p_b).1;
    d
}

//! The distributors in the detailed circuit (`distributor/dynamic.rs` holds the passive
//! distributor's laws): between the pump lines, Rp, Ratm and the cylinder chambers, the
//! passive distributor (its own motion, or the ideal switch by sign(E) as its orifices at
//! full stroke) and in storage the active one; the gap leak between the lines (3.4).

use crate::model::circuit::ports::{Circuit, IDEAL_SWITCH_BAND, Ports};
use crate::model::state::{E, Layout};

/// The distributors at the state `x`, the lines at `ev.side_a`, `ev.side_b` and the
/// cylinder chambers at `ev.p_a`, `ev.p_b`: adds their flows to the lines' inflows `into` and
/// to `ev`, and with `dx` writes the rates of the dynamic distributor's states. Returns the
/// rates at which the lines' volumes grow (the moving part's swept volume).
pub fn connect(c: &Circuit, x: &[f64], into: &mut (f64, f64), dx: Option<&mut [f64]>, ev: &mut Ports) -> (f64, f64) {
    let p = c.params;
    let layout = c.context.layout;
    let d = &p.distributor;
    let e = x[E];
    let (line_a, line_b) = (ev.side_a, ev.side_b);
    // The distributor's displacement: its state, or sign(E) regularised.
    let switch = (e / (IDEAL_SWITCH_BAND * p.carriage.e_max)).clamp(-1.0, 1.0);
    let (s, v) =
        if layout.dynamic_distributor { (x[Layout::SPOOL], x[Layout::SPOOL_RATE]) } else { (switch * d.stroke(), 0.0) };
    ev.distributor_position = if c.storage && !layout.dynamic_distributor { 0.0 } else { d.position(s) };
    if c.storage {
        active(c, e, switch, into, ev);
    } else {
        passive(c, s, into, ev);
    }
    // The distributor's gap leak (3.4) from the higher line to the lower.
    let leak = c.context.distributor_leak * (line_a - line_b);
    into.0 -= leak;
    into.1 += leak;
    ev.flows.dissipated_power += leak * (line_a - line_b);
    if !layout.dynamic_distributor {
        return (0.0, 0.0);
    }
    let a = d.actuator();
    // Bypassed in storage, the butterfly is held (`detailed/mod.rs`, "Storage").
    let lock = if c.storage { d.storage_lock_damping() } else { 0.0 };
    ev.flows.dissipated_power += (a.damping + lock) * v * v + a.stop.dissipated_power(s, v, -a.stroke, a.stroke);
    if let Some(dx) = dx {
        dx[Layout::SPOOL] = v;
        dx[Layout::SPOOL_RATE] = d.acceleration(s, v, line_a, line_b) - lock * v / a.inertia;
    }
    d.volume_rate(v)
}

/// The active distributor in storage: the intake line to Ratm, the delivery line to Rp
/// (E > 0: A takes in), through two orifices of the passive distributor's full area opened
/// with |E| over the switch band (`switch`).
fn active(c: &Circuit, e: f64, switch: f64, into: &mut (f64, f64), ev: &mut Ports) {
    let (d, fluid) = (&c.params.distributor, &c.params.fluid);
    let area = d.full_area.rp_to_pump_a * switch.abs();
    let cd = d.discharge_coefficient;
    let (intake, delivery) = if e >= 0.0 { (ev.side_a, ev.side_b) } else { (ev.side_b, ev.side_a) };
    let from_atm = fluid.orifice_flow(cd, area, -intake);
    let to_rp = fluid.orifice_flow(cd, area, delivery - c.rp_pressure);
    if e >= 0.0 {
        into.0 += from_atm;
        into.1 -= to_rp;
    } else {
        into.1 += from_atm;
        into.0 -= to_rp;
    }
    ev.flows.reservoir_rate -= from_atm;
    ev.flows.accumulator_rate += to_rp;
    ev.flows.dissipated_power += from_atm * (0.0 - intake) + to_rp * (delivery - c.rp_pressure);
}

/// The passive distributor's six orifices at its displacement `s`; the chamber not fed
/// returns to Ratm through the cylinder's vent (2.41) after the distributor's return orifice
/// (`docs/model.md`, "The vent in the detailed models").
fn passive(c: &Circuit, s: f64, into: &mut (f64, f64), ev: &mut Ports) {
    let (line_a, line_b, p_a, p_b, rp) = (ev.side_a, ev.side_b, ev.p_a, ev.p_b, c.rp_pressure);
    let cylinder = &c.params.cylinder;
    let vent = cylinder.vent_discharge_coefficient * cylinder.vent_area();
    let f = c.params.distributor.flows(&c.params.fluid, s, line_a, line_b, rp, p_a, p_b, vent);
    into.0 += f.into_pump_a;
    into.1 += f.into_pump_b;
    ev.flows.q_a = f.into_cylinder_a;
    ev.flows.q_b = f.into_cylinder_b;
    ev.flows.accumulator_rate = f.into_rp;
    ev.flows.reservoir_rate = f.into_atm;
    // What the orifices take: the pressure times the flow into them, summed.
    ev.flows.dissipated_power -= line_a * f.into_pump_a
        + line_b * f.into_pump_b
        + rp * f.into_rp
        + p_a * f.into_cylinder_a
        + p_b * f.into_cylinder_b;
}

//! The ideal form, the thesis' Simulink model (section 2.4): the averaged pump (2.9), a flow
//! source, through the ideal distributors. Its flow vanishes at E = 0 and a pump side *is*
//! the node it is switched to, so this form has no lines and keeps the thesis' exact switch
//! by sign(E); the chamber not fed vents through (2.41).

use super::drains::{self, FlowPartials};
use super::ports::{Circuit, Flows, Ports};
use crate::model::distributor::ideal::Connection;
use crate::model::state::{E, cylinder_pressures};

/// The ideal form's flows at one state, what the averaged equations need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ideal {
    pub flows: Flows,
    /// What the passive distributor (behind the active one) connects to the cylinder.
    pub connection: Connection,
    /// Flow the pump delivers, |2*N*Sp*E*f| (2.9) [m3/s].
    pub pump_flow: f64,
    /// |Q|*p_fed [W]: zero in storage mode, where the pump delivers into Rp.
    pub delivered_power: f64,
}

/// The pump, the distributors, the vents and the relief valves at the eccentricity `e`,
/// with the cylinder chambers at `p_a`, `p_b`.
#[inline]
pub fn flows(c: &Circuit, e: f64, p_a: f64, p_b: f64) -> Ideal {
    let p = c.params;
    let pump_flow = p.pump.flow(e).abs();
    let mut flows = Flows::default();
    drains::reliefs(&p.cylinder, (p_a, p_b), &mut flows);
    if c.storage {
        // Storage (ST = +1): the active distributor holds the cylinder; the pump draws
        // from Ratm and delivers into Rp.
        flows.accumulator_rate = pump_flow;
        flows.reservoir_rate -= pump_flow;
        return Ideal { flows, connection: Connection::Closed, pump_flow, delivered_power: 0.0 };
    }
    // Normal (ST = -1): Rp -> pump -> the chamber the passive distributor feeds, the
    // other one vents to Ratm (2.41).
    let vents = drains::vent_openings(e, p.carriage.e_max);
    drains::vents(&p.cylinder, &p.fluid, (p_a, p_b), vents, &mut flows);
    let connection = Connection::from_eccentricity(e);
    let fed_pressure = match connection {
        Connection::FeedA => {
            flows.q_a += pump_flow;
            p_a
        }
        Connection::FeedB => {
            flows.q_b += pump_flow;
            p_b
        }
        Connection::Closed => 0.0,
    };
    flows.accumulator_rate = -pump_flow;
    Ideal { flows, connection, pump_flow, delivered_power: pump_flow * fed_pressure }
}

/// The partial derivatives of the flows into the chambers of [`flows`]: the pump's d|Q|/dE
/// into the fed chamber (2.9), and what the vents and the relief valves take.
#[inline]
pub fn flow_partials(c: &Circuit, e: f64, p_a: f64, p_b: f64) -> FlowPartials {
    let (mut dqa_de, mut dqb_de) = (0.0, 0.0);
    if !c.storage {
        let dflow_de = c.params.pump.flow(1.0) * e.signum();
        match Connection::from_eccentricity(e) {
            Connection::FeedA => dqa_de = dflow_de,
            Connection::FeedB => dqb_de = dflow_de,
            Connection::Closed => {}
        }
    }
    let mut d = drains::partials(c, e, (p_a, p_b));
    d.dqa_de += dqa_de;
    d.dqb_de += dqb_de;
    d
}

/// The ideal form at the state `x` with the pump sides' pressures and powers, for the
/// outputs; with `friction`, the piston friction of the averaged pump.
pub fn evaluate(c: &Circuit, x: &[f64], friction: bool) -> Ports {
    let e = x[E];
    let (p_a, p_b) = cylinder_pressures(c.params, x);
    let ideal = flows(c, e, p_a, p_b);
    let (side_a, side_b) = side_pressures(c, e, p_a, p_b);
    Ports {
        p_a,
        p_b,
        flows: ideal.flows,
        pump_flow: ideal.pump_flow,
        side_a,
        side_b,
        // The averaged flow source (2.9), from side A to side B for E > 0.
        shaft_power: c.params.pump.flow(e) * (side_b - side_a),
        distributor_position: ideal.connection.position(),
        friction_power: if friction { averaged_pump_friction(c, e, side_a, side_b) } else { 0.0 },
        ..Ports::default()
    }
}

/// The nodes a pump side can be switched to by the ideal distributors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Node {
    Rp,
    Atm,
    CylinderA,
    CylinderB,
}

/// Pressures of the pump's sides A and B under the ideal distributors, with the cylinder
/// chambers at `p_a`, `p_b`: each side is the node that the sign of E switches it to.
#[inline]
pub fn side_pressures(c: &Circuit, e: f64, p_a: f64, p_b: f64) -> (f64, f64) {
    let (a, b) = match (Connection::from_eccentricity(e), c.storage) {
        (Connection::FeedB, false) => (Node::Rp, Node::CylinderB),
        (Connection::FeedA, false) => (Node::CylinderA, Node::Rp),
        (Connection::Closed, false) => (Node::Rp, Node::Rp),
        (Connection::FeedB, true) => (Node::Atm, Node::Rp),
        (Connection::FeedA, true) => (Node::Rp, Node::Atm),
        (Connection::Closed, true) => (Node::Atm, Node::Atm),
    };
    let pressure = |node: Node| match node {
        Node::Rp => c.rp_pressure,
        Node::Atm => 0.0,
        Node::CylinderA => p_a,
        Node::CylinderB => p_b,
    };
    (pressure(a), pressure(b))
}

/// Piston-rotor friction of the averaged pump [W]: the reduced law of chapter 3
/// (`pump/friction.rs`) at the pressures of the delivery and the intake side.
#[inline]
pub fn averaged_pump_friction(c: &Circuit, e: f64, side_a: f64, side_b: f64) -> f64 {
    let (delivery, intake) = if e > 0.0 {
        (side_b, side_a)
    } else if e < 0.0 {
        (side_a, side_b)
    } else {
        return 0.0;
    };
    let p = c.params;
    c.context.friction_law.mean_power(p.pump.pistons, e, p.pump.speed, delivery, intake)
}

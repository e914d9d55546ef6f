//! The power circuit in its detailed forms: the per-piston pump (`piston_pump.rs`) and/or
//! the dynamic passive distributor (`passive_distributor.rs`), between Rp, Ratm and the
//! cylinder. The averaged pump with the ideal distributor keeps its own, faster code in
//! `dynamics.rs`; this file is everything else.
//!
//! # Nodes
//! The pump has two sides, A and B (E > 0: takes in on A, delivers on B). Each side is a
//! line of volume `pump.line_volume` with its own pressure (muPA, muPB), and the passive
//! distributor's six orifices join the lines to Rp, Ratm and the cylinder chambers. The
//! distributor's position is its own state (dynamic) or follows sign(E) at once (ideal). The
//! ideal switch is regularised over |E| < 1 % of Emax (reconstructed): with pistons whose
//! ports stay open, a switch at exactly E = 0 would connect Rp to the cylinder through the
//! pump at the first rounding error of E, and no Newton iteration converges across that.
//! Only the averaged pump with the ideal distributor has no lines: its flow vanishes at
//! E = 0, a side *is* the node it is switched to, and that case keeps the thesis' exact
//! switch (`dynamics.rs`, the ideal nodes below for its outputs).
//!
//! # Storage (chapter 4, reconstructed)
//! The active distributor holds the cylinder and joins the pump's intake side to Ratm and its
//! delivery side to Rp through two orifices of the passive distributor's full area, opened
//! over the same 1 % of Emax; the passive distributor, bypassed, passes nothing. A dynamic
//! distributor's butterfly is held where it is: left free, the reversed line pressures (intake
//! at Ratm, delivery at Rp) would throw it across its stroke into the far stop at about
//! 300 rad/s, a slam the real valve, its chambers shut by the active distributor, does not
//! see, and one that no fixed-step Newton iteration gets through. The hold is a viscous lock
//! (`PassiveDistributor::storage_lock_damping`, 1 us time constant): under the 10 bar between
//! the lines the butterfly creeps at 0.63 rad/s towards the stop they push it to, and resumes
//! its own dynamics when the mode returns to normal (reconstructed: the thesis shows no
//! distributor motion in storage).
//!
//! # Rp
//! Rp's pressure enters the equations only here (the averaged pump is a flow source). It is
//! taken at the start of each internal step: its fluid volume is a quadrature, and it moves
//! by under 0.1 % per millisecond at the default sizes.

use super::distributor::Connection;
use super::dynamics::{Dynamics, state};
use super::params::PumpModel;
use super::piston_pump::port_flow;
use crate::solver::solve_increasing;
use serde::{Deserialize, Serialize};

/// Where the states of the detailed forms sit, after the eight of the averaged model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    /// Pistons with their own chamber pressure (0: the averaged pump).
    pub pistons: usize,
    pub dynamic_distributor: bool,
}

impl Layout {
    /// Displacement of the distributor's moving part [rad or m] and its rate (dynamic
    /// distributor only).
    pub const SPOOL: usize = state::COUNT;
    pub const SPOOL_RATE: usize = state::COUNT + 1;

    /// Whether the pump has its lines muPA, muPB (everything but the averaged model).
    pub fn has_lines(&self) -> bool {
        !self.is_averaged()
    }

    /// Index of pump line A's state, the liquid it holds beyond what its volume holds at
    /// atmospheric pressure, V*(h(p) - h(0)) [m3] as the cylinder chambers' (its pressure
    /// from [`line_pressures`]); line B follows.
    pub fn line_a(&self) -> usize {
        if self.dynamic_distributor { Self::SPOOL_RATE + 1 } else { state::COUNT }
    }

    pub fn line_b(&self) -> usize {
        self.line_a() + 1
    }

    pub fn of(p: &super::params::Parameters) -> Self {
        let pistons = if p.model.pump == PumpModel::Pistons { p.pump.pistons as usize } else { 0 };
        Self { pistons, dynamic_distributor: p.model.dynamic_distributor }
    }

    /// The averaged model (no state beyond the first eight).
    pub fn is_averaged(&self) -> bool {
        self.pistons == 0 && !self.dynamic_distributor
    }

    /// Index of the first piston's state: the liquid its chamber holds, as a volume at
    /// atmospheric density [m3] (its pressure follows from [`super::fluid::Fluid::pressure_of_content`]).
    pub fn first_piston(&self) -> usize {
        if self.has_lines() { self.line_b() + 1 } else { state::COUNT }
    }

    pub fn count(&self) -> usize {
        self.first_piston() + self.pistons
    }

    /// Whether the state at `i` is a liquid content rather than a pressure.
    pub fn is_content(&self, i: usize) -> bool {
        i >= self.first_piston() && self.pistons > 0
    }
}

/// What the detailed circuit computes at one state, for the derivatives, the quadratures
/// and the outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Evaluation {
    /// Gauge pressures of cylinder chambers A and B [Pa] (from their contents).
    pub p_a: f64,
    pub p_b: f64,
    /// Net flows into cylinder chambers A and B [m3/s].
    pub q_a: f64,
    pub q_b: f64,
    /// Flow the pump delivers into its delivery side [m3/s].
    pub pump_flow: f64,
    /// Pressures of the pump's sides A and B [Pa].
    pub side_a: f64,
    pub side_b: f64,
    /// Fluid volume rates of Rp and Ratm [m3/s].
    pub accumulator_rate: f64,
    pub reservoir_rate: f64,
    /// Hydraulic power the shaft puts into the fluid [W] (friction not included).
    pub shaft_power: f64,
    /// Power lost in the ports, the piston leaks, the distributor's orifices and the
    /// damping of its moving part, and the vent [W].
    pub dissipated_power: f64,
    /// Leak past the pistons into the case (Ratm) [m3/s].
    pub leakage: f64,
    /// Force of the pistons on the carriage along E [N] and the mass they add to it [kg].
    pub carriage_force: f64,
    pub added_mass: f64,
    /// Distributor position -1..1.
    pub distributor_position: f64,
    /// Piston-rotor friction power [W] (only when asked for: it costs a force balance per
    /// piston).
    pub friction_power: f64,
}

/// The nodes a pump side can be switched to by the ideal distributors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Node {
    Rp,
    Atm,
    CylinderA,
    CylinderB,
}

/// The ideal distributors' switch: which node each pump side is, by the sign of E.
fn ideal_nodes(e: f64, storage: bool) -> (Node, Node) {
    match (Connection::from_eccentricity(e), storage) {
        (Connection::FeedB, false) => (Node::Rp, Node::CylinderB),
        (Connection::FeedA, false) => (Node::CylinderA, Node::Rp),
        (Connection::Closed, false) => (Node::Rp, Node::Rp),
        (Connection::FeedB, true) => (Node::Atm, Node::Rp),
        (Connection::FeedA, true) => (Node::Rp, Node::Atm),
        (Connection::Closed, true) => (Node::Atm, Node::Atm),
    }
}

impl Dynamics<'_> {
    /// Pressures of the pump's sides A and B under the ideal distributors.
    #[inline]
    pub fn ideal_side_pressures(&self, x: &[f64]) -> (f64, f64) {
        let (p_a, p_b) = self.cylinder_pressures(x);
        self.ideal_side_pressures_at(x, p_a, p_b)
    }

    /// The same with the cylinder pressures `p_a`, `p_b` of `x` given.
    #[inline]
    pub fn ideal_side_pressures_at(&self, x: &[f64], p_a: f64, p_b: f64) -> (f64, f64) {
        let (a, b) = ideal_nodes(x[state::E], self.inputs.storage_active);
        (self.node_pressure(a, p_a, p_b), self.node_pressure(b, p_a, p_b))
    }

    /// Piston-rotor friction of the averaged pump [W]: the reduced law of chapter 3
    /// (`piston_friction.rs`) at the pressures of the delivery and the intake side.
    #[inline]
    pub fn averaged_friction(&self, e: f64, side_a: f64, side_b: f64) -> f64 {
        let (delivery, intake) = if e > 0.0 {
            (side_b, side_a)
        } else if e < 0.0 {
            (side_a, side_b)
        } else {
            return 0.0;
        };
        let p = self.params;
        self.context.friction_law.mean_power(p.pump.pistons, e, p.pump.speed, delivery, intake)
    }

    fn node_pressure(&self, node: Node, p_a: f64, p_b: f64) -> f64 {
        match node {
            Node::Rp => self.rp_pressure,
            Node::Atm => 0.0,
            Node::CylinderA => p_a,
            Node::CylinderB => p_b,
        }
    }

    /// The detailed circuit at (t, x). With `dx`, writes the rates of the piston, line and
    /// distributor states; with `friction`, evaluates the piston friction.
    pub fn evaluate(&self, t: f64, x: &[f64], mut dx: Option<&mut [f64]>, friction: bool) -> Evaluation {
        use state::*;
        let p = self.params;
        let layout = self.context.layout;
        let fluid = &p.fluid;
        let (e, e_dot) = (x[E], x[E_DOT]);
        let storage = self.inputs.storage_active;
        let mut ev = Evaluation::default();
        (ev.p_a, ev.p_b) = self.cylinder_pressures(x);
        let (p_a, p_b) = (ev.p_a, ev.p_b);

        // The pump's sides.
        let ideal = if layout.has_lines() { None } else { Some(ideal_nodes(e, storage)) };
        (ev.side_a, ev.side_b) = match ideal {
            Some((a, b)) => (self.node_pressure(a, p_a, p_b), self.node_pressure(b, p_a, p_b)),
            None => line_pressures(p, layout, x),
        };

        // The pump: flows into its sides.
        let (mut into_a, mut into_b) = (0.0, 0.0);
        if layout.pistons == 0 {
            // The averaged flow source (2.9), from side A to side B for E > 0.
            let q = p.pump.flow(e);
            (into_a, into_b) = (-q, q);
            ev.shaft_power = q * (ev.side_b - ev.side_a);
            if friction {
                ev.friction_power = self.averaged_friction(e, ev.side_a, ev.side_b);
            }
        } else {
            let omega = p.pump.speed;
            let (pistons, sp, e_max) = (&p.pistons, p.pump.piston_area, p.carriage.e_max);
            let leak_model = &self.context.leakage;
            let angle = (omega * t).rem_euclid(std::f64::consts::TAU);
            let (s0, c0) = angle.sin_cos();
            let first = layout.first_piston();
            let mut pressure_moment = 0.0;
            for (i, &(cp, sp_phase)) in self.context.phases.iter().enumerate() {
                // theta_i = omega*t + 2*pi*i/N by the angle-addition formulas.
                let (c, s) = (c0 * cp - s0 * sp_phase, s0 * cp + c0 * sp_phase);
                // The state is the liquid the chamber holds (see `Layout::first_piston`).
                let (volume, _) = pistons.chamber(sp, e_max, e, e_dot, omega, c, s);
                let pi = fluid.pressure_of_content(x[first + i] / volume);
                let (open_a, open_b) = pistons.openings(s);
                let q_in_a = port_flow(fluid, pistons, open_a, ev.side_a, pi);
                let q_in_b = port_flow(fluid, pistons, open_b, ev.side_b, pi);
                let stroke = -e * c;
                let leak = leak_model.leakage(stroke, pi);
                if let Some(dx) = dx.as_deref_mut() {
                    dx[first + i] = q_in_a + q_in_b - leak;
                }
                into_a -= q_in_a;
                into_b -= q_in_b;
                ev.leakage += leak;
                pressure_moment += pi * c;
                // The shaft turns the pistons: its part of dV/dt is Sp*E*omega*sin(theta).
                ev.shaft_power -= pi * sp * e * omega * s;
                ev.dissipated_power += q_in_a * (ev.side_a - pi) + q_in_b * (ev.side_b - pi) + leak * pi;
                if friction {
                    ev.friction_power += self.context.friction.friction_power_at((s, c), e, e_dot, omega, pi);
                }
            }
            let n = layout.pistons as f64;
            // (2.22), (2.48)-(2.49) summed over evenly spread pistons (piston_pump.rs).
            ev.carriage_force = -sp * pressure_moment + n * pistons.piston_mass * omega * omega * e;
            ev.added_mass = 0.5 * n * pistons.piston_mass;
        }
        ev.pump_flow = into_a.max(into_b).max(0.0);

        match ideal {
            Some((node_a, node_b)) => {
                ev.distributor_position = if storage { 0.0 } else { Connection::from_eccentricity(e).position() };
                for (node, q) in [(node_a, into_a), (node_b, into_b)] {
                    match node {
                        Node::Rp => ev.accumulator_rate += q,
                        Node::Atm => ev.reservoir_rate += q,
                        Node::CylinderA => ev.q_a += q,
                        Node::CylinderB => ev.q_b += q,
                    }
                }
                // The chamber the pump does not feed vents through (2.41), as in
                // `Dynamics::circuit`.
                if !storage {
                    let (open_a, open_b) = super::dynamics::vent_openings(e, p.carriage.e_max);
                    for (open, pressure, is_a) in [(open_a, p_a, true), (open_b, p_b, false)] {
                        if open > 0.0 {
                            let q = open * p.cylinder.vent_flow(fluid, pressure);
                            if is_a {
                                ev.q_a -= q
                            } else {
                                ev.q_b -= q
                            }
                            ev.reservoir_rate += q;
                            ev.dissipated_power += q * pressure;
                        }
                    }
                }
            }
            None => {
                let d = &p.distributor;
                let (line_a, line_b) = (ev.side_a, ev.side_b);
                // The distributor's displacement: its state, or sign(E) regularised.
                let switch = (e / (IDEAL_SWITCH_BAND * p.carriage.e_max)).clamp(-1.0, 1.0);
                let (s, v) = if layout.dynamic_distributor {
                    (x[Layout::SPOOL], x[Layout::SPOOL_RATE])
                } else {
                    (switch * d.stroke(), 0.0)
                };
                ev.distributor_position = if storage && !layout.dynamic_distributor { 0.0 } else { d.position(s) };
                if storage {
                    // The active distributor: intake line to Ratm, delivery line to Rp
                    // (E > 0: A takes in), opened with |E| over the band.
                    let area = d.full_area.rp_to_pump_a * switch.abs();
                    let cd = d.discharge_coefficient;
                    let (intake, delivery) = if e >= 0.0 { (line_a, line_b) } else { (line_b, line_a) };
                    let from_atm = fluid.orifice_flow(cd, area, -intake);
                    let to_rp = fluid.orifice_flow(cd, area, delivery - self.rp_pressure);
                    if e >= 0.0 {
                        into_a += from_atm;
                        into_b -= to_rp;
                    } else {
                        into_b += from_atm;
                        into_a -= to_rp;
                    }
                    ev.reservoir_rate -= from_atm;
                    ev.accumulator_rate += to_rp;
                    ev.dissipated_power += from_atm * (0.0 - intake) + to_rp * (delivery - self.rp_pressure);
                } else {
                    let f = d.flows(fluid, s, line_a, line_b, self.rp_pressure, p_a, p_b);
                    into_a += f.into_pump_a;
                    into_b += f.into_pump_b;
                    ev.q_a = f.into_cylinder_a;
                    ev.q_b = f.into_cylinder_b;
                    ev.accumulator_rate = f.into_rp;
                    ev.reservoir_rate = f.into_atm;
                    // What the orifices take: the pressure times the flow into them, summed.
                    ev.dissipated_power -= line_a * f.into_pump_a
                        + line_b * f.into_pump_b
                        + self.rp_pressure * f.into_rp
                        + p_a * f.into_cylinder_a
                        + p_b * f.into_cylinder_b;
                }
                // The distributor's gap leak (3.4) from the higher line to the lower.
                let leak = self.context.distributor_leak * (line_a - line_b);
                into_a -= leak;
                into_b += leak;
                ev.dissipated_power += leak * (line_a - line_b);
                let (mut rate_a, mut rate_b) = (0.0, 0.0);
                if layout.dynamic_distributor {
                    let a = d.actuator();
                    // Bypassed in storage, the butterfly is held (module doc, "Storage").
                    let lock = if storage { d.storage_lock_damping() } else { 0.0 };
                    ev.dissipated_power +=
                        (a.damping + lock) * v * v + a.stop.dissipated_power(s, v, -a.stroke, a.stroke);
                    (rate_a, rate_b) = d.volume_rate(v);
                    if let Some(dx) = dx.as_deref_mut() {
                        dx[Layout::SPOOL] = v;
                        dx[Layout::SPOOL_RATE] = d.acceleration(s, v, line_a, line_b) - lock * v / a.inertia;
                    }
                }
                if let Some(dx) = dx.as_deref_mut() {
                    // The lines' liquid: the inflow less h(0) times the volume's growth.
                    let h0 = fluid.atmospheric_content();
                    dx[layout.line_a()] = into_a - h0 * rate_a;
                    dx[layout.line_b()] = into_b - h0 * rate_b;
                }
            }
        }
        // The cylinder's relief valves, in every form and mode.
        for (pressure, is_a) in [(p_a, true), (p_b, false)] {
            let q = p.cylinder.relief_flow(pressure).0;
            if q > 0.0 {
                if is_a {
                    ev.q_a -= q
                } else {
                    ev.q_b -= q
                }
                ev.reservoir_rate += q;
                ev.dissipated_power += q * pressure;
            }
        }
        ev.reservoir_rate += ev.leakage;
        ev
    }
}

impl Dynamics<'_> {
    /// Solves each piston's stage equation m - c*Q(m) = rhs for its liquid content m, the
    /// lines and the carriage held (`OdeSystem::solve_locals`). Q, the net inflow through
    /// the ports less the leak, falls as m (the pressure) rises, so the equation has one
    /// root, found by [`solve_increasing`]; what does not depend on m (angle, volume,
    /// openings, the leak's conductance) is computed once per piston.
    pub fn solve_pistons(&self, t: f64, x: &mut [f64], c: f64, rhs: &[f64], scale: &[f64]) {
        let p = self.params;
        let layout = self.context.layout;
        let (fluid, pistons) = (&p.fluid, &p.pistons);
        let e = x[state::E];
        let (side_a, side_b) = line_pressures(p, layout, x);
        let angle = (p.pump.speed * t).rem_euclid(std::f64::consts::TAU);
        let (s0, c0) = angle.sin_cos();
        let first = layout.first_piston();
        for (k, &(cp, sp)) in self.context.phases.iter().enumerate() {
            let (cos, sin) = (c0 * cp - s0 * sp, s0 * cp + c0 * sp);
            let volume = pistons.chamber(p.pump.piston_area, p.carriage.e_max, e, 0.0, 0.0, cos, sin).0;
            let (open_a, open_b) = pistons.openings(sin);
            let leak_conductance = self.context.leakage.leakage_partials(-e * cos, 1.0).d_dp;
            let rate = |content: f64| {
                let pressure = fluid.pressure_of_content(content / volume);
                let dp_dcontent = 1.0 / (volume * fluid.content(pressure).1);
                let (mut flow, mut conductance) = (-leak_conductance * pressure, leak_conductance);
                for (open, side) in [(open_a, side_a), (open_b, side_b)] {
                    if open > 0.0 {
                        let o = fluid.orifice_flow_partials(
                            pistons.discharge_coefficient,
                            pistons.port_area * open,
                            side - pressure,
                        );
                        flow += o.flow;
                        conductance += o.d_dp;
                    }
                }
                (flow, -conductance * dp_dcontent)
            };
            let i = first + k;
            let tolerance = 1e-10 * scale[i].max(x[i].abs());
            // One port open (the gap is at least a port wide, `PistonPump::problems`: never both).
            let (open, side) = if open_a > 0.0 { (open_a, side_a) } else { (open_b, side_b) };
            x[i] = if open > 0.0 && open_a * open_b == 0.0 {
                let ka = pistons.discharge_coefficient * (2.0 / fluid.density).sqrt() * (pistons.port_area * open);
                match solve_through_port(fluid, volume, leak_conductance, ka, side, c, rhs[i], x[i], tolerance) {
                    Ok(content) => content,
                    Err(start) => solve_increasing(rate, c, rhs[i], start, tolerance),
                }
            } else {
                solve_increasing(rate, c, rhs[i], x[i], tolerance)
            };
        }
    }

    /// The partial derivatives with respect to the pistons' contents m_k
    /// (`OdeSystem::local_partials`), from the same laws as [`Dynamics::evaluate`]: with
    /// p_k = P(m_k/V_k) and dp_k/dm_k = 1/(V_k h'(p_k)) (the cavitation law), the port
    /// orifices' conductances G_A, G_B = dQ/d(dp) (2.41)-(2.46) and the leak's G_leak (3.2):
    ///   d m_k'/d m_k   = -(G_A + G_B + G_leak) dp_k/dm_k
    ///   d line_A'/d m_k = G_A dp_k/dm_k, the same for B (what the port takes from its line)
    ///   d E''/d m_k    = -Sp cos(theta_k) dp_k/dm_k / (m_carr + N m_p/2)   (2.22), (2.48)
    /// Nothing else depends on a piston's content. `g` is the number of leading states.
    pub fn piston_partials(&self, t: f64, x: &[f64], diagonal: &mut [f64], coupling: &mut [f64]) {
        let p = self.params;
        let layout = self.context.layout;
        let (fluid, pistons, sp) = (&p.fluid, &p.pistons, p.pump.piston_area);
        let e = x[state::E];
        let (side_a, side_b) = line_pressures(p, layout, x);
        let angle = (p.pump.speed * t).rem_euclid(std::f64::consts::TAU);
        let (s0, c0) = angle.sin_cos();
        let first = layout.first_piston();
        let g = first;
        let (line_a, line_b) = (layout.line_a(), layout.line_b());
        let inertia = p.carriage.mass + 0.5 * layout.pistons as f64 * pistons.piston_mass;
        for (k, &(cp, sp_phase)) in self.context.phases.iter().enumerate() {
            let (cos, sin) = (c0 * cp - s0 * sp_phase, s0 * cp + c0 * sp_phase);
            let volume = pistons.chamber(sp, p.carriage.e_max, e, 0.0, 0.0, cos, sin).0;
            let pressure = fluid.pressure_of_content(x[first + k] / volume);
            let dp_dm = 1.0 / (volume * fluid.content(pressure).1);
            let (open_a, open_b) = pistons.openings(sin);
            let conductance = |open: f64, side: f64| {
                if open == 0.0 {
                    0.0
                } else {
                    fluid
                        .orifice_flow_partials(pistons.discharge_coefficient, pistons.port_area * open, side - pressure)
                        .d_dp
                }
            };
            let (g_a, g_b) = (conductance(open_a, side_a), conductance(open_b, side_b));
            let g_leak = self.context.leakage.leakage_partials(-e * cos, 1.0).d_dp;
            diagonal[k] = -(g_a + g_b + g_leak) * dp_dm;
            let column = &mut coupling[k * g..(k + 1) * g];
            column[line_a] = g_a * dp_dm;
            column[line_b] = g_b * dp_dm;
            column[state::E_DOT] = -sp * cos * dp_dm / inertia;
        }
    }

    /// Pressure [Pa] in the chamber of piston `i` at (t, x).
    pub fn piston_pressure(&self, t: f64, x: &[f64], i: usize) -> f64 {
        let p = self.params;
        let (c, s) = piston_angle(self, t, i);
        let volume = p.pistons.chamber(p.pump.piston_area, p.carriage.e_max, x[state::E], 0.0, 0.0, c, s).0;
        p.fluid.pressure_of_content(x[self.context.layout.first_piston() + i] / volume)
    }

    /// Volume [m3] of the chamber of piston `i` at (t, x).
    pub fn piston_volume(&self, t: f64, x: &[f64], i: usize) -> f64 {
        let p = self.params;
        let (c, s) = piston_angle(self, t, i);
        p.pistons.chamber(p.pump.piston_area, p.carriage.e_max, x[state::E], 0.0, 0.0, c, s).0
    }
}

/// The stage equation m - c*Q(m) = rhs of a piston whose chamber is open to one port (of
/// Cd A sqrt(2/rho) = `ka`, on a side at `side`), solved in the port's flow rather than in
/// the content m: with w = Q_port/ka = dp/(dp^2 + pt^2)^(1/4) (the regularised orifice law,
/// dp = side - p), the law inverts in closed form, dp = w sqrt((w^2 + S)/2), S = sqrt(w^4 +
/// 4 pt^2), and with u = c*ka*w (a content) the equation reads
///   u - [V h(p(u)) + c G_leak p(u) - rhs] = 0,
/// whose bracket term falls with u, by kappa = V h'(p) |dp/dw| / (c ka) per unit of u: where
/// the port dominates the chamber's compliance (kappa < 1, the open port at Newton's steps)
/// it is nearly linear in u and Newton no longer meets the square-root shape that made it
/// cycle in m. Where kappa >= 1 (a port barely open, a cavitating chamber whose content
/// changes at an almost constant pressure) a tolerance on u is a looser one on m, and the
/// content is the better variable: `Err(start)` then gives the caller a start for its solve
/// in m (the root in u if found). `Ok`: the content V h(p) at the root.
#[allow(clippy::too_many_arguments)]
fn solve_through_port(
    fluid: &super::fluid::Fluid,
    volume: f64,
    leak_conductance: f64,
    ka: f64,
    side: f64,
    c: f64,
    rhs: f64,
    start: f64,
    tolerance: f64,
) -> Result<f64, f64> {
    let pt = fluid.transition_pressure;
    let cka = c * ka;
    // Pressure drop dp(w) of the port passing ka*w, and d dp/dw = 2 T^(3/2)/S.
    let drop = |w: f64| {
        let w2 = w * w;
        let s = (w2 * w2 + 4.0 * pt * pt).sqrt();
        let t = 0.5 * (w2 + s);
        let root = t.sqrt();
        (w * root, 2.0 * t * root / s)
    };
    // kappa at the pressure p with d dp/dw there.
    let kappa = |pressure: f64, ddp_dw: f64| volume * fluid.content(pressure).1 * ddp_dw / cka;
    let p0 = fluid.pressure_of_content(start / volume);
    let dp0 = side - p0;
    let r0 = dp0 * dp0 + pt * pt;
    let quarter = r0.sqrt().sqrt();
    // d dp/dw = r^(5/4)/(dp^2/2 + pt^2), the inverse of the orifice law's d w/d dp.
    let k0 = kappa(p0, r0 * quarter / (0.5 * dp0 * dp0 + pt * pt));
    // Near vacuum (and below it, where `Fluid::content` continues past the inverse that
    // `Fluid::pressure_of_content` takes) the content is the variable.
    let band = CAVITATION_BAND * fluid.atmospheric_pressure - fluid.atmospheric_pressure;
    if !(k0 < KAPPA_LIMIT) || p0 < band {
        return Err(start);
    }
    let rate = |u: f64| {
        let (dp, ddp_dw) = drop(u / cka);
        let pressure = side - dp;
        let (h, slope) = fluid.content(pressure);
        let dp_du = -ddp_dw / cka; // dp/du of the chamber pressure
        (volume * h + c * leak_conductance * pressure - rhs, (volume * slope + c * leak_conductance) * dp_du)
    };
    // The start: the port's flow at the start's pressure; the tolerance on m as one on u.
    let weight = k0.max(1.0);
    let mut u = solve_increasing(rate, 1.0, 0.0, cka * dp0 / quarter, tolerance / weight);
    let (mut dp, ddp_dw) = drop(u / cka);
    let k = kappa(side - dp, ddp_dw);
    if !(k < KAPPA_LIMIT) || side - dp < band {
        return Err(volume * fluid.content(side - dp).0);
    }
    if k > 2.0 * weight {
        // The root is where m moves faster with u than at the start: finish at its weight.
        u = solve_increasing(rate, 1.0, 0.0, u, tolerance / k);
        dp = drop(u / cka).0;
    }
    Ok(volume * fluid.content(side - dp).0)
}

/// Above this kappa (`solve_through_port`: m's sensitivity to the port's flow, 1e3 in a
/// cavitating chamber at 1e5 and more) the piston's stage equation is solved in its content.
const KAPPA_LIMIT: f64 = 1e3;

/// Absolute pressure, as a fraction of the atmosphere's, below which the piston's stage
/// equation is solved in its content (`solve_through_port`).
const CAVITATION_BAND: f64 = 0.1;

/// (cos, sin) of the angle of piston `i` at `t`.
fn piston_angle(d: &Dynamics, t: f64, i: usize) -> (f64, f64) {
    let angle = (d.params.pump.speed * t).rem_euclid(std::f64::consts::TAU);
    let (s0, c0) = angle.sin_cos();
    let (cp, sp) = d.context.phases[i];
    (c0 * cp - s0 * sp, s0 * cp + c0 * sp)
}

/// Volumes of the pump lines A and B [m3] at the state `x`: the distributor's moving part
/// takes D*s from A and gives it to B at its displacement s
/// ([`super::passive_distributor::PassiveDistributor::volume_rate`]).
pub fn line_volumes(p: &super::params::Parameters, layout: Layout, x: &[f64]) -> (f64, f64) {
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
pub fn line_pressures(p: &super::params::Parameters, layout: Layout, x: &[f64]) -> (f64, f64) {
    let (va, vb) = line_volumes(p, layout, x);
    let fluid = &p.fluid;
    (fluid.pressure_of_excess(x[layout.line_a()] / va).0, fluid.pressure_of_excess(x[layout.line_b()] / vb).0)
}

/// The lines' states holding them at the pressures `p_a`, `p_b` at the state `x`: the
/// inverse of [`line_pressures`].
pub fn line_states(p: &super::params::Parameters, layout: Layout, x: &[f64], p_a: f64, p_b: f64) -> (f64, f64) {
    let (va, vb) = line_volumes(p, layout, x);
    (va * p.fluid.excess_content(p_a), vb * p.fluid.excess_content(p_b))
}

/// Fraction of Emax over which the ideal switch and the active distributor open
/// (reconstructed regularisation, see the module doc).
pub const IDEAL_SWITCH_BAND: f64 = 0.01;

#[cfg(test)]
mod tests {
    use super::super::{Ieha, Parameters};
    use crate::solver::bordered::{BorderedLu, Layout as Bordered};
    use crate::solver::dense::DenseLu;
    use crate::solver::{JacobianWork, OdeSystem, bordered_jacobian, jacobian};
    use nalgebra::DMatrix;

    /// Per-piston models on their way through the Fig. 2.9 step: N = 20 with the ideal
    /// distributor, N = 10 with the dynamic one, N = 20 in storage mode; states at several
    /// times (ports opening and closing, lines swinging), with the model's t and x.
    fn running_states() -> Vec<(String, Ieha)> {
        let mut out = Vec::new();
        let base = {
            let mut p = Parameters::table_2_1();
            p.model.pump = super::PumpModel::Pistons;
            p
        };
        let mut dynamic = base.clone();
        dynamic.pump.pistons = 10;
        dynamic.model.dynamic_distributor = true;
        for (name, params, storage) in
            [("N = 20", base.clone(), false), ("dynamic distributor", dynamic, false), ("storage", base, true)]
        {
            let mut m = Ieha::new(params, 0.0);
            m.inputs.spool_position = -0.95 * m.params.carriage.e_max;
            m.inputs.storage_active = storage;
            for t in [4e-4, 2.1e-3, 7.37e-3, 15.02e-3] {
                m.advance(t).unwrap();
                out.push((format!("{name} at t = {t} s"), m.clone()));
            }
        }
        out
    }

    #[test]
    fn the_bordered_jacobian_is_the_full_forward_difference_one() {
        for (name, m) in running_states() {
            let d = m.dynamics();
            let (t, x) = (m.time(), m.state().to_vec());
            let n = x.len();
            let layout = Bordered { n, locals: d.local_states() };
            assert_eq!(layout.locals, m.params.pump.pistons as usize);
            let mut f = vec![0.0; n];
            d.derivatives(t, &x, &mut f);
            let (mut work, mut structured) = (JacobianWork::default(), Vec::new());
            assert!(bordered_jacobian(&d, t, &x, &f, layout, &mut structured, &mut work));
            let structured = layout.to_dense(&structured);
            // The reference: every column by forward differences (the detailed forms have no
            // dense analytic Jacobian, so `jacobian` differences them all).
            let mut full = DMatrix::zeros(n, n);
            jacobian(&d, t, &x, &f, &mut full, &mut work);
            let mut scale = vec![0.0; n];
            d.scales(&x, &mut scale);
            for col in 0..n {
                for row in 0..n {
                    let (a, fd) = (structured[col * n + row], full[(row, col)]);
                    if col < layout.leading() {
                        // The same differences: the same bits.
                        assert_eq!(a.to_bits(), fd.to_bits(), "{name}: leading column {col}, row {row}");
                        continue;
                    }
                    // A piston's column, analytic against forward differences. Their step is
                    // delta = sqrt(eps)*|m| on the chamber's whole liquid m = V h(p), a
                    // pressure step of delta_p = sqrt(eps)*(beta + p), about 12 Pa; the port
                    // law's conductance changes by a relative 1.5*delta_p/p_t over it near its
                    // laminar transition p_t = 1 kPa: forward differences are off by up to
                    // ~1 % there (truncation), which bounds the tolerance. Entries compared,
                    // as in a Newton step, scaled by the column's state scale and relative to
                    // the largest scaled entry of their row.
                    let fluid = &m.params.fluid;
                    let tolerance = 1.5 * f64::EPSILON.sqrt() * (fluid.bulk_modulus + 1e7) / fluid.transition_pressure;
                    let row_size = (0..n)
                        .map(|c| full[(row, c)].abs().max(structured[c * n + row].abs()) * scale[c])
                        .fold(1e-300, f64::max);
                    assert!(
                        (a - fd).abs() * scale[col] <= tolerance * row_size,
                        "{name}: d f{row} / d x{col}: analytic {a:e}, differences {fd:e} (row size {row_size:e})"
                    );
                }
            }
            // The pistons' columns against central differences of a step 1e-7 of their scale
            // (1e-7 of 10 bar: 0.1 Pa): truncation (0.1 Pa/p_t)^2 ~ 1e-8 and
            // rounding eps |f|/h, both far below 1e-6 of a row.
            for col in layout.leading()..n {
                let h = 1e-7 * scale[col];
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[col] += h;
                xm[col] -= h;
                let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
                d.derivatives(t, &xp, &mut fp);
                d.derivatives(t, &xm, &mut fm);
                for row in 0..n {
                    let cd = (fp[row] - fm[row]) / (xp[col] - xm[col]);
                    let a = structured[col * n + row];
                    let row_size = (0..n).map(|c| structured[c * n + row].abs() * scale[c]).fold(1e-300, f64::max);
                    assert!(
                        (a - cd).abs() * scale[col] <= 1e-6 * row_size,
                        "{name}: d f{row} / d x{col}: analytic {a:e}, central differences {cd:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_bordered_solve_is_the_dense_lu_at_the_models_matrices() {
        for (name, m) in running_states() {
            let d = m.dynamics();
            let (t, x) = (m.time(), m.state().to_vec());
            let n = x.len();
            let layout = Bordered { n, locals: d.local_states() };
            let mut f = vec![0.0; n];
            d.derivatives(t, &x, &mut f);
            let (mut work, mut jac) = (JacobianWork::default(), Vec::new());
            assert!(bordered_jacobian(&d, t, &x, &f, layout, &mut jac, &mut work));
            let mut scale = vec![0.0; n];
            d.scales(&x, &mut scale);
            // gamma*h of SDIRK2 at steps from 1 us to 1 ms: stiff pistons (|c J_kk| >> 1).
            for c in [2.9e-7, 2.9e-5, 2.9e-4] {
                let mut bordered = BorderedLu::default();
                assert!(bordered.factor_iteration_matrix(layout, &jac, c), "{name}");
                let mut dense = DenseLu::default();
                assert!(dense.factor_iteration_matrix(n, &layout.to_dense(&jac), c), "{name}");
                // A right-hand side of the states' sizes, as Newton's residuals are.
                let b: Vec<f64> = (0..n).map(|i| scale[i] * (0.3 + (i as f64 * 1.7).sin())).collect();
                let (mut u, mut v) = (b.clone(), b.clone());
                bordered.solve(&mut u);
                dense.solve(&mut v);
                // The bordered solve is backward stable: its residual in M = I - c J is
                // rounding-sized, entry by entry relative to |M| |u| + |b|: n eps times the
                // growth of an elimination that does not pivot across the pistons (the
                // carriage's row gathers every piston's coupling); up to 1.1e-10 with the
                // dynamic distributor, so 1e-9 holds it with margin, far below Newton's
                // tolerance.
                let dense_j = layout.to_dense(&jac);
                for i in 0..n {
                    let (mut r, mut size) = (-b[i], b[i].abs());
                    for j in 0..n {
                        let mij = if i == j { 1.0 } else { 0.0 } - c * dense_j[j * n + i];
                        r += mij * u[j];
                        size += (mij * u[j]).abs();
                    }
                    assert!(r.abs() <= 1e-9 * size, "{name}, c = {c}: residual {r:e} of row {i} ({size:e})");
                }
                // And it agrees with the dense LU to 1e-8 of a state's scale, well within
                // Newton's tolerance, relative to the largest correction: both are backward
                // stable, so they differ by the condition number times rounding (up to ~1e-9
                // with the dynamic distributor's stiff spool).
                let largest = (0..n).map(|i| v[i].abs() / scale[i]).fold(0.0, f64::max);
                for i in 0..n {
                    assert!(
                        (u[i] - v[i]).abs() / scale[i] <= 1e-8 * largest,
                        "{name}, c = {c}: x{i} {} vs {}",
                        u[i],
                        v[i]
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod port_solve_tests {
    use super::super::Parameters;
    use super::*;

    #[test]
    fn the_solve_in_the_ports_flow_finds_the_root_of_the_solve_in_the_content() {
        // One open port (half open) on sides from atmosphere to 50 bar, stage coefficients of
        // steps from 0.1 us to 10 us, starts on either side of the root, and right-hand sides
        // that put the root near the side's pressure and up to 10 bar off it, vacuum included
        // (where the content is the variable: Err).
        let p = Parameters::table_2_1();
        let (fluid, pistons) = (&p.fluid, &p.pistons);
        let volume = pistons.dead_volume + p.pump.piston_area * p.carriage.e_max;
        let leak = 1e-13;
        let area = pistons.port_area * 0.5;
        let ka = pistons.discharge_coefficient * (2.0 / fluid.density).sqrt() * area;
        let (mut ok, mut total) = (0, 0);
        for c in [1e-7, 1e-6, 1e-5] {
            for side in [0.0, 1e5, 1e6, 5e6] {
                for p_start in [-1e5, 0.0, 1e5, 2e6, 6e6] {
                    let start = volume * fluid.content(p_start).0;
                    for shift in [-1e6, -1e3, 0.0, 1e3, 1e6] {
                        let rhs = volume * fluid.content(side + shift).0;
                        let rate = |content: f64| {
                            let pressure = fluid.pressure_of_content(content / volume);
                            let dp_dcontent = 1.0 / (volume * fluid.content(pressure).1);
                            let o = fluid.orifice_flow_partials(pistons.discharge_coefficient, area, side - pressure);
                            (o.flow - leak * pressure, -(o.d_dp + leak) * dp_dcontent)
                        };
                        let tolerance = 1e-10 * volume;
                        let reference = solve_increasing(rate, c, rhs, start, 1e-6 * tolerance);
                        total += 1;
                        if let Ok(m) = solve_through_port(fluid, volume, leak, ka, side, c, rhs, start, tolerance) {
                            ok += 1;
                            assert!(
                                (m - reference).abs() <= 10.0 * tolerance,
                                "c {c:e}, side {side:e}, start {p_start:e}, shift {shift:e}: {m:e} against {reference:e}"
                            );
                        }
                    }
                }
            }
        }
        // Most of them in the port's flow.
        assert!(2 * ok > total, "{ok} of {total}");
    }
}

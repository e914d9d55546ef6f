//! The power circuit in its detailed forms: the per-piston pump (`pistons.rs`) and/or the
//! dynamic passive distributor (`distributor.rs`), joined by the pump lines (`lines.rs`),
//! between Rp, Ratm and the cylinder. The averaged pump with the ideal distributor is the
//! ideal form (`circuit/ideal.rs`); this is everything else.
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
//! switch (the ideal form).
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

pub mod distributor;
pub mod geometry;
pub mod lines;
pub mod pistons;

use super::drains;
use super::ideal::averaged_pump_friction;
use super::ports::{Circuit, Ports};
use crate::model::state::{E, cylinder_pressures};

/// The detailed circuit at (t, x). With `dx`, writes the rates of the piston, line and
/// distributor states; with `friction`, evaluates the piston friction.
pub fn evaluate(c: &Circuit, t: f64, x: &[f64], mut dx: Option<&mut [f64]>, friction: bool) -> Ports {
    let p = c.params;
    let layout = c.context.layout;
    let mut ev = Ports::default();
    (ev.p_a, ev.p_b) = cylinder_pressures(p, x);
    (ev.side_a, ev.side_b) = lines::line_pressures(p, layout, x);
    // The pump: flows into its sides.
    let mut into = if layout.pistons == 0 {
        flow_source(c, x[E], friction, &mut ev)
    } else {
        pistons::pump(c, t, x, dx.as_deref_mut(), friction, &mut ev)
    };
    ev.pump_flow = into.0.max(into.1).max(0.0);
    let volume_rates = distributor::connect(c, x, &mut into, dx.as_deref_mut(), &mut ev);
    if let Some(dx) = dx {
        lines::write_rates(&p.fluid, layout, into, volume_rates, dx);
    }
    drains::reliefs(&p.cylinder, (ev.p_a, ev.p_b), &mut ev.flows);
    ev.flows.reservoir_rate += ev.leakage;
    ev
}

/// The averaged flow source (2.9) between the lines, from side A to side B for E > 0: its
/// flows into the sides, and its shaft power and friction (with `friction`) into `ev`.
fn flow_source(c: &Circuit, e: f64, friction: bool, ev: &mut Ports) -> (f64, f64) {
    let q = c.params.pump.flow(e);
    ev.shaft_power = q * (ev.side_b - ev.side_a);
    if friction {
        ev.friction_power = averaged_pump_friction(c, e, ev.side_a, ev.side_b);
    }
    (-q, q)
}

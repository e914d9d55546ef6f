//! What the power circuit is given and what it gives back at its ports: the cylinder
//! chambers, the carriage (the pistons' force), Rp and Ratm.

use crate::model::context::Context;
use crate::model::params::Parameters;

/// Fraction of Emax over which the ideal switch, the vents of the ideal form and the
/// active distributor open (reconstructed regularisation, see `detailed/mod.rs`, "Nodes").
pub const IDEAL_SWITCH_BAND: f64 = 0.01;

/// The power circuit at given parameters, mode and Rp pressure.
#[derive(Clone, Copy, Debug)]
pub struct Circuit<'a> {
    pub params: &'a Parameters,
    pub context: &'a Context,
    /// The active distributor in the storage position (ST = +1, chapter 4): the cylinder is
    /// held and the pump moves fluid from Ratm into Rp.
    pub storage: bool,
    /// Gauge pressure of Rp over the step [Pa] (see the module doc of `circuit`, "Rp").
    pub rp_pressure: f64,
}

/// Where the circuit's fluid goes, and the power lost on the way.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flows {
    /// Net flows into cylinder chambers A and B [m3/s].
    pub q_a: f64,
    pub q_b: f64,
    /// Fluid volume rates of Rp and Ratm [m3/s].
    pub accumulator_rate: f64,
    pub reservoir_rate: f64,
    /// Power lost in the orifices, the leaks, the vent and the relief valves (and in the
    /// detailed forms the damping of the distributor's moving part) [W].
    pub dissipated_power: f64,
}

impl Flows {
    /// `q` [m3/s] leaves cylinder chamber A (`from_a`) or B, at `pressure`, for Ratm.
    #[inline]
    pub fn to_atmosphere(&mut self, from_a: bool, q: f64, pressure: f64) {
        if from_a {
            self.q_a -= q
        } else {
            self.q_b -= q
        }
        self.reservoir_rate += q;
        self.dissipated_power += q * pressure;
    }
}

/// What the circuit computes at one state, for the derivatives, the quadratures and the
/// outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ports {
    /// Gauge pressures of cylinder chambers A and B [Pa] (from their contents).
    pub p_a: f64,
    pub p_b: f64,
    /// Flow the pump delivers into its delivery side [m3/s].
    pub pump_flow: f64,
    /// Pressures of the pump's sides A and B [Pa].
    pub side_a: f64,
    pub side_b: f64,
    /// Hydraulic power the shaft puts into the fluid [W] (friction not included).
    pub shaft_power: f64,
    pub flows: Flows,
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

//! Where each variable sits: the indices of the state vector and of the quadratures, the
//! [`Layout`] of the states that the detailed forms add after the eight of the averaged model,
//! and the cylinder chambers' pressures of a state.

use super::params::{Parameters, PumpModel};
use serde::{Deserialize, Serialize};

/// Eccentricity E [m].
pub const E: usize = 0;
/// Eccentricity rate E' [m/s].
pub const E_DOT: usize = 1;
/// Carriage chamber pressures [Pa].
pub const P_CARRIAGE_A: usize = 2;
pub const P_CARRIAGE_B: usize = 3;
/// Rod position Y [m] from mid-stroke and velocity Y' [m/s].
pub const Y: usize = 4;
pub const Y_DOT: usize = 5;
/// Liquid held by the cylinder chambers A and B beyond what their volumes hold at
/// atmospheric pressure, V*(h(p) - h(0)) as volumes at atmospheric density [m3]
/// (`Fluid::content`, `cylinder.rs`): their pressures follow from [`cylinder_pressures`].
/// Model Exchange shows them as pressures.
pub const M_A: usize = 6;
pub const M_B: usize = 7;
pub const COUNT: usize = 8;

/// Indices of the quadratures.
pub mod quadrature {
    /// Fluid volume in the accumulator Rp [m3].
    pub const ACCUMULATOR_VOLUME: usize = 0;
    /// Fluid volume in the atmospheric reservoir Ratm [m3].
    pub const RESERVOIR_VOLUME: usize = 1;
    /// Energy the pump delivered to the cylinder line, the integral of |Q|*p_fed [J]; the
    /// shaft energy is this plus the energy the pump took from or gave to the gas of Rp.
    pub const DELIVERED_ENERGY: usize = 2;
    /// Hydraulic energy into the cylinder through its ports [J].
    pub const HYDRAULIC_ENERGY: usize = 3;
    /// Energy dissipated in the vent orifice, the inter-chamber leakage, the load friction
    /// and the damping of the wall and the end stops [J].
    pub const DISSIPATED_ENERGY: usize = 4;
    pub const COUNT: usize = 5;
}

/// Gauge pressures [Pa] of the cylinder chambers A and B at the state `x`: the chambers'
/// liquid beyond what their volumes hold at atmospheric pressure, over the volumes at the
/// rod position, through the cavitation law. The one place the model turns the states
/// [`M_A`], [`M_B`] into pressures.
#[inline]
pub fn cylinder_pressures(p: &Parameters, x: &[f64]) -> (f64, f64) {
    p.cylinder.pressures(&p.fluid, x[Y], x[M_A], x[M_B])
}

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
    pub const SPOOL: usize = COUNT;
    pub const SPOOL_RATE: usize = COUNT + 1;

    /// Whether the pump has its lines muPA, muPB (everything but the averaged model).
    pub fn has_lines(&self) -> bool {
        !self.is_averaged()
    }

    /// Index of pump line A's state, the liquid it holds beyond what its volume holds at
    /// atmospheric pressure, V*(h(p) - h(0)) [m3] as the cylinder chambers' (its pressure
    /// from `circuit::detailed::lines::line_pressures`); line B follows.
    pub fn line_a(&self) -> usize {
        if self.dynamic_distributor { Self::SPOOL_RATE + 1 } else { COUNT }
    }

    pub fn line_b(&self) -> usize {
        self.line_a() + 1
    }

    pub fn of(p: &Parameters) -> Self {
        let pistons = if p.model.pump == PumpModel::Pistons { p.pump.pistons as usize } else { 0 };
        Self { pistons, dynamic_distributor: p.model.dynamic_distributor }
    }

    /// The averaged model (no state beyond the first eight).
    pub fn is_averaged(&self) -> bool {
        self.pistons == 0 && !self.dynamic_distributor
    }

    /// Index of the first piston's state: the liquid its chamber holds, as a volume at
    /// atmospheric density [m3] (its pressure follows from
    /// [`super::fluid::Fluid::pressure_of_content`]).
    pub fn first_piston(&self) -> usize {
        if self.has_lines() { self.line_b() + 1 } else { COUNT }
    }

    pub fn count(&self) -> usize {
        self.first_piston() + self.pistons
    }
}

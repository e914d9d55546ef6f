//! What follows from the parameters and is costly enough to prepare once: the state layout,
//! the loss models of chapter 3, the pistons' phases.

use super::circuit::detailed::geometry::PistonGeometry;
use super::params::Parameters;
use super::pump::friction::{FrictionLaw, PistonFriction};
use super::pump::leakage::{DistributorLeakage, PistonLeakage};
use super::state::Layout;
use serde::{Deserialize, Serialize};

/// What follows from the parameters and is costly enough to prepare once: the state
/// layout, the loss models of chapter 3 with the reduced friction law fitted to the full
/// balance (about 1 ms to fit; see [`Context::reusing`]), the pistons' phases.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Context {
    pub layout: Layout,
    pub leakage: PistonLeakage,
    pub friction: PistonFriction,
    pub friction_law: FrictionLaw,
    /// Conductance [m3/(s.Pa)] of the passive distributor's gap leak (3.4) between the pump
    /// lines (`pump/leakage.rs`, Fig. 3.5), at the pump's clearance and the oil's viscosity.
    pub distributor_leak: f64,
    /// (cos, sin) of the phase 2*pi*i/N of each piston of the per-piston pump.
    pub phases: Vec<(f64, f64)>,
    /// The pistons' angles, openings, volumes and leak conductances at the last (t, E) the
    /// circuit asked for: derived from them and the fields above, not state (never saved).
    #[serde(skip)]
    pub piston_geometry: PistonGeometry,
}

impl Context {
    /// What `p` implies, with the friction law fitted to its balance (about 1 ms: 10^4
    /// balances).
    pub fn new(p: &Parameters) -> Self {
        Self::reusing(p, None)
    }

    /// What `p` implies, taking `previous`'s fitted friction law where it was fitted to the
    /// same balance: restarts and initializations that leave the piston parameters alone
    /// cost no fit (an instance fits once, when it is created; no law is shared between
    /// instances, which keep no global state).
    pub fn reusing(p: &Parameters, previous: Option<&Context>) -> Self {
        let layout = Layout::of(p);
        let friction = p.piston_friction();
        let n = layout.pistons;
        let friction_law = match previous {
            Some(c) if c.friction == friction => c.friction_law.clone(),
            _ => FrictionLaw::fit(&friction),
        };
        Self {
            layout,
            leakage: p.piston_leakage(),
            friction_law,
            distributor_leak: DistributorLeakage {
                gap: p.losses.clearance,
                viscosity: p.fluid.viscosity,
                ..DistributorLeakage::table_2_1()
            }
            .conductance(),
            friction,
            phases: (0..n)
                .map(|i| (std::f64::consts::TAU * i as f64 / n as f64).sin_cos())
                .map(|(s, c)| (c, s))
                .collect(),
            piston_geometry: PistonGeometry::default(),
        }
    }
}

//! Physics of the Integrated Electro-Hydraulic Actuator, from the thesis "Modeling and
//! Optimization of a Highly Integrated Electro-Hydraulic Energy Converter for Robotic
//! Applications" (2013). SI units throughout, gauge pressures (relative to the atmospheric
//! reservoir). Nothing here knows about FMI or C.
//!
//! Each equation carries its thesis number; equations lost in the text extraction and
//! rebuilt from standard hydraulics are marked "reconstructed".
//!
//! The modules read downwards: the components (one file each, `pump/` and `distributor/` in
//! their forms) and `params.rs`; `state.rs` (where each state sits), `context.rs` and
//! `inputs.rs`; the power circuit (`circuit/`) built from the components; `dynamics.rs`, the
//! mechanics fed by the circuit as an `OdeSystem`; `ieha.rs`, the model that steps it.

pub mod accumulator;
#[cfg(test)]
mod bordered_tests;
pub mod carriage;
pub mod circuit;
pub mod coded;
pub mod context;
pub mod cylinder;
pub mod distributor;
pub mod dynamics;
pub mod fluid;
pub mod hard_stop;
pub mod ieha;
pub mod inputs;
#[cfg(test)]
mod jacobian_check;
pub mod load;
pub mod params;
pub mod pump;
pub mod servo_valve;
pub mod state;

pub use dynamics::Dynamics;
pub use ieha::{Ieha, Outputs};
pub use inputs::Inputs;
pub use params::Parameters;

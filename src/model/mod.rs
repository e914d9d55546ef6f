//! Physics of the Integrated Electro-Hydraulic Actuator, from the thesis "Modeling and
//! Optimization of a Highly Integrated Electro-Hydraulic Energy Converter for Robotic
//! Applications" (2013). SI units throughout, gauge pressures (relative to the atmospheric
//! reservoir). Nothing here knows about FMI or C.
//!
//! Each equation carries its thesis number; equations lost in the text extraction and
//! rebuilt from standard hydraulics are marked "reconstructed".

pub mod accumulator;
pub mod carriage;
pub mod coded;
pub mod cylinder;
pub mod distributor;
pub mod dynamics;
pub mod fluid;
pub mod hard_stop;
pub mod ieha;
pub mod load;
pub mod params;
pub mod passive_distributor;
pub mod piston_friction;
pub mod piston_leakage;
pub mod piston_pump;
pub mod pump;
pub mod pump_bench;
pub mod pump_circuit;
pub mod servo_valve;

pub use dynamics::{Dynamics, Inputs};
pub use ieha::{Ieha, Outputs};
pub use params::Parameters;

//! The FMU side of the Functional Mock-up Interface, for any model: a model implements
//! [`fmi2::Model`] and one [`export_fmi2!`] in its cdylib gives the C functions of an
//! FMI 2.0 FMU. Nothing here knows what the model simulates.
//!
//! - [`fmi2`]: FMI 2.0 Co-Simulation and Model Exchange.

pub mod fmi2;
pub mod fmi3;

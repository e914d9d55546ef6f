//! IEHA as an FMI 2.0 Co-Simulation FMU.
//!
//! - [`model`]: the physics, free of FMI;
//! - [`solver`]: fixed-step integrators, generic over the model's state;
//! - [`fmi2`]: a generic FMI 2.0 Co-Simulation layer, free of hydraulics;
//! - [`fmu`]: the binding of the two, generated in part from `modelDescription.xml`.

pub mod fmi2;
pub mod fmu;
pub mod model;
pub mod solver;

#[cfg(feature = "export")]
export_fmi2!(crate::fmu::IehaFmu);

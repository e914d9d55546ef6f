//! IEHA as an FMI 2.0 Co-Simulation and Model Exchange FMU, and an FMI 3.0 Co-Simulation FMU
//! from the same library.
//!
//! - [`model`]: the physics, free of FMI;
//! - [`solver`]: fixed-step integrators, generic over the model's state;
//! - [`fmi2`]: the generic FMI 2.0 layer of the `fmi-export` crate, free of hydraulics,
//!   re-exported here;
//! - [`fmu`]: the binding of the two, generated in part from `modelDescription.xml`.

pub use fmi_export::fmi2;
pub mod fmu;
pub mod model;
pub mod solver;

fmi_export::export_fmi2!(crate::fmu::IehaFmu);
fmi_export::export_fmi3!(crate::fmu::IehaFmu);

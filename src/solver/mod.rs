//! Fixed-step integrators, generic over any system of ordinary differential equations.
//! Nothing here knows what the states mean.

#![allow(clippy::needless_range_loop)] // index loops read like the formulas they implement

pub mod bordered;
pub mod dense;
pub mod dirk;
mod grid;
mod integrator;
mod iteration_matrix;
mod jacobian;
mod line_search;
mod newton;
mod rk4;
mod scalar_root;
mod sdirk2;
mod stage;
mod system;
mod tableau;

pub use dirk::Dirk;
pub use grid::StepGrid;
pub use integrator::{Checkpoint, Integrator, IntegratorStats, MAX_DEPTH, Method, StepError};
pub use jacobian::{JacobianWork, bordered_jacobian, jacobian};
pub use newton::NewtonFailure;
pub use rk4::Rk4;
pub use scalar_root::{root_increasing, solve_increasing};
pub use system::OdeSystem;

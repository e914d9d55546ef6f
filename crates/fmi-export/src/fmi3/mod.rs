//! FMI 3.0 Co-Simulation for the same [`crate::fmi2::Model`]: the instance, its checks, its
//! FMU states and its logging are the layer's, with FMI 3.0's names, state machine and C
//! types (see [`export_fmi3!`]).

#[doc(hidden)]
pub mod ffi;
pub mod functions;
pub mod state;
pub mod sys;

/// The value reference of the independent variable `time`, which FMI 3.0 requires and FMI 2.0
/// does not declare; no variable of the model may have it.
pub const TIME_VALUE_REFERENCE: u32 = 0;

/// An FMI 3.0 Float64 array of one dimension, computed by the model (an output, a state or
/// a derivative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArrayVariable {
    pub name: &'static str,
    pub value_reference: u32,
    pub length: ArrayLength,
}

/// The length of an array.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArrayLength {
    /// The value of the structural parameter with this value reference.
    Structural(u32),
    Fixed(usize),
}

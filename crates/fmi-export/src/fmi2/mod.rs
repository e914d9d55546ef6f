//! A generic FMI 2.0 Co-Simulation slave: the state machine, argument checks, logging,
//! FMU states and their serialization, and the 34 C functions (see [`export_fmi2!`]).
//! It knows nothing of what it simulates: a model plugs in by implementing [`Model`].

#[doc(hidden)]
pub mod ffi;
pub mod functions;
pub mod instance;
pub mod logger;
pub mod snapshot;
pub mod state;
pub mod sys;
pub mod variables;

pub use instance::{Instance, StepOutcome};
pub use logger::{Category, Status};
pub use state::{InstanceState, Interface, Standard};
pub use variables::{Causality, Initial, Kind, Start, Variability, Variable};

use serde::{Serialize, de::DeserializeOwned};

/// Why a model could not complete a communication step; the step is discarded.
#[derive(Clone, Debug, PartialEq)]
pub struct StepFailure {
    /// Simulation time at which the failure happened [s].
    pub time: f64,
    pub reason: String,
}

/// What a model has to say about a vector of continuous states an importer gives it (Model
/// Exchange): the index of the state concerned and what about it. The layer names the state
/// by its variable in the message.
#[derive(Clone, Debug, PartialEq)]
pub struct StateNote {
    pub state: usize,
    pub reason: String,
}

/// What a model provides to be run as an FMI 2.0 Co-Simulation slave.
///
/// The layer validates every call before it reaches the model: state machine, value
/// references and their types, whether a variable may be set now, finite numbers and the
/// declared min/max. Methods receive only value references of the right type.
pub trait Model: Clone + Serialize + DeserializeOwned + 'static {
    /// Content hash of the model description, checked by fmi2Instantiate.
    const GUID: &'static str;
    const MODEL_IDENTIFIER: &'static str;
    /// Every variable, in the order of ModelVariables.
    const VARIABLES: &'static [Variable];
    /// The declared LogCategories; must include every [`Category`] of this layer.
    const LOG_CATEGORIES: &'static [&'static str];
    /// Layout version of the serialized model; bump it when the serialized fields change.
    const STATE_VERSION: u32;

    /// A model with every start value applied.
    fn new() -> Self;

    fn get_real(&self, vr: u32) -> f64;

    /// fmi2GetReal: `out[i]` = the value of `vrs[i]`, for a whole call at once. The layer calls
    /// it once per fmi2GetReal, after checking every value reference (all are Real
    /// variables) and with `out` as long as `vrs`. Override it when values share work (one
    /// evaluation of the model for all its outputs, which it may keep for the next calls until
    /// [`Model::forget_kept_values`]); it must give exactly what [`Model::get_real`] gives for
    /// each value reference.
    fn get_reals(&self, vrs: &[u32], out: &mut [f64]) {
        for (&vr, value) in vrs.iter().zip(out.iter_mut()) {
            *value = self.get_real(vr);
        }
    }

    /// The model changed since values were last read from it: a value, an input derivative
    /// or the experiment was set, a step taken, the time or the states set in Model Exchange,
    /// the model initialized, reset or restored from an FMU state. Whatever it kept from
    /// earlier reads is stale. The layer calls it once after such changes, before the next
    /// fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString or
    /// fmi2GetRealOutputDerivatives reaches the model (in initialization mode after
    /// [`Model::update_initial_values`]). The default keeps nothing, so forgets nothing.
    fn forget_kept_values(&mut self) {}
    fn get_integer(&self, vr: u32) -> i32;
    fn get_boolean(&self, vr: u32) -> bool;
    fn get_string(&self, vr: u32) -> &str;

    /// Model-specific check of a value before any value of the call is stored; the layer has
    /// already checked finiteness and min/max.
    fn check_real(&self, _vr: u32, _value: f64) -> Result<(), String> {
        Ok(())
    }
    fn check_integer(&self, _vr: u32, _value: i32) -> Result<(), String> {
        Ok(())
    }
    fn check_boolean(&self, _vr: u32, _value: bool) -> Result<(), String> {
        Ok(())
    }
    fn check_string(&self, _vr: u32, _value: &str) -> Result<(), String> {
        Ok(())
    }

    /// Whether the model limits a value it took: after fmi2SetReal stored the call's values,
    /// the layer asks of each, logs every message as a warning and returns fmi2Warning. For
    /// a value the model can hold but not follow (an input beyond a stop that its parameters
    /// place). The default limits nothing.
    fn limited_real(&self, _vr: u32, _value: f64) -> Option<String> {
        None
    }

    fn set_real(&mut self, vr: u32, value: f64);
    fn set_integer(&mut self, vr: u32, value: i32);
    fn set_boolean(&mut self, vr: u32, value: bool);
    fn set_string(&mut self, vr: u32, value: &str);

    /// Brings calculated values up to date with the parameters and inputs set so far, at
    /// `start_time`, before the environment reads them during initialization: the layer calls
    /// it before the first read after each change in initialization mode.
    fn update_initial_values(&mut self, start_time: f64);

    /// Whether the model, as its parameters configure it now, can run under `interface` of
    /// `standard`; an
    /// `Err` names what to change. fmi2ExitInitializationMode calls it before
    /// [`Model::exit_initialization`] and refuses the call (fmi2Error, logged) on `Err`;
    /// fmi2DeSerializeFMUstate refuses the state of a running simulation that fails it. For
    /// a model whose Model Exchange interface (a fixed number of states) covers only some
    /// configurations. The default accepts every configuration under both interfaces.
    fn check_interface(&self, _interface: Interface, _standard: Standard) -> Result<(), String> {
        Ok(())
    }

    /// Validates the configuration and puts the model at its initial state at `start_time`.
    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String>;

    /// What is wrong with the parameters as they are now (empty: nothing), the check
    /// [`Model::exit_initialization`] makes. Used to explain a value that is not finite
    /// before that check has refused the parameters.
    fn parameter_problems(&self) -> Vec<String> {
        Vec::new()
    }

    /// Whether fmi2SetRealInputDerivatives reaches the model (canInterpolateInputs in the
    /// model description); false: the layer refuses the call.
    const CAN_INTERPOLATE_INPUTS: bool = false;

    /// fmi2SetRealInputDerivatives, one derivative: the `order`-th (>= 1) time derivative
    /// of the continuous Real input `vr` at the current communication point, finite (the
    /// layer checked all that). `Err`: the model does not use it, and says why (the layer
    /// logs a warning and returns fmi2Warning).
    fn set_real_input_derivative(&mut self, _vr: u32, _order: i32, _value: f64) -> Result<(), String> {
        Err("input derivatives are not used".into())
    }

    /// The highest order fmi2GetRealOutputDerivatives gives (maxOutputDerivativeOrder in
    /// the model description); 0: the layer refuses the call.
    const MAX_OUTPUT_DERIVATIVE_ORDER: i32 = 0;

    /// fmi2GetRealOutputDerivatives: `out[i]` = the `orders[i]`-th time derivative of the
    /// output `vrs[i]` at the current communication point, along the trajectory the model
    /// follows from there (its state's rates and its inputs' ramps). The layer checked that
    /// every `vrs[i]` is a continuous Real output and that every order lies in
    /// 1..=`MAX_OUTPUT_DERIVATIVE_ORDER`; `out` is as long as `vrs`.
    fn get_real_output_derivatives(&self, _vrs: &[u32], _orders: &[i32], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = f64::NAN);
    }

    /// Whether the model takes a communication step of `step` seconds (positive, finite,
    /// and within the stop time: the layer checked all that) in one call; an `Err` says why
    /// not and what to do instead. fmi2DoStep asks before any work and refuses the step
    /// (fmi2Error, logged) on `Err`: for a model whose work per step grows with the step, a
    /// bound that keeps every call finite. The default takes every step.
    fn check_step(&self, _step: f64) -> Result<(), String> {
        Ok(())
    }

    /// Advances the model from `time` by `step` seconds. All or nothing: on failure the model
    /// must be in the state it had at `time` (the layer then discards the step; copying the
    /// whole model per step for that would cost the host at every call).
    fn do_step(&mut self, time: f64, step: f64) -> Result<(), StepFailure>;

    /// Whether the model offers FMI 2.0 Model Exchange beside Co-Simulation; then
    /// `CONTINUOUS_STATES` states in the order of ModelStructure/Derivatives, and
    /// `EVENT_INDICATORS` zero-crossing functions.
    const MODEL_EXCHANGE: bool = false;
    const CONTINUOUS_STATES: usize = 0;
    const EVENT_INDICATORS: usize = 0;

    /// Model Exchange: the time fmi2SetTime gave (finite, checked by the layer), for values
    /// that depend on time explicitly; the derivatives and event indicators get it as an
    /// argument anyway.
    fn set_time(&mut self, _time: f64) {}
    /// Model Exchange: the continuous states into `x` (`CONTINUOUS_STATES` long in FMI 2.0,
    /// as [`Model::FMI3_STATE_VALUE_REFERENCES`] count in FMI 3.0).
    fn get_continuous_states(&self, _x: &mut [f64]) {}
    /// Model Exchange: value references of the continuous states, in their order; the layer
    /// names a state by its variable in messages (by its index where this is empty).
    const STATE_VALUE_REFERENCES: &'static [u32] = &[];
    /// Model Exchange: whether the model can hold `x` (finite, checked by the layer) as its
    /// states, which [`Model::get_continuous_states`] then gives back bit for bit.
    /// `Ok(None)`: as they are. `Ok(Some(note))`: taken as given, but the model evaluates
    /// that state at a limit of its laws (the layer returns fmi2Warning and logs the note).
    /// `Err(note)`: the model cannot hold them; the
    /// layer sets no state and returns fmi2Discard with the note.
    fn check_continuous_states(&self, _x: &[f64]) -> Result<Option<StateNote>, StateNote> {
        Ok(None)
    }
    /// Model Exchange: new values of the continuous states (finite and accepted by
    /// [`Model::check_continuous_states`], checked by the layer).
    fn set_continuous_states(&mut self, _x: &[f64]) {}
    /// Model Exchange: the shortest time constant of the model's equations [s], if it knows
    /// it: an importer whose states diverge is told the longest stable explicit step.
    fn fastest_time_constant(&self) -> Option<f64> {
        None
    }
    /// Model Exchange: the time derivatives of the states at `time`.
    fn get_derivatives(&self, _time: f64, _dx: &mut [f64]) {}
    /// Model Exchange: the first time after `time` at which the equations change in a way
    /// known in advance (a time event: fmi2NewDiscreteStates' nextEventTime), if any.
    fn next_time_event(&self, _time: f64) -> Option<f64> {
        None
    }
    /// Model Exchange: the event indicators at `time`; an event is a change of sign.
    fn get_event_indicators(&self, _time: f64, _z: &mut [f64]) {}
    /// Whether the directional-derivative functions answer (providesDirectionalDerivative in
    /// the model description); false: the layer refuses them.
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = false;
    /// Model Exchange: value references of the states' derivatives, in the states' order.
    const DERIVATIVE_VALUE_REFERENCES: &'static [u32] = &[];
    /// FMI 3.0 Model Exchange: the states' variables, FMI 2.0's then arrays of
    /// [`Model::ARRAYS`] (each element a state, sized by the structural parameters); the
    /// model's state vector functions then get slices this long, FMI 2.0's states first.
    const FMI3_STATE_VALUE_REFERENCES: &'static [u32] = Self::STATE_VALUE_REFERENCES;
    /// FMI 3.0 Model Exchange: the derivatives' variables, in the same order.
    const FMI3_DERIVATIVE_VALUE_REFERENCES: &'static [u32] = Self::DERIVATIVE_VALUE_REFERENCES;
    /// Model Exchange: the analytic Jacobian of the first `n` states' derivatives with
    /// respect to those states at `time`, row-major (`n * n` values), where the model has it;
    /// the layer differences the rest. `None`: all by differences.
    fn state_jacobian(&self, _time: f64) -> Option<(usize, Vec<f64>)> {
        None
    }

    /// FMI 3.0 Co-Simulation: the variables the importer may read in Intermediate Update
    /// Mode (intermediateUpdate="true"), by value reference; empty: no intermediate update.
    const INTERMEDIATE_VARIABLES: &'static [u32] = &[];
    /// Intermediate update: from now on (`false`: no longer) the model keeps the end of every
    /// accepted internal step of [`Model::do_step`].
    fn record_internal_steps(&mut self, _on: bool) {}
    /// The internal steps' ends kept since the last call, in time order: (time, the model's
    /// state there, in a form [`Model::at_internal_step`] reads).
    fn take_internal_steps(&mut self) -> Vec<(f64, Vec<f64>)> {
        Vec::new()
    }
    /// A copy of the model at an internal step's end from [`Model::take_internal_steps`],
    /// whose getters give the values there.
    fn at_internal_step(&self, _point: &(f64, Vec<f64>)) -> Self {
        self.clone()
    }

    /// FMI 3.0: the Integer parameters that are structural there (UInt64, set in
    /// Configuration Mode), by value reference.
    const STRUCTURAL_PARAMETERS: &'static [u32] = &[];
    /// FMI 3.0: the arrays, each as long as its length says (outputs, and the state arrays of
    /// [`Model::FMI3_STATE_VALUE_REFERENCES`] with their derivatives, which the layer reads
    /// from the state vector).
    const ARRAYS: &'static [crate::fmi3::ArrayVariable] = &[];
    /// FMI 3.0: the values of the array output `vr` (one of [`Model::ARRAYS`], no state or
    /// derivative array) into `out`, which is as long as its length says.
    fn get_array(&self, _vr: u32, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = f64::NAN);
    }

    /// Model Exchange: typical magnitudes of the states.
    fn get_nominal_states(&self, nominal: &mut [f64]) {
        nominal.iter_mut().for_each(|n| *n = 1.0);
    }

    /// Checks a model decoded from a serialized FMU state before it is accepted: the bytes
    /// passed the format's checks, but may have been forged. It must accept every state the
    /// model itself hands out; `initialized` is true for states of a running simulation
    /// (step complete, failed, canceled or terminated), false before initialization ends
    /// and in the error state.
    fn check_restored(&self, initialized: bool) -> Result<(), String>;

    /// The model's own clock in Co-Simulation, if it keeps one. A restored state must agree
    /// with the layer's communication time: a forged state could otherwise run the model at
    /// one time while the master's communication points are checked against another.
    fn time(&self) -> Option<f64> {
        None
    }
}

//! One slave instance: the FMI 2.0 functions as safe Rust methods. Pointers have already
//! been turned into slices and strings by [`super::ffi`]; every method checks the state
//! machine first, validates all arguments before it changes anything, and reports problems
//! through the host's logger.
//!
//! This file holds the instance, its handle, its creation and how it reports; the functions
//! are split by interface: [`common`] (the life cycle), [`get_set`] (variable values),
//! [`co_simulation`], [`model_exchange`] and [`fmu_state`] (FMU states and their
//! serialization).

mod co_simulation;
mod common;
mod directional;
mod fmi3_calls;
mod fmu_state;
mod get_set;
mod intermediate;
mod model_exchange;
mod registry;

pub use fmi3_calls::StepOutcome;
pub use intermediate::Callback as IntermediateCallback;

use super::Model;
use super::logger::{Category, Logger, Status};
use super::snapshot::Snapshot;
use super::state::{Function, InstanceState, Interface, Standard};
use super::sys;
use super::variables::VariableIndex;
use std::ffi::CString;

/// Master and FMU times that differ by less than this (relative to the time, or to the
/// step) are the same communication point: masters accumulate time in different ways.
const TIME_TOLERANCE: f64 = 1e-9;

pub struct Instance<M: Model> {
    logger: Logger,
    core: Snapshot<M>,
    index: VariableIndex,
    /// The model changed since values were last read from it: before the next read it
    /// brings them up to date ([`Model::update_initial_values`] in initialization mode) and
    /// forgets what it kept from earlier reads ([`Model::forget_kept_values`]).
    stale: bool,
    /// FMU states handed out by fmi2GetFMUstate / fmi2DeSerializeFMUstate, owned here until
    /// freed; a pointer not in this list is never dereferenced.
    fmu_states: Vec<*mut Snapshot<M>>,
    /// Strings returned by fmi2GetString stay valid until the next call.
    strings: Vec<CString>,
    interface: Interface,
    /// The standard whose functions created the instance: its names, its state machine.
    standard: Standard,
    /// Model Exchange: the importer set the continuous states since initialization, so a
    /// value that is not finite comes from them (fmi2Discard), not from the model.
    importer_states: bool,
    /// FMI 3.0 Co-Simulation: the importer's intermediate-update callback, if it gave one.
    intermediate: Option<intermediate::IntermediateUpdate<M>>,
}

impl<M: Model> Instance<M> {
    /// A Co-Simulation instance for a host written in Rust (tests, benchmarks, a reference
    /// solver): the model's own GUID, no resource location, no logger, logging off.
    pub fn co_simulation(instance_name: &str) -> Option<Box<Self>> {
        Self::instantiate(
            Some(instance_name),
            sys::fmi2Type_fmi2CoSimulation,
            Some(M::GUID),
            None,
            None,
            std::ptr::null_mut(),
            false,
            false,
        )
    }

    /// fmi2Instantiate; `None` (after a logged reason) if the arguments
    /// do not describe an instance of this model.
    #[allow(clippy::too_many_arguments)]
    pub fn instantiate(
        instance_name: Option<&str>,
        fmu_type: sys::fmi2Type,
        guid: Option<&str>,
        _resource_location: Option<&str>,
        logger: sys::fmi2CallbackLogger,
        environment: sys::fmi2ComponentEnvironment,
        _visible: bool,
        logging_on: bool,
    ) -> Option<Box<Self>> {
        let bare = Logger::bare(logger, environment, instance_name.unwrap_or("?"));
        let refuse = |message: String| {
            bare.status(Status::Error, &format!("fmi2Instantiate: {message}"));
            None
        };
        let Some(name) = instance_name.filter(|n| !n.is_empty()) else {
            return refuse("instanceName is NULL, empty or not UTF-8".into());
        };
        let interface = match fmu_type {
            sys::fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            sys::fmi2Type_fmi2ModelExchange if M::MODEL_EXCHANGE => Interface::ModelExchange,
            sys::fmi2Type_fmi2ModelExchange => return refuse("this FMU supports Co-Simulation only".into()),
            other => {
                return refuse(format!(
                    "fmuType {other} is neither fmi2ModelExchange ({}) nor fmi2CoSimulation ({})",
                    sys::fmi2Type_fmi2ModelExchange,
                    sys::fmi2Type_fmi2CoSimulation
                ));
            }
        };
        if let Err(why) = token_matches::<M>("GUID", "fmuGUID", guid) {
            return refuse(why);
        }
        let logger = Logger::new(logger, environment, name, logging_on, M::LOG_CATEGORIES);
        let instance = Self::fresh(logger, interface, Standard::Fmi2);
        instance.logger.log(
            Status::Ok,
            Category::Events,
            &format!("fmi2Instantiate: instance '{name}' of {} for {interface}", M::MODEL_IDENTIFIER),
        );
        Some(instance)
    }

    /// An FMI 3.0 instance for `interface` (fmi3InstantiateCoSimulation or
    /// fmi3InstantiateModelExchange, their other arguments checked by the caller): `None`
    /// after a logged reason.
    pub fn instantiate_fmi3(
        interface: Interface,
        instance_name: Option<&str>,
        token: Option<&str>,
        logger: crate::fmi3::sys::fmi3LogMessageCallback,
        environment: crate::fmi3::sys::fmi3InstanceEnvironment,
        logging_on: bool,
    ) -> Option<Box<Self>> {
        let function = match interface {
            Interface::CoSimulation => "fmi3InstantiateCoSimulation",
            Interface::ModelExchange => "fmi3InstantiateModelExchange",
        };
        let refuse = |message: String| {
            let bare = Logger::fmi3(logger, environment, instance_name.unwrap_or("?"), false, &[]);
            bare.status(Status::Error, &format!("{function}: {message}"));
            None
        };
        if interface == Interface::ModelExchange && !M::MODEL_EXCHANGE {
            return refuse("this FMU supports Co-Simulation only".into());
        }
        let Some(name) = instance_name.filter(|n| !n.is_empty()) else {
            return refuse("instanceName is NULL, empty or not UTF-8".into());
        };
        if let Err(why) = token_matches::<M>("instantiationToken", "instantiationToken", token) {
            return refuse(why);
        }
        let logger = Logger::fmi3(logger, environment, name, logging_on, M::LOG_CATEGORIES);
        let instance = Self::fresh(logger, interface, Standard::Fmi3);
        instance.event(&format!("{function}: instance '{name}' of {} for {interface}", M::MODEL_IDENTIFIER));
        Some(instance)
    }

    /// A new instance with the model's start values.
    fn fresh(logger: Logger, interface: Interface, standard: Standard) -> Box<Self> {
        Box::new(Self {
            logger,
            core: fresh_core(M::new()),
            index: VariableIndex::new(M::VARIABLES),
            stale: true,
            fmu_states: Vec::new(),
            strings: Vec::new(),
            interface,
            standard,
            importer_states: false,
            intermediate: None,
        })
    }

    /// The key of a live instance in the registry: its address, its standard in the lowest
    /// bit (an instance is aligned to more than 2 bytes), so that a handle of one standard
    /// is not an instance of the other.
    fn key(component: sys::fmi2Component, standard: Standard) -> usize {
        component as usize | standard as usize
    }

    /// The instance as a C handle, registered as live until [`Instance::free_component`].
    pub fn into_component(instance: Box<Self>) -> sys::fmi2Component {
        let standard = instance.standard;
        let component = Box::into_raw(instance) as sys::fmi2Component;
        registry::insert(Self::key(component, standard));
        component
    }

    /// The instance behind an fmi2Component; `None`, without reading through the pointer,
    /// if it is not an instance this library created and has not freed.
    ///
    /// # Safety
    /// No other reference to the instance is alive (FMI: one call per instance at a time).
    pub unsafe fn from_component<'a>(component: sys::fmi2Component) -> Option<&'a mut Self> {
        // SAFETY: forwarded contract.
        unsafe { Self::from_handle(component, Standard::Fmi2) }
    }

    /// The instance behind a handle of `standard`, as [`Instance::from_component`].
    ///
    /// # Safety
    /// As [`Instance::from_component`].
    pub unsafe fn from_handle<'a>(component: sys::fmi2Component, standard: Standard) -> Option<&'a mut Self> {
        if component as usize & 1 != 0 || !registry::contains(Self::key(component, standard)) {
            return None;
        }
        // SAFETY: a live instance, created by `into_component` from a Box of this type.
        Some(unsafe { &mut *(component as *mut Self) })
    }

    /// fmi2FreeInstance: the instance dropped if `component` is live, else nothing (NULL, a
    /// stray pointer, or one freed already).
    ///
    /// # Safety
    /// As [`Instance::from_component`].
    pub unsafe fn free_component(component: sys::fmi2Component) {
        // SAFETY: forwarded contract.
        unsafe { Self::free_handle(component, Standard::Fmi2) }
    }

    /// fmi3FreeInstance, as [`Instance::free_component`].
    ///
    /// # Safety
    /// As [`Instance::from_component`].
    pub unsafe fn free_handle(component: sys::fmi2Component, standard: Standard) {
        if component as usize & 1 == 0 && registry::remove(Self::key(component, standard)) {
            // SAFETY: live until the removal above, which only one caller wins.
            drop(unsafe { Box::from_raw(component as *mut Self) });
        }
    }

    pub fn state(&self) -> InstanceState {
        self.core.state
    }

    pub fn model(&self) -> &M {
        &self.core.model
    }

    pub fn time(&self) -> f64 {
        self.core.time
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// The model, to change it: what was read from it is stale from here on. The one way the
    /// layer changes the model in place (a reset or a restored FMU state replaces it).
    fn model_mut(&mut self) -> &mut M {
        self.stale = true;
        &mut self.core.model
    }

    // -----------------------------------------------------------------------------------------
    // Status reporting.

    /// Logs `message` as an error of `function`, moves the instance to the error state (as
    /// the standard says for any fmi2Error) and returns the status.
    pub fn fail(&mut self, function: Function, message: &str) -> Status {
        self.fail_named(self.name(function), message)
    }

    /// [`Instance::fail`] for the function called `name` (FMI 3.0's functions without a
    /// [`Function`]).
    pub fn fail_named(&mut self, name: &str, message: &str) -> Status {
        self.logger.status(Status::Error, &format!("{name}: {message}"));
        if self.core.state != InstanceState::Fatal {
            // FMI 3.0 (section 2.3.1): an fmi3Error ends in Terminated.
            self.core.state = match self.standard {
                Standard::Fmi2 => InstanceState::Error,
                Standard::Fmi3 => InstanceState::Terminated,
            };
        }
        Status::Error
    }

    /// The C name of `function` in the instance's standard.
    pub fn name(&self, function: Function) -> &'static str {
        function.name_in(self.standard)
    }

    pub fn standard(&self) -> Standard {
        self.standard
    }

    /// A panic caught at the C boundary: a bug of this FMU, reported as an error.
    pub fn internal_error(&mut self, function: Function, what: &str) -> Status {
        self.fail(function, &format!("internal error ({what}); please report it. Reset the instance or free it"))
    }

    fn discard(&self, function: Function, message: &str) -> Status {
        self.logger.status(Status::Discard, &format!("{}: {message}", self.name(function)));
        Status::Discard
    }

    fn trace(&self, message: impl FnOnce() -> String) {
        if self.logger.is_enabled(Category::Calls) {
            self.logger.log(Status::Ok, Category::Calls, &message());
        }
    }

    fn event(&self, message: &str) {
        self.logger.log(Status::Ok, Category::Events, message);
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Checks that `function` belongs to the instance's interface and may be called in the
    /// current state. Inlined: at each call `function` is a constant, so the check folds to
    /// a few comparisons; the refusal is out of line.
    #[inline]
    pub fn enter(&mut self, function: Function) -> Result<(), Status> {
        let foreign = function.interface().is_some_and(|i| i != self.interface);
        if !foreign && function.allowed_in_standard(self.core.state, self.standard) {
            return Ok(());
        }
        Err(self.refuse(function))
    }

    /// Why [`Instance::enter`] refused `function`, logged: the error status.
    #[cold]
    #[inline(never)]
    fn refuse(&mut self, function: Function) -> Status {
        if let Some(other) = function.interface().filter(|&i| i != self.interface) {
            let mine = self.interface;
            return self.fail(function, &format!("a {other} function, but the instance was instantiated for {mine}"));
        }
        let state = self.core.state;
        self.fail(function, &format!("illegal call sequence: not allowed in state {state:?}"))
    }
}

/// Whether the host's `token` (the argument `argument`, the model description's `what`) is
/// the model's GUID; `Err` says what is wrong.
fn token_matches<M: Model>(what: &str, argument: &str, token: Option<&str>) -> Result<(), String> {
    match token {
        Some(t) if t == M::GUID => Ok(()),
        Some(t) => Err(format!(
            "{what} '{t}' does not match the model's {}: the modelDescription.xml and the binary are from different builds",
            M::GUID
        )),
        None => Err(format!("{argument} is NULL or not UTF-8")),
    }
}

fn fresh_core<M>(model: M) -> Snapshot<M> {
    Snapshot {
        model,
        state: InstanceState::Instantiated,
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        last_successful_time: 0.0,
    }
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        self.release_fmu_states();
    }
}

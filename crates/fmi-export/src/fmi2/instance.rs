//! One slave instance: the FMI 2.0 functions as safe Rust methods. Pointers have already
//! been turned into slices and strings by [`super::ffi`]; every method checks the state
//! machine first, validates all arguments before it changes anything, and reports problems
//! through the host's logger.

use super::logger::{Category, Logger, Status};
use super::snapshot::{self, Snapshot};
use super::state::{Function, InstanceState, Interface};
use super::variables::{Causality, Kind, Variability, Variable, VariableIndex};
use super::{Model, StepFailure};
use super::sys;
use std::ffi::CString;

/// Identifies a live instance behind an fmi2Component (best effort against stray pointers).
const MAGIC: u64 = 0x4945_4841_464d_4932; // "IEHAFMI2"

/// Master and FMU times that differ by less than this (relative to the time, or to the
/// step) are the same communication point: masters accumulate time in different ways.
const TIME_TOLERANCE: f64 = 1e-9;

pub struct Instance<M: Model> {
    magic: u64,
    logger: Logger,
    core: Snapshot<M>,
    index: VariableIndex,
    /// A value was set since the calculated values were last updated.
    dirty: bool,
    /// FMU states handed out by fmi2GetFMUstate / fmi2DeSerializeFMUstate, owned here until
    /// freed; a pointer not in this list is never dereferenced.
    fmu_states: Vec<*mut Snapshot<M>>,
    /// Strings returned by fmi2GetString stay valid until the next call.
    strings: Vec<CString>,
    interface: Interface,
}

/// A value for a Set call, before it is stored.
enum Value<'a> {
    Real(f64),
    Integer(i32),
    /// As the C caller passed it: only fmi2True (1) and fmi2False (0) are accepted.
    Boolean(sys::fmi2Boolean),
    String(&'a str),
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
        match guid {
            Some(g) if g == M::GUID => {}
            Some(g) => {
                return refuse(format!(
                    "GUID '{g}' does not match the model's GUID {}: the modelDescription.xml and the binary are from different builds",
                    M::GUID
                ));
            }
            None => return refuse("fmuGUID is NULL or not UTF-8".into()),
        }
        let instance = Box::new(Self {
            magic: MAGIC,
            logger: Logger::new(logger, environment, name, logging_on, M::LOG_CATEGORIES),
            core: fresh_core(M::new()),
            index: VariableIndex::new(M::VARIABLES),
            dirty: true,
            fmu_states: Vec::new(),
            strings: Vec::new(),
            interface,
        });
        instance.logger.log(
            Status::Ok,
            Category::Events,
            &format!("fmi2Instantiate: instance '{name}' of {} for {interface}", M::MODEL_IDENTIFIER),
        );
        Some(instance)
    }

    /// The instance behind an fmi2Component, if the pointer looks like one of ours.
    ///
    /// # Safety
    /// `component` must be null or a pointer returned by [`Instance::instantiate`] (through
    /// `Box::into_raw`) that has not been freed. A stray pointer with the right alignment
    /// is caught by the magic number on a best-effort basis only.
    pub unsafe fn from_component<'a>(component: sys::fmi2Component) -> Option<&'a mut Self> {
        let ptr = component as *mut Self;
        if ptr.is_null() || !(ptr as usize).is_multiple_of(std::mem::align_of::<Self>()) {
            return None;
        }
        // SAFETY: non-null and aligned; per the contract above it points to a live instance.
        let instance = unsafe { &mut *ptr };
        (instance.magic == MAGIC).then_some(instance)
    }

    /// Marks the instance as freed, so a dangling second fmi2FreeInstance is recognised.
    pub fn retire(&mut self) {
        self.magic = 0;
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

    // -----------------------------------------------------------------------------------------
    // Status reporting.

    /// Logs `message` as an error of `function`, moves the instance to the error state (as
    /// the standard says for any fmi2Error) and returns the status.
    pub fn fail(&mut self, function: Function, message: &str) -> Status {
        self.logger.status(Status::Error, &format!("{}: {message}", function.name()));
        if self.core.state != InstanceState::Fatal {
            self.core.state = InstanceState::Error;
        }
        Status::Error
    }

    /// A panic caught at the C boundary: a bug of this FMU, reported as an error.
    pub fn internal_error(&mut self, function: Function, what: &str) -> Status {
        self.fail(function, &format!("internal error ({what}); please report it. Reset the instance or free it"))
    }

    fn discard(&self, function: Function, message: &str) -> Status {
        self.logger.status(Status::Discard, &format!("{}: {message}", function.name()));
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
        if !foreign && function.allowed_in(self.core.state) {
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

    // -----------------------------------------------------------------------------------------
    // Life cycle.

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        if let Err(s) = self.enter(Function::SetDebugLogging) {
            return s;
        }
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(Function::SetDebugLogging, &e),
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Status {
        let f = Function::SetupExperiment;
        self.trace(|| {
            format!("fmi2SetupExperiment(tolerance={tolerance:?}, startTime={start_time}, stopTime={stop_time:?})")
        });
        if let Err(s) = self.enter(f) {
            return s;
        }
        if !start_time.is_finite() {
            return self.fail(f, &format!("startTime {start_time} is not a finite number"));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return self.fail(f, &format!("stopTime {stop} must be a finite number not below startTime {start_time}"));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol >= 0.0)
        {
            // The fixed-step solver does not use it; only a meaningless value is refused.
            return self.fail(f, &format!("tolerance {tol} must be a finite number, zero or positive"));
        }
        self.core.start_time = start_time;
        self.core.time = start_time;
        self.core.last_successful_time = start_time;
        self.core.stop_time = stop_time;
        self.dirty = true;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.enter(Function::EnterInitializationMode) {
            return s;
        }
        self.core.state = InstanceState::InitializationMode;
        self.event("fmi2EnterInitializationMode: initialization mode");
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        let f = Function::ExitInitializationMode;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let start = self.core.start_time;
        if let Err(e) = self.core.model.check_interface(self.interface) {
            return self.fail(f, &format!("the model as configured cannot run under {}: {e}", self.interface));
        }
        if let Err(e) = self.core.model.exit_initialization(start) {
            return self.fail(f, &e);
        }
        self.dirty = false;
        self.core.time = start;
        self.core.last_successful_time = start;
        self.core.state = match self.interface {
            Interface::CoSimulation => InstanceState::StepComplete,
            Interface::ModelExchange => InstanceState::EventMode,
        };
        self.event(&format!("fmi2ExitInitializationMode: {:?} at t = {start} s", self.core.state));
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.enter(Function::Terminate) {
            return s;
        }
        self.core.state = InstanceState::Terminated;
        self.event(&format!("fmi2Terminate: terminated at t = {} s", self.core.time));
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.enter(Function::Reset) {
            return s;
        }
        self.core = fresh_core(M::new());
        self.dirty = true;
        self.event("fmi2Reset: back to the instantiated state with the start values");
        Status::Ok
    }

    /// fmi2FreeInstance: releases every FMU state this instance still owns.
    pub fn release_fmu_states(&mut self) {
        for ptr in self.fmu_states.drain(..) {
            // SAFETY: every pointer in the list came from Box::into_raw and is freed once.
            drop(unsafe { Box::from_raw(ptr) });
        }
    }

    // -----------------------------------------------------------------------------------------
    // Getters and setters.

    fn lookup(&self, kind: Kind, vr: u32) -> Option<&'static Variable> {
        self.index.find(kind, vr).map(|i| &M::VARIABLES[i])
    }

    /// Common part of the getters: state, value references, up-to-date values.
    fn prepare_get(&mut self, f: Function, kind: Kind, vrs: &[u32]) -> Result<(), Status> {
        self.enter(f)?;
        if let Some(&vr) = vrs.iter().find(|&&vr| self.index.find(kind, vr).is_none()) {
            return Err(self.fail(f, &format!("unknown value reference {vr}: no {kind:?} variable has it")));
        }
        if self.dirty && self.core.state == InstanceState::InitializationMode {
            self.core.model.update_initial_values(self.core.start_time);
            self.dirty = false;
        }
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let f = Function::GetReal;
        if let Err(s) = self.prepare_get(f, Kind::Real, vrs) {
            return s;
        }
        // One call for all values: the model shares what they have in common.
        let n = vrs.len().min(values.len());
        let (vrs, values) = (&vrs[..n], &mut values[..n]);
        self.core.model.get_reals(vrs, values);
        self.finite_or_fail(f, vrs, values, "")
    }

    /// No NaN reaches the host: a value that is not finite becomes 0 and fails the call,
    /// with the parameters' problems if they explain it. `what` names derivatives.
    fn finite_or_fail(&mut self, f: Function, vrs: &[u32], values: &mut [f64], what: &str) -> Status {
        if values.iter().all(|v| v.is_finite()) {
            return Status::Ok;
        }
        let mut first_bad = None;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            if !out.is_finite() {
                first_bad.get_or_insert((vr, *out));
                *out = 0.0;
            }
        }
        if let Some((vr, v)) = first_bad {
            let name = self.lookup(Kind::Real, vr).map_or("?", |v| v.name);
            let problems = self.core.model.parameter_problems();
            let message = if problems.is_empty() {
                format!("internal error: {what}{name} is not finite ({v}); 0 returned instead")
            } else {
                format!(
                    "{what}{name} is not finite ({v}): invalid parameters: {}; 0 returned instead",
                    problems.join("; ")
                )
            };
            return self.fail(f, &message);
        }
        Status::Ok
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetInteger, Kind::Integer, vrs) {
            return s;
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = self.core.model.get_integer(vr);
        }
        Status::Ok
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [sys::fmi2Boolean]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetBoolean, Kind::Boolean, vrs) {
            return s;
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = self.core.model.get_boolean(vr) as sys::fmi2Boolean;
        }
        Status::Ok
    }

    /// The strings stay owned by the instance until its next fmi2GetString call.
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [sys::fmi2String]) -> Status {
        if let Err(s) = self.prepare_get(Function::GetString, Kind::String, vrs) {
            return s;
        }
        self.strings = vrs.iter().map(|&vr| super::logger::c_string(self.core.model.get_string(vr))).collect();
        for (s, out) in self.strings.iter().zip(values.iter_mut()) {
            *out = s.as_ptr();
        }
        Status::Ok
    }

    /// Checks every value of a Set call (all or nothing), then stores them.
    fn set<'v>(&mut self, f: Function, kind: Kind, vrs: &[u32], value: impl Fn(usize) -> Value<'v>) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            let Some(var) = self.lookup(kind, vr) else {
                return self.fail(f, &format!("unknown value reference {vr}: no {kind:?} variable has it"));
            };
            if let Err(e) = var.settable_in(self.core.state) {
                return self.fail(f, &e);
            }
            let checked = match value(i) {
                Value::Real(x) if !x.is_finite() => Err(format!("{} = {x} is not a finite number", var.name)),
                Value::Real(x) => var.check_range(x).and_then(|()| self.core.model.check_real(vr, x)),
                Value::Integer(n) => var.check_range(n as f64).and_then(|()| self.core.model.check_integer(vr, n)),
                Value::Boolean(b) if b != 0 && b != 1 => {
                    Err(format!("{} = {b} is not an fmi2Boolean (fmi2True = 1, fmi2False = 0)", var.name))
                }
                Value::Boolean(b) => self.core.model.check_boolean(vr, b == 1),
                Value::String(s) => self.core.model.check_string(vr, s),
            };
            if let Err(e) = checked {
                return self.fail(f, &format!("{e}; no value of this call was set"));
            }
        }
        for (i, &vr) in vrs.iter().enumerate() {
            match value(i) {
                Value::Real(x) => self.core.model.set_real(vr, x),
                Value::Integer(n) => self.core.model.set_integer(vr, n),
                Value::Boolean(b) => self.core.model.set_boolean(vr, b == 1),
                Value::String(s) => self.core.model.set_string(vr, s),
            }
        }
        self.dirty = true;
        Status::Ok
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.trace(|| format!("fmi2SetReal(vr={vrs:?}, value={values:?})"));
        self.set(Function::SetReal, Kind::Real, vrs, |i| Value::Real(values[i]))
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.trace(|| format!("fmi2SetInteger(vr={vrs:?}, value={values:?})"));
        self.set(Function::SetInteger, Kind::Integer, vrs, |i| Value::Integer(values[i]))
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[sys::fmi2Boolean]) -> Status {
        self.trace(|| format!("fmi2SetBoolean(vr={vrs:?}, value={values:?})"));
        self.set(Function::SetBoolean, Kind::Boolean, vrs, |i| Value::Boolean(values[i]))
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Status {
        self.set(Function::SetString, Kind::String, vrs, |i| Value::String(values[i]))
    }

    // -----------------------------------------------------------------------------------------
    // Co-simulation.

    /// fmi2SetRealInputDerivatives: the `order[i]`-th time derivative of the continuous
    /// Real input `vrs[i]` at the current communication point, for the model to interpolate
    /// its inputs over the next steps. Every argument is checked before any is passed on;
    /// a derivative the model does not use is a warning, not an error.
    pub fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Status {
        let f = Function::SetRealInputDerivatives;
        self.trace(|| format!("fmi2SetRealInputDerivatives(vr={vrs:?}, order={orders:?}, value={values:?})"));
        if !M::CAN_INTERPOLATE_INPUTS {
            return self.unsupported(f, "canInterpolateInputs=\"false\"");
        }
        if let Err(s) = self.enter(f) {
            return s;
        }
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            let Some(var) = self.lookup(Kind::Real, vr) else {
                return self.fail(
                    f,
                    &format!(
                        "unknown value reference {vr}: no Real variable has it; no derivative of this call was set"
                    ),
                );
            };
            let problem = if var.causality != Causality::Input || var.variability != Variability::Continuous {
                Some(format!("{} is not a continuous Real input", var.name))
            } else if order < 1 {
                Some(format!("order {order} of {}: 1 is the first derivative, 0 is not allowed", var.name))
            } else if !value.is_finite() {
                Some(format!("derivative of order {order} of {} = {value} is not a finite number", var.name))
            } else {
                None
            };
            if let Some(problem) = problem {
                return self.fail(f, &format!("{problem}; no derivative of this call was set"));
            }
        }
        let mut status = Status::Ok;
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            if let Err(why) = self.core.model.set_real_input_derivative(vr, order, value) {
                let name = self.lookup(Kind::Real, vr).map_or("?", |v| v.name);
                self.logger.status(Status::Warning, &format!("{}: {name}, order {order}: {why}", f.name()));
                status = Status::Warning;
            }
        }
        self.dirty = true;
        status
    }

    /// fmi2GetRealOutputDerivatives: the `orders[i]`-th time derivative of the continuous
    /// Real output `vrs[i]` at the current communication point. Every argument is checked
    /// before the model is asked; nothing is written to `values` on an error.
    pub fn get_real_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Status {
        let f = Function::GetRealOutputDerivatives;
        let max = M::MAX_OUTPUT_DERIVATIVE_ORDER;
        if max < 1 {
            return self.unsupported(f, "maxOutputDerivativeOrder=\"0\"");
        }
        if let Err(s) = self.prepare_get(f, Kind::Real, vrs) {
            return s;
        }
        for (&vr, &order) in vrs.iter().zip(orders) {
            let var = self.lookup(Kind::Real, vr).expect("checked by prepare_get");
            let problem = if var.causality != Causality::Output || var.variability != Variability::Continuous {
                Some(format!("{} is not a continuous Real output", var.name))
            } else if !(1..=max).contains(&order) {
                Some(format!("order {order} of {}: this FMU gives the orders 1 to {max}", var.name))
            } else {
                None
            };
            if let Some(problem) = problem {
                return self.fail(f, &format!("{problem}; no derivative was returned"));
            }
        }
        self.core.model.get_real_output_derivatives(vrs, orders, values);
        self.finite_or_fail(f, vrs, values, "the derivative of ")
    }

    pub fn do_step(&mut self, current_time: f64, step: f64) -> Status {
        let f = Function::DoStep;
        self.trace(|| format!("fmi2DoStep(currentCommunicationPoint={current_time}, communicationStepSize={step})"));
        if let Err(s) = self.enter(f) {
            return s;
        }
        if !current_time.is_finite() || !step.is_finite() {
            return self.fail(
                f,
                &format!("currentCommunicationPoint {current_time} and communicationStepSize {step} must be finite"),
            );
        }
        if step <= 0.0 {
            return self.fail(f, &format!("communicationStepSize must be positive, got {step}"));
        }
        let time = self.core.time;
        let tolerance = TIME_TOLERANCE * time.abs().max(step).max(1e-6);
        if (current_time - time).abs() > tolerance {
            return self.fail(
                f,
                &format!("currentCommunicationPoint {current_time} s does not match the FMU's time {time} s (difference {:e} s)", current_time - time),
            );
        }
        let end = current_time + step;
        if let Some(stop) = self.core.stop_time
            && end > stop + tolerance
        {
            return self
                .fail(f, &format!("the step ends at {end} s, past the stopTime {stop} s of fmi2SetupExperiment"));
        }
        match self.core.model.do_step(current_time, step) {
            Ok(()) => {
                self.core.time = end;
                self.core.last_successful_time = end;
                Status::Ok
            }
            Err(StepFailure { time: at, reason }) => {
                self.core.state = InstanceState::StepFailed;
                self.core.last_successful_time = current_time;
                self.discard(
                    f,
                    &format!(
                        "step from {current_time} s to {end} s discarded: {reason} (at t = {at} s). The FMU keeps its state at {current_time} s; restore a saved FMU state or terminate"
                    ),
                )
            }
        }
    }

    pub fn get_real_status(&mut self, kind: sys::fmi2StatusKind, value: &mut f64) -> Status {
        let f = Function::GetRealStatus;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if kind == sys::fmi2StatusKind_fmi2LastSuccessfulTime {
            *value = self.core.last_successful_time;
            return Status::Ok;
        }
        self.discard(
            f,
            &format!(
                "status kind {kind} has no Real value (only fmi2LastSuccessfulTime = {})",
                sys::fmi2StatusKind_fmi2LastSuccessfulTime
            ),
        )
    }

    pub fn get_boolean_status(&mut self, kind: sys::fmi2StatusKind, value: &mut sys::fmi2Boolean) -> Status {
        let f = Function::GetBooleanStatus;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if kind == sys::fmi2StatusKind_fmi2Terminated {
            // The slave never asks the master to end the simulation.
            *value = sys::fmi2False as sys::fmi2Boolean;
            return Status::Ok;
        }
        self.discard(
            f,
            &format!(
                "status kind {kind} has no Boolean value (only fmi2Terminated = {})",
                sys::fmi2StatusKind_fmi2Terminated
            ),
        )
    }

    /// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: fmi2DoStep runs
    /// synchronously, so there is never a pending step to report on.
    pub fn get_other_status(&mut self, f: Function, kind: sys::fmi2StatusKind) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.discard(
            f,
            &format!(
                "status kind {kind} is not available: fmi2DoStep runs synchronously and never returns fmi2Pending"
            ),
        )
    }

    /// The functions whose capability flag is false: the call is checked, then refused.
    pub fn unsupported(&mut self, f: Function, flag: &str) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.fail(f, &format!("not supported by this FMU ({flag} in modelDescription.xml)"))
    }

    // -----------------------------------------------------------------------------------------
    // Model Exchange.

    /// fmi2EnterEventMode and fmi2EnterContinuousTimeMode.
    pub fn switch_mode(&mut self, f: Function, to: InstanceState) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.core.state = to;
        Status::Ok
    }

    /// fmi2NewDiscreteStates: the model has no discrete states and no time events, so an
    /// event iteration ends at once.
    pub fn new_discrete_states(&mut self, info: &mut sys::fmi2EventInfo) -> Status {
        if let Err(s) = self.enter(Function::NewDiscreteStates) {
            return s;
        }
        *info = sys::fmi2EventInfo::default();
        Status::Ok
    }

    pub fn completed_integrator_step(
        &mut self,
        enter_event_mode: &mut sys::fmi2Boolean,
        terminate: &mut sys::fmi2Boolean,
    ) -> Status {
        if let Err(s) = self.enter(Function::CompletedIntegratorStep) {
            return s;
        }
        (*enter_event_mode, *terminate) = (0, 0);
        Status::Ok
    }

    pub fn set_time(&mut self, time: f64) -> Status {
        let f = Function::SetTime;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if !time.is_finite() {
            return self.fail(f, &format!("time {time} is not a finite number"));
        }
        self.core.time = time;
        self.core.model.set_time(time);
        Status::Ok
    }

    /// Checks that a state array has the model's length.
    fn state_count(&mut self, f: Function, n: usize, expected: usize) -> Result<(), Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.fail(f, &format!("the array has {n} elements, the model has {expected}")))
        }
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        let f = Function::SetContinuousStates;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, x.len(), M::CONTINUOUS_STATES)) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.fail(f, &format!("state {i} = {} is not a finite number; no state was set", x[i]));
        }
        self.core.model.set_continuous_states(x);
        Status::Ok
    }

    /// fmi2GetDerivatives; a derivative that cannot be evaluated (the states lie outside
    /// the model's domain) is reported as fmi2Discard, which asks the integrator for a
    /// shorter step, and returned as 0.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        let f = Function::GetDerivatives;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, dx.len(), M::CONTINUOUS_STATES)) {
            return s;
        }
        self.core.model.get_derivatives(self.core.time, dx);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            dx.iter_mut().for_each(|v| *v = 0.0);
            return self.discard(f, &format!("the derivative of state {i} is not finite at t = {} s", self.core.time));
        }
        Status::Ok
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        let f = Function::GetEventIndicators;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, z.len(), M::EVENT_INDICATORS)) {
            return s;
        }
        self.core.model.get_event_indicators(self.core.time, z);
        Status::Ok
    }

    /// fmi2GetContinuousStates and fmi2GetNominalsOfContinuousStates.
    pub fn get_states(&mut self, f: Function, x: &mut [f64]) -> Status {
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, x.len(), M::CONTINUOUS_STATES)) {
            return s;
        }
        if f == Function::GetNominalsOfContinuousStates {
            self.core.model.get_nominal_states(x);
        } else {
            self.core.model.get_continuous_states(x);
        }
        Status::Ok
    }

    // -----------------------------------------------------------------------------------------
    // FMU states.

    fn owns(&self, state: sys::fmi2FMUstate) -> Option<*mut Snapshot<M>> {
        let ptr = state as *mut Snapshot<M>;
        self.fmu_states.iter().copied().find(|&p| p == ptr)
    }

    /// Stores `snapshot` into the FMU state `*slot` (a new one if `*slot` is NULL).
    fn store(&mut self, f: Function, slot: &mut sys::fmi2FMUstate, snapshot: Snapshot<M>) -> Status {
        if slot.is_null() {
            let ptr = Box::into_raw(Box::new(snapshot));
            self.fmu_states.push(ptr);
            *slot = ptr as sys::fmi2FMUstate;
            return Status::Ok;
        }
        match self.owns(*slot) {
            // SAFETY: an FMU state of this instance, alive (it is in the list).
            Some(ptr) => {
                unsafe { *ptr = snapshot };
                Status::Ok
            }
            None => self.fail(f, "*FMUstate is neither NULL nor an FMU state of this instance"),
        }
    }

    fn snapshot_of(&mut self, f: Function, state: sys::fmi2FMUstate) -> Result<&Snapshot<M>, Status> {
        match self.owns(state) {
            // SAFETY: an FMU state of this instance, alive (it is in the list).
            Some(ptr) => Ok(unsafe { &*ptr }),
            None => Err(self.fail(f, "not an FMU state of this instance (NULL, freed, or from another instance)")),
        }
    }

    pub fn get_fmu_state(&mut self, slot: &mut sys::fmi2FMUstate) -> Status {
        let f = Function::GetFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let snapshot = self.core.clone();
        self.store(f, slot, snapshot)
    }

    pub fn set_fmu_state(&mut self, state: sys::fmi2FMUstate) -> Status {
        let f = Function::SetFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.snapshot_of(f, state) {
            Ok(snapshot) => {
                self.core = snapshot.clone();
                self.dirty = true;
                self.event(&format!("fmi2SetFMUstate: restored t = {} s, state {:?}", self.core.time, self.core.state));
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn free_fmu_state(&mut self, slot: &mut sys::fmi2FMUstate) -> Status {
        let f = Function::FreeFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if slot.is_null() {
            return Status::Ok;
        }
        match self.owns(*slot) {
            Some(ptr) => {
                self.fmu_states.retain(|&p| p != ptr);
                // SAFETY: from Box::into_raw, removed from the list, so freed exactly once.
                drop(unsafe { Box::from_raw(ptr) });
                *slot = std::ptr::null_mut();
                Status::Ok
            }
            None => self.fail(f, "not an FMU state of this instance (already freed, or from another instance)"),
        }
    }

    fn serialized(&mut self, f: Function, state: sys::fmi2FMUstate) -> Result<Vec<u8>, Status> {
        let bytes = snapshot::serialize(self.snapshot_of(f, state)?, M::GUID, M::STATE_VERSION);
        bytes.map_err(|e| self.fail(f, &e))
    }

    pub fn serialized_fmu_state_size(&mut self, state: sys::fmi2FMUstate, size: &mut usize) -> Status {
        let f = Function::SerializedFmuStateSize;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.serialized(f, state) {
            Ok(bytes) => {
                *size = bytes.len();
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn serialize_fmu_state(&mut self, state: sys::fmi2FMUstate, buffer: &mut [u8]) -> Status {
        let f = Function::SerializeFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.serialized(f, state) {
            Ok(bytes) if bytes.len() <= buffer.len() => {
                buffer[..bytes.len()].copy_from_slice(&bytes);
                Status::Ok
            }
            Ok(bytes) => self.fail(
                f,
                &format!(
                    "buffer of {} bytes is too small for the {} bytes fmi2SerializedFMUstateSize reports",
                    buffer.len(),
                    bytes.len()
                ),
            ),
            Err(s) => s,
        }
    }

    pub fn deserialize_fmu_state(&mut self, bytes: &[u8], slot: &mut sys::fmi2FMUstate) -> Status {
        let f = Function::DeserializeFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let interface = self.interface;
        let decoded = snapshot::deserialize::<M>(bytes, M::GUID, M::STATE_VERSION).and_then(|s| {
            use InstanceState::*;
            let initialized = matches!(
                s.state,
                EventMode | ContinuousTimeMode | StepComplete | StepFailed | StepCanceled | Terminated
            );
            // The modes of the other interface: such a state would leave this instance where
            // none of its functions may be called.
            let foreign = match interface {
                Interface::CoSimulation => matches!(s.state, EventMode | ContinuousTimeMode),
                Interface::ModelExchange => matches!(s.state, StepComplete | StepFailed | StepCanceled),
            };
            if foreign {
                return Err(format!(
                    "serialized FMU state is in {:?}, a mode of the other interface than {interface}",
                    s.state
                ));
            }
            // fmi2GetFMUstate is allowed in neither, so no FMU state is ever taken there; a
            // forged one would leave the instance where not even fmi2Reset may be called.
            if matches!(s.state, StepInProgress | Fatal) {
                return Err(format!("serialized FMU state is in {:?}, a state no FMU state can be taken in", s.state));
            }
            if initialized {
                s.model
                    .check_interface(interface)
                    .map_err(|e| format!("serialized FMU state cannot run under {interface}: {e}"))?;
            }
            let times = [s.time, s.start_time, s.last_successful_time, s.stop_time.unwrap_or(0.0)];
            if times.iter().any(|t| !t.is_finite()) {
                return Err("serialized FMU state holds a time that is not finite".into());
            }
            // The times must be those of one simulation: started at start_time, last step
            // ended no later than now, and the model's clock at the communication point.
            let tolerance = TIME_TOLERANCE * s.time.abs().max(1e-6);
            if s.start_time > s.time + tolerance || s.last_successful_time > s.time + tolerance {
                return Err(format!(
                    "serialized FMU state is at {} s, before its start time {} s or its last successful time {} s",
                    s.time, s.start_time, s.last_successful_time
                ));
            }
            if initialized
                && matches!(interface, Interface::CoSimulation)
                && let Some(clock) = s.model.time()
                && (clock - s.time).abs() > tolerance
            {
                return Err(format!(
                    "serialized FMU state is at {} s but its model at {clock} s: they must agree",
                    s.time
                ));
            }
            s.model
                .check_restored(initialized)
                .map_err(|e| format!("serialized FMU state is not a valid state: {e}"))?;
            Ok(s)
        });
        match decoded {
            Ok(snapshot) => self.store(f, slot, snapshot),
            Err(e) => self.fail(f, &e),
        }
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

//! The FMI 3.0 C boundary: as FMI 2.0's ([`crate::fmi2::ffi`], whose pointer checks, panic
//! guard and FMU-state functions it shares), for handles of FMI 3.0 instances. [`export_fmi3!`]
//! generates the 75 `fmi3*` symbols.

use super::sys;
use crate::fmi2::Model;
use crate::fmi2::StepOutcome;
use crate::fmi2::ffi::{arg, slice, slice_mut, text, with_in};
use crate::fmi2::instance::Instance;
use crate::fmi2::logger::{Logger, Status};
use crate::fmi2::state::{Function, Interface, Standard};
use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The standard of the `fmi3*` exports, for the helpers both standards share.
pub const FMI3: Standard = Standard::Fmi3;

pub fn version() -> *const c_char {
    sys::fmi3Version.as_ptr() as *const c_char
}

/// # Safety
/// The arguments of fmi3InstantiateCoSimulation: C strings or NULL, an array of
/// `n_required` value references or NULL, callbacks or NULL.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: sys::fmi3String,
    token: sys::fmi3String,
    _resource_path: sys::fmi3String,
    _visible: sys::fmi3Boolean,
    logging_on: sys::fmi3Boolean,
    event_mode_used: sys::fmi3Boolean,
    _early_return_allowed: sys::fmi3Boolean,
    required_intermediate: *const sys::fmi3ValueReference,
    n_required_intermediate: usize,
    environment: sys::fmi3InstanceEnvironment,
    log_message: sys::fmi3LogMessageCallback,
    intermediate_update: sys::fmi3IntermediateUpdateCallback,
) -> sys::fmi3Instance {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: C strings or NULL per the FMI contract.
        let (name, token) = unsafe { (text(instance_name), text(token)) };
        let refused = |why: &str| {
            let logger = Logger::fmi3(log_message, environment, name.unwrap_or("?"), false, &[]);
            logger.status(Status::Error, &format!("fmi3InstantiateCoSimulation: {why}"));
            None
        };
        if event_mode_used {
            return refused("eventModeUsed = true, but this FMU has no event mode (hasEventMode=\"false\")");
        }
        // SAFETY: an array of that length or NULL per the FMI contract.
        let required =
            match unsafe { slice(required_intermediate, n_required_intermediate, "requiredIntermediateVariables") } {
                Ok(required) => required,
                Err(why) => return refused(&why),
            };
        if let Err(why) = intermediate_request::<M>(required, intermediate_update.is_some()) {
            return refused(&why);
        }
        let mut instance = Instance::<M>::instantiate_fmi3(
            Interface::CoSimulation,
            name,
            token,
            log_message,
            environment,
            logging_on,
        )?;
        if let Some(callback) = intermediate_update.filter(|_| !M::INTERMEDIATE_VARIABLES.is_empty()) {
            instance.set_intermediate_update(callback, environment, required);
        }
        Some(instance)
    }));
    match result {
        Ok(Some(instance)) => Instance::into_component(instance),
        _ => std::ptr::null_mut(),
    }
}

/// Whether the intermediate variables the importer asks for are this FMU's (intermediateUpdate
/// = "true"), with the callback that reads them.
fn intermediate_request<M: Model>(required: &[u32], callback: bool) -> Result<(), String> {
    if !required.is_empty() && !callback {
        return Err("requiredIntermediateVariables given without an intermediateUpdate callback".into());
    }
    match required.iter().find(|vr| !M::INTERMEDIATE_VARIABLES.contains(vr)) {
        Some(vr) if M::INTERMEDIATE_VARIABLES.is_empty() => Err(format!(
            "requiredIntermediateVariables holds value reference {vr}, but this FMU has no intermediate update \
             (providesIntermediateUpdate=\"false\")"
        )),
        Some(vr) => Err(format!(
            "requiredIntermediateVariables holds value reference {vr}, which is no variable with intermediateUpdate=\"true\""
        )),
        None => Ok(()),
    }
}

/// # Safety
/// The arguments of fmi3InstantiateModelExchange: C strings or NULL, a callback or NULL.
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_name: sys::fmi3String,
    token: sys::fmi3String,
    logging_on: sys::fmi3Boolean,
    environment: sys::fmi3InstanceEnvironment,
    log_message: sys::fmi3LogMessageCallback,
) -> sys::fmi3Instance {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: C strings or NULL per the FMI contract.
        let (name, token) = unsafe { (text(instance_name), text(token)) };
        Instance::<M>::instantiate_fmi3(Interface::ModelExchange, name, token, log_message, environment, logging_on)
    }));
    match result {
        Ok(Some(instance)) => Instance::into_component(instance),
        _ => std::ptr::null_mut(),
    }
}

/// fmi3InstantiateScheduledExecution: an interface this FMU does not declare; NULL after a
/// logged reason.
///
/// # Safety
/// `instance_name` is a C string or NULL.
pub unsafe fn refuse_instantiation(
    function: &str,
    instance_name: sys::fmi3String,
    environment: sys::fmi3InstanceEnvironment,
    log_message: sys::fmi3LogMessageCallback,
) -> sys::fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a C string or NULL per the FMI contract.
        let name = unsafe { text(instance_name) }.unwrap_or("?");
        let logger = Logger::fmi3(log_message, environment, name, false, &[]);
        logger.status(
            Status::Error,
            &format!("{function}: not supported: this FMU offers Co-Simulation and Model Exchange"),
        );
    }));
    std::ptr::null_mut()
}

/// # Safety
/// No other call on the same instance runs at the same time; `c` is dangling afterwards.
pub unsafe fn free_instance<M: Model>(c: sys::fmi3Instance) {
    // SAFETY: forwarded contract; a `c` that is not a live FMI 3.0 instance is left alone.
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe { Instance::<M>::free_handle(c, FMI3) }));
}

/// # Safety
/// FMI contract of fmi3EnterInitializationMode.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: sys::fmi3Instance,
    tolerance_defined: sys::fmi3Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: sys::fmi3Boolean,
    stop_time: f64,
) -> sys::fmi3Status {
    let f = Function::EnterInitializationMode;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            i.enter_initialization_mode_with(
                tolerance_defined.then_some(tolerance),
                start_time,
                stop_time_defined.then_some(stop_time),
            )
        })
    }
}

/// fmi3Get{Type} of a type the model has variables of.
///
/// # Safety
/// FMI contract of fmi3Get{Type}: `vr` holds `n` value references, `value` room for
/// `n_values` values.
pub unsafe fn get<M: Model, T>(
    c: sys::fmi3Instance,
    f: Function,
    vr: *const sys::fmi3ValueReference,
    n: usize,
    value: *mut T,
    n_values: usize,
    get: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> Status,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            let vrs = arg!(i, f, slice(vr, n, "valueReferences[]"));
            let values = arg!(i, f, slice_mut(value, n_values, "values[]"));
            if let Err(s) = i.check_value_count(f, vrs, n_values).and_then(|()| i.check_intermediate_access(f, vrs)) {
                return s;
            }
            get(i, vrs, values)
        })
    }
}

/// fmi3Set{Type} of a type the model has variables of.
///
/// # Safety
/// As [`get`], for values to read.
pub unsafe fn set<M: Model, T>(
    c: sys::fmi3Instance,
    f: Function,
    vr: *const sys::fmi3ValueReference,
    n: usize,
    value: *const T,
    n_values: usize,
    set: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> Status,
) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            let vrs = arg!(i, f, slice(vr, n, "valueReferences[]"));
            let values = arg!(i, f, slice(value, n_values, "values[]"));
            if let Err(s) = i.check_value_count(f, vrs, n_values) {
                return s;
            }
            set(i, vrs, values)
        })
    }
}

/// # Safety
/// As [`set`], for C strings.
pub unsafe fn set_string<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n: usize,
    value: *const sys::fmi3String,
    n_values: usize,
) -> sys::fmi3Status {
    let f = Function::SetString;
    // SAFETY: forwarded contract.
    unsafe {
        set::<M, sys::fmi3String>(c, f, vr, n, value, n_values, |i, vrs, pointers| {
            let mut strings = Vec::with_capacity(n);
            for &p in pointers {
                match text(p) {
                    Some(s) => strings.push(s),
                    None => return i.fail(f, "a string value is NULL or not UTF-8"),
                }
            }
            i.set_string(vrs, &strings)
        })
    }
}

/// fmi3Get/Set of a type the model has no variables of.
///
/// # Safety
/// `vr` holds `n` value references; the values are not touched.
pub unsafe fn absent<M: Model>(
    c: sys::fmi3Instance,
    name: &'static str,
    type_name: &'static str,
    reading: bool,
    vr: *const sys::fmi3ValueReference,
    n: usize,
) -> sys::fmi3Status {
    let f = if reading { Function::GetReal } else { Function::SetReal };
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            let vrs = match slice(vr, n, "valueReferences[]") {
                Ok(v) => v,
                Err(e) => return i.fail_named(name, &e),
            };
            i.absent_type(name, type_name, reading, vrs)
        })
    }
}

/// A function this FMU does not provide: refused, its arguments untouched.
///
/// # Safety
/// `c` is a handle or anything else; nothing else is read.
pub unsafe fn refuse<M: Model>(c: sys::fmi3Instance, name: &'static str, why: &'static str) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { with_in::<M>(FMI3, c, Function::Reset, |i| i.refuse_named(name, why)) }
}

/// # Safety
/// FMI contract of fmi3GetOutputDerivatives.
pub unsafe fn get_output_derivatives<M: Model>(
    c: sys::fmi3Instance,
    vr: *const sys::fmi3ValueReference,
    n: usize,
    order: *const sys::fmi3Int32,
    value: *mut sys::fmi3Float64,
    n_values: usize,
) -> sys::fmi3Status {
    let f = Function::GetRealOutputDerivatives;
    if M::MAX_OUTPUT_DERIVATIVE_ORDER < 1 {
        // SAFETY: forwarded contract.
        return unsafe { refuse::<M>(c, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder=\"0\"") };
    }
    // SAFETY: forwarded contract.
    unsafe {
        get::<M, f64>(c, f, vr, n, value, n_values, |i, vrs, values| {
            let orders = arg!(i, f, slice(order, n, "orders[]"));
            i.get_real_output_derivatives(vrs, orders, values)
        })
    }
}

/// # Safety
/// FMI contract of fmi3DoStep: the four out-pointers writable or NULL (refused).
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: sys::fmi3Instance,
    time: f64,
    step: f64,
    event_handling_needed: *mut sys::fmi3Boolean,
    terminate_simulation: *mut sys::fmi3Boolean,
    early_return: *mut sys::fmi3Boolean,
    last_successful_time: *mut sys::fmi3Float64,
) -> sys::fmi3Status {
    let f = Function::DoStep;
    // SAFETY: forwarded contract.
    unsafe {
        let status = with_in::<M>(FMI3, c, f, |i| {
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return i
                    .fail(f, "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL");
            }
            let mut outcome = StepOutcome::default();
            let status = i.do_step_fmi3(time, step, &mut outcome);
            *event_handling_needed = outcome.event_handling_needed;
            *terminate_simulation = outcome.terminate_simulation;
            *early_return = outcome.early_return;
            *last_successful_time = outcome.last_successful_time;
            status
        });
        if status <= Status::Warning.raw() && !intermediate_updates::<M>(c) {
            return Status::Error.raw();
        }
        status
    }
}

/// The importer's intermediate-update callback at the end of each internal step of the step
/// just accepted, in time order, the instance in Intermediate Update Mode there (FMI 3.0
/// section 4.2): accepted steps (intermediateStepFinished), the intermediate variables
/// readable, no intermediate inputs, no early return (canReturnEarly false, so the importer's
/// request is not read). No borrow of the instance is held while the callback runs. `false`
/// if a call of the importer inside the callback failed: the step then returns fmi3Error.
///
/// # Safety
/// As [`do_step`]; the callback is the importer's, called as the FMI contract says.
unsafe fn intermediate_updates<M: Model>(c: sys::fmi3Instance) -> bool {
    let f = Function::DoStep;
    let mut taken = None;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            taken = i.take_intermediate_points();
            Status::Ok
        })
    };
    let Some(reports) = taken else {
        return true;
    };
    let (callback, environment) = (reports.callback, reports.environment);
    for point in &reports.points {
        let mut entered = false;
        // SAFETY: forwarded contract; the borrow ends before the callback.
        unsafe {
            with_in::<M>(FMI3, c, f, |i| {
                entered = i.enter_intermediate_update(point);
                Status::Ok
            })
        };
        if !entered {
            return false;
        }
        let (mut early, mut early_time) = (false, point.0);
        // SAFETY: the importer's callback with its own environment; the out-pointers are ours.
        unsafe { callback(environment, point.0, false, true, true, false, &mut early, &mut early_time) };
        let mut left = false;
        // SAFETY: forwarded contract.
        unsafe {
            with_in::<M>(FMI3, c, f, |i| {
                left = i.leave_intermediate_update();
                Status::Ok
            })
        };
        if !left {
            return false;
        }
    }
    true
}

/// # Safety
/// As [`refuse`].
pub unsafe fn enter_configuration_mode<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { with_in::<M>(FMI3, c, Function::EnterConfigurationMode, |i| i.enter_configuration_mode()) }
}

/// # Safety
/// As [`refuse`].
pub unsafe fn exit_configuration_mode<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { with_in::<M>(FMI3, c, Function::ExitConfigurationMode, |i| i.exit_configuration_mode()) }
}

/// fmi3EnterEventMode: Model Exchange's event mode; Co-Simulation has none.
///
/// # Safety
/// As [`refuse`].
pub unsafe fn enter_event_mode<M: Model>(c: sys::fmi3Instance) -> sys::fmi3Status {
    let f = Function::EnterEventMode;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| match i.interface() {
            Interface::CoSimulation => i.refuse_named("fmi3EnterEventMode", "hasEventMode=\"false\""),
            Interface::ModelExchange => i.switch_mode(f, crate::fmi2::InstanceState::EventMode),
        })
    }
}

/// # Safety
/// FMI contract of fmi3UpdateDiscreteStates: six writable out-pointers (NULL refused).
pub unsafe fn update_discrete_states<M: Model>(
    c: sys::fmi3Instance,
    flags: [*mut sys::fmi3Boolean; 5],
    next_event_time: *mut f64,
) -> sys::fmi3Status {
    let f = Function::NewDiscreteStates;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            if flags.iter().any(|p| p.is_null()) || next_event_time.is_null() {
                return i.fail(f, "an out-argument is NULL");
            }
            let mut info = crate::fmi2::sys::fmi2EventInfo::default();
            let status = i.new_discrete_states(&mut info);
            let values = [
                info.newDiscreteStatesNeeded,
                info.terminateSimulation,
                info.nominalsOfContinuousStatesChanged,
                info.valuesOfContinuousStatesChanged,
                info.nextEventTimeDefined,
            ];
            for (p, v) in flags.into_iter().zip(values) {
                *p = v != 0;
            }
            *next_event_time = info.nextEventTime;
            status
        })
    }
}

/// # Safety
/// FMI contract of fmi3CompletedIntegratorStep: two writable out-pointers (NULL refused).
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys::fmi3Instance,
    enter_event_mode: *mut sys::fmi3Boolean,
    terminate: *mut sys::fmi3Boolean,
) -> sys::fmi3Status {
    let f = Function::CompletedIntegratorStep;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return i.fail(f, "enterEventMode or terminateSimulation is NULL");
            }
            let (mut event, mut stop) = (0, 0);
            let status = i.completed_integrator_step(&mut event, &mut stop);
            (*enter_event_mode, *terminate) = (event != 0, stop != 0);
            status
        })
    }
}

/// fmi3GetNumberOfContinuousStates and fmi3GetNumberOfEventIndicators (`states`: the
/// former), for a Model Exchange instance.
///
/// # Safety
/// `n` is writable or NULL (refused).
pub unsafe fn count<M: Model>(
    c: sys::fmi3Instance,
    name: &'static str,
    states: bool,
    n: *mut usize,
) -> sys::fmi3Status {
    let f = if states { Function::GetContinuousStates } else { Function::GetEventIndicators };
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| {
            if i.interface() != Interface::ModelExchange {
                return i.refuse_named(name, "a Model Exchange function, but the instance is for Co-Simulation");
            }
            if n.is_null() {
                return i.fail_named(name, "the count's pointer is NULL");
            }
            *n = if states { i.continuous_state_count() } else { M::EVENT_INDICATORS };
            Status::Ok
        })
    }
}

/// A function whose state check no call sequence of this FMU passes (fmi3EnterStepMode
/// without event mode, fmi3ExitConfigurationMode without configuration mode): the check's
/// refusal, or `why` should it ever pass.
///
/// # Safety
/// As [`refuse`].
pub unsafe fn checked_refusal<M: Model>(c: sys::fmi3Instance, f: Function, why: &'static str) -> sys::fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(FMI3, c, f, |i| match i.enter(f) {
            Err(s) => s,
            Ok(()) => i.fail(f, why),
        })
    }
}

/// One FMI 3.0 function this FMU refuses, for [`export_fmi3!`]: its arguments after the
/// instance are not read.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_refused {
    ($model:ty, $name:ident($($arg:ident: $t:ty),* $(,)?), $why:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::fmi3::sys::fmi3Instance,
            $($arg: $t),*
        ) -> $crate::fmi3::sys::fmi3Status {
            $(let _ = $arg;)*
            unsafe { $crate::fmi3::ffi::refuse::<$model>(c, stringify!($name), $why) }
        }
    };
}

/// One `fmi3Get{Type}`/`fmi3Set{Type}` of a type the model has no variables of, for
/// [`export_fmi3!`]: `$pointer` is the values' pointer type, `$reading` whether it gets.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_absent_type {
    ($model:ty, $name:ident, $pointer:ty, $type_name:literal, $reading:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: $crate::fmi3::sys::fmi3Instance,
            vr: *const $crate::fmi3::sys::fmi3ValueReference,
            n: usize,
            _values: $pointer,
            _n_values: usize,
        ) -> $crate::fmi3::sys::fmi3Status {
            unsafe { $crate::fmi3::ffi::absent::<$model>(c, stringify!($name), $type_name, $reading, vr, n) }
        }
    };
}

/// The 75 `fmi3*` C functions of an FMI 3.0 Co-Simulation FMU for `$model`, beside
/// [`crate::export_fmi2!`]'s in the same library (the names do not collide; each standard's
/// functions accept only the instances they created).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        const _: () = {
            use ::std::ffi::c_char;
            use $crate::fmi2::ffi as ffi2;
            use $crate::fmi2::state::Function as F;
            use $crate::fmi3::ffi::{self as ffi, FMI3};
            use $crate::fmi3::sys;
            type M = $model;
            type I<T> = $crate::fmi2::Instance<T>;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVersion() -> *const c_char {
                ffi::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: sys::fmi3Instance,
                on: sys::fmi3Boolean,
                n: usize,
                categories: *const sys::fmi3String,
            ) -> sys::fmi3Status {
                unsafe { ffi2::set_debug_logging::<M>(FMI3, c, on as i32, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: sys::fmi3String,
                token: sys::fmi3String,
                _resources: sys::fmi3String,
                _visible: sys::fmi3Boolean,
                logging_on: sys::fmi3Boolean,
                environment: sys::fmi3InstanceEnvironment,
                log: sys::fmi3LogMessageCallback,
            ) -> sys::fmi3Instance {
                unsafe { ffi::instantiate_model_exchange::<M>(name, token, logging_on, environment, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: sys::fmi3String,
                token: sys::fmi3String,
                resources: sys::fmi3String,
                visible: sys::fmi3Boolean,
                logging_on: sys::fmi3Boolean,
                event_mode_used: sys::fmi3Boolean,
                early_return_allowed: sys::fmi3Boolean,
                required: *const sys::fmi3ValueReference,
                n_required: usize,
                environment: sys::fmi3InstanceEnvironment,
                log: sys::fmi3LogMessageCallback,
                intermediate: sys::fmi3IntermediateUpdateCallback,
            ) -> sys::fmi3Instance {
                unsafe {
                    ffi::instantiate_co_simulation::<M>(
                        name,
                        token,
                        resources,
                        visible,
                        logging_on,
                        event_mode_used,
                        early_return_allowed,
                        required,
                        n_required,
                        environment,
                        log,
                        intermediate,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: sys::fmi3String,
                _token: sys::fmi3String,
                _resources: sys::fmi3String,
                _visible: sys::fmi3Boolean,
                _logging_on: sys::fmi3Boolean,
                environment: sys::fmi3InstanceEnvironment,
                log: sys::fmi3LogMessageCallback,
                _clock_update: sys::fmi3ClockUpdateCallback,
                _lock: sys::fmi3LockPreemptionCallback,
                _unlock: sys::fmi3UnlockPreemptionCallback,
            ) -> sys::fmi3Instance {
                unsafe { ffi::refuse_instantiation("fmi3InstantiateScheduledExecution", name, environment, log) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: sys::fmi3Instance) {
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: sys::fmi3Instance,
                tolerance_defined: sys::fmi3Boolean,
                tolerance: f64,
                start_time: f64,
                stop_time_defined: sys::fmi3Boolean,
                stop_time: f64,
            ) -> sys::fmi3Status {
                unsafe {
                    ffi::enter_initialization_mode::<M>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start_time,
                        stop_time_defined,
                        stop_time,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi2::simple::<M>(FMI3, c, F::ExitInitializationMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi::enter_event_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi2::simple::<M>(FMI3, c, F::Terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi2::simple::<M>(FMI3, c, F::Reset) }
            }
            $crate::fmi3_absent_type!(M, fmi3GetFloat32, *mut f32, "Float32", true);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *mut f64,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::get::<M, f64>(c, F::GetReal, vr, n, values, n_values, I::<M>::get_float64) }
            }
            $crate::fmi3_absent_type!(M, fmi3GetInt8, *mut i8, "Int8", true);
            $crate::fmi3_absent_type!(M, fmi3GetUInt8, *mut u8, "UInt8", true);
            $crate::fmi3_absent_type!(M, fmi3GetInt16, *mut i16, "Int16", true);
            $crate::fmi3_absent_type!(M, fmi3GetUInt16, *mut u16, "UInt16", true);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *mut i32,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::get::<M, i32>(c, F::GetInteger, vr, n, values, n_values, I::<M>::get_int32) }
            }
            $crate::fmi3_absent_type!(M, fmi3GetUInt32, *mut u32, "UInt32", true);
            $crate::fmi3_absent_type!(M, fmi3GetInt64, *mut i64, "Int64", true);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *mut u64,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::get::<M, u64>(c, F::GetInteger, vr, n, values, n_values, I::<M>::get_uint64) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *mut bool,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::get::<M, bool>(c, F::GetBoolean, vr, n, values, n_values, I::<M>::get_bool) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *mut sys::fmi3String,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::get::<M, sys::fmi3String>(c, F::GetString, vr, n, values, n_values, I::<M>::get_string) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                _sizes: *mut usize,
                _values: *mut sys::fmi3Binary,
                _n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::absent::<M>(c, "fmi3GetBinary", "Binary", true, vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                _values: *mut sys::fmi3Clock,
            ) -> sys::fmi3Status {
                unsafe { ffi::absent::<M>(c, "fmi3GetClock", "Clock", true, vr, n) }
            }
            $crate::fmi3_absent_type!(M, fmi3SetFloat32, *const f32, "Float32", false);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *const f64,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::set::<M, f64>(c, F::SetReal, vr, n, values, n_values, I::<M>::set_float64) }
            }
            $crate::fmi3_absent_type!(M, fmi3SetInt8, *const i8, "Int8", false);
            $crate::fmi3_absent_type!(M, fmi3SetUInt8, *const u8, "UInt8", false);
            $crate::fmi3_absent_type!(M, fmi3SetInt16, *const i16, "Int16", false);
            $crate::fmi3_absent_type!(M, fmi3SetUInt16, *const u16, "UInt16", false);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *const i32,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::set::<M, i32>(c, F::SetInteger, vr, n, values, n_values, I::<M>::set_int32) }
            }
            $crate::fmi3_absent_type!(M, fmi3SetUInt32, *const u32, "UInt32", false);
            $crate::fmi3_absent_type!(M, fmi3SetInt64, *const i64, "Int64", false);
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *const u64,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::set::<M, u64>(c, F::SetInteger, vr, n, values, n_values, I::<M>::set_uint64) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *const bool,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::set::<M, bool>(c, F::SetBoolean, vr, n, values, n_values, I::<M>::set_bool) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                values: *const sys::fmi3String,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::set_string::<M>(c, vr, n, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                _sizes: *const usize,
                _values: *const sys::fmi3Binary,
                _n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::absent::<M>(c, "fmi3SetBinary", "Binary", false, vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                _values: *const sys::fmi3Clock,
            ) -> sys::fmi3Status {
                unsafe { ffi::absent::<M>(c, "fmi3SetClock", "Clock", false, vr, n) }
            }
            $crate::fmi3_refused!(
                M,
                fmi3GetNumberOfVariableDependencies(
                    vr: sys::fmi3ValueReference,
                    n: *mut usize,
                ),
                "providesPerElementDependencies=\"false\""
            );
            $crate::fmi3_refused!(
                M,
                fmi3GetVariableDependencies(
                    dependent: sys::fmi3ValueReference,
                    element_dependent: *mut usize,
                    independents: *mut sys::fmi3ValueReference,
                    element_independents: *mut usize,
                    kinds: *mut sys::fmi3DependencyKind,
                    n: usize,
                ),
                "providesPerElementDependencies=\"false\""
            );
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: sys::fmi3Instance,
                state: *mut sys::fmi3FMUState,
            ) -> sys::fmi3Status {
                unsafe { ffi2::fmu_state_slot::<M>(FMI3, c, F::GetFmuState, state, I::<M>::get_fmu_state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(
                c: sys::fmi3Instance,
                state: sys::fmi3FMUState,
            ) -> sys::fmi3Status {
                unsafe { ffi2::set_fmu_state::<M>(FMI3, c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: sys::fmi3Instance,
                state: *mut sys::fmi3FMUState,
            ) -> sys::fmi3Status {
                unsafe { ffi2::fmu_state_slot::<M>(FMI3, c, F::FreeFmuState, state, I::<M>::free_fmu_state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: sys::fmi3Instance,
                state: sys::fmi3FMUState,
                size: *mut usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::serialized_fmu_state_size::<M>(FMI3, c, state, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: sys::fmi3Instance,
                state: sys::fmi3FMUState,
                bytes: *mut sys::fmi3Byte,
                size: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::serialize_fmu_state::<M>(FMI3, c, state, bytes as *mut _, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: sys::fmi3Instance,
                bytes: *const sys::fmi3Byte,
                size: usize,
                state: *mut sys::fmi3FMUState,
            ) -> sys::fmi3Status {
                unsafe { ffi2::deserialize_fmu_state::<M>(FMI3, c, bytes as *const _, size, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: sys::fmi3Instance,
                unknowns: *const sys::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const sys::fmi3ValueReference,
                n_knowns: usize,
                seed: *const f64,
                n_seed: usize,
                sensitivity: *mut f64,
                n_sensitivity: usize,
            ) -> sys::fmi3Status {
                let (unknowns, knowns) = ((unknowns, n_unknowns), (knowns, n_knowns));
                unsafe {
                    ffi2::directional_derivative::<M>(
                        FMI3,
                        c,
                        unknowns,
                        knowns,
                        (seed, n_seed),
                        (sensitivity, n_sensitivity),
                    )
                }
            }
            $crate::fmi3_refused!(
                M,
                fmi3GetAdjointDerivative(
                    unknowns: *const sys::fmi3ValueReference,
                    n_unknowns: usize,
                    knowns: *const sys::fmi3ValueReference,
                    n_knowns: usize,
                    seed: *const f64,
                    n_seed: usize,
                    sensitivity: *mut f64,
                    n_sensitivity: usize,
                ),
                "providesAdjointDerivatives=\"false\""
            );
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi::enter_configuration_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi::exit_configuration_mode::<M>(c) }
            }
            $crate::fmi3_refused!(
                M,
                fmi3GetIntervalDecimal(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    intervals: *mut f64,
                    qualifiers: *mut sys::fmi3IntervalQualifier,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3GetIntervalFraction(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    counters: *mut u64,
                    resolutions: *mut u64,
                    qualifiers: *mut sys::fmi3IntervalQualifier,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3GetShiftDecimal(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    shifts: *mut f64,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3GetShiftFraction(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    counters: *mut u64,
                    resolutions: *mut u64,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3SetIntervalDecimal(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    intervals: *const f64,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3SetIntervalFraction(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    counters: *const u64,
                    resolutions: *const u64,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3SetShiftDecimal(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    shifts: *const f64,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(
                M,
                fmi3SetShiftFraction(
                    vr: *const sys::fmi3ValueReference,
                    n: usize,
                    counters: *const u64,
                    resolutions: *const u64,
                ),
                "this FMU has no clocks"
            );
            $crate::fmi3_refused!(M, fmi3EvaluateDiscreteStates(), "this FMU has no clocks");
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: sys::fmi3Instance,
                need_update: *mut sys::fmi3Boolean,
                terminate: *mut sys::fmi3Boolean,
                nominals_changed: *mut sys::fmi3Boolean,
                values_changed: *mut sys::fmi3Boolean,
                next_defined: *mut sys::fmi3Boolean,
                next: *mut f64,
            ) -> sys::fmi3Status {
                unsafe {
                    ffi::update_discrete_states::<M>(
                        c,
                        [need_update, terminate, nominals_changed, values_changed, next_defined],
                        next,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe { ffi2::simple::<M>(FMI3, c, F::EnterContinuousTimeMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: sys::fmi3Instance,
                _no_set_prior: sys::fmi3Boolean,
                enter_event_mode: *mut sys::fmi3Boolean,
                terminate: *mut sys::fmi3Boolean,
            ) -> sys::fmi3Status {
                unsafe { ffi::completed_integrator_step::<M>(c, enter_event_mode, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: sys::fmi3Instance, time: f64) -> sys::fmi3Status {
                unsafe { ffi2::set_time::<M>(FMI3, c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: sys::fmi3Instance,
                x: *const f64,
                n: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::set_continuous_states::<M>(FMI3, c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: sys::fmi3Instance,
                dx: *mut f64,
                n: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::get_array::<M>(FMI3, c, F::GetDerivatives, dx, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: sys::fmi3Instance,
                z: *mut f64,
                n: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::get_array::<M>(FMI3, c, F::GetEventIndicators, z, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: sys::fmi3Instance,
                x: *mut f64,
                n: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::get_array::<M>(FMI3, c, F::GetContinuousStates, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: sys::fmi3Instance,
                nominals: *mut f64,
                n: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi2::get_array::<M>(FMI3, c, F::GetNominalsOfContinuousStates, nominals, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: sys::fmi3Instance,
                n: *mut usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::count::<M>(c, "fmi3GetNumberOfEventIndicators", false, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: sys::fmi3Instance,
                n: *mut usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::count::<M>(c, "fmi3GetNumberOfContinuousStates", true, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: sys::fmi3Instance) -> sys::fmi3Status {
                unsafe {
                    ffi::checked_refusal::<M>(c, F::EnterStepMode, "no event mode to leave (hasEventMode=\"false\")")
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                c: sys::fmi3Instance,
                vr: *const sys::fmi3ValueReference,
                n: usize,
                orders: *const i32,
                values: *mut f64,
                n_values: usize,
            ) -> sys::fmi3Status {
                unsafe { ffi::get_output_derivatives::<M>(c, vr, n, orders, values, n_values) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: sys::fmi3Instance,
                time: f64,
                step: f64,
                _no_set_fmu_state_prior: sys::fmi3Boolean,
                event_handling_needed: *mut sys::fmi3Boolean,
                terminate_simulation: *mut sys::fmi3Boolean,
                early_return: *mut sys::fmi3Boolean,
                last_successful_time: *mut f64,
            ) -> sys::fmi3Status {
                unsafe {
                    ffi::do_step::<M>(
                        c,
                        time,
                        step,
                        event_handling_needed,
                        terminate_simulation,
                        early_return,
                        last_successful_time,
                    )
                }
            }
            $crate::fmi3_refused!(
                M,
                fmi3ActivateModelPartition(
                    clock: sys::fmi3ValueReference,
                    time: f64,
                ),
                "no Scheduled Execution"
            );
        };
    };
}

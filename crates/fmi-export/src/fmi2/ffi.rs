//! The C boundary: the only place where raw pointers are turned into Rust values.
//!
//! Every function here looks the component up among the live instances before reading it
//! ([`Instance::from_component`]), null-checks each other pointer before use, bounds array lengths, decodes
//! strings as UTF-8, and runs the safe [`Instance`] method inside `catch_unwind`, so neither
//! a bad argument nor a bug of ours can unwind into, or crash, the host. [`export_fmi2!`]
//! generates the 34 `fmi2*` symbols that call these functions for a concrete model.

use super::Model;
use super::instance::Instance;
use super::logger::Status;
use super::state::{Function, Standard};
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub use super::sys;

/// Arrays longer than this cannot come from a real caller (the model has a few dozen
/// variables); refusing them keeps a garbage length from walking over memory.
pub const MAX_ARRAY_LENGTH: usize = 1 << 24;

const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;

/// The standard of the `fmi2*` exports, for the helpers both standards share.
pub const FMI2: Standard = Standard::Fmi2;

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Runs `body` on the instance behind `c`, turning a panic into fmi2Error. A `c` that is not
/// a live instance of this library is refused with fmi2Error before it is read; there is no
/// logger to say so through.
///
/// # Safety
/// No other call on the same instance runs at the same time.
unsafe fn with<M: Model>(
    c: sys::fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { with_in(Standard::Fmi2, c, function, body) }
}

/// [`with`] for a handle of `standard`: a live instance of the other standard is refused too.
///
/// # Safety
/// As [`with`].
pub(crate) unsafe fn with_in<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    let Some(instance) = (unsafe { Instance::<M>::from_handle(c, standard) }) else {
        return ERROR;
    };
    let instance_ptr = instance as *mut Instance<M>;
    match catch_unwind(AssertUnwindSafe(|| body(instance))) {
        Ok(status) => status.raw(),
        Err(payload) => {
            // SAFETY: the borrow given to `body` ended with the unwind; the instance itself
            // is still allocated and structurally valid (no unsafe code was interrupted).
            let instance = unsafe { &mut *instance_ptr };
            let text = panic_text(payload.as_ref());
            catch_unwind(AssertUnwindSafe(|| instance.internal_error(function, &text))).map_or(ERROR, |s| s.raw())
        }
    }
}

/// A C array as a slice, or why it is not one.
///
/// # Safety
/// If non-null, `ptr` points to at least `n` valid elements.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if n > MAX_ARRAY_LENGTH {
        return Err(format!("{what}: length {n} is implausible (more than {MAX_ARRAY_LENGTH})"));
    }
    if ptr.is_null() {
        return Err(format!("{what} is NULL but its length is {n}"));
    }
    // SAFETY: non-null, and per the contract n elements long.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// # Safety
/// As [`slice`], for writable memory.
pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if n > MAX_ARRAY_LENGTH {
        return Err(format!("{what}: length {n} is implausible (more than {MAX_ARRAY_LENGTH})"));
    }
    if ptr.is_null() {
        return Err(format!("{what} is NULL but its length is {n}"));
    }
    // SAFETY: non-null, and per the contract n elements long.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A C string as UTF-8 text; `None` for NULL or invalid UTF-8.
///
/// # Safety
/// If non-null, `ptr` points to a NUL-terminated string.
pub(crate) unsafe fn text<'a>(ptr: *const c_char) -> Option<&'a str> {
    if ptr.is_null() {
        return None;
    }
    // SAFETY: non-null and NUL-terminated per the contract.
    unsafe { CStr::from_ptr(ptr) }.to_str().ok()
}

/// Shorthand: converts an argument or fails the call with the conversion's message.
macro_rules! arg {
    ($instance:ident, $function:expr, $conversion:expr) => {
        match $conversion {
            Ok(v) => v,
            Err(e) => return $instance.fail($function, &e),
        }
    };
}
pub(crate) use arg;

pub fn types_platform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr() as *const c_char
}

pub fn version() -> *const c_char {
    sys::fmi2Version.as_ptr() as *const c_char
}

/// # Safety
/// The arguments of fmi2Instantiate: C strings or NULL, a callback struct or NULL.
pub unsafe fn instantiate<M: Model>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    guid: sys::fmi2String,
    resource_location: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    visible: sys::fmi2Boolean,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut(); // nowhere to report to
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: non-null; the host owns the struct for the duration of the call, and the
        // logger and environment pointers are copied out of it.
        let callbacks = unsafe { &*functions };
        // SAFETY: C strings or NULL per the FMI contract.
        let (name, guid, resources) = unsafe { (text(instance_name), text(guid), text(resource_location)) };
        Instance::<M>::instantiate(
            name,
            fmu_type,
            guid,
            resources,
            callbacks.logger,
            callbacks.componentEnvironment,
            visible != 0,
            logging_on != 0,
        )
    }));
    match result {
        Ok(Some(instance)) => Instance::into_component(instance),
        _ => std::ptr::null_mut(),
    }
}

/// # Safety
/// No other call on the same instance runs at the same time; `c` is dangling afterwards.
pub unsafe fn free_instance<M: Model>(c: sys::fmi2Component) {
    // SAFETY: forwarded contract; a `c` that is not a live instance is left alone.
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe { Instance::<M>::free_component(c) }));
}

/// # Safety
/// FMI contract of fmi2SetDebugLogging.
pub unsafe fn set_debug_logging<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    on: sys::fmi2Boolean,
    n: usize,
    categories: *const sys::fmi2String,
) -> sys::fmi2Status {
    let f = Function::SetDebugLogging;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let pointers = arg!(i, f, slice(categories, n, "categories[]"));
            let mut names = Vec::with_capacity(n);
            for &p in pointers {
                match text(p) {
                    Some(s) => names.push(s.to_string()),
                    None => return i.fail(f, "a category name is NULL or not UTF-8"),
                }
            }
            i.set_debug_logging(on != 0, &names)
        })
    }
}

/// # Safety
/// FMI contract of fmi2SetupExperiment.
pub unsafe fn setup_experiment<M: Model>(
    c: sys::fmi2Component,
    tolerance_defined: sys::fmi2Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: sys::fmi2Boolean,
    stop_time: f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Function::SetupExperiment, |i| {
            i.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start_time,
                (stop_time_defined != 0).then_some(stop_time),
            )
        })
    }
}

/// # Safety
/// `c` is any pointer (see [`with`]), with no other call on its instance running.
pub unsafe fn simple<M: Model>(standard: Standard, c: sys::fmi2Component, f: Function) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| match f {
            Function::EnterInitializationMode => i.enter_initialization_mode(),
            Function::ExitInitializationMode => i.exit_initialization_mode(),
            Function::Terminate => i.terminate(),
            Function::Reset => i.reset(),
            Function::CancelStep => i.unsupported(f, "canRunAsynchronuously=\"false\""),
            Function::EnterEventMode => i.switch_mode(f, crate::fmi2::InstanceState::EventMode),
            Function::EnterContinuousTimeMode => i.switch_mode(f, crate::fmi2::InstanceState::ContinuousTimeMode),
            _ => i.internal_error(f, "not a function without arguments"),
        })
    }
}

/// Getters: value references in, values out.
///
/// # Safety
/// FMI contract of fmi2Get*: `vr` and `value` point to `n` elements (or are unused if n = 0).
pub unsafe fn get<M: Model, T>(
    standard: Standard,
    c: sys::fmi2Component,
    f: Function,
    vr: *const sys::fmi2ValueReference,
    n: usize,
    value: *mut T,
    get: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let vrs = arg!(i, f, slice(vr, n, "vr[]"));
            let values = arg!(i, f, slice_mut(value, n, "value[]"));
            get(i, vrs, values)
        })
    }
}

/// Setters of numbers and booleans.
///
/// # Safety
/// FMI contract of fmi2Set*: `vr` and `value` point to `n` elements (or are unused if n = 0).
pub unsafe fn set<M: Model, T>(
    standard: Standard,
    c: sys::fmi2Component,
    f: Function,
    vr: *const sys::fmi2ValueReference,
    n: usize,
    value: *const T,
    set: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let vrs = arg!(i, f, slice(vr, n, "vr[]"));
            let values = arg!(i, f, slice(value, n, "value[]"));
            set(i, vrs, values)
        })
    }
}

/// fmi2SetRealInputDerivatives.
///
/// # Safety
/// FMI contract: `vr`, `order` and `value` point to `n` elements (or are unused if n = 0).
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    n: usize,
    order: *const sys::fmi2Integer,
    value: *const sys::fmi2Real,
) -> sys::fmi2Status {
    let f = Function::SetRealInputDerivatives;
    // SAFETY: forwarded contract.
    unsafe {
        set::<M, f64>(FMI2, c, f, vr, n, value, |i, vrs, values| {
            let orders = arg!(i, f, slice(order, n, "order[]"));
            i.set_real_input_derivatives(vrs, orders, values)
        })
    }
}

/// fmi2GetRealOutputDerivatives.
///
/// # Safety
/// FMI contract: `vr`, `order` and `value` point to `n` elements (or are unused if n = 0).
pub unsafe fn get_real_output_derivatives<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    n: usize,
    order: *const sys::fmi2Integer,
    value: *mut sys::fmi2Real,
) -> sys::fmi2Status {
    let f = Function::GetRealOutputDerivatives;
    if M::MAX_OUTPUT_DERIVATIVE_ORDER < 1 {
        // SAFETY: forwarded contract; the refused call's own arguments are not touched.
        return unsafe { unsupported::<M>(standard, c, f, "maxOutputDerivativeOrder=\"0\"") };
    }
    // SAFETY: forwarded contract.
    unsafe {
        get::<M, f64>(standard, c, f, vr, n, value, |i, vrs, values| {
            let orders = arg!(i, f, slice(order, n, "order[]"));
            i.get_real_output_derivatives(vrs, orders, values)
        })
    }
}

/// # Safety
/// FMI contract of fmi2SetString.
pub unsafe fn set_string<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    n: usize,
    value: *const sys::fmi2String,
) -> sys::fmi2Status {
    let f = Function::SetString;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let vrs = arg!(i, f, slice(vr, n, "vr[]"));
            let pointers = arg!(i, f, slice(value, n, "value[]"));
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

/// # Safety
/// FMI contract of fmi2GetFMUstate / fmi2FreeFMUstate: `state` points to an fmi2FMUstate.
pub unsafe fn fmu_state_slot<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    f: Function,
    state: *mut sys::fmi2FMUstate,
    act: fn(&mut Instance<M>, &mut sys::fmi2FMUstate) -> Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            if state.is_null() {
                return i.fail(f, "FMUstate is NULL");
            }
            act(i, &mut *state)
        })
    }
}

/// # Safety
/// FMI contract of fmi2SetFMUstate.
pub unsafe fn set_fmu_state<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract; the state pointer is only compared, never dereferenced
    // unless the instance owns it.
    unsafe { with_in::<M>(standard, c, Function::SetFmuState, |i| i.set_fmu_state(state)) }
}

/// # Safety
/// FMI contract of fmi2SerializedFMUstateSize.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    let f = Function::SerializedFmuStateSize;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            if size.is_null() {
                return i.fail(f, "size is NULL");
            }
            i.serialized_fmu_state_size(state, &mut *size)
        })
    }
}

/// # Safety
/// FMI contract of fmi2SerializeFMUstate: `buffer` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    buffer: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    let f = Function::SerializeFmuState;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let bytes = arg!(i, f, slice_mut(buffer as *mut u8, size, "serializedState[]"));
            i.serialize_fmu_state(state, bytes)
        })
    }
}

/// # Safety
/// FMI contract of fmi2DeSerializeFMUstate: `bytes` holds `size` bytes, `state` points to
/// an fmi2FMUstate.
pub unsafe fn deserialize_fmu_state<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    bytes: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    let f = Function::DeserializeFmuState;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let data = arg!(i, f, slice(bytes as *const u8, size, "serializedState[]"));
            if state.is_null() {
                return i.fail(f, "FMUstate is NULL");
            }
            i.deserialize_fmu_state(data, &mut *state)
        })
    }
}

/// fmi2GetDirectionalDerivative and fmi3GetDirectionalDerivative: value references and their
/// counts, the seed (as long as the knowns) and the sensitivities (as the unknowns).
///
/// # Safety
/// Each pointer holds its count of elements, or is NULL (refused).
pub unsafe fn directional_derivative<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    unknowns: (*const u32, usize),
    knowns: (*const u32, usize),
    seed: (*const f64, usize),
    out: (*mut f64, usize),
) -> sys::fmi2Status {
    let f = Function::GetDirectionalDerivative;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let u = arg!(i, f, slice(unknowns.0, unknowns.1, "unknowns[]"));
            let k = arg!(i, f, slice(knowns.0, knowns.1, "knowns[]"));
            let s = arg!(i, f, slice(seed.0, seed.1, "seed[]"));
            let o = arg!(i, f, slice_mut(out.0, out.1, "sensitivity[]"));
            i.get_directional_derivative(u, k, s, o)
        })
    }
}

/// # Safety
/// `c` is any pointer (see [`with`]), with no other call on its instance running.
pub unsafe fn unsupported<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    f: Function,
    flag: &'static str,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract; the refused call's own arguments are not touched.
    unsafe { with_in::<M>(standard, c, f, |i| i.unsupported(f, flag)) }
}

/// fmi2NewDiscreteStates.
///
/// # Safety
/// `c` is any pointer (see [`with`]); `info` is null or writable.
pub unsafe fn new_discrete_states<M: Model>(c: sys::fmi2Component, info: *mut sys::fmi2EventInfo) -> sys::fmi2Status {
    let f = Function::NewDiscreteStates;
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, f, |i| {
            if info.is_null() {
                return i.fail(f, "fmi2EventInfo is NULL");
            }
            i.new_discrete_states(&mut *info)
        })
    }
}

/// # Safety
/// `c` is any pointer (see [`with`]); the two flags are null or writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: sys::fmi2Component,
    enter_event_mode: *mut sys::fmi2Boolean,
    terminate: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    let f = Function::CompletedIntegratorStep;
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, f, |i| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return i.fail(f, "enterEventMode or terminateSimulation is NULL");
            }
            i.completed_integrator_step(&mut *enter_event_mode, &mut *terminate)
        })
    }
}

/// # Safety
/// `c` is any pointer (see [`with`]), with no other call on its instance running.
pub unsafe fn set_time<M: Model>(standard: Standard, c: sys::fmi2Component, time: f64) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { with_in::<M>(standard, c, Function::SetTime, |i| i.set_time(time)) }
}

/// fmi2SetContinuousStates.
///
/// # Safety
/// `x` points to `n` values (or is unused if n = 0).
pub unsafe fn set_continuous_states<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    x: *const f64,
    n: usize,
) -> sys::fmi2Status {
    let f = Function::SetContinuousStates;
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let x = arg!(i, f, slice(x, n, "x[]"));
            i.set_continuous_states(x)
        })
    }
}

/// fmi2GetDerivatives, fmi2GetEventIndicators, fmi2GetContinuousStates,
/// fmi2GetNominalsOfContinuousStates: an array of `n` values out.
///
/// # Safety
/// `out` points to `n` writable values (or is unused if n = 0).
pub unsafe fn get_array<M: Model>(
    standard: Standard,
    c: sys::fmi2Component,
    f: Function,
    out: *mut f64,
    n: usize,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_in::<M>(standard, c, f, |i| {
            let out = arg!(i, f, slice_mut(out, n, "the output array"));
            match f {
                Function::GetDerivatives => i.get_derivatives(out),
                Function::GetEventIndicators => i.get_event_indicators(out),
                _ => i.get_states(f, out),
            }
        })
    }
}

/// # Safety
/// FMI contract of fmi2DoStep.
pub unsafe fn do_step<M: Model>(c: sys::fmi2Component, time: f64, step: f64) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { with::<M>(c, Function::DoStep, |i| i.do_step(time, step)) }
}

/// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus.
///
/// # Safety
/// `c` is any pointer (see [`with`]); `value` is null or writable.
pub unsafe fn other_status<M: Model, T>(
    c: sys::fmi2Component,
    f: Function,
    kind: sys::fmi2StatusKind,
    value: *mut T,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, f, |i| {
            if value.is_null() {
                return i.fail(f, "value is NULL");
            }
            i.get_other_status(f, kind)
        })
    }
}

/// # Safety
/// FMI contract of fmi2GetRealStatus.
pub unsafe fn real_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut f64,
) -> sys::fmi2Status {
    let f = Function::GetRealStatus;
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, f, |i| {
            if value.is_null() {
                return i.fail(f, "value is NULL");
            }
            i.get_real_status(kind, &mut *value)
        })
    }
}

/// # Safety
/// FMI contract of fmi2GetBooleanStatus.
pub unsafe fn boolean_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    let f = Function::GetBooleanStatus;
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, f, |i| {
            if value.is_null() {
                return i.fail(f, "value is NULL");
            }
            i.get_boolean_status(kind, &mut *value)
        })
    }
}

/// Exports the FMI 2.0 C API for a [`Model`] type: the 34 functions of Co-Simulation and the
/// 10 of Model Exchange (a model without Model Exchange refuses fmi2ModelExchange at
/// fmi2Instantiate, so those are never reached).
///
/// Invoke it once, in the crate that builds the FMU's cdylib. Each export only forwards:
/// all checks live in [`crate::fmi2::ffi`] and the instance. The signatures are checked at
/// compile time against the function types of [`crate::fmi2::sys`], which a unit test
/// checks against the official headers.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        const _: () = {
            use ::std::ffi::c_char;
            use $crate::fmi2::ffi::{self as ffi, sys};
            use $crate::fmi2::instance::Instance as I;
            use $crate::fmi2::state::Function as F;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                ffi::types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                ffi::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: sys::fmi2Component,
                on: sys::fmi2Boolean,
                n: usize,
                cats: *const sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { ffi::set_debug_logging::<M>(ffi::FMI2, c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: sys::fmi2String,
                kind: sys::fmi2Type,
                guid: sys::fmi2String,
                resources: sys::fmi2String,
                functions: *const sys::fmi2CallbackFunctions,
                visible: sys::fmi2Boolean,
                logging_on: sys::fmi2Boolean,
            ) -> sys::fmi2Component {
                unsafe { ffi::instantiate::<M>(name, kind, guid, resources, functions, visible, logging_on) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: sys::fmi2Component) {
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: sys::fmi2Component,
                tol_defined: sys::fmi2Boolean,
                tol: sys::fmi2Real,
                start: sys::fmi2Real,
                stop_defined: sys::fmi2Boolean,
                stop: sys::fmi2Real,
            ) -> sys::fmi2Status {
                unsafe { ffi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::EnterInitializationMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::ExitInitializationMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::Terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::Reset) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *mut sys::fmi2Real,
            ) -> sys::fmi2Status {
                unsafe { ffi::get::<M, sys::fmi2Real>(ffi::FMI2, c, F::GetReal, vr, n, value, I::<M>::get_real) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *mut sys::fmi2Integer,
            ) -> sys::fmi2Status {
                unsafe {
                    ffi::get::<M, sys::fmi2Integer>(ffi::FMI2, c, F::GetInteger, vr, n, value, I::<M>::get_integer)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *mut sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe {
                    ffi::get::<M, sys::fmi2Boolean>(ffi::FMI2, c, F::GetBoolean, vr, n, value, I::<M>::get_boolean)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *mut sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { ffi::get::<M, sys::fmi2String>(ffi::FMI2, c, F::GetString, vr, n, value, I::<M>::get_string) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *const sys::fmi2Real,
            ) -> sys::fmi2Status {
                unsafe { ffi::set::<M, sys::fmi2Real>(ffi::FMI2, c, F::SetReal, vr, n, value, I::<M>::set_real) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *const sys::fmi2Integer,
            ) -> sys::fmi2Status {
                unsafe {
                    ffi::set::<M, sys::fmi2Integer>(ffi::FMI2, c, F::SetInteger, vr, n, value, I::<M>::set_integer)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *const sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe {
                    ffi::set::<M, sys::fmi2Boolean>(ffi::FMI2, c, F::SetBoolean, vr, n, value, I::<M>::set_boolean)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                value: *const sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { ffi::set_string::<M>(ffi::FMI2, c, vr, n, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: sys::fmi2Component,
                state: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { ffi::fmu_state_slot::<M>(ffi::FMI2, c, F::GetFmuState, state, I::<M>::get_fmu_state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: sys::fmi2Component,
                state: sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { ffi::set_fmu_state::<M>(ffi::FMI2, c, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: sys::fmi2Component,
                state: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { ffi::fmu_state_slot::<M>(ffi::FMI2, c, F::FreeFmuState, state, I::<M>::free_fmu_state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: sys::fmi2Component,
                state: sys::fmi2FMUstate,
                size: *mut usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::serialized_fmu_state_size::<M>(ffi::FMI2, c, state, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: sys::fmi2Component,
                state: sys::fmi2FMUstate,
                bytes: *mut sys::fmi2Byte,
                size: usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::serialize_fmu_state::<M>(ffi::FMI2, c, state, bytes, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: sys::fmi2Component,
                bytes: *const sys::fmi2Byte,
                size: usize,
                state: *mut sys::fmi2FMUstate,
            ) -> sys::fmi2Status {
                unsafe { ffi::deserialize_fmu_state::<M>(ffi::FMI2, c, bytes, size, state) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: sys::fmi2Component,
                unknown: *const sys::fmi2ValueReference,
                n_unknown: usize,
                known: *const sys::fmi2ValueReference,
                n_known: usize,
                dv_known: *const sys::fmi2Real,
                dv_unknown: *mut sys::fmi2Real,
            ) -> sys::fmi2Status {
                let (unknowns, knowns) = ((unknown, n_unknown), (known, n_known));
                unsafe {
                    ffi::directional_derivative::<M>(
                        ffi::FMI2,
                        c,
                        unknowns,
                        knowns,
                        (dv_known, n_known),
                        (dv_unknown, n_unknown),
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::EnterEventMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: sys::fmi2Component,
                info: *mut sys::fmi2EventInfo,
            ) -> sys::fmi2Status {
                unsafe { ffi::new_discrete_states::<M>(c, info) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::EnterContinuousTimeMode) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: sys::fmi2Component,
                _no_set_fmu_state_prior: sys::fmi2Boolean,
                enter_event_mode: *mut sys::fmi2Boolean,
                terminate: *mut sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe { ffi::completed_integrator_step::<M>(c, enter_event_mode, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: sys::fmi2Component, time: sys::fmi2Real) -> sys::fmi2Status {
                unsafe { ffi::set_time::<M>(ffi::FMI2, c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: sys::fmi2Component,
                x: *const sys::fmi2Real,
                n: usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::set_continuous_states::<M>(ffi::FMI2, c, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: sys::fmi2Component,
                dx: *mut sys::fmi2Real,
                n: usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::get_array::<M>(ffi::FMI2, c, F::GetDerivatives, dx, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: sys::fmi2Component,
                z: *mut sys::fmi2Real,
                n: usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::get_array::<M>(ffi::FMI2, c, F::GetEventIndicators, z, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: sys::fmi2Component,
                x: *mut sys::fmi2Real,
                n: usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::get_array::<M>(ffi::FMI2, c, F::GetContinuousStates, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: sys::fmi2Component,
                x: *mut sys::fmi2Real,
                n: usize,
            ) -> sys::fmi2Status {
                unsafe { ffi::get_array::<M>(ffi::FMI2, c, F::GetNominalsOfContinuousStates, x, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                order: *const sys::fmi2Integer,
                value: *const sys::fmi2Real,
            ) -> sys::fmi2Status {
                unsafe { ffi::set_real_input_derivatives::<M>(c, vr, n, order, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: sys::fmi2Component,
                vr: *const sys::fmi2ValueReference,
                n: usize,
                order: *const sys::fmi2Integer,
                value: *mut sys::fmi2Real,
            ) -> sys::fmi2Status {
                unsafe { ffi::get_real_output_derivatives::<M>(ffi::FMI2, c, vr, n, order, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: sys::fmi2Component,
                time: sys::fmi2Real,
                step: sys::fmi2Real,
                _no_set_fmu_state_prior: sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe { ffi::do_step::<M>(c, time, step) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: sys::fmi2Component) -> sys::fmi2Status {
                unsafe { ffi::simple::<M>(ffi::FMI2, c, F::CancelStep) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: sys::fmi2Component,
                kind: sys::fmi2StatusKind,
                value: *mut sys::fmi2Status,
            ) -> sys::fmi2Status {
                unsafe { ffi::other_status::<M, sys::fmi2Status>(c, F::GetStatus, kind, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: sys::fmi2Component,
                kind: sys::fmi2StatusKind,
                value: *mut sys::fmi2Real,
            ) -> sys::fmi2Status {
                unsafe { ffi::real_status::<M>(c, kind, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: sys::fmi2Component,
                kind: sys::fmi2StatusKind,
                value: *mut sys::fmi2Integer,
            ) -> sys::fmi2Status {
                unsafe { ffi::other_status::<M, sys::fmi2Integer>(c, F::GetIntegerStatus, kind, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: sys::fmi2Component,
                kind: sys::fmi2StatusKind,
                value: *mut sys::fmi2Boolean,
            ) -> sys::fmi2Status {
                unsafe { ffi::boolean_status::<M>(c, kind, value) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: sys::fmi2Component,
                kind: sys::fmi2StatusKind,
                value: *mut sys::fmi2String,
            ) -> sys::fmi2Status {
                unsafe { ffi::other_status::<M, sys::fmi2String>(c, F::GetStringStatus, kind, value) }
            }

            // The standard's function types (fmi2FunctionTypes.h): a signature that drifts
            // from them does not compile.
            let _: sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            let _: sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);
            let _: sys::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
            let _: sys::fmi2InstantiateTYPE = Some(fmi2Instantiate);
            let _: sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
            let _: sys::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
            let _: sys::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
            let _: sys::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
            let _: sys::fmi2TerminateTYPE = Some(fmi2Terminate);
            let _: sys::fmi2ResetTYPE = Some(fmi2Reset);
            let _: sys::fmi2GetRealTYPE = Some(fmi2GetReal);
            let _: sys::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
            let _: sys::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
            let _: sys::fmi2GetStringTYPE = Some(fmi2GetString);
            let _: sys::fmi2SetRealTYPE = Some(fmi2SetReal);
            let _: sys::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
            let _: sys::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
            let _: sys::fmi2SetStringTYPE = Some(fmi2SetString);
            let _: sys::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
            let _: sys::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
            let _: sys::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
            let _: sys::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
            let _: sys::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
            let _: sys::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
            let _: sys::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
            let _: sys::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
            let _: sys::fmi2NewDiscreteStatesTYPE = Some(fmi2NewDiscreteStates);
            let _: sys::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
            let _: sys::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
            let _: sys::fmi2SetTimeTYPE = Some(fmi2SetTime);
            let _: sys::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
            let _: sys::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
            let _: sys::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
            let _: sys::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
            let _: sys::fmi2GetNominalsOfContinuousStatesTYPE = Some(fmi2GetNominalsOfContinuousStates);
            let _: sys::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
            let _: sys::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
            let _: sys::fmi2DoStepTYPE = Some(fmi2DoStep);
            let _: sys::fmi2CancelStepTYPE = Some(fmi2CancelStep);
            let _: sys::fmi2GetStatusTYPE = Some(fmi2GetStatus);
            let _: sys::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
            let _: sys::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
            let _: sys::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
            let _: sys::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
        };
    };
}

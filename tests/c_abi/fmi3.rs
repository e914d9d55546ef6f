//! The FMI 3.0 functions of the same library, attacked the way [`super::handles`] attacks the
//! FMI 2.0 ones: handles of the other standard, NULL and stray handles, NULL arrays and
//! out-pointers, wrong value counts. Bound with fmi-sys' loader of the official FMI 3.0 headers.

use crate::dlopen::{Inst, fmu};
use fmi_sys::fmi3 as sys3;
use std::ffi::{CStr, c_char, c_void};
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock};

const OK: sys3::fmi3Status = sys3::fmi3Status_fmi3OK;
const ERROR: sys3::fmi3Status = sys3::fmi3Status_fmi3Error;

fn lib3() -> &'static sys3::Fmi3Binding {
    static LIB: OnceLock<sys3::Fmi3Binding> = OnceLock::new();
    // SAFETY: the FMU's library, loaded a second time by path (the same mapping).
    LIB.get_or_init(|| unsafe { sys3::Fmi3Binding::new(&fmu().library) }.expect("the library loads as FMI 3.0"))
}

/// (instance name, status, message) of every FMI 3.0 log call; the environment pointer is the
/// instance's name, a static C string.
static MESSAGES: Mutex<Vec<(String, sys3::fmi3Status, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn record(
    environment: sys3::fmi3InstanceEnvironment,
    status: sys3::fmi3Status,
    _category: sys3::fmi3String,
    message: sys3::fmi3String,
) {
    // SAFETY: the environment is a static C string of ours, the message the FMU's C string.
    let (name, text) = unsafe { (CStr::from_ptr(environment as *const c_char), CStr::from_ptr(message)) };
    let entry = (name.to_string_lossy().into_owned(), status, text.to_string_lossy().into_owned());
    MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).push(entry);
}

fn messages_of(name: &str) -> Vec<String> {
    MESSAGES.lock().unwrap().iter().filter(|m| m.0 == name).map(|m| m.2.clone()).collect()
}

/// An FMI 3.0 Co-Simulation instance named `name`, logging into [`MESSAGES`] (the name is the
/// environment pointer, so it lives as long as the program).
fn instantiate3(name: &'static CStr) -> sys3::fmi3Instance {
    instantiate3_with(name, &[], None)
}

/// [`instantiate3`] with intermediate variables and an intermediate-update callback.
fn instantiate3_with(
    name: &'static CStr,
    required: &[u32],
    intermediate: sys3::fmi3IntermediateUpdateCallback,
) -> sys3::fmi3Instance {
    let environment = name.as_ptr() as *mut c_void;
    // SAFETY: valid strings, array and callbacks.
    let c = unsafe {
        lib3().fmi3InstantiateCoSimulation(
            name.as_ptr(),
            fmu().guid.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            if required.is_empty() { null() } else { required.as_ptr() },
            required.len(),
            environment,
            Some(record),
            intermediate,
        )
    };
    assert!(!c.is_null(), "fmi3InstantiateCoSimulation({name:?}) returned NULL");
    c
}

/// fmi3DoStep with every out-pointer given; the status.
fn step3(c: sys3::fmi3Instance, t: f64, h: f64) -> sys3::fmi3Status {
    let (mut event, mut terminate, mut early, mut reached) = (false, false, false, 0.0);
    // SAFETY: writable out-pointers; `c` is anything (the FMU checks it).
    unsafe { lib3().fmi3DoStep(c, t, h, true, &mut event, &mut terminate, &mut early, &mut reached) }
}

#[test]
fn each_standards_functions_refuse_the_others_instances() {
    let fmi2 = Inst::new("fmi3-foreign-2");
    let fmi3 = instantiate3(c"fmi3-foreign-3");
    let vr = [fmu().vr("rod.position")];
    let mut value = [0.0];
    // SAFETY: the handles are live instances of this library; the arrays are valid.
    unsafe {
        assert_eq!(lib3().fmi3EnterInitializationMode(fmi2.c, false, 0.0, 0.0, false, 0.0), ERROR);
        assert_eq!(lib3().fmi3GetFloat64(fmi2.c, vr.as_ptr(), 1, value.as_mut_ptr(), 1), ERROR);
        assert_eq!(step3(fmi2.c, 0.0, 1e-3), ERROR);
        assert_eq!(lib3().fmi3Reset(fmi2.c), ERROR);
        lib3().fmi3FreeInstance(fmi2.c);
        let lib2 = crate::dlopen::lib();
        assert_eq!(lib2.fmi2SetupExperiment(fmi3, 0, 0.0, 0.0, 0, 0.0), crate::dlopen::ERROR);
        assert_eq!(lib2.fmi2GetReal(fmi3, vr.as_ptr(), 1, value.as_mut_ptr()), crate::dlopen::ERROR);
        lib2.fmi2FreeInstance(fmi3);
    }
    // Neither free touched the other standard's instance: both still run.
    fmi2.initialize(None);
    assert_eq!(fmi2.step(0.0, 1e-3), crate::dlopen::OK);
    // SAFETY: a live FMI 3.0 instance.
    unsafe {
        assert_eq!(lib3().fmi3EnterInitializationMode(fmi3, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3ExitInitializationMode(fmi3), OK);
        assert_eq!(step3(fmi3, 0.0, 1e-3), OK);
        lib3().fmi3FreeInstance(fmi3);
    }
}

#[test]
fn null_and_stray_handles_are_refused_without_being_read() {
    let stray = Box::into_raw(Box::new([0u64; 64])) as sys3::fmi3Instance;
    let vr = [fmu().vr("rod.position")];
    let mut value = [0.0];
    for c in [null_mut(), stray, 8 as sys3::fmi3Instance, (stray as usize + 1) as sys3::fmi3Instance] {
        // SAFETY: the FMU must refuse `c` before reading through it.
        unsafe {
            assert_eq!(lib3().fmi3GetFloat64(c, vr.as_ptr(), 1, value.as_mut_ptr(), 1), ERROR);
            assert_eq!(lib3().fmi3SetFloat64(c, vr.as_ptr(), 1, value.as_ptr(), 1), ERROR);
            assert_eq!(lib3().fmi3ExitInitializationMode(c), ERROR);
            assert_eq!(lib3().fmi3Terminate(c), ERROR);
            assert_eq!(lib3().fmi3EnterEventMode(c), ERROR);
            assert_eq!(lib3().fmi3GetFloat32(c, vr.as_ptr(), 1, null_mut(), 1), ERROR);
            assert_eq!(step3(c, 0.0, 1e-3), ERROR);
            let mut n = 7;
            assert_eq!(lib3().fmi3GetNumberOfContinuousStates(c, &mut n), ERROR);
            assert_eq!(n, 7, "nothing written");
            assert_eq!(lib3().fmi3SetTime(c, 0.0), ERROR);
            assert_eq!(lib3().fmi3GetContinuousStateDerivatives(c, value.as_mut_ptr(), 1), ERROR);
            lib3().fmi3FreeInstance(c);
        }
    }
    // SAFETY: the box leaked above, untouched by the FMU.
    drop(unsafe { Box::from_raw(stray as *mut [u64; 64]) });
}

#[test]
fn null_arrays_out_pointers_and_counts_are_refused_and_logged() {
    let name = "fmi3-null-arguments";
    let c = instantiate3(c"fmi3-null-arguments");
    let vr = [fmu().vr("rod.position")];
    let mut value = [0.0];
    // SAFETY: a live instance; the NULL arguments are what is tested.
    unsafe {
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3GetFloat64(c, null(), 1, value.as_mut_ptr(), 1), ERROR);
        assert_eq!(lib3().fmi3Reset(c), OK);
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3GetFloat64(c, vr.as_ptr(), 1, null_mut(), 1), ERROR);
        assert_eq!(lib3().fmi3Reset(c), OK);
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3GetFloat64(c, vr.as_ptr(), 1, value.as_mut_ptr(), 2), ERROR);
        assert_eq!(lib3().fmi3Reset(c), OK);
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3ExitInitializationMode(c), OK);
        let (mut event, mut terminate, mut early) = (false, false, false);
        let status = lib3().fmi3DoStep(c, 0.0, 1e-3, true, &mut event, &mut terminate, &mut early, null_mut());
        assert_eq!(status, ERROR);
        lib3().fmi3FreeInstance(c);
    }
    let seen = messages_of(name);
    let expected = [
        "fmi3GetFloat64: valueReferences[] is NULL but its length is 1",
        "fmi3GetFloat64: values[] is NULL but its length is 1",
        "fmi3GetFloat64: nValues = 2 but the 1 value references have 1 values",
        "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
    ];
    for e in expected {
        assert!(seen.iter().any(|m| m.starts_with(e)), "no message starting {e:?} in {seen:?}");
    }
}

#[test]
fn an_error_ends_in_terminated_where_only_reset_leads_on() {
    let name = "fmi3-terminated";
    let c = instantiate3(c"fmi3-terminated");
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, 1e-3), OK);
        assert_eq!(lib3().fmi3ExitInitializationMode(c), OK);
        // Past the stop time: fmi3Error (FMI 3.0, stopTime), and the FMU is Terminated.
        assert_eq!(step3(c, 0.0, 2e-3), ERROR);
        assert_eq!(step3(c, 0.0, 1e-3), ERROR);
        assert_eq!(lib3().fmi3Terminate(c), ERROR);
        assert_eq!(lib3().fmi3Reset(c), OK);
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3ExitInitializationMode(c), OK);
        assert_eq!(step3(c, 0.0, 2e-3), OK);
        lib3().fmi3FreeInstance(c);
    }
    let seen = messages_of(name);
    assert!(seen.iter().any(|m| m.contains("past the stopTime 0.001 s of fmi3EnterInitializationMode")), "{seen:?}");
    assert!(seen.iter().any(|m| m.starts_with("fmi3DoStep: illegal call sequence: not allowed in state Terminated")));
}

/// What the intermediate-update callback below does.
struct Intermediate {
    /// The instance it reads, its handle as an address.
    instance: usize,
    /// Whether it frees the instance there.
    free_inside: bool,
    /// What it read: (time, rod.position, status).
    seen: Vec<(f64, f64, sys3::fmi3Status)>,
}

static INTERMEDIATE: Mutex<Intermediate> =
    Mutex::new(Intermediate { instance: 0, free_inside: false, seen: Vec::new() });

unsafe extern "C" fn intermediate_update(
    _environment: sys3::fmi3InstanceEnvironment,
    time: f64,
    _set_requested: bool,
    _get_allowed: bool,
    _finished: bool,
    _can_return_early: bool,
    _early_return_requested: *mut bool,
    _early_return_time: *mut f64,
) {
    let mut state = INTERMEDIATE.lock().unwrap_or_else(|e| e.into_inner());
    let c = state.instance as sys3::fmi3Instance;
    let vr = [crate::dlopen::fmu().var("rod.position").vr];
    let mut value = [f64::NAN];
    // SAFETY: the instance of the step calling back; valid arrays.
    let status = unsafe { lib3().fmi3GetFloat64(c, vr.as_ptr(), 1, value.as_mut_ptr(), 1) };
    state.seen.push((time, value[0], status));
    if state.free_inside {
        // SAFETY: FMI 3.0 does not allow it here; the FMU must survive it.
        unsafe { lib3().fmi3FreeInstance(c) };
    }
}

/// An instance with the callback above, asking for rod.position, at the spool step.
fn instantiate_with_intermediate_update(name: &'static CStr, free_inside: bool) -> sys3::fmi3Instance {
    let vr = [crate::dlopen::fmu().var("rod.position").vr];
    let c = instantiate3_with(name, &vr, Some(intermediate_update));
    *INTERMEDIATE.lock().unwrap() = Intermediate { instance: c as usize, free_inside, seen: Vec::new() };
    let spool = [crate::dlopen::fmu().var("spool.position").vr];
    // SAFETY: a live instance, valid arrays.
    unsafe {
        assert_eq!(lib3().fmi3SetFloat64(c, spool.as_ptr(), 1, [-4.75e-4].as_ptr(), 1), OK);
        assert_eq!(lib3().fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), OK);
        assert_eq!(lib3().fmi3ExitInitializationMode(c), OK);
    }
    c
}

/// One test, since the callback's record is shared: the steps' internal points in order with
/// the values read there, and an instance freed inside the callback (which FMI 3.0 forbids)
/// ends the step with fmi3Error, never touched again.
#[test]
fn the_intermediate_update_reads_every_internal_step_and_survives_a_free_inside() {
    let c = instantiate_with_intermediate_update(c"fmi3-intermediate", false);
    assert_eq!(step3(c, 0.0, 1e-3), OK);
    let seen = std::mem::take(&mut INTERMEDIATE.lock().unwrap().seen);
    assert!(seen.len() >= 2, "{seen:?}");
    assert!(seen.windows(2).all(|w| w[0].0 < w[1].0) && seen.last().map(|p| p.0) == Some(1e-3), "{seen:?}");
    assert!(seen.iter().all(|p| p.2 == OK && p.1.is_finite()), "{seen:?}");
    let vr = [crate::dlopen::fmu().var("rod.position").vr];
    let mut end = [f64::NAN];
    // SAFETY: a live instance, valid arrays.
    unsafe {
        assert_eq!(lib3().fmi3GetFloat64(c, vr.as_ptr(), 1, end.as_mut_ptr(), 1), OK);
        lib3().fmi3FreeInstance(c);
    }
    assert_eq!(seen.last().map(|p| p.1), Some(end[0]), "the last point is the step's end");

    let c = instantiate_with_intermediate_update(c"fmi3-intermediate-freed", true);
    assert_eq!(step3(c, 0.0, 1e-3), ERROR);
    assert_eq!(INTERMEDIATE.lock().unwrap().seen.len(), 1, "no callback after the free");
    assert_eq!(step3(c, 1e-3, 1e-3), ERROR, "the freed handle is refused");
}

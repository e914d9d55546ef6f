//! The FMU's C API attacked directly: binaries/linux64/ieha.so, extracted from the packaged
//! FMU (target/fmu/ieha.fmu, or $IEHA_FMU), loaded through fmi-sys' bindgen loader and
//! called with good, bad and hostile arguments, the way a careless or buggy importer might.
//!
//!     cargo xtask fmu && cargo test --release --test c_abi
//!
//! The random test (`random_call_sequences_never_crash_or_lie`) makes 100 000 calls from a
//! fixed seed; IEHA_FUZZ_SEED and IEHA_FUZZ_CALLS (decimal or 0x-hex) change both, and it
//! prints them first, so a failure is reproduced with the same two variables. Under valgrind
//! (`cargo xtask memcheck`) it makes 20 000.
//!
//! Every expectation is the FMI 2.0 standard's (or this FMU's stated choice where the standard
//! leaves it open): a wrong status is a failure, not something to adapt to. Log messages are
//! captured through fmi-sys' C variadic `callback_logger_handler` and the `log` crate (see
//! tests/common/mod.rs).

mod common;
mod dlopen;

use common::{Message, Rng};
use dlopen::{Causality, Kind, callbacks, instantiate_raw, lib};
use fmi_sys::fmi2 as sys;
use ieha::fmi2::InstanceState;
use ieha::fmi2::snapshot::{self, Snapshot};
use ieha::fmu::IehaFmu;
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const WARNING: sys::fmi2Status = sys::fmi2Status_fmi2Warning;
const DISCARD: sys::fmi2Status = sys::fmi2Status_fmi2Discard;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
const FATAL: sys::fmi2Status = sys::fmi2Status_fmi2Fatal;
const CS: sys::fmi2Type = sys::fmi2Type_fmi2CoSimulation;
const ME: sys::fmi2Type = sys::fmi2Type_fmi2ModelExchange;
const LAST_SUCCESSFUL_TIME: sys::fmi2StatusKind = sys::fmi2StatusKind_fmi2LastSuccessfulTime;
/// The FMU refuses arrays longer than this (its documented bound); anything above is garbage.
const HUGE: usize = (1 << 24) + 1;

// -------------------------------------------------------------------------------------------
// The variables the tests use, from the library and model description that tests/dlopen
// loads.

/// A Real parameter of the model description: value reference, start, min, max.
#[derive(Clone, Copy, Debug)]
struct Param {
    vr: u32,
    start: f64,
    min: Option<f64>,
    max: Option<f64>,
}

struct Fmu {
    guid: &'static CStr,
    resources: &'static CStr,
    spool: u32,
    load_force: u32,
    /// The Real outputs, in the order of ModelVariables.
    outputs: Vec<u32>,
    params: Vec<Param>,
    all_reals: Vec<u32>,
    e_max: f64,
    solver_step_vr: u32,
    solver_method_vr: u32,
    pistons_vr: u32,
    storage_vr: u32,
    model_pump_vr: u32,
    model_distributor_vr: u32,
    /// The Real locals (initial="calculated"): never settable.
    locals: Vec<u32>,
    /// The Integer variables (all fixed parameters): value reference, declared min and max.
    integers: Vec<(u32, i32, i32)>,
}

fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        let d = dlopen::fmu();
        let real = |name: &str| {
            let v = d.var(name);
            assert_eq!(v.kind, Kind::Real, "{name}");
            v.vr
        };
        let mut params = Vec::new();
        let mut outputs = Vec::new();
        let mut all_reals = Vec::new();
        let mut locals = Vec::new();
        let mut integers = Vec::new();
        for v in &d.vars {
            match v.kind {
                Kind::Integer => {
                    let (min, max) = (v.min.expect("Integer min"), v.max.expect("Integer max"));
                    integers.push((v.vr, min as i32, max as i32));
                }
                Kind::Real => {
                    all_reals.push(v.vr);
                    match v.causality {
                        Causality::Output => outputs.push(v.vr),
                        Causality::Local => locals.push(v.vr),
                        Causality::Parameter => params.push(Param {
                            vr: v.vr,
                            start: v.start.expect("parameters have a start"),
                            min: v.min,
                            max: v.max,
                        }),
                        _ => {}
                    }
                }
                Kind::Boolean => {}
            }
        }
        Fmu {
            guid: &d.guid,
            resources: &d.resources,
            spool: real("spool.position"),
            load_force: real("load.force"),
            outputs,
            params,
            all_reals,
            e_max: {
                real("carriage.e_max");
                d.start("carriage.e_max")
            },
            solver_step_vr: real("solver.step"),
            solver_method_vr: d.vr("solver.method"),
            pistons_vr: d.vr("pump.pistons"),
            storage_vr: d.vr("storage.active"),
            model_pump_vr: d.vr("model.pump"),
            model_distributor_vr: d.vr("model.distributor"),
            locals,
            integers,
        }
    })
}

// -------------------------------------------------------------------------------------------
// An instance, freed on drop.

struct Inst {
    c: sys::fmi2Component,
    name: String,
}

impl Inst {
    fn new(name: &str) -> Inst {
        Self::with_logging(name, false)
    }

    fn with_logging(name: &str, logging_on: bool) -> Inst {
        let cname = CString::new(name).unwrap();
        let c = instantiate_raw(cname.as_ptr(), CS, fmu().guid.as_ptr(), logging_on);
        assert!(!c.is_null(), "fmi2Instantiate({name}) returned NULL");
        Inst { c, name: name.to_string() }
    }

    /// Instantiated, spool at `x_fraction`*e_max, initialized at t = 0 with `stop`.
    fn ready(name: &str, x_fraction: f64, stop: Option<f64>) -> Inst {
        let i = Inst::new(name);
        i.init(x_fraction, stop);
        i
    }

    fn init(&self, x_fraction: f64, stop: Option<f64>) {
        let f = fmu();
        assert_eq!(self.set_real(&[f.spool], &[x_fraction * f.e_max]), OK);
        assert_eq!(self.setup(0.0, stop), OK, "fmi2SetupExperiment");
        // SAFETY: a live component.
        unsafe {
            assert_eq!(lib().fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(lib().fmi2ExitInitializationMode(self.c), OK);
        }
    }

    fn setup(&self, start: f64, stop: Option<f64>) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe {
            lib().fmi2SetupExperiment(self.c, 0, 0.0, start, stop.is_some() as sys::fmi2Boolean, stop.unwrap_or(0.0))
        }
    }

    fn set_real(&self, vrs: &[u32], values: &[f64]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { lib().fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    fn get_real(&self, vrs: &[u32]) -> (sys::fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { lib().fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (s, values)
    }

    /// All outputs; fails the test unless fmi2GetReal returns fmi2OK.
    fn outputs(&self) -> Vec<f64> {
        let (s, v) = self.get_real(&fmu().outputs);
        assert_eq!(s, OK, "{}: fmi2GetReal of the outputs", self.name);
        v
    }

    fn output_bits(&self) -> Vec<u64> {
        self.outputs().iter().map(|v| v.to_bits()).collect()
    }

    fn step(&self, t: f64, h: f64) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe { lib().fmi2DoStep(self.c, t, h, 0) }
    }

    fn reset(&self) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe { lib().fmi2Reset(self.c) }
    }

    fn get_state(&self) -> sys::fmi2FMUstate {
        let mut s: sys::fmi2FMUstate = null_mut();
        // SAFETY: a valid slot.
        assert_eq!(unsafe { lib().fmi2GetFMUstate(self.c, &mut s) }, OK);
        assert!(!s.is_null());
        s
    }

    fn set_state(&self, s: sys::fmi2FMUstate) -> sys::fmi2Status {
        // SAFETY: the FMU only compares the pointer with its own states.
        unsafe { lib().fmi2SetFMUstate(self.c, s) }
    }

    fn free_state(&self, slot: &mut sys::fmi2FMUstate) -> sys::fmi2Status {
        // SAFETY: a valid slot.
        unsafe { lib().fmi2FreeFMUstate(self.c, slot) }
    }

    fn serialize(&self, s: sys::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: valid out-pointer and buffer of `size` bytes.
        unsafe {
            assert_eq!(lib().fmi2SerializedFMUstateSize(self.c, s, &mut size), OK);
            assert!(size > 0);
            let mut buf = vec![0u8; size];
            assert_eq!(lib().fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr() as *mut c_char, size), OK);
            buf
        }
    }

    fn deserialize(&self, bytes: &[u8], slot: &mut sys::fmi2FMUstate) -> sys::fmi2Status {
        // SAFETY: a buffer of bytes.len() bytes and a valid slot.
        unsafe { lib().fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const c_char, bytes.len(), slot) }
    }

    fn last_successful_time(&self) -> (sys::fmi2Status, f64) {
        let mut t = f64::NAN;
        // SAFETY: a valid out-pointer.
        let s = unsafe { lib().fmi2GetRealStatus(self.c, LAST_SUCCESSFUL_TIME, &mut t) };
        (s, t)
    }

    /// Runs `n` steps of `h` from `t0`, reversing the spool at step `n/3`; returns the outputs
    /// after every step, as bits.
    fn run(&self, t0: f64, h: f64, n: usize) -> Vec<Vec<u64>> {
        let f = fmu();
        let mut trace = Vec::with_capacity(n);
        for k in 0..n {
            if k == n / 3 {
                assert_eq!(self.set_real(&[f.spool], &[0.4 * f.e_max]), OK);
            }
            let t = t0 + k as f64 * h;
            assert_eq!(self.step(t, h), OK, "{}: fmi2DoStep({t}, {h})", self.name);
            trace.push(self.output_bits());
        }
        trace
    }

    fn log_count(&self) -> usize {
        common::message_count(&self.name)
    }

    fn log_since(&self, n: usize) -> Vec<Message> {
        common::messages_since(&self.name, n)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate and is freed once.
        unsafe { lib().fmi2FreeInstance(self.c) }
    }
}

/// Asserts that some message logged since `since` has status Error and contains every word.
fn assert_logged_error(inst: &Inst, since: usize, words: &[&str]) {
    let log = inst.log_since(since);
    assert!(
        log.iter().any(|m| m.level == log::Level::Error && words.iter().all(|w| m.text.contains(w))),
        "{}: no error message containing {words:?}; got {log:#?}",
        inst.name
    );
}

/// After an fmi2Error: only gets, state functions, reset and free remain; fmi2Reset brings
/// back an instance that reruns a reference scenario exactly like a fresh one.
fn assert_recovers_after_error(inst: &Inst, what: &str) {
    let f = fmu();
    // The error state is sticky...
    assert_eq!(inst.step(0.0, 1e-3), ERROR, "{what}: fmi2DoStep in the error state");
    assert_eq!(inst.set_real(&[f.spool], &[0.0]), ERROR, "{what}: fmi2SetReal in the error state");
    // ...values may still be read (for debugging)...
    assert_eq!(inst.get_real(&f.outputs).0, OK, "{what}: fmi2GetReal in the error state");
    // ...and fmi2Reset gives a working instance back.
    assert_eq!(inst.reset(), OK, "{what}: fmi2Reset after the error");
    inst.init(-0.95, None);
    let again = inst.run(0.0, 1e-3, 12);
    assert_eq!(again, reference_run(), "{what}: the run after fmi2Reset");
}

/// The scenario of [`assert_recovers_after_error`] on a fresh instance.
fn reference_run() -> Vec<Vec<u64>> {
    static REFERENCE: OnceLock<Vec<Vec<u64>>> = OnceLock::new();
    REFERENCE.get_or_init(|| Inst::ready("reference", -0.95, None).run(0.0, 1e-3, 12)).clone()
}

// -------------------------------------------------------------------------------------------
// Exports.

macro_rules! exported {
    ($lib:expr; $($f:ident),* $(,)?) => {
        vec![$((stringify!($f), $lib.$f.is_ok())),*]
    };
}

#[test]
fn all_34_functions_are_exported() {
    let l = lib();
    let symbols = exported!(l;
        // Common (25)
        fmi2GetTypesPlatform, fmi2GetVersion, fmi2SetDebugLogging, fmi2Instantiate,
        fmi2FreeInstance, fmi2SetupExperiment, fmi2EnterInitializationMode,
        fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset, fmi2GetReal, fmi2GetInteger,
        fmi2GetBoolean, fmi2GetString, fmi2SetReal, fmi2SetInteger, fmi2SetBoolean,
        fmi2SetString, fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
        fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate,
        fmi2GetDirectionalDerivative,
        // Co-Simulation (9)
        fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives, fmi2DoStep,
        fmi2CancelStep, fmi2GetStatus, fmi2GetRealStatus, fmi2GetIntegerStatus,
        fmi2GetBooleanStatus, fmi2GetStringStatus,
    );
    assert_eq!(symbols.len(), 34);
    let missing: Vec<&str> = symbols.iter().filter(|s| !s.1).map(|s| s.0).collect();
    assert!(missing.is_empty(), "missing exports: {missing:?}");
    // SAFETY: no arguments; static strings.
    unsafe {
        assert_eq!(CStr::from_ptr(l.fmi2GetVersion()).to_str(), Ok("2.0"));
        assert_eq!(CStr::from_ptr(l.fmi2GetTypesPlatform()).to_str(), Ok("default"));
    }
}

#[test]
fn free_instance_of_null_is_a_no_op() {
    // SAFETY: NULL is explicitly allowed.
    unsafe {
        lib().fmi2FreeInstance(null_mut());
        lib().fmi2FreeInstance(null_mut());
    }
    let i = Inst::ready("after-free-null", -0.95, None);
    assert_eq!(i.step(0.0, 1e-3), OK);
}

// -------------------------------------------------------------------------------------------
// NULL and stray components.

type ComponentCall = (&'static str, fn(sys::fmi2Component) -> sys::fmi2Status);

/// Every function that takes a component (30 of the 34), each with valid other arguments,
/// for a component that is not an instance: no FMU state may come out of such a call.
fn component_calls() -> [ComponentCall; 30] {
    fn vr() -> [u32; 1] {
        [fmu().spool]
    }
    const STATUS: sys::fmi2StatusKind = sys::fmi2StatusKind_fmi2DoStepStatus;
    // SAFETY (all): every pointer argument is valid; only the component is under test.
    [
        ("fmi2SetDebugLogging", |c| unsafe { lib().fmi2SetDebugLogging(c, 1, 1, [c"logCalls".as_ptr()].as_ptr()) }),
        ("fmi2SetupExperiment", |c| unsafe { lib().fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }),
        ("fmi2EnterInitializationMode", |c| unsafe { lib().fmi2EnterInitializationMode(c) }),
        ("fmi2ExitInitializationMode", |c| unsafe { lib().fmi2ExitInitializationMode(c) }),
        ("fmi2Terminate", |c| unsafe { lib().fmi2Terminate(c) }),
        ("fmi2Reset", |c| unsafe { lib().fmi2Reset(c) }),
        ("fmi2GetReal", |c| unsafe { lib().fmi2GetReal(c, vr().as_ptr(), 1, [0.0].as_mut_ptr()) }),
        ("fmi2GetInteger", |c| unsafe { lib().fmi2GetInteger(c, vr().as_ptr(), 1, [0].as_mut_ptr()) }),
        ("fmi2GetBoolean", |c| unsafe { lib().fmi2GetBoolean(c, vr().as_ptr(), 1, [0].as_mut_ptr()) }),
        ("fmi2GetString", |c| unsafe { lib().fmi2GetString(c, vr().as_ptr(), 1, [c"x".as_ptr()].as_mut_ptr()) }),
        ("fmi2SetReal", |c| unsafe { lib().fmi2SetReal(c, vr().as_ptr(), 1, [0.0].as_ptr()) }),
        ("fmi2SetInteger", |c| unsafe { lib().fmi2SetInteger(c, vr().as_ptr(), 1, [0].as_ptr()) }),
        ("fmi2SetBoolean", |c| unsafe { lib().fmi2SetBoolean(c, vr().as_ptr(), 1, [0].as_ptr()) }),
        ("fmi2SetString", |c| unsafe { lib().fmi2SetString(c, vr().as_ptr(), 1, [c"x".as_ptr()].as_ptr()) }),
        ("fmi2GetFMUstate", |c| unsafe {
            let mut state: sys::fmi2FMUstate = null_mut();
            let s = lib().fmi2GetFMUstate(c, &mut state);
            assert!(state.is_null(), "fmi2GetFMUstate without an instance handed out a state");
            s
        }),
        ("fmi2SetFMUstate", |c| unsafe { lib().fmi2SetFMUstate(c, null_mut()) }),
        ("fmi2FreeFMUstate", |c| unsafe { lib().fmi2FreeFMUstate(c, &mut null_mut()) }),
        ("fmi2SerializedFMUstateSize", |c| unsafe { lib().fmi2SerializedFMUstateSize(c, null_mut(), &mut 0) }),
        ("fmi2SerializeFMUstate", |c| unsafe {
            let mut bytes = [0 as c_char; 16];
            lib().fmi2SerializeFMUstate(c, null_mut(), bytes.as_mut_ptr(), bytes.len())
        }),
        ("fmi2DeSerializeFMUstate", |c| unsafe {
            let mut state: sys::fmi2FMUstate = null_mut();
            let s = lib().fmi2DeSerializeFMUstate(c, [0 as c_char; 16].as_ptr(), 16, &mut state);
            assert!(state.is_null(), "fmi2DeSerializeFMUstate without an instance handed out a state");
            s
        }),
        ("fmi2GetDirectionalDerivative", |c| unsafe {
            let v = vr();
            lib().fmi2GetDirectionalDerivative(c, v.as_ptr(), 1, v.as_ptr(), 1, [0.0].as_ptr(), [0.0].as_mut_ptr())
        }),
        ("fmi2SetRealInputDerivatives", |c| unsafe {
            lib().fmi2SetRealInputDerivatives(c, vr().as_ptr(), 1, [1].as_ptr(), [0.0].as_ptr())
        }),
        ("fmi2GetRealOutputDerivatives", |c| unsafe {
            lib().fmi2GetRealOutputDerivatives(c, vr().as_ptr(), 1, [1].as_ptr(), [0.0].as_mut_ptr())
        }),
        ("fmi2DoStep", |c| unsafe { lib().fmi2DoStep(c, 0.0, 1e-3, 0) }),
        ("fmi2CancelStep", |c| unsafe { lib().fmi2CancelStep(c) }),
        ("fmi2GetStatus", |c| unsafe { lib().fmi2GetStatus(c, STATUS, &mut 0) }),
        ("fmi2GetRealStatus", |c| unsafe { lib().fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, &mut 0.0) }),
        ("fmi2GetIntegerStatus", |c| unsafe { lib().fmi2GetIntegerStatus(c, STATUS, &mut 0) }),
        ("fmi2GetBooleanStatus", |c| unsafe {
            lib().fmi2GetBooleanStatus(c, sys::fmi2StatusKind_fmi2Terminated, &mut 0)
        }),
        ("fmi2GetStringStatus", |c| unsafe {
            lib().fmi2GetStringStatus(c, sys::fmi2StatusKind_fmi2PendingStatus, &mut null())
        }),
    ]
}

/// Every function that takes a component, called with `c`.
fn call_all_with_component(c: sys::fmi2Component) -> Vec<(&'static str, sys::fmi2Status)> {
    component_calls().iter().map(|&(name, call)| (name, call(c))).collect()
}

#[test]
fn null_component_is_an_error_for_every_function() {
    for (name, status) in call_all_with_component(null_mut()) {
        assert_eq!(status, ERROR, "{name}(NULL, ...)");
    }
}

/// Not required by the standard (a stray pointer is the caller's undefined behaviour), but
/// the FMU documents a best-effort check: memory that is not an instance is refused.
#[test]
fn a_pointer_that_is_not_an_instance_is_refused() {
    #[repr(C, align(4096))]
    struct Page([u8; 1 << 16]);
    let mut zeroed = Box::new(Page([0; 1 << 16]));
    let base = zeroed.0.as_mut_ptr() as *mut c_void;
    for (name, status) in call_all_with_component(base) {
        assert_eq!(status, ERROR, "{name}(zeroed memory, ...)");
    }
    // SAFETY: inside the allocation; misaligned for any instance.
    let misaligned = unsafe { base.byte_add(1) };
    for (name, status) in call_all_with_component(misaligned) {
        assert_eq!(status, ERROR, "{name}(misaligned pointer, ...)");
    }
    assert!(zeroed.0.iter().all(|&b| b == 0), "the FMU wrote into foreign memory");
}

// -------------------------------------------------------------------------------------------
// fmi2Instantiate.

#[test]
fn instantiate_refuses_bad_arguments_and_says_why() {
    let f = fmu();
    let cb = callbacks();

    // No callbacks: nowhere to report to, but no crash and no instance.
    // SAFETY: valid strings, NULL callbacks.
    let c = unsafe {
        lib().fmi2Instantiate(c"no-callbacks".as_ptr(), CS, f.guid.as_ptr(), f.resources.as_ptr(), null(), 0, 0)
    };
    assert!(c.is_null(), "fmi2Instantiate with NULL callbacks");

    // NULL, empty and non-UTF-8 names: refused, logged under a placeholder name.
    let before = common::message_count("?");
    assert!(instantiate_raw(null(), CS, f.guid.as_ptr(), true).is_null());
    let log = common::messages_since("?", before);
    assert!(
        log.iter().any(|m| m.level == log::Level::Error
            && m.text.contains("fmi2Instantiate")
            && m.text.contains("instanceName")),
        "NULL instanceName: {log:#?}"
    );
    let before_empty = common::message_count("");
    assert!(instantiate_raw(c"".as_ptr(), CS, f.guid.as_ptr(), true).is_null());
    assert!(
        common::messages_since("", before_empty)
            .iter()
            .any(|m| m.text.contains("fmi2Instantiate") && m.text.contains("instanceName")),
        "empty instanceName"
    );
    let bad_utf8 = CString::new(vec![0xffu8, 0xfe, b'x']).unwrap();
    assert!(instantiate_raw(bad_utf8.as_ptr(), CS, f.guid.as_ptr(), true).is_null());

    // Each refusal below is logged under the instance name it was given.
    let refused = |name: &CStr, kind: sys::fmi2Type, guid: *const c_char, words: &[&str]| {
        let target = name.to_str().unwrap();
        let before = common::message_count(target);
        let c = instantiate_raw(name.as_ptr(), kind, guid, false);
        assert!(c.is_null(), "{target}: fmi2Instantiate must return NULL");
        let log = common::messages_since(target, before);
        assert!(
            log.iter().any(|m| m.level == log::Level::Error
                && m.text.contains("fmi2Instantiate")
                && words.iter().all(|w| m.text.contains(w))),
            "{target}: expected an error message with {words:?}, got {log:#?}"
        );
    };
    refused(c"null-guid", CS, null(), &["GUID"]);
    refused(
        c"wrong-guid",
        CS,
        c"{00000000-0000-0000-0000-000000000000}".as_ptr(),
        &["GUID", "{00000000-0000-0000-0000-000000000000}"],
    );
    // A GUID full of printf conversions: the logger callback may printf the message, so
    // the FMU must escape it; the handler prints it back literally (or this crashes).
    refused(c"printf-guid", CS, c"%s%s%s%n%d%p".as_ptr(), &["%s%s%s%n%d%p"]);
    refused(c"model-exchange-bad-guid", ME, c"{bad}".as_ptr(), &["GUID"]);
    refused(c"type-7", 7, f.guid.as_ptr(), &["fmuType 7"]);

    // A NULL logger: refusals are silent, instances work.
    let quiet = sys::fmi2CallbackFunctions { logger: None, ..cb };
    // SAFETY: valid strings and callback struct.
    unsafe {
        let c = lib().fmi2Instantiate(c"quiet".as_ptr(), 7, f.guid.as_ptr(), f.resources.as_ptr(), &quiet, 0, 1);
        assert!(c.is_null());
        // Model Exchange is offered by the same binary.
        let c = lib().fmi2Instantiate(c"quiet-me".as_ptr(), ME, f.guid.as_ptr(), f.resources.as_ptr(), &quiet, 0, 1);
        assert!(!c.is_null(), "Model Exchange instance");
        assert_eq!(lib().fmi2DoStep(c, 0.0, 1e-3, 0), ERROR, "fmi2DoStep is not a Model Exchange function");
        lib().fmi2FreeInstance(c);
        let c = lib().fmi2Instantiate(c"quiet".as_ptr(), CS, f.guid.as_ptr(), f.resources.as_ptr(), &quiet, 0, 1);
        assert!(!c.is_null(), "a NULL logger is allowed");
        assert_eq!(lib().fmi2DoStep(c, 0.0, 1e-3, 0), ERROR, "silently refused");
        assert_eq!(lib().fmi2Reset(c), OK);
        assert_eq!(lib().fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib().fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib().fmi2ExitInitializationMode(c), OK);
        assert_eq!(lib().fmi2DoStep(c, 0.0, 1e-3, 0), OK);
        lib().fmi2FreeInstance(c);
    }

    // A NULL fmuResourceLocation (this FMU has no resources): either answer, no crash.
    // SAFETY: valid strings and callbacks; the location is NULL.
    unsafe {
        let c = lib().fmi2Instantiate(c"no-resources".as_ptr(), CS, f.guid.as_ptr(), null(), &cb, 0, 0);
        if !c.is_null() {
            assert_eq!(lib().fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            lib().fmi2FreeInstance(c);
        }
    }

    // Two instances with the same name are two instances.
    let a = Inst::ready("twin", -0.95, None);
    let b = Inst::ready("twin", 0.5, None);
    assert_ne!(a.c, b.c);
    assert_eq!(a.step(0.0, 1e-3), OK);
    assert_eq!(b.step(0.0, 1e-3), OK);
    assert_ne!(a.outputs(), b.outputs());
}

// -------------------------------------------------------------------------------------------
// Arrays: NULL pointers, lengths, value references.

type GetSetCall = fn(sys::fmi2Component, *const u32, usize, *mut c_void) -> sys::fmi2Status;

/// The eight get/set functions, each through an untyped value pointer, with one valid
/// value reference of the right type.
fn get_set_functions() -> Vec<(&'static str, GetSetCall, u32)> {
    let f = fmu();
    // SAFETY (all): forwarded; the tests pass buffers of at least `n` elements or NULL.
    vec![
        ("fmi2GetReal", |c, vr, n, v| unsafe { lib().fmi2GetReal(c, vr, n, v as _) }, f.spool),
        ("fmi2GetInteger", |c, vr, n, v| unsafe { lib().fmi2GetInteger(c, vr, n, v as _) }, f.pistons_vr),
        ("fmi2GetBoolean", |c, vr, n, v| unsafe { lib().fmi2GetBoolean(c, vr, n, v as _) }, f.storage_vr),
        ("fmi2GetString", |c, vr, n, v| unsafe { lib().fmi2GetString(c, vr, n, v as _) }, 0),
        ("fmi2SetReal", |c, vr, n, v| unsafe { lib().fmi2SetReal(c, vr, n, v as _) }, f.spool),
        ("fmi2SetInteger", |c, vr, n, v| unsafe { lib().fmi2SetInteger(c, vr, n, v as _) }, f.pistons_vr),
        ("fmi2SetBoolean", |c, vr, n, v| unsafe { lib().fmi2SetBoolean(c, vr, n, v as _) }, f.storage_vr),
        ("fmi2SetString", |c, vr, n, v| unsafe { lib().fmi2SetString(c, vr, n, v as _) }, 0),
    ]
}

/// A value buffer valid for every type: 8 zero bytes per element, or a string pointer.
#[repr(C)]
union AnyValue {
    real: f64,
    int: i32,
    string: *const c_char,
}

#[test]
fn null_arrays_are_errors_unless_empty() {
    for (name, call, vr) in get_set_functions() {
        // In the instantiated state sets are allowed, gets are not; in step-complete both.
        let i = Inst::ready(&format!("null-{name}"), 0.0, None);
        assert_eq!(call(i.c, null(), 0, null_mut()), OK, "{name} with n = 0 and NULL arrays");
        let vrs = [vr];
        let mut value = [AnyValue { string: c"".as_ptr() }];
        // Pre-fill a plausible value so a set with NULL vr could not succeed by accident.
        value[0] = match name {
            "fmi2SetReal" => AnyValue { real: 0.0 },
            "fmi2SetInteger" => AnyValue { int: 20 },
            "fmi2SetBoolean" => AnyValue { int: 0 },
            _ => AnyValue { string: c"".as_ptr() },
        };
        let since = i.log_count();
        assert_eq!(call(i.c, null(), 1, value.as_mut_ptr() as *mut c_void), ERROR, "{name} with vr = NULL, n = 1");
        // The model has no String variable, so for the String functions the value
        // reference is wrong too: the message need not mention the NULL.
        let words: &[&str] = if name.ends_with("String") { &[name] } else { &[name, "NULL"] };
        assert_logged_error(&i, since, words);
        assert_recovers_after_error(&i, &format!("{name} with vr = NULL"));

        let since = i.log_count();
        assert_eq!(call(i.c, vrs.as_ptr(), 1, null_mut()), ERROR, "{name} with value = NULL, n = 1");
        // The model has no String variable, so for the String functions the value
        // reference is wrong too: the message need not mention the NULL.
        let words: &[&str] = if name.ends_with("String") { &[name] } else { &[name, "NULL"] };
        assert_logged_error(&i, since, words);
        assert_recovers_after_error(&i, &format!("{name} with value = NULL"));
        assert_eq!(call(i.c, vrs.as_ptr(), 0, null_mut()), OK, "{name} n = 0, value NULL");
        assert_eq!(call(i.c, null(), 0, value.as_mut_ptr() as _), OK, "{name} n = 0, vr NULL");
    }
}

#[test]
fn other_null_out_pointers_are_errors() {
    type Case = (&'static str, fn(&Inst) -> sys::fmi2Status);
    // SAFETY (all): only the pointer named in the case is NULL.
    let cases: Vec<Case> = vec![
        ("fmi2SetDebugLogging", |i| unsafe { lib().fmi2SetDebugLogging(i.c, 1, 1, null()) }),
        ("fmi2GetFMUstate", |i| unsafe { lib().fmi2GetFMUstate(i.c, null_mut()) }),
        ("fmi2SerializedFMUstateSize", |i| unsafe {
            let s = i.get_state();
            lib().fmi2SerializedFMUstateSize(i.c, s, null_mut())
        }),
        ("fmi2SerializeFMUstate", |i| unsafe {
            let s = i.get_state();
            lib().fmi2SerializeFMUstate(i.c, s, null_mut(), 64)
        }),
        ("fmi2DeSerializeFMUstate", |i| unsafe {
            let mut s: sys::fmi2FMUstate = null_mut();
            lib().fmi2DeSerializeFMUstate(i.c, null(), 64, &mut s)
        }),
        ("fmi2DeSerializeFMUstate", |i| unsafe {
            let s = i.get_state();
            let bytes = i.serialize(s);
            lib().fmi2DeSerializeFMUstate(i.c, bytes.as_ptr() as _, bytes.len(), null_mut())
        }),
        ("fmi2GetRealStatus", |i| unsafe { lib().fmi2GetRealStatus(i.c, LAST_SUCCESSFUL_TIME, null_mut()) }),
        ("fmi2GetBooleanStatus", |i| unsafe {
            lib().fmi2GetBooleanStatus(i.c, sys::fmi2StatusKind_fmi2Terminated, null_mut())
        }),
        ("fmi2GetStatus", |i| unsafe { lib().fmi2GetStatus(i.c, sys::fmi2StatusKind_fmi2DoStepStatus, null_mut()) }),
        ("fmi2GetIntegerStatus", |i| unsafe {
            lib().fmi2GetIntegerStatus(i.c, sys::fmi2StatusKind_fmi2DoStepStatus, null_mut())
        }),
        ("fmi2GetStringStatus", |i| unsafe {
            lib().fmi2GetStringStatus(i.c, sys::fmi2StatusKind_fmi2PendingStatus, null_mut())
        }),
    ];
    for (k, (name, case)) in cases.iter().enumerate() {
        let i = Inst::ready(&format!("null-out-{k}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        assert_eq!(case(&i), ERROR, "{name} with a NULL pointer");
        assert_logged_error(&i, since, &[name]);
        assert_recovers_after_error(&i, name);
    }
    // fmi2SetDebugLogging with no categories and no array switches all debug categories.
    let i = Inst::ready("null-categories-empty", -0.95, None);
    // SAFETY: n = 0.
    assert_eq!(unsafe { lib().fmi2SetDebugLogging(i.c, 1, 0, null()) }, OK);
    // fmi2FreeFMUstate with FMUstate itself NULL (not *FMUstate): the standard only says
    // that a NULL state is ignored; either answer is acceptable, a crash is not.
    // SAFETY: NULL slot.
    let s = unsafe { lib().fmi2FreeFMUstate(i.c, null_mut()) };
    assert!(s == OK || s == ERROR, "fmi2FreeFMUstate(c, NULL) = {s}");
}

#[test]
fn implausible_lengths_are_errors() {
    for (name, call, vr) in get_set_functions() {
        for n in [HUGE, usize::MAX / 8, usize::MAX] {
            let i = Inst::ready(&format!("huge-{name}-{n}"), 0.0, None);
            let vrs = [vr];
            let mut value = [AnyValue { real: 0.0 }];
            let since = i.log_count();
            assert_eq!(call(i.c, vrs.as_ptr(), n, value.as_mut_ptr() as *mut c_void), ERROR, "{name} with n = {n}");
            assert_logged_error(&i, since, &[name]);
            assert_recovers_after_error(&i, &format!("{name} with n = {n}"));
        }
    }
    let i = Inst::ready("huge-others", -0.95, None);
    let s = i.get_state();
    let mut small = [0 as c_char; 8];
    let category = [c"logCalls".as_ptr()];
    let mut out: sys::fmi2FMUstate = null_mut();
    // SAFETY: the buffers are tiny; the lengths are garbage that must be refused unread.
    unsafe {
        assert_eq!(lib().fmi2SetDebugLogging(i.c, 1, HUGE, category.as_ptr()), ERROR);
        assert_recovers_after_error(&i, "fmi2SetDebugLogging with a huge n");
        assert_eq!(lib().fmi2SerializeFMUstate(i.c, s, small.as_mut_ptr(), usize::MAX), ERROR);
        assert_eq!(lib().fmi2DeSerializeFMUstate(i.c, small.as_ptr(), usize::MAX, &mut out), ERROR);
    }
    assert!(out.is_null());
    assert_recovers_after_error(&i, "fmi2(De)SerializeFMUstate with a huge size");
}

#[test]
fn unknown_value_references_are_errors() {
    let f = fmu();
    let max_real = *f.all_reals.iter().max().unwrap();
    type Case = (&'static str, Box<dyn Fn(&Inst) -> sys::fmi2Status>);
    let cases: Vec<Case> = vec![
        ("fmi2GetReal", Box::new(|i: &Inst| i.get_real(&[999_999]).0)),
        ("fmi2GetReal", Box::new(move |i: &Inst| i.get_real(&[f.outputs[0], max_real + 1]).0)),
        ("fmi2GetReal", Box::new(|i: &Inst| i.get_real(&[u32::MAX]).0)),
        ("fmi2SetReal", Box::new(|i: &Inst| i.set_real(&[999_999], &[0.0]))),
        ("fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.spool, 4242], &[0.0, 0.0]))),
        (
            "fmi2GetInteger",
            Box::new(|i: &Inst| {
                let mut v = [0; 1];
                // A Real's value reference is not an Integer's.
                unsafe { lib().fmi2GetInteger(i.c, [100u32].as_ptr(), 1, v.as_mut_ptr()) }
            }),
        ),
        (
            "fmi2SetInteger",
            Box::new(|i: &Inst| unsafe { lib().fmi2SetInteger(i.c, [0u32].as_ptr(), 1, [20].as_ptr()) }),
        ),
        (
            "fmi2GetBoolean",
            Box::new(|i: &Inst| {
                let mut v = [0; 1];
                unsafe { lib().fmi2GetBoolean(i.c, [2u32].as_ptr(), 1, v.as_mut_ptr()) }
            }),
        ),
        ("fmi2SetBoolean", Box::new(|i: &Inst| unsafe { lib().fmi2SetBoolean(i.c, [0u32].as_ptr(), 1, [0].as_ptr()) })),
        (
            "fmi2GetString",
            Box::new(|i: &Inst| {
                // The model has no String variable at all.
                let mut v: [sys::fmi2String; 1] = [null()];
                unsafe { lib().fmi2GetString(i.c, [1u32].as_ptr(), 1, v.as_mut_ptr()) }
            }),
        ),
        (
            "fmi2SetString",
            Box::new(|i: &Inst| unsafe { lib().fmi2SetString(i.c, [1u32].as_ptr(), 1, [c"x".as_ptr()].as_ptr()) }),
        ),
    ];
    for (k, (name, case)) in cases.iter().enumerate() {
        let i = Inst::ready(&format!("unknown-vr-{k}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let before = i.outputs();
        let since = i.log_count();
        assert_eq!(case(&i), ERROR, "case {k}: {name} with an unknown value reference");
        assert_logged_error(&i, since, &[name, "value reference"]);
        assert_eq!(i.outputs(), before, "a refused call changed the outputs");
        assert_recovers_after_error(&i, name);
    }
    // A refused fmi2SetReal sets none of its values (the valid one before the bad one too).
    let i = Inst::ready("unknown-vr-atomic", -0.95, None);
    assert_eq!(i.set_real(&[f.spool, 4242], &[0.3 * f.e_max, 0.0]), ERROR);
    assert_eq!(i.get_real(&[f.spool]).1[0], -0.95 * f.e_max, "partially applied");
}

// -------------------------------------------------------------------------------------------
// fmi2SetDebugLogging.

#[test]
fn debug_logging_categories_are_checked_and_honoured() {
    let i = Inst::ready("debug-logging", -0.95, None);
    let set = |on: bool, categories: &[*const c_char]| {
        // SAFETY: an array of categories.len() C strings (or NULLs under test).
        unsafe { lib().fmi2SetDebugLogging(i.c, on as sys::fmi2Boolean, categories.len(), categories.as_ptr()) }
    };
    let bad_utf8 = CString::new(vec![b'l', b'o', b'g', 0xff, 0xfe]).unwrap();
    let since = i.log_count();
    assert_eq!(set(true, &[bad_utf8.as_ptr()]), ERROR, "non-UTF-8 category");
    assert_logged_error(&i, since, &["fmi2SetDebugLogging"]);
    assert_recovers_after_error(&i, "non-UTF-8 category");

    assert_eq!(set(true, &[c"logCalls".as_ptr(), null()]), ERROR, "NULL category");
    assert_recovers_after_error(&i, "NULL category");

    let since = i.log_count();
    assert_eq!(set(true, &[c"%s%n%s".as_ptr()]), ERROR, "unknown category");
    assert_logged_error(&i, since, &["fmi2SetDebugLogging", "'%s%n%s'"]);
    assert_recovers_after_error(&i, "unknown category");

    // loggingOn = fmi2False: a clean run says nothing at all.
    let quiet = Inst::ready("debug-logging-off", -0.95, None);
    assert_eq!(quiet.step(0.0, 1e-3), OK);
    assert_eq!(quiet.log_since(0).len(), 0, "loggingOn = false, yet messages");
    // loggingOn = fmi2True: the mode changes are reported (logEvents).
    let chatty = Inst::with_logging("debug-logging-on", true);
    chatty.init(-0.95, None);
    let log = chatty.log_since(0);
    for function in ["fmi2Instantiate", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode"] {
        assert!(
            log.iter().any(|m| m.level == log::Level::Info && m.text.contains(function)),
            "loggingOn = true: no event from {function}: {log:#?}"
        );
    }

    // A declared debug category switches on what it names: every call is traced.
    let t = reference_run().len() as f64 * 1e-3;
    assert_eq!(set(true, &[c"logCalls".as_ptr()]), OK);
    let since = i.log_count();
    assert_eq!(i.step(t, 1e-3), OK);
    let log = i.log_since(since);
    assert!(log.iter().any(|m| m.text.contains("fmi2DoStep(")), "logCalls on: fmi2DoStep is not traced: {log:#?}");
    // ...and off again: nothing more is traced.
    assert_eq!(set(false, &[]), OK);
    let since = i.log_count();
    assert_eq!(i.step(t + 1e-3, 1e-3), OK);
    assert_eq!(i.log_since(since).len(), 0, "logging off, yet messages");
}

// -------------------------------------------------------------------------------------------
// FMU states.

#[test]
fn freeing_a_state_twice_is_an_error_not_a_crash() {
    let i = Inst::ready("double-free", -0.95, None);
    assert_eq!(i.step(0.0, 1e-3), OK);
    let mut s = i.get_state();
    let mut copy = s;
    assert_eq!(i.free_state(&mut s), OK);
    assert!(s.is_null(), "fmi2FreeFMUstate returns NULL in its argument");
    // *FMUstate == NULL: ignored.
    assert_eq!(i.free_state(&mut s), OK, "fmi2FreeFMUstate of a NULL state");
    let since = i.log_count();
    assert_eq!(i.free_state(&mut copy), ERROR, "second fmi2FreeFMUstate of the same state");
    assert_logged_error(&i, since, &["fmi2FreeFMUstate"]);
    assert_eq!(i.set_state(copy), ERROR, "fmi2SetFMUstate of a freed state");
    assert_recovers_after_error(&i, "double fmi2FreeFMUstate");
}

#[test]
fn states_of_other_instances_and_stray_pointers_are_refused() {
    let a = Inst::ready("foreign-a", -0.95, None);
    let b = Inst::ready("foreign-b", 0.5, None);
    assert_eq!(a.step(0.0, 1e-3), OK);
    assert_eq!(b.step(0.0, 1e-3), OK);
    let sa = a.get_state();
    let mut on_stack = [0u64; 32];
    let stack_ptr = on_stack.as_mut_ptr() as sys::fmi2FMUstate;
    let mut freed = b.get_state();
    let freed_value = freed;
    assert_eq!(b.free_state(&mut freed), OK);
    for (what, s) in [
        ("a state of another instance", sa),
        ("a stack address", stack_ptr),
        ("NULL", null_mut()),
        ("a freed state", freed_value),
        ("a small integer", 8usize as sys::fmi2FMUstate),
    ] {
        let since = b.log_count();
        assert_eq!(b.set_state(s), ERROR, "fmi2SetFMUstate with {what}");
        assert_logged_error(&b, since, &["fmi2SetFMUstate"]);
        assert_recovers_after_error(&b, &format!("fmi2SetFMUstate with {what}"));
        let mut size = 0;
        // SAFETY: the FMU only compares the state pointer.
        unsafe {
            assert_eq!(lib().fmi2SerializedFMUstateSize(b.c, s, &mut size), ERROR, "{what}");
            let mut buf = [0 as c_char; 4096];
            assert_eq!(lib().fmi2SerializeFMUstate(b.c, s, buf.as_mut_ptr(), buf.len()), ERROR, "{what}");
        }
        if !s.is_null() {
            let mut slot = s;
            assert_eq!(b.free_state(&mut slot), ERROR, "fmi2FreeFMUstate with {what}");
            assert_eq!(slot, s, "a refused free must not touch the caller's pointer");
            // fmi2GetFMUstate into a slot holding a foreign pointer must not write there.
            let mut slot = s;
            // SAFETY: a valid slot.
            assert_eq!(unsafe { lib().fmi2GetFMUstate(b.c, &mut slot) }, ERROR, "{what}");
        }
        assert_eq!(b.reset(), OK);
        b.init(0.5, None);
    }
    assert!(on_stack.iter().all(|&w| w == 0), "the FMU wrote through a stray pointer");
    // A's state is still A's, and still works.
    assert_eq!(a.set_state(sa), OK);
    assert_eq!(a.step(1e-3, 1e-3), OK);
}

#[test]
fn corrupt_serialized_states_are_refused() {
    let i = Inst::ready("corrupt", -0.95, None);
    assert_eq!(i.step(0.0, 1e-3), OK);
    let s = i.get_state();
    let good = i.serialize(s);
    let mut rng = Rng::new(0x5eed_0fc0_ffee);

    let refuse = |bytes: &[u8], what: &str| {
        let mut out: sys::fmi2FMUstate = null_mut();
        assert_eq!(i.deserialize(bytes, &mut out), ERROR, "fmi2DeSerializeFMUstate of {what}");
        assert!(out.is_null(), "{what}: a refused deserialization handed out a state");
    };
    let since = i.log_count();
    refuse(&[], "an empty buffer");
    assert_logged_error(&i, since, &["fmi2DeSerializeFMUstate"]);
    // SAFETY: NULL with size 0 is an empty buffer too.
    unsafe {
        let mut out: sys::fmi2FMUstate = null_mut();
        assert_eq!(lib().fmi2DeSerializeFMUstate(i.c, null(), 0, &mut out), ERROR);
        assert!(out.is_null());
    }
    for n in 0..good.len() {
        refuse(&good[..n], &format!("the first {n} of {} bytes", good.len()));
    }
    for byte in 0..good.len() {
        for bit in 0..8 {
            let mut b = good.clone();
            b[byte] ^= 1 << bit;
            refuse(&b, &format!("a flip of bit {bit} of byte {byte}"));
        }
    }
    for k in 0..200 {
        let n = if k % 2 == 0 { good.len() } else { rng.below(2 * good.len()) };
        let mut b = rng.bytes(n);
        if k % 3 == 0 && n >= 8 {
            // Random bytes behind the right magic and header.
            let keep = rng.below(good.len().min(n));
            b[..keep].copy_from_slice(&good[..keep]);
        }
        refuse(&b, &format!("{n} random bytes (case {k})"));
    }
    // The good buffer still works after all that, into a new state and into an existing one.
    let mut out: sys::fmi2FMUstate = null_mut();
    assert_eq!(i.deserialize(&good, &mut out), OK);
    assert!(!out.is_null());
    let mut existing = out;
    assert_eq!(i.deserialize(&good, &mut existing), OK);
    assert_eq!(existing, out, "deserializing into an existing state reuses it");
    assert_eq!(i.set_state(out), OK);
    assert_eq!(i.step(1e-3, 1e-3), OK);
}

/// Whatever fmi2GetFMUstate returns can be serialized, and deserializing those bytes must
/// give the same state back: the standard has no provision for an FMU refusing a state it
/// serialized itself (and the in-memory copy of the same state restores fine).
fn assert_own_state_round_trips(i: &Inst, what: &str) {
    let s = i.get_state();
    let bytes = i.serialize(s);
    assert_eq!(i.set_state(s), OK, "{what}: the in-memory state restores");
    let mut copy: sys::fmi2FMUstate = null_mut();
    let since = i.log_count();
    let status = i.deserialize(&bytes, &mut copy);
    assert_eq!(
        status,
        OK,
        "{what}: fmi2DeSerializeFMUstate of bytes fmi2SerializeFMUstate just produced: {:?}",
        i.log_since(since)
    );
    assert_eq!(i.serialize(copy), bytes, "{what}");
}

/// Case 1: a state saved in the step-complete state right after fmi2ExitInitializationMode,
/// with the supply pressure at its declared maximum (1000 bar), round trips; a supply
/// pressure above it, which would put the initial carriage pressures (Ps/2) beyond the
/// model's range, is refused by fmi2SetReal (fmi2Error), and the state saved after that round
/// trips too: no state the FMU hands out can be refused later.
#[test]
fn an_initialized_state_with_a_high_supply_pressure_deserializes() {
    let f = fmu();
    let supply = f.params.iter().find(|p| p.start == 1e6 && p.min == Some(0.0)).unwrap();
    let (ps, ps_max) = (supply.vr, supply.max.expect("valve.supply_pressure declares a max"));
    let i = Inst::new("high-supply-round-trip");
    assert_eq!(i.set_real(&[ps], &[ps_max]), OK, "valve.supply_pressure = {ps_max} Pa");
    i.init(-0.95, None);
    assert_own_state_round_trips(&i, "after fmi2ExitInitializationMode");

    let j = Inst::new("too-high-supply");
    let since = j.log_count();
    assert_eq!(j.set_real(&[ps], &[3e9]), ERROR, "valve.supply_pressure = 3e9 Pa is above max");
    assert_logged_error(&j, since, &["fmi2SetReal", "above its maximum"]);
    assert_own_state_round_trips(&j, "in the error state after the refused value");
}

/// Case 2: a state saved in the error state after fmi2ExitInitializationMode refused the
/// parameters (fmi2GetFMUstate is allowed there).
#[test]
fn a_state_saved_in_the_error_state_deserializes() {
    let f = fmu();
    let radius = f.params.iter().find(|p| p.start == 0.0025).unwrap().vr;
    let i = Inst::new("error-state-round-trip");
    assert_eq!(i.set_real(&[radius], &[0.0]), OK, "valve.radius = 0 is within min = 0");
    assert_eq!(i.setup(0.0, None), OK);
    // SAFETY: a live component.
    unsafe {
        assert_eq!(lib().fmi2EnterInitializationMode(i.c), OK);
        assert_eq!(lib().fmi2ExitInitializationMode(i.c), ERROR, "invalid parameters");
    }
    assert_own_state_round_trips(&i, "in the error state");
}

/// A parameter that changes the model's derived data (the piston area: leakage and friction
/// laws), set before initialization: a state taken then, or in the error state that follows
/// a refused call, round trips although the derived data are only rebuilt at
/// initialization.
#[test]
fn a_state_taken_after_a_parameter_change_before_initialization_deserializes() {
    let f = fmu();
    let piston_area = f.params.iter().find(|p| p.start == 1.97e-05).unwrap().vr;
    let i = Inst::new("parameter-change-round-trip");
    assert_eq!(i.set_real(&[piston_area], &[2.2e-5]), OK);
    assert_own_state_round_trips(&i, "instantiated, after a parameter change");
    assert_eq!(i.setup(0.0, None), OK);
    // SAFETY: a live component.
    assert_eq!(unsafe { lib().fmi2EnterInitializationMode(i.c) }, OK);
    assert_eq!(i.set_real(&[piston_area], &[2.4e-5]), OK);
    assert_own_state_round_trips(&i, "in initialization mode, after a parameter change");
    assert_eq!(i.step(0.0, 1e-3), ERROR, "fmi2DoStep in initialization mode");
    assert_own_state_round_trips(&i, "in the error state, after a parameter change");
}

/// A well-formed serialized state whose state-machine state is one no FMU state is taken in
/// (a Model Exchange mode, a step in progress, a fatal error) is refused: restored, it
/// would leave the instance where not even fmi2Reset may be called.
#[test]
fn a_forged_state_in_an_unreachable_state_is_refused() {
    let i = Inst::ready("forged-mode", -0.95, None);
    assert_eq!(i.step(0.0, 1e-3), OK);
    let s = i.get_state();
    let mut snapshot = decode(&i.serialize(s)).expect("the FMU's own state decodes");
    for to in [
        InstanceState::StepInProgress,
        InstanceState::Fatal,
        InstanceState::EventMode,
        InstanceState::ContinuousTimeMode,
    ] {
        snapshot.state = to;
        let bytes = snapshot::serialize(&snapshot, guid(), STATE_VERSION).unwrap();
        let mut out: sys::fmi2FMUstate = null_mut();
        let since = i.log_count();
        assert_eq!(i.deserialize(&bytes, &mut out), ERROR, "a state in {to:?}");
        assert!(out.is_null());
        assert_logged_error(&i, since, &["fmi2DeSerializeFMUstate", &format!("{to:?}")]);
        assert_eq!(i.reset(), OK);
        i.init(-0.95, None);
    }
    snapshot.state = InstanceState::Terminated;
    let bytes = snapshot::serialize(&snapshot, guid(), STATE_VERSION).unwrap();
    let mut out: sys::fmi2FMUstate = null_mut();
    assert_eq!(i.deserialize(&bytes, &mut out), OK, "a state in Terminated");
}

/// A well-formed serialized state whose times are not those of one simulation is refused:
/// the communication time moved away from the model's clock (the master's next
/// currentCommunicationPoint would be checked against one time while the model runs at
/// another), or a start time or last successful time after the communication time.
#[test]
fn a_forged_state_with_inconsistent_times_is_refused() {
    let i = Inst::ready("forged-time", -0.95, None);
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
    }
    let s = i.get_state();
    let own = decode(&i.serialize(s)).expect("the FMU's own state decodes");
    let forgeries: [(&str, fn(&mut Snapshot<IehaFmu>), &str); 3] = [
        ("time moved by 0.5 s", |s| s.time += 0.5, "but its model at"),
        ("start time after the time", |s| s.start_time = s.time + 1.0, "before its start time"),
        ("last successful time after the time", |s| s.last_successful_time = s.time + 1.0, "last successful time"),
    ];
    for (what, forge, words) in forgeries {
        let mut snapshot = own.clone();
        forge(&mut snapshot);
        let bytes = snapshot::serialize(&snapshot, guid(), STATE_VERSION).unwrap();
        let mut out: sys::fmi2FMUstate = null_mut();
        let since = i.log_count();
        assert_eq!(i.deserialize(&bytes, &mut out), ERROR, "{what}");
        assert!(out.is_null(), "{what}");
        assert_logged_error(&i, since, &["fmi2DeSerializeFMUstate", words]);
        assert_eq!(i.reset(), OK);
        i.init(-0.95, None);
    }
    // The untouched state still deserializes.
    let bytes = snapshot::serialize(&own, guid(), STATE_VERSION).unwrap();
    let mut out: sys::fmi2FMUstate = null_mut();
    assert_eq!(i.deserialize(&bytes, &mut out), OK);
}

#[test]
fn a_serialized_state_moves_to_another_instance_bit_for_bit() {
    let f = fmu();
    let a = Inst::ready("move-from", -0.95, None);
    let h = 1e-3;
    for k in 0..30 {
        assert_eq!(a.step(k as f64 * h, h), OK);
    }
    let sa = a.get_state();
    let bytes = a.serialize(sa);
    let t = 29.0 * h + h; // as the FMU accumulated it
    let expected = a.run(t, h, 45);

    // Into a fresh, never-initialized instance...
    let b = Inst::new("move-to-fresh");
    let mut sb: sys::fmi2FMUstate = null_mut();
    assert_eq!(b.deserialize(&bytes, &mut sb), OK);
    assert_eq!(b.serialize(sb), bytes, "serialize(deserialize(x)) != x");
    assert_eq!(b.set_state(sb), OK);
    assert_eq!(b.last_successful_time(), (OK, t));
    assert_eq!(b.run(t, h, 45), expected, "the moved state does not reproduce the run");

    // ...and into one that is somewhere else entirely.
    let c = Inst::ready("move-to-busy", 0.7, None);
    assert_eq!(c.set_real(&[f.load_force], &[300.0]), OK);
    for k in 0..7 {
        assert_eq!(c.step(k as f64 * 2e-4, 2e-4), OK);
    }
    let mut sc: sys::fmi2FMUstate = null_mut();
    assert_eq!(c.deserialize(&bytes, &mut sc), OK);
    assert_eq!(c.set_state(sc), OK);
    assert_eq!(c.run(t, h, 45), expected, "the moved state does not reproduce the run");
}

#[test]
fn get_step_set_round_trip_reproduces_outputs_exactly() {
    let f = fmu();
    let i = Inst::ready("round-trip", -0.95, None);
    let h = 1e-3;
    for k in 0..20 {
        assert_eq!(i.step(k as f64 * h, h), OK);
    }
    let t = 20.0 * h;
    let at_t = i.output_bits();
    let s = i.get_state();
    let first = i.run(t, h, 50);
    for attempt in 0..3 {
        assert_eq!(i.set_state(s), OK);
        assert_eq!(i.output_bits(), at_t, "outputs right after fmi2SetFMUstate");
        assert_eq!(i.get_real(&[f.spool]).1[0], -0.95 * f.e_max, "inputs are restored");
        assert_eq!(i.run(t, h, 50), first, "restore {attempt}");
    }
    // Update the same state in place at a later time, then restore that.
    let mut slot = s;
    // SAFETY: a valid slot holding one of this instance's states.
    assert_eq!(unsafe { lib().fmi2GetFMUstate(i.c, &mut slot) }, OK);
    assert_eq!(slot, s, "fmi2GetFMUstate into an existing state reuses it");
    let t2 = t + 50.0 * h;
    let second = i.run(t2, h, 10);
    assert_eq!(i.set_state(s), OK);
    assert_eq!(i.run(t2, h, 10), second);

    // A state survives fmi2Reset and an fmi2Error, and restores the simulation from both.
    assert_eq!(i.reset(), OK);
    assert_eq!(i.set_state(s), OK);
    assert_eq!(i.run(t2, h, 10), second, "restored after fmi2Reset");
    assert_eq!(i.step(123.0, h), ERROR);
    assert_eq!(i.set_state(s), OK, "fmi2SetFMUstate is allowed in the error state");
    assert_eq!(i.run(t2, h, 10), second, "restored after fmi2Error");
}

/// Masters accumulate time differently (t += h, k*h, integer nanoseconds as libcosim does):
/// each is the same communication point within rounding, and the FMU accepts all of them.
#[test]
fn communication_points_are_compared_with_a_tolerance() {
    let i = Inst::ready("master-time", -0.95, None);
    let h = 1e-3;
    let mut sum = 0.0;
    for k in 0..1000u64 {
        let candidates = [sum, k as f64 * h, (k * 1_000_000) as f64 * 1e-9];
        let t = candidates[(k % 3) as usize];
        assert_eq!(i.step(t, h), OK, "step {k}: t = {t} ({candidates:?})");
        sum += h;
    }
    // A genuinely different time is still refused.
    assert_eq!(i.step(sum + 1e-6, h), ERROR, "a communication point 1 us off");
}

/// An FMU state serialized here is deserialized by a second process (this test binary run
/// again, with other addresses): the bytes hold no pointers, and the run is the same.
#[test]
fn a_serialized_state_works_in_another_process() {
    let dir = std::env::temp_dir().join(format!("ieha-c-abi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (state_file, out_file) = (dir.join("state.bin"), dir.join("outputs.bin"));
    let h = 1e-3;
    let a = Inst::ready("cross-process", -0.95, None);
    let mut t = 0.0;
    for _ in 0..25 {
        assert_eq!(a.step(t, h), OK);
        t += h;
    }
    let s = a.get_state();
    std::fs::write(&state_file, a.serialize(s)).unwrap();
    let expected = a.run(t, h, 30);

    let child = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_process_runs_a_serialized_state", "--nocapture"])
        .args(["--test-threads", "1"])
        .env("IEHA_FMU", common::fmu_path())
        .env("IEHA_CHILD_STATE", &state_file)
        .env("IEHA_CHILD_OUT", &out_file)
        .env("IEHA_CHILD_TIME", t.to_bits().to_string())
        .output()
        .expect("cannot run the test binary again");
    assert!(
        child.status.success(),
        "the child process failed:\n{}\n{}",
        String::from_utf8_lossy(&child.stdout),
        String::from_utf8_lossy(&child.stderr)
    );
    let bytes = std::fs::read(&out_file).expect("the child wrote no outputs");
    let got: Vec<u64> = bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect();
    let expected: Vec<u64> = expected.concat();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(got, expected, "the other process did not reproduce the run bit for bit");
}

/// The second half of [`a_serialized_state_works_in_another_process`]; does nothing when
/// run on its own.
#[test]
fn child_process_runs_a_serialized_state() {
    let (Some(state_file), Some(out_file), Some(t)) = (
        std::env::var_os("IEHA_CHILD_STATE"),
        std::env::var_os("IEHA_CHILD_OUT"),
        std::env::var("IEHA_CHILD_TIME").ok(),
    ) else {
        return;
    };
    let t = f64::from_bits(t.parse().unwrap());
    let bytes = std::fs::read(state_file).unwrap();
    let b = Inst::new("cross-process-child");
    let mut s: sys::fmi2FMUstate = null_mut();
    assert_eq!(b.deserialize(&bytes, &mut s), OK);
    assert_eq!(b.set_state(s), OK);
    let run = b.run(t, 1e-3, 30);
    let out: Vec<u8> = run.concat().iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(out_file, out).unwrap();
}

// -------------------------------------------------------------------------------------------
// Status functions.

#[test]
fn last_successful_time_is_the_end_of_the_last_good_step() {
    let i = Inst::ready("last-time", -0.95, None);
    assert_eq!(i.last_successful_time(), (OK, 0.0), "before any step");
    let mut t = 0.0;
    for h in [1e-3, 2.5e-4, 7e-5, 1e-3, 3.3e-3] {
        assert_eq!(i.step(t, h), OK);
        t += h;
        assert_eq!(i.last_successful_time(), (OK, t), "after the step to {t}");
    }
    // Other kinds have no Real value; fmi2Terminated is false.
    let mut v = 0.0;
    let mut b: sys::fmi2Boolean = 7;
    // SAFETY: valid out-pointers.
    unsafe {
        let s = lib().fmi2GetRealStatus(i.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut v);
        assert_eq!(s, DISCARD, "fmi2GetRealStatus(fmi2DoStepStatus)");
        let s = lib().fmi2GetBooleanStatus(i.c, sys::fmi2StatusKind_fmi2Terminated, &mut b);
        assert_eq!((s, b), (OK, 0), "fmi2GetBooleanStatus(fmi2Terminated)");
        assert_eq!(lib().fmi2Terminate(i.c), OK);
    }
    assert_eq!(i.last_successful_time(), (OK, t), "after fmi2Terminate");
    assert_eq!(i.get_real(&fmu().outputs).0, OK, "final values after fmi2Terminate");
    assert_eq!(i.step(t, 1e-3), ERROR, "fmi2DoStep after fmi2Terminate");
    assert_eq!(i.reset(), OK);
}

/// A step the model cannot complete (the explicit RK4 at a step far beyond its stability
/// limit) is discarded: fmi2Discard, the FMU keeps its state at the step's start, and the
/// last successful time says so.
#[test]
fn a_failed_step_is_discarded_and_reported() {
    let f = fmu();
    let i = Inst::new("discard");
    // SAFETY: arrays of one element.
    unsafe {
        assert_eq!(
            lib().fmi2SetInteger(i.c, [f.solver_method_vr].as_ptr(), 1, [1].as_ptr()),
            OK,
            "solver.method = 1 (RK4)"
        );
    }
    assert_eq!(i.set_real(&[f.solver_step_vr], &[1e-3]), OK);
    i.init(-0.95, None);
    let h = 1e-3;
    let mut t = 0.0;
    let mut status = OK;
    let mut before = i.outputs();
    for _ in 0..200 {
        before = i.outputs();
        status = i.step(t, h);
        if status != OK {
            break;
        }
        t += h;
    }
    assert_eq!(status, DISCARD, "RK4 at 1 ms never failed: the test needs another setup");
    assert_eq!(i.last_successful_time(), (OK, t));
    assert_eq!(i.outputs(), before, "a discarded step must leave the state at its start");
    let since = i.log_count();
    let discarded = i.log_since(0);
    assert!(
        discarded.iter().any(|m| m.level == log::Level::Trace && m.text.contains("fmi2DoStep")),
        "the discard is not logged (fmi2Discard arrives at level Trace): {discarded:#?}"
    );
    // SAFETY: a live component.
    assert_eq!(unsafe { lib().fmi2Terminate(i.c) }, OK, "fmi2Terminate after fmi2Discard");
    assert_eq!(i.step(t, h), ERROR, "fmi2DoStep after fmi2Terminate");
    assert_logged_error(&i, since, &["fmi2DoStep"]);
    assert_eq!(i.reset(), OK);
}

impl Inst {
    /// fmi2GetRealOutputDerivatives into NaN-filled values.
    fn get_output_derivatives(&self, vrs: &[u32], orders: &[i32]) -> (sys::fmi2Status, Vec<f64>) {
        assert_eq!(vrs.len(), orders.len());
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe {
            lib().fmi2GetRealOutputDerivatives(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_mut_ptr())
        };
        (s, values)
    }

    fn set_input_derivatives(&self, vrs: &[u32], orders: &[i32], values: &[f64]) -> sys::fmi2Status {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { lib().fmi2SetRealInputDerivatives(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) }
    }
}

/// canInterpolateInputs="true": the spool position and the load force follow the first
/// derivatives fmi2SetRealInputDerivatives gives them, as ramps from the communication
/// point where they were given, until another value or derivative is set.
#[test]
fn input_derivatives_ramp_the_spool_and_the_force() {
    let f = fmu();
    let i = Inst::ready("ramps", 0.0, None);
    let read = || {
        let (s, v) = i.get_real(&[f.spool, f.load_force]);
        assert_eq!(s, OK);
        (v[0], v[1])
    };
    let (rate, force_rate) = (0.2 * f.e_max / 1e-3, 50.0); // 0.2 Emax per ms; 50 N/s
    assert_eq!(i.set_input_derivatives(&[f.spool, f.load_force], &[1, 1], &[rate, force_rate]), OK);
    assert_eq!(i.step(0.0, 1e-3), OK);
    // fmi2GetReal of an input: what its ramp has reached (to the rounding of X + r*t).
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    let (x, force) = read();
    assert!(close(x, rate * 1e-3) && close(force, force_rate * 1e-3), "{x} {force}");
    // The carriage follows the spool: E moved the way X did.
    let (_, e) = i.get_real(&[dlopen::fmu().vr("carriage.eccentricity")]);
    assert!(e[0] > 0.0, "E = {}", e[0]);
    // A value set now restarts the spool's ramp from it; the force's ramp goes on unbroken.
    assert_eq!(i.set_real(&[f.spool], &[0.0]), OK);
    assert_eq!(i.step(1e-3, 1e-3), OK);
    let (x, force) = read();
    assert!(close(x, rate * 1e-3) && close(force, force_rate * 2e-3), "{x} {force}");
    // A rate of zero holds the value reached.
    assert_eq!(i.set_input_derivatives(&[f.spool], &[1], &[0.0]), OK);
    assert_eq!(i.step(2e-3, 1e-3), OK);
    assert!(close(read().0, rate * 1e-3));
    // Derivatives the model does not use: fmi2Warning, logged, nothing changed.
    let since = i.log_count();
    let load_position = dlopen::fmu().vr("load.position");
    assert_eq!(i.set_input_derivatives(&[f.spool], &[2], &[1e3]), WARNING, "order 2");
    assert_eq!(i.set_input_derivatives(&[load_position], &[1], &[1.0]), WARNING, "load.position");
    let warnings = i.log_since(since);
    assert!(
        warnings
            .iter()
            .filter(|m| m.level == log::Level::Warn && m.text.contains("fmi2SetRealInputDerivatives"))
            .count()
            == 2,
        "{warnings:#?}"
    );
    assert_eq!(i.step(3e-3, 1e-3), OK);
    assert!(close(read().0, rate * 1e-3));
    // load.velocity's derivative (kinematic mode's acceleration): its ramp, read back.
    let load_velocity = dlopen::fmu().vr("load.velocity");
    assert_eq!(i.set_input_derivatives(&[load_velocity], &[1], &[2.0]), OK);
    assert_eq!(i.step(4e-3, 1e-3), OK);
    let (_, v) = i.get_real(&[load_velocity]);
    assert!(close(v[0], 2.0 * 1e-3), "load.velocity {}", v[0]);
}

/// maxOutputDerivativeOrder="1": the first derivatives of the outputs after a step, through
/// dlopen: the state's outputs are their rates (rod.position' is rod.velocity, to the bit),
/// the others finite; refused before the first step and for anything but outputs at order 1.
#[test]
fn output_derivatives_are_the_outputs_rates() {
    let f = fmu();
    let md = dlopen::fmu();
    let (position, velocity) = (md.vr("rod.position"), md.vr("rod.velocity"));
    let i = Inst::new("output-derivatives");
    assert_eq!(i.setup(0.0, None), OK);
    // SAFETY: a live component.
    assert_eq!(unsafe { lib().fmi2EnterInitializationMode(i.c) }, OK);
    let since = i.log_count();
    assert_eq!(i.get_output_derivatives(&[position], &[1]).0, ERROR, "initialization mode");
    assert_logged_error(&i, since, &["fmi2GetRealOutputDerivatives"]);
    let i = Inst::ready("output-derivatives", -0.95, None);
    for k in 0..5 {
        assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
        let (s, rates) = i.get_output_derivatives(&f.outputs, &vec![1; f.outputs.len()]);
        assert_eq!(s, OK);
        assert!(rates.iter().all(|r| r.is_finite()), "{rates:?}");
        let at = |vr: u32| rates[f.outputs.iter().position(|&o| o == vr).unwrap()];
        assert_eq!(at(position).to_bits(), i.get_real(&[velocity]).1[0].to_bits(), "step {k}");
    }
    // The rod runs out: over the next millisecond its position rises by Simpson's rule on
    // the derivatives at its ends and middle (the velocity grows by a quarter over it; the
    // rule's error, h^4/2880 of the fifth derivative, is far below the 1e-3 asked).
    let (_, y0) = i.get_real(&[position]);
    let mut v = Vec::new();
    for k in 0..3 {
        if k > 0 {
            assert_eq!(i.step(5e-3 + (k - 1) as f64 * 0.5e-3, 0.5e-3), OK);
        }
        v.push(i.get_output_derivatives(&[position], &[1]).1[0]);
    }
    let (_, y1) = i.get_real(&[position]);
    let (mean, simpson) = ((y1[0] - y0[0]) / 1e-3, (v[0] + 4.0 * v[1] + v[2]) / 6.0);
    assert!(v[0] > 0.0 && v[2] > 1.2 * v[0], "{v:?}");
    assert!((mean / simpson - 1.0).abs() < 1e-3, "mean velocity {mean} against {simpson}");
    let cases: [(&str, u32, i32, &str); 4] = [
        ("order 2", position, 2, "this FMU gives the orders 1 to 1"),
        ("order 0", position, 0, "this FMU gives the orders 1 to 1"),
        ("an input", f.spool, 1, "not a continuous Real output"),
        ("an unknown value reference", u32::MAX, 1, "unknown value reference"),
    ];
    for (what, vr, order, words) in cases {
        let i = Inst::ready(&format!("bad-output-derivatives-{what}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        let (s, values) = i.get_output_derivatives(&[vr], &[order]);
        assert_eq!(s, ERROR, "{what}");
        assert!(values[0].is_nan(), "{what}: {values:?} written on an error");
        assert_logged_error(&i, since, &["fmi2GetRealOutputDerivatives", words]);
        assert_recovers_after_error(&i, what);
    }
}

/// A start time far from zero (3e9 s: the time's spacing is 4.8e-7 s) steps as any other:
/// a grid that repeated a point it had reached there would never return from fmi2DoStep.
#[test]
fn a_late_start_time_steps_like_any_other() {
    let f = fmu();
    let position = dlopen::fmu().vr("rod.position");
    let run = |start: f64| {
        let i = Inst::new(&format!("start-{start}"));
        assert_eq!(i.set_real(&[f.spool], &[-0.95 * f.e_max]), OK);
        assert_eq!(i.setup(start, None), OK);
        // SAFETY: a live component.
        unsafe {
            assert_eq!(lib().fmi2EnterInitializationMode(i.c), OK);
            assert_eq!(lib().fmi2ExitInitializationMode(i.c), OK);
        }
        for k in 0..20 {
            assert_eq!(i.step(start + k as f64 * 1e-3, 1e-3), OK, "start {start}, step {k}");
        }
        i.get_real(&[position]).1[0]
    };
    // The same motion as from 0 (the grid's points are rounded to the time's spacing there).
    let (late, early) = (run(3e9), run(0.0));
    assert!(late > 0.0 && (late / early - 1.0).abs() < 1e-3, "rod {late} from 3e9 s against {early} from 0");
}

/// Bad arguments: fmi2Error, an error message, no derivative of the call set, and the
/// instance recovers through fmi2Reset.
#[test]
fn bad_input_derivatives_are_errors() {
    let f = fmu();
    let output = f.outputs[0];
    let cases: [(&str, Vec<u32>, Vec<i32>, Vec<f64>, &str); 5] = [
        ("order 0", vec![f.spool], vec![0], vec![1.0], "0 is not allowed"),
        ("a NaN", vec![f.spool, f.load_force], vec![1, 1], vec![1.0, f64::NAN], "not a finite number"),
        ("an output", vec![f.spool, output], vec![1, 1], vec![1.0, 1.0], "not a continuous Real input"),
        ("a parameter", vec![f.solver_step_vr], vec![1], vec![1.0], "not a continuous Real input"),
        ("an unknown value reference", vec![u32::MAX], vec![1], vec![1.0], "unknown value reference"),
    ];
    for (what, vrs, orders, values, words) in cases {
        let i = Inst::ready(&format!("bad-derivatives-{what}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        assert_eq!(i.set_input_derivatives(&vrs, &orders, &values), ERROR, "{what}");
        assert_logged_error(&i, since, &["fmi2SetRealInputDerivatives", words, "no derivative of this call was set"]);
        assert_recovers_after_error(&i, what);
    }
    // A Co-Simulation function: refused by a Model Exchange instance.
    let cname = CString::new("me-derivatives").unwrap();
    let c = instantiate_raw(cname.as_ptr(), ME, f.guid.as_ptr(), false);
    assert!(!c.is_null());
    let inst = Inst { c, name: "me-derivatives".into() };
    let since = inst.log_count();
    assert_eq!(inst.set_input_derivatives(&[f.spool], &[1], &[1.0]), ERROR);
    assert_logged_error(&inst, since, &["fmi2SetRealInputDerivatives", "Co-Simulation"]);
}

#[test]
fn unsupported_functions_are_errors_that_name_themselves() {
    type Case = (&'static str, fn(sys::fmi2Component) -> sys::fmi2Status);
    // SAFETY (all): valid arrays of one element.
    let cases: [Case; 2] = [
        ("fmi2GetDirectionalDerivative", |c| unsafe {
            let (vr, dv) = ([10u32], [1.0]);
            let mut out = [0.0];
            lib().fmi2GetDirectionalDerivative(c, vr.as_ptr(), 1, vr.as_ptr(), 1, dv.as_ptr(), out.as_mut_ptr())
        }),
        ("fmi2CancelStep", |c| unsafe { lib().fmi2CancelStep(c) }),
    ];
    for (name, call) in cases {
        let i = Inst::ready(&format!("unsupported-{name}"), -0.95, None);
        assert_eq!(i.step(0.0, 1e-3), OK);
        let since = i.log_count();
        assert_eq!(call(i.c), ERROR, "{name}");
        assert_logged_error(&i, since, &[name]);
        assert_recovers_after_error(&i, name);
    }
}

// -------------------------------------------------------------------------------------------
// Errors of every kind, and the way back.

#[test]
fn after_any_error_reset_restores_a_working_instance() {
    let f = fmu();
    let area_a = f.params.iter().find(|p| p.start == 0.00047124).map(|p| p.vr).unwrap();
    type Case = (&'static str, &'static str, Box<dyn Fn(&Inst) -> sys::fmi2Status>);
    // (what, the function the message must name, the call); the instance has stepped
    // 5 x 1 ms with stopTime 0.5 s.
    let t = 5e-3;
    let cases: Vec<Case> = vec![
        ("time behind the FMU", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t - 1e-3, 1e-3))),
        ("time ahead of the FMU", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t + 1e-3, 1e-3))),
        ("NaN time", "fmi2DoStep", Box::new(|i: &Inst| i.step(f64::NAN, 1e-3))),
        ("NaN step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, f64::NAN))),
        ("infinite step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, f64::INFINITY))),
        ("zero step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, 0.0))),
        ("negative step", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, -1e-3))),
        ("a step past stopTime", "fmi2DoStep", Box::new(move |i: &Inst| i.step(t, 1.0))),
        ("NaN input", "fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.spool], &[f64::NAN]))),
        ("infinite input", "fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.load_force], &[f64::NEG_INFINITY]))),
        (
            "a fixed parameter after initialization",
            "fmi2SetReal",
            Box::new(move |i: &Inst| i.set_real(&[area_a], &[1e-4])),
        ),
        ("an output", "fmi2SetReal", Box::new(move |i: &Inst| i.set_real(&[f.outputs[0]], &[0.0]))),
        (
            "an Integer parameter after initialization",
            "fmi2SetInteger",
            Box::new(move |i: &Inst| unsafe { lib().fmi2SetInteger(i.c, [f.pistons_vr].as_ptr(), 1, [10].as_ptr()) }),
        ),
        (
            "an fmi2Boolean that is neither 0 nor 1",
            "fmi2SetBoolean",
            Box::new(move |i: &Inst| unsafe { lib().fmi2SetBoolean(i.c, [f.storage_vr].as_ptr(), 1, [2].as_ptr()) }),
        ),
        ("fmi2SetupExperiment after initialization", "fmi2SetupExperiment", Box::new(|i: &Inst| i.setup(0.0, None))),
        (
            "fmi2EnterInitializationMode twice",
            "fmi2EnterInitializationMode",
            Box::new(|i: &Inst| unsafe { lib().fmi2EnterInitializationMode(i.c) }),
        ),
        (
            "fmi2ExitInitializationMode twice",
            "fmi2ExitInitializationMode",
            Box::new(|i: &Inst| unsafe { lib().fmi2ExitInitializationMode(i.c) }),
        ),
        (
            "a terminated instance stepped",
            "fmi2DoStep",
            Box::new(move |i: &Inst| unsafe {
                assert_eq!(lib().fmi2Terminate(i.c), OK);
                i.step(t, 1e-3)
            }),
        ),
        (
            "fmi2Terminate twice",
            "fmi2Terminate",
            Box::new(|i: &Inst| unsafe {
                assert_eq!(lib().fmi2Terminate(i.c), OK);
                lib().fmi2Terminate(i.c)
            }),
        ),
        (
            "a serialization buffer too small",
            "fmi2SerializeFMUstate",
            Box::new(|i: &Inst| unsafe {
                let s = i.get_state();
                let mut buf = [0 as c_char; 8];
                lib().fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), buf.len())
            }),
        ),
        (
            "garbage to deserialize",
            "fmi2DeSerializeFMUstate",
            Box::new(|i: &Inst| {
                let mut s = null_mut();
                i.deserialize(b"FMI2STAT garbage", &mut s)
            }),
        ),
        (
            "fmi2CancelStep without a pending step",
            "fmi2CancelStep",
            Box::new(|i: &Inst| unsafe { lib().fmi2CancelStep(i.c) }),
        ),
    ];
    for (what, function, call) in &cases {
        let i = Inst::new(&format!("error-{what}"));
        i.init(-0.95, Some(0.5));
        for k in 0..5 {
            assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
        }
        let since = i.log_count();
        assert_eq!(call(&i), ERROR, "{what}");
        assert_logged_error(&i, since, &[function]);
        assert_recovers_after_error(&i, what);
    }

    // Errors before the step-complete state.
    let i = Inst::new("error-exit-initialization");
    let radius = f.params.iter().find(|p| p.start == 0.0025).unwrap().vr;
    assert_eq!(i.set_real(&[radius], &[0.0]), OK, "valve.radius = 0 is within min = 0");
    assert_eq!(i.setup(0.0, None), OK);
    // SAFETY: a live component.
    unsafe {
        assert_eq!(lib().fmi2EnterInitializationMode(i.c), OK);
        let since = i.log_count();
        assert_eq!(lib().fmi2ExitInitializationMode(i.c), ERROR, "invalid parameters");
        assert_logged_error(&i, since, &["fmi2ExitInitializationMode", "valve.radius"]);
    }
    assert_recovers_after_error(&i, "fmi2ExitInitializationMode with invalid parameters");

    type Early = (&'static str, fn(&Inst) -> sys::fmi2Status);
    // SAFETY (all): a live component.
    let early: [Early; 6] = [
        ("fmi2DoStep before initialization", |i| i.step(0.0, 1e-3)),
        ("fmi2GetReal in the instantiated state", |i| i.get_real(&[fmu().spool]).0),
        ("fmi2Terminate before initialization", |i| unsafe { lib().fmi2Terminate(i.c) }),
        ("fmi2ExitInitializationMode before entering", |i| unsafe { lib().fmi2ExitInitializationMode(i.c) }),
        ("fmi2SetupExperiment with NaN start", |i| i.setup(f64::NAN, None)),
        ("fmi2SetupExperiment with stop < start", |i| i.setup(1.0, Some(0.5))),
    ];
    let i = Inst::new("error-before-initialization");
    for (what, call) in early {
        let since = i.log_count();
        assert_eq!(call(&i), ERROR, "{what}");
        let function = what.split(' ').next().unwrap();
        assert_logged_error(&i, since, &[function]);
        assert_recovers_after_error(&i, what);
        assert_eq!(i.reset(), OK);
    }
}

// -------------------------------------------------------------------------------------------
// Seeded random call sequences.

/// The 34 functions of FMI 2.0 Co-Simulation: the random test counts its
/// calls of each, and must have called every one.
const FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The FMI 2.0 Co-Simulation states a test can reach (P and X are unreachable: fmi2DoStep
/// never returns fmi2Pending).
#[derive(Clone, Copy, Debug, PartialEq)]
enum St {
    I,
    N,
    C,
    F,
    T,
    E,
}

impl St {
    /// The state an FMU state holds, as the FMU's own serialization names it.
    fn of(s: InstanceState) -> Option<St> {
        match s {
            InstanceState::Instantiated => Some(St::I),
            InstanceState::InitializationMode => Some(St::N),
            InstanceState::StepComplete => Some(St::C),
            InstanceState::StepFailed => Some(St::F),
            InstanceState::Terminated => Some(St::T),
            InstanceState::Error => Some(St::E),
            _ => None,
        }
    }

    /// A state of a running simulation (the model went through fmi2ExitInitializationMode).
    fn initialized(self) -> bool {
        matches!(self, St::C | St::F | St::T)
    }
}

/// What an FMU state (or the instance) holds that decides what later calls may do.
#[derive(Clone, Copy, Debug)]
struct Info {
    st: St,
    time: f64,
    start: f64,
    stop: Option<f64>,
    /// fmi2LastSuccessfulTime.
    last: f64,
}

impl Info {
    fn of(s: &Snapshot<IehaFmu>) -> Option<Info> {
        let st = St::of(s.state)?;
        Some(Info { st, time: s.time, start: s.start_time, stop: s.stop_time, last: s.last_successful_time })
    }
}

const FRESH: Info = Info { st: St::I, time: 0.0, start: 0.0, stop: None, last: 0.0 };

struct Slot {
    inst: Inst,
    info: Info,
    /// This instance's live FMU states and what they hold.
    states: Vec<(sys::fmi2FMUstate, Info)>,
    /// Whether the status categories logStatusError and logStatusDiscard are on
    /// (fmi2SetDebugLogging may switch them off).
    errors_logged: bool,
    discards_logged: bool,
}

impl Slot {
    fn new(name: &str, logging_on: bool) -> Slot {
        Slot {
            inst: Inst::with_logging(name, logging_on),
            info: FRESH,
            states: Vec::new(),
            errors_logged: true,
            discards_logged: true,
        }
    }

    fn owns(&self, s: sys::fmi2FMUstate) -> Option<usize> {
        self.states.iter().position(|(p, _)| *p == s && !s.is_null())
    }
}

/// A set or get argument: a value reference and whether the FMU must accept it.
#[derive(Clone, Copy)]
enum Verdict {
    Valid,
    Invalid,
    /// Depends on rules this test does not model (e.g. the model's own checks).
    Either,
}

/// Probability that the random test picks a deliberately invalid argument for one choice.
/// Any fmi2Error sends the instance to the error state until fmi2Reset, so a higher rate
/// would leave few calls in the step-complete state.
const BAD: f64 = 0.04;

/// The random test's pointer choices for one array argument.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Arrays {
    Valid,
    /// n = 0 and both arrays NULL: a call that does nothing.
    Empty,
    NullVr,
    NullValue,
    /// A length no array of the call has (the FMU must refuse it without reading).
    Huge(usize),
}

/// Lengths no caller can mean.
const HUGE_LENGTHS: [usize; 4] = [HUGE, 1 << 40, usize::MAX / 8, usize::MAX];

/// Text that is not UTF-8 (a lone continuation byte, an overlong encoding, a truncated
/// sequence), for instance names, categories and string values.
fn not_utf8(rng: &mut Rng) -> CString {
    let tails: [&[u8]; 4] = [b"\x80", b"\xc0\xaf", b"\xe2\x82", b"\xff\xfe"];
    let mut bytes = b"fuzz-".to_vec();
    bytes.extend_from_slice(tails[rng.below(tails.len())]);
    bytes.extend_from_slice(format!("-{}", rng.below(1000)).as_bytes());
    CString::new(bytes).unwrap()
}

/// The frame of fmi2SerializeFMUstate (src/fmi2/snapshot.rs: magic, format version, GUID,
/// the model's state version, payload, FNV-1a checksum), written independently of the FMU
/// so the test can forge well-formed buffers around any payload.
fn frame(payload: &[u8], guid: &[u8], state_version: u32) -> Vec<u8> {
    let mut out = b"FMI2STAT".to_vec();
    out.extend_from_slice(&1u16.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&state_version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let sum = out.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3));
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

fn guid() -> &'static str {
    fmu().guid.to_str().unwrap()
}

const STATE_VERSION: u32 = <IehaFmu as ieha::fmi2::Model>::STATE_VERSION;

/// Decodes a serialized FMU state the way the FMU does (same format, same model type).
fn decode(bytes: &[u8]) -> Result<Snapshot<IehaFmu>, String> {
    snapshot::deserialize::<IehaFmu>(bytes, guid(), STATE_VERSION)
}

/// What a buffer handed to fmi2DeSerializeFMUstate must give.
#[derive(Clone, Copy, Debug)]
enum Expect {
    Refused,
    Accepted(Info),
    /// Well-formed, but whether the model accepts its contents is the model's business.
    Maybe(Info),
}

/// The seed and call count of the random test: $IEHA_FUZZ_SEED and $IEHA_FUZZ_CALLS
/// (decimal or 0x-hexadecimal), or the defaults.
fn env_number(name: &str, default: u64) -> u64 {
    let Ok(text) = std::env::var(name) else {
        return default;
    };
    let t = text.trim().replace('_', "");
    let parsed = match t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => t.parse(),
    };
    parsed.unwrap_or_else(|_| panic!("{name}={text} is not a number"))
}

struct Fuzz {
    rng: Rng,
    slots: Vec<Slot>,
    /// Serialized states, any instance's, with what they hold.
    blobs: Vec<(Vec<u8>, Info)>,
    /// Pointers of freed states (any instance), to hand back later.
    freed: Vec<sys::fmi2FMUstate>,
    generation: usize,
    /// Calls of the FMU's functions so far.
    calls: usize,
    by_status: [usize; 5],
    /// Calls per function, in the order of [`FUNCTIONS`].
    per_function: [usize; 34],
    /// How often each interesting thing happened: the sequence must reach them.
    coverage: std::collections::BTreeMap<&'static str, usize>,
    /// The instance the current calls go to (name; whether its error and discard messages
    /// are on), for the log check; `None` for a call without an instance.
    target: Option<(String, bool, bool)>,
    /// Where the part of the captured log that the last call may have written starts.
    log_mark: usize,
    /// Wall time per kind of operation.
    elapsed: std::collections::BTreeMap<&'static str, std::time::Duration>,
    /// Zeroed memory passed as a component: not an instance, and never written.
    stray: Box<[u64; 8192]>,
    /// The instance that forged FMU states are tried on.
    probe: Inst,
}

impl Fuzz {
    fn new(seed: u64) -> Fuzz {
        let mut fuzz = Fuzz {
            rng: Rng::new(seed),
            slots: Vec::new(),
            blobs: Vec::new(),
            freed: Vec::new(),
            generation: 0,
            calls: 0,
            by_status: [0; 5],
            per_function: [0; 34],
            coverage: Default::default(),
            target: None,
            log_mark: 0,
            elapsed: Default::default(),
            stray: Box::new([0; 8192]),
            probe: Inst::new("fuzz-forged"),
        };
        fuzz.count("fmi2Instantiate");
        for k in 0..3 {
            fuzz.count("fmi2Instantiate");
            fuzz.slots.push(Slot::new(&format!("fuzz-{k}-0"), false));
        }
        fuzz
    }

    fn hit(&mut self, what: &'static str) {
        *self.coverage.entry(what).or_default() += 1;
    }

    /// Counts a call of the function `what` names first; returns the function's name.
    fn count(&mut self, what: &str) -> &'static str {
        let name = what.split(|c: char| !c.is_ascii_alphanumeric()).next().unwrap_or("");
        let Some(i) = FUNCTIONS.iter().position(|&f| f == name) else {
            panic!("{what}: not one of the 34 functions");
        };
        self.per_function[i] += 1;
        self.calls += 1;
        FUNCTIONS[i]
    }

    /// The following calls go to slot `k`'s instance.
    fn aim(&mut self, k: usize) {
        let s = &self.slots[k];
        self.target = Some((s.inst.name.clone(), s.errors_logged, s.discards_logged));
        self.log_mark = common::log_position();
    }

    /// The following calls go to no instance (a NULL or stray component).
    fn aim_nowhere(&mut self) {
        self.target = None;
        self.log_mark = common::log_position();
    }

    /// Counts the call, checks that `s` is an fmi2Status, and that an fmi2Error or
    /// fmi2Discard came with a message that names the function (unless the host switched
    /// the status' category off: then with none).
    fn check_status(&mut self, what: &str, s: sys::fmi2Status) {
        let name = self.count(what);
        assert!(s <= FATAL, "call {}: {what} returned {s}, not an fmi2Status", self.calls);
        self.by_status[s as usize] += 1;
        if matches!(s, DISCARD | ERROR | FATAL)
            && let Some((target, errors_on, discards_on)) = self.target.clone()
        {
            let (level, on) =
                if s == DISCARD { (log::Level::Trace, discards_on) } else { (log::Level::Error, errors_on) };
            let log = common::messages_after(self.log_mark);
            let mine: Vec<&Message> = log.iter().filter(|m| m.target == *target && m.level == level).collect();
            let prefix = format!("{name}: ");
            if on {
                assert!(
                    mine.iter().any(|m| m.text.starts_with(&prefix) && m.text.len() > prefix.len() + 8),
                    "call {}: {what} returned {s} without a message that names {name} (instance '{target}'): {mine:#?}",
                    self.calls
                );
            } else {
                assert!(mine.is_empty(), "call {}: {what}: its category is off, yet {mine:#?}", self.calls);
                self.hit("a status message the host switched off stayed silent");
            }
            // A caught panic is a bug whatever the instance holds. Outputs that are not
            // finite are one too, unless the state was forged: the FMU does not re-validate
            // the parameters of a restored state, and some values (an accumulator.gas_volume
            // of 1e304, within its declared range) overflow; it says so and returns 0.
            let panic = mine.iter().find(|m| m.text.contains("please report it"));
            assert!(panic.is_none(), "call {}: {what}: {panic:?}", self.calls);
            let internal = mine.iter().find(|m| m.text.contains("internal error"));
            if internal.is_some() && target == self.probe.name {
                self.hit("a forged state whose outputs are not finite (reported)");
            } else {
                assert!(internal.is_none(), "call {}: {what}: {internal:?}", self.calls);
            }
        }
        self.log_mark = common::log_position();
    }

    /// Applies the standard's transitions: any fmi2Error leaves the instance in the error
    /// state.
    fn after(&mut self, k: usize, s: sys::fmi2Status) {
        if s == ERROR {
            self.slots[k].info.st = St::E;
        }
    }

    /// After a call returned fmi2OK: in every state that allows fmi2GetReal, the outputs can
    /// be read and are finite numbers.
    fn outputs_are_finite(&mut self, k: usize, what: &str) {
        let st = self.slots[k].info.st;
        if st == St::I {
            return;
        }
        let (s, v) = self.slots[k].inst.get_real(&fmu().outputs);
        self.check_status("fmi2GetReal", s);
        assert_eq!(
            s, OK,
            "call {}: {what} returned fmi2OK, then fmi2GetReal of the outputs failed in state {st:?}",
            self.calls
        );
        assert!(v.iter().all(|x| x.is_finite()), "call {}: outputs not finite after {what}: {v:?}", self.calls);
    }

    fn expect(&self, what: &str, s: sys::fmi2Status, allowed: &[sys::fmi2Status]) {
        assert!(allowed.contains(&s), "call {}: {what} returned {s}, expected one of {allowed:?}", self.calls);
    }

    /// A value reference that no variable of the asked type has.
    fn unknown_vr(&mut self, kind_max: u32) -> u32 {
        match self.rng.below(4) {
            0 => kind_max + 1,
            1 => u32::MAX,
            2 => 999_999,
            _ => self.rng.next_u64() as u32 | 0x1000,
        }
    }

    /// A Real to set: value reference, value, verdict and, for a deliberate attack, its name.
    fn real_value(&mut self, st: St) -> (u32, f64, Verdict, Option<&'static str>) {
        let f = fmu();
        let bad = self.rng.chance(BAD);
        let settable_param = matches!(st, St::I | St::N);
        let in_set_state = matches!(st, St::I | St::N | St::C);
        if !bad && st == St::C && self.rng.chance(0.02) {
            // The attack the standard's footnote 6 names: a fixed parameter after
            // initialization (every parameter of this model is fixed).
            let p = *self.rng.pick(&f.params);
            return (p.vr, p.start, Verdict::Invalid, Some("a fixed parameter set after initialization"));
        }
        if !bad {
            let r = &mut self.rng;
            if settable_param && r.chance(0.4) {
                let p = *r.pick(&f.params);
                // Physically sensible values near the start; solver.step stays near its
                // start (or 1 ms, where RK4 fails) so a step never needs millions of
                // internal steps.
                let mut x = p.start * r.range(0.8, 1.25);
                if p.vr == f.solver_step_vr && r.chance(0.5) {
                    x = 1e-3;
                }
                if let Some(max) = p.max {
                    x = x.min(max);
                }
                return (p.vr, x, Verdict::Valid, None);
            }
            let (vr, x) = if r.chance(0.5) {
                (f.spool, r.range(-1.2, 1.2) * f.e_max)
            } else {
                (f.load_force, r.range(-500.0, 500.0))
            };
            let v = if in_set_state { Verdict::Valid } else { Verdict::Invalid };
            return (vr, x, v, None);
        }
        let max_vr = *f.all_reals.iter().max().unwrap();
        match self.rng.below(6) {
            0 => {
                // A parameter: all are fixed, so settable before initialization ends only.
                let p = *self.rng.pick(&f.params);
                if settable_param {
                    (p.vr, p.start, Verdict::Valid, None)
                } else {
                    (p.vr, p.start, Verdict::Invalid, Some("a fixed parameter set after initialization"))
                }
            }
            1 => (*self.rng.pick(&f.outputs), 0.0, Verdict::Invalid, Some("an output set")),
            2 => (*self.rng.pick(&f.locals), 0.0, Verdict::Invalid, Some("a calculated local set")),
            3 => (self.unknown_vr(max_vr), 0.0, Verdict::Invalid, Some("an unknown Real value reference")),
            4 => {
                let vr = if self.rng.chance(0.5) { f.spool } else { self.rng.pick(&f.params).vr };
                let x = *self.rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
                (vr, x, Verdict::Invalid, Some("a Real that is not finite"))
            }
            _ => {
                // Below a declared min = 0.
                let candidates: Vec<Param> = f.params.iter().copied().filter(|p| p.min == Some(0.0)).collect();
                let p = *self.rng.pick(&candidates);
                (p.vr, -self.rng.range(1e-9, 1.0), Verdict::Invalid, Some("a Real below its minimum"))
            }
        }
    }

    fn arrays(&mut self) -> Arrays {
        if !self.rng.chance(BAD) {
            return Arrays::Valid;
        }
        match self.rng.below(4) {
            0 => Arrays::Empty,
            1 => Arrays::NullVr,
            2 => Arrays::NullValue,
            _ => Arrays::Huge(*self.rng.pick(&HUGE_LENGTHS)),
        }
    }

    /// The name of an attack through the arrays, for the coverage table.
    fn arrays_attack(arrays: Arrays) -> Option<&'static str> {
        match arrays {
            Arrays::Valid => None,
            Arrays::Empty => Some("nvr = 0 with NULL arrays"),
            Arrays::NullVr => Some("vr[] NULL"),
            Arrays::NullValue => Some("value[] NULL"),
            Arrays::Huge(_) => Some("a huge nvr"),
        }
    }

    /// The status a get/set must return given the verdicts of its values (`None`: both
    /// fmi2OK and fmi2Error are acceptable).
    fn verdict(arrays: Arrays, n: usize, state_allows: bool, verdicts: &[Verdict]) -> Option<sys::fmi2Status> {
        if !state_allows {
            return Some(ERROR);
        }
        match arrays {
            Arrays::Empty => return Some(OK),
            Arrays::NullVr | Arrays::NullValue | Arrays::Huge(_) => return Some(ERROR),
            Arrays::Valid if n == 0 => return Some(OK),
            Arrays::Valid => {}
        }
        if verdicts.iter().any(|v| matches!(v, Verdict::Invalid)) {
            return Some(ERROR);
        }
        if verdicts.iter().all(|v| matches!(v, Verdict::Valid)) {
            return Some(OK);
        }
        None
    }

    /// Records the attacks of a call that the FMU refused.
    fn refused(&mut self, s: sys::fmi2Status, attacks: &[Option<&'static str>]) {
        if s == ERROR {
            for a in attacks.iter().flatten() {
                self.hit(a);
            }
        }
    }

    fn set_real(&mut self, k: usize) {
        let st = self.slots[k].info.st;
        let n = self.rng.below(4);
        let mut vrs = Vec::new();
        let mut values = Vec::new();
        let mut verdicts = Vec::new();
        let mut attacks = Vec::new();
        for _ in 0..n {
            let (vr, x, v, attack) = self.real_value(st);
            vrs.push(vr);
            values.push(x);
            verdicts.push(v);
            attacks.push(attack);
        }
        let arrays = self.arrays();
        let c = self.slots[k].inst.c;
        let (vp, xp, len) = match arrays {
            Arrays::Valid => (vrs.as_ptr(), values.as_ptr(), n),
            Arrays::Empty => (null(), null(), 0),
            Arrays::NullVr => (null(), values.as_ptr(), n.max(1)),
            Arrays::NullValue => (vrs.as_ptr(), null(), n.max(1)),
            Arrays::Huge(h) => (vrs.as_ptr(), values.as_ptr(), h),
        };
        // SAFETY: valid arrays of `n` elements, or NULL / a garbage length under test.
        let s = unsafe { lib().fmi2SetReal(c, vp, len, xp) };
        self.check_status("fmi2SetReal", s);
        let allows = matches!(st, St::I | St::N | St::C);
        if let Some(e) = Self::verdict(arrays, n, allows, &verdicts) {
            self.expect(&format!("fmi2SetReal({vrs:?}, {values:?}) [{arrays:?}] in {st:?}"), s, &[e]);
        } else {
            self.expect("fmi2SetReal", s, &[OK, ERROR]);
        }
        if allows && matches!(arrays, Arrays::Valid) {
            self.refused(s, &attacks);
        }
        if allows {
            self.refused(s, &[Self::arrays_attack(arrays)]);
        }
        if s == OK && arrays == Arrays::Empty {
            self.hit("nvr = 0 with NULL arrays");
        }
        self.after(k, s);
    }

    fn get_real(&mut self, k: usize) {
        let f = fmu();
        let st = self.slots[k].info.st;
        let n = self.rng.below(5);
        let mut vrs = Vec::new();
        let mut verdicts = Vec::new();
        let mut attack = None;
        for _ in 0..n {
            let bad = self.rng.chance(BAD);
            match if bad { 9 } else { self.rng.below(9) } {
                0..=5 => {
                    vrs.push(*self.rng.pick(&f.outputs));
                    verdicts.push(Verdict::Valid);
                }
                6..=8 => {
                    // Inputs and parameters: in initialization mode the standard only
                    // promises outputs.
                    vrs.push(*self.rng.pick(&f.all_reals));
                    verdicts.push(if st == St::N { Verdict::Either } else { Verdict::Valid });
                }
                _ => {
                    let max_vr = *f.all_reals.iter().max().unwrap();
                    vrs.push(self.unknown_vr(max_vr));
                    verdicts.push(Verdict::Invalid);
                    attack = Some("an unknown Real value reference");
                }
            }
        }
        let arrays = self.arrays();
        let mut values = vec![f64::NAN; n];
        let c = self.slots[k].inst.c;
        let (vp, xp, len) = match arrays {
            Arrays::Valid => (vrs.as_ptr(), values.as_mut_ptr(), n),
            Arrays::Empty => (null(), null_mut(), 0),
            Arrays::NullVr => (null(), values.as_mut_ptr(), n.max(1)),
            Arrays::NullValue => (vrs.as_ptr(), null_mut(), n.max(1)),
            Arrays::Huge(h) => (vrs.as_ptr(), values.as_mut_ptr(), h),
        };
        // SAFETY: as in set_real.
        let s = unsafe { lib().fmi2GetReal(c, vp, len, xp) };
        self.check_status("fmi2GetReal", s);
        let allows = st != St::I;
        match Self::verdict(arrays, n, allows, &verdicts) {
            Some(e) => self.expect(&format!("fmi2GetReal({vrs:?}) [{arrays:?}] in {st:?}"), s, &[e]),
            None => self.expect("fmi2GetReal", s, &[OK, ERROR]),
        }
        if allows {
            let array_attack = Self::arrays_attack(arrays);
            self.refused(s, &[if arrays == Arrays::Valid { attack } else { array_attack }]);
        }
        if s == OK && arrays == Arrays::Valid {
            assert!(values.iter().all(|v| v.is_finite()), "call {}: fmi2GetReal({vrs:?}) = {values:?}", self.calls);
        }
        self.after(k, s);
    }

    fn integer_or_boolean(&mut self, k: usize, only_set: bool) {
        let f = fmu();
        let st = self.slots[k].info.st;
        let bad = self.rng.chance(BAD);
        let integer = self.rng.chance(0.6);
        // Every Integer variable is a fixed parameter: setting one after initialization is
        // an error, so a valid sequence rarely tries.
        let setting = (only_set || self.rng.chance(0.5)) && (bad || !(integer && st == St::C) || self.rng.chance(0.03));
        let mut attack = None;
        let (vr, value) = match (integer, bad) {
            (true, false) => match self.rng.below(10) {
                0..=4 => (f.pistons_vr, 5 + self.rng.below(36) as i32),
                5 | 6 => (f.solver_method_vr, self.rng.below(3) as i32),
                // The other options (pump and distributor models, load mode, opening law),
                // mostly at their start value 0: the detailed models cost more per step.
                _ => {
                    let options: Vec<(u32, i32, i32)> = f
                        .integers
                        .iter()
                        .copied()
                        .filter(|i| i.0 != f.pistons_vr && i.0 != f.solver_method_vr)
                        .collect();
                    let (vr, min, max) = *self.rng.pick(&options);
                    let n =
                        if self.rng.chance(0.3) { min + self.rng.below((max - min + 1) as usize) as i32 } else { 0 };
                    (vr, n)
                }
            },
            (true, true) => match self.rng.below(2) {
                0 => {
                    let (vr, _, _) = *self.rng.pick(&f.integers);
                    (vr, *self.rng.pick(&[0, -3, 1001, 2, 3, i32::MIN, i32::MAX]))
                }
                _ => {
                    attack = Some("an unknown Integer value reference");
                    (self.unknown_vr(100), 1)
                }
            },
            (false, false) => (f.storage_vr, 0),
            (false, true) => match self.rng.below(3) {
                0 => (f.storage_vr, 1),
                1 => {
                    attack = Some("an fmi2Boolean neither 0 nor 1");
                    (f.storage_vr, *self.rng.pick(&[2, -1, 255]))
                }
                _ => {
                    attack = Some("an unknown Boolean value reference");
                    (self.unknown_vr(100), 0)
                }
            },
        };
        let known = if integer { f.integers.iter().find(|i| i.0 == vr).copied() } else { None };
        let verdict = match (integer, known) {
            (true, None) => Verdict::Invalid,
            (true, Some((_, min, max))) if !(min..=max).contains(&value) => {
                attack = Some("an Integer outside its declared range");
                Verdict::Invalid
            }
            (false, _) if vr != f.storage_vr || !(0..=1).contains(&value) => Verdict::Invalid,
            _ => Verdict::Valid,
        };
        if setting && integer && known.is_some() && st == St::C {
            attack = Some("a fixed Integer parameter set after initialization");
        }
        let arrays = self.arrays();
        let c = self.slots[k].inst.c;
        let vrs = [vr];
        let mut values = [value];
        let (vp, len) = match arrays {
            Arrays::NullVr => (null(), 1),
            Arrays::Empty => (null(), 0),
            Arrays::Huge(h) => (vrs.as_ptr(), h),
            _ => (vrs.as_ptr(), 1),
        };
        let null_value = matches!(arrays, Arrays::NullValue | Arrays::Empty);
        // SAFETY: arrays of one element, or NULL / garbage length under test.
        let s = unsafe {
            match (setting, integer) {
                (true, true) => lib().fmi2SetInteger(c, vp, len, if null_value { null() } else { values.as_ptr() }),
                (true, false) => lib().fmi2SetBoolean(c, vp, len, if null_value { null() } else { values.as_ptr() }),
                (false, true) => {
                    lib().fmi2GetInteger(c, vp, len, if null_value { null_mut() } else { values.as_mut_ptr() })
                }
                (false, false) => {
                    lib().fmi2GetBoolean(c, vp, len, if null_value { null_mut() } else { values.as_mut_ptr() })
                }
            }
        };
        let what = format!(
            "fmi2{}{}(vr {vr}, {value}) [{arrays:?}] in {st:?}",
            if setting { "Set" } else { "Get" },
            if integer { "Integer" } else { "Boolean" }
        );
        self.check_status(&what, s);
        let (allows, verdict) = if setting {
            // The state machine allows fmi2Set* in I, N and C; in C only inputs may be set
            // (storage.active), not the Integer variables: all are fixed parameters.
            let verdict = if integer && st == St::C { Verdict::Invalid } else { verdict };
            (matches!(st, St::I | St::N | St::C), verdict)
        } else {
            let known = if integer { known.is_some() } else { vr == f.storage_vr };
            let v = if !known {
                Verdict::Invalid
            } else if st == St::N {
                Verdict::Either
            } else {
                Verdict::Valid
            };
            if known {
                attack = None;
            }
            (st != St::I, v)
        };
        match Self::verdict(arrays, 1, allows, &[verdict]) {
            Some(e) => self.expect(&what, s, &[e]),
            None => self.expect(&what, s, &[OK, ERROR]),
        }
        if arrays == Arrays::Valid {
            self.refused(s, &[attack]);
        } else if allows {
            self.refused(s, &[Self::arrays_attack(arrays)]);
        }
        self.after(k, s);
    }

    fn do_step(&mut self, k: usize) {
        let Info { st, time, stop, .. } = self.slots[k].info;
        let r = &mut self.rng;
        let (h, h_valid) = match if r.chance(BAD) { r.below(3) } else { 3 } {
            0 => (0.0, false),
            1 => (-r.range(1e-6, 1e-2), false),
            2 => (*r.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]), false),
            _ => (r.range(1e-5, 2e-3), true),
        };
        let (t, t_valid) = match if r.chance(BAD) { r.below(3) } else { 3 + r.below(5) } {
            0 => (time + 1e-3 + r.unit(), false),
            1 => (time - 1e-3 - r.unit(), false),
            2 => (f64::NAN, false),
            // A master that accumulates time differently: within the tolerance.
            3 => (time * (1.0 + 1e-12) + 1e-15, true),
            _ => (time, true),
        };
        let c = self.slots[k].inst.c;
        // SAFETY: a live component.
        let s = unsafe { lib().fmi2DoStep(c, t, h, r.below(2) as sys::fmi2Boolean) };
        let what = format!("fmi2DoStep({t}, {h}) at FMU time {time}, stop {stop:?}, in {st:?}");
        self.check_status(&what, s);
        if st != St::C || !h_valid || !t_valid {
            self.expect(&what, s, &[ERROR]);
        } else {
            match stop {
                Some(stop) if t + h > stop + 1e-6 => self.expect(&what, s, &[ERROR]),
                Some(stop) if t + h > stop => self.expect(&what, s, &[OK, DISCARD, ERROR]),
                _ => self.expect(&what, s, &[OK, DISCARD]),
            }
        }
        if st == St::C && s == OK {
            self.hit("fmi2DoStep OK");
        }
        match s {
            OK => (self.slots[k].info.time, self.slots[k].info.last) = (t + h, t + h),
            DISCARD => {
                self.hit("fmi2DoStep discarded");
                (self.slots[k].info.st, self.slots[k].info.last) = (St::F, t);
            }
            _ => self.after(k, s),
        }
    }

    /// A state pointer to hand to the FMU: one of this instance's, another's, a freed one,
    /// NULL or garbage.
    fn some_state(&mut self, k: usize) -> sys::fmi2FMUstate {
        let r = &mut self.rng;
        let own = &self.slots[k].states;
        match if r.chance(4.0 * BAD) { 6 + r.below(4) } else { 0 } {
            0 if !own.is_empty() => own[r.below(own.len())].0,
            6 => {
                let other = &self.slots[r.below(self.slots.len())].states;
                if other.is_empty() { null_mut() } else { other[r.below(other.len())].0 }
            }
            7 if !self.freed.is_empty() => self.freed[r.below(self.freed.len())],
            8 => null_mut(),
            _ => (r.next_u64() & !7) as usize as sys::fmi2FMUstate,
        }
    }

    /// A buffer for fmi2DeSerializeFMUstate: a good one, or one damaged, forged or foreign
    /// in one of many ways; and what the FMU must make of it.
    fn some_buffer(&mut self) -> (Vec<u8>, Expect, &'static str) {
        if self.blobs.is_empty() || self.rng.chance(0.15) {
            let n = self.rng.below(600);
            let mut b = self.rng.bytes(n);
            if n >= 8 && self.rng.chance(0.5) {
                b[..8].copy_from_slice(b"FMI2STAT");
            }
            return (b, Expect::Refused, "random bytes");
        }
        let (b, info) = self.blobs[self.rng.below(self.blobs.len())].clone();
        let header = 24 + guid().len();
        let payload = &b[header..b.len() - 8];
        let r = &mut self.rng;
        match r.below(13) {
            0 => {
                let n = r.below(b.len());
                (b[..n].to_vec(), Expect::Refused, "a truncated state")
            }
            1 => {
                let mut b = b;
                let i = r.below(b.len());
                b[i] ^= 1 << r.below(8);
                (b, Expect::Refused, "a state with a flipped bit")
            }
            2 => {
                let mut b = b;
                let n = 1 + r.below(16);
                b.extend(r.bytes(n));
                (b, Expect::Refused, "a state with trailing bytes")
            }
            3 => {
                let other = format!("{{{:08x}-0000-4000-8000-{:012x}}}", r.next_u64() as u32, r.next_u64() >> 16);
                (frame(payload, other.as_bytes(), STATE_VERSION), Expect::Refused, "another model's state")
            }
            4 => (frame(payload, guid().as_bytes(), STATE_VERSION + 1), Expect::Refused, "a newer state version"),
            5 | 6 => {
                // Another type behind a well-formed frame: what the FMU may accept is what
                // decodes as its model.
                let s = decode(&b).unwrap();
                let foreign = Snapshot {
                    model: {
                        let n = r.below(64);
                        r.bytes(n)
                    },
                    state: s.state,
                    time: s.time,
                    start_time: s.start_time,
                    stop_time: s.stop_time,
                    last_successful_time: s.last_successful_time,
                };
                let bytes = snapshot::serialize(&foreign, guid(), STATE_VERSION).unwrap();
                let expect = match decode(&bytes).ok().as_ref().and_then(Info::of) {
                    Some(info) => Expect::Maybe(info),
                    None => Expect::Refused,
                };
                (bytes, expect, "a foreign payload in a good frame")
            }
            7..=9 => {
                // The state machine's state rewritten: to another state of a running
                // simulation (or of one not yet running) it is a state the FMU could have
                // handed out; to a mode of Model Exchange, a step in progress or a fatal
                // error, never.
                let mut s = decode(&b).unwrap();
                use InstanceState::*;
                let to = *r.pick(&[
                    Instantiated,
                    InitializationMode,
                    StepComplete,
                    StepFailed,
                    Terminated,
                    Error,
                    EventMode,
                    ContinuousTimeMode,
                    StepInProgress,
                    Fatal,
                ]);
                s.state = to;
                let bytes = snapshot::serialize(&s, guid(), STATE_VERSION).unwrap();
                let expect = match St::of(to) {
                    None => Expect::Refused,
                    Some(st) if st.initialized() == info.st.initialized() => Expect::Accepted(Info { st, ..info }),
                    Some(st) => Expect::Maybe(Info { st, ..info }),
                };
                (bytes, expect, "a forged state machine state")
            }
            10 => {
                let mut s = decode(&b).unwrap();
                let bad = *r.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
                match r.below(4) {
                    0 => s.time = bad,
                    1 => s.start_time = bad,
                    2 => s.last_successful_time = bad,
                    _ => s.stop_time = Some(bad),
                }
                let bytes = snapshot::serialize(&s, guid(), STATE_VERSION).unwrap();
                (bytes, Expect::Refused, "a forged time that is not finite")
            }
            _ => (b, Expect::Accepted(info), "a good state"),
        }
    }

    fn state_call(&mut self, k: usize) {
        let st = self.slots[k].info.st;
        let c = self.slots[k].inst.c;
        match self.rng.below(6) {
            0 => {
                // fmi2GetFMUstate: into a new state, an existing one, or a foreign slot.
                let mut slot = if self.rng.chance(0.7) || self.slots[k].states.is_empty() {
                    null_mut()
                } else {
                    self.some_state(k)
                };
                let original = slot;
                let null_slot = self.rng.chance(BAD / 4.0);
                // SAFETY: a valid slot, or NULL under test.
                let s = unsafe { lib().fmi2GetFMUstate(c, if null_slot { null_mut() } else { &mut slot }) };
                let what = format!("fmi2GetFMUstate(*slot = {original:?}, NULL slot {null_slot}) in {st:?}");
                self.check_status(&what, s);
                let info = self.slots[k].info;
                if null_slot {
                    self.expect(&what, s, &[ERROR]);
                    self.hit("fmi2GetFMUstate(c, NULL)");
                } else if original.is_null() {
                    self.expect(&what, s, &[OK]);
                    assert!(!slot.is_null());
                    assert!(self.slots[k].owns(slot).is_none(), "fmi2GetFMUstate handed out a live state twice");
                    self.slots[k].states.push((slot, info));
                    self.freed.retain(|&p| p != slot);
                } else if let Some(j) = self.slots[k].owns(original) {
                    self.expect(&what, s, &[OK]);
                    assert_eq!(slot, original);
                    self.slots[k].states[j].1 = info;
                } else {
                    self.expect(&what, s, &[ERROR]);
                    assert_eq!(slot, original, "a refused fmi2GetFMUstate wrote the slot");
                }
                self.after(k, s);
            }
            1 => {
                let state = self.some_state(k);
                // SAFETY: the FMU only compares the pointer.
                let s = unsafe { lib().fmi2SetFMUstate(c, state) };
                let what = format!("fmi2SetFMUstate({state:?}) in {st:?}");
                self.check_status(&what, s);
                match self.slots[k].owns(state) {
                    Some(j) => {
                        self.expect(&what, s, &[OK]);
                        self.slots[k].info = self.slots[k].states[j].1;
                        self.hit("fmi2SetFMUstate OK");
                    }
                    None => {
                        self.expect(&what, s, &[ERROR]);
                        self.after(k, s);
                    }
                }
            }
            2 => {
                let mut slot = if self.rng.chance(0.1) { null_mut() } else { self.some_state(k) };
                let original = slot;
                // SAFETY: a valid slot.
                let s = unsafe { lib().fmi2FreeFMUstate(c, &mut slot) };
                let what = format!("fmi2FreeFMUstate(*slot = {original:?}) in {st:?}");
                self.check_status(&what, s);
                if original.is_null() {
                    self.expect(&what, s, &[OK]);
                } else if let Some(j) = self.slots[k].owns(original) {
                    self.expect(&what, s, &[OK]);
                    assert!(slot.is_null());
                    self.slots[k].states.remove(j);
                    self.freed.push(original);
                } else {
                    self.expect(&what, s, &[ERROR]);
                    if self.freed.contains(&original) {
                        self.hit("a freed FMU state freed again");
                    }
                    self.after(k, s);
                }
            }
            3 => {
                // Serialize, sometimes into too small a buffer.
                let state = self.some_state(k);
                let mut size = 0usize;
                // SAFETY: valid out-pointer.
                let s = unsafe { lib().fmi2SerializedFMUstateSize(c, state, &mut size) };
                let what = format!("fmi2SerializedFMUstateSize({state:?}) in {st:?}");
                self.check_status(&what, s);
                let Some(j) = self.slots[k].owns(state) else {
                    self.expect(&what, s, &[ERROR]);
                    self.after(k, s);
                    return;
                };
                self.expect(&what, s, &[OK]);
                let short = self.rng.chance(0.1);
                let len = if short { self.rng.below(size) } else { size };
                let mut buf = vec![0u8; len];
                // SAFETY: a buffer of `len` bytes.
                let s = unsafe { lib().fmi2SerializeFMUstate(c, state, buf.as_mut_ptr() as *mut c_char, len) };
                self.check_status("fmi2SerializeFMUstate", s);
                if short {
                    self.expect("fmi2SerializeFMUstate into a short buffer", s, &[ERROR]);
                    self.after(k, s);
                } else {
                    self.expect("fmi2SerializeFMUstate", s, &[OK]);
                    self.hit("fmi2SerializeFMUstate OK");
                    let info = self.slots[k].states[j].1;
                    // What the FMU wrote is what this test thinks the state holds.
                    let held = decode(&buf).unwrap_or_else(|e| panic!("call {}: own state: {e}", self.calls));
                    assert_eq!(
                        St::of(held.state),
                        Some(info.st),
                        "call {}: the state's state machine state",
                        self.calls
                    );
                    assert_eq!(held.time.to_bits(), info.time.to_bits(), "call {}: the state's time", self.calls);
                    let last = held.last_successful_time;
                    assert!(
                        (last - info.last).abs() <= 1e-9 * last.abs().max(1.0),
                        "call {}: {last} {info:?}",
                        self.calls
                    );
                    // The test's own writer of the frame agrees with the FMU's, byte for byte.
                    let header = 24 + guid().len();
                    assert_eq!(frame(&buf[header..buf.len() - 8], guid().as_bytes(), STATE_VERSION), buf);
                    if self.blobs.len() < 64 {
                        self.blobs.push((buf, info));
                    } else {
                        let at = self.rng.below(64);
                        self.blobs[at] = (buf, info);
                    }
                }
            }
            _ => {
                // Deserialize a good, damaged, forged or foreign buffer.
                let (bytes, expect, kind) = self.some_buffer();
                let mut slot = if self.rng.chance(0.85) { null_mut() } else { self.some_state(k) };
                let original = slot;
                // SAFETY: a buffer of bytes.len() bytes and a valid slot.
                let s = unsafe { lib().fmi2DeSerializeFMUstate(c, bytes.as_ptr() as _, bytes.len(), &mut slot) };
                let what = format!(
                    "fmi2DeSerializeFMUstate({} bytes, {kind}, {expect:?}, *slot = {original:?}) in {st:?}",
                    bytes.len()
                );
                self.check_status(&what, s);
                let owned = self.slots[k].owns(original);
                let foreign_slot = !original.is_null() && owned.is_none();
                let info = match expect {
                    _ if foreign_slot => None,
                    Expect::Refused => None,
                    Expect::Accepted(info) => {
                        self.expect(&what, s, &[OK]);
                        Some(info)
                    }
                    Expect::Maybe(info) => {
                        self.expect(&what, s, &[OK, ERROR]);
                        self.hit(if s == OK { "a forged state accepted" } else { "a forged state refused" });
                        (s == OK).then_some(info)
                    }
                };
                let Some(info) = info else {
                    self.expect(&what, s, &[ERROR]);
                    assert_eq!(slot, original, "a refused deserialization wrote the slot");
                    if !foreign_slot {
                        self.hit(kind);
                    }
                    self.after(k, s);
                    return;
                };
                self.hit("fmi2DeSerializeFMUstate OK");
                match owned {
                    Some(j) => self.slots[k].states[j].1 = info,
                    None => {
                        assert!(!slot.is_null());
                        self.slots[k].states.push((slot, info));
                        self.freed.retain(|&p| p != slot);
                    }
                }
            }
        }
    }

    fn life_cycle(&mut self, k: usize) {
        let Info { st, .. } = self.slots[k].info;
        let c = self.slots[k].inst.c;
        // Out of order calls are errors; in the step-complete state they are rarer.
        let op = if st == St::C && !self.rng.chance(4.0 * BAD) {
            *self.rng.pick(&[5, 6, 6, 6, 6])
        } else {
            self.rng.below(7)
        };
        match op {
            0 => {
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2Reset(c) };
                self.check_status("fmi2Reset", s);
                self.expect(&format!("fmi2Reset in {st:?}"), s, &[OK]);
                self.slots[k].info = FRESH;
            }
            1 => {
                let start = *self.rng.pick(&[0.0, 0.0, 0.5, 3.25]);
                let (stop, valid) = match self.rng.below(6) {
                    0..=2 => (None, true),
                    3 | 4 => (Some(start + self.rng.range(0.005, 0.05)), true),
                    _ => (Some(start - 0.1), false),
                };
                let s = self.slots[k].inst.setup(start, stop);
                let what = format!("fmi2SetupExperiment({start}, {stop:?}) in {st:?}");
                self.check_status(&what, s);
                if st == St::I && valid {
                    self.expect(&what, s, &[OK]);
                    let info = &mut self.slots[k].info;
                    (info.start, info.time, info.stop, info.last) = (start, start, stop, start);
                } else {
                    self.expect(&what, s, &[ERROR]);
                    self.after(k, s);
                }
            }
            2 => {
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2EnterInitializationMode(c) };
                self.check_status("fmi2EnterInitializationMode", s);
                let what = format!("fmi2EnterInitializationMode in {st:?}");
                if st == St::I {
                    self.expect(&what, s, &[OK]);
                    self.slots[k].info.st = St::N;
                } else {
                    self.expect(&what, s, &[ERROR]);
                    self.after(k, s);
                }
            }
            3 | 4 => {
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2ExitInitializationMode(c) };
                let what = format!("fmi2ExitInitializationMode in {st:?}");
                self.check_status(&what, s);
                if st == St::N {
                    // Random parameters may be inconsistent: then it is an error.
                    self.expect(&what, s, &[OK, ERROR]);
                    self.hit(if s == OK {
                        "fmi2ExitInitializationMode OK"
                    } else {
                        "fmi2ExitInitializationMode refused"
                    });
                    if s == OK {
                        let info = &mut self.slots[k].info;
                        (info.st, info.time, info.last) = (St::C, info.start, info.start);
                    }
                } else {
                    self.expect(&what, s, &[ERROR]);
                }
                self.after(k, s);
            }
            5 => {
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2Terminate(c) };
                let what = format!("fmi2Terminate in {st:?}");
                self.check_status(&what, s);
                if matches!(st, St::C | St::F) {
                    self.expect(&what, s, &[OK]);
                    self.slots[k].info.st = St::T;
                } else {
                    self.expect(&what, s, &[ERROR]);
                    self.after(k, s);
                }
            }
            _ => {
                let kind = self.rng.below(5) as sys::fmi2StatusKind;
                let null_value = self.rng.chance(BAD);
                let mut t = f64::NAN;
                // SAFETY: a valid out-pointer, or NULL under test.
                let s = unsafe { lib().fmi2GetRealStatus(c, kind, if null_value { null_mut() } else { &mut t }) };
                let what = format!("fmi2GetRealStatus({kind}, NULL value {null_value}) in {st:?}");
                self.check_status(&what, s);
                if !matches!(st, St::C | St::F | St::T) || null_value {
                    self.expect(&what, s, &[ERROR]);
                } else if kind == LAST_SUCCESSFUL_TIME {
                    self.expect(&what, s, &[OK]);
                    let last = self.slots[k].info.last;
                    assert!(
                        (t - last).abs() <= 1e-9 * last.abs().max(1.0),
                        "call {}: last successful time {t}, expected {last}",
                        self.calls
                    );
                } else {
                    self.expect(&what, s, &[DISCARD]);
                }
                self.after(k, s);
            }
        }
    }

    /// The functions of no use to this model: String access (it has no String variable),
    /// the unsupported capabilities, and the asynchronous status queries. All with random
    /// and hostile arguments.
    fn other_functions(&mut self, k: usize) {
        let st = self.slots[k].info.st;
        let c = self.slots[k].inst.c;
        let f = fmu();
        let r = &mut self.rng;
        let n = *r.pick(&[0, 1, 1, 2, HUGE, usize::MAX]);
        let vrs: Vec<u32> = (0..2).map(|_| *r.pick(&[0, 1, 2, f.spool, u32::MAX])).collect();
        let vp = if r.chance(0.2) { null() } else { vrs.as_ptr() };
        let status_kind = if r.chance(0.9) { r.below(4) as sys::fmi2StatusKind } else { r.next_u64() as u32 };
        let null_out = r.chance(0.1);
        let which = r.below(9);
        match which {
            0 => {
                let mut values: [sys::fmi2String; 2] = [null(); 2];
                let out = if r.chance(0.2) { null_mut() } else { values.as_mut_ptr() };
                // SAFETY: arrays of 2 elements, or NULL, or a length that must be refused.
                let s = unsafe { lib().fmi2GetString(c, vp, n, out) };
                let what = format!("fmi2GetString(n = {n}) in {st:?}");
                self.check_status(&what, s);
                let allowed = st != St::I;
                self.expect(&what, s, &[if allowed && n == 0 { OK } else { ERROR }]);
                if allowed && n > 0 {
                    self.hit("a String value reference (the model has none)");
                }
                self.after(k, s);
            }
            1 => {
                let bad = not_utf8(r);
                let choices: [*const c_char; 4] = [c"x".as_ptr(), c"%s%n%s".as_ptr(), bad.as_ptr(), null()];
                let values: Vec<*const c_char> = (0..2).map(|_| *r.pick(&choices)).collect();
                let xp = if r.chance(0.2) { null() } else { values.as_ptr() };
                let len = n;
                // SAFETY: arrays of 2 elements, or NULL, or a length that must be refused.
                let s = unsafe { lib().fmi2SetString(c, vp, len, xp) };
                let what = format!("fmi2SetString(n = {len}) in {st:?}");
                self.check_status(&what, s);
                let allowed = matches!(st, St::I | St::N | St::C);
                self.expect(&what, s, &[if allowed && len == 0 { OK } else { ERROR }]);
                if len > 0 && len <= 2 && !xp.is_null() && values[..len].contains(&bad.as_ptr()) {
                    self.hit("a String value that is not UTF-8");
                }
                self.after(k, s);
            }
            2 => {
                let mut out = [0.0; 2];
                let dv = [1.0; 2];
                // SAFETY: arrays of 2 elements or NULL; the function is unsupported and must not
                // read them (the lengths may be garbage).
                let s = unsafe {
                    lib().fmi2GetDirectionalDerivative(
                        c,
                        vp,
                        n,
                        vp,
                        n,
                        dv.as_ptr(),
                        if null_out { null_mut() } else { out.as_mut_ptr() },
                    )
                };
                self.check_status(&format!("fmi2GetDirectionalDerivative(n = {n}) in {st:?}"), s);
                self.expect("fmi2GetDirectionalDerivative (providesDirectionalDerivative=false)", s, &[ERROR]);
                self.after(k, s);
            }
            3 => {
                // The first derivative random (orders below 1, values that are not finite,
                // rates that drive the spool into its stops); the second one of order 2.
                let order = [*r.pick(&[1, 1, 1, 2, 0, -1]), 2];
                let values = [*r.pick(&[0.0, 0.0, -5.0, 1e3, f64::NAN, f64::INFINITY]), 0.0];
                // SAFETY: as above.
                let s = unsafe { lib().fmi2SetRealInputDerivatives(c, vp, n, order.as_ptr(), values.as_ptr()) };
                let what = format!("fmi2SetRealInputDerivatives(vr = {:?}, n = {n}) in {st:?}", &vrs[..n.min(2)]);
                self.check_status(&what, s);
                // Refused: a wrong state, a garbage length, NULL arrays, a value reference of
                // no continuous Real input. The spool and the force follow first derivatives;
                // the second one of order 2 is a warning.
                let allowed = matches!(st, St::I | St::N | St::C);
                let given = n == 0 || (n <= 2 && !vp.is_null());
                let m = n.min(2);
                let inputs = given && vrs[..m].iter().all(|&vr| vr == f.spool || vr == f.load_force);
                let sound = (0..m).all(|i| order[i] >= 1 && values[i].is_finite());
                let expected = if !(allowed && inputs && sound) {
                    ERROR
                } else if order[..m].iter().any(|&o| o >= 2) {
                    WARNING
                } else {
                    OK
                };
                if allowed && inputs && !sound && n >= 1 {
                    self.hit("an input derivative of order < 1 or not finite");
                }
                self.expect(&what, s, &[expected]);
                if expected == OK && n == 1 {
                    self.hit("an input derivative set");
                }
                if expected == WARNING && s == WARNING {
                    self.hit("an input derivative of order 2 (a warning)");
                }
                self.after(k, s);
            }
            4 => {
                // Two outputs beside the pool's other value references; order 1 (the
                // maximum), or one that must be refused.
                let (first, second) = (f.outputs[0], *f.outputs.last().unwrap());
                let outs: Vec<u32> = (0..2).map(|_| *r.pick(&[first, second, first, f.spool, 0, u32::MAX])).collect();
                let op = if vp.is_null() { null() } else { outs.as_ptr() };
                let order = [*r.pick(&[1, 1, 1, 2, 0, -1]), 1];
                let mut values = [f64::NAN; 2];
                let out = if null_out { null_mut() } else { values.as_mut_ptr() };
                // SAFETY: arrays of 2 elements, or NULL, or a length that must be refused.
                let s = unsafe { lib().fmi2GetRealOutputDerivatives(c, op, n, order.as_ptr(), out) };
                let what = format!("fmi2GetRealOutputDerivatives(vr = {:?}, n = {n}) in {st:?}", &outs[..n.min(2)]);
                self.check_status(&what, s);
                let allowed = matches!(st, St::C | St::F | St::T | St::E);
                let m = n.min(2);
                let given = n == 0 || (n <= 2 && !op.is_null() && !null_out);
                let outputs = given && outs[..m].iter().all(|vr| f.outputs.contains(vr));
                let sound = order[..m].iter().all(|&o| o == 1);
                self.expect(&what, s, &[if allowed && outputs && sound { OK } else { ERROR }]);
                if s == OK && n >= 1 {
                    assert!(values[..m].iter().all(|v| v.is_finite()), "call {}: {what}: {values:?}", self.calls);
                    self.hit("an output derivative read");
                }
                if allowed && outputs && !sound && n >= 1 {
                    self.hit("an output derivative of an order above 1 or below 1");
                }
                self.after(k, s);
            }
            5 => {
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2CancelStep(c) };
                self.check_status(&format!("fmi2CancelStep in {st:?}"), s);
                self.expect("fmi2CancelStep (no asynchronous step)", s, &[ERROR]);
                self.after(k, s);
            }
            _ => {
                let mut status = OK;
                let mut integer = 0;
                let mut boolean = 7;
                let mut string: sys::fmi2String = c"untouched".as_ptr();
                // SAFETY: valid out-pointers, or NULL under test.
                let (name, s) = unsafe {
                    match which {
                        6 => (
                            "fmi2GetStatus",
                            lib().fmi2GetStatus(c, status_kind, if null_out { null_mut() } else { &mut status }),
                        ),
                        7 => (
                            "fmi2GetIntegerStatus",
                            lib().fmi2GetIntegerStatus(
                                c,
                                status_kind,
                                if null_out { null_mut() } else { &mut integer },
                            ),
                        ),
                        _ if r.chance(0.5) => (
                            "fmi2GetBooleanStatus",
                            lib().fmi2GetBooleanStatus(
                                c,
                                status_kind,
                                if null_out { null_mut() } else { &mut boolean },
                            ),
                        ),
                        _ => (
                            "fmi2GetStringStatus",
                            lib().fmi2GetStringStatus(c, status_kind, if null_out { null_mut() } else { &mut string }),
                        ),
                    }
                };
                let what = format!("{name}({status_kind}, NULL value {null_out}) in {st:?}");
                self.check_status(&what, s);
                let allowed = matches!(st, St::C | St::F | St::T);
                let terminated = name == "fmi2GetBooleanStatus" && status_kind == sys::fmi2StatusKind_fmi2Terminated;
                let e = match (allowed && !null_out, terminated) {
                    (false, _) => ERROR,
                    (true, true) => OK,
                    // fmi2DoStep never returns fmi2Pending: nothing to report.
                    (true, false) => DISCARD,
                };
                self.expect(&what, s, &[e]);
                if s == OK {
                    assert_eq!(boolean, 0, "fmi2Terminated: the slave never asks to end the simulation");
                }
                if s != OK {
                    assert_eq!(string, c"untouched".as_ptr(), "{what} wrote its output");
                }
                self.after(k, s);
            }
        }
    }

    fn debug_logging(&mut self, k: usize) {
        let c = self.slots[k].inst.c;
        let bad = not_utf8(&mut self.rng);
        let valid: [*const c_char; 6] = [
            c"logEvents".as_ptr(),
            c"logStatusDiscard".as_ptr(),
            c"logCalls".as_ptr(),
            c"logStatusWarning".as_ptr(),
            c"logStatusFatal".as_ptr(),
            c"logStatusError".as_ptr(),
        ];
        let invalid: [*const c_char; 4] = [c"logNothing".as_ptr(), c"%s%n%s".as_ptr(), bad.as_ptr(), null()];
        let n = self.rng.below(3);
        let cats: Vec<*const c_char> = (0..n)
            .map(|_| match self.rng.below(100) {
                // logStatusError rarely: when it is off, errors pass silently.
                0..=2 => valid[5],
                3..=84 => *self.rng.pick(&valid[..5]),
                _ => *self.rng.pick(&invalid),
            })
            .collect();
        let ok = cats.iter().all(|p| valid.contains(p));
        let on = self.rng.chance(0.6);
        let huge = self.rng.chance(BAD / 2.0);
        // SAFETY: an array of n C strings or NULLs, or a length that must be refused.
        let s =
            unsafe { lib().fmi2SetDebugLogging(c, on as sys::fmi2Boolean, if huge { HUGE } else { n }, cats.as_ptr()) };
        self.check_status("fmi2SetDebugLogging", s);
        self.expect("fmi2SetDebugLogging", s, &[if ok && !huge { OK } else { ERROR }]);
        if cats.contains(&bad.as_ptr()) && !huge {
            self.hit("a log category that is not UTF-8");
        }
        if s == OK {
            let slot = &mut self.slots[k];
            if cats.contains(&valid[5]) {
                slot.errors_logged = on;
            }
            if cats.contains(&valid[1]) {
                slot.discards_logged = on;
            }
        }
        self.after(k, s);
    }

    /// One function called with a NULL component, or memory that is not an instance.
    fn null_component(&mut self) {
        self.aim_nowhere();
        let calls = component_calls();
        let (name, call) = calls[self.rng.below(calls.len())];
        let stray = self.rng.chance(0.3);
        let c = if stray { self.stray.as_mut_ptr() as sys::fmi2Component } else { null_mut() };
        let s = call(c);
        self.check_status(name, s);
        self.expect(&format!("{name}({})", if stray { "not an instance" } else { "NULL" }), s, &[ERROR]);
    }

    /// The functions without a component, and fmi2FreeInstance(NULL).
    fn constant_functions(&mut self) {
        self.aim_nowhere();
        // SAFETY: no arguments; static strings; NULL is allowed.
        unsafe {
            match self.rng.below(3) {
                0 => {
                    self.count("fmi2GetTypesPlatform");
                    assert_eq!(CStr::from_ptr(lib().fmi2GetTypesPlatform()).to_str(), Ok("default"));
                }
                1 => {
                    self.count("fmi2GetVersion");
                    assert_eq!(CStr::from_ptr(lib().fmi2GetVersion()).to_str(), Ok("2.0"));
                }
                _ => {
                    self.count("fmi2FreeInstance");
                    lib().fmi2FreeInstance(null_mut());
                }
            }
        }
    }

    /// fmi2Instantiate with a hostile argument: no instance, and a message under the name
    /// the FMU was given (or "?" when it has none).
    fn instantiate_attack(&mut self) {
        self.aim_nowhere();
        let f = fmu();
        self.generation += 1;
        let name = CString::new(format!("fuzz-instantiate-{}", self.generation)).unwrap();
        let bad = not_utf8(&mut self.rng);
        let wrong_guid = CString::new(format!("{{{:016x}}}", self.rng.next_u64())).unwrap();
        let callbacks = callbacks();
        let cb: *const sys::fmi2CallbackFunctions = &callbacks;
        let case = self.rng.below(9);
        let (name_ptr, kind, guid_ptr, cbs, target, what): (_, _, _, _, &str, &'static str) = match case {
            0 => (null(), CS, f.guid.as_ptr(), cb, "?", "instanceName NULL"),
            1 => (c"".as_ptr(), CS, f.guid.as_ptr(), cb, "", "instanceName empty"),
            2 => (bad.as_ptr(), CS, f.guid.as_ptr(), cb, "?", "an instanceName that is not UTF-8"),
            3 => (name.as_ptr(), CS, wrong_guid.as_ptr(), cb, name.to_str().unwrap(), "a wrong GUID"),
            4 => (name.as_ptr(), CS, null(), cb, name.to_str().unwrap(), "a NULL GUID"),
            5 => (name.as_ptr(), CS, bad.as_ptr(), cb, name.to_str().unwrap(), "a GUID that is not UTF-8"),
            6 => (
                name.as_ptr(),
                2 + self.rng.below(100) as u32,
                f.guid.as_ptr(),
                cb,
                name.to_str().unwrap(),
                "an fmuType that is neither",
            ),
            7 => (name.as_ptr(), CS, f.guid.as_ptr(), null(), "", "callbacks NULL"),
            _ => (name.as_ptr(), ME, f.guid.as_ptr(), cb, name.to_str().unwrap(), "Model Exchange"),
        };
        self.count("fmi2Instantiate");
        let mark = common::log_position();
        // SAFETY: C strings or NULL, a callback struct or NULL.
        let c = unsafe { lib().fmi2Instantiate(name_ptr, kind, guid_ptr, f.resources.as_ptr(), cbs, 0, 0) };
        if case == 8 {
            assert!(!c.is_null(), "fmi2Instantiate for Model Exchange");
            self.count("fmi2FreeInstance");
            // SAFETY: a live instance, freed once.
            unsafe { lib().fmi2FreeInstance(c) };
            return;
        }
        assert!(c.is_null(), "call {}: fmi2Instantiate with {what} returned an instance", self.calls);
        if case != 7 {
            let log = common::messages_after(mark);
            assert!(
                log.iter().any(|m| m.target == target
                    && m.level == log::Level::Error
                    && m.text.starts_with("fmi2Instantiate: ")),
                "call {}: fmi2Instantiate with {what}: no message under '{target}': {log:#?}",
                self.calls
            );
        }
        self.hit(what);
    }

    /// A serialized state with bits flipped in its payload and the checksum made right
    /// again (forged, not damaged): the FMU must refuse what does not decode as its model,
    /// and may accept or refuse the rest; what it accepts must neither crash it, nor make
    /// it panic, lie or hang. Tried on an instance of its own: restored, read, stepped a
    /// little, freed, and the instance reset.
    fn forged_probe(&mut self) {
        if self.blobs.is_empty() {
            return self.constant_functions();
        }
        let (b, _) = self.blobs[self.rng.below(self.blobs.len())].clone();
        let header = 24 + guid().len();
        let mut p = b[header..b.len() - 8].to_vec();
        for _ in 0..1 + self.rng.below(3) {
            let i = self.rng.below(p.len());
            p[i] ^= 1 << self.rng.below(8);
        }
        let bytes = frame(&p, guid().as_bytes(), STATE_VERSION);
        let info = decode(&bytes).ok().as_ref().and_then(Info::of);
        self.target = Some((self.probe.name.clone(), true, true));
        self.log_mark = common::log_position();
        let c = self.probe.c;
        let mut state: sys::fmi2FMUstate = null_mut();
        // SAFETY: a buffer of bytes.len() bytes and a valid slot.
        let s = unsafe { lib().fmi2DeSerializeFMUstate(c, bytes.as_ptr() as _, bytes.len(), &mut state) };
        let what = format!("fmi2DeSerializeFMUstate of a forged payload holding {info:?}");
        self.check_status(&what, s);
        self.expect(&what, s, if info.is_some() { &[OK, ERROR] } else { &[ERROR] });
        self.hit(if s == OK { "a forged payload accepted" } else { "a forged payload refused" });
        if let Some(info) = info
            && s == OK
        {
            // SAFETY: a live component and its own FMU state.
            unsafe {
                let s = lib().fmi2SetFMUstate(c, state);
                self.check_status("fmi2SetFMUstate (forged)", s);
                self.expect("fmi2SetFMUstate of an accepted forged state", s, &[OK]);
                if info.st != St::I {
                    let (s, _) = self.probe.get_real(&fmu().outputs);
                    self.check_status("fmi2GetReal (forged)", s);
                    self.expect("fmi2GetReal of a forged state's outputs", s, &[OK, ERROR]);
                }
                let s = lib().fmi2DoStep(c, info.time, 1e-5, 0);
                self.check_status(&format!("fmi2DoStep of a forged state {info:?}"), s);
                self.expect("fmi2DoStep of a forged state", s, &[OK, DISCARD, ERROR]);
                let s = lib().fmi2FreeFMUstate(c, &mut state);
                self.check_status("fmi2FreeFMUstate (forged)", s);
                self.expect("fmi2FreeFMUstate of a forged state", s, &[OK]);
            }
        }
        // SAFETY: a live component.
        let s = unsafe { lib().fmi2Reset(c) };
        self.check_status("fmi2Reset (forged)", s);
        self.expect("fmi2Reset after a forged state", s, &[OK]);
    }

    fn reinstantiate(&mut self, k: usize) {
        self.generation += 1;
        // Sometimes a name beyond ASCII (valid UTF-8), sometimes with logging on.
        let name = if self.rng.chance(0.2) {
            format!("fuzz-{k}-{}-ünïcödé-%s", self.generation)
        } else {
            format!("fuzz-{k}-{}", self.generation)
        };
        let logging_on = self.rng.chance(0.2);
        self.count("fmi2FreeInstance");
        self.count("fmi2Instantiate");
        let old = std::mem::replace(&mut self.slots[k], Slot::new(&name, logging_on));
        // fmi2FreeInstance releases the old instance's states too.
        self.freed.extend(old.states.iter().map(|s| s.0));
        drop(old);
    }

    /// An instance that can no longer step is brought back through the whole life cycle,
    /// every call a checked random call: fmi2Reset, random sets, fmi2SetupExperiment,
    /// fmi2EnterInitializationMode, random sets, fmi2ExitInitializationMode.
    fn guided_init(&mut self, k: usize) {
        self.aim(k);
        let st = self.slots[k].info.st;
        let c = self.slots[k].inst.c;
        // SAFETY: a live component.
        let s = unsafe { lib().fmi2Reset(c) };
        self.check_status("fmi2Reset", s);
        self.expect(&format!("fmi2Reset in {st:?}"), s, &[OK]);
        self.slots[k].info = FRESH;
        let phases: [&dyn Fn(&mut Fuzz); 3] = [
            &|z: &mut Fuzz| {
                let st = z.slots[k].info.st;
                let s = z.slots[k].inst.setup(0.0, None);
                z.check_status("fmi2SetupExperiment", s);
                z.expect(&format!("fmi2SetupExperiment in {st:?}"), s, &[if st == St::I { OK } else { ERROR }]);
                z.after(k, s);
            },
            &|z: &mut Fuzz| {
                let st = z.slots[k].info.st;
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2EnterInitializationMode(z.slots[k].inst.c) };
                z.check_status("fmi2EnterInitializationMode", s);
                z.expect(&format!("fmi2EnterInitializationMode in {st:?}"), s, &[if st == St::I { OK } else { ERROR }]);
                if s == OK {
                    z.slots[k].info.st = St::N;
                }
                z.after(k, s);
            },
            &|z: &mut Fuzz| {
                let st = z.slots[k].info.st;
                // SAFETY: a live component.
                let s = unsafe { lib().fmi2ExitInitializationMode(z.slots[k].inst.c) };
                z.check_status("fmi2ExitInitializationMode", s);
                let what = format!("fmi2ExitInitializationMode in {st:?}");
                if st == St::N {
                    z.expect(&what, s, &[OK, ERROR]);
                    z.hit(if s == OK { "fmi2ExitInitializationMode OK" } else { "fmi2ExitInitializationMode refused" });
                } else {
                    z.expect(&what, s, &[ERROR]);
                }
                if s == OK {
                    let info = &mut z.slots[k].info;
                    (info.st, info.time, info.last) = (St::C, info.start, info.start);
                }
                z.after(k, s);
            },
        ];
        for (p, phase) in phases.iter().enumerate() {
            if p != 2 {
                // Random sets before the next phase (in I, then in N).
                for _ in 0..self.rng.below(4) {
                    if self.rng.chance(0.7) {
                        self.set_real(k);
                    } else {
                        self.integer_or_boolean(k, true);
                    }
                }
            }
            phase(self);
        }
        if self.slots[k].info.st == St::C {
            self.outputs_are_finite(k, "fmi2ExitInitializationMode");
        }
    }

    fn one_call(&mut self) {
        let k = self.rng.below(self.slots.len());
        self.aim(k);
        let before = self.by_status[OK as usize];
        let what = match self.rng.below(100) {
            0..=13 => {
                self.set_real(k);
                "fmi2SetReal"
            }
            14..=24 => {
                self.get_real(k);
                "fmi2GetReal"
            }
            25..=32 => {
                self.integer_or_boolean(k, false);
                "fmi2Set/GetInteger/Boolean"
            }
            33..=56 => {
                self.do_step(k);
                "fmi2DoStep"
            }
            57..=70 => {
                self.state_call(k);
                "an FMU state function"
            }
            71..=89 => {
                self.life_cycle(k);
                "a life-cycle or status function"
            }
            90..=93 => {
                self.other_functions(k);
                "String, unsupported and status functions"
            }
            94..=95 => {
                self.debug_logging(k);
                "fmi2SetDebugLogging"
            }
            96 => {
                self.null_component();
                return;
            }
            97 => {
                self.constant_functions();
                return;
            }
            98 => {
                if self.rng.chance(0.5) {
                    self.instantiate_attack();
                } else {
                    self.forged_probe();
                }
                return;
            }
            _ => {
                self.reinstantiate(k);
                return;
            }
        };
        if self.by_status[OK as usize] > before {
            self.aim(k);
            self.outputs_are_finite(k, what);
        }
    }
}

#[test]
fn random_call_sequences_never_crash_or_lie() {
    let seed = env_number("IEHA_FUZZ_SEED", 0x1e4a_2013_f1a9);
    let calls = env_number("IEHA_FUZZ_CALLS", 100_000) as usize;
    eprintln!(
        "random calls: seed {seed:#x}, {calls} calls (reproduce with IEHA_FUZZ_SEED={seed:#x} IEHA_FUZZ_CALLS={calls})"
    );
    let mut fuzz = Fuzz::new(seed);
    // Bias towards the step-complete state, where the interesting calls are allowed: an
    // instance that cannot step any more is taken through its life cycle again now and then.
    while fuzz.calls < calls {
        let k = fuzz.rng.below(fuzz.slots.len());
        let stuck = matches!(fuzz.slots[k].info.st, St::I | St::E | St::T | St::F);
        let started = std::time::Instant::now();
        let kind = if stuck && fuzz.rng.chance(0.3) {
            fuzz.guided_init(k);
            "guided initialization"
        } else {
            fuzz.one_call();
            "random call"
        };
        *fuzz.elapsed.entry(kind).or_default() += started.elapsed();
    }
    let by = fuzz.by_status;
    eprintln!(
        "random calls: {} (fmi2OK {}, fmi2Warning {}, fmi2Discard {}, fmi2Error {}, fmi2Fatal {}; {} without a status), \
         {} live FMU states, {} blobs",
        fuzz.calls,
        by[0],
        by[1],
        by[2],
        by[3],
        by[4],
        fuzz.calls - by.iter().sum::<usize>(),
        fuzz.slots.iter().map(|s| s.states.len()).sum::<usize>(),
        fuzz.blobs.len()
    );
    eprintln!("calls per function:");
    for (name, n) in FUNCTIONS.iter().zip(fuzz.per_function) {
        eprintln!("  {name:<30} {n:>7}");
    }
    eprintln!("coverage:");
    for (what, n) in &fuzz.coverage {
        eprintln!("  {what:<55} {n:>7}");
    }
    eprintln!("time: {:?}", fuzz.elapsed);
    assert!(fuzz.calls >= calls);
    let never: Vec<&str> = FUNCTIONS.iter().zip(fuzz.per_function).filter(|p| p.1 == 0).map(|p| *p.0).collect();
    assert!(never.is_empty(), "never called: {never:?}");
    // At the default 100 000 calls each is reached many times over; the thresholds scale
    // with IEHA_FUZZ_CALLS (and only mean something from about 20 000 calls).
    let scaled = |n: usize| (n * calls / 100_000).max(1);
    for (what, at_least) in [
        ("fmi2DoStep OK", 2000),
        // Discards come from rare random parameter sets: about 30 in 100,000 calls, 3 in the
        // first 20,000 (memcheck's run); a count that small varies with the seed's path, so
        // the floor asks for a few.
        ("fmi2DoStep discarded", 10),
        ("fmi2SetFMUstate OK", 200),
        ("fmi2SerializeFMUstate OK", 200),
        ("fmi2DeSerializeFMUstate OK", 150),
        ("fmi2ExitInitializationMode OK", 1500),
        ("fmi2ExitInitializationMode refused", 50),
        ("a fixed parameter set after initialization", 40),
        ("a fixed Integer parameter set after initialization", 10),
        ("an output set", 50),
        ("a calculated local set", 50),
        ("an unknown Real value reference", 150),
        ("an unknown Integer value reference", 30),
        ("a huge nvr", 100),
        ("vr[] NULL", 100),
        ("value[] NULL", 100),
        ("nvr = 0 with NULL arrays", 50),
        ("a String value reference (the model has none)", 50),
        ("a log category that is not UTF-8", 10),
        ("a String value that is not UTF-8", 5),
        ("an input derivative set", 2),
        ("an input derivative of order < 1 or not finite", 2),
        ("an output derivative read", 5),
        ("an output derivative of an order above 1 or below 1", 5),
        ("an instanceName that is not UTF-8", 5),
        ("a wrong GUID", 5),
        ("a freed FMU state freed again", 10),
        ("a truncated state", 40),
        ("a state with a flipped bit", 40),
        ("another model's state", 40),
        ("a newer state version", 40),
        ("a foreign payload in a good frame", 80),
        ("a forged state machine state", 40),
        ("a forged time that is not finite", 40),
        ("a forged payload refused", 20),
        ("a forged payload accepted", 20),
        ("random bytes", 100),
        ("a status message the host switched off stayed silent", 100),
    ] {
        let got = fuzz.coverage.get(what).copied().unwrap_or(0);
        assert!(got >= scaled(at_least), "the sequence reached {what} only {got} times");
    }
    // The sequence must have exercised both sides.
    assert!(by[OK as usize] > calls / 5, "too few fmi2OK: {by:?}");
    assert!(by[ERROR as usize] > calls / 10, "too few fmi2Error: {by:?}");
    // fmi2Warning only where expected: an input derivative the model does not use.
    let warned = fuzz.coverage.get("an input derivative of order 2 (a warning)").copied().unwrap_or(0);
    assert_eq!(by[1], warned, "fmi2Warning where none was expected");
    assert_eq!(by[4], 0, "fmi2Fatal");
    assert!(fuzz.stray.iter().all(|&w| w == 0), "the FMU wrote into memory that is not an instance");
}

// -------------------------------------------------------------------------------------------
// The structural options.

fn set_integer(inst: &Inst, vr: u32, n: i32) -> sys::fmi2Status {
    // SAFETY: arrays of one element.
    unsafe { lib().fmi2SetInteger(inst.c, &vr, 1, &n) }
}

/// fmi2GetReal of many values at once (one evaluation of the model for the call) gives,
/// bit for bit, what one call per value gives: in initialization mode, after steps, with the
/// averaged and the per-piston pump.
#[test]
fn a_batched_get_real_is_the_values_one_by_one() {
    let f = fmu();
    for pump in [0, 1] {
        let inst = Inst::new(&format!("batch-{pump}"));
        assert_eq!(set_integer(&inst, f.model_pump_vr, pump), OK);
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.set_real(&[f.spool], &[-0.95 * f.e_max]), OK);
        // SAFETY: a live component.
        assert_eq!(unsafe { lib().fmi2EnterInitializationMode(inst.c) }, OK);
        let compare = |when: &str| {
            let (s, batch) = inst.get_real(&f.all_reals);
            assert_eq!(s, OK, "{when}");
            for (&vr, value) in f.all_reals.iter().zip(&batch) {
                let (s, one) = inst.get_real(&[vr]);
                assert_eq!(s, OK);
                assert_eq!(one[0].to_bits(), value.to_bits(), "model.pump = {pump}, {when}: vr {vr}");
            }
            // Reversed, with repeats.
            let mixed: Vec<u32> = f.all_reals.iter().rev().chain(&f.outputs).copied().collect();
            let (s, values) = inst.get_real(&mixed);
            assert_eq!(s, OK);
            for (&vr, value) in mixed.iter().zip(&values) {
                assert_eq!(inst.get_real(&[vr]).1[0].to_bits(), value.to_bits(), "{when}: vr {vr}");
            }
        };
        compare("initialization mode");
        // SAFETY: a live component.
        assert_eq!(unsafe { lib().fmi2ExitInitializationMode(inst.c) }, OK);
        for k in 0..3 {
            assert_eq!(inst.step(k as f64 * 1e-3, 1e-3), OK);
        }
        compare("after 3 ms");
    }
}

/// Model Exchange integrates the 13 states of the averaged model: fmi2ExitInitializationMode
/// refuses the per-piston pump and the dynamic distributor with fmi2Error and the reason;
/// the error state's getters still answer, and fmi2Reset brings the averaged model back.
#[test]
fn model_exchange_refuses_the_detailed_models() {
    let f = fmu();
    for (vr, n, name) in [
        (f.model_pump_vr, 1, "model.pump = 1"),
        (f.model_distributor_vr, 1, "model.distributor = 1"),
        (f.model_distributor_vr, 2, "model.distributor = 2"),
    ] {
        let cname = CString::new("me-detailed").unwrap();
        let c = instantiate_raw(cname.as_ptr(), ME, f.guid.as_ptr(), false);
        assert!(!c.is_null());
        let inst = Inst { c, name: "me-detailed".into() };
        assert_eq!(set_integer(&inst, vr, n), OK);
        assert_eq!(inst.setup(0.0, None), OK);
        let since = inst.log_count();
        // SAFETY: a live component, and arrays of the declared sizes.
        unsafe {
            assert_eq!(lib().fmi2EnterInitializationMode(c), OK);
            assert_eq!(inst.get_real(&f.outputs).0, OK, "{name}: initial values");
            assert_eq!(lib().fmi2ExitInitializationMode(c), ERROR, "{name}");
            assert_logged_error(&inst, since, &["fmi2ExitInitializationMode", name, "Co-Simulation", "13"]);
            let mut x = [0.0; 13];
            assert_eq!(lib().fmi2GetContinuousStates(c, x.as_mut_ptr(), 13), OK, "{name}");
            assert_eq!(lib().fmi2GetDerivatives(c, x.as_mut_ptr(), 13), OK, "{name}");
            assert_eq!(lib().fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), 13), OK, "{name}");
            assert!(inst.log_since(since).iter().all(|m| !m.text.contains("internal error")), "{name}");
            assert_eq!(inst.reset(), OK);
            assert_eq!(inst.setup(0.0, None), OK);
            assert_eq!(lib().fmi2EnterInitializationMode(c), OK);
            assert_eq!(lib().fmi2ExitInitializationMode(c), OK, "{name}: the averaged model after fmi2Reset");
        }
    }
}

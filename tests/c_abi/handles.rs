//! The entry points: the 34 exports, fmi2Instantiate's arguments, and every function called
//! with a NULL component or with memory that is not an instance.

use crate::common;
use crate::dlopen::{
    CS, ERROR, Inst, LAST_SUCCESSFUL_TIME, ME, OK, assert_logged_error, callbacks, instantiate_raw, lib,
};
use crate::fixture::fmu;
use fmi_sys::fmi2 as sys;
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};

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

pub(crate) type ComponentCall = (&'static str, fn(sys::fmi2Component) -> sys::fmi2Status);

/// Every function that takes a component (30 of the 34), each with valid other arguments,
/// for a component that is not an instance: no FMU state may come out of such a call.
pub(crate) fn component_calls() -> [ComponentCall; 30] {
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
/// the FMU documents it: memory that is not a live instance is refused.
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

static HOST_ALLOCATIONS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

unsafe extern "C" fn counting_calloc(n: usize, size: usize) -> *mut c_void {
    HOST_ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    // SAFETY: calloc's own contract, passed on.
    unsafe { libc::calloc(n, size) }
}

unsafe extern "C" fn counting_free(p: *mut c_void) {
    HOST_ALLOCATIONS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    // SAFETY: a pointer from counting_calloc or NULL.
    unsafe { libc::free(p) }
}

/// canNotUseMemoryManagementFunctions="true": the FMU allocates with its own allocator. With
/// NULL allocateMemory and freeMemory an instance runs a whole life cycle (FMU states and
/// their serialization included) bit for bit as one with the host's; given allocators, it
/// never calls them.
#[test]
fn instances_need_no_memory_functions_of_the_host() {
    let f = fmu();
    let life_cycle = |name: &CStr, cb: &sys::fmi2CallbackFunctions| -> Vec<u64> {
        // SAFETY: valid strings and callback struct; `Inst` frees the instance.
        unsafe {
            let c = lib().fmi2Instantiate(name.as_ptr(), CS, f.guid.as_ptr(), f.resources.as_ptr(), cb, 0, 0);
            assert!(!c.is_null(), "{name:?}");
            let i = Inst { c, name: name.to_str().unwrap().into() };
            i.init(-0.95, None);
            assert_eq!(i.step(0.0, 1e-3), OK);
            let mut state = i.get_state();
            let bytes = i.serialize(state);
            assert_eq!(i.step(1e-3, 1e-3), OK);
            assert_eq!(i.free_state(&mut state), OK);
            assert_eq!(i.deserialize(&bytes, &mut state), OK);
            assert_eq!(i.set_state(state), OK);
            assert_eq!(i.free_state(&mut state), OK);
            assert_eq!(i.step(1e-3, 1e-3), OK);
            let bits = i.output_bits();
            assert_eq!(i.reset(), OK);
            bits // the instance is freed as `i` drops
        }
    };
    let with_host = life_cycle(c"host-allocators", &callbacks());
    let none = sys::fmi2CallbackFunctions { allocateMemory: None, freeMemory: None, ..callbacks() };
    assert_eq!(life_cycle(c"no-allocators", &none), with_host);
    let counting = sys::fmi2CallbackFunctions {
        allocateMemory: Some(counting_calloc),
        freeMemory: Some(counting_free),
        ..callbacks()
    };
    assert_eq!(life_cycle(c"counted-allocators", &counting), with_host);
    assert_eq!(HOST_ALLOCATIONS.load(std::sync::atomic::Ordering::SeqCst), 0, "the FMU called the host's allocator");
}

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

    // NULL, empty and non-UTF-8 names: refused, logged under a placeholder name ("?" or ""),
    // which the random test's refusals share: only this thread's messages count.
    let says_why = |target: &str, before: usize| {
        let log = common::messages_here_after(target, before);
        log.iter().any(|m| {
            m.level == log::Level::Error && m.text.contains("fmi2Instantiate") && m.text.contains("instanceName")
        })
    };
    let before = common::log_position();
    assert!(instantiate_raw(null(), CS, f.guid.as_ptr(), true).is_null());
    assert!(says_why("?", before), "NULL instanceName: {:#?}", common::messages_after(before));
    let before = common::log_position();
    assert!(instantiate_raw(c"".as_ptr(), CS, f.guid.as_ptr(), true).is_null());
    assert!(says_why("", before), "empty instanceName: {:#?}", common::messages_after(before));
    let bad_utf8 = CString::new(vec![0xffu8, 0xfe, b'x']).unwrap();
    let before = common::log_position();
    assert!(instantiate_raw(bad_utf8.as_ptr(), CS, f.guid.as_ptr(), true).is_null());
    assert!(says_why("?", before), "non-UTF-8 instanceName: {:#?}", common::messages_after(before));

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
// Pointers that are not live instances: refused before they are read.

/// The component calls, then fmi2FreeInstance twice: every call refused with fmi2Error, and
/// the pointed-to memory (where there is any) left as it was.
fn assert_refused_everywhere(c: sys::fmi2Component, what: &str) {
    for (name, status) in call_all_with_component(c) {
        assert_eq!(status, ERROR, "{name}({what}, ...)");
    }
    // SAFETY: the point of the test: the FMU must recognise the pointer as not its own.
    unsafe {
        lib().fmi2FreeInstance(c);
        lib().fmi2FreeInstance(c);
    }
}

/// Two pages mapped, the second unmapped again: a pointer a few bytes before the hole is
/// readable for those few bytes only, so reading an instance through it faults.
struct PageBeforeAHole {
    base: *mut c_void,
    page: usize,
}

impl PageBeforeAHole {
    fn new() -> Self {
        // SAFETY: plain libc calls; the result is checked.
        unsafe {
            let page = libc::sysconf(libc::_SC_PAGESIZE) as usize;
            let base = libc::mmap(
                null_mut(),
                2 * page,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            );
            assert_ne!(base, libc::MAP_FAILED, "mmap");
            assert_eq!(libc::munmap(base.byte_add(page), page), 0, "munmap of the second page");
            PageBeforeAHole { base, page }
        }
    }

    /// `offset` bytes before the end of the mapped page.
    fn before_end(&self, offset: usize) -> *mut c_void {
        // SAFETY: inside the mapped page.
        unsafe { self.base.byte_add(self.page - offset) }
    }
}

impl Drop for PageBeforeAHole {
    fn drop(&mut self) {
        // SAFETY: the page mapped in `new`.
        unsafe { libc::munmap(self.base, self.page) };
    }
}

#[test]
fn pointers_that_are_not_live_instances_are_refused_without_being_read() {
    // Small integers: unmapped, and aligned enough to pass an alignment check.
    for address in [1usize, 0x10, 0x1000] {
        assert_refused_everywhere(address as sys::fmi2Component, &format!("{address:#x}"));
    }

    // The last bytes of a mapped page, followed by unmapped memory.
    let hole = PageBeforeAHole::new();
    for offset in [8, 16, 64] {
        assert_refused_everywhere(hole.before_end(offset), &format!("{offset} bytes before an unmapped page"));
    }

    // A buffer on the stack: readable, and not to be written either.
    let mut stack = [0x5au64; 512];
    assert_refused_everywhere(stack.as_mut_ptr() as sys::fmi2Component, "a stack buffer");
    assert!(stack.iter().all(|&w| w == 0x5a), "the FMU wrote into the stack buffer");

    // Another instance's FMU state passed as a component.
    let owner = Inst::ready("state-owner", -0.95, None);
    let mut state = owner.get_state();
    assert_refused_everywhere(state, "an FMU state");
    assert_eq!(owner.set_state(state), OK, "the FMU state is intact after the calls");
    assert_eq!(owner.free_state(&mut state), OK);

    // A freed instance: this thread allocates no instance between the free and the calls, so
    // the address is not that of a live instance again (each test thread has its own arena).
    let freed = Inst::ready("freed", -0.95, None);
    let c = freed.c;
    drop(freed);
    assert_refused_everywhere(c, "a freed instance");

    // Live instances are untouched by all this.
    assert_eq!(owner.step(0.0, 1e-3), OK);
}

/// FMU-state pointers that are not live FMU states of the instance: refused by every function
/// that takes one, and the instance goes on.
#[test]
fn fmu_states_that_are_not_live_states_of_the_instance_are_refused() {
    let i = Inst::ready("state-checks", -0.95, None);
    let other = Inst::ready("state-checks-other", -0.95, None);
    let mut others_state = other.get_state();
    let mut freed = i.get_state();
    let freed_address = freed;
    assert_eq!(i.free_state(&mut freed), OK);
    assert!(freed.is_null(), "fmi2FreeFMUstate sets the slot to NULL");
    let hole = PageBeforeAHole::new();
    let mut stack = [0u64; 512];
    let strays: [(sys::fmi2FMUstate, &str); 7] = [
        (1 as sys::fmi2FMUstate, "1"),
        (0x10 as sys::fmi2FMUstate, "0x10"),
        (0x1000 as sys::fmi2FMUstate, "0x1000"),
        (hole.before_end(16), "16 bytes before an unmapped page"),
        (stack.as_mut_ptr() as sys::fmi2FMUstate, "a stack buffer"),
        (freed_address, "a freed FMU state"),
        (others_state, "another instance's FMU state"),
    ];
    // Each call is refused for the state (the message says so), then the instance is reset and
    // initialized again, so that the next refusal is not the state machine's.
    let refused = |what: &str, function: &str, call: &dyn Fn() -> sys::fmi2Status| {
        let since = i.log_count();
        assert_eq!(call(), ERROR, "{function}({what})");
        assert_logged_error(&i, since, &[function, "FMU state of this instance"]);
        assert_eq!(i.reset(), OK);
        i.init(-0.95, None);
    };
    for (state, what) in strays {
        // SAFETY (all): valid out-pointers; only the FMU state is under test.
        unsafe {
            refused(what, "fmi2SetFMUstate", &|| lib().fmi2SetFMUstate(i.c, state));
            refused(what, "fmi2SerializedFMUstateSize", &|| lib().fmi2SerializedFMUstateSize(i.c, state, &mut 0));
            refused(what, "fmi2SerializeFMUstate", &|| {
                let mut bytes = [0 as c_char; 64];
                lib().fmi2SerializeFMUstate(i.c, state, bytes.as_mut_ptr(), bytes.len())
            });
            refused(what, "fmi2FreeFMUstate", &|| {
                let mut slot = state;
                let status = lib().fmi2FreeFMUstate(i.c, &mut slot);
                assert_eq!(slot, state, "fmi2FreeFMUstate({what}) changed the slot");
                status
            });
            refused(what, "fmi2GetFMUstate", &|| {
                let mut slot = state;
                let status = lib().fmi2GetFMUstate(i.c, &mut slot);
                assert_eq!(slot, state, "fmi2GetFMUstate into {what} changed the slot");
                status
            });
        }
    }
    assert!(stack.iter().all(|&w| w == 0), "the FMU wrote into the stack buffer");
    assert_eq!(other.set_state(others_state), OK, "the other instance's state is intact");
    assert_eq!(other.free_state(&mut others_state), OK);
}

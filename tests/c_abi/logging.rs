//! fmi2SetDebugLogging: its categories checked, loggingOn and the categories honoured.

use crate::dlopen::{ERROR, Inst, OK, assert_logged_error, lib};
use crate::fixture::{assert_recovers_after_error, reference_run};
use fmi_sys::fmi2 as sys;
use std::ffi::{CString, c_char};
use std::ptr::null;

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

//! The arrays of the get and set functions: NULL pointers, lengths no array has, value
//! references of no variable (or of another type's), and a batched fmi2GetReal.

use crate::dlopen::{ERROR, Inst, LAST_SUCCESSFUL_TIME, OK, assert_logged_error, lib};
use crate::fixture::{HUGE, assert_recovers_after_error, fmu, set_integer};
use fmi_sys::fmi2 as sys;
use std::ffi::{c_char, c_void};
use std::ptr::{null, null_mut};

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

/// fmi2SetBoolean takes any nonzero value as true (C's convention), fmi2GetBoolean returns
/// exactly fmi2True or fmi2False, and a nonzero true runs as fmi2True does.
#[test]
fn booleans_follow_the_c_convention_and_read_back_as_fmi2_true() {
    let f = fmu();
    let get = |i: &Inst| {
        let mut value: sys::fmi2Boolean = 42;
        // SAFETY: arrays of one element.
        let status = unsafe { lib().fmi2GetBoolean(i.c, [f.storage_vr].as_ptr(), 1, &mut value) };
        assert_eq!(status, OK, "fmi2GetBoolean");
        value
    };
    let reference = Inst::ready("boolean-true", -0.95, None);
    assert_eq!(reference.set_boolean(&[f.storage_vr], &[true]), OK);
    assert_eq!(reference.step(0.0, 1e-3), OK);
    for c_true in [7, -1, 2, 255, i32::MIN, i32::MAX] {
        let i = Inst::ready(&format!("boolean-{c_true}"), -0.95, None);
        // SAFETY: arrays of one element.
        let status = unsafe { lib().fmi2SetBoolean(i.c, [f.storage_vr].as_ptr(), 1, [c_true].as_ptr()) };
        assert_eq!(status, OK, "fmi2SetBoolean({c_true})");
        assert_eq!(get(&i), 1, "storage.active after fmi2SetBoolean({c_true})");
        assert_eq!(i.step(0.0, 1e-3), OK);
        assert_eq!(i.output_bits(), reference.output_bits(), "a step with storage.active = {c_true}");
        // SAFETY: arrays of one element.
        let status = unsafe { lib().fmi2SetBoolean(i.c, [f.storage_vr].as_ptr(), 1, [0].as_ptr()) };
        assert_eq!(status, OK, "fmi2SetBoolean(0)");
        assert_eq!(get(&i), 0, "storage.active after fmi2SetBoolean(0)");
    }
}

/// spool.position is a position within the spool's stops: beyond the largest stops the model
/// admits (1 cm, carriage.e_max's max) fmi2SetReal refuses it with fmi2Error; beyond the
/// stops of this instance's carriage.e_max it is taken with fmi2Warning and a message that
/// says where the stops hold the spool, and the run is that of a spool set at the stop.
#[test]
fn a_spool_position_beyond_the_stops_is_refused_or_said_to_be_limited() {
    let f = fmu();
    let i = Inst::ready("spool-far", -0.95, None);
    let since = i.log_count();
    assert_eq!(i.set_real(&[f.spool], &[1.0]), ERROR, "spool.position = 1 m, 2000 times the stroke");
    assert_logged_error(&i, since, &["fmi2SetReal", "spool.position = 1 is above its maximum 0.01"]);

    let run = |spool: f64, expected: sys::fmi2Status| {
        let i = Inst::ready(&format!("spool-{spool}"), -0.95, None);
        let since = i.log_count();
        assert_eq!(i.set_real(&[f.spool], &[spool]), expected, "spool.position = {spool} m");
        let said = i.log_since(since).iter().any(|m| m.text.contains("beyond the spool's stops at +/-0.0005 m"));
        assert_eq!(said, expected == crate::dlopen::WARNING, "spool.position = {spool}: {:?}", i.log_since(since));
        assert_eq!(i.get_real(&[f.spool]), (OK, vec![spool]), "the value reads back as set");
        for k in 0..5 {
            assert_eq!(i.step(k as f64 * 1e-3, 1e-3), OK);
        }
        i.output_bits()
    };
    let at_stop = run(f.e_max, OK);
    assert_eq!(run(1.2 * f.e_max, crate::dlopen::WARNING), at_stop, "the stops hold the spool at +Emax");
}

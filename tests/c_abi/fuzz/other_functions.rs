//! The functions of no use to this model (String access, the unsupported capabilities, the
//! status queries), fmi2SetDebugLogging, NULL and stray components, the functions without a
//! component, and hostile fmi2Instantiate arguments.

use super::oracle::{St, not_utf8};
use super::{BAD, Fuzz};
use crate::common;
use crate::dlopen::{CS, DISCARD, ERROR, ME, OK, WARNING, callbacks, lib};
use crate::fixture::{HUGE, fmu};
use crate::handles::component_calls;
use fmi_sys::fmi2 as sys;
use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

impl Fuzz {
    /// The functions of no use to this model: String access (it has no String variable),
    /// the unsupported capabilities, and the asynchronous status queries. All with random
    /// and hostile arguments.
    pub(super) fn other_functions(&mut self, k: usize) {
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
                // SAFETY: arrays of 2 elements or NULL, or a length that must be refused.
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
                let what = format!("fmi2GetDirectionalDerivative(n = {n}) in {st:?}");
                self.check_status(&what, s);
                // The same value references as unknowns (outputs) and knowns (inputs): no
                // variable is both, so only an empty call in a state that allows it succeeds.
                let allowed = !matches!(st, St::I);
                self.expect(&what, s, &[if allowed && n == 0 { OK } else { ERROR }]);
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

    pub(super) fn debug_logging(&mut self, k: usize) {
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
    pub(super) fn null_component(&mut self) {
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
    pub(super) fn constant_functions(&mut self) {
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
    pub(super) fn instantiate_attack(&mut self) {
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
            // This thread's messages only: "?" and "" are shared with the other tests' refusals.
            let log = common::messages_here_after(target, mark);
            assert!(
                log.iter().any(|m| m.level == log::Level::Error && m.text.starts_with("fmi2Instantiate: ")),
                "call {}: fmi2Instantiate with {what}: no message under '{target}': {log:#?}",
                self.calls
            );
        }
        self.hit(what);
    }
}

//! fmi2DoStep, the life cycle (reset, setup, initialization, terminate, the last successful
//! time), new instances, and the guided way back to the step-complete state.

use super::oracle::{FRESH, Info, Slot, St};
use super::{BAD, Fuzz};
use crate::dlopen::{DISCARD, ERROR, LAST_SUCCESSFUL_TIME, OK, lib};
use fmi_sys::fmi2 as sys;
use std::ptr::null_mut;

impl Fuzz {
    pub(super) fn do_step(&mut self, k: usize) {
        let Info { st, time, stop, .. } = self.slots[k].info;
        let r = &mut self.rng;
        let (h, h_valid) = match if r.chance(BAD) { r.below(4) } else { 4 } {
            0 => (0.0, false),
            1 => (-r.range(1e-6, 1e-2), false),
            2 => (*r.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]), false),
            // Too short for the time to advance (the fuzzed times stay below a few seconds).
            3 => (*r.pick(&[5e-324, 1e-16]), false),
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

    pub(super) fn life_cycle(&mut self, k: usize) {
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

    pub(super) fn reinstantiate(&mut self, k: usize) {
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
    pub(super) fn guided_init(&mut self, k: usize) {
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
}

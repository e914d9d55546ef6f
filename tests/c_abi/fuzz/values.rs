//! The get and set functions of Real, Integer and Boolean variables, with valid, invalid and
//! hostile value references, values and arrays.

use super::oracle::{Arrays, HUGE_LENGTHS, St, Verdict};
use super::{BAD, Fuzz};
use crate::dlopen::{ERROR, OK, lib};
use crate::fixture::{Param, fmu};
use fmi_sys::fmi2 as sys;
use std::ptr::{null, null_mut};

impl Fuzz {
    /// A value reference that no variable of the asked type has.
    pub(super) fn unknown_vr(&mut self, kind_max: u32) -> u32 {
        match self.rng.below(4) {
            0 => kind_max + 1,
            1 => u32::MAX,
            2 => 999_999,
            _ => self.rng.next_u64() as u32 | 0x1000,
        }
    }

    /// A Real to set: value reference, value, verdict and, for a deliberate attack, its name.
    pub(super) fn real_value(&mut self, st: St) -> (u32, f64, Verdict, Option<&'static str>) {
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
                // Within the stops of the smallest carriage.e_max set above (0.8 of its start):
                // beyond them fmi2SetReal warns (tests/c_abi/value_references.rs).
                (f.spool, r.range(-0.8, 0.8) * f.e_max)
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

    pub(super) fn arrays(&mut self) -> Arrays {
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
    pub(super) fn arrays_attack(arrays: Arrays) -> Option<&'static str> {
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
    pub(super) fn verdict(
        arrays: Arrays,
        n: usize,
        state_allows: bool,
        verdicts: &[Verdict],
    ) -> Option<sys::fmi2Status> {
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
    pub(super) fn refused(&mut self, s: sys::fmi2Status, attacks: &[Option<&'static str>]) {
        if s == ERROR {
            for a in attacks.iter().flatten() {
                self.hit(a);
            }
        }
    }

    pub(super) fn set_real(&mut self, k: usize) {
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

    pub(super) fn get_real(&mut self, k: usize) {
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

    pub(super) fn integer_or_boolean(&mut self, k: usize, only_set: bool) {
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
                // True by C's convention, not an attack.
                1 => (f.storage_vr, *self.rng.pick(&[2, -1, 255, i32::MIN])),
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
            (false, _) if vr != f.storage_vr => Verdict::Invalid,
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
}

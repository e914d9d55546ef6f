//! The FMU state functions with own, foreign, freed and stray states, and good, damaged,
//! forged and foreign serialized buffers; forged payloads tried on an instance of their own.

use super::oracle::{CHECKSUM_LEN, Expect, Info, St, frame};
use super::{BAD, Fuzz};
use crate::common;
use crate::dlopen::{DISCARD, ERROR, OK, STATE_VERSION, guid, lib, try_decode as decode};
use crate::fixture::fmu;
use fmi_sys::fmi2 as sys;
use ieha::fmi2::InstanceState;
use ieha::fmi2::snapshot::{self, Snapshot};
use std::ffi::c_char;
use std::ptr::null_mut;

impl Fuzz {
    /// A state pointer to hand to the FMU: one of this instance's, another's, a freed one,
    /// NULL or garbage.
    pub(super) fn some_state(&mut self, k: usize) -> sys::fmi2FMUstate {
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
    pub(super) fn some_buffer(&mut self) -> (Vec<u8>, Expect, &'static str) {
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
        let payload = &b[header..b.len() - CHECKSUM_LEN];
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

    pub(super) fn state_call(&mut self, k: usize) {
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
                    assert_eq!(frame(&buf[header..buf.len() - CHECKSUM_LEN], guid().as_bytes(), STATE_VERSION), buf);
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

    /// A serialized state with bits flipped in its payload and the checksum made right
    /// again (forged, not damaged): the FMU must refuse what does not decode as its model,
    /// and may accept or refuse the rest; what it accepts must neither crash it, nor make
    /// it panic, lie or hang. Tried on an instance of its own: restored, read, stepped a
    /// little, freed, and the instance reset.
    pub(super) fn forged_probe(&mut self) {
        if self.blobs.is_empty() {
            return self.constant_functions();
        }
        let (b, _) = self.blobs[self.rng.below(self.blobs.len())].clone();
        let header = 24 + guid().len();
        let mut p = b[header..b.len() - CHECKSUM_LEN].to_vec();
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
}

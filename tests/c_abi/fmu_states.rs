//! FMU states: freed twice, foreign, stray, corrupt and forged states refused; every state
//! the FMU hands out round trips; a state restores the run bit for bit, in the same instance,
//! in another one and in another process.

#![expect(clippy::type_complexity, reason = "a test spells out its table of cases where it uses it")]

use crate::common::{self, Rng};
use crate::dlopen::{ERROR, Inst, OK, STATE_VERSION, assert_logged_error, guid, lib, try_decode as decode};
use crate::fixture::{assert_recovers_after_error, fmu};
use fmi_sys::fmi2 as sys;
use ieha::fmi2::InstanceState;
use ieha::fmi2::snapshot::{self, Snapshot};
use ieha::fmu::IehaFmu;
use std::ffi::c_char;
use std::ptr::{null, null_mut};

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
/// with the supply pressure at its declared maximum (100 bar), round trips; a supply
/// pressure above it, which would put the initial carriage pressures (Ps/2) beyond the
/// model's range, is refused by fmi2SetReal (fmi2Error), and the state saved after that round
/// trips too: no state the FMU hands out can be refused later.
#[test]
fn an_initialized_state_with_a_high_supply_pressure_deserializes() {
    let f = fmu();
    let supply_vr = crate::dlopen::fmu().vr("valve.supply_pressure");
    let supply = f.params.iter().find(|p| p.vr == supply_vr).unwrap();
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
    let position = crate::dlopen::fmu().vr("cylinder.initial_position");
    let i = Inst::new("error-state-round-trip");
    assert_eq!(i.set_real(&[position], &[1.0]), OK, "cylinder.initial_position = 1 m, beyond the stroke's half");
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
        .args(["--exact", "fmu_states::child_process_runs_a_serialized_state", "--nocapture"])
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

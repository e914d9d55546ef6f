//! Model Exchange's continuous states from the importer: taken exactly as given (with a
//! warning where the model's laws see a limit) or refused with a reason, and a value derived
//! from them that is not finite reported as fmi2Discard naming the state, by every getter;
//! forward Euler at fmusim's 1 ms told why it diverges.

use crate::common::{self, Rng};
use crate::dlopen::{self, DISCARD, ERROR, Inst, Kind, ME, OK, WARNING, instantiate_raw, lib};
use fmi_sys::fmi2::fmi2Status as Status;
use ieha::fmu::variables::STATE_VALUE_REFERENCES;
use std::ffi::CString;

const N: usize = STATE_VALUE_REFERENCES.len();

/// Random state vectors set and read back (docs/robustness.md quotes it; tests/README.md).
const RANDOM_STATE_VECTORS: usize = 2000;

/// A Model Exchange instance initialized at the Fig. 2.9 spool step, in continuous-time mode.
fn continuous_time(name: &str) -> Inst {
    let f = dlopen::fmu();
    let cname = CString::new(name).unwrap();
    let c = instantiate_raw(cname.as_ptr(), ME, f.guid.as_ptr(), false);
    assert!(!c.is_null());
    let i = Inst { c, name: name.into() };
    assert_eq!(i.setup(0.0, None), OK);
    assert_eq!(i.enter_initialization(), OK);
    assert_eq!(i.set("spool.position", -0.95 * f.start("carriage.e_max")), OK);
    assert_eq!(i.exit_initialization(), OK);
    let mut info = Default::default();
    // SAFETY: a live component and an event info to write.
    unsafe {
        assert_eq!(lib().fmi2NewDiscreteStates(i.c, &mut info), OK);
        assert_eq!(lib().fmi2EnterContinuousTimeMode(i.c), OK);
    }
    i
}

fn states(i: &Inst) -> (Status, Vec<f64>) {
    let mut x = vec![f64::NAN; N];
    // SAFETY: an array of N values.
    let s = unsafe { lib().fmi2GetContinuousStates(i.c, x.as_mut_ptr(), N) };
    (s, x)
}

fn set_states(i: &Inst, x: &[f64]) -> Status {
    // SAFETY: an array of N values.
    unsafe { lib().fmi2SetContinuousStates(i.c, x.as_ptr(), N) }
}

fn derivatives(i: &Inst) -> (Status, Vec<f64>) {
    let mut dx = vec![f64::NAN; N];
    // SAFETY: an array of N values.
    let s = unsafe { lib().fmi2GetDerivatives(i.c, dx.as_mut_ptr(), N) };
    (s, dx)
}

fn event_indicator(i: &Inst) -> (Status, f64) {
    let mut z = [f64::NAN];
    // SAFETY: an array of one value, the model's one event indicator.
    let s = unsafe { lib().fmi2GetEventIndicators(i.c, z.as_mut_ptr(), 1) };
    (s, z[0])
}

fn name(k: usize) -> &'static str {
    let md = dlopen::fmu();
    let vr = STATE_VALUE_REFERENCES[k];
    md.vars.iter().find(|v| v.vr == vr && v.kind == Kind::Real).map(|v| v.name.as_str()).unwrap()
}

/// A fresh instance's states with `state` set to `value`, given to fmi2SetContinuousStates:
/// the instance, the states before and as set, the status and what it logged.
fn set_one(state: &str, value: f64) -> (Inst, Vec<f64>, Vec<f64>, Status, Vec<common::Message>) {
    let i = continuous_time("me-set-one");
    let (_, before) = states(&i);
    let mut x = before.clone();
    x[(0..N).find(|&k| name(k) == state).unwrap()] = value;
    let since = i.log_count();
    let s = set_states(&i, &x);
    let log = i.log_since(since);
    (i, before, x, s, log)
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Any state vector the model can hold comes back bit for bit, from fmi2GetContinuousStates
/// and from fmi2GetReal of the states' variables; the cylinder pressures (held as the
/// chambers' liquid) included, which rounded on the way before, below vacuum too (taken with
/// fmi2Warning).
#[test]
fn states_set_by_the_importer_come_back_bit_for_bit() {
    let i = continuous_time("me-round-trip");
    let (_, start) = states(&i);
    let mut rng = Rng::new(18);
    for trial in 0..RANDOM_STATE_VECTORS {
        let mut x = start.clone();
        for (k, v) in x.iter_mut().enumerate() {
            // Every state moved, over decades, pressures from near vacuum to 300 bar.
            let scale = 10f64.powf(rng.range(-3.0, 1.0));
            *v = match name(k) {
                "cylinder.p_a" | "cylinder.p_b" => rng.range(-3.0e5, 3.0e7),
                "rod.position" => rng.range(-0.14, 0.14),
                _ => *v + scale * (v.abs() + 1e-3) * rng.range(-1.0, 1.0),
            };
        }
        let below_vacuum =
            x.iter().enumerate().any(|(k, &v)| name(k).starts_with("cylinder.p_") && v < -101_325.0 * (1.0 - 1e-9));
        let expected = if below_vacuum { WARNING } else { OK };
        assert_eq!(set_states(&i, &x), expected, "trial {trial}: {x:?}");
        let (s, back) = states(&i);
        assert_eq!(s, OK);
        assert_eq!(bits(&back), bits(&x), "trial {trial}: set {x:?}, got {back:?}");
        let (s, read) = i.get_real(&STATE_VALUE_REFERENCES);
        assert_eq!(s, OK);
        assert_eq!(bits(&read), bits(&x), "trial {trial}: fmi2GetReal of the states");
    }
}

/// A cylinder chamber below vacuum (an integrator's iterate overshooting a cavitating
/// chamber): taken as given and given back, with fmi2Warning and a message naming the state
/// that says the chamber's laws see vacuum there; the derivatives and outputs stay finite.
#[test]
fn a_chamber_below_vacuum_is_taken_as_given_with_a_warning() {
    for (state, value) in [("cylinder.p_a", -2.0e5), ("cylinder.p_b", -101_325.0), ("cylinder.p_a", -1e308)] {
        let (i, _, x, s, log) = set_one(state, value);
        assert_eq!(s, WARNING, "{state} = {value}");
        let k = (0..N).find(|&k| name(k) == state).unwrap();
        let prefix = format!("fmi2SetContinuousStates: {state} = ");
        assert!(
            log.iter().any(|m| m.level == log::Level::Warn && m.text.starts_with(&prefix) && m.text.contains("vacuum")),
            "{state} = {value}: {log:#?}"
        );
        assert_eq!(bits(&states(&i).1), bits(&x), "{state} = {value}");
        assert_eq!(i.get_real(&[STATE_VALUE_REFERENCES[k]]).1[0].to_bits(), value.to_bits());
        let (s, dx) = derivatives(&i);
        assert!(s == OK && dx.iter().all(|d| d.is_finite()), "{state} = {value}: {s} {dx:?}");
        let (s, outputs) = i.get_real(&dlopen::fmu().outputs());
        assert!(s == OK && outputs.iter().all(|v| v.is_finite()), "{state} = {value}: {s} {outputs:?}");
    }
}

/// States the model cannot hold (a pressure whose liquid overflows, a rod position that
/// leaves a chamber no volume): fmi2Discard, a message naming the state by its variable, and
/// nothing set.
#[test]
fn states_the_model_cannot_hold_are_refused_by_name() {
    let cases: [(&str, f64, &str); 4] = [
        ("cylinder.p_a", 1e308, "overflows"),
        ("cylinder.p_b", 1e200, "overflows"),
        ("rod.position", 1.0, "no volume"),
        ("rod.position", -1e308, "no volume"),
    ];
    for (state, value, words) in cases {
        let (i, before, _, s, log) = set_one(state, value);
        assert_eq!(s, DISCARD, "{state} = {value}");
        let prefix = format!("fmi2SetContinuousStates: {state} = ");
        assert!(
            log.iter()
                .any(|m| m.text.starts_with(&prefix) && m.text.contains(words) && m.text.contains("no state was set")),
            "{state} = {value}: {log:#?}"
        );
        assert_eq!(bits(&states(&i).1), bits(&before), "{state} = {value}: a state changed");
        // Still in continuous-time mode: the next good states are taken.
        assert_eq!(set_states(&i, &before), OK);
        assert_eq!(derivatives(&i).0, OK);
    }
}

/// Every state in turn at a huge finite value: either refused (fmi2Discard, by name), or
/// taken exactly, and then every getter either gives finite values with fmi2OK or fmi2Discard
/// with zeros and a message that names a state; never fmi2Error, never "internal error".
#[test]
fn values_the_importers_states_make_infinite_are_discards_naming_the_state() {
    let md = dlopen::fmu();
    let outputs = md.outputs();
    let (mut discards, mut taken) = (0, 0);
    for k in 0..N {
        for value in [1e308, -1e308, 1e150] {
            let i = continuous_time("me-huge");
            let (_, mut x) = states(&i);
            x[k] = value;
            let since = i.log_count();
            let s = set_states(&i, &x);
            assert!([OK, WARNING, DISCARD].contains(&s), "{} = {value}: {s}", name(k));
            if s == DISCARD {
                continue;
            }
            taken += 1;
            let (s, back) = states(&i);
            assert_eq!((s, bits(&back)), (OK, bits(&x)), "{} = {value}", name(k));
            let statuses = [
                derivatives(&i),
                (event_indicator(&i).0, vec![event_indicator(&i).1]),
                i.get_real(&outputs),
                i.get_real(&STATE_VALUE_REFERENCES),
            ];
            for (getter, (s, values)) in
                ["fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetReal", "fmi2GetReal"].into_iter().zip(statuses)
            {
                assert!(s == OK || s == DISCARD, "{} = {value}: {getter} returned {s}", name(k));
                assert!(values.iter().all(|v| v.is_finite()), "{} = {value}: {getter}: {values:?}", name(k));
                if s == DISCARD {
                    discards += 1;
                    // The derivatives are all or nothing; the other getters zero what is not finite.
                    let zeros = values.iter().all(|&v| v == 0.0);
                    assert!(zeros || getter != "fmi2GetDerivatives", "{getter}: {values:?}");
                }
            }
            let log = i.log_since(since);
            assert!(log.iter().all(|m| !m.text.contains("internal error")), "{} = {value}: {log:#?}", name(k));
            let state_names: Vec<&str> = (0..N).map(name).collect();
            for m in log.iter().filter(|m| m.text.contains("not finite")) {
                assert!(state_names.iter().any(|n| m.text.contains(n)), "no state named: {}", m.text);
                assert!(!m.text.contains("state 0") && m.text.contains("at t = "), "{}", m.text);
            }
        }
    }
    assert!(taken > 0 && discards > 0, "taken {taken}, discards {discards}: the test reached neither path");
}

/// fmusim's default, forward Euler at 1 ms, diverges on the model (its carriage pressures'
/// time constants are tens of nanoseconds): the run ends in fmi2Discard, not fmi2Error, with
/// a message that says the integrator's step is too long for a stiff model.
#[test]
fn forward_euler_at_1_ms_is_told_its_step_is_too_long() {
    let i = continuous_time("me-euler");
    let h = 1e-3;
    let mut last = OK;
    let since = i.log_count();
    for step in 1..=1000 {
        let (_, mut x) = states(&i);
        let (s, dx) = derivatives(&i);
        if s != OK {
            last = s;
            break;
        }
        x.iter_mut().zip(&dx).for_each(|(x, d)| *x += h * d);
        // SAFETY: a live component.
        assert_eq!(unsafe { lib().fmi2SetTime(i.c, step as f64 * h) }, OK);
        last = set_states(&i, &x);
        if last != OK {
            break;
        }
        let (s, _) = i.get_real(&dlopen::fmu().outputs());
        if s != OK {
            last = s;
            break;
        }
    }
    assert_eq!(last, DISCARD, "forward Euler at 1 ms did not end in fmi2Discard");
    let log = i.log_since(since);
    assert!(log.iter().all(|m| m.level != log::Level::Error), "{log:#?}");
    assert!(
        log.iter().any(|m| m.text.contains("forward Euler") && m.text.contains("too large for this stiff model")),
        "{log:#?}"
    );
    assert_ne!(last, ERROR);
}

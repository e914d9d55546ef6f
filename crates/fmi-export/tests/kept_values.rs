//! The layer tells a model when what it kept from earlier reads is stale: after every kind of
//! change, through both interfaces, the next fmi2GetReal gives the value of the model as it
//! is now, not one kept from before the change (`Model::forget_kept_values`).

use fmi_export::fmi2::state::Function;
use fmi_export::fmi2::{
    self, Category, Causality, Initial, Instance, InstanceState, Kind, Start, Status, StepFailure, Variability,
    Variable,
};
use serde::{Deserialize, Serialize};
use std::cell::Cell;

const GAIN: u32 = 0;
const INPUT: u32 = 1;
const OUTPUT: u32 = 2;

const fn real(name: &'static str, value_reference: u32, causality: Causality, variability: Variability) -> Variable {
    let (initial, start) = match causality {
        Causality::Parameter => (Initial::Exact, Start::Real(2.0)),
        Causality::Input => (Initial::None, Start::Real(1.0)),
        _ => (Initial::Calculated, Start::None),
    };
    Variable { name, value_reference, kind: Kind::Real, causality, variability, initial, start, min: None, max: None }
}

static VARIABLES: [Variable; 3] = [
    real("gain", GAIN, Causality::Parameter, Variability::Tunable),
    real("u", INPUT, Causality::Input, Variability::Continuous),
    real("y", OUTPUT, Causality::Output, Variability::Continuous),
];

/// y = gain (u + u') + x + t, with x' = u: every change of the model shows in y. fmi2GetReal
/// keeps y until the layer says the model changed.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Ramp {
    gain: f64,
    input: f64,
    input_rate: f64,
    x: f64,
    time: f64,
    #[serde(skip)]
    kept: Cell<Option<f64>>,
}

impl Ramp {
    fn output(&self) -> f64 {
        self.gain * (self.input + self.input_rate) + self.x + self.time
    }
}

impl fmi2::Model for Ramp {
    const GUID: &'static str = "{00000000-0000-4000-8000-72616d700001}";
    const MODEL_IDENTIFIER: &'static str = "ramp";
    const VARIABLES: &'static [Variable] = &VARIABLES;
    const LOG_CATEGORIES: &'static [&'static str] = &Category::NAMES;
    const STATE_VERSION: u32 = 1;
    const CAN_INTERPOLATE_INPUTS: bool = true;
    const MODEL_EXCHANGE: bool = true;
    const CONTINUOUS_STATES: usize = 1;

    fn new() -> Self {
        Self { gain: 2.0, input: 1.0, input_rate: 0.0, x: 0.0, time: 0.0, kept: Cell::new(None) }
    }

    fn get_real(&self, vr: u32) -> f64 {
        match vr {
            GAIN => self.gain,
            INPUT => self.input,
            _ => self.output(),
        }
    }

    fn get_reals(&self, vrs: &[u32], out: &mut [f64]) {
        for (&vr, value) in vrs.iter().zip(out.iter_mut()) {
            *value = match (vr, self.kept.get()) {
                (OUTPUT, Some(kept)) => kept,
                (OUTPUT, None) => {
                    self.kept.set(Some(self.output()));
                    self.output()
                }
                _ => self.get_real(vr),
            };
        }
    }

    fn forget_kept_values(&mut self) {
        self.kept.set(None);
    }

    fn get_integer(&self, _vr: u32) -> i32 {
        0
    }
    fn get_boolean(&self, _vr: u32) -> bool {
        false
    }
    fn get_string(&self, _vr: u32) -> &str {
        ""
    }

    fn set_real(&mut self, vr: u32, value: f64) {
        match vr {
            GAIN => self.gain = value,
            _ => self.input = value,
        }
    }
    fn set_integer(&mut self, _vr: u32, _value: i32) {}
    fn set_boolean(&mut self, _vr: u32, _value: bool) {}
    fn set_string(&mut self, _vr: u32, _value: &str) {}

    fn update_initial_values(&mut self, start_time: f64) {
        self.time = start_time;
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        (self.time, self.x) = (start_time, 0.5);
        Ok(())
    }

    fn set_real_input_derivative(&mut self, _vr: u32, _order: i32, value: f64) -> Result<(), String> {
        self.input_rate = value;
        Ok(())
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), StepFailure> {
        (self.x, self.time) = (self.x + step * self.input, time + step);
        Ok(())
    }

    fn set_time(&mut self, time: f64) {
        self.time = time;
    }
    fn get_continuous_states(&self, x: &mut [f64]) {
        x[0] = self.x;
    }
    fn set_continuous_states(&mut self, x: &[f64]) {
        self.x = x[0];
    }
    fn get_derivatives(&self, _time: f64, dx: &mut [f64]) {
        dx[0] = self.input;
    }

    fn check_restored(&self, _initialized: bool) -> Result<(), String> {
        Ok(())
    }

    fn time(&self) -> Option<f64> {
        Some(self.time)
    }
}

/// Reads y after `what`: it must be the model's value now, and differ from the last one read
/// (so that a value kept from before would show).
fn read_after(instance: &mut Instance<Ramp>, last: &mut f64, what: &str) {
    let mut y = [0.0];
    assert_eq!(instance.get_real(&[OUTPUT], &mut y), Status::Ok, "{what}");
    assert_eq!(y[0].to_bits(), instance.model().output().to_bits(), "{what}: a kept value");
    assert_ne!(y[0], *last, "{what}: y did not change, so the check shows nothing");
    // Read again: the kept value.
    let mut again = [0.0];
    assert_eq!(instance.get_real(&[OUTPUT], &mut again), Status::Ok, "{what}");
    assert_eq!(again[0].to_bits(), y[0].to_bits(), "{what}: read again");
    *last = y[0];
}

fn initialize(i: &mut Instance<Ramp>, last: &mut f64) {
    assert_eq!(i.set_real(&[GAIN], &[3.0]), Status::Ok);
    assert_eq!(i.setup_experiment(None, 0.5, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    read_after(i, last, "the start of initialization");
    assert_eq!(i.set_real(&[INPUT], &[4.0]), Status::Ok);
    read_after(i, last, "an input set in initialization mode");
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    read_after(i, last, "initialization");
}

#[test]
fn co_simulation_reads_the_model_as_it_is_after_every_change() {
    let mut i = Instance::<Ramp>::co_simulation("cs").unwrap();
    let mut last = f64::NAN;
    initialize(&mut i, &mut last);
    assert_eq!(i.set_real_input_derivatives(&[INPUT], &[1], &[0.25]), Status::Ok);
    read_after(&mut i, &mut last, "an input derivative");
    assert_eq!(i.do_step(0.5, 0.1), Status::Ok);
    read_after(&mut i, &mut last, "a step");
    assert_eq!(i.set_real(&[GAIN], &[5.0]), Status::Ok);
    read_after(&mut i, &mut last, "a tunable parameter");
    let mut saved = std::ptr::null_mut();
    assert_eq!(i.get_fmu_state(&mut saved), Status::Ok);
    assert_eq!(i.do_step(0.6, 0.1), Status::Ok);
    read_after(&mut i, &mut last, "a second step");
    assert_eq!(i.set_fmu_state(saved), Status::Ok);
    read_after(&mut i, &mut last, "a restored FMU state");
    assert_eq!(i.free_fmu_state(&mut saved), Status::Ok);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), InstanceState::Instantiated);
    initialize(&mut i, &mut last);
}

#[test]
fn model_exchange_reads_the_model_as_it_is_after_every_change() {
    let mut i = Instance::<Ramp>::instantiate(
        Some("me"),
        fmi2::sys::fmi2Type_fmi2ModelExchange,
        Some(<Ramp as fmi2::Model>::GUID),
        None,
        None,
        std::ptr::null_mut(),
        false,
        false,
    )
    .unwrap();
    let mut last = f64::NAN;
    initialize(&mut i, &mut last);
    assert_eq!(i.set_time(0.75), Status::Ok);
    read_after(&mut i, &mut last, "fmi2SetTime");
    assert_eq!(i.switch_mode(Function::EnterContinuousTimeMode, InstanceState::ContinuousTimeMode), Status::Ok);
    assert_eq!(i.set_continuous_states(&[3.0]), Status::Ok);
    read_after(&mut i, &mut last, "fmi2SetContinuousStates");
    assert_eq!(i.set_real(&[INPUT], &[6.0]), Status::Ok);
    read_after(&mut i, &mut last, "an input in continuous-time mode");
}

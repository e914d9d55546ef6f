//! The importer's floor for `cargo xtask bench`: an FMI 2.0 Co-Simulation FMU built on the
//! same generic layer as the IEHA (`fmi_export::fmi2`), with ten Real outputs and an fmi2DoStep
//! that does no work. Timing a master's loop over it measures what the master and the layer
//! cost without any physics; the IEHA loop minus this one is the model's own work.
//!
//! Packaged by `cargo xtask bench` with the hand-written `modelDescription.xml` beside this
//! crate, whose GUID must be [`NullFmu::GUID`]: fmi2Instantiate refuses any other.

use fmi_export::fmi2::{self, Category, Causality, Initial, Kind, Start, StepFailure, Variability, Variable};
use serde::{Deserialize, Serialize};

/// Ten outputs y0..y9 with value references 0..9, as in modelDescription.xml.
const OUTPUTS: usize = 10;

const fn output(name: &'static str, value_reference: u32) -> Variable {
    Variable {
        name,
        value_reference,
        kind: Kind::Real,
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: Initial::Calculated,
        start: Start::None,
        min: None,
        max: None,
    }
}

static VARIABLES: [Variable; OUTPUTS] = [
    output("y0", 0),
    output("y1", 1),
    output("y2", 2),
    output("y3", 3),
    output("y4", 4),
    output("y5", 5),
    output("y6", 6),
    output("y7", 7),
    output("y8", 8),
    output("y9", 9),
];

/// No state but the outputs, which never change: the cheapest model the layer can run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NullFmu {
    outputs: [f64; OUTPUTS],
}

impl fmi2::Model for NullFmu {
    const GUID: &'static str = "{00000000-0000-4000-8000-6e756c6c0001}";
    const MODEL_IDENTIFIER: &'static str = "null";
    const VARIABLES: &'static [Variable] = &VARIABLES;
    const LOG_CATEGORIES: &'static [&'static str] = &Category::NAMES;
    const STATE_VERSION: u32 = 1;

    fn new() -> Self {
        let mut outputs = [0.0; OUTPUTS];
        for (i, y) in outputs.iter_mut().enumerate() {
            *y = i as f64;
        }
        Self { outputs }
    }

    fn get_real(&self, vr: u32) -> f64 {
        self.outputs.get(vr as usize).copied().unwrap_or(f64::NAN)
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

    // Only outputs: the layer refuses every set before it reaches the model.
    fn set_real(&mut self, _vr: u32, _value: f64) {}
    fn set_integer(&mut self, _vr: u32, _value: i32) {}
    fn set_boolean(&mut self, _vr: u32, _value: bool) {}
    fn set_string(&mut self, _vr: u32, _value: &str) {}

    fn update_initial_values(&mut self, _start_time: f64) {}

    fn exit_initialization(&mut self, _start_time: f64) -> Result<(), String> {
        Ok(())
    }

    /// No work at all.
    fn do_step(&mut self, _time: f64, _step: f64) -> Result<(), StepFailure> {
        Ok(())
    }

    fn check_restored(&self, _initialized: bool) -> Result<(), String> {
        if self.outputs.iter().all(|y| y.is_finite()) { Ok(()) } else { Err("an output is not finite".into()) }
    }
}

fmi_export::export_fmi2!(NullFmu);

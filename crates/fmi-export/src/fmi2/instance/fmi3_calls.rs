//! What only FMI 3.0 calls have: the independent variable `time`, value counts beside value
//! references, C `bool` Booleans, the types this layer has no variables of, fmi3DoStep's
//! out-arguments and the functions this FMU refuses by name.

use super::Instance;
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState};
use crate::fmi3::TIME_VALUE_REFERENCE;

/// What fmi3DoStep returns beside its status.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

impl<M: Model> Instance<M> {
    /// Logs `message` as an error of the function called `name` and ends in Terminated.
    pub fn fail_named(&mut self, name: &str, message: &str) -> Status {
        self.logger.status(Status::Error, &format!("{name}: {message}"));
        if self.core.state != InstanceState::Fatal {
            self.core.state = InstanceState::Terminated;
        }
        Status::Error
    }

    /// A function whose capability this FMU does not declare: refused by its name.
    pub fn refuse_named(&mut self, name: &str, why: &str) -> Status {
        self.fail_named(name, &format!("not supported by this FMU ({why})"))
    }

    /// Every variable of this layer is a scalar: as many values as value references.
    pub fn check_value_count(&mut self, f: Function, references: usize, values: usize) -> Result<(), Status> {
        if references == values {
            return Ok(());
        }
        let message = format!(
            "nValues = {values} but nValueReferences = {references}: every variable of this FMU is a scalar, one value each"
        );
        Err(self.fail(f, &message))
    }

    /// fmi3GetFloat64: the model's values, and the time for `time`'s value reference.
    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        if !vrs.contains(&TIME_VALUE_REFERENCE) {
            return self.get_real(vrs, values);
        }
        if let Err(s) = self.enter(Function::GetReal) {
            return s;
        }
        let (model_vrs, slots): (Vec<u32>, Vec<usize>) =
            vrs.iter().enumerate().filter(|&(_, &vr)| vr != TIME_VALUE_REFERENCE).map(|(i, &vr)| (vr, i)).unzip();
        let mut model_values = vec![0.0; model_vrs.len()];
        let status = self.get_real(&model_vrs, &mut model_values);
        if status > Status::Warning {
            return status;
        }
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            if vr == TIME_VALUE_REFERENCE {
                *value = self.core.time;
            }
        }
        for (slot, value) in slots.into_iter().zip(model_values) {
            values[slot] = value;
        }
        status
    }

    /// fmi3SetFloat64: `time` is the independent variable, which no Set may change.
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if vrs.contains(&TIME_VALUE_REFERENCE) {
            if let Err(s) = self.enter(Function::SetReal) {
                return s;
            }
            return self.fail(
                Function::SetReal,
                &format!("value reference {TIME_VALUE_REFERENCE} is time, the independent variable: only fmi3DoStep advances it; no value of this call was set"),
            );
        }
        self.set_real(vrs, values)
    }

    /// fmi3GetBoolean: C `bool` values.
    pub fn get_bool(&mut self, vrs: &[u32], values: &mut [bool]) -> Status {
        let mut ints = vec![0; vrs.len()];
        let status = self.get_boolean(vrs, &mut ints);
        if status <= Status::Warning {
            for (value, int) in values.iter_mut().zip(ints) {
                *value = int != 0;
            }
        }
        status
    }

    /// fmi3SetBoolean: C `bool` values.
    pub fn set_bool(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        let ints: Vec<i32> = values.iter().map(|&b| b as i32).collect();
        self.set_boolean(vrs, &ints)
    }

    /// fmi3Get/Set of a type this FMU has no variable of (`name` the function, `reading`
    /// whether it gets): no value reference is one of it; none is allowed where the call is.
    pub fn absent_type(&mut self, name: &'static str, type_name: &str, reading: bool, vrs: &[u32]) -> Status {
        let like = if reading { Function::GetReal } else { Function::SetReal };
        if !like.allowed_in_standard(self.core.state, self.standard) {
            let state = self.core.state;
            return self.fail_named(name, &format!("illegal call sequence: not allowed in state {state:?}"));
        }
        match vrs.first() {
            None => Status::Ok,
            Some(vr) => {
                self.fail_named(name, &format!("unknown value reference {vr}: this FMU has no {type_name} variable"))
            }
        }
    }

    /// fmi3DoStep: the step, then what it returns beside the status. This FMU neither
    /// returns early nor has events, and never asks to end the simulation.
    pub fn do_step_fmi3(&mut self, current_time: f64, step: f64, outcome: &mut StepOutcome) -> Status {
        let status = self.do_step(current_time, step);
        *outcome = StepOutcome { last_successful_time: self.core.last_successful_time, ..StepOutcome::default() };
        status
    }

    /// fmi3EnterConfigurationMode: there are no structural parameters to set.
    pub fn enter_configuration_mode(&mut self) -> Status {
        if let Err(s) = self.enter(Function::EnterConfigurationMode) {
            return s;
        }
        self.fail(Function::EnterConfigurationMode, "this FMU has no structural parameters (FMI 3.0 forbids the call)")
    }
}

//! What only FMI 3.0 calls have: the independent variable `time`, value counts beside value
//! references, arrays, structural parameters (UInt64) and Configuration Mode, C `bool`
//! Booleans, the types this layer has no variables of, fmi3DoStep's out-arguments and the
//! functions this FMU refuses by name.

use super::Instance;
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState, Standard};
use crate::fmi2::variables::Kind;
use crate::fmi3::{ArrayLength, ArrayVariable, TIME_VALUE_REFERENCE};

/// What fmi3DoStep returns beside its status.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

impl<M: Model> Instance<M> {
    /// A function whose capability this FMU does not declare: refused by its name.
    pub fn refuse_named(&mut self, name: &str, why: &str) -> Status {
        self.fail_named(name, &format!("not supported by this FMU ({why})"))
    }

    fn array(vr: u32) -> Option<&'static ArrayVariable> {
        M::ARRAYS.iter().find(|a| a.value_reference == vr)
    }

    /// The number of values of the variables `vrs`: an array's length, 1 for a scalar.
    pub fn value_count(&self, vrs: &[u32]) -> usize {
        vrs.iter().map(|&vr| Self::array(vr).map_or(1, |a| self.array_length(a))).sum()
    }

    fn array_length(&self, a: &ArrayVariable) -> usize {
        match a.length {
            ArrayLength::Structural(vr) => usize::try_from(self.core.model.get_integer(vr)).unwrap_or(0),
            ArrayLength::Fixed(n) => n,
        }
    }

    /// The number of continuous states: FMI 2.0's fixed count; in FMI 3.0 the values of the
    /// state variables, an array's length for an array.
    pub fn continuous_state_count(&self) -> usize {
        match self.standard {
            Standard::Fmi2 => M::CONTINUOUS_STATES,
            Standard::Fmi3 => self.value_count(M::FMI3_STATE_VALUE_REFERENCES),
        }
    }

    /// Continuous state `i` (of the state list `vrs`, an array's elements in turn, or of its
    /// derivatives): its variable's value reference and, in an array, its element.
    pub(super) fn state_element(&self, vrs: &[u32], i: usize) -> Option<(u32, Option<usize>)> {
        let mut first = 0;
        for &vr in vrs {
            let array = Self::array(vr);
            let n = array.map_or(1, |a| self.array_length(a));
            if i < first + n {
                return Some((vr, array.map(|_| i - first)));
            }
            first += n;
        }
        None
    }

    /// The positions in the state vector of the state (or derivative, `vrs` their list)
    /// variable `vr`: one, or an array's.
    pub(super) fn state_positions(&self, vrs: &[u32], vr: u32) -> Option<std::ops::Range<usize>> {
        let mut first = 0;
        for &s in vrs {
            let n = Self::array(s).map_or(1, |a| self.array_length(a));
            if s == vr {
                return Some(first..first + n);
            }
            first += n;
        }
        None
    }

    /// The values of array `vr`: a state array's part of the continuous states, a derivative
    /// array's part of their derivatives, any other the model's.
    fn array_values(&self, vr: u32, out: &mut [f64]) {
        let model = &self.core.model;
        for (list, rates) in [(M::FMI3_STATE_VALUE_REFERENCES, false), (M::FMI3_DERIVATIVE_VALUE_REFERENCES, true)] {
            if let Some(positions) = self.state_positions(list, vr) {
                let mut all = vec![0.0; self.continuous_state_count()];
                if rates {
                    model.get_derivatives(self.core.time, &mut all);
                } else {
                    model.get_continuous_states(&mut all);
                }
                out.copy_from_slice(&all[positions]);
                return;
            }
        }
        model.get_array(vr, out);
    }

    /// nValues must be the number of values the value references have.
    pub fn check_value_count(&mut self, f: Function, vrs: &[u32], values: usize) -> Result<(), Status> {
        let expected = self.value_count(vrs);
        if expected == values {
            return Ok(());
        }
        let message = format!(
            "nValues = {values} but the {} value references have {expected} values (one per scalar, an array's length for an array)",
            vrs.len()
        );
        Err(self.fail(f, &message))
    }

    /// fmi3GetFloat64: the model's values, the time for `time`'s value reference and the
    /// elements of the arrays, in the order of `vrs` (`values` as long as they count).
    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        let special = |vr: u32| vr == TIME_VALUE_REFERENCE || Self::array(vr).is_some();
        if !vrs.iter().any(|&vr| special(vr)) {
            return self.get_real(vrs, values);
        }
        if let Err(s) = self.enter(Function::GetReal) {
            return s;
        }
        if self.core.state == InstanceState::Instantiated
            && let Some(a) = vrs.iter().find_map(|&vr| Self::array(vr))
        {
            let message = format!("{} has no start value: it is calculated from initialization on", a.name);
            return self.fail(Function::GetReal, &message);
        }
        // The scalars in one call (which also brings the values up to date), then in place.
        let scalars: Vec<u32> = vrs.iter().copied().filter(|&vr| !special(vr)).collect();
        let mut scalar_values = vec![0.0; scalars.len()];
        let status = self.get_real(&scalars, &mut scalar_values);
        if status > Status::Warning {
            return status;
        }
        let (mut next, mut at) = (scalar_values.into_iter(), 0);
        for &vr in vrs {
            if vr == TIME_VALUE_REFERENCE {
                values[at] = self.core.time;
                at += 1;
            } else if let Some(a) = Self::array(vr) {
                let n = self.array_length(a);
                self.array_values(vr, &mut values[at..at + n]);
                if let Some(k) = values[at..at + n].iter().position(|v| !v.is_finite()) {
                    values[at..at + n].iter_mut().for_each(|v| *v = 0.0);
                    let message = format!("internal error: {}[{k}] is not finite; 0 returned instead", a.name);
                    return self.fail(Function::GetReal, &message);
                }
                at += n;
            } else {
                values[at] = next.next().unwrap_or_default();
                at += 1;
            }
        }
        status
    }

    /// fmi3SetFloat64: `time` is the independent variable, which no Set may change, and the
    /// arrays are outputs.
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let refusal = vrs.iter().find_map(|&vr| match Self::array(vr) {
            _ if vr == TIME_VALUE_REFERENCE => Some(format!(
                "value reference {TIME_VALUE_REFERENCE} is time, the independent variable: only fmi3DoStep advances it"
            )),
            Some(a) => Some(format!("{} is computed by the model: it cannot be set", a.name)),
            None => None,
        });
        if let Some(why) = refusal {
            if let Err(s) = self.enter(Function::SetReal) {
                return s;
            }
            return self.fail(Function::SetReal, &format!("{why}; no value of this call was set"));
        }
        self.set_real(vrs, values)
    }

    /// A structural parameter among `vrs` (UInt64 in FMI 3.0) refused by an Int32 call.
    fn structural_among(&mut self, f: Function, vrs: &[u32]) -> Result<(), Status> {
        let Some(&vr) = vrs.iter().find(|vr| M::STRUCTURAL_PARAMETERS.contains(vr)) else {
            return Ok(());
        };
        self.enter(f)?;
        let name = self.lookup(Kind::Integer, vr).map_or("?", |v| v.name);
        Err(self.fail(
            f,
            &format!("{name} is a structural parameter, a UInt64 in FMI 3.0: use fmi3GetUInt64/fmi3SetUInt64"),
        ))
    }

    /// fmi3GetInt32: the Integer variables but the structural parameters.
    pub fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        match self.structural_among(Function::GetInteger, vrs) {
            Ok(()) => self.get_integer(vrs, values),
            Err(s) => s,
        }
    }

    /// fmi3SetInt32: the Integer variables but the structural parameters.
    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        match self.structural_among(Function::SetInteger, vrs) {
            Ok(()) => self.set_integer(vrs, values),
            Err(s) => s,
        }
    }

    /// The structural parameter `vr` (FMI 3.0's UInt64 variables), or the call's refusal.
    fn structural(&mut self, name: &'static str, vr: u32) -> Result<&'static crate::fmi2::Variable, Status> {
        match self.lookup(Kind::Integer, vr).filter(|_| M::STRUCTURAL_PARAMETERS.contains(&vr)) {
            Some(v) => Ok(v),
            None => Err(self.fail_named(name, &format!("unknown value reference {vr}: no UInt64 variable has it"))),
        }
    }

    /// fmi3GetUInt64: the structural parameters.
    pub fn get_uint64(&mut self, vrs: &[u32], values: &mut [u64]) -> Status {
        if let Err(s) = self.enter(Function::GetInteger) {
            return s;
        }
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            if let Err(s) = self.structural("fmi3GetUInt64", vr) {
                return s;
            }
            *out = u64::try_from(self.core.model.get_integer(vr)).unwrap_or(0);
        }
        Status::Ok
    }

    /// fmi3SetUInt64: the structural parameters, in Configuration Mode (FMI 3.0, 2.3.4) or
    /// before it, in Instantiated, where importers that know no Configuration Mode (fmpy's
    /// simulate_fmu) set start values; every value checked before any is stored.
    pub fn set_uint64(&mut self, vrs: &[u32], values: &[u64]) -> Status {
        let name = "fmi3SetUInt64";
        if let Err(s) = self.enter(Function::SetInteger) {
            return s;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = match self.structural(name, vr) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if !matches!(self.core.state, InstanceState::ConfigurationMode | InstanceState::Instantiated) {
                let state = self.core.state;
                let message = format!(
                    "{} is a structural parameter: it is set in Configuration Mode (fmi3EnterConfigurationMode) or Instantiated, not in {state:?}",
                    var.name
                );
                return self.fail_named(name, &message);
            }
            let checked = i32::try_from(value)
                .map_err(|_| format!("{} = {value} is above its maximum {:?}", var.name, var.max))
                .and_then(|n| var.check_range(f64::from(n)).map(|()| n))
                .and_then(|n| self.core.model.check_integer(vr, n));
            if let Err(e) = checked {
                return self.fail_named(name, &format!("{e}; no value of this call was set"));
            }
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            self.model_mut().set_integer(vr, value as i32);
        }
        Status::Ok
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
        self.record_for_intermediate_update();
        let status = self.do_step(current_time, step);
        self.keep_for_intermediate_update(status);
        *outcome = StepOutcome { last_successful_time: self.core.last_successful_time, ..StepOutcome::default() };
        status
    }

    /// fmi3EnterConfigurationMode: where the structural parameters are set (FMI 3.0 forbids
    /// the call to an FMU without them).
    pub fn enter_configuration_mode(&mut self) -> Status {
        let f = Function::EnterConfigurationMode;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if M::STRUCTURAL_PARAMETERS.is_empty() {
            return self.fail(f, "this FMU has no structural parameters (FMI 3.0 forbids the call)");
        }
        self.core.state = InstanceState::ConfigurationMode;
        self.event("fmi3EnterConfigurationMode: configuration mode");
        Status::Ok
    }

    /// fmi3ExitConfigurationMode: back to Instantiated, the arrays resized.
    pub fn exit_configuration_mode(&mut self) -> Status {
        if let Err(s) = self.enter(Function::ExitConfigurationMode) {
            return s;
        }
        self.core.state = InstanceState::Instantiated;
        self.event("fmi3ExitConfigurationMode: instantiated");
        Status::Ok
    }
}

//! The Model Exchange functions: the modes, the time, the continuous states, their
//! derivatives and the event indicators.

use super::Instance;
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState};
use crate::fmi2::sys;

impl<M: Model> Instance<M> {
    /// fmi2EnterEventMode and fmi2EnterContinuousTimeMode.
    pub fn switch_mode(&mut self, f: Function, to: InstanceState) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.core.state = to;
        Status::Ok
    }

    /// fmi2NewDiscreteStates: the model has no discrete states and no time events, so an
    /// event iteration ends at once.
    pub fn new_discrete_states(&mut self, info: &mut sys::fmi2EventInfo) -> Status {
        if let Err(s) = self.enter(Function::NewDiscreteStates) {
            return s;
        }
        *info = sys::fmi2EventInfo::default();
        Status::Ok
    }

    pub fn completed_integrator_step(
        &mut self,
        enter_event_mode: &mut sys::fmi2Boolean,
        terminate: &mut sys::fmi2Boolean,
    ) -> Status {
        if let Err(s) = self.enter(Function::CompletedIntegratorStep) {
            return s;
        }
        (*enter_event_mode, *terminate) = (0, 0);
        Status::Ok
    }

    pub fn set_time(&mut self, time: f64) -> Status {
        let f = Function::SetTime;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if !time.is_finite() {
            return self.fail(f, &format!("time {time} is not a finite number"));
        }
        self.core.time = time;
        self.model_mut().set_time(time);
        Status::Ok
    }

    /// Checks that a state array has the model's length.
    fn state_count(&mut self, f: Function, n: usize, expected: usize) -> Result<(), Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.fail(f, &format!("the array has {n} elements, the model has {expected}")))
        }
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        let f = Function::SetContinuousStates;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, x.len(), M::CONTINUOUS_STATES)) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return self.fail(f, &format!("state {i} = {} is not a finite number; no state was set", x[i]));
        }
        self.model_mut().set_continuous_states(x);
        Status::Ok
    }

    /// fmi2GetDerivatives; a derivative that cannot be evaluated (the states lie outside
    /// the model's domain) is reported as fmi2Discard, which asks the integrator for a
    /// shorter step, and returned as 0.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        let f = Function::GetDerivatives;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, dx.len(), M::CONTINUOUS_STATES)) {
            return s;
        }
        self.core.model.get_derivatives(self.core.time, dx);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            dx.iter_mut().for_each(|v| *v = 0.0);
            return self.discard(f, &format!("the derivative of state {i} is not finite at t = {} s", self.core.time));
        }
        Status::Ok
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        let f = Function::GetEventIndicators;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, z.len(), M::EVENT_INDICATORS)) {
            return s;
        }
        self.core.model.get_event_indicators(self.core.time, z);
        Status::Ok
    }

    /// fmi2GetContinuousStates and fmi2GetNominalsOfContinuousStates.
    pub fn get_states(&mut self, f: Function, x: &mut [f64]) -> Status {
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, x.len(), M::CONTINUOUS_STATES)) {
            return s;
        }
        if f == Function::GetNominalsOfContinuousStates {
            self.core.model.get_nominal_states(x);
        } else {
            self.core.model.get_continuous_states(x);
        }
        Status::Ok
    }
}

//! The Model Exchange functions: the modes, the time, the continuous states, their
//! derivatives and the event indicators.

use super::Instance;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState, Interface, Standard};
use crate::fmi2::sys;
use crate::fmi2::variables::Kind;
use crate::fmi2::{Model, StateNote};

/// What to do when states set by the importer leave the model's domain.
const REMEDY: &str = "Shorten the step, or use a stiff (implicit) integrator such as CVODE's BDF";

impl<M: Model> Instance<M> {
    /// fmi2EnterEventMode and fmi2EnterContinuousTimeMode.
    pub fn switch_mode(&mut self, f: Function, to: InstanceState) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.core.state = to;
        Status::Ok
    }

    /// fmi2NewDiscreteStates: the model has no discrete states, so an event iteration ends
    /// at once, with the model's next time event if it has one.
    pub fn new_discrete_states(&mut self, info: &mut sys::fmi2EventInfo) -> Status {
        if let Err(s) = self.enter(Function::NewDiscreteStates) {
            return s;
        }
        *info = sys::fmi2EventInfo::default();
        let next = self.core.model.next_time_event(self.core.time).filter(|t| t.is_finite() && *t > self.core.time);
        if let Some(t) = next {
            (info.nextEventTimeDefined, info.nextEventTime) = (1, t);
        }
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
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, x.len(), self.continuous_state_count())) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let name = self.state_name(i);
            return self.fail(f, &format!("{name} = {} is not a finite number; no state was set", x[i]));
        }
        // A state the model cannot hold as given is refused, not changed: fmi2Discard asks
        // the integrator for a shorter step.
        let limited = match self.core.model.check_continuous_states(x) {
            Ok(limited) => limited,
            Err(StateNote { state, reason }) => {
                let name = self.state_name(state);
                let message = format!("{name} = {}: {reason}; no state was set. {}", x[state], self.divergence());
                return self.discard(f, &message);
            }
        };
        self.importer_states = true;
        self.model_mut().set_continuous_states(x);
        let Some(StateNote { state, reason }) = limited else {
            return Status::Ok;
        };
        let message = format!("{}: {} = {}: {reason}", self.name(f), self.state_name(state), x[state]);
        self.logger.status(Status::Warning, &message);
        Status::Warning
    }

    /// fmi2GetDerivatives; a derivative that cannot be evaluated (the states lie outside
    /// the model's domain) is reported as fmi2Discard, which asks the integrator for a
    /// shorter step, and returned as 0.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        let f = Function::GetDerivatives;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, dx.len(), self.continuous_state_count())) {
            return s;
        }
        self.core.model.get_derivatives(self.core.time, dx);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            let (what, value) = (format!("the derivative of {}", self.state_name(i)), dx[i]);
            dx.iter_mut().for_each(|v| *v = 0.0);
            if self.importer_states_explain() {
                return self.discard_non_finite(f, &what, value);
            }
            return self.discard(f, &format!("{what} is not finite ({value}) at t = {} s", self.core.time));
        }
        Status::Ok
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        let f = Function::GetEventIndicators;
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, z.len(), M::EVENT_INDICATORS)) {
            return s;
        }
        self.core.model.get_event_indicators(self.core.time, z);
        self.finite_array(f, "event indicator", z)
    }

    /// fmi2GetContinuousStates and fmi2GetNominalsOfContinuousStates.
    pub fn get_states(&mut self, f: Function, x: &mut [f64]) -> Status {
        if let Err(s) = self.enter(f).and_then(|()| self.state_count(f, x.len(), self.continuous_state_count())) {
            return s;
        }
        if f == Function::GetNominalsOfContinuousStates {
            self.core.model.get_nominal_states(x);
            return self.finite_array(f, "nominal of state", x);
        }
        self.core.model.get_continuous_states(x);
        self.finite_array(f, "state", x)
    }

    /// No value that is not finite reaches the importer from an array getter: it becomes 0,
    /// with fmi2Discard if the importer's states explain it, else as an internal error.
    fn finite_array(&mut self, f: Function, what: &str, values: &mut [f64]) -> Status {
        let Some(i) = values.iter().position(|v| !v.is_finite()) else {
            return Status::Ok;
        };
        let value = values[i];
        values.iter_mut().for_each(|v| *v = 0.0);
        let what = match what {
            "state" => self.state_name(i),
            "nominal of state" => format!("the nominal of {}", self.state_name(i)),
            _ => format!("{what} {i}"),
        };
        if self.importer_states_explain() {
            return self.discard_non_finite(f, &what, value);
        }
        self.fail(f, &format!("internal error: {what} is not finite ({value}); 0 returned instead"))
    }

    /// How states set by the importer come to lie outside the model's domain, with the
    /// longest stable explicit step where the model knows its fastest time constant.
    #[cold]
    fn divergence(&self) -> String {
        match self.core.model.fastest_time_constant().filter(|t| t.is_finite() && *t > 0.0) {
            Some(tau) => format!(
                "An explicit integrator (forward Euler, fmusim's default) is stable on this model only for steps \
                 shorter than about {:.1e} s, twice its fastest time constant: an importer's step longer than that \
                 is too large for this stiff model and diverges. {REMEDY}",
                2.0 * tau
            ),
            None => format!(
                "An integrator whose steps are too long for the model's fastest time constant (an explicit one, \
                 such as forward Euler, on a stiff model) diverges this way. {REMEDY}"
            ),
        }
    }

    /// The name of continuous state `i`: its variable's (with the element of an array), or
    /// its index if the model does not say.
    pub(super) fn state_name(&self, i: usize) -> String {
        let list = match self.standard {
            Standard::Fmi2 => M::STATE_VALUE_REFERENCES,
            Standard::Fmi3 => M::FMI3_STATE_VALUE_REFERENCES,
        };
        match self.state_element(list, i) {
            Some((vr, Some(k))) => match M::ARRAYS.iter().find(|a| a.value_reference == vr) {
                Some(a) => format!("{}[{k}]", a.name),
                None => format!("state {i}"),
            },
            Some((vr, None)) => {
                self.lookup(Kind::Real, vr).map_or_else(|| format!("state {i}"), |v| v.name.to_string())
            }
            None => format!("state {i}"),
        }
    }

    /// Model Exchange after the importer set the states: a value that is not finite is
    /// theirs.
    pub(super) fn importer_states_explain(&self) -> bool {
        self.interface == Interface::ModelExchange && self.importer_states
    }

    /// fmi2Discard for `what`, a value that is not finite at the states the importer set,
    /// naming the state furthest from its nominal, the likeliest cause.
    #[cold]
    pub(super) fn discard_non_finite(&mut self, f: Function, what: &str, value: f64) -> Status {
        let n = self.continuous_state_count();
        let (mut x, mut nominal) = (vec![0.0; n], vec![1.0; n]);
        self.core.model.get_continuous_states(&mut x);
        self.core.model.get_nominal_states(&mut nominal);
        let times_nominal = |i: usize| {
            let scale = if nominal[i].is_finite() && nominal[i] != 0.0 { nominal[i].abs() } else { 1.0 };
            (x[i] / scale).abs()
        };
        let furthest = (0..n).max_by(|&a, &b| times_nominal(a).total_cmp(&times_nominal(b)));
        let culprit = match furthest {
            Some(i) => format!(
                "; of the states set by fmi2SetContinuousStates, {} = {} is the furthest from its nominal ({:.1e} times {})",
                self.state_name(i),
                x[i],
                times_nominal(i),
                nominal[i]
            ),
            None => String::new(),
        };
        let message = format!(
            "{what} is not finite ({value}) at t = {} s{culprit}; 0 returned instead. {}",
            self.core.time,
            self.divergence()
        );
        self.discard(f, &message)
    }
}

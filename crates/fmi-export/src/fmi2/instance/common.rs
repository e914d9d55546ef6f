//! The functions of the life cycle that both interfaces share: debug logging, the experiment,
//! initialization, termination, reset, and the refusal of what this FMU does not support.

use super::{Instance, fresh_core};
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState, Interface};

impl<M: Model> Instance<M> {
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        if let Err(s) = self.enter(Function::SetDebugLogging) {
            return s;
        }
        match self.logger.set_debug_logging(on, categories) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(Function::SetDebugLogging, &e),
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Status {
        let f = Function::SetupExperiment;
        let name = self.name(f);
        self.trace(|| format!("{name}(tolerance={tolerance:?}, startTime={start_time}, stopTime={stop_time:?})"));
        if let Err(s) = self.enter(f) {
            return s;
        }
        if !start_time.is_finite() {
            return self.fail(f, &format!("startTime {start_time} is not a finite number"));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return self.fail(f, &format!("stopTime {stop} must be a finite number not below startTime {start_time}"));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol >= 0.0)
        {
            // The fixed-step solver does not use it; only a meaningless value is refused.
            return self.fail(f, &format!("tolerance {tol} must be a finite number, zero or positive"));
        }
        self.core.start_time = start_time;
        self.core.time = start_time;
        self.core.last_successful_time = start_time;
        self.core.stop_time = stop_time;
        self.stale = true;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.enter(Function::EnterInitializationMode) {
            return s;
        }
        self.core.state = InstanceState::InitializationMode;
        self.event(&format!("{}: initialization mode", self.name(Function::EnterInitializationMode)));
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        let f = Function::ExitInitializationMode;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let start = self.core.start_time;
        if let Err(e) = self.core.model.check_interface(self.interface, self.standard) {
            return self.fail(f, &format!("the model as configured cannot run under {}: {e}", self.interface));
        }
        if let Err(e) = self.model_mut().exit_initialization(start) {
            return self.fail(f, &e);
        }
        self.core.time = start;
        self.core.last_successful_time = start;
        self.importer_states = false;
        self.core.state = match self.interface {
            Interface::CoSimulation => InstanceState::StepComplete,
            Interface::ModelExchange => InstanceState::EventMode,
        };
        self.event(&format!("{}: {:?} at t = {start} s", self.name(f), self.core.state));
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.enter(Function::Terminate) {
            return s;
        }
        self.core.state = InstanceState::Terminated;
        self.event(&format!("{}: terminated at t = {} s", self.name(Function::Terminate), self.core.time));
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.enter(Function::Reset) {
            return s;
        }
        self.core = fresh_core(M::new());
        self.stale = true;
        self.importer_states = false;
        self.event(&format!("{}: back to the instantiated state with the start values", self.name(Function::Reset)));
        Status::Ok
    }

    /// fmi3EnterInitializationMode: the experiment and the mode in one call.
    pub fn enter_initialization_mode_with(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        match self.setup_experiment(tolerance, start_time, stop_time) {
            Status::Ok => self.enter_initialization_mode(),
            refused => refused,
        }
    }

    /// The functions whose capability flag is false: the call is checked, then refused.
    pub fn unsupported(&mut self, f: Function, flag: &str) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.fail(f, &format!("not supported by this FMU ({flag} in modelDescription.xml)"))
    }
}

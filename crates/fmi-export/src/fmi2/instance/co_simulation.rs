//! The Co-Simulation functions: the step, the input and output derivatives, the status
//! queries.

use super::{Instance, TIME_TOLERANCE};
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState, Standard};
use crate::fmi2::sys;
use crate::fmi2::variables::{Causality, Kind, Variability};
use crate::fmi2::{Model, StepFailure};

/// The shortest step fmi2DoStep takes: the tolerance within which two communication points
/// near t = 0 are the same one, so a shorter step could not be told from none.
const SHORTEST_STEP: f64 = TIME_TOLERANCE * 1e-6;

impl<M: Model> Instance<M> {
    /// fmi2SetRealInputDerivatives: the `order[i]`-th time derivative of the continuous
    /// Real input `vrs[i]` at the current communication point, for the model to interpolate
    /// its inputs over the next steps. Every argument is checked before any is passed on;
    /// a derivative the model does not use is a warning, not an error.
    pub fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Status {
        let f = Function::SetRealInputDerivatives;
        self.trace(|| format!("fmi2SetRealInputDerivatives(vr={vrs:?}, order={orders:?}, value={values:?})"));
        if !M::CAN_INTERPOLATE_INPUTS {
            return self.unsupported(f, "canInterpolateInputs=\"false\"");
        }
        if let Err(s) = self.enter(f) {
            return s;
        }
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            let Some(var) = self.lookup(Kind::Real, vr) else {
                return self.fail(
                    f,
                    &format!(
                        "unknown value reference {vr}: no Real variable has it; no derivative of this call was set"
                    ),
                );
            };
            let problem = if var.causality != Causality::Input || var.variability != Variability::Continuous {
                Some(format!("{} is not a continuous Real input", var.name))
            } else if order < 1 {
                Some(format!("order {order} of {}: 1 is the first derivative, 0 is not allowed", var.name))
            } else if !value.is_finite() {
                Some(format!("derivative of order {order} of {} = {value} is not a finite number", var.name))
            } else {
                None
            };
            if let Some(problem) = problem {
                return self.fail(f, &format!("{problem}; no derivative of this call was set"));
            }
        }
        let mut status = Status::Ok;
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            if let Err(why) = self.model_mut().set_real_input_derivative(vr, order, value) {
                let name = self.lookup(Kind::Real, vr).map_or("?", |v| v.name);
                self.logger.status(Status::Warning, &format!("{}: {name}, order {order}: {why}", self.name(f)));
                status = Status::Warning;
            }
        }
        status
    }

    /// fmi2GetRealOutputDerivatives: the `orders[i]`-th time derivative of the continuous
    /// Real output `vrs[i]` at the current communication point. Every argument is checked
    /// before the model is asked; nothing is written to `values` on an error.
    pub fn get_real_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Status {
        let f = Function::GetRealOutputDerivatives;
        let max = M::MAX_OUTPUT_DERIVATIVE_ORDER;
        if max < 1 {
            return self.unsupported(f, "maxOutputDerivativeOrder=\"0\"");
        }
        if let Err(s) = self.prepare_get(f, Kind::Real, vrs) {
            return s;
        }
        for (&vr, &order) in vrs.iter().zip(orders) {
            let var = self.lookup(Kind::Real, vr).expect("checked by prepare_get");
            let problem = if var.causality != Causality::Output || var.variability != Variability::Continuous {
                Some(format!("{} is not a continuous Real output", var.name))
            } else if !(1..=max).contains(&order) {
                Some(format!("order {order} of {}: this FMU gives the orders 1 to {max}", var.name))
            } else {
                None
            };
            if let Some(problem) = problem {
                return self.fail(f, &format!("{problem}; no derivative was returned"));
            }
        }
        self.core.model.get_real_output_derivatives(vrs, orders, values);
        self.finite_or_fail(f, vrs, values, "the derivative of ")
    }

    pub fn do_step(&mut self, current_time: f64, step: f64) -> Status {
        let f = Function::DoStep;
        let name = self.name(f);
        self.trace(|| format!("{name}(currentCommunicationPoint={current_time}, communicationStepSize={step})"));
        if let Err(s) = self.enter(f) {
            return s;
        }
        if !current_time.is_finite() || !step.is_finite() {
            return self.fail(
                f,
                &format!("currentCommunicationPoint {current_time} and communicationStepSize {step} must be finite"),
            );
        }
        if step <= 0.0 {
            return self.fail(f, &format!("communicationStepSize must be positive, got {step}"));
        }
        let time = self.core.time;
        let tolerance = TIME_TOLERANCE * time.abs().max(step).max(1e-6);
        if (current_time - time).abs() > tolerance {
            return self.fail(
                f,
                &format!("currentCommunicationPoint {current_time} s does not match the FMU's time {time} s (difference {:e} s)", current_time - time),
            );
        }
        let end = current_time + step;
        // FMI 2.0 (fmi2DoStep): fmi2Error when "the communication step could not be carried
        // out at all", fmi2Discard when only a part of it was; a step the time cannot take is
        // the former, and a smaller step would not help.
        if end <= current_time {
            return self.fail(
                f,
                &format!("communicationStepSize {step:e} s does not advance the time: {current_time} s + {step:e} s is {end} s in double precision; take a longer step"),
            );
        }
        if step < SHORTEST_STEP {
            return self.fail(
                f,
                &format!("communicationStepSize {step:e} s is shorter than {SHORTEST_STEP:e} s, within which two communication points are the same; take a longer step"),
            );
        }
        if let Some(stop) = self.core.stop_time
            && end > stop + tolerance
        {
            let experiment = self.name(Function::SetupExperiment);
            return self.fail(f, &format!("the step ends at {end} s, past the stopTime {stop} s of {experiment}"));
        }
        if let Err(why) = self.core.model.check_step(step) {
            return self.fail(f, &format!("communicationStepSize {step:e} s is refused: {why}"));
        }
        match self.model_mut().do_step(current_time, step) {
            Ok(()) => {
                self.core.time = end;
                self.core.last_successful_time = end;
                Status::Ok
            }
            Err(StepFailure { time: at, reason }) => {
                // FMI 3.0 (fmi3DoStep): after fmi3Discard the FMU is where it was and may go on.
                self.core.state = match self.standard {
                    Standard::Fmi2 => InstanceState::StepFailed,
                    Standard::Fmi3 => InstanceState::StepComplete,
                };
                self.core.last_successful_time = current_time;
                self.discard(
                    f,
                    &format!(
                        "step from {current_time} s to {end} s discarded: {reason} (at t = {at} s). The FMU keeps its state at {current_time} s; restore a saved FMU state or terminate"
                    ),
                )
            }
        }
    }

    pub fn get_real_status(&mut self, kind: sys::fmi2StatusKind, value: &mut f64) -> Status {
        let f = Function::GetRealStatus;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if kind == sys::fmi2StatusKind_fmi2LastSuccessfulTime {
            *value = self.core.last_successful_time;
            return Status::Ok;
        }
        self.discard(
            f,
            &format!(
                "status kind {kind} has no Real value (only fmi2LastSuccessfulTime = {})",
                sys::fmi2StatusKind_fmi2LastSuccessfulTime
            ),
        )
    }

    pub fn get_boolean_status(&mut self, kind: sys::fmi2StatusKind, value: &mut sys::fmi2Boolean) -> Status {
        let f = Function::GetBooleanStatus;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if kind == sys::fmi2StatusKind_fmi2Terminated {
            // The slave never asks the master to end the simulation.
            *value = sys::fmi2False as sys::fmi2Boolean;
            return Status::Ok;
        }
        self.discard(
            f,
            &format!(
                "status kind {kind} has no Boolean value (only fmi2Terminated = {})",
                sys::fmi2StatusKind_fmi2Terminated
            ),
        )
    }

    /// fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus: fmi2DoStep runs
    /// synchronously, so there is never a pending step to report on.
    pub fn get_other_status(&mut self, f: Function, kind: sys::fmi2StatusKind) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        self.discard(
            f,
            &format!(
                "status kind {kind} is not available: fmi2DoStep runs synchronously and never returns fmi2Pending"
            ),
        )
    }
}

//! FMI 3.0 Intermediate Update Mode (Co-Simulation): after an accepted fmi3DoStep the
//! importer's callback is called at the end of every internal step of it, in time order, with
//! the instance showing the model as it was there; the importer reads the intermediate
//! variables it asked for at instantiation. The FFI calls the callback with no borrow of the
//! instance held, since the importer calls back into it.

use super::Instance;
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, InstanceState};
use crate::fmi3::sys;

/// The importer's callback function, as the FMI 3.0 headers declare it.
pub type Callback = unsafe extern "C" fn(
    sys::fmi3InstanceEnvironment,
    sys::fmi3Float64,
    sys::fmi3Boolean,
    sys::fmi3Boolean,
    sys::fmi3Boolean,
    sys::fmi3Boolean,
    *mut sys::fmi3Boolean,
    *mut sys::fmi3Float64,
) -> ();

/// What to report after an accepted step: the callback, its environment, and each internal
/// step's end (its time, the model's state there as [`Model::take_internal_steps`] gives it).
pub struct Reports {
    pub callback: Callback,
    pub environment: sys::fmi3InstanceEnvironment,
    pub points: Vec<(f64, Vec<f64>)>,
}

/// An instance's intermediate update: the importer's callback, the variables it may read
/// there, the internal steps of the last accepted step still to report, and while the
/// callback runs, the model and time the instance holds at the step's end.
pub struct IntermediateUpdate<M> {
    pub callback: Callback,
    pub environment: sys::fmi3InstanceEnvironment,
    variables: Vec<u32>,
    pending: Vec<(f64, Vec<f64>)>,
    parked: Option<(M, f64)>,
}

impl<M: Model> Instance<M> {
    /// Makes the instance call `callback` at the internal steps of every accepted step;
    /// `variables` (checked by the caller against [`Model::INTERMEDIATE_VARIABLES`]) may be
    /// read there.
    pub fn set_intermediate_update(
        &mut self,
        callback: Callback,
        environment: sys::fmi3InstanceEnvironment,
        variables: &[u32],
    ) {
        let variables = variables.to_vec();
        self.intermediate =
            Some(IntermediateUpdate { callback, environment, variables, pending: vec![], parked: None });
    }

    /// Before a step: the model keeps its internal steps' ends if there is a callback.
    pub(super) fn record_for_intermediate_update(&mut self) {
        if self.intermediate.is_some() {
            self.core.model.record_internal_steps(true);
        }
    }

    /// After a step: its internal steps' ends, to report if it was accepted (`status`).
    pub(super) fn keep_for_intermediate_update(&mut self, status: Status) {
        if self.intermediate.is_none() {
            return;
        }
        let points = self.core.model.take_internal_steps();
        if let Some(update) = self.intermediate.as_mut() {
            update.pending = if status <= Status::Warning { points } else { Vec::new() };
        }
    }

    /// The callback, its environment and the internal steps to report, taken.
    pub fn take_intermediate_points(&mut self) -> Option<Reports> {
        let update = self.intermediate.as_mut()?;
        let points = std::mem::take(&mut update.pending);
        Some(Reports { callback: update.callback, environment: update.environment, points })
    }

    /// Intermediate Update Mode at `point`: the instance shows a copy of the model there
    /// (its time too) until [`Instance::leave_intermediate_update`]. `false` if the instance
    /// is not in Step Mode (nothing changed).
    pub fn enter_intermediate_update(&mut self, point: &(f64, Vec<f64>)) -> bool {
        if self.core.state != InstanceState::StepComplete {
            return false;
        }
        let Some(update) = self.intermediate.as_mut() else {
            return false;
        };
        let there = self.core.model.at_internal_step(point);
        let model = std::mem::replace(&mut self.core.model, there);
        update.parked = Some((model, self.core.time));
        self.core.time = point.0;
        self.core.state = InstanceState::IntermediateUpdateMode;
        self.stale = true;
        true
    }

    /// Back to the model and time of the step's end, in Step Mode; `false` if a call inside
    /// the callback failed (FMI 3.0: the instance is then Terminated, where it stays).
    pub fn leave_intermediate_update(&mut self) -> bool {
        if let Some((model, time)) = self.intermediate.as_mut().and_then(|u| u.parked.take()) {
            self.core.model = model;
            self.core.time = time;
            self.stale = true;
        }
        if self.core.state == InstanceState::IntermediateUpdateMode {
            self.core.state = InstanceState::StepComplete;
            return true;
        }
        false
    }

    /// In Intermediate Update Mode a get may read only the variables the importer asked for
    /// at instantiation.
    pub fn check_intermediate_access(&mut self, f: Function, vrs: &[u32]) -> Result<(), Status> {
        if self.core.state != InstanceState::IntermediateUpdateMode {
            return Ok(());
        }
        let asked = self.intermediate.as_ref().map_or(&[][..], |u| &u.variables[..]);
        let Some(&vr) = vrs.iter().find(|vr| !asked.contains(vr)) else {
            return Ok(());
        };
        let name = M::VARIABLES.iter().find(|v| v.value_reference == vr).map_or("?", |v| v.name);
        let message = format!(
            "value reference {vr} ({name}) is not an intermediate variable of this instance (requiredIntermediateVariables \
             of fmi3InstantiateCoSimulation, each with intermediateUpdate=\"true\"); in Intermediate Update Mode only those \
             are read"
        );
        Err(self.fail(f, &message))
    }
}

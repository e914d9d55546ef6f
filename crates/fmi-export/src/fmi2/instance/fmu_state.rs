//! FMU states: taken, restored and freed (each owned by the instance until freed, so no
//! pointer the host passes is dereferenced unless it is one of them), serialized, and checked
//! when deserialized.

use super::{Instance, TIME_TOLERANCE};
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::snapshot::{self, Snapshot};
use crate::fmi2::state::{Function, InstanceState, Interface, Standard};
use crate::fmi2::sys;

impl<M: Model> Instance<M> {
    /// fmi2FreeInstance: releases every FMU state this instance still owns.
    pub fn release_fmu_states(&mut self) {
        for ptr in self.fmu_states.drain(..) {
            // SAFETY: every pointer in the list came from Box::into_raw and is freed once.
            drop(unsafe { Box::from_raw(ptr) });
        }
    }

    fn owns(&self, state: sys::fmi2FMUstate) -> Option<*mut Snapshot<M>> {
        let ptr = state as *mut Snapshot<M>;
        self.fmu_states.iter().copied().find(|&p| p == ptr)
    }

    /// Stores `snapshot` into the FMU state `*slot` (a new one if `*slot` is NULL).
    fn store(&mut self, f: Function, slot: &mut sys::fmi2FMUstate, snapshot: Snapshot<M>) -> Status {
        if slot.is_null() {
            let ptr = Box::into_raw(Box::new(snapshot));
            self.fmu_states.push(ptr);
            *slot = ptr as sys::fmi2FMUstate;
            return Status::Ok;
        }
        match self.owns(*slot) {
            // SAFETY: an FMU state of this instance, alive (it is in the list).
            Some(ptr) => {
                unsafe { *ptr = snapshot };
                Status::Ok
            }
            None => self.fail(f, "*FMUstate is neither NULL nor an FMU state of this instance"),
        }
    }

    fn snapshot_of(&mut self, f: Function, state: sys::fmi2FMUstate) -> Result<&Snapshot<M>, Status> {
        match self.owns(state) {
            // SAFETY: an FMU state of this instance, alive (it is in the list).
            Some(ptr) => Ok(unsafe { &*ptr }),
            None => Err(self.fail(f, "not an FMU state of this instance (NULL, freed, or from another instance)")),
        }
    }

    pub fn get_fmu_state(&mut self, slot: &mut sys::fmi2FMUstate) -> Status {
        let f = Function::GetFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let snapshot = self.core.clone();
        self.store(f, slot, snapshot)
    }

    pub fn set_fmu_state(&mut self, state: sys::fmi2FMUstate) -> Status {
        let f = Function::SetFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.snapshot_of(f, state) {
            Ok(snapshot) => {
                self.core = snapshot.clone();
                self.stale = true;
                self.event(&format!("fmi2SetFMUstate: restored t = {} s, state {:?}", self.core.time, self.core.state));
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn free_fmu_state(&mut self, slot: &mut sys::fmi2FMUstate) -> Status {
        let f = Function::FreeFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if slot.is_null() {
            return Status::Ok;
        }
        match self.owns(*slot) {
            Some(ptr) => {
                self.fmu_states.retain(|&p| p != ptr);
                // SAFETY: from Box::into_raw, removed from the list, so freed exactly once.
                drop(unsafe { Box::from_raw(ptr) });
                *slot = std::ptr::null_mut();
                Status::Ok
            }
            None => self.fail(f, "not an FMU state of this instance (already freed, or from another instance)"),
        }
    }

    fn serialized(&mut self, f: Function, state: sys::fmi2FMUstate) -> Result<Vec<u8>, Status> {
        let bytes = snapshot::serialize(self.snapshot_of(f, state)?, M::GUID, M::STATE_VERSION);
        bytes.map_err(|e| self.fail(f, &e))
    }

    pub fn serialized_fmu_state_size(&mut self, state: sys::fmi2FMUstate, size: &mut usize) -> Status {
        let f = Function::SerializedFmuStateSize;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.serialized(f, state) {
            Ok(bytes) => {
                *size = bytes.len();
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn serialize_fmu_state(&mut self, state: sys::fmi2FMUstate, buffer: &mut [u8]) -> Status {
        let f = Function::SerializeFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.serialized(f, state) {
            Ok(bytes) if bytes.len() <= buffer.len() => {
                buffer[..bytes.len()].copy_from_slice(&bytes);
                Status::Ok
            }
            Ok(bytes) => self.fail(
                f,
                &format!(
                    "buffer of {} bytes is too small for the {} bytes fmi2SerializedFMUstateSize reports",
                    buffer.len(),
                    bytes.len()
                ),
            ),
            Err(s) => s,
        }
    }

    pub fn deserialize_fmu_state(&mut self, bytes: &[u8], slot: &mut sys::fmi2FMUstate) -> Status {
        let f = Function::DeserializeFmuState;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let decoded = snapshot::deserialize::<M>(bytes, M::GUID, M::STATE_VERSION)
            .and_then(|s| check_decoded(&s, self.interface, self.standard).map(|()| s));
        match decoded {
            Ok(snapshot) => self.store(f, slot, snapshot),
            Err(e) => self.fail(f, &e),
        }
    }
}

/// Whether a decoded FMU state may be restored into an instance of `interface`: a state of
/// this interface that an FMU state can be taken in, with the times of one simulation, and a
/// model that accepts it.
fn check_decoded<M: Model>(s: &Snapshot<M>, interface: Interface, standard: Standard) -> Result<(), String> {
    use InstanceState::*;
    // The states one standard's state machine has and the other's has not.
    let other_standard = match standard {
        Standard::Fmi2 => s.state == ConfigurationMode,
        Standard::Fmi3 => matches!(s.state, Error | StepFailed | StepCanceled),
    };
    if other_standard {
        return Err(format!("serialized FMU state is in {:?}, a state of the other FMI standard", s.state));
    }
    let initialized =
        matches!(s.state, EventMode | ContinuousTimeMode | StepComplete | StepFailed | StepCanceled | Terminated);
    // The modes of the other interface: such a state would leave this instance where
    // none of its functions may be called.
    let foreign = match interface {
        Interface::CoSimulation => matches!(s.state, EventMode | ContinuousTimeMode),
        Interface::ModelExchange => matches!(s.state, StepComplete | StepFailed | StepCanceled),
    };
    if foreign {
        return Err(format!(
            "serialized FMU state is in {:?}, a mode of the other interface than {interface}",
            s.state
        ));
    }
    // fmi2GetFMUstate is allowed in neither, so no FMU state is ever taken there; a
    // forged one would leave the instance where not even fmi2Reset may be called.
    if matches!(s.state, StepInProgress | Fatal | IntermediateUpdateMode) {
        return Err(format!("serialized FMU state is in {:?}, a state no FMU state can be taken in", s.state));
    }
    if initialized {
        s.model
            .check_interface(interface, standard)
            .map_err(|e| format!("serialized FMU state cannot run under {interface}: {e}"))?;
    }
    let times = [s.time, s.start_time, s.last_successful_time, s.stop_time.unwrap_or(0.0)];
    if times.iter().any(|t| !t.is_finite()) {
        return Err("serialized FMU state holds a time that is not finite".into());
    }
    // The times must be those of one simulation: started at start_time, last step
    // ended no later than now, and the model's clock at the communication point.
    let tolerance = TIME_TOLERANCE * s.time.abs().max(1e-6);
    if s.start_time > s.time + tolerance || s.last_successful_time > s.time + tolerance {
        return Err(format!(
            "serialized FMU state is at {} s, before its start time {} s or its last successful time {} s",
            s.time, s.start_time, s.last_successful_time
        ));
    }
    if initialized
        && matches!(interface, Interface::CoSimulation)
        && let Some(clock) = s.model.time()
        && (clock - s.time).abs() > tolerance
    {
        return Err(format!("serialized FMU state is at {} s but its model at {clock} s: they must agree", s.time));
    }
    s.model.check_restored(initialized).map_err(|e| format!("serialized FMU state is not a valid state: {e}"))?;
    Ok(())
}

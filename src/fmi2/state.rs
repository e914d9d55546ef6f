//! The FMI 2.0 Co-Simulation state machine (FMI 2.0.4 section 4.2.4) and which function may
//! be called in which state.

use serde::{Deserialize, Serialize};

/// The states of a slave instance. "Start and end" is the absence of an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InstanceState {
    Instantiated,
    InitializationMode,
    StepComplete,
    /// Only reachable through an asynchronous fmi2DoStep (returning fmi2Pending), which this
    /// layer never does; kept so the state table stays the standard's.
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

/// The functions that act on an instance (fmi2GetTypesPlatform, fmi2GetVersion and
/// fmi2Instantiate need none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFmuState,
    SetFmuState,
    FreeFmuState,
    SerializedFmuStateSize,
    SerializeFmuState,
    DeserializeFmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Function {
    /// The C name, as in the log messages.
    pub fn name(self) -> &'static str {
        use Function::*;
        match self {
            SetDebugLogging => "fmi2SetDebugLogging",
            FreeInstance => "fmi2FreeInstance",
            SetupExperiment => "fmi2SetupExperiment",
            EnterInitializationMode => "fmi2EnterInitializationMode",
            ExitInitializationMode => "fmi2ExitInitializationMode",
            Terminate => "fmi2Terminate",
            Reset => "fmi2Reset",
            GetReal => "fmi2GetReal",
            GetInteger => "fmi2GetInteger",
            GetBoolean => "fmi2GetBoolean",
            GetString => "fmi2GetString",
            SetReal => "fmi2SetReal",
            SetInteger => "fmi2SetInteger",
            SetBoolean => "fmi2SetBoolean",
            SetString => "fmi2SetString",
            GetFmuState => "fmi2GetFMUstate",
            SetFmuState => "fmi2SetFMUstate",
            FreeFmuState => "fmi2FreeFMUstate",
            SerializedFmuStateSize => "fmi2SerializedFMUstateSize",
            SerializeFmuState => "fmi2SerializeFMUstate",
            DeserializeFmuState => "fmi2DeSerializeFMUstate",
            GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// Whether the standard allows the call in `state` (the x marks of the state table;
    /// which variables a get or set may touch is checked per variable).
    pub fn allowed_in(self, state: InstanceState) -> bool {
        use Function::*;
        use InstanceState::*;
        if state == Fatal {
            return false;
        }
        match self {
            SetDebugLogging => true,
            FreeInstance
            | Reset
            | GetFmuState
            | SetFmuState
            | FreeFmuState
            | SerializedFmuStateSize
            | SerializeFmuState
            | DeserializeFmuState => state != StepInProgress,
            SetupExperiment | EnterInitializationMode => state == Instantiated,
            ExitInitializationMode => state == InitializationMode,
            Terminate => matches!(state, StepComplete | StepFailed),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => {
                !matches!(state, Instantiated | StepInProgress)
            }
            SetReal | SetInteger | SetBoolean | SetString => {
                matches!(state, Instantiated | InitializationMode | StepComplete)
            }
            SetRealInputDerivatives => {
                matches!(state, Instantiated | InitializationMode | StepComplete)
            }
            GetRealOutputDerivatives => matches!(state, StepComplete | StepFailed | StepCanceled | Terminated | Error),
            DoStep => state == StepComplete,
            CancelStep => state == StepInProgress,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                matches!(state, StepComplete | StepInProgress | StepFailed | Terminated)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Function::*;
    use super::InstanceState::*;
    use super::*;

    const STATES: [InstanceState; 8] =
        [Instantiated, InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated, Error];

    /// The table of fmi2-notes.md (FMI 2.0.4, section 4.2.4), column order I N C P F X T E.
    #[test]
    fn allowed_calls_match_the_standard_table() {
        let table: &[(Function, &str)] = &[
            (SetDebugLogging, "xxxxxxxx"),
            (FreeInstance, "xxx.xxxx"),
            (Reset, "xxx.xxxx"),
            (SetupExperiment, "x......."),
            (EnterInitializationMode, "x......."),
            (ExitInitializationMode, ".x......"),
            (Terminate, "..x.x..."),
            (GetReal, ".xx.xxxx"),
            (SetReal, "xxx....."),
            (GetFmuState, "xxx.xxxx"),
            (DeserializeFmuState, "xxx.xxxx"),
            (GetDirectionalDerivative, ".xx.xxxx"),
            (SetRealInputDerivatives, "xxx....."),
            (GetRealOutputDerivatives, "..x.xxxx"),
            (DoStep, "..x....."),
            (CancelStep, "...x...."),
            (GetStatus, "..xxx.x."),
            (GetBooleanStatus, "..xxx.x."),
        ];
        for (f, marks) in table {
            for (state, mark) in STATES.iter().zip(marks.chars()) {
                assert_eq!(f.allowed_in(*state), mark == 'x', "{} in {state:?}", f.name());
            }
            assert!(!f.allowed_in(Fatal));
        }
    }
}

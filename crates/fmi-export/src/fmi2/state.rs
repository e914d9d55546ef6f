//! The FMI 2.0 state machines, Co-Simulation (FMI 2.0.4 section 4.2.4) and Model Exchange
//! (section 3.2.3), and which function may be called in which state; the functions' FMI 3.0
//! names and states are the same enums (`crate::fmi3::state` has FMI 3.0's table).

use serde::{Deserialize, Serialize};

/// The standard an instance was created through: its C functions, names and state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// Which of the two interfaces an instance was created for (fmi2Instantiate's fmuType).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl std::fmt::Display for Interface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        })
    }
}

/// The states of an instance. "Start and end" is the absence of an instance. Event and
/// continuous-time mode belong to Model Exchange, the step states to Co-Simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum InstanceState {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    /// Only reachable through an asynchronous fmi2DoStep (returning fmi2Pending), which this
    /// layer never does; kept so the state table stays the standard's.
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
    /// FMI 3.0: structural parameters may be set (after Instantiated, back to it).
    ConfigurationMode,
    /// FMI 3.0 Co-Simulation: inside the importer's intermediate-update callback, during a
    /// step; only the intermediate variables are read.
    IntermediateUpdateMode,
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
    // Model Exchange.
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    // Co-Simulation.
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    // FMI 3.0 only.
    EnterConfigurationMode,
    ExitConfigurationMode,
    EnterStepMode,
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
            EnterEventMode => "fmi2EnterEventMode",
            NewDiscreteStates => "fmi2NewDiscreteStates",
            EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            SetTime => "fmi2SetTime",
            SetContinuousStates => "fmi2SetContinuousStates",
            GetDerivatives => "fmi2GetDerivatives",
            GetEventIndicators => "fmi2GetEventIndicators",
            GetContinuousStates => "fmi2GetContinuousStates",
            GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
            SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            DoStep => "fmi2DoStep",
            CancelStep => "fmi2CancelStep",
            GetStatus => "fmi2GetStatus",
            GetRealStatus => "fmi2GetRealStatus",
            GetIntegerStatus => "fmi2GetIntegerStatus",
            GetBooleanStatus => "fmi2GetBooleanStatus",
            GetStringStatus => "fmi2GetStringStatus",
            EnterConfigurationMode => "fmi3EnterConfigurationMode",
            ExitConfigurationMode => "fmi3ExitConfigurationMode",
            EnterStepMode => "fmi3EnterStepMode",
        }
    }

    /// The C name in `standard`, as in the log messages.
    pub fn name_in(self, standard: Standard) -> &'static str {
        match standard {
            Standard::Fmi2 => self.name(),
            Standard::Fmi3 => crate::fmi3::state::name(self),
        }
    }

    /// The interface a function belongs to; `None` for the common ones.
    #[inline]
    pub fn interface(self) -> Option<Interface> {
        use Function::*;
        match self {
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => Some(Interface::ModelExchange),
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus
            | EnterStepMode => Some(Interface::CoSimulation),
            _ => None,
        }
    }

    /// Whether `standard` allows the call in `state`.
    #[inline]
    pub fn allowed_in_standard(self, state: InstanceState, standard: Standard) -> bool {
        match standard {
            Standard::Fmi2 => self.allowed_in(state),
            Standard::Fmi3 => crate::fmi3::state::allowed_in(self, state),
        }
    }

    /// Whether FMI 2.0 allows the call in `state` (the x marks of the state tables;
    /// which variables a get or set may touch is checked per variable). The states of one
    /// interface never occur in an instance of the other.
    #[inline]
    pub fn allowed_in(self, state: InstanceState) -> bool {
        use Function::*;
        use InstanceState::*;
        if matches!(state, Fatal | IntermediateUpdateMode) {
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
            Terminate => matches!(state, EventMode | ContinuousTimeMode | StepComplete | StepFailed),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => {
                !matches!(state, Instantiated | StepInProgress)
            }
            SetReal => {
                matches!(state, Instantiated | InitializationMode | EventMode | ContinuousTimeMode | StepComplete)
            }
            // Discrete values change at events only, never in continuous-time mode.
            SetInteger | SetBoolean | SetString => {
                matches!(state, Instantiated | InitializationMode | EventMode | StepComplete)
            }
            EnterEventMode => matches!(state, EventMode | ContinuousTimeMode),
            NewDiscreteStates | EnterContinuousTimeMode => state == EventMode,
            CompletedIntegratorStep | SetContinuousStates => state == ContinuousTimeMode,
            SetTime => matches!(state, EventMode | ContinuousTimeMode),
            GetEventIndicators | GetContinuousStates => {
                matches!(state, InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error)
            }
            GetDerivatives => matches!(state, EventMode | ContinuousTimeMode | Terminated | Error),
            GetNominalsOfContinuousStates => {
                matches!(state, Instantiated | EventMode | ContinuousTimeMode | Terminated | Error)
            }
            SetRealInputDerivatives => matches!(state, Instantiated | InitializationMode | StepComplete),
            GetRealOutputDerivatives => matches!(state, StepComplete | StepFailed | StepCanceled | Terminated | Error),
            DoStep => state == StepComplete,
            CancelStep => state == StepInProgress,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                matches!(state, StepComplete | StepInProgress | StepFailed | Terminated)
            }
            EnterConfigurationMode | ExitConfigurationMode | EnterStepMode => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Function::*;
    use super::InstanceState::*;
    use super::*;

    /// Co-Simulation states, column order I N C P F X T E.
    const CS_STATES: [InstanceState; 8] =
        [Instantiated, InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated, Error];

    /// The state table of FMI 2.0.4, section 4.2.4.
    #[test]
    fn co_simulation_calls_match_the_standard_table() {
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
            for (state, mark) in CS_STATES.iter().zip(marks.chars()) {
                assert_eq!(f.allowed_in(*state), mark == 'x', "{} in {state:?}", f.name());
            }
            assert!(!f.allowed_in(Fatal));
        }
    }

    /// Model Exchange states, column order: instantiated, initialization, event mode,
    /// continuous-time mode, terminated, error (FMI 2.0.4, section 3.2.3).
    const ME_STATES: [InstanceState; 6] =
        [Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error];

    #[test]
    fn model_exchange_calls_match_the_standard_table() {
        let table: &[(Function, &str)] = &[
            (SetDebugLogging, "xxxxxx"),
            (FreeInstance, "xxxxxx"),
            (SetupExperiment, "x....."),
            (ExitInitializationMode, ".x...."),
            (Terminate, "..xx.."),
            (GetReal, ".xxxxx"),
            (SetReal, "xxxx.."),
            (SetInteger, "xxx..."),
            (SetBoolean, "xxx..."),
            (EnterEventMode, "..xx.."),
            (NewDiscreteStates, "..x..."),
            (EnterContinuousTimeMode, "..x..."),
            (CompletedIntegratorStep, "...x.."),
            (SetTime, "..xx.."),
            (SetContinuousStates, "...x.."),
            (GetEventIndicators, ".xxxxx"),
            (GetContinuousStates, ".xxxxx"),
            (GetDerivatives, "..xxxx"),
            (GetNominalsOfContinuousStates, "x.xxxx"),
            (GetFmuState, "xxxxxx"),
        ];
        for (f, marks) in table {
            for (state, mark) in ME_STATES.iter().zip(marks.chars()) {
                assert_eq!(f.allowed_in(*state), mark == 'x', "{} in {state:?}", f.name());
            }
        }
    }

    #[test]
    fn each_interface_owns_its_functions() {
        assert_eq!(DoStep.interface(), Some(Interface::CoSimulation));
        assert_eq!(GetDerivatives.interface(), Some(Interface::ModelExchange));
        assert_eq!(GetReal.interface(), None);
    }
}

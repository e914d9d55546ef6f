//! FMI 3.0's names for the layer's functions and its state machine (FMI 3.0.2 section 2.3,
//! "Allowed Function Calls" of each state; section 4.2 for Co-Simulation). FMI 3.0 has the
//! states of FMI 2.0 less the step states: Step Mode is [`InstanceState::StepComplete`], and
//! an fmi3Error ends in Terminated, so the error and step-failed states never occur.

use crate::fmi2::state::{Function, InstanceState};

/// The FMI 3.0 C name of `f`.
pub fn name(f: Function) -> &'static str {
    use Function::*;
    match f {
        SetDebugLogging => "fmi3SetDebugLogging",
        FreeInstance => "fmi3FreeInstance",
        SetupExperiment | EnterInitializationMode => "fmi3EnterInitializationMode",
        ExitInitializationMode => "fmi3ExitInitializationMode",
        Terminate => "fmi3Terminate",
        Reset => "fmi3Reset",
        GetReal => "fmi3GetFloat64",
        GetInteger => "fmi3GetInt32",
        GetBoolean => "fmi3GetBoolean",
        GetString => "fmi3GetString",
        SetReal => "fmi3SetFloat64",
        SetInteger => "fmi3SetInt32",
        SetBoolean => "fmi3SetBoolean",
        SetString => "fmi3SetString",
        GetFmuState => "fmi3GetFMUState",
        SetFmuState => "fmi3SetFMUState",
        FreeFmuState => "fmi3FreeFMUState",
        SerializedFmuStateSize => "fmi3SerializedFMUStateSize",
        SerializeFmuState => "fmi3SerializeFMUState",
        DeserializeFmuState => "fmi3DeserializeFMUState",
        GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
        EnterEventMode => "fmi3EnterEventMode",
        NewDiscreteStates => "fmi3UpdateDiscreteStates",
        EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
        CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
        SetTime => "fmi3SetTime",
        SetContinuousStates => "fmi3SetContinuousStates",
        GetDerivatives => "fmi3GetContinuousStateDerivatives",
        GetEventIndicators => "fmi3GetEventIndicators",
        GetContinuousStates => "fmi3GetContinuousStates",
        GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
        GetRealOutputDerivatives => "fmi3GetOutputDerivatives",
        DoStep => "fmi3DoStep",
        EnterConfigurationMode => "fmi3EnterConfigurationMode",
        ExitConfigurationMode => "fmi3ExitConfigurationMode",
        EnterStepMode => "fmi3EnterStepMode",
        // FMI 2.0 only: no FMI 3.0 instance calls them.
        SetRealInputDerivatives
        | CancelStep
        | GetStatus
        | GetRealStatus
        | GetIntegerStatus
        | GetBooleanStatus
        | GetStringStatus => f.name(),
    }
}

/// Whether FMI 3.0 allows `f` in `state`. Which variables a get or set may touch is checked
/// per variable.
#[inline]
pub fn allowed_in(f: Function, state: InstanceState) -> bool {
    use Function::*;
    use InstanceState::*;
    if state == Fatal {
        return false;
    }
    // Inside the intermediate-update callback: gets of the intermediate variables only
    // (FMI 3.0 section 4.2, Intermediate Update Mode; this FMU has no intermediate inputs).
    if state == IntermediateUpdateMode {
        return matches!(f, GetReal | GetInteger | GetBoolean | GetRealOutputDerivatives);
    }
    // Step Mode, Event Mode and Continuous-Time Mode: the super state Initialized.
    let initialized = matches!(state, StepComplete | EventMode | ContinuousTimeMode);
    match f {
        // The super state FMU State Settable: every state but Fatal.
        SetDebugLogging
        | FreeInstance
        | Reset
        | GetFmuState
        | SetFmuState
        | FreeFmuState
        | SerializedFmuStateSize
        | SerializeFmuState
        | DeserializeFmuState => true,
        SetupExperiment | EnterInitializationMode | EnterConfigurationMode => state == Instantiated,
        ExitConfigurationMode => state == ConfigurationMode,
        ExitInitializationMode => state == InitializationMode,
        Terminate => initialized,
        // In Instantiated only start values: the layer refuses a variable without one.
        GetReal | GetInteger | GetBoolean | GetString => {
            matches!(state, Instantiated | InitializationMode | Terminated) || initialized
        }
        SetReal => matches!(state, Instantiated | ConfigurationMode | InitializationMode) || initialized,
        SetInteger | SetBoolean | SetString => {
            matches!(state, Instantiated | ConfigurationMode | InitializationMode | StepComplete | EventMode)
        }
        GetDirectionalDerivative => matches!(state, InitializationMode | Terminated) || initialized,
        GetRealOutputDerivatives => matches!(state, StepComplete | Terminated),
        DoStep => state == StepComplete,
        EnterStepMode => state == EventMode,
        EnterEventMode => matches!(state, ContinuousTimeMode | StepComplete),
        NewDiscreteStates | EnterContinuousTimeMode => state == EventMode,
        CompletedIntegratorStep | SetContinuousStates => state == ContinuousTimeMode,
        SetTime => matches!(state, EventMode | ContinuousTimeMode),
        GetEventIndicators | GetContinuousStates | GetDerivatives | GetNominalsOfContinuousStates => {
            matches!(state, InitializationMode | EventMode | ContinuousTimeMode | Terminated)
        }
        SetRealInputDerivatives
        | CancelStep
        | GetStatus
        | GetRealStatus
        | GetIntegerStatus
        | GetBooleanStatus
        | GetStringStatus => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Function::*;
    use InstanceState::*;

    /// Co-Simulation states, column order: Instantiated, Configuration Mode, Initialization
    /// Mode, Step Mode, Terminated.
    const CS_STATES: [InstanceState; 5] =
        [Instantiated, ConfigurationMode, InitializationMode, StepComplete, Terminated];

    /// The allowed calls of FMI 3.0.2 section 2.3, per state, for a Co-Simulation FMU
    /// without event mode.
    #[test]
    fn co_simulation_calls_match_the_standard() {
        let table: &[(Function, &str)] = &[
            (SetDebugLogging, "xxxxx"),
            (FreeInstance, "xxxxx"),
            (Reset, "xxxxx"),
            (GetFmuState, "xxxxx"),
            (DeserializeFmuState, "xxxxx"),
            (EnterInitializationMode, "x...."),
            (EnterConfigurationMode, "x...."),
            (ExitConfigurationMode, ".x..."),
            (ExitInitializationMode, "..x.."),
            (Terminate, "...x."),
            (GetReal, "x.xxx"),
            (GetBoolean, "x.xxx"),
            (SetReal, "xxxx."),
            (SetInteger, "xxxx."),
            (GetRealOutputDerivatives, "...xx"),
            (DoStep, "...x."),
            (EnterStepMode, "....."),
        ];
        for (f, marks) in table {
            for (state, mark) in CS_STATES.iter().zip(marks.chars()) {
                assert_eq!(allowed_in(*f, *state), mark == 'x', "{} in {state:?}", name(*f));
            }
            assert!(!allowed_in(*f, Fatal), "{} in Fatal", name(*f));
        }
    }

    #[test]
    fn every_function_has_its_fmi3_name_or_is_fmi2_only() {
        for f in [GetReal, SetBoolean, GetRealOutputDerivatives, GetDerivatives, DeserializeFmuState, DoStep] {
            assert!(name(f).starts_with("fmi3"), "{f:?}");
        }
        assert!(!allowed_in(SetRealInputDerivatives, StepComplete), "FMI 3.0 has no input derivatives");
    }
}

//! The C types of the FMI 2.0 standard headers (`fmi2TypesPlatform.h`, platform "default",
//! and `fmi2FunctionTypes.h`), under the headers' own names.
//!
//! Written here rather than generated, so that building an FMU needs Rust alone: no
//! libclang, no bindgen. The unit test below checks every type, constant and function type
//! against fmi-sys, the bindgen output of the official headers.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;
/// The NUL-terminated strings fmi2GetTypesPlatform and fmi2GetVersion return.
pub const fmi2TypesPlatform: &[u8; 8] = b"default\0";
pub const fmi2Version: &[u8; 4] = b"2.0\0";

// The C enums stay integers: a host can pass any value, and a Rust enum holding one it does
// not declare would be undefined behaviour.
pub type fmi2Status = c_uint;
pub const fmi2Status_fmi2OK: fmi2Status = 0;
pub const fmi2Status_fmi2Warning: fmi2Status = 1;
pub const fmi2Status_fmi2Discard: fmi2Status = 2;
pub const fmi2Status_fmi2Error: fmi2Status = 3;
pub const fmi2Status_fmi2Fatal: fmi2Status = 4;
pub const fmi2Status_fmi2Pending: fmi2Status = 5;

pub type fmi2Type = c_uint;
pub const fmi2Type_fmi2ModelExchange: fmi2Type = 0;
pub const fmi2Type_fmi2CoSimulation: fmi2Type = 1;

pub type fmi2StatusKind = c_uint;
pub const fmi2StatusKind_fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2StatusKind_fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2StatusKind_fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2StatusKind_fmi2Terminated: fmi2StatusKind = 3;

pub type fmi2CallbackLogger =
    Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...)>;
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

#[repr(C)]
#[derive(Debug, Copy, Clone)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

#[repr(C)]
#[derive(Debug, Copy, Clone, Default)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

/// Declares `name` = an optional `unsafe extern "C" fn(args) -> ret`, as bindgen renders the
/// headers' function typedefs.
macro_rules! function_types {
    ($($name:ident = fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        $(pub type $name = Option<unsafe extern "C" fn($($arg),*) $(-> $ret)?>;)*
    };
}

type C = fmi2Component;
type Vr = *const fmi2ValueReference;
type S = fmi2Status;

function_types! {
    fmi2GetTypesPlatformTYPE = fn() -> *const c_char;
    fmi2GetVersionTYPE = fn() -> *const c_char;
    fmi2SetDebugLoggingTYPE = fn(C, fmi2Boolean, usize, *const fmi2String) -> S;
    fmi2InstantiateTYPE = fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions,
        fmi2Boolean, fmi2Boolean) -> fmi2Component;
    fmi2FreeInstanceTYPE = fn(C);
    fmi2SetupExperimentTYPE = fn(C, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> S;
    fmi2EnterInitializationModeTYPE = fn(C) -> S;
    fmi2ExitInitializationModeTYPE = fn(C) -> S;
    fmi2TerminateTYPE = fn(C) -> S;
    fmi2ResetTYPE = fn(C) -> S;
    fmi2GetRealTYPE = fn(C, Vr, usize, *mut fmi2Real) -> S;
    fmi2GetIntegerTYPE = fn(C, Vr, usize, *mut fmi2Integer) -> S;
    fmi2GetBooleanTYPE = fn(C, Vr, usize, *mut fmi2Boolean) -> S;
    fmi2GetStringTYPE = fn(C, Vr, usize, *mut fmi2String) -> S;
    fmi2SetRealTYPE = fn(C, Vr, usize, *const fmi2Real) -> S;
    fmi2SetIntegerTYPE = fn(C, Vr, usize, *const fmi2Integer) -> S;
    fmi2SetBooleanTYPE = fn(C, Vr, usize, *const fmi2Boolean) -> S;
    fmi2SetStringTYPE = fn(C, Vr, usize, *const fmi2String) -> S;
    fmi2GetFMUstateTYPE = fn(C, *mut fmi2FMUstate) -> S;
    fmi2SetFMUstateTYPE = fn(C, fmi2FMUstate) -> S;
    fmi2FreeFMUstateTYPE = fn(C, *mut fmi2FMUstate) -> S;
    fmi2SerializedFMUstateSizeTYPE = fn(C, fmi2FMUstate, *mut usize) -> S;
    fmi2SerializeFMUstateTYPE = fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> S;
    fmi2DeSerializeFMUstateTYPE = fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> S;
    fmi2GetDirectionalDerivativeTYPE = fn(C, Vr, usize, Vr, usize, *const fmi2Real, *mut fmi2Real) -> S;
    fmi2EnterEventModeTYPE = fn(C) -> S;
    fmi2NewDiscreteStatesTYPE = fn(C, *mut fmi2EventInfo) -> S;
    fmi2EnterContinuousTimeModeTYPE = fn(C) -> S;
    fmi2CompletedIntegratorStepTYPE = fn(C, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> S;
    fmi2SetTimeTYPE = fn(C, fmi2Real) -> S;
    fmi2SetContinuousStatesTYPE = fn(C, *const fmi2Real, usize) -> S;
    fmi2GetDerivativesTYPE = fn(C, *mut fmi2Real, usize) -> S;
    fmi2GetEventIndicatorsTYPE = fn(C, *mut fmi2Real, usize) -> S;
    fmi2GetContinuousStatesTYPE = fn(C, *mut fmi2Real, usize) -> S;
    fmi2GetNominalsOfContinuousStatesTYPE = fn(C, *mut fmi2Real, usize) -> S;
    fmi2SetRealInputDerivativesTYPE = fn(C, Vr, usize, *const fmi2Integer, *const fmi2Real) -> S;
    fmi2GetRealOutputDerivativesTYPE = fn(C, Vr, usize, *const fmi2Integer, *mut fmi2Real) -> S;
    fmi2DoStepTYPE = fn(C, fmi2Real, fmi2Real, fmi2Boolean) -> S;
    fmi2CancelStepTYPE = fn(C) -> S;
    fmi2GetStatusTYPE = fn(C, fmi2StatusKind, *mut fmi2Status) -> S;
    fmi2GetRealStatusTYPE = fn(C, fmi2StatusKind, *mut fmi2Real) -> S;
    fmi2GetIntegerStatusTYPE = fn(C, fmi2StatusKind, *mut fmi2Integer) -> S;
    fmi2GetBooleanStatusTYPE = fn(C, fmi2StatusKind, *mut fmi2Boolean) -> S;
    fmi2GetStringStatusTYPE = fn(C, fmi2StatusKind, *mut fmi2String) -> S;
}

#[cfg(test)]
mod matches_the_official_headers {
    //! Each of our types, mapped member by member onto the official one (`Official`), must be
    //! the official type itself: a wrong argument, order, pointer or return type does not
    //! compile. The two structs are mapped onto theirs after a field-by-field layout check.
    use super::*;
    use fmi_sys::fmi2 as official;
    use std::mem::{align_of, offset_of, size_of};

    trait Official {
        type T;
    }
    macro_rules! identical {
        ($($t:ty),*) => { $(impl Official for $t { type T = $t; })* };
    }
    identical!(f64, c_int, c_uint, usize, c_char, c_void, ());
    impl<X: Official> Official for *const X {
        type T = *const X::T;
    }
    impl<X: Official> Official for *mut X {
        type T = *mut X::T;
    }
    impl Official for fmi2CallbackFunctions {
        type T = official::fmi2CallbackFunctions;
    }
    impl Official for fmi2EventInfo {
        type T = official::fmi2EventInfo;
    }
    macro_rules! functions {
        ($(($($a:ident),*))*) => {$(
            impl<R: Official, $($a: Official),*> Official for Option<unsafe extern "C" fn($($a),*) -> R> {
                type T = Option<unsafe extern "C" fn($($a::T),*) -> R::T>;
            }
        )*};
    }
    functions!(()(A)(A, B)(A, B, D)(A, B, D, E)(A, B, D, E, F)(A, B, D, E, F, G)(A, B, D, E, F, G, H));
    impl<A: Official, B: Official, D: Official, E: Official, F: Official> Official
        for Option<unsafe extern "C" fn(A, B, D, E, F, ...)>
    {
        type T = Option<unsafe extern "C" fn(A::T, B::T, D::T, E::T, F::T, ...)>;
    }

    fn same<Ours: Official<T = Theirs>, Theirs>() {}

    macro_rules! same_types {
        ($($t:ident),* $(,)?) => {
            #[test]
            fn types_and_function_types_are_the_headers() {
                $(same::<$t, official::$t>();)*
            }
        };
    }
    same_types!(
        fmi2Component,
        fmi2ComponentEnvironment,
        fmi2FMUstate,
        fmi2ValueReference,
        fmi2Real,
        fmi2Integer,
        fmi2Boolean,
        fmi2Char,
        fmi2String,
        fmi2Byte,
        fmi2Status,
        fmi2Type,
        fmi2StatusKind,
        fmi2CallbackLogger,
        fmi2CallbackAllocateMemory,
        fmi2CallbackFreeMemory,
        fmi2StepFinished,
        fmi2GetTypesPlatformTYPE,
        fmi2GetVersionTYPE,
        fmi2SetDebugLoggingTYPE,
        fmi2InstantiateTYPE,
        fmi2FreeInstanceTYPE,
        fmi2SetupExperimentTYPE,
        fmi2EnterInitializationModeTYPE,
        fmi2ExitInitializationModeTYPE,
        fmi2TerminateTYPE,
        fmi2ResetTYPE,
        fmi2GetRealTYPE,
        fmi2GetIntegerTYPE,
        fmi2GetBooleanTYPE,
        fmi2GetStringTYPE,
        fmi2SetRealTYPE,
        fmi2SetIntegerTYPE,
        fmi2SetBooleanTYPE,
        fmi2SetStringTYPE,
        fmi2GetFMUstateTYPE,
        fmi2SetFMUstateTYPE,
        fmi2FreeFMUstateTYPE,
        fmi2SerializedFMUstateSizeTYPE,
        fmi2SerializeFMUstateTYPE,
        fmi2DeSerializeFMUstateTYPE,
        fmi2GetDirectionalDerivativeTYPE,
        fmi2EnterEventModeTYPE,
        fmi2NewDiscreteStatesTYPE,
        fmi2EnterContinuousTimeModeTYPE,
        fmi2CompletedIntegratorStepTYPE,
        fmi2SetTimeTYPE,
        fmi2SetContinuousStatesTYPE,
        fmi2GetDerivativesTYPE,
        fmi2GetEventIndicatorsTYPE,
        fmi2GetContinuousStatesTYPE,
        fmi2GetNominalsOfContinuousStatesTYPE,
        fmi2SetRealInputDerivativesTYPE,
        fmi2GetRealOutputDerivativesTYPE,
        fmi2DoStepTYPE,
        fmi2CancelStepTYPE,
        fmi2GetStatusTYPE,
        fmi2GetRealStatusTYPE,
        fmi2GetIntegerStatusTYPE,
        fmi2GetBooleanStatusTYPE,
        fmi2GetStringStatusTYPE,
    );

    /// The fields of `$ours` have the official struct's names, offsets and types, and the
    /// two structs the same size and alignment.
    macro_rules! same_layout {
        ($ours:ident { $($field:ident),* }) => {{
            assert_eq!(size_of::<$ours>(), size_of::<official::$ours>());
            assert_eq!(align_of::<$ours>(), align_of::<official::$ours>());
            $(
                assert_eq!(offset_of!($ours, $field), offset_of!(official::$ours, $field), stringify!($field));
                {
                    fn field<Ours: Official<T = Theirs>, Theirs>(_: fn(&$ours) -> Ours, _: fn(&official::$ours) -> Theirs) {}
                    field(|s| s.$field, |s| s.$field);
                }
            )*
        }};
    }

    #[test]
    fn structs_have_the_headers_layout() {
        same_layout!(fmi2CallbackFunctions { logger, allocateMemory, freeMemory, stepFinished, componentEnvironment });
        same_layout!(fmi2EventInfo {
            newDiscreteStatesNeeded,
            terminateSimulation,
            nominalsOfContinuousStatesChanged,
            valuesOfContinuousStatesChanged,
            nextEventTimeDefined,
            nextEventTime
        });
    }

    #[test]
    fn constants_are_the_headers() {
        assert_eq!(fmi2True, official::fmi2True as fmi2Boolean);
        assert_eq!(fmi2False, official::fmi2False as fmi2Boolean);
        assert_eq!(&fmi2TypesPlatform[..], &official::fmi2TypesPlatform[..]);
        assert_eq!(&fmi2Version[..], &official::fmi2Version[..]);
        let statuses = [
            (fmi2Status_fmi2OK, official::fmi2Status_fmi2OK),
            (fmi2Status_fmi2Warning, official::fmi2Status_fmi2Warning),
            (fmi2Status_fmi2Discard, official::fmi2Status_fmi2Discard),
            (fmi2Status_fmi2Error, official::fmi2Status_fmi2Error),
            (fmi2Status_fmi2Fatal, official::fmi2Status_fmi2Fatal),
            (fmi2Status_fmi2Pending, official::fmi2Status_fmi2Pending),
            (fmi2Type_fmi2ModelExchange, official::fmi2Type_fmi2ModelExchange),
            (fmi2Type_fmi2CoSimulation, official::fmi2Type_fmi2CoSimulation),
            (fmi2StatusKind_fmi2DoStepStatus, official::fmi2StatusKind_fmi2DoStepStatus),
            (fmi2StatusKind_fmi2PendingStatus, official::fmi2StatusKind_fmi2PendingStatus),
            (fmi2StatusKind_fmi2LastSuccessfulTime, official::fmi2StatusKind_fmi2LastSuccessfulTime),
            (fmi2StatusKind_fmi2Terminated, official::fmi2StatusKind_fmi2Terminated),
        ];
        for (ours, theirs) in statuses {
            assert_eq!(ours, theirs);
        }
    }
}

//! The C types of FMI 3.0 (fmi3PlatformTypes.h, fmi3FunctionTypes.h) that this layer uses,
//! written out so that building an FMU needs no bindgen; a unit test checks each against
//! fmi-sys' bindings of the official headers.
#![allow(non_camel_case_types, non_upper_case_globals)]

use std::ffi::{c_char, c_uint, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;

pub const fmi3Version: &[u8; 4] = b"3.0\0";

pub type fmi3Status = c_uint;
pub type fmi3DependencyKind = c_uint;
pub type fmi3IntervalQualifier = c_uint;

pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

#[cfg(test)]
mod matches_the_official_headers {
    use super::*;
    use fmi_sys::fmi3 as official;

    /// Compiles only if the two types are the same.
    fn same<T>(_: std::marker::PhantomData<T>, _: std::marker::PhantomData<T>) {}

    macro_rules! same_types {
        ($($t:ident),* $(,)?) => {
            #[test]
            fn types_and_callbacks_are_the_headers() {
                $(same(std::marker::PhantomData::<$t>, std::marker::PhantomData::<official::$t>);)*
            }
        };
    }
    same_types!(
        fmi3Instance,
        fmi3InstanceEnvironment,
        fmi3FMUState,
        fmi3ValueReference,
        fmi3Float32,
        fmi3Float64,
        fmi3Int8,
        fmi3UInt8,
        fmi3Int16,
        fmi3UInt16,
        fmi3Int32,
        fmi3UInt32,
        fmi3Int64,
        fmi3UInt64,
        fmi3Boolean,
        fmi3Char,
        fmi3String,
        fmi3Byte,
        fmi3Binary,
        fmi3Clock,
        fmi3Status,
        fmi3DependencyKind,
        fmi3IntervalQualifier,
        fmi3LogMessageCallback,
        fmi3IntermediateUpdateCallback,
        fmi3ClockUpdateCallback,
        fmi3LockPreemptionCallback,
        fmi3UnlockPreemptionCallback,
    );

    #[test]
    fn the_status_codes_are_the_headers() {
        assert_eq!(official::fmi3Status_fmi3OK, 0);
        assert_eq!(official::fmi3Status_fmi3Fatal, 4);
    }
}

//! The parameters' share of fmi2GetReal, fmi2SetReal, fmi2GetInteger and fmi2SetInteger,
//! generated from their rows (`each_parameter!` in `src/model/params.rs`): one `match` arm
//! per row, beside the binding's own arms (inputs, outputs), in one exhaustive `match` over
//! the variables' enum. A variable of the XML without a row or an arm does not compile, nor
//! does a row whose name the XML does not have.
//!
//! Each macro is called through the rows, `each_parameter!(get_real! { v, p; ARMS })`, and
//! expands to that `match`: `v` is the variable, `p` the `Parameters`, `x` or `n` the value
//! to set.

/// fmi2GetReal: `match v { each row => p.PLACE, ARMS }`, the arms last so that they may end in
/// a catch-all.
macro_rules! get_real {
    (real [$({ $name:tt [$($place:tt)*] $check:tt $setter:tt $hook:tt })*] integer $integer:tt
     ; $v:expr, $p:ident; $($pattern:pat => $value:expr,)*) => {
        match $v {
            $($crate::fmu::variables::real_variable!($name) => $p.$($place)*,)*
            $($pattern => $value,)*
        }
    };
}

/// fmi2SetReal: `match v { ARMS, each row => p.PLACE = x }`, or the row's setter, or its hook
/// after the place.
macro_rules! set_real {
    (real [$({ $name:tt $place:tt $check:tt $setter:tt $hook:tt })*] integer $integer:tt
     ; $v:expr, $p:ident, $x:ident; $($pattern:pat => $value:expr,)*) => {
        match $v {
            $($pattern => $value,)*
            $($crate::fmu::variables::real_variable!($name) => {
                $crate::fmu::parameters::set_place!($p, $x, $place $setter $hook)
            })*
        }
    };
}

/// fmi2GetInteger: an option's code, a count's number.
macro_rules! get_integer {
    (real $real:tt integer [$({ $name:tt [$($place:tt)*] [$kind:tt $($range:tt)?] $setter:tt $hook:tt })*]
     ; $v:expr, $p:ident) => {
        match $v {
            $($crate::fmu::variables::integer_variable!($name) => {
                $crate::fmu::parameters::get_integer!(@ $kind, $p.$($place)*)
            })*
        }
    };
    (@ option, $value:expr) => {
        $crate::model::coded::Coded::code($value)
    };
    (@ count, $value:expr) => {
        $value as i32
    };
}

/// fmi2SetInteger's check of `n`: a code that is not an option, a count outside its range,
/// are refused with the reason.
macro_rules! check_integer {
    (real $real:tt integer [$({ $name:tt [$($place:tt)*] [$kind:tt $($range:tt)?] $setter:tt $hook:tt })*]
     ; $v:expr, $p:ident, $n:ident) => {
        match $v {
            $($crate::fmu::variables::integer_variable!($name) => {
                $crate::fmu::parameters::check_integer!(@ $kind $($range)?, $name, $n, $p.$($place)*)
            })*
        }
    };
    (@ option, $name:tt, $n:ident, $current:expr) => {
        $crate::model::params::check::option($name, $n, $current).map(|_| ())
    };
    (@ count $range:tt, $name:tt, $n:ident, $current:expr) => {
        $crate::model::params::check::count($name, $n.into(), $range).map_or(Ok(()), Err)
    };
}

/// fmi2SetInteger, after `check_integer!`: a code sets its option (one that is none changes
/// nothing), a count is kept within its range.
macro_rules! set_integer {
    (real $real:tt integer [$({ $name:tt [$($place:tt)*] [$kind:tt $($range:tt)?] $setter:tt $hook:tt })*]
     ; $v:expr, $p:ident, $n:ident) => {
        match $v {
            $($crate::fmu::variables::integer_variable!($name) => {
                $crate::fmu::parameters::set_integer!(
                    @ $kind $($range)?, $name, $n, $p.$($place)*, $p [$($place)*] $setter
                )
            })*
        }
    };
    (@ option, $name:tt, $n:ident, $current:expr, $p:ident $place:tt $setter:tt) => {
        if let Ok(option) = $crate::model::params::check::option($name, $n, $current) {
            $crate::fmu::parameters::set_place!($p, option, $place $setter [])
        }
    };
    (@ count $range:tt, $name:tt, $n:ident, $current:expr, $p:ident $place:tt $setter:tt) => {{
        let range: std::ops::RangeInclusive<i64> = $range;
        let count = i64::from($n).clamp(*range.start(), *range.end()) as _;
        $crate::fmu::parameters::set_place!($p, count, $place $setter [])
    }};
}

/// Sets a row's place to `x`, or calls its setter with `x`, or sets the place and then calls
/// its hook.
macro_rules! set_place {
    ($p:ident, $x:ident, [$($place:tt)*] [] []) => {
        $p.$($place)* = $x
    };
    ($p:ident, $x:ident, $place:tt [$setter:ident] []) => {
        $p.$setter($x)
    };
    ($p:ident, $x:ident, [$($place:tt)*] [] [$hook:ident]) => {{
        $p.$($place)* = $x;
        $p.$hook()
    }};
}

pub(crate) use {check_integer, get_integer, get_real, set_integer, set_place, set_real};

//! The power circuit between the pump, Rp, Ratm and the cylinder chambers, in two forms: the
//! ideal form of the thesis' Simulink model (`ideal.rs`: the averaged pump through the ideal
//! distributors) and the detailed forms (`detailed/`: the per-piston pump and/or the dynamic
//! distributor, joined by the pump lines). `ports.rs` holds what the circuit is given and what
//! it gives at its ports, `drains.rs` the cylinder's vent and relief valves of every form.
//!
//! # Rp
//! Rp's pressure enters the equations only in the detailed forms and the averaged pump's
//! friction and shaft power (the averaged pump is a flow source). It is taken at the start of
//! each internal step: its fluid volume is a quadrature, and it moves by under 0.1 % per
//! millisecond at the default sizes.

pub mod detailed;
pub mod drains;
pub mod ideal;
pub mod ports;

pub use ports::{Circuit, Ports};

/// The circuit at (t, x) in the form of its layout, for the outputs and the quadratures;
/// with `friction`, the piston friction.
pub fn evaluate(c: &Circuit, t: f64, x: &[f64], friction: bool) -> Ports {
    if c.context.layout.has_lines() {
        detailed::evaluate(c, t, x, None, friction)
    } else {
        ideal::evaluate(c, x, friction)
    }
}

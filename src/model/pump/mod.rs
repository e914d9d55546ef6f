//! The radial micro-pump: averaged over a revolution (`averaged.rs`, the thesis' Simulink
//! model) or piston by piston (`pistons.rs`), and the losses of chapter 3, the leak past each
//! piston (`leakage.rs`) and each piston's friction in its slot of the rotor (`friction.rs`).

pub mod averaged;
pub mod friction;
pub mod leakage;
pub mod pistons;

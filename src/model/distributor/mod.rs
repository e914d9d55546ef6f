//! The passive distributor between the pump, Rp, Ratm and the cylinder: the ideal switch by
//! sign(E) of the thesis' Simulink model (`ideal.rs`), or the pressure-driven valve with its
//! own motion and orifices (`dynamic.rs`).

pub mod dynamic;
pub mod ideal;

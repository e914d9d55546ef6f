//! A long run: 60 s of simulated time of the per-piston pump
//! (model.pump = 1) switching between storage and normal mode every 0.5 s, through the
//! packaged FMU's C API (tests/dlopen, as tests/c_abi/ loads it): fluid volume conserved,
//! energy balanced, memory flat.
//!
//!     cargo xtask fmu && cargo test --release --test long_run -- --nocapture
//!
//! The simulation runs in the FMU's release binary whatever the test's profile; the test
//! itself decodes the FMU state after every communication step (the accounting needs every
//! piston and both pump lines, which no output exposes: see tests/dlopen). It has a binary
//! of its own so that the process's resident memory is this run's alone.
//!
//! Settings: 10 pistons (the default 20 would double the 2 minutes the run takes),
//! solver.tolerance and solver.step at their defaults (internal steps of at most 0.16 ms,
//! the per-piston bound), communication steps of 1 ms. A 10 kg load with 50 N.s/m of
//! viscous friction and a 20 N force. Every second: 0.5 s of storage (the pump charges Rp
//! from Ratm, the rod held), then 0.5 s of normal mode (the pump draws from Rp and drives
//! the rod); the spool sits at 0.9 Emax, its sign chosen at the start of each storage phase
//! from the rod's position, so that the next normal phase drives the rod back towards the
//! middle: the rod stays within a centimetre of it.

mod common;
mod dlopen;

use dlopen::{Inst, OK, fmu};
use ieha::model::Ieha;
use ieha::model::circuit::detailed::lines::line_pressures;
use ieha::model::circuit::detailed::pistons;
use ieha::model::ieha::state;
use ieha::model::state::cylinder_pressures;
use std::ptr::null_mut;
use std::time::Instant;

const H: f64 = 1e-3;
const DURATION: f64 = 60.0;
/// Steps per half period (0.5 s).
const HALF_PERIOD: usize = 500;
const LOAD_FORCE: f64 = 20.0;
/// The fluid drift allowed, per volume moved (docs/robustness.md quotes it; tests/README.md).
const FLUID_DRIFT: f64 = 1e-5;

/// Resident memory of this process [KiB], from /proc/self/status.
fn resident_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).expect("VmRSS in /proc/self/status");
    line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("VmRSS in kB")
}

/// All the fluid of the power circuit, as volumes at atmospheric density [m3]: Rp and Ratm,
/// the cylinder chambers and the pump lines (V*h(p), `Fluid::content`), and the liquid each
/// piston chamber holds (its state). The carriage's chambers are the servo valve's own
/// circuit and exchange nothing with these.
fn fluid(m: &Ieha) -> f64 {
    let (p, x, q, layout) = (&m.params, m.state(), m.quadratures(), m.layout());
    let f = &p.fluid;
    let (va, vb) = p.cylinder.chamber_volumes(x[state::Y]);
    let ((pa, pb), (la, lb)) = (cylinder_pressures(p, x), line_pressures(p, layout, x));
    let lines = p.pistons.line_volume * (f.content(la).0 + f.content(lb).0);
    let pistons: f64 = x[layout.first_piston()..layout.count()].iter().sum();
    q[0] + q[1] + va * f.content(pa).0 + vb * f.content(pb).0 + lines + pistons
}

/// Energy held in the state [J]: the gas of Rp (since the start), the compressed oil of the
/// cylinder chambers, the pump lines and the piston chambers (V*p^2/(2*beta)), the moving
/// load, the springs of the wall and the end stops (the accounting of
/// tests/physics_storage.rs, with the pump's chambers added).
fn stored(m: &Ieha, initial_accumulator_volume: f64) -> f64 {
    let (p, x, layout, d) = (&m.params, m.state(), m.layout(), m.dynamics().circuit);
    let beta = p.fluid.bulk_modulus;
    let (va, vb) = p.cylinder.chamber_volumes(x[state::Y]);
    let half = 0.5 * p.cylinder.stroke;
    let ((pa, pb), (la, lb)) = (cylinder_pressures(p, x), line_pressures(p, layout, x));
    let t = m.time();
    let pistons: f64 = (0..layout.pistons)
        .map(|i| pistons::volume(&d, t, x, i) * pistons::pressure(&d, t, x, i).powi(2) / (2.0 * beta))
        .sum();
    p.accumulator.stored_energy(
        initial_accumulator_volume,
        m.outputs().accumulator_volume,
        p.fluid.atmospheric_pressure,
    ) + (va * pa.powi(2) + vb * pb.powi(2)) / (2.0 * beta)
        + p.pistons.line_volume * (la.powi(2) + lb.powi(2)) / (2.0 * beta)
        + pistons
        + 0.5 * p.load.mass * x[state::Y_DOT].powi(2)
        + p.load.wall.stored_energy(x[state::Y], f64::NEG_INFINITY, p.load.wall_position)
        + p.cylinder.stop.stored_energy(x[state::Y], -half, half)
}

/// The pistons' pressure force on the carriage along E [N]: Sp * sum of p_i*cos(theta_i).
/// Its work over the carriage's motion is work done on the fluid of the power circuit (the
/// carriage part of each chamber's dV/dt), which the shaft energy does not count.
fn piston_force(m: &Ieha) -> f64 {
    let (p, x, layout, d) = (&m.params, m.state(), m.layout(), m.dynamics().circuit);
    let t = m.time();
    let n = layout.pistons as f64;
    let moment: f64 = (0..layout.pistons)
        .map(|i| pistons::pressure(&d, t, x, i) * (p.pump.speed * t + std::f64::consts::TAU * i as f64 / n).cos())
        .sum();
    p.pump.piston_area * moment
}

/// The largest pressure magnitude of the power circuit's chambers [Pa].
fn largest_pressure(m: &Ieha) -> f64 {
    let (x, layout, d) = (m.state(), m.layout(), m.dynamics().circuit);
    let pistons = (0..layout.pistons).map(|i| pistons::pressure(&d, m.time(), x, i).abs()).fold(0.0, f64::max);
    let ((pa, pb), (la, lb)) = (cylinder_pressures(&m.params, x), line_pressures(&m.params, layout, x));
    [pa, pb, la, lb].iter().fold(pistons, |a, v| a.max(v.abs()))
}

#[test]
fn sixty_seconds_of_storage_switching_conserve_fluid_and_energy_in_flat_memory() {
    let started = Instant::now();
    let f = fmu();
    let e_max = f.start("carriage.e_max");
    let i = Inst::new("long run");
    for (name, value) in [("model.pump", 1.0), ("pump.pistons", 10.0), ("load.viscous_friction", 50.0)] {
        i.set_ok(name, value);
    }
    i.set_ok("load.force", LOAD_FORCE);
    i.initialize(Some(DURATION));
    let (storage_vr, spool_vr) = (f.vr("storage.active"), f.vr("spool.position"));

    // The FMU state, read after every step into the same FMU state and buffer.
    let mut slot = null_mut();
    let mut buffer = Vec::new();
    let mut read = |i: &Inst| {
        i.get_state_into(&mut slot);
        i.serialize_into(slot, &mut buffer);
        dlopen::decode(&buffer).model
    };
    let start = read(&i);
    let m0 = start.model();
    let (fluid0, v0) = (fluid(m0), m0.outputs().accumulator_volume);
    let stored0 = stored(m0, v0);
    let (mut y, mut e, mut force) = (m0.state()[state::Y], m0.state()[state::E], piston_force(m0));

    let steps = (DURATION / H).round() as usize;
    let (mut work_on_load, mut carriage_work, mut throughput, mut moved) = (0.0, 0.0, 0.0, 0.0);
    let (mut drift, mut p_max, mut y_range, mut rp_range) = (0.0f64, 0.0f64, (y, y), (v0, v0));
    let mut memory_at_10 = 0;
    for k in 0..steps {
        let phase = k / HALF_PERIOD;
        let storage = phase.is_multiple_of(2);
        if k.is_multiple_of(HALF_PERIOD) {
            if storage {
                let sign = if y > 0.0 { 1.0 } else { -1.0 };
                assert_eq!(i.set_real(&[spool_vr], &[sign * 0.9 * e_max]), OK);
            }
            assert_eq!(i.set_boolean(&[storage_vr], &[storage]), OK);
        }
        let t = k as f64 * H;
        assert_eq!(i.step(t, H), OK, "fmi2DoStep({t}, {H})");

        let now = read(&i);
        let m = now.model();
        let (y1, e1, force1) = (m.state()[state::Y], m.state()[state::E], piston_force(m));
        // The force input holds over the step: its work is exact. The pistons' force moves
        // with the state: the trapezoidal rule.
        work_on_load += LOAD_FORCE * (y1 - y);
        carriage_work += 0.5 * (force + force1) * (e1 - e);
        (y, e, force) = (y1, e1, force1);
        let o = m.outputs();
        throughput += o.shaft_power.abs() * H;
        moved += o.pump_flow * H;
        drift = drift.max((fluid(m) - fluid0).abs());
        p_max = p_max.max(largest_pressure(m));
        y_range = (y_range.0.min(y), y_range.1.max(y));
        rp_range = (rp_range.0.min(o.accumulator_volume), rp_range.1.max(o.accumulator_volume));
        if k + 1 == steps / 6 {
            memory_at_10 = resident_kib();
        }
    }
    let memory_at_60 = resident_kib();
    assert_eq!(i.free_state(&mut slot), OK, "{}: fmi2FreeFMUstate", i.name);
    let end = dlopen::decode(&i.state_bytes()).model;
    let m = end.model();
    let o = m.outputs();
    // The FMU reports what its state says.
    assert_eq!(i.real("energy.shaft").to_bits(), o.shaft_energy.to_bits());
    assert_eq!(i.real("energy.dissipated").to_bits(), o.dissipated_energy.to_bits());
    assert!((m.time() - DURATION).abs() < 1e-9);

    // shaft + work of the carriage on the pistons' fluid
    //   = work on the load + dissipated + change of the stored energies.
    let balance = o.shaft_energy + carriage_work - (work_on_load + o.dissipated_energy + stored(m, v0) - stored0);
    let beta = m.params.fluid.bulk_modulus;
    let wall = started.elapsed();
    println!(
        "60 s of the per-piston pump (10 pistons) in {:.1} s: fluid drift {drift:.3e} m3 of {moved:.3e} m3 moved ({:.2e}); \
         energy imbalance {balance:.3e} J of {throughput:.3e} J through the shaft ({:.2e}; tolerance {:.2e}); \
         carriage work {carriage_work:.3e} J; p_max {:.2} bar; rod {:.2} .. {:.2} cm; Rp {:.1} .. {:.1} cm3; \
         resident memory {memory_at_10} KiB at 10 s, {memory_at_60} KiB at 60 s",
        wall.as_secs_f64(),
        drift / moved,
        balance / throughput,
        p_max / (2.0 * beta) + 1e-4,
        p_max / 1e5,
        y_range.0 * 100.0,
        y_range.1 * 100.0,
        rp_range.0 * 1e6,
        rp_range.1 * 1e6,
    );
    // The run did what it should: the rod stayed within its stroke, Rp charged and
    // discharged and never ran empty.
    let half_stroke = 0.5 * m.params.cylinder.stroke;
    assert!(y_range.0 > -0.1 * half_stroke && y_range.1 < 0.1 * half_stroke, "rod {y_range:?}");
    assert!(rp_range.0 > 0.0 && rp_range.1 > 1.1 * rp_range.0, "Rp {rp_range:?}");
    assert!(moved > 4e-4, "{moved:e} m3 moved");
    // Fluid: every flow leaves one volume and enters another in the same equation; what is
    // left is the integrator's error on V*h(p), nonlinear in the states (the piston contents
    // are states themselves and kept exactly). Measured: 6e-7 of the moved volume; a leak
    // path left out of the account (the pistons' leakage is 4 % of the flow) would exceed
    // 1e-2.
    assert!(drift < FLUID_DRIFT * moved, "fluid drift {drift:e} m3 for {moved:e} m3 moved");
    // Energy: the tolerance of tests/physics_storage.rs. The equations conserve energy up to
    // the compressibility term p^2/(2*beta)*dV/dt of a linear bulk modulus, at most
    // p_max/(2*beta) of the energy through the chambers, plus the integration error (1e-4 of
    // the throughput at tolerance 1e-3). Measured: 1e-5. Leaving out the carriage's work
    // (2.6e-3 of the throughput) would exceed it.
    let tolerance = (p_max / (2.0 * beta) + 1e-4) * throughput;
    assert!(balance.abs() < tolerance, "energy imbalance {balance:e} J of {throughput:e} J");
    assert!(carriage_work.abs() > tolerance, "the carriage's work {carriage_work:e} J is below the tolerance");
    // Memory: flat between 10 s and 60 s.
    assert!(
        memory_at_60 < memory_at_10 + 1024,
        "resident memory grew from {memory_at_10} KiB at 10 s to {memory_at_60} KiB at 60 s"
    );
}

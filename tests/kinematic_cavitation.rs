//! A host that moves the rod faster than the pump fills the fed chamber (kinematic load,
//! `load.mode` = 1), as a biped simulator does with a knee: the chamber cavitates. The
//! chambers' states are their liquid contents (`cylinder.rs`), so the stage equations stay
//! monotone through the cavitation law, where in pressure form Newton's iterations find
//! spurious roots and the step fails.

use ieha::model::load::LoadMode;
use ieha::model::{Ieha, Parameters};
use std::f64::consts::PI;

/// A small knee actuator: a 4 cm stroke cylinder on a 3 cm lever, Rp at 28 bar.
fn knee_actuator() -> Parameters {
    let mut p = Parameters::table_2_1();
    p.cylinder.area_a = 4.00553e-05;
    p.cylinder.area_b = 7.85398e-05;
    p.cylinder.stroke = 0.04;
    p.cylinder.dead_volume = 3e-7;
    p.cylinder.leakage_coefficient = 2.9e-14;
    p.load.mass = 38.0;
    p.load.mode = LoadMode::Kinematic;
    p.accumulator.initial_pressure = 2.8e6;
    p.accumulator.precharge_pressure = 1.5e6;
    p.accumulator.gas_volume = 5e-5;
    p.reservoir_initial_volume = 2e-5;
    p
}

/// Smoothstep s^3*(6s^2 - 15s + 10) on [0, 1] and its slope.
fn smoothstep(s: f64) -> (f64, f64) {
    if s <= 0.0 {
        (0.0, 0.0)
    } else if s >= 1.0 {
        (1.0, 0.0)
    } else {
        (s * s * s * (s * (6.0 * s - 15.0) + 10.0), 30.0 * s * s * (s - 1.0) * (s - 1.0))
    }
}

/// One state of the host's loop after a communication step.
struct Sample {
    time: f64,
    stance: bool,
    p_a: f64,
    p_b: f64,
    rod_force: f64,
    accumulator_pressure: f64,
}

/// The host integrates a shank (inertia 0.034 kg.m2, 1 kg at 0.2 m under gravity) under
/// the rod's force by explicit Euler at 1 ms, and sets the rod's position and velocity from
/// it. Its controller asks the spool for the velocity of a gait: 60 degrees of flexion in
/// 0.25 s and back in 0.27 s (swing), then stance from 0.52 s, where the active distributor
/// holds the cylinder and the pump charges Rp.
fn knee_run() -> Vec<Sample> {
    let p = knee_actuator();
    let (lever, centre) = (0.03, 30f64.to_radians());
    let mut m = Ieha::new(p.clone(), 0.0);
    m.inputs.load_position = -lever * centre;
    m.restart(0.0);
    let flow_per_e = 2.0 * p.pump.pistons as f64 * p.pump.piston_area * p.pump.speed / (2.0 * PI);
    let (inertia, mass, reach, g, servo) = (0.034, 1.0, 0.2, 9.81, 0.02);
    let flexion = 60f64.to_radians();
    let (mut angle, mut rate) = (0.0f64, 0.0f64);
    let h = 1e-3;
    let mut samples = Vec::new();
    for k in 0..1300 {
        let t = k as f64 * h;
        let next = t + h;
        let (wanted, wanted_rate, stance) = if next < 0.25 {
            let (a, r) = smoothstep(next / 0.25);
            (flexion * a, flexion * r / 0.25, false)
        } else if next < 0.52 {
            let (a, r) = smoothstep((next - 0.25) / 0.27);
            (flexion * (1.0 - a), -flexion * r / 0.27, false)
        } else {
            (0.0, 0.0, true)
        };
        // Feedforward of the rod velocity through the pump's flow per eccentricity, with a
        // proportional correction of the angle; the spool sets E (X = -E feeds the right side).
        let v = lever * (wanted_rate + (wanted - angle) / servo);
        let area = if v >= 0.0 { p.cylinder.area_a } else { p.cylinder.area_b };
        let e = v * area / flow_per_e;
        let e_max = p.carriage.e_max;
        m.inputs.spool_position = if stance { -0.95 * e_max } else { (-e).clamp(-e_max, e_max) };
        m.inputs.storage_active = stance;
        m.inputs.load_position = lever * (angle - centre);
        m.inputs.load_velocity = lever * rate;
        if let Err(err) = m.advance(next) {
            panic!("the advance to t = {next:.3} s failed: {err}");
        }
        let o = m.outputs();
        let torque = lever * o.rod_force - mass * g * reach * angle.sin();
        rate += h * torque / inertia;
        angle += h * rate;
        samples.push(Sample {
            time: next,
            stance,
            p_a: o.cylinder_p_a,
            p_b: o.cylinder_p_b,
            rod_force: o.rod_force,
            accumulator_pressure: o.accumulator_pressure,
        });
    }
    samples
}

#[test]
fn a_host_that_outruns_the_pump_cavitates_a_chamber_without_a_failed_step() {
    let samples = knee_run();
    assert_eq!(samples.len(), 1300, "1.3 s in 1 ms steps");
    let p_atm = knee_actuator().fluid.atmospheric_pressure;
    // The cavitation law keeps both chambers at or above vacuum, and the rod's force finite.
    for s in &samples {
        assert!(s.p_a + p_atm >= 0.0 && s.p_b + p_atm >= 0.0, "t = {:.3}: {} {}", s.time, s.p_a, s.p_b);
        assert!(s.rod_force.is_finite() && s.rod_force.abs() < 1e3, "t = {:.3}: {} N", s.time, s.rod_force);
    }
    // The run does cavitate in swing: the chamber the host pulls open falls within 100 Pa of
    // vacuum (where the pressure form fails), and the fed chamber carries kilopascals to bars.
    let swing: Vec<&Sample> = samples.iter().filter(|s| !s.stance).collect();
    let deepest = swing.iter().map(|s| (s.p_a + p_atm).min(s.p_b + p_atm)).fold(f64::INFINITY, f64::min);
    assert!(deepest < 100.0, "deepest absolute pressure {deepest} Pa");
    // Sustained: the swing spends 192 of its 519 ms within 1 kPa of vacuum. The floor of 50
    // asks for tens of steps through the cavitation law (the pressure form failed at its
    // first), not for that duration, which the host's trajectory sets.
    let cavitating = swing.iter().filter(|s| (s.p_a + p_atm).min(s.p_b + p_atm) < 1e3).count();
    assert!(cavitating > 50, "{cavitating} ms within 1 kPa of vacuum");
    assert!(swing.iter().any(|s| s.p_a > 20e5), "the flexion is driven by chamber A");
    // Rp gives the swing its fluid and takes the stance's: its pressure falls over the swing
    // and rises over the stance.
    let rp = |t: f64| samples.iter().find(|s| (s.time - t).abs() < 1e-9).unwrap().accumulator_pressure;
    let (start, end_of_swing, end) = (rp(0.001), rp(0.52), rp(1.3));
    assert!(end_of_swing < start - 1e5, "swing: {start:.4e} -> {end_of_swing:.4e} Pa");
    assert!(end > end_of_swing + 5e5, "stance: {end_of_swing:.4e} -> {end:.4e} Pa");
    let stance: Vec<&Sample> = samples.iter().filter(|s| s.stance).collect();
    assert!(stance.windows(2).all(|w| w[1].accumulator_pressure >= w[0].accumulator_pressure));
}

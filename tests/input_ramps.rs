//! Inputs that ramp over a communication step (`Inputs::spool_rate`, what
//! fmi2SetRealInputDerivatives sets): a command sampled every millisecond and followed as
//! ramps tracks the continuous command far better than the same samples held.

use ieha::model::{Ieha, Parameters};
use std::f64::consts::TAU;

const FREQUENCY: f64 = 20.0; // Hz: one period in 50 ms
const SAMPLE: f64 = 1e-3;

/// The spool driven by X(t) = A sin(w t), A = 0.8 Emax, for one period, communicating every
/// `step` (a divisor of 1 ms); over each step X holds its value at the step's start, or
/// (`ramped`) runs along the secant to its value at the step's end. E every 1 ms.
fn run(step: f64, ramped: bool) -> (Vec<f64>, f64) {
    let mut model = Ieha::new(Parameters::table_2_1(), 0.0);
    let amplitude = 0.8 * model.params.carriage.e_max;
    let command = |t: f64| amplitude * (TAU * FREQUENCY * t).sin();
    let per_sample = (SAMPLE / step).round() as usize;
    let mut e = Vec::new();
    for k in 0..(1.0 / FREQUENCY / step).round() as usize {
        let (t, next) = (k as f64 * step, (k + 1) as f64 * step);
        model.inputs.ramps_at(t);
        model.inputs.spool_position = command(t);
        if ramped {
            model.inputs.spool_rate = (command(next) - command(t)) / step;
        }
        model.advance(next).unwrap();
        if (k + 1) % per_sample == 0 {
            e.push(model.outputs().eccentricity);
        }
    }
    (e, amplitude)
}

#[test]
fn a_ramped_command_tracks_the_continuous_one_better_than_a_held_one() {
    // Reference: the command held over 2 us steps, which lags it by 1 us (A*w*1e-6 = 1.3e-4 A).
    let (reference, amplitude) = run(2e-6, false);
    let worst = |e: &[f64]| e.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / amplitude;
    let held = worst(&run(SAMPLE, false).0);
    let ramped = worst(&run(SAMPLE, true).0);
    println!("largest E error per A: held {held:.2e}, ramped {ramped:.2e}");
    // A held sample is up to h old at the step's end: an error in X of up to A*w*h = 0.13 A
    // (h/2 on average), which E, following X, inherits. The secant's error is at most A*w^2*h^2/8 = 2e-3 A (and
    // the solver's, 1.6e-4 of Emax at its default tolerance).
    assert!(held > 0.02, "held {held:e}: the zero-order hold's lag should show");
    assert!(ramped < 5e-3, "ramped {ramped:e}");
    assert!(ramped < held / 5.0, "ramped {ramped:e} vs held {held:e}");
}

/// Kinematic mode (a multibody host owns the rod): the rod driven along
/// Y(t) = Y0 + B sin(w t) by a host that sets its position and velocity at every step, with
/// the spool steady at -0.5 Emax (the pump feeding chamber A). Over 50 ms, communicating
/// every `step`: the velocity held at the step's mean (the advice for hosts without input
/// derivatives), or (`accelerating`) the velocity at the step's start with the rate to the
/// next one (the derivative of load.velocity). Rod force every 1 ms.
fn kinematic_run(step: f64, accelerating: bool) -> (Vec<f64>, f64) {
    let mut params = Parameters::table_2_1();
    params.load.mode = ieha::model::load::LoadMode::Kinematic;
    let y0 = params.cylinder.initial_position;
    let (b, w) = (2e-3, TAU * 5.0);
    let position = |t: f64| y0 + b * (w * t).sin();
    let velocity = |t: f64| b * w * (w * t).cos();
    params.cylinder.initial_position = position(0.0);
    let mut model = Ieha::new(params, 0.0);
    model.inputs.spool_position = -0.5 * model.params.carriage.e_max;
    let per_sample = (SAMPLE / step).round() as usize;
    let mut force = Vec::new();
    for k in 0..(0.05 / step).round() as usize {
        let (t, next) = (k as f64 * step, (k + 1) as f64 * step);
        model.inputs.ramps_at(t);
        model.inputs.load_position = position(t);
        if accelerating {
            model.inputs.load_velocity = velocity(t);
            model.inputs.load_acceleration = (velocity(next) - velocity(t)) / step;
        } else {
            model.inputs.load_velocity = (position(next) - position(t)) / step;
        }
        model.advance(next).unwrap();
        if (k + 1) % per_sample == 0 {
            force.push(model.outputs().rod_force);
        }
    }
    let span =
        force.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b)) - force.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    (force, span)
}

#[test]
fn a_kinematic_host_that_gives_the_acceleration_gets_the_rod_force_closer() {
    let (reference, span) = kinematic_run(2e-6, false);
    let worst = |f: &[f64]| f.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / span;
    let (held, _) = kinematic_run(SAMPLE, false);
    let (accelerating, _) = kinematic_run(SAMPLE, true);
    let (held, accelerating) = (worst(&held), worst(&accelerating));
    println!(
        "largest rod force error per span ({span:.3e} N): mean velocity held {held:.2e}, accelerating {accelerating:.2e}"
    );
    // The held mean velocity jumps by up to B*w^2*h = 2 mm/s at every step (3 % of the peak
    // velocity), and the oil spring between the pump's flow and the rod feels each jump;
    // followed as a ramp the velocity is continuous, and what is left is the solver's error
    // and the secant's (B*w^3*h^2/8 = 8 um/s, 1e-4 of the peak velocity).
    assert!(held > 3e-4, "held {held:e}: the jumps of the velocity should show");
    assert!(accelerating < held / 5.0, "accelerating {accelerating:e} vs held {held:e}");
}

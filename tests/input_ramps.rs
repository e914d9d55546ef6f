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

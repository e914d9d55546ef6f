//! The per-piston pump, checked against the equations: the mean flow 2*N*Sp*E*f (2.9), the
//! ripple frequency the piston phasing implies, the volumetric efficiency of the leak law
//! (3.2) (Fig. 3.4) and the friction balance (Fig. 3.11).

#[path = "common/pump_bench.rs"]
mod pump_bench;

use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};
use pump_bench::PumpBench;

const TAU: f64 = std::f64::consts::TAU;

/// docs/model.md, Fig. 2.21: N = 10, Rp at atmosphere, "a ripple of 6.7 % peak to peak"
/// (tests/README.md).
const FIG_2_21_RIPPLE: f64 = 0.067;

fn pistons(n: u32) -> Parameters {
    let mut p = Parameters::table_2_1();
    p.model.pump = PumpModel::Pistons;
    p.pump.pistons = n;
    // Rp at atmospheric pressure: the low-pressure case of (2.9), and Fig. 2.20's setting.
    p.accumulator.precharge_pressure = 0.0;
    p.accumulator.initial_pressure = 0.0;
    p
}

/// Runs the Fig. 2.9 step X = -0.95*Emax to `settle`, then samples the outputs every `dt`
/// over one revolution (in which the ripple repeats a whole number of times).
fn steady_revolution(p: Parameters, settle: f64, dt: f64) -> (Ieha, Vec<ieha::model::Outputs>) {
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model.advance(settle).unwrap();
    let revolution = TAU / model.params.pump.speed;
    let samples = (revolution / dt).round() as usize;
    let mut out = Vec::with_capacity(samples);
    for k in 1..=samples {
        model.advance(settle + k as f64 * revolution / samples as f64).unwrap();
        out.push(model.outputs());
    }
    (model, out)
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    sum / n as f64
}

#[test]
fn the_mean_flow_at_low_pressure_is_two_n_sp_e_f_and_e_follows_x() {
    let (model, rev) = steady_revolution(pistons(20), 0.04, 2e-5);
    let p = &model.params;
    let e = mean(rev.iter().map(|o| o.eccentricity));
    let flow = mean(rev.iter().map(|o| o.pump_flow));
    let expected = p.pump.flow(e).abs(); // 2*N*Sp*E*f (2.9)
    println!("mean flow {:.4} l/min against 2*N*Sp*E*f = {:.4} l/min", flow * 6e4, expected * 6e4);
    // Leakage (a few tenths of a bar here) and the decompression of the dead volumes take
    // well under 2 %.
    assert!((flow / expected - 1.0).abs() < 0.02, "{flow:e} vs {expected:e}");
    // The rod moves at that flow over ScylA, less the cylinder's own leakage.
    let speed = mean(rev.iter().map(|o| o.rod_velocity));
    assert!((speed * p.cylinder.area_a / flow - 1.0).abs() < 0.02, "{speed} m/s");
    // E still follows X, the pistons' force ripple on the carriage notwithstanding.
    let x = model.inputs.spool_position;
    assert!(rev.iter().all(|o| (o.eccentricity / x - 1.0).abs() < 0.01), "E strays from X");
}

/// The harmonic (a multiple of the shaft frequency) with the largest amplitude in `v`,
/// sampled evenly over one revolution.
fn dominant_harmonic(v: &[f64]) -> usize {
    let n = v.len();
    let m = mean(v.iter().copied());
    let amplitude = |k: usize| {
        let (re, im) = v.iter().enumerate().fold((0.0, 0.0), |(re, im), (i, x)| {
            let phase = TAU * (k * i) as f64 / n as f64;
            (re + (x - m) * phase.cos(), im + (x - m) * phase.sin())
        });
        (re * re + im * im).sqrt()
    };
    (1..n / 2).max_by(|&a, &b| amplitude(a).total_cmp(&amplitude(b))).unwrap()
}

#[test]
fn the_flow_ripple_repeats_n_times_a_revolution_for_even_n_and_2n_for_odd() {
    // Ports switch at theta = 0 and pi. For an even N, pistons i and i + N/2 sit pi apart
    // and switch together: the pattern repeats every 2*pi/N, a ripple at N*f. For an odd N
    // every switching instant belongs to one piston, the deliveries of the two ports
    // interleave and the pattern repeats every pi/N: 2*N*f (the thesis' "10 omega" for its
    // pistons spaced 2*pi/10 apart).
    for (n, harmonic) in [(10, 10), (9, 18)] {
        let (_, rev) = steady_revolution(pistons(n), 0.03, 1e-5);
        let flow: Vec<f64> = rev.iter().map(|o| o.pump_flow).collect();
        assert_eq!(dominant_harmonic(&flow), harmonic, "N = {n}");
        // It is a ripple, not the mean: peak to peak a fraction of the mean.
        let (lo, hi) = flow.iter().fold((f64::MAX, f64::MIN), |(l, h), &q| (l.min(q), h.max(q)));
        let (m, ripple) = (mean(flow.iter().copied()), (hi - lo) / mean(flow.iter().copied()));
        assert!(hi > lo && ripple < 0.5, "N = {n}: ripple {ripple:.3} of the mean");
        // N = 10 is Fig. 2.21, whose ripple docs/model.md quotes, to 5 % of it: the ripple's
        // integration error at N = 10 against SciPy's Radau, 4.1 % (docs/performance.md).
        if n == 10 {
            assert!((ripple / FIG_2_21_RIPPLE - 1.0).abs() < 0.05, "ripple {ripple:.4} (mean {m:e})");
        }
        // And piston 0's pressure swings with its ports, once a revolution.
        let pp: Vec<f64> = rev.iter().map(|o| o.piston_pressure).collect();
        assert_eq!(dominant_harmonic(&pp), 1, "N = {n}");
    }
}

/// Volumetric efficiency and mean friction power of the pump between 0 Pa (the case and
/// intake) and `p_out` (`tests/common/pump_bench.rs`, Fig. 3.4's bench).
fn bench(clearance: f64, pistons: u32, p_out: f64) -> (f64, f64) {
    let mut p = Parameters::table_2_1();
    p.pump.pistons = pistons;
    p.losses.clearance = clearance;
    let r = PumpBench::run(p, p_out, 2000);
    (r.volumetric_efficiency, r.friction_power)
}

#[test]
fn volumetric_efficiency_follows_the_leak_law_of_fig_3_4() {
    let (eta_10, _) = bench(10e-6, 20, 50e5);
    let (eta_8, _) = bench(8e-6, 20, 50e5);
    let (eta_tight, _) = bench(1e-6, 20, 50e5);
    println!(
        "efficiency at 50 bar: {:.1} % (10 um), {:.1} % (8 um), {:.2} % (1 um)",
        eta_10 * 100.0,
        eta_8 * 100.0,
        eta_tight * 100.0
    );
    // Fig. 3.4 at 10 um and 50 bar is the calibration, not a result: fluid.viscosity is
    // derived so that the leak alone takes 20 % there (`pump/leakage.rs`). So this checks
    // the derivation: 80 % less the compression of the chambers' oil (the nearly leak-free
    // 1 um run's loss, which the figure, the leak alone, does not show), within one point
    // (the derivation holds each piston at exactly p_out or 0 over its half revolution).
    let compression = 1.0 - eta_tight;
    assert!((eta_10 - (0.80 - compression)).abs() < 0.01, "{eta_10} (compression {compression})");
    // The prediction: 8 um against the thesis' about 90 % (read off its plot: 3 points).
    assert!((eta_8 - 0.90).abs() < 0.03, "{eta_8}");
    // The leak falls with the cube of the clearance (3.2): what it takes at 10 um and 8 um,
    // over the nearly leak-free 1 um case (which keeps the compression loss), is 1.25^3.
    let ratio = (eta_tight - eta_10) / (eta_tight - eta_8);
    assert!((ratio / 1.25f64.powi(3) - 1.0).abs() < 0.03, "loss ratio {ratio}");
}

#[test]
fn thirty_pistons_at_50_bar_lose_about_20_w_to_friction() {
    // Fig. 3.11 (mu_pr = 0.1): the mean loss of a 30-piston pump at 50 bar is of the order
    // of 20 W; the balance of `pump/friction.rs` gives 20.4 W at Emax. Here it runs inside
    // the model, piston by piston, at the pressures the chambers really have.
    let (_, friction) = bench(10e-6, 30, 50e5);
    println!("30 pistons at 50 bar: {friction:.1} W of friction");
    assert!((friction - 20.0).abs() < 3.0, "{friction} W");
}

#[test]
fn the_per_piston_grid_never_steps_over_a_port_transition() {
    // With the per-piston pump the internal grid is at most 0.25 * port_angle / speed
    // (`Parameters::internal_step`): a quarter of the time an orifice takes to cross the gap
    // between the channels. Without error control (tolerance 0) every grid step is one step,
    // so the recorded step ends lie on that grid, not on the 1 ms of `solver.step`.
    let mut p = pistons(10);
    p.solver.tolerance = 0.0;
    let bound = 0.25 * p.pistons.port_angle / p.pump.speed;
    assert!(bound < 0.5 * p.solver.step, "the bound binds: {bound} s against {} s", p.solver.step);
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model.record_steps(true);
    model.advance(5e-3).unwrap();
    let ends: Vec<f64> = model.take_trail().iter().map(|(t, _)| *t).collect();
    let longest = ends.windows(2).map(|w| w[1] - w[0]).chain([ends[0]]).fold(0.0, f64::max);
    println!("{} steps over 5 ms, the longest {longest:e} s, the bound {bound:e} s", ends.len());
    // Rounding of the grid's times only.
    assert!(longest <= bound * (1.0 + 1e-9), "a step of {longest:e} s, above {bound:e} s");
    assert!(ends.len() as f64 >= 5e-3 / bound - 1.0, "{} steps", ends.len());
}

//! Criterion micro-benchmarks of the pieces a step is made of: one right-hand side, one
//! analytic Jacobian, one SDIRK2 step at steady state, one RK4 step, one 1 ms step of the
//! model (rlib) and one fmi2DoStep and fmi2GetReal through the Rust-level FMI layer
//! (`ieha::fmi2::Instance`, no dlopen).
//!
//!   cargo bench --bench micro                 (criterion's defaults)
//!   cargo xtask bench                         (short measurement times; medians in the table)
//!
//! Under `cargo test` criterion runs each benchmark once (its test mode).

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use ieha::fmi2::Status;
use ieha::model::ieha::state;
use ieha::model::{Ieha, Parameters};
use ieha::solver::{Dirk, OdeSystem, Rk4};
use nalgebra::DMatrix;
use std::hint::black_box;
use std::time::{Duration, Instant};

const COMM: f64 = 1e-3;
/// Steady-state steps run from a saved state, which is restored every this many steps
/// (untimed), so the rod never reaches its end stop however many iterations criterion wants.
const CHUNK: u64 = 200;

fn spool() -> f64 {
    -0.95 * Parameters::table_2_1().carriage.e_max
}

/// The Fig. 2.9 model (Table 2.1, defaults) after `t` seconds of the spool step.
fn model_at(t: f64) -> Ieha {
    let mut m = Ieha::new(Parameters::table_2_1(), 0.0);
    m.inputs.spool_position = spool();
    m.advance(t).expect("the Fig. 2.9 run");
    m
}

fn rhs_and_jacobian(c: &mut Criterion) {
    // In the transient (0.5 ms after the step): valve open, carriage moving, distributor on.
    let m = model_at(5e-4);
    let d = m.dynamics();
    let x = m.state().to_vec();
    let mut dx = vec![0.0; state::COUNT];
    c.bench_function("rhs (one right-hand side, transient state)", |b| {
        b.iter(|| d.derivatives(black_box(5e-4), black_box(&x), &mut dx))
    });
    let mut j = DMatrix::zeros(state::COUNT, state::COUNT);
    c.bench_function("jacobian (analytic, 8x8, transient state)", |b| {
        b.iter(|| d.jacobian(black_box(5e-4), black_box(&x), &mut j))
    });
}

fn method_steps(c: &mut Criterion) {
    // SDIRK2 at steady state (0.2 s after the step), h = 1 ms, error weights as the
    // integrator forms them (scale times the default tolerance); the Jacobian and LU carried
    // over from step to step as in a run.
    let m = model_at(0.2);
    let d = m.dynamics();
    let x0 = m.state().to_vec();
    let mut weights = vec![0.0; state::COUNT];
    d.scales(&x0, &mut weights);
    weights.iter_mut().for_each(|w| *w *= m.params.solver.tolerance);
    let mut sdirk = Dirk::default();
    let mut x = x0.clone();
    sdirk.step(&d, 0.2, &mut x, COMM, Some(&weights)).expect("warm-up step");
    c.bench_function("sdirk2 step (h = 1 ms, steady state)", |b| {
        b.iter(|| {
            x.copy_from_slice(&x0);
            black_box(sdirk.step(&d, 0.2, &mut x, COMM, Some(&weights)).expect("an SDIRK2 step"))
        })
    });

    // RK4 in the transient at the reference step.
    let m = model_at(5e-4);
    let d = m.dynamics();
    let x0 = m.state().to_vec();
    let mut rk4 = Rk4::default();
    let mut x = x0.clone();
    c.bench_function("rk4 step (h = 2.5e-8 s, transient state)", |b| {
        b.iter(|| {
            x.copy_from_slice(&x0);
            rk4.step(&d, 5e-4, &mut x, 2.5e-8);
            black_box(&x);
        })
    });
}

fn model_and_layer_steps(c: &mut Criterion) {
    // The model's own 1 ms step at steady state (what fmi2DoStep calls).
    let m0 = model_at(0.2);
    c.bench_function("Ieha::advance(1 ms) + outputs() (rlib, steady state)", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut done = 0;
            while done < iters {
                let n = CHUNK.min(iters - done);
                let mut m = m0.clone();
                let t0 = m.time();
                let start = Instant::now();
                for k in 1..=n {
                    m.advance(t0 + k as f64 * COMM).expect("a steady step");
                    black_box(m.outputs());
                }
                total += start.elapsed();
                done += n;
            }
            total
        })
    });

    // The same step through the Rust-level FMI layer: state machine, checks, the model
    // copy kept for a discarded step.
    let mut instance = common::rust_layer_instance("micro").expect("instantiate");
    let vr_spool = ieha::fmu::variables::RealVariable::SpoolPosition.value_reference();
    assert_eq!(instance.set_real(&[vr_spool], &[spool()]), Status::Ok);
    common::initialize(&mut instance, None).expect("initialize");
    for k in 0..200 {
        assert_eq!(instance.do_step(k as f64 * COMM, COMM), Status::Ok);
    }
    let mut saved: ieha::fmi2::ffi::sys::fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(instance.get_fmu_state(&mut saved), Status::Ok);
    c.bench_function("fmi2DoStep(1 ms) via ieha::fmi2::Instance (steady state)", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut done = 0;
            while done < iters {
                let n = CHUNK.min(iters - done);
                assert_eq!(instance.set_fmu_state(saved), Status::Ok);
                let t0 = instance.time();
                let start = Instant::now();
                for k in 0..n {
                    black_box(instance.do_step(t0 + k as f64 * COMM, COMM));
                }
                total += start.elapsed();
                done += n;
            }
            total
        })
    });
    let outputs: Vec<u32> = common::TEN_OUTPUTS
        .iter()
        .map(|name| {
            let variables = <ieha::fmu::IehaFmu as ieha::fmi2::Model>::VARIABLES;
            variables.iter().find(|v| v.name == *name).expect("an output of the IEHA").value_reference
        })
        .collect();
    let mut values = [0.0; 10];
    c.bench_function(
        "fmi2GetReal(10 outputs: rod, carriage, pump flow, cylinder pressures) via ieha::fmi2::Instance",
        |b| b.iter(|| black_box(instance.get_real(black_box(&outputs), &mut values))),
    );
}

criterion_group!(benches, rhs_and_jacobian, method_steps, model_and_layer_steps);
criterion_main!(benches);

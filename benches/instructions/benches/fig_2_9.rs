//! The instructions of the Fig. 2.9 step (X = -0.95 Emax, free 10 kg load, Table 2.1) under
//! callgrind, `Ieha::advance` alone (the instantiation is the setup, not counted): the
//! averaged model over 0.2 s and the per-piston model with 20 pistons over 20 ms, at 1 ms
//! communication points, as `examples/probe.rs` runs them. `cargo xtask bench --instructions`.

use gungraun::prelude::*;
use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};
use std::hint::black_box;

/// The model at t = 0 with the spool stepped; `pistons`: the per-piston pump with that many.
fn fig_2_9(pistons: Option<u32>) -> Ieha {
    let mut params = Parameters::table_2_1();
    if let Some(n) = pistons {
        params.model.pump = PumpModel::Pistons;
        params.pump.pistons = n;
    }
    let mut model = Ieha::new(params, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model
}

/// `points` communication points 1 ms apart.
fn advance(mut model: Ieha, points: u32) -> Ieha {
    for k in 1..=points {
        model.advance(f64::from(k) * 1e-3).expect("the Fig. 2.9 step");
    }
    model
}

#[library_benchmark]
#[bench::step_0_2_s(setup = fig_2_9, args = (None,))]
fn averaged(model: Ieha) -> Ieha {
    black_box(advance(black_box(model), 200))
}

#[library_benchmark]
#[bench::n_20_step_20_ms(setup = fig_2_9, args = (Some(20),))]
fn pistons(model: Ieha) -> Ieha {
    black_box(advance(black_box(model), 20))
}

library_benchmark_group!(name = fig_2_9_step, benchmarks = [averaged, pistons]);
main!(library_benchmark_groups = fig_2_9_step);

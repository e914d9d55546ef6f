//! Solver work of the Fig. 2.9 step of the averaged model (the run of
//! `instruction_probe.rs`), per simulated second: pieces, rejections, Newton iterations,
//! Jacobians, factorisations, right-hand sides. `cargo run --release --example
//! solver_stats_probe 0.5`; deterministic, like instruction counts.
use ieha::model::{Ieha, Parameters};
fn main() {
    let seconds: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.5);
    let mut model = Ieha::new(Parameters::table_2_1(), 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    let n = (seconds / 1e-3).round() as usize;
    let mut first_ms = None;
    for k in 1..=n {
        model.advance(k as f64 * 1e-3).unwrap();
        if k == 1 {
            first_ms = Some(model.solver_stats());
        }
    }
    let s = model.solver_stats();
    println!("rod {:e}", model.outputs().rod_position);
    println!("first ms: {:?}", first_ms);
    println!("total:    {:?}", s);
    let per = |v: u64| v as f64 / seconds;
    println!(
        "per simulated second: pieces {:.0} rejected {:.0} steps {:.0} newton {:.0} rhs {:.0} jacobians {:.0} factorisations {:.0}",
        per(s.pieces),
        per(s.rejected),
        per(s.method.steps),
        per(s.method.newton_iterations),
        per(s.method.rhs_evaluations),
        per(s.method.jacobians),
        per(s.method.factorisations)
    );
}

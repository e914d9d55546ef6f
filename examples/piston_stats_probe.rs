//! Solver work of the per-piston model (N = 20, defaults) on the first 20 ms of the
//! Fig. 2.9 step: deterministic counters, to see a solver change's effect on it without
//! timing. `cargo run --release --example piston_stats_probe`.
use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};
fn main() {
    let mut params = Parameters::table_2_1();
    params.model.pump = PumpModel::Pistons;
    params.pump.pistons = 20;
    let mut m = Ieha::new(params, 0.0);
    m.inputs.spool_position = -0.95 * m.params.carriage.e_max;
    for k in 1..=20 {
        m.advance(k as f64 * 1e-3).unwrap();
    }
    let o = m.outputs();
    println!("rod {:e} p_a {:e}", o.rod_position, o.cylinder_p_a);
    println!("{:?}", m.solver_stats());
}

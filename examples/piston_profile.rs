//! Where the per-piston model's time goes: runs the Fig. 2.9 step with N pistons (default
//! 20) for 50 ms at 1 ms communication points, `repeat` times, and prints the solver's
//! counters per simulated second. For `perf record` or a quick look:
//!   cargo run --release --example piston_profile -- [N] [repeat]

use ieha::model::Ieha;
use ieha::model::Parameters;
use ieha::model::params::PumpModel;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u32 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(20);
    let repeat: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(5);
    let mut params = Parameters::table_2_1();
    params.model.pump = PumpModel::Pistons;
    params.pump.pistons = n;
    let spool = -0.95 * params.carriage.e_max;
    let horizon = 0.05;
    let mut best = f64::INFINITY;
    let mut stats = None;
    for _ in 0..repeat {
        let start = Instant::now();
        let mut m = Ieha::new(params.clone(), 0.0);
        m.inputs.spool_position = spool;
        for k in 1..=50 {
            m.advance(k as f64 * 1e-3).expect("step");
        }
        best = best.min(start.elapsed().as_secs_f64());
        stats = Some(m.solver_stats());
    }
    let s = stats.unwrap();
    let per = |v: u64| v as f64 / horizon;
    println!("N = {n}: {:.3} x real time (best of {repeat})", horizon / best);
    println!(
        "per simulated second: pieces {:.0}, rejected {:.0}, newton iterations {:.0}, rhs {:.0}, jacobians {:.0}, factorisations {:.0}, newton failures {:.0}",
        per(s.pieces),
        per(s.rejected),
        per(s.method.newton_iterations),
        per(s.method.rhs_evaluations),
        per(s.method.jacobians),
        per(s.method.factorisations),
        per(s.method.newton_failures)
    );
}

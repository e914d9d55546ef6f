//! Wall-clock real-time factor of the Fig. 2.9 step of the averaged model at the defaults
//! (0.2 s at 1 ms communication points, instantiation not timed), the fastest and the
//! median of REPEATS runs: `cargo run --release --example rtf_probe -- [REPEATS]`. On a
//! shared machine compare binaries interleaved, as ratios.
use ieha::model::{Ieha, Parameters};
fn main() {
    let repeats: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(100);
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let mut m = Ieha::new(Parameters::table_2_1(), 0.0);
        m.inputs.spool_position = -0.95 * m.params.carriage.e_max;
        let start = std::time::Instant::now();
        for k in 1..=200 {
            m.advance(k as f64 * 1e-3).unwrap();
            std::hint::black_box(m.outputs());
        }
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!("real-time factor: best {:.0}x, median {:.0}x", 0.2 / times[0], 0.2 / times[repeats / 2]);
}

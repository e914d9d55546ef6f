//! Instruction-count probe: the Fig. 2.9 step of the averaged model for
//! SECONDS simulated seconds at 1 ms communication steps. Run under callgrind twice (0 and
//! 0.5 s) and take the difference: the stepping cost without the instantiation. README,
//! "Performance": `cargo build --release --example instruction_probe`, then
//! `valgrind --tool=callgrind target/release/examples/instruction_probe 0.5` (and `0`);
//! copy this file into an older checkout to compare commits. Instruction counts do not
//! depend on the machine's load, unlike times.
use ieha::model::{Ieha, Parameters};
fn main() {
    let seconds: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.5);
    let mut model = Ieha::new(Parameters::table_2_1(), 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    let n = (seconds / 1e-3).round() as usize;
    for k in 1..=n {
        model.advance(k as f64 * 1e-3).unwrap();
    }
    println!("{}", model.outputs().rod_position);
}

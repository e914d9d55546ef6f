//! The Fig. 2.9 step of the averaged model at the defaults against a stored CVODE reference
//! (bench/reference.py's `cvode_fig2.9-table2.1.csv`, rows every 0.1 ms): max |E - E_ref| in
//! % of |X| at the 1 ms points (the first one apart), and the rod position's relative
//! error at 0.2 s, the metrics of `benches/work_precision.rs`. A quick check of a change
//! that alters results: `cargo run --release --example accuracy_probe -- FILE [TOLERANCE]`.
use ieha::model::{Ieha, Parameters};
fn main() {
    let path = std::env::args().nth(1).expect("the CVODE CSV");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (ce, cy) = (col("carriage.eccentricity"), col("rod.position"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let mut params = Parameters::table_2_1();
    if let Some(tolerance) = std::env::args().nth(2) {
        params.solver.tolerance = tolerance.parse().unwrap(); // 0: no error control
    }
    let mut m = Ieha::new(params, 0.0);
    let x = -0.95 * m.params.carriage.e_max;
    m.inputs.spool_position = x;
    let (mut e_max, mut e_first, mut y_end) = (0.0f64, 0.0, 0.0);
    for k in 1..=200 {
        m.advance(k as f64 * 1e-3).unwrap();
        let o = m.outputs();
        let r = &rows[10 * k];
        let e = 100.0 * (o.eccentricity - r[ce]).abs() / x.abs();
        e_max = e_max.max(e);
        if k == 1 {
            e_first = e;
        }
        y_end = (o.rod_position - r[cy]).abs() / r[cy].abs();
    }
    println!(
        "E error {e_max:.3e} % of |X| (at 1 ms: {e_first:.3e} %), rod error at 0.2 s {y_end:.3e}, rod {:e}",
        m.outputs().rod_position
    );
}

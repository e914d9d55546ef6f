//! The per-piston pump keeps its pistons' geometry per (t, E) (`circuit/detailed/geometry.rs`):
//! derived data, not state. A run restored from its saved bytes, or cloned, while the original
//! has moved on (and kept the geometry of later times) goes on bit for bit as the original.

use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};

fn bits(m: &Ieha) -> Vec<u64> {
    m.state().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn a_restored_or_cloned_per_piston_run_goes_on_bit_for_bit() {
    let mut params = Parameters::table_2_1();
    params.model.pump = PumpModel::Pistons;
    params.pump.pistons = 10;
    let mut m = Ieha::new(params, 0.0);
    m.inputs.spool_position = -0.95 * m.params.carriage.e_max;
    for k in 1..=3 {
        m.advance(k as f64 * 1e-3).expect("step");
    }
    let saved = postcard::to_stdvec(&m).expect("serializes");
    let cloned = m.clone();
    let mut original = Vec::new();
    for k in 4..=6 {
        m.advance(k as f64 * 1e-3).expect("step");
        original.push(bits(&m));
    }
    let restored: Ieha = postcard::from_bytes(&saved).expect("deserializes");
    for (what, mut run) in [("restored", restored), ("cloned", cloned)] {
        for (k, expected) in (4..=6).zip(&original) {
            run.advance(k as f64 * 1e-3).expect("step");
            assert!(bits(&run) == *expected, "{what}: the state differs at {k} ms");
        }
    }
}

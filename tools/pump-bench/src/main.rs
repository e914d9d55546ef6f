//! The pump bench of thesis Fig. 3.4 and Fig. 3.11 (`tests/common/pump_bench.rs`): volumetric
//! efficiency and friction loss of the per-piston pump held between 0 Pa and an output
//! pressure, for several clearances, as CSV for `examples/thesis_figures.py`.
//!
//!     cargo run --release -p pump-bench -- target/plots/pump_bench.csv

#[path = "../../../tests/common/pump_bench.rs"]
mod pump_bench;

use ieha::model::Parameters;
use pump_bench::PumpBench;
use std::io::Write;

fn main() -> std::io::Result<()> {
    let path = std::env::args().nth(1).unwrap_or_else(|| "target/plots/pump_bench.csv".into());
    if let Some(dir) = std::path::Path::new(&path).parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut out = std::io::BufWriter::new(std::fs::File::create(&path)?);
    writeln!(out, "pistons,clearance_m,output_pressure_pa,volumetric_efficiency,friction_power_w,leakage_m3s")?;
    for (pistons, clearance) in [(20, 6e-6), (20, 8e-6), (20, 10e-6), (20, 12e-6), (30, 10e-6)] {
        for bar in [1.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0] {
            let mut p = Parameters::table_2_1();
            p.pump.pistons = pistons;
            p.losses.clearance = clearance;
            let r = PumpBench::run(p, bar * 1e5, 1000);
            writeln!(
                out,
                "{pistons},{clearance:e},{:e},{:.6},{:.6},{:e}",
                bar * 1e5,
                r.volumetric_efficiency,
                r.friction_power,
                r.leakage
            )?;
        }
    }
    eprintln!("wrote {path}");
    Ok(())
}

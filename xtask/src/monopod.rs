//! The second FMU of the workspace: fmus/monopod (the hopping monopod of thesis 4.2 on the
//! generic FMI layer), packaged into target/fmu/monopod.fmu by `cargo xtask fmu` (into
//! target/fmu/<triple>/ with `--target`) with the same checks as the IEHA FMU (rust-fmi's
//! parser, the exported symbols, the archive layout here; fmpy's FMI 2.0 XSD once Python is
//! there).

use crate::platform::BuildTarget;
use crate::{Result, package};
use std::path::{Path, PathBuf};

/// Builds for `target`, checks and writes `dir`/monopod.fmu; returns its path.
pub fn fmu(target: &BuildTarget, dir: &Path) -> Result<PathBuf> {
    let (library, out_dir) = package::build_cdylib("monopod-fmu", "monopod", target)?;
    let source = out_dir
        .ok_or("cargo did not report the output directory of monopod-fmu's build.rs")?
        .join("modelDescription.xml");
    let xml = std::fs::read_to_string(&source).map_err(|e| format!("cannot read {}: {e}", source.display()))?;
    let documentation = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>monopod</title></head><body>\
        <h1>Hopping monopod</h1><p>The monopod of thesis section 4.2 (body mass, leg spring in series with the IEHA's \
        rod, massless foot on a unilateral spring-damper ground, a phase-based hop controller), an FMI 2.0 \
        Co-Simulation FMU on the IEHA's generic FMI layer. Couple <code>spring.force</code> to the IEHA's \
        <code>load.force</code>, the IEHA's <code>rod.position</code>, <code>rod.velocity</code> and \
        <code>accumulator.pressure</code> to the inputs of the same names, and <code>spool.position</code>, \
        <code>storage.active</code> back to the IEHA. See <code>examples/monopod.py</code> and \
        <code>examples/monopod/SystemStructure.ssd</code> of the ieha-fmu repository (packed with both FMUs into \
        <code>monopod.ssp</code>); the variables are in \
        modelDescription.xml.</p></body></html>\n";
    let path = dir.join("monopod.fmu");
    package::write_small_fmu(xml, &library, target.platform, documentation, &path)?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(path)
}

//! The hopping-monopod system as a packaged SSP 1.0 archive, target/fmu/monopod.ssp:
//! examples/monopod/SystemStructure.ssd at its root, both FMUs and the parameter files under
//! resources/. The .ssd names every file it needs by its place in the archive; this checks
//! that the archive holds each of them and nothing else.

use crate::{Result, package, root, ssv};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The system description, relative to the workspace root.
pub const SYSTEM: &str = "examples/monopod/SystemStructure.ssd";

/// The archive's resources: (name in the archive, file relative to the workspace root).
fn resources(fmu_dir: &Path) -> Vec<(String, PathBuf)> {
    vec![
        ("resources/ieha.fmu".into(), fmu_dir.join("ieha.fmu")),
        ("resources/monopod.fmu".into(), fmu_dir.join("monopod.fmu")),
        ("resources/monopod_leg.ssv".into(), root().join("presets/monopod_leg.ssv")),
        ("resources/hop_controller.ssv".into(), root().join("examples/monopod/hop_controller.ssv")),
    ]
}

/// Checks that `ssd` references exactly the `resources` (no path outside the archive), and
/// that each parameter file among them is one this crate can read.
fn check(ssd: &str, resources: &[(String, Vec<u8>)]) -> Result<()> {
    let referenced: BTreeSet<String> = ssv::sources(ssd).map_err(|e| format!("{SYSTEM}: {e}"))?.into_iter().collect();
    let packed: BTreeSet<String> = resources.iter().map(|(name, _)| name.clone()).collect();
    if referenced != packed {
        return Err(format!("{SYSTEM} references {referenced:?}, the archive holds {packed:?}"));
    }
    for (name, bytes) in resources.iter().filter(|(name, _)| name.ends_with(".ssv")) {
        let text = std::str::from_utf8(bytes).map_err(|e| format!("{name}: {e}"))?;
        ssv::parameters(text).map_err(|e| format!("{name}: {e}"))?;
    }
    Ok(())
}

/// The archive's bytes: SystemStructure.ssd first, then the resources.
fn archive(ssd: String, resources: Vec<(String, Vec<u8>)>) -> Result<Vec<u8>> {
    check(&ssd, &resources)?;
    let mut entries = vec![("SystemStructure.ssd".to_string(), ssd.into_bytes())];
    entries.extend(resources);
    package::zip_entries(&entries)
}

/// Writes `fmu_dir`/monopod.ssp from the FMUs in `fmu_dir`; returns its path.
pub fn write(fmu_dir: &Path) -> Result<PathBuf> {
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    let ssd = std::fs::read_to_string(root().join(SYSTEM)).map_err(|e| format!("cannot read {SYSTEM}: {e}"))?;
    let resources =
        resources(fmu_dir).into_iter().map(|(name, path)| Ok((name, read(&path)?))).collect::<Result<Vec<_>>>()?;
    let path = fmu_dir.join("monopod.ssp");
    package::write_atomically(&path, &archive(ssd, resources)?)?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::names;

    fn stand_ins() -> Vec<(String, Vec<u8>)> {
        resources(Path::new("target/fmu"))
            .into_iter()
            .map(|(name, path)| {
                let bytes = if name.ends_with(".ssv") { std::fs::read(path).unwrap() } else { b"fmu".to_vec() };
                (name, bytes)
            })
            .collect()
    }

    #[test]
    fn the_system_references_exactly_what_the_archive_holds() {
        let ssd = std::fs::read_to_string(root().join(SYSTEM)).unwrap();
        let bytes = archive(ssd, stand_ins()).unwrap();
        assert_eq!(
            names(&bytes),
            [
                "SystemStructure.ssd",
                "resources/ieha.fmu",
                "resources/monopod.fmu",
                "resources/monopod_leg.ssv",
                "resources/hop_controller.ssv"
            ]
        );
    }

    #[test]
    fn a_reference_outside_the_archive_is_refused() {
        let ssd = std::fs::read_to_string(root().join(SYSTEM)).unwrap();
        let outside = ssd.replace("\"resources/ieha.fmu\"", "\"../../target/fmu/ieha.fmu\"");
        let error = archive(outside, stand_ins()).unwrap_err();
        assert!(error.contains("../../target/fmu/ieha.fmu"), "{error}");
        let mut extra = stand_ins();
        extra.push(("resources/unused.ssv".into(), Vec::new()));
        assert!(archive(ssd, extra).is_err());
    }
}

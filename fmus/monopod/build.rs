//! Reads `modelDescription.xml` beside this crate, the single source of truth for the
//! monopod FMU's variables, checks what the Rust side relies on, and generates:
//! - `$OUT_DIR/model_description.rs`: the GUID, the log categories, the variable table of
//!   the FMI layer (`fmi_export::fmi2`) and one enum per FMI type (`Real`, `Integer`, `Boolean`) whose variants are
//!   the variables of that type, with their value references and start values. src/lib.rs
//!   matches on them exhaustively, so a variable without a binding does not compile.
//! - `$OUT_DIR/modelDescription.xml`: the file to package, GUID and version filled in.
//!
//! The parse, the checks, the GUID (a SHA-256 of the source text, so XML and binary always
//! match) and the generation are the workspace crate `fmu-build`, shared with the IEHA's
//! build.rs, which adds types, units, Model Exchange and documentation; this one only says
//! what this FMU's bindings look like.

use fmu_build::{Bindings, Kind, fail, write};
use std::path::PathBuf;

const SOURCE: &str = "modelDescription.xml";

fn main() {
    println!("cargo:rerun-if-changed={SOURCE}");
    println!("cargo:rerun-if-changed=build.rs");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let (text, md) = fmu_build::load(SOURCE);
    let problems = fmu_build::check(&md);
    if !problems.is_empty() {
        fail(&format!("{SOURCE} is inconsistent:\n  - {}", problems.join("\n  - ")));
    }
    let guid = fmu_build::guid_of(&text);
    let version = std::env::var("CARGO_PKG_VERSION").expect("CARGO_PKG_VERSION");
    write(&out_dir.join("modelDescription.xml"), &fmu_build::resolve(&text, &guid, &version));
    let bindings = Bindings {
        source: SOURCE,
        fmi2: "fmi_export::fmi2",
        kinds: &[Kind::Real, Kind::Integer, Kind::Boolean],
        enum_suffix: "",
        start_values: true,
        extra: "",
    };
    write(&out_dir.join("model_description.rs"), &fmu_build::generate(&md, &guid, &bindings));
}

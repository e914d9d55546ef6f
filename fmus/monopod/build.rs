//! Reads `modelDescription.xml` beside this crate, the single source of truth for the
//! monopod FMU's variables, checks what the Rust side relies on, and generates:
//! - `$OUT_DIR/model_description.rs`: the GUID, the log categories, the variable table of
//!   `ieha::fmi2` and one enum per FMI type (`Real`, `Integer`, `Boolean`) whose variants are
//!   the variables of that type, with their value references and start values. src/lib.rs
//!   matches on them exhaustively, so a variable without a binding does not compile.
//! - `$OUT_DIR/modelDescription.xml`: the file to package, GUID and version filled in.
//!
//! The IEHA's build.rs does the same for a much larger description (types, units, Model
//! Exchange states, documentation); this one is the part a small Co-Simulation FMU needs.
//! The GUID is a SHA-256 of the source text, so XML and binary always match.

use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;

const SOURCE: &str = "modelDescription.xml";

fn main() {
    println!("cargo:rerun-if-changed={SOURCE}");
    println!("cargo:rerun-if-changed=build.rs");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let text = std::fs::read_to_string(SOURCE).unwrap_or_else(|e| fail(&format!("cannot read {SOURCE}: {e}")));
    let text = text.replace("\r\n", "\n");
    let md: ModelDescription =
        quick_xml::de::from_str(&text).unwrap_or_else(|e| fail(&format!("{SOURCE} does not parse: {e}")));
    if !text.contains("guid=\"@GUID@\"") {
        fail("the fmiModelDescription element must carry guid=\"@GUID@\": build.rs fills in the content hash");
    }
    let digest = Sha256::digest(text.as_bytes());
    let h: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    let guid = format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32]);
    let version = std::env::var("CARGO_PKG_VERSION").expect("CARGO_PKG_VERSION");
    let resolved = text.replace("@GUID@", &guid).replace("@VERSION@", &version);
    std::fs::write(out_dir.join("modelDescription.xml"), resolved).expect("write modelDescription.xml");
    std::fs::write(out_dir.join("model_description.rs"), generate(&md, &guid)).expect("write model_description.rs");
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1)
}

#[derive(Deserialize)]
struct ModelDescription {
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Deserialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
}

#[derive(Deserialize)]
struct LogCategories {
    #[serde(rename = "Category", default)]
    categories: Vec<Named>,
}

#[derive(Deserialize)]
struct Named {
    #[serde(rename = "@name")]
    name: String,
}

#[derive(Deserialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<ScalarVariable>,
}

#[derive(Deserialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@causality", default = "local")]
    causality: String,
    #[serde(rename = "@variability", default = "continuous")]
    variability: String,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<Typed>,
    #[serde(rename = "Integer")]
    integer: Option<Typed>,
    #[serde(rename = "Boolean")]
    boolean: Option<Typed>,
}

fn local() -> String {
    "local".into()
}
fn continuous() -> String {
    "continuous".into()
}

#[derive(Deserialize)]
struct Typed {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@min")]
    min: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
}

#[derive(Deserialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Unknowns,
}

#[derive(Deserialize)]
struct Unknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<Unknown>,
}

#[derive(Deserialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
}

impl ScalarVariable {
    fn typed(&self) -> (&'static str, &Typed) {
        match (&self.real, &self.integer, &self.boolean) {
            (Some(t), None, None) => ("Real", t),
            (None, Some(t), None) => ("Integer", t),
            (None, None, Some(t)) => ("Boolean", t),
            _ => fail(&format!("{}: exactly one of Real, Integer, Boolean", self.name)),
        }
    }

    /// `initial` with the defaults of FMI 2.0 table 2.4.
    fn initial(&self) -> Option<&str> {
        if let Some(i) = self.initial.as_deref() {
            return Some(i);
        }
        match (self.causality.as_str(), self.variability.as_str()) {
            ("parameter", _) | (_, "constant") => Some("exact"),
            ("calculatedParameter", _) | ("output", _) | ("local", _) => Some("calculated"),
            _ => None,
        }
    }
}

/// `body.initial_height` -> `BodyInitialHeight`.
fn variant(name: &str) -> String {
    name.split(['.', '_'])
        .map(|part| {
            let mut c = part.chars();
            c.next().map(|f| f.to_ascii_uppercase().to_string() + c.as_str()).unwrap_or_default()
        })
        .collect()
}

fn generate(md: &ModelDescription, guid: &str) -> String {
    let vars = &md.model_variables.variables;
    // What the generated code and the layer rely on.
    let mut seen = BTreeSet::new();
    for v in vars {
        let (kind, typed) = v.typed();
        if !seen.insert((kind, v.value_reference)) {
            fail(&format!("{}: value reference {} reused among {kind} variables", v.name, v.value_reference));
        }
        let needs_start = v.causality == "input" || matches!(v.initial(), Some("exact" | "approx"));
        if needs_start != typed.start.is_some() {
            fail(&format!("{}: a start value is {}", v.name, if needs_start { "required" } else { "not allowed" }));
        }
    }
    let outputs: Vec<usize> =
        vars.iter().enumerate().filter(|(_, v)| v.causality == "output").map(|(i, _)| i + 1).collect();
    let listed: Vec<usize> = md.model_structure.outputs.unknowns.iter().map(|u| u.index).collect();
    if outputs != listed {
        fail(&format!("ModelStructure/Outputs must list every output in order: {outputs:?}, found {listed:?}"));
    }

    let mut out = String::new();
    let w = &mut out;
    writeln!(w, "// @generated by build.rs from {SOURCE}. Do not edit.").unwrap();
    writeln!(w, "use ieha::fmi2::{{Causality, Initial, Kind, Start, Variability, Variable}};").unwrap();
    writeln!(w, "pub const GUID: &str = {guid:?};").unwrap();
    writeln!(w, "pub const MODEL_IDENTIFIER: &str = {:?};", md.co_simulation.model_identifier).unwrap();
    let cats: Vec<String> = md.log_categories.categories.iter().map(|c| format!("{:?}", c.name)).collect();
    writeln!(w, "pub static LOG_CATEGORIES: &[&str] = &[{}];", cats.join(", ")).unwrap();
    writeln!(w, "pub static VARIABLES: [Variable; {}] = [", vars.len()).unwrap();
    for v in vars {
        let (kind, typed) = v.typed();
        let causality = match v.causality.as_str() {
            "parameter" => "Parameter",
            "calculatedParameter" => "CalculatedParameter",
            "input" => "Input",
            "output" => "Output",
            "independent" => "Independent",
            _ => "Local",
        };
        let variability = match v.variability.as_str() {
            "constant" => "Constant",
            "fixed" => "Fixed",
            "tunable" => "Tunable",
            "discrete" => "Discrete",
            _ => "Continuous",
        };
        let initial = match v.initial() {
            Some("exact") => "Exact",
            Some("approx") => "Approx",
            Some("calculated") => "Calculated",
            _ => "None",
        };
        let number = |s: &str| s.parse::<f64>().unwrap_or_else(|_| fail(&format!("{}: '{s}' is not a number", v.name)));
        let start = match (kind, typed.start.as_deref()) {
            (_, None) => "Start::None".to_string(),
            ("Real", Some(s)) => format!("Start::Real({:?})", number(s)),
            ("Integer", Some(s)) => format!("Start::Integer({})", number(s) as i32),
            (_, Some(s)) => format!("Start::Boolean({})", matches!(s, "true" | "1")),
        };
        let bound = |b: &Option<String>| b.as_deref().map_or("None".into(), |s| format!("Some({:?})", number(s)));
        writeln!(
            w,
            "    Variable {{ name: {:?}, value_reference: {}, kind: Kind::{kind}, causality: Causality::{causality}, \
             variability: Variability::{variability}, initial: Initial::{initial}, start: {start}, min: {}, max: {} }},",
            v.name,
            v.value_reference,
            bound(&typed.min),
            bound(&typed.max)
        )
        .unwrap();
    }
    writeln!(w, "];").unwrap();

    // One enum per type: the variables by value reference, with their start values.
    for kind in ["Real", "Integer", "Boolean"] {
        let of_kind: Vec<&ScalarVariable> = vars.iter().filter(|v| v.typed().0 == kind).collect();
        let ty = match kind {
            "Real" => "f64",
            "Integer" => "i32",
            _ => "bool",
        };
        writeln!(w, "/// The {kind} variables of {SOURCE}.").unwrap();
        writeln!(w, "#[derive(Clone, Copy, Debug, PartialEq, Eq)]\npub enum {kind} {{").unwrap();
        for v in &of_kind {
            writeln!(w, "    /// `{}`\n    {},", v.name, variant(&v.name)).unwrap();
        }
        writeln!(w, "}}\n#[allow(dead_code)]\nimpl {kind} {{").unwrap();
        writeln!(w, "    pub fn from_vr(vr: u32) -> Option<Self> {{\n        match vr {{").unwrap();
        for v in &of_kind {
            writeln!(w, "            {} => Some(Self::{}),", v.value_reference, variant(&v.name)).unwrap();
        }
        writeln!(w, "            _ => None,\n        }}\n    }}").unwrap();
        writeln!(w, "    /// The declared start value (the type's zero for variables without one).").unwrap();
        writeln!(w, "    pub fn start(self) -> {ty} {{\n        match self {{").unwrap();
        for v in &of_kind {
            let s = v.typed().1.start.as_deref();
            let value = match (ty, s) {
                ("f64", Some(s)) => format!("{:?}", s.parse::<f64>().unwrap()),
                ("f64", None) => "0.0".into(),
                ("i32", Some(s)) => format!("{}", s.parse::<f64>().unwrap() as i32),
                ("i32", None) => "0".into(),
                (_, Some(s)) => format!("{}", matches!(s, "true" | "1")),
                (_, None) => "false".into(),
            };
            writeln!(w, "            Self::{} => {value},", variant(&v.name)).unwrap();
        }
        writeln!(w, "        }}\n    }}\n}}").unwrap();
    }
    out
}

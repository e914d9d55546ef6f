//! What the build scripts of this workspace's FMUs share (the IEHA's `build.rs` and
//! `fmus/monopod/build.rs`): modelDescription.xml is the single source of truth, and from it
//! a build script
//! - parses it into [`model::ModelDescription`] ([`load`]) and checks what the generated code
//!   and the FMI layer rely on ([`check`]);
//! - derives the GUID from the content ([`guid_of`]: SHA-256 of the source text, so the binary
//!   and the packaged XML always carry the same one) and fills in `@GUID@` and `@VERSION@`
//!   ([`resolve`]);
//! - generates the Rust bindings ([`generate`]): the GUID, the log categories, the variable
//!   table of the FMI layer (`fmi_export::fmi2`) and one enum per FMI type whose variants are
//!   the variables of that type, by value reference. The binding code matches on these enums
//!   exhaustively, so a variable without a binding does not compile;
//! - derives the FMI 3.0 model description from the FMI 2.0 one ([`fmi3`]).
//!
//! Errors end the build script with a message ([`fail`]).

use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::Path;

pub mod fmi3;
pub mod model;

pub use model::{Kind, ModelDescription, ScalarVariable};

/// Ends the build script with `message`.
pub fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    std::process::exit(1)
}

/// Writes a generated file, or fails.
pub fn write(path: &Path, content: &str) {
    std::fs::write(path, content).unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", path.display())));
}

/// Reads and parses `source`; returns its text (line ends normalized to `\n`: the text the
/// GUID hashes) and the parsed description.
pub fn load(source: &str) -> (String, ModelDescription) {
    let text = std::fs::read_to_string(source).unwrap_or_else(|e| fail(&format!("cannot read {source}: {e}")));
    let text = text.replace("\r\n", "\n");
    let md: ModelDescription = quick_xml::de::from_str(&text)
        .unwrap_or_else(|e| fail(&format!("{source} is not a valid model description: {e}")));
    (text, md)
}

/// `{8-4-4-4-12}` hex digits of the SHA-256 of the source text.
pub fn guid_of(text: &str) -> String {
    let d = Sha256::digest(text.as_bytes());
    let h: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

/// The file to package: `@GUID@` and `@VERSION@` filled in. The source must carry
/// `guid="@GUID@"`, since the build fills in the content hash.
pub fn resolve(text: &str, guid: &str, version: &str) -> String {
    if !text.contains("guid=\"@GUID@\"") {
        fail("the fmiModelDescription element must carry guid=\"@GUID@\": build.rs fills in the content hash");
    }
    text.replace("@GUID@", guid).replace("@VERSION@", version)
}

/// The checks the generated code and the FMI layer rely on: one type per variable, value
/// references unique per type, start values exactly where FMI 2.0 requires them, numbers that
/// parse, and ModelStructure/Outputs listing every output. A build script adds its own.
pub fn check(md: &ModelDescription) -> Vec<String> {
    let mut problems = Vec::new();
    let vars = &md.model_variables.variables;
    let mut references = BTreeSet::new();
    for v in vars {
        let (kind, typed) = match v.typed() {
            Ok(t) => t,
            Err(e) => {
                problems.push(e);
                continue;
            }
        };
        if !references.insert((kind, v.value_reference)) {
            problems.push(format!(
                "{}: value reference {} reused among {} variables",
                v.name,
                v.value_reference,
                kind.name()
            ));
        }
        let needs_start = v.causality == "input" || matches!(v.initial(), Some("exact") | Some("approx"));
        if needs_start != typed.start.is_some() {
            problems.push(format!(
                "{}: a start value is {} for causality {} and initial {:?}",
                v.name,
                if needs_start { "required" } else { "not allowed" },
                v.causality,
                v.initial()
            ));
        }
        if kind == Kind::Real {
            for (what, value) in [("start", &typed.start), ("min", &typed.min), ("max", &typed.max)] {
                if let Some(s) = value
                    && s.parse::<f64>().map(|x| !x.is_finite()).unwrap_or(true)
                {
                    problems.push(format!("{}: {what} '{s}' is not a finite number", v.name));
                }
            }
        }
        if kind == Kind::Integer {
            for (what, value) in [("start", &typed.start), ("min", &typed.min), ("max", &typed.max)] {
                if let Some(s) = value
                    && s.parse::<i32>().is_err()
                {
                    problems.push(format!("{}: {what} '{s}' is not an Integer", v.name));
                }
            }
        }
        if let (Some(lo), Some(hi)) = (typed.min.as_deref(), typed.max.as_deref())
            && lo.parse::<f64>().ok() > hi.parse::<f64>().ok()
        {
            problems.push(format!("{}: min above max", v.name));
        }
    }
    // ModelStructure (FMI 2.0 section 2.2.8): 1-based indices into ModelVariables.
    let expected_outputs: Vec<usize> =
        vars.iter().enumerate().filter(|(_, v)| v.causality == "output").map(|(i, _)| i + 1).collect();
    let outputs = md.model_structure.outputs.indices();
    if outputs != expected_outputs {
        problems.push(format!(
            "ModelStructure/Outputs must list every output once, in index order: expected {expected_outputs:?}, found {outputs:?}"
        ));
    }
    problems
}

/// What differs between the FMUs' generated bindings.
pub struct Bindings<'a> {
    /// The source file, named in the `@generated` header.
    pub source: &'a str,
    /// The module path of the FMI layer's variable types (`Causality`, `Initial`, `Kind`,
    /// `Start`, `Variability`, `Variable`).
    pub fmi2: &'a str,
    /// The FMI types that get an enum, in this order; a variable of another type fails the build.
    pub kinds: &'a [Kind],
    /// Appended to the type's name to name its enum: `"Variable"` gives `RealVariable`.
    pub enum_suffix: &'a str,
    /// Each enum also gets `start()`: the declared start value (the type's zero without one).
    pub start_values: bool,
    /// Items of the build script's own, placed after `MODEL_IDENTIFIER`.
    pub extra: &'a str,
}

/// `cylinder.p_a` -> `CylinderPA`, `der(rod.velocity)` -> `DerRodVelocity`.
pub fn variant_name(name: &str) -> String {
    name.split(['.', '_', '(', ')', ','])
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            c.next().map(|f| f.to_ascii_uppercase().to_string() + c.as_str()).unwrap_or_default()
        })
        .collect()
}

fn rust_str(s: &str) -> String {
    format!("{s:?}")
}

/// `$OUT_DIR/model_description.rs` of a [`check`]ed description.
pub fn generate(md: &ModelDescription, guid: &str, b: &Bindings) -> String {
    let vars = &md.model_variables.variables;
    for v in vars {
        let (kind, _) = v.typed().unwrap_or_else(|e| fail(&e));
        if !b.kinds.contains(&kind) {
            fail(&format!("{}: {} variables are not supported by this FMU", v.name, kind.name()));
        }
    }
    let mut out = String::new();
    write_header(&mut out, md, guid, b);
    write_variable_table(&mut out, vars);
    for &kind in b.kinds {
        write_kind_enum(&mut out, vars, kind, b);
    }
    out
}

/// The imports, the GUID, the model identifier, the build script's own items and the log
/// categories.
fn write_header(out: &mut String, md: &ModelDescription, guid: &str, b: &Bindings) {
    writeln!(out, "// @generated by build.rs from {}. Do not edit.", b.source).unwrap();
    writeln!(out, "use {}::{{Causality, Initial, Kind, Start, Variability, Variable}};", b.fmi2).unwrap();
    writeln!(out, "/// Content hash of the model description; checked by fmi2Instantiate.").unwrap();
    writeln!(out, "pub const GUID: &str = {};", rust_str(guid)).unwrap();
    writeln!(out, "pub const MODEL_IDENTIFIER: &str = {};", rust_str(&md.co_simulation.model_identifier)).unwrap();
    out.push_str(b.extra);
    let cats: Vec<String> = md.log_categories.categories.iter().map(|c| rust_str(&c.name)).collect();
    writeln!(out, "pub static LOG_CATEGORIES: &[&str] = &[{}];", cats.join(", ")).unwrap();
}

/// `VARIABLES`: the FMI layer's description of every variable.
fn write_variable_table(out: &mut String, vars: &[ScalarVariable]) {
    writeln!(out, "/// Every variable, in the order of ModelVariables.").unwrap();
    writeln!(out, "pub static VARIABLES: &[Variable] = &[").unwrap();
    for v in vars {
        let (kind, typed) = v.typed().expect("checked");
        let start = start_expression(kind, typed.start.as_deref());
        let bound = |b: &Option<String>| match b {
            Some(s) => {
                format!("Some({:?})", s.parse::<f64>().unwrap_or_else(|_| fail(&format!("{}: bad bound {s}", v.name))))
            }
            None => "None".into(),
        };
        writeln!(
            out,
            "    Variable {{ name: {}, value_reference: {}, kind: Kind::{}, causality: Causality::{}, variability: Variability::{}, initial: {}, start: {start}, min: {}, max: {} }},",
            rust_str(&v.name),
            v.value_reference,
            kind.name(),
            causality_variant(&v.causality),
            variability_variant(&v.variability),
            initial_expression(v.initial()),
            bound(&typed.min),
            bound(&typed.max),
        )
        .unwrap();
    }
    writeln!(out, "];").unwrap();
}

fn causality_variant(causality: &str) -> &'static str {
    match causality {
        "parameter" => "Parameter",
        "calculatedParameter" => "CalculatedParameter",
        "input" => "Input",
        "output" => "Output",
        "independent" => "Independent",
        _ => "Local",
    }
}

fn variability_variant(variability: &str) -> &'static str {
    match variability {
        "constant" => "Constant",
        "fixed" => "Fixed",
        "tunable" => "Tunable",
        "discrete" => "Discrete",
        _ => "Continuous",
    }
}

fn initial_expression(initial: Option<&str>) -> &'static str {
    match initial {
        Some("exact") => "Initial::Exact",
        Some("approx") => "Initial::Approx",
        Some("calculated") => "Initial::Calculated",
        _ => "Initial::None",
    }
}

fn start_expression(kind: Kind, start: Option<&str>) -> String {
    match (kind, start) {
        (_, None) => "Start::None".to_string(),
        (Kind::Real, Some(s)) => format!("Start::Real({:?})", s.parse::<f64>().expect("checked")),
        (Kind::Integer, Some(s)) => format!("Start::Integer({})", s.parse::<i32>().expect("checked")),
        (Kind::Boolean, Some(s)) => format!("Start::Boolean({})", matches!(s, "true" | "1")),
        (Kind::String, Some(s)) => format!("Start::String({})", rust_str(s)),
    }
}

/// The enum of one FMI type: a variant per variable, and its methods `from_value_reference`,
/// `value_reference` and, if asked for, `start`.
fn write_kind_enum(out: &mut String, vars: &[ScalarVariable], kind: Kind, b: &Bindings) {
    let of_kind: Vec<&ScalarVariable> =
        vars.iter().filter(|v| v.typed().map(|(k, _)| k == kind).unwrap_or(false)).collect();
    let enum_name = format!("{}{}", kind.name(), b.enum_suffix);
    writeln!(out, "/// The {} variables; `match` on it to bind every one of them.", kind.name()).unwrap();
    writeln!(out, "#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]").unwrap();
    writeln!(out, "pub enum {enum_name} {{").unwrap();
    for v in &of_kind {
        writeln!(out, "    /// {}", v.description.as_deref().unwrap_or("").replace('\n', " ")).unwrap();
        writeln!(out, "    {},", variant_name(&v.name)).unwrap();
    }
    writeln!(out, "}}").unwrap();
    writeln!(out, "impl {enum_name} {{").unwrap();
    write_from_value_reference(out, &of_kind);
    writeln!(out, "    pub const fn value_reference(self) -> u32 {{").unwrap();
    write_match_per_variant(out, &of_kind, &|v| v.value_reference.to_string());
    writeln!(out, "    }}").unwrap();
    if b.start_values && kind != Kind::String {
        let ty = match kind {
            Kind::Real => "f64",
            Kind::Integer => "i32",
            _ => "bool",
        };
        writeln!(out, "    /// The declared start value (the type's zero for variables without one).").unwrap();
        writeln!(out, "    pub fn start(self) -> {ty} {{").unwrap();
        write_match_per_variant(out, &of_kind, &|v| start_value(kind, v));
        writeln!(out, "    }}").unwrap();
    }
    writeln!(out, "}}").unwrap();
}

fn write_from_value_reference(out: &mut String, of_kind: &[&ScalarVariable]) {
    writeln!(out, "    #[inline(always)]").unwrap();
    writeln!(out, "    pub fn from_value_reference(vr: u32) -> Option<Self> {{").unwrap();
    writeln!(out, "        match vr {{").unwrap();
    for v in of_kind {
        writeln!(out, "            {} => Some(Self::{}),", v.value_reference, variant_name(&v.name)).unwrap();
    }
    writeln!(out, "            _ => None,").unwrap();
    writeln!(out, "        }}").unwrap();
    writeln!(out, "    }}").unwrap();
}

/// A method's body: `match self` with one arm per variant, `value` its expression.
fn write_match_per_variant(out: &mut String, of_kind: &[&ScalarVariable], value: &dyn Fn(&ScalarVariable) -> String) {
    if of_kind.is_empty() {
        writeln!(out, "        match self {{}}").unwrap();
    } else {
        writeln!(out, "        match self {{").unwrap();
        for v in of_kind {
            writeln!(out, "            Self::{} => {},", variant_name(&v.name), value(v)).unwrap();
        }
        writeln!(out, "        }}").unwrap();
    }
}

/// The declared start value of `v` as a Rust literal of its type, the type's zero without one.
fn start_value(kind: Kind, v: &ScalarVariable) -> String {
    let s = v.typed().expect("checked").1.start.as_deref();
    match (kind, s) {
        (Kind::Real, Some(s)) => format!("{:?}", s.parse::<f64>().expect("checked")),
        (Kind::Real, None) => "0.0".into(),
        (Kind::Integer, Some(s)) => s.parse::<i32>().expect("checked").to_string(),
        (Kind::Integer, None) => "0".into(),
        (_, s) => matches!(s, Some("true" | "1")).to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_the_truncated_sha256_of_the_text() {
        // SHA-256("") = e3b0c442 98fc 1c14 9afb f4c8996fb92427ae41e4649b934ca495991b7852b855
        assert_eq!(guid_of(""), "{e3b0c442-98fc-1c14-9afb-f4c8996fb924}");
    }

    const TINY: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="tiny" guid="@GUID@">
  <CoSimulation modelIdentifier="tiny"/>
  <ModelVariables>
    <ScalarVariable name="gain" valueReference="0" causality="parameter" variability="fixed" description="k"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" description="k u"><Real/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" causality="parameter" variability="fixed" description="m"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    fn parse(text: &str) -> ModelDescription {
        quick_xml::de::from_str(text).unwrap()
    }

    #[test]
    fn a_consistent_description_generates_its_bindings() {
        let md = parse(TINY);
        assert!(check(&md).is_empty(), "{:?}", check(&md));
        let b = Bindings {
            source: "tiny.xml",
            fmi2: "fmi_export::fmi2",
            kinds: &[Kind::Real, Kind::Integer, Kind::Boolean],
            enum_suffix: "",
            start_values: true,
            extra: "",
        };
        let code = generate(&md, "{g}", &b);
        for line in [
            "pub const GUID: &str = \"{g}\";",
            "            1 => Some(Self::Y),",
            "            Self::Gain => 2.0,",
            "            Self::Mode => 1,",
            "pub enum Boolean {",
        ] {
            assert!(code.contains(line), "{line} missing in\n{code}");
        }
        assert_eq!(resolve(TINY, "{g}", "1.0").matches("guid=\"{g}\"").count(), 1);
    }

    #[test]
    fn the_shared_checks_report_what_the_bindings_rely_on() {
        let broken = TINY
            .replace(r#"valueReference="1" causality="output""#, r#"valueReference="0" causality="output""#)
            .replace(r#"<Integer start="1"/>"#, "<Integer/>")
            .replace(r#"<Unknown index="2"/>"#, "");
        let problems = check(&parse(&broken)).join("\n");
        assert!(problems.contains("y: value reference 0 reused among Real variables"), "{problems}");
        assert!(problems.contains("mode: a start value is required"), "{problems}");
        assert!(problems.contains("ModelStructure/Outputs must list every output"), "{problems}");
    }

    #[test]
    fn variant_names() {
        assert_eq!(variant_name("cylinder.p_a"), "CylinderPA");
        assert_eq!(variant_name("der(rod.velocity)"), "DerRodVelocity");
        assert_eq!(variant_name("body.initial_height"), "BodyInitialHeight");
    }
}

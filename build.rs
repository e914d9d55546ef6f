//! Reads `modelDescription/modelDescription.xml`, the single source of truth for the FMU's
//! variables, checks it, and generates:
//! - `$OUT_DIR/model_description.rs`: the GUID, the log categories, the variable table and
//!   one enum per FMI type whose variants are the variables of that type. The binding code
//!   matches on these enums exhaustively, so a variable without a binding, or a binding
//!   without a variable, does not compile.
//! - `$OUT_DIR/modelDescription.xml`: the file to package, with GUID and version filled in.
//! - `$OUT_DIR/variables.md` and `$OUT_DIR/index.html`: the README's variable table and the
//!   documentation page (the template modelDescription/documentation.html, filled in).
//!
//! The GUID is derived from the content (SHA-256 of the source file), so the binary and the
//! packaged XML always carry the same one, and any change of the interface changes it.
//! The parse, the GUID and the bindings are the workspace crate `fmu-build`, shared with
//! fmus/monopod; what is the IEHA's own (units and types, Model Exchange, the documentation)
//! is here.

use fmu_build::fmi3::{Array, Fmi3Only, Length};
use fmu_build::model::{ModelDescription, ScalarVariable, SimpleType};
use fmu_build::{Bindings, Kind, fail, guid_of, write};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::PathBuf;

const SOURCE: &str = "modelDescription/modelDescription.xml";
/// The page whose equation table (between the `equations` markers) the documentation page
/// shows too.
const EQUATIONS: &str = "docs/model.md";
/// The documentation page, with `{{key}}` placeholders for what the build fills in.
const DOCUMENTATION: &str = "modelDescription/documentation.html";
/// What only the FMI 3.0 description declares (every other variable is in both FMUs).
/// The event indicators: the variable each one is, in the model's order (FMI 2.0 counts them,
/// FMI 3.0 names them); the ideal distributor switches where E changes sign.
const EVENT_INDICATORS: [&str; 1] = ["carriage.eccentricity"];
/// The number of pistons sizes the piston arrays: structural in FMI 3.0.
const STRUCTURAL: [&str; 1] = ["pump.pistons"];
/// Every piston's chamber pressure, and the states of the detailed forms, which FMI 3.0's Model
/// Exchange integrates after FMI 2.0's (held at 0, with rate 0, where the configuration lacks them).
const ARRAYS: [Array; 7] = [
    Array {
        name: "pump.piston_pressures",
        value_reference: 53,
        length: Length::Structural("pump.pistons"),
        causality: "output",
        declared_type: Some("Pressure"),
        derivative_of: None,
        description: "Chamber pressure of every piston, piston i at theta_i = omega t + 2 pi i / N (per-piston pump: its \
                      chamber; averaged pump: the side its port opens to, A while sin(theta_i) > 0); FMI 3.0 only",
    },
    Array {
        name: "distributor.motion",
        value_reference: 54,
        length: Length::Fixed(2),
        causality: "local",
        declared_type: None,
        derivative_of: None,
        description: "Dynamic distributor (model.distributor = 1, 2): the displacement of its moving part from centre \
                      (rad for the rotary butterfly, m for the linear spool) and its rate (2.23)-(2.24); 0 with the \
                      ideal distributor. Model Exchange states; FMI 3.0 only",
    },
    Array {
        name: "der(distributor.motion)",
        value_reference: 55,
        length: Length::Fixed(2),
        causality: "local",
        declared_type: None,
        derivative_of: Some("distributor.motion"),
        description: "Time derivatives of distributor.motion: its rate and its acceleration; FMI 3.0 only",
    },
    Array {
        name: "pump.line_contents",
        value_reference: 56,
        length: Length::Fixed(2),
        causality: "local",
        declared_type: Some("Volume"),
        derivative_of: None,
        description: "Liquid the pump lines muPA and muPB hold beyond what their volumes hold at atmospheric \
                      pressure, as volumes at atmospheric density (detailed models: model.pump = 1 or \
                      model.distributor = 1, 2; 0 otherwise). Model Exchange states; FMI 3.0 only",
    },
    Array {
        name: "der(pump.line_contents)",
        value_reference: 57,
        length: Length::Fixed(2),
        causality: "local",
        declared_type: Some("VolumeFlowRate"),
        derivative_of: Some("pump.line_contents"),
        description: "Net flow into the pump lines muPA and muPB; FMI 3.0 only",
    },
    Array {
        name: "pump.chamber_contents",
        value_reference: 58,
        length: Length::Structural("pump.pistons"),
        causality: "local",
        declared_type: Some("Volume"),
        derivative_of: None,
        description: "Liquid each piston chamber holds, as a volume at atmospheric density (per-piston pump, \
                      model.pump = 1; 0 with the averaged pump). Model Exchange states; FMI 3.0 only",
    },
    Array {
        name: "der(pump.chamber_contents)",
        value_reference: 59,
        length: Length::Structural("pump.pistons"),
        causality: "local",
        declared_type: Some("VolumeFlowRate"),
        derivative_of: Some("pump.chamber_contents"),
        description: "Net flow into each piston chamber; FMI 3.0 only",
    },
];
/// What a multibody host couples to, readable at every internal step in Intermediate Update
/// Mode: the rod's motion and force, the cylinder's pressures, the carriage and the flow.
const INTERMEDIATE: [&str; 7] =
    ["rod.position", "rod.velocity", "rod.force", "cylinder.p_a", "cylinder.p_b", "carriage.eccentricity", "pump.flow"];
const FMI3_ONLY: Fmi3Only = Fmi3Only {
    event_indicators: &EVENT_INDICATORS,
    structural: &STRUCTURAL,
    arrays: &ARRAYS,
    intermediate: &INTERMEDIATE,
};

fn main() {
    println!("cargo:rerun-if-changed={SOURCE}");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={EQUATIONS}");
    println!("cargo:rerun-if-changed={DOCUMENTATION}");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let (text, md) = fmu_build::load(SOURCE);
    if let Err(problems) = check(&md) {
        fail(&format!("{SOURCE} is inconsistent:\n  - {}", problems.join("\n  - ")));
    }

    let guid = guid_of(&text);
    let version = std::env::var("CARGO_PKG_VERSION").expect("CARGO_PKG_VERSION");
    let resolved = fmu_build::resolve(&text, &guid, &version);
    write(&out_dir.join("modelDescription.xml"), &resolved);
    match fmu_build::fmi3::model_description(&resolved, &md, &FMI3_ONLY) {
        Ok(fmi3) => write(&out_dir.join("modelDescription3.xml"), &fmi3),
        Err(problems) => fail(&format!("{SOURCE} has no FMI 3.0 form:\n  - {}", problems.join("\n  - "))),
    }
    write(&out_dir.join("model_description.rs"), &generate(&md, &guid));
    write(&out_dir.join("variables.md"), &variables_markdown(&md));
    let equations = markdown_html(equation_table(&read(EQUATIONS)));
    let page = documentation_html(&read(DOCUMENTATION), &md, &guid, &version, &equations);
    write(&out_dir.join("index.html"), &page);
    // Lets a cdylib export exactly the FMI functions and nothing else.
    let exports = out_dir.join("exports.map");
    write(&exports, "{\n  global: fmi2*; fmi3*;\n  local: *;\n};\n");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={}", exports.display());
    }
}

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| fail(&format!("cannot read {path}: {e}")))
}

// ---------------------------------------------------------------------------------------------
// Checks: what the FMI 2.0 standard requires and what tools trip on, beyond those of
// `fmu_build::check` (types, value references, start values, numbers, ModelStructure/Outputs).

fn types_by_name(md: &ModelDescription) -> BTreeMap<&str, &SimpleType> {
    md.type_definitions.types.iter().map(|t| (t.name.as_str(), t)).collect()
}

fn check(md: &ModelDescription) -> Result<(), Vec<String>> {
    let mut problems = fmu_build::check(md);
    check_header(md, &mut problems);
    check_units_and_categories(md, &mut problems);
    check_variables(md, &mut problems);
    let states = continuous_states(md);
    check_derivatives(md, &states, &mut problems);
    check_initial_unknowns(md, &states, &mut problems);
    check_dependencies(md, &states, &mut problems);
    if problems.is_empty() { Ok(()) } else { Err(problems) }
}

/// The FMI version and the model identifier, which names the binary and the C symbols' prefix.
fn check_header(md: &ModelDescription, problems: &mut Vec<String>) {
    if md.fmi_version != "2.0" {
        problems.push(format!("fmiVersion must be 2.0, found {}", md.fmi_version));
    }
    let identifier = &md.co_simulation.model_identifier;
    if identifier.is_empty() || !identifier.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        problems.push(format!("modelIdentifier '{identifier}' must be a C identifier"));
    }
}

/// The units the types name are declared; no log category twice.
fn check_units_and_categories(md: &ModelDescription, problems: &mut Vec<String>) {
    let units = unit_names(md);
    for t in &md.type_definitions.types {
        if let Some(u) = t.real.as_ref().and_then(|r| r.unit.as_deref())
            && !units.contains(u)
        {
            problems.push(format!("type {}: unit {u} is not in UnitDefinitions", t.name));
        }
    }
    let mut categories = BTreeSet::new();
    for c in &md.log_categories.categories {
        if !categories.insert(c.name.as_str()) {
            problems.push(format!("log category {} declared twice", c.name));
        }
    }
}

fn unit_names(md: &ModelDescription) -> BTreeSet<&str> {
    md.unit_definitions.units.iter().map(|u| u.name.as_str()).collect()
}

/// Each variable: a unique structured name, a description, a declared type and unit that
/// exist, no `initial` on an input.
fn check_variables(md: &ModelDescription, problems: &mut Vec<String>) {
    let types = types_by_name(md);
    let units = unit_names(md);
    let mut names = BTreeSet::new();
    for v in &md.model_variables.variables {
        if !names.insert(v.name.as_str()) {
            problems.push(format!("{}: name declared twice", v.name));
        }
        // A variable without one type is a problem of fmu_build::check.
        let Ok((_, typed)) = v.typed() else { continue };
        if !is_structured_name(&v.name) {
            problems.push(format!("{}: not a structured name (a.b.c of identifiers)", v.name));
        }
        if v.description.as_deref().unwrap_or("").is_empty() {
            problems.push(format!("{}: every variable needs a description", v.name));
        }
        if let Some(t) = typed.declared_type.as_deref()
            && !types.contains_key(t)
        {
            problems.push(format!("{}: declaredType {t} is not in TypeDefinitions", v.name));
        }
        if let Some(u) = typed.unit.as_deref()
            && !units.contains(u)
        {
            problems.push(format!("{}: unit {u} is not in UnitDefinitions", v.name));
        }
        if v.causality == "input" && v.initial.is_some() {
            problems.push(format!("{}: inputs must not declare initial", v.name));
        }
    }
}

/// `a.b.c` of identifiers, or `der(...)` of such a name.
fn is_structured_name(name: &str) -> bool {
    let plain = name.strip_prefix("der(").and_then(|n| n.strip_suffix(')')).unwrap_or(name);
    plain.split('.').all(|part| {
        part.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    })
}

// ModelStructure (FMI 2.0 section 2.2.8): 1-based indices into ModelVariables.

fn variable_at(vars: &[ScalarVariable], index: usize) -> Option<&ScalarVariable> {
    vars.get(index.wrapping_sub(1))
}

/// The index of the state a variable is the derivative of (Model Exchange).
fn derivative_of(v: &ScalarVariable) -> Option<usize> {
    v.real.as_ref().and_then(|r| r.derivative)
}

/// The continuous states: the variables whose derivatives ModelStructure/Derivatives lists.
fn continuous_states(md: &ModelDescription) -> BTreeSet<usize> {
    let vars = &md.model_variables.variables;
    md.model_structure
        .derivatives
        .indices()
        .iter()
        .filter_map(|&i| variable_at(vars, i).and_then(derivative_of))
        .collect()
}

/// ModelStructure/Derivatives lists every derivative, each of a continuous Real state; Model
/// Exchange is declared exactly when there are states.
fn check_derivatives(md: &ModelDescription, states: &BTreeSet<usize>, problems: &mut Vec<String>) {
    let vars = &md.model_variables.variables;
    let mut with_derivative: Vec<usize> =
        vars.iter().enumerate().filter(|(_, v)| derivative_of(v).is_some()).map(|(i, _)| i + 1).collect();
    let mut derivatives = md.model_structure.derivatives.indices();
    derivatives.sort_unstable();
    with_derivative.sort_unstable();
    if derivatives != with_derivative {
        problems.push(format!(
            "ModelStructure/Derivatives must list every variable with a derivative attribute once: {with_derivative:?} vs {derivatives:?}"
        ));
    }
    for &i in &with_derivative {
        let state = variable_at(vars, i).and_then(derivative_of).and_then(|s| variable_at(vars, s));
        if !state.is_some_and(|s| s.real.is_some() && s.variability == "continuous") {
            problems.push(format!(
                "{}: its derivative attribute does not name a continuous Real variable",
                vars[i - 1].name
            ));
        }
        // FMI 2.0 allows either order; OMSimulator's SSP importer needs the state first.
        if variable_at(vars, i).and_then(derivative_of).is_some_and(|s| s >= i) {
            problems.push(format!("{}: a derivative must be declared after its state", vars[i - 1].name));
        }
    }
    if md.model_exchange.is_some() == states.is_empty() {
        problems.push(
            "a ModelExchange element needs continuous states, and continuous states a ModelExchange element".into(),
        );
    }
    // Importers scale their absolute tolerances by the states' nominals (1 when undeclared).
    for &s in states {
        let nominal = variable_at(vars, s).and_then(state_nominal);
        if !nominal.is_some_and(|n| n.is_finite() && n > 0.0) {
            problems.push(format!("{}: a continuous state needs a positive nominal", vars[s - 1].name));
        }
    }
}

/// The `nominal` of a Real variable.
fn state_nominal(v: &ScalarVariable) -> Option<f64> {
    v.real.as_ref()?.nominal.as_deref()?.parse().ok()
}

/// ModelStructure/InitialUnknowns: the calculated outputs and states, the derivatives and the
/// calculated parameters, in index order.
fn check_initial_unknowns(md: &ModelDescription, states: &BTreeSet<usize>, problems: &mut Vec<String>) {
    let expected_initial: Vec<usize> = md
        .model_variables
        .variables
        .iter()
        .enumerate()
        .filter(|(i, v)| {
            let calculated = matches!(v.initial(), Some("approx") | Some("calculated"));
            (v.causality == "output" && calculated)
                || v.causality == "calculatedParameter"
                || (states.contains(&(i + 1)) && calculated)
                || derivative_of(v).is_some()
        })
        .map(|(i, _)| i + 1)
        .collect();
    if md.model_structure.initial_unknowns.indices() != expected_initial {
        problems.push(format!(
            "ModelStructure/InitialUnknowns must list the calculated outputs, states, derivatives and parameters in index order: expected {expected_initial:?}, found {:?}",
            md.model_structure.initial_unknowns.indices()
        ));
    }
}

/// Each unknown is a variable and depends only on what FMI 2.0 allows: inputs and states, or
/// for the initial unknowns inputs and exact parameters.
fn check_dependencies(md: &ModelDescription, states: &BTreeSet<usize>, problems: &mut Vec<String>) {
    let vars = &md.model_variables.variables;
    for (section, unknowns, may_depend_on) in [
        ("Outputs", &md.model_structure.outputs, "an input or a continuous state"),
        ("Derivatives", &md.model_structure.derivatives, "an input or a continuous state"),
        ("InitialUnknowns", &md.model_structure.initial_unknowns, "an input or an exact parameter"),
    ] {
        for u in &unknowns.unknowns {
            let Some(target) = variable_at(vars, u.index) else {
                problems.push(format!("{section}: index {} is not a variable", u.index));
                continue;
            };
            for d in u.dependencies.as_deref().unwrap_or("").split_whitespace() {
                let index = d.parse::<usize>().ok();
                let ok = index.and_then(|i| variable_at(vars, i)).is_some_and(|dv| {
                    dv.causality == "input"
                        || if section == "InitialUnknowns" {
                            dv.causality == "parameter" && dv.initial() == Some("exact")
                        } else {
                            index.is_some_and(|i| states.contains(&i))
                        }
                });
                if !ok {
                    problems
                        .push(format!("{section}: {} depends on index {d}, which is not {may_depend_on}", target.name));
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Code generation: the shared bindings, with the IEHA's Model Exchange constants.

fn generate(md: &ModelDescription, guid: &str) -> String {
    let vars = &md.model_variables.variables;
    let mut extra = String::new();
    writeln!(extra, "/// Model Exchange is offered beside Co-Simulation.").unwrap();
    writeln!(extra, "pub const MODEL_EXCHANGE: bool = {};", md.model_exchange.is_some()).unwrap();
    writeln!(extra, "pub const EVENT_INDICATORS: usize = {};", md.number_of_event_indicators.unwrap_or(0)).unwrap();
    fmi3_constants(md, &mut extra);
    let interpolates = md.co_simulation.can_interpolate_inputs.as_deref().is_some_and(|v| v == "true" || v == "1");
    writeln!(extra, "/// CoSimulation's canInterpolateInputs: fmi2SetRealInputDerivatives has an effect.").unwrap();
    writeln!(extra, "pub const CAN_INTERPOLATE_INPUTS: bool = {interpolates};").unwrap();
    let max_order = md.co_simulation.max_output_derivative_order.unwrap_or(0);
    writeln!(extra, "/// CoSimulation's maxOutputDerivativeOrder: the orders fmi2GetRealOutputDerivatives gives.")
        .unwrap();
    writeln!(extra, "pub const MAX_OUTPUT_DERIVATIVE_ORDER: i32 = {max_order};").unwrap();
    let flag = |v: &Option<String>| v.as_deref().is_some_and(|v| v == "true" || v == "1");
    let directional = flag(&md.co_simulation.provides_directional_derivative)
        && md.model_exchange.as_ref().is_none_or(|me| flag(&me.provides_directional_derivative));
    writeln!(extra, "/// providesDirectionalDerivative, in both interfaces.").unwrap();
    writeln!(extra, "pub const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = {directional};").unwrap();
    let derivatives: Vec<u32> = md
        .model_structure
        .derivatives
        .unknowns
        .iter()
        .filter_map(|u| vars.get(u.index - 1))
        .map(|v| v.value_reference)
        .collect();
    writeln!(extra, "/// Value references of the states' derivatives, in the order of ModelStructure/Derivatives.")
        .unwrap();
    writeln!(extra, "pub const DERIVATIVE_VALUE_REFERENCES: [u32; {}] = {derivatives:?};", derivatives.len()).unwrap();
    // The continuous states' variables, in the order of ModelStructure/Derivatives.
    let state_variables: Vec<&ScalarVariable> = md
        .model_structure
        .derivatives
        .unknowns
        .iter()
        .filter_map(|u| vars.get(u.index - 1)?.real.as_ref()?.derivative)
        .map(|s| &vars[s - 1])
        .collect();
    let states: Vec<u32> = state_variables.iter().map(|v| v.value_reference).collect();
    writeln!(extra, "/// Value references of the continuous states, in the order of ModelStructure/Derivatives.")
        .unwrap();
    writeln!(extra, "pub const STATE_VALUE_REFERENCES: [u32; {}] = {states:?};", states.len()).unwrap();
    let nominals: Vec<f64> = state_variables.iter().map(|v| state_nominal(v).unwrap_or(1.0)).collect();
    writeln!(extra, "/// The states' nominals, as modelDescription.xml declares them, in the same order.").unwrap();
    writeln!(extra, "pub const STATE_NOMINALS: [f64; {}] = {nominals:?};", nominals.len()).unwrap();
    writeln!(extra, "pub const CONTINUOUS_STATES: usize = {};", states.len()).unwrap();
    fmi3_state_lists(&states, &derivatives, &mut extra);
    extra.push_str(&name_macros(md));
    let bindings = Bindings {
        source: SOURCE,
        fmi2: "fmi_export::fmi2",
        kinds: &[Kind::Real, Kind::Integer, Kind::Boolean, Kind::String],
        enum_suffix: "Variable",
        start_values: false,
        extra: &extra,
    };
    fmu_build::generate(md, guid, &bindings)
}

/// The constants of what only the FMI 3.0 description declares: the event indicators'
/// variables, the structural parameters and the arrays.
fn fmi3_constants(md: &ModelDescription, extra: &mut String) {
    let vars = &md.model_variables.variables;
    let indicators: Vec<u32> = EVENT_INDICATORS
        .iter()
        .filter_map(|name| vars.iter().find(|v| v.name == *name))
        .map(|v| v.value_reference)
        .collect();
    writeln!(extra, "/// The variables the event indicators are (build.rs' EVENT_INDICATORS), by value reference.")
        .unwrap();
    writeln!(extra, "pub const EVENT_INDICATOR_VALUE_REFERENCES: [u32; {}] = {indicators:?};", indicators.len())
        .unwrap();
    let reference = |name: &str| vars.iter().find(|v| v.name == name).map_or(u32::MAX, |v| v.value_reference);
    let structural: Vec<u32> = STRUCTURAL.iter().map(|n| reference(n)).collect();
    writeln!(extra, "/// FMI 3.0's structural parameters (UInt64 there), by value reference.").unwrap();
    writeln!(extra, "pub const STRUCTURAL_VALUE_REFERENCES: [u32; {}] = {structural:?};", structural.len()).unwrap();
    let intermediate: Vec<u32> = INTERMEDIATE.iter().map(|n| reference(n)).collect();
    writeln!(extra, "/// FMI 3.0's variables of Intermediate Update Mode, by value reference.").unwrap();
    writeln!(extra, "pub const INTERMEDIATE_VALUE_REFERENCES: [u32; {}] = {intermediate:?};", intermediate.len())
        .unwrap();
    writeln!(extra, "/// FMI 3.0's arrays.").unwrap();
    writeln!(extra, "pub const ARRAYS: [fmi_export::fmi3::ArrayVariable; {}] = [", ARRAYS.len()).unwrap();
    for a in &ARRAYS {
        let length = match a.length {
            Length::Structural(p) => format!("Structural({})", reference(p)),
            Length::Fixed(n) => format!("Fixed({n})"),
        };
        writeln!(
            extra,
            "    fmi_export::fmi3::ArrayVariable {{ name: {:?}, value_reference: {}, length: \
             fmi_export::fmi3::ArrayLength::{length} }},",
            a.name, a.value_reference
        )
        .unwrap();
    }
    writeln!(extra, "];").unwrap();
}

/// FMI 3.0's state and derivative lists: FMI 2.0's (`states`, `derivatives`), then the state
/// arrays in the order of their derivatives in ARRAYS.
fn fmi3_state_lists(states: &[u32], derivatives: &[u32], extra: &mut String) {
    let reference = |name: &str| ARRAYS.iter().find(|a| a.name == name).map_or(u32::MAX, |a| a.value_reference);
    let (mut states, mut derivatives) = (states.to_vec(), derivatives.to_vec());
    for a in ARRAYS.iter().filter(|a| a.derivative_of.is_some()) {
        states.push(a.derivative_of.map_or(u32::MAX, reference));
        derivatives.push(a.value_reference);
    }
    writeln!(extra, "/// FMI 3.0: the continuous states' variables (an array: all its elements), in order.").unwrap();
    writeln!(extra, "pub const FMI3_STATE_VALUE_REFERENCES: [u32; {}] = {states:?};", states.len()).unwrap();
    writeln!(extra, "/// FMI 3.0: their derivatives' variables, in the same order.").unwrap();
    writeln!(extra, "pub const FMI3_DERIVATIVE_VALUE_REFERENCES: [u32; {}] = {derivatives:?};", derivatives.len())
        .unwrap();
}

/// What the parameter rows of `src/model/params.rs` are bound through: `real_variable!` and
/// `integer_variable!`, the enum variant of a variable's name (as a pattern or a value; a
/// name the XML does not have fails the build), and `computed_reals!`, the pattern of every
/// Real variable the model computes (outputs and locals), which fmi2SetReal never sets.
fn name_macros(md: &ModelDescription) -> String {
    let vars = &md.model_variables.variables;
    let mut out = String::new();
    for kind in [Kind::Real, Kind::Integer] {
        let (type_name, lower) = (kind.name(), kind.name().to_ascii_lowercase());
        writeln!(out, "/// The {type_name} variable named by a string, as a pattern or a value.").unwrap();
        writeln!(out, "macro_rules! {lower}_variable {{").unwrap();
        for v in vars.iter().filter(|v| v.typed().is_ok_and(|(k, _)| k == kind)) {
            let variant = fmu_build::variant_name(&v.name);
            writeln!(out, "    ({:?}) => {{ $crate::fmu::variables::{type_name}Variable::{variant} }};", v.name)
                .unwrap();
        }
        let missing = format!("modelDescription.xml has no {type_name} variable ");
        writeln!(out, "    ($other:tt) => {{ compile_error!(concat!({missing:?}, $other)) }};").unwrap();
        writeln!(out, "}}\npub(crate) use {lower}_variable;").unwrap();
    }
    let computed: Vec<String> = vars
        .iter()
        .filter(|v| v.real.is_some() && !matches!(v.causality.as_str(), "parameter" | "input"))
        .map(|v| format!("$crate::fmu::variables::RealVariable::{}", fmu_build::variant_name(&v.name)))
        .collect();
    writeln!(out, "/// The Real variables the model computes (outputs and locals), as one pattern.").unwrap();
    writeln!(out, "macro_rules! computed_reals {{\n    () => {{ {} }};\n}}", computed.join(" | ")).unwrap();
    writeln!(out, "pub(crate) use computed_reals;").unwrap();
    out
}

// ---------------------------------------------------------------------------------------------
// Documentation: the variable table, from the same parse as the bindings.

struct Row {
    name: String,
    kind: &'static str,
    causality: String,
    variability: String,
    unit: String,
    start: String,
    range: String,
    description: String,
}

fn rows(md: &ModelDescription) -> Vec<Row> {
    let types = types_by_name(md);
    md.model_variables
        .variables
        .iter()
        .map(|v| {
            let (kind, typed) = v.typed().expect("checked");
            let declared = typed.declared_type.as_deref().and_then(|t| types.get(t)).and_then(|t| t.real.as_ref());
            let unit = typed.unit.clone().or_else(|| declared.and_then(|d| d.unit.clone())).unwrap_or_default();
            let unit = match declared.and_then(|d| d.display_unit.as_deref()) {
                Some(display) if !unit.is_empty() => format!("{unit} ({display})"),
                _ => unit,
            };
            let range = match (typed.min.as_deref(), typed.max.as_deref()) {
                (None, None) => String::new(),
                (lo, hi) => format!("{} .. {}", lo.unwrap_or(""), hi.unwrap_or("")).trim().to_string(),
            };
            Row {
                name: v.name.clone(),
                kind: kind.name(),
                causality: v.causality.clone(),
                variability: v.variability.clone(),
                unit,
                start: typed.start.clone().unwrap_or_default(),
                range,
                description: v.description.clone().unwrap_or_default(),
            }
        })
        .collect()
}

/// A group of the variables page: its heading, a sentence, and which rows belong to it.
type Group = (&'static str, &'static str, fn(&Row) -> bool);

/// The groups of the variables page, in order.
const GROUPS: &[Group] = &[
    ("Inputs", "Set before each step; Real inputs accept first derivatives in Co-Simulation.", |r| {
        r.causality == "input"
    }),
    ("Outputs", "Read after initialization and after each step.", |r| r.causality == "output"),
    (
        "Options",
        "Integer and Boolean parameters that choose a model, a solver or a mode; set before initialization ends.",
        |r| r.causality == "parameter" && r.kind != "Real",
    ),
    ("Parameters", "Real parameters, `fixed`: set before initialization ends. Defaults are Table 2.1.", |r| {
        r.causality == "parameter" && r.kind == "Real"
    }),
    ("Model Exchange derivatives", "The rates of the continuous states, for Model Exchange.", |r| {
        r.causality == "local"
    }),
];

/// docs/variables.md: every variable of the model description, grouped by role (a test keeps
/// the committed page equal to this).
fn variables_markdown(md: &ModelDescription) -> String {
    let rows = rows(md);
    let mut out = String::from(
        "# Variables\n\n<!-- Generated by build.rs from modelDescription/modelDescription.xml: edit the XML, then run \
         `cargo xtask docs`. -->\n\nEvery variable of `modelDescription/modelDescription.xml`, the FMU's interface, \
         generated from it; the FMU's `documentation/index.html` has the same table. Units are SI (the display unit in \
         brackets is for tools); pressures are gauge pressures, relative to the atmospheric reservoir.\n",
    );
    for (heading, sentence, wanted) in GROUPS {
        let group: Vec<&Row> = rows.iter().filter(|r| wanted(r)).collect();
        write!(out, "\n## {heading}\n\n{sentence}\n\n| name | type | unit (display) | start | range | description |\n")
            .unwrap();
        out.push_str("|---|---|---|---|---|---|\n");
        for r in group {
            writeln!(
                out,
                "| `{}` | {} | {} | {} | {} | {} |",
                r.name,
                r.kind,
                r.unit,
                r.start,
                r.range,
                r.description.replace('|', "\\|")
            )
            .unwrap();
        }
    }
    for r in &rows {
        if GROUPS.iter().filter(|(_, _, wanted)| wanted(r)).count() != 1 {
            fail(&format!("docs/variables.md: {} must fit exactly one group of GROUPS", r.name));
        }
    }
    out
}

/// The text between `<!-- equations:begin -->` and `<!-- equations:end -->`.
fn equation_table(page: &str) -> &str {
    let (begin, end) = ("<!-- equations:begin -->", "<!-- equations:end -->");
    page.split_once(begin)
        .and_then(|(_, rest)| rest.split_once(end))
        .map(|(table, _)| table)
        .unwrap_or_else(|| fail(&format!("{EQUATIONS} lacks the {begin} ... {end} block")))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Markdown as HTML, by a CommonMark renderer with GitHub's tables: the FMU's page shows the
/// equation table of docs/model.md as the repository shows it.
fn markdown_html(markdown: &str) -> String {
    let parser = pulldown_cmark::Parser::new_ext(markdown, pulldown_cmark::Options::ENABLE_TABLES);
    let mut html = String::new();
    pulldown_cmark::html::push_html(&mut html, parser);
    html
}

/// The FMU's documentation page: the template [`DOCUMENTATION`] with its placeholders filled in.
fn documentation_html(template: &str, md: &ModelDescription, guid: &str, version: &str, equations: &str) -> String {
    let states = md.model_structure.derivatives.unknowns.len().to_string();
    fill(
        template,
        &[
            ("name", &html_escape(&md.model_name)),
            ("description", &html_escape(md.description.as_deref().unwrap_or(""))),
            ("version", version),
            ("guid", guid),
            ("identifier", &md.co_simulation.model_identifier),
            ("states", &states),
            ("equations", equations),
            ("variable_rows", &variable_rows_html(md)),
        ],
    )
}

/// The rows of the documentation page's variable table.
fn variable_rows_html(md: &ModelDescription) -> String {
    let mut table = String::new();
    for r in rows(md) {
        writeln!(
            table,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            html_escape(&r.name),
            r.kind,
            r.causality,
            r.variability,
            html_escape(&r.unit),
            html_escape(&r.start),
            html_escape(&r.range),
            html_escape(&r.description)
        )
        .unwrap();
    }
    table
}

/// `template` with each `{{key}}` replaced by the value of `key`, in one pass (a value is not
/// searched for placeholders); a placeholder without a value fails the build.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut page = String::new();
    let mut rest = template;
    while let Some((before, after)) = rest.split_once("{{") {
        let (key, after) =
            after.split_once("}}").unwrap_or_else(|| fail(&format!("{DOCUMENTATION}: an unclosed {{{{")));
        let value = values.iter().find(|(k, _)| *k == key).map(|(_, v)| *v);
        page.push_str(before);
        page.push_str(value.unwrap_or_else(|| fail(&format!("{DOCUMENTATION}: no value for {{{{{key}}}}}"))));
        rest = after;
    }
    page.push_str(rest);
    page
}

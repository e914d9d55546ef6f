//! The part of the FMI 2.0 model description schema the builds need: the union of what the
//! FMUs of this workspace use. What an FMU may leave out is optional or defaulted.
//! Not fmi-schema 0.8: its variables' Real and Integer carry no unit, min or max, and it parses start to numbers.

use serde::Deserialize;

#[derive(Deserialize)]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@numberOfEventIndicators")]
    pub number_of_event_indicators: Option<usize>,
    #[serde(rename = "ModelExchange")]
    pub model_exchange: Option<CoSimulation>,
    #[serde(rename = "@description")]
    pub description: Option<String>,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    #[serde(rename = "TypeDefinitions", default)]
    pub type_definitions: TypeDefinitions,
    #[serde(rename = "UnitDefinitions", default)]
    pub unit_definitions: UnitDefinitions,
    #[serde(rename = "LogCategories", default)]
    pub log_categories: LogCategories,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `CoSimulation` or `ModelExchange`.
#[derive(Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// `canInterpolateInputs` (CoSimulation only; the schema's default is false).
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: Option<String>,
    /// `maxOutputDerivativeOrder` (CoSimulation only; the schema's default is 0).
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: Option<u32>,
    /// `providesDirectionalDerivative` (the schema's default is false).
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: Option<String>,
}

#[derive(Deserialize, Default)]
pub struct TypeDefinitions {
    #[serde(rename = "SimpleType", default)]
    pub types: Vec<SimpleType>,
}

#[derive(Deserialize)]
pub struct SimpleType {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "Real")]
    pub real: Option<RealType>,
}

#[derive(Deserialize)]
pub struct RealType {
    #[serde(rename = "@unit")]
    pub unit: Option<String>,
    #[serde(rename = "@displayUnit")]
    pub display_unit: Option<String>,
}

#[derive(Deserialize, Default)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

#[derive(Deserialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
}

#[derive(Deserialize, Default)]
pub struct LogCategories {
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

#[derive(Deserialize)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: String,
}

#[derive(Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

#[derive(Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@causality", default = "local")]
    pub causality: String,
    #[serde(rename = "@variability", default = "continuous")]
    pub variability: String,
    #[serde(rename = "@initial")]
    pub initial: Option<String>,
    #[serde(rename = "@description")]
    pub description: Option<String>,
    #[serde(rename = "Real")]
    pub real: Option<Typed>,
    #[serde(rename = "Integer")]
    pub integer: Option<Typed>,
    #[serde(rename = "Boolean")]
    pub boolean: Option<Typed>,
    #[serde(rename = "String")]
    pub string: Option<Typed>,
    #[serde(rename = "Enumeration")]
    pub enumeration: Option<Typed>,
}

fn local() -> String {
    "local".into()
}
fn continuous() -> String {
    "continuous".into()
}

#[derive(Deserialize)]
pub struct Typed {
    #[serde(rename = "@declaredType")]
    pub declared_type: Option<String>,
    #[serde(rename = "@unit")]
    pub unit: Option<String>,
    #[serde(rename = "@start")]
    pub start: Option<String>,
    #[serde(rename = "@min")]
    pub min: Option<String>,
    #[serde(rename = "@max")]
    pub max: Option<String>,
    /// Index of the state this variable is the derivative of (Model Exchange).
    #[serde(rename = "@derivative")]
    pub derivative: Option<usize>,
    /// Typical magnitude (a Real's `nominal`; importers scale tolerances by it).
    #[serde(rename = "@nominal")]
    pub nominal: Option<String>,
}

#[derive(Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", default)]
    pub outputs: Unknowns,
    #[serde(rename = "Derivatives", default)]
    pub derivatives: Unknowns,
    #[serde(rename = "InitialUnknowns", default)]
    pub initial_unknowns: Unknowns,
}

#[derive(Deserialize, Default)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<UnknownRef>,
}

impl Unknowns {
    /// The listed 1-based indices into ModelVariables, in order.
    pub fn indices(&self) -> Vec<usize> {
        self.unknowns.iter().map(|u| u.index).collect()
    }
}

#[derive(Deserialize)]
pub struct UnknownRef {
    #[serde(rename = "@index")]
    pub index: usize,
    #[serde(rename = "@dependencies")]
    pub dependencies: Option<String>,
}

/// The type of a variable.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
}

impl ScalarVariable {
    /// The variable's type and its element: exactly one of Real, Integer, Boolean, String.
    pub fn typed(&self) -> Result<(Kind, &Typed), String> {
        let all = [
            (Kind::Real, &self.real),
            (Kind::Integer, &self.integer),
            (Kind::Boolean, &self.boolean),
            (Kind::String, &self.string),
        ];
        if self.enumeration.is_some() {
            return Err(format!(
                "{}: Enumeration variables are ignored by libcosim; use an Integer option with min/max",
                self.name
            ));
        }
        let mut found = all.into_iter().filter_map(|(k, t)| t.as_ref().map(|t| (k, t)));
        match (found.next(), found.next()) {
            (Some(one), None) => Ok(one),
            _ => Err(format!("{}: exactly one of Real, Integer, Boolean, String is required", self.name)),
        }
    }

    /// The `initial` attribute, with the defaults of FMI 2.0 table 2.4.
    pub fn initial(&self) -> Option<&str> {
        if let Some(i) = self.initial.as_deref() {
            return Some(i);
        }
        match (self.causality.as_str(), self.variability.as_str()) {
            ("parameter", _) | (_, "constant") => Some("exact"),
            ("calculatedParameter", _) | ("output", _) | ("local", _) => Some("calculated"),
            _ => None, // input, independent
        }
    }
}

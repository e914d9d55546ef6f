//! The FMI 3.0 model description, derived from the FMI 2.0 one: the same variables, units,
//! types, categories and experiment, in FMI 3.0's schema. Value references are unique across
//! types, so each variable keeps its value reference in both FMUs; `time`, which FMI 3.0
//! requires as the independent variable, is the one variable FMI 2.0 does not declare.

use crate::model::{Kind, ModelDescription, ScalarVariable};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::{Reader, Writer};
use std::collections::BTreeMap;

/// The value reference of the independent variable `time`, which only FMI 3.0 declares.
pub const TIME_VALUE_REFERENCE: u32 = 0;

/// The FMI 3.0 name of an FMI 2.0 type element.
fn type_element(kind: Kind) -> &'static str {
    match kind {
        Kind::Real => "Float64",
        Kind::Integer => "Int32",
        Kind::Boolean => "Boolean",
        Kind::String => "String",
    }
}

/// The attributes of FMI 2.0's CoSimulation element that FMI 3.0 keeps, by their FMI 3.0
/// names; the others (input derivatives, asynchronous steps, memory management) are gone.
const CO_SIMULATION_ATTRIBUTES: [(&str, &str); 8] = [
    ("modelIdentifier", "modelIdentifier"),
    ("needsExecutionTool", "needsExecutionTool"),
    ("canHandleVariableCommunicationStepSize", "canHandleVariableCommunicationStepSize"),
    ("canBeInstantiatedOnlyOncePerProcess", "canBeInstantiatedOnlyOncePerProcess"),
    ("canGetAndSetFMUstate", "canGetAndSetFMUState"),
    ("canSerializeFMUstate", "canSerializeFMUState"),
    ("maxOutputDerivativeOrder", "maxOutputDerivativeOrder"),
    ("providesDirectionalDerivative", "providesDirectionalDerivatives"),
];

/// The same for ModelExchange (completedIntegratorStepNotNeeded becomes its negation,
/// needsCompletedIntegratorStep).
const MODEL_EXCHANGE_ATTRIBUTES: [(&str, &str); 6] = [
    ("modelIdentifier", "modelIdentifier"),
    ("needsExecutionTool", "needsExecutionTool"),
    ("canBeInstantiatedOnlyOncePerProcess", "canBeInstantiatedOnlyOncePerProcess"),
    ("canGetAndSetFMUstate", "canGetAndSetFMUState"),
    ("canSerializeFMUstate", "canSerializeFMUState"),
    ("providesDirectionalDerivative", "providesDirectionalDerivatives"),
];

/// What only the FMI 3.0 description says, which the build script states beside the source.
pub struct Fmi3Only<'a> {
    /// The variable each Model Exchange event indicator is, in the model's order: FMI 2.0
    /// only counts them.
    pub event_indicators: &'a [&'a str],
    /// The Integer parameters that are structural in FMI 3.0: UInt64, set in Configuration
    /// Mode, sizing arrays.
    pub structural: &'a [&'a str],
    /// The arrays, which FMI 2.0 cannot declare: outputs, and the states Model Exchange
    /// adds with their derivatives (after FMI 2.0's, in this order).
    pub arrays: &'a [Array<'a>],
    /// The continuous outputs the importer may read in Intermediate Update Mode
    /// (intermediateUpdate="true"); any makes Co-Simulation providesIntermediateUpdate.
    pub intermediate: &'a [&'a str],
}

/// A continuous Float64 array of one dimension.
pub struct Array<'a> {
    pub name: &'a str,
    pub value_reference: u32,
    pub length: Length<'a>,
    /// `output`, or `local` for a state or a derivative.
    pub causality: &'a str,
    pub declared_type: Option<&'a str>,
    /// The state array this one is the time derivative of, element by element.
    pub derivative_of: Option<&'a str>,
    pub description: &'a str,
}

/// The length of an array.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Length<'a> {
    /// The value of a structural parameter.
    Structural(&'a str),
    Fixed(usize),
}

/// The FMI 3.0 modelDescription.xml of the FMI 2.0 one `fmi2` (its GUID filled in, parsed as
/// `md`), with the interfaces it declares and what `only` adds. `Err` lists what FMI 3.0
/// cannot express as the source stands.
pub fn model_description(fmi2: &str, md: &ModelDescription, only: &Fmi3Only) -> Result<String, Vec<String>> {
    let vars = &md.model_variables.variables;
    let mut problems = Vec::new();
    let mut seen = BTreeMap::new();
    for v in vars {
        if v.value_reference == TIME_VALUE_REFERENCE {
            problems.push(format!("{}: value reference {TIME_VALUE_REFERENCE} is FMI 3.0's time", v.name));
        }
        if let Some(other) = seen.insert(v.value_reference, &v.name) {
            problems.push(format!(
                "{}: value reference {} also belongs to {other}; FMI 3.0 needs them unique across types",
                v.name, v.value_reference
            ));
        }
    }
    problems.extend(array_problems(only, &seen));
    let mut structural = BTreeMap::new();
    for name in only.structural {
        match vars.iter().find(|v| v.name == *name) {
            Some(v) if v.integer.is_some() && v.causality == "parameter" && v.variability == "fixed" => {
                // FMI 3.0: every array starts with a positive length.
                let positive = v
                    .integer
                    .as_ref()
                    .and_then(|i| i.min.as_deref())
                    .is_some_and(|m| m.parse::<i64>().is_ok_and(|m| m >= 1));
                if !positive {
                    problems.push(format!("structural parameter {name}: needs a min of at least 1"));
                }
                structural.insert(v.name.clone(), v.value_reference);
            }
            _ => problems.push(format!("structural parameter {name}: not a fixed Integer parameter")),
        }
    }
    for name in only.intermediate {
        if !vars.iter().any(|v| v.name == *name && v.causality == "output" && v.variability == "continuous") {
            problems.push(format!("intermediate variable {name}: not a continuous output"));
        }
    }
    let mut indicators = Vec::new();
    for name in only.event_indicators {
        match vars.iter().find(|v| v.name == *name) {
            Some(v) if v.real.is_some() && v.variability == "continuous" => indicators.push(v.value_reference),
            _ => problems.push(format!("event indicator {name}: not a continuous Real variable")),
        }
    }
    let declared = md.number_of_event_indicators.unwrap_or(0);
    if md.model_exchange.is_some() && indicators.len() != declared {
        problems.push(format!(
            "{} event indicators named for FMI 3.0, numberOfEventIndicators is {declared}",
            indicators.len()
        ));
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    let arrays = only.arrays.iter().collect();
    let translation = Translation {
        vars,
        indicators,
        model_exchange: md.model_exchange.is_some(),
        structural,
        arrays,
        intermediate: only.intermediate,
    };
    translation.run(fmi2).map_err(|e| vec![e])
}

/// What is wrong with the arrays `only` declares, given the value references taken (`seen`).
fn array_problems(only: &Fmi3Only, seen: &BTreeMap<u32, &String>) -> Vec<String> {
    let mut problems = Vec::new();
    for a in only.arrays {
        if a.value_reference == TIME_VALUE_REFERENCE || seen.contains_key(&a.value_reference) {
            problems.push(format!("{}: value reference {} is taken", a.name, a.value_reference));
        }
        if let Length::Structural(d) = a.length
            && !only.structural.contains(&d)
        {
            problems.push(format!("{}: its dimension {d} is not a structural parameter", a.name));
        }
        if !matches!(a.causality, "output" | "local") {
            problems.push(format!("{}: causality {} (an array is an output or a local)", a.name, a.causality));
        }
        if let Some(state) = a.derivative_of {
            match only.arrays.iter().find(|s| s.name == state) {
                Some(s) if s.length == a.length && s.derivative_of.is_none() => {}
                _ => problems.push(format!("{}: {state} is no state array of its length", a.name)),
            }
        }
    }
    problems
}

/// What the translation needs of the whole document.
struct Translation<'a> {
    vars: &'a [ScalarVariable],
    /// The value references of the event indicators' variables.
    indicators: Vec<u32>,
    /// Whether the FMU declares Model Exchange: then the states and derivatives are initial
    /// unknowns and the derivatives listed; Co-Simulation alone lists neither.
    model_exchange: bool,
    /// The structural parameters, by name, with their value references.
    structural: BTreeMap<String, u32>,
    /// The arrays FMI 3.0 adds.
    arrays: Vec<&'a Array<'a>>,
    /// The variables of Intermediate Update Mode, by name.
    intermediate: &'a [&'a str],
}

/// Where the translation is in the source document.
#[derive(Default)]
struct Place {
    /// Inside TypeDefinitions/SimpleType: its name, until its type element gives the rest.
    simple_type: Option<String>,
    /// Inside ModelVariables/ScalarVariable: its attributes, until its type element.
    variable: Option<Vec<(String, String)>>,
    /// Inside ModelStructure: the FMI 3.0 element its Unknowns become.
    unknowns: Option<&'static str>,
}

type Attributes = Vec<(String, String)>;

fn attributes(e: &BytesStart) -> Result<Attributes, String> {
    e.attributes()
        .map(|a| {
            let a = a.map_err(|e| e.to_string())?;
            let value = a.normalized_value(quick_xml::XmlVersion::Implicit1_0).map_err(|e| e.to_string())?.into_owned();
            Ok((a.key.as_ref().to_owned(), value))
        })
        .collect()
}

fn start_of(name: &str, attrs: &[(String, String)], empty: bool) -> Event<'static> {
    let mut e = BytesStart::new(name.to_owned());
    for (k, v) in attrs {
        e.push_attribute((k.as_str(), v.as_str()));
    }
    if empty { Event::Empty(e) } else { Event::Start(e) }
}

fn owned(pairs: &[(&str, &str)]) -> Attributes {
    pairs.iter().map(|&(k, v)| (k.to_owned(), v.to_owned())).collect()
}

fn kind_of(element: &str) -> Kind {
    match element {
        "Real" => Kind::Real,
        "Integer" => Kind::Integer,
        "Boolean" => Kind::Boolean,
        _ => Kind::String,
    }
}

impl Translation<'_> {
    /// Translates the events of the FMI 2.0 document.
    fn run(&self, fmi2: &str) -> Result<String, String> {
        let mut reader = Reader::from_str(fmi2);
        reader.config_mut().trim_text(true);
        let mut out = Writer::new_with_indent(Vec::new(), b' ', 2);
        let mut place = Place::default();
        out.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None))).map_err(|e| e.to_string())?;
        loop {
            let events =
                match reader.read_event().map_err(|e| format!("the FMI 2.0 description does not parse: {e}"))? {
                    Event::Eof => break,
                    Event::Decl(_) | Event::Comment(_) | Event::Text(_) => vec![],
                    Event::Start(e) => self.element(&e, false, &mut place)?,
                    Event::Empty(e) => self.element(&e, true, &mut place)?,
                    Event::End(e) => self.end_of(e.name().as_ref(), &mut place),
                    other => return Err(format!("unexpected XML content: {other:?}")),
                };
            for event in events {
                out.write_event(event).map_err(|e| e.to_string())?;
            }
        }
        String::from_utf8(out.into_inner()).map_err(|e| e.to_string())
    }

    /// The value reference of the FMI 2.0 variable at 1-based `index`.
    fn reference_of(&self, index: &str) -> Result<String, String> {
        self.variable_at(index)
            .map(|v| v.value_reference.to_string())
            .ok_or_else(|| format!("index {index} is not a variable"))
    }

    fn variable_at(&self, index: &str) -> Option<&ScalarVariable> {
        index.parse::<usize>().ok().and_then(|i| self.vars.get(i.wrapping_sub(1)))
    }

    /// The FMI 3.0 events for the source element `e` (`empty`: it has no content).
    fn element(&self, e: &BytesStart, empty: bool, place: &mut Place) -> Result<Vec<Event<'static>>, String> {
        let name = e.name().as_ref().to_owned();
        let attrs = attributes(e)?;
        let get = |key: &str| attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
        let kept = |keys: &[(&str, &str)]| -> Attributes {
            keys.iter().filter_map(|&(from, to)| get(from).map(|v| (to.to_owned(), v))).collect()
        };
        Ok(match name.as_str() {
            "fmiModelDescription" => vec![start_of("fmiModelDescription", &root(&attrs), empty)],
            "ModelExchange" => {
                let mut a = kept(&MODEL_EXCHANGE_ATTRIBUTES);
                let needs = get("completedIntegratorStepNotNeeded").is_some_and(|v| v == "false");
                a.push(("needsCompletedIntegratorStep".into(), needs.to_string()));
                vec![start_of("ModelExchange", &a, empty)]
            }
            "CoSimulation" => {
                let mut a = kept(&CO_SIMULATION_ATTRIBUTES);
                if !self.intermediate.is_empty() {
                    a.push(("providesIntermediateUpdate".into(), "true".into()));
                }
                vec![start_of("CoSimulation", &a, empty)]
            }
            "SimpleType" => {
                place.simple_type = get("name");
                vec![]
            }
            "Real" | "Integer" | "Boolean" | "String" if place.simple_type.is_some() => {
                let mut a = vec![("name".to_owned(), place.simple_type.clone().unwrap_or_default())];
                a.extend(attrs);
                vec![start_of(&format!("{}Type", type_element(kind_of(&name))), &a, true)]
            }
            "ModelVariables" => {
                // The independent variable first: FMI 3.0 requires exactly one.
                let time = owned(&[
                    ("name", "time"),
                    ("valueReference", "0"),
                    ("causality", "independent"),
                    ("variability", "continuous"),
                    ("description", "Simulation time"),
                ]);
                vec![start_of("ModelVariables", &[], false), start_of("Float64", &time, true)]
            }
            "ScalarVariable" => {
                place.variable = Some(attrs);
                vec![]
            }
            "Real" | "Integer" | "Boolean" | "String" => self.variable(&name, attrs, place)?,
            "ModelStructure" => vec![start_of("ModelStructure", &[], empty)],
            "Outputs" => unknowns(place, "Output"),
            "Derivatives" => unknowns(place, "ContinuousStateDerivative"),
            "InitialUnknowns" => unknowns(place, "InitialUnknown"),
            "Unknown" => match place.unknowns {
                Some(element) if self.listed(element, get("index").as_deref()) => {
                    vec![start_of(element, &self.unknown(element, &attrs)?, true)]
                }
                _ => vec![],
            },
            // Units, their display units, the log categories and the experiment are the same.
            _ => vec![start_of(&name, &attrs, empty)],
        })
    }

    /// Whether an Unknown at `index` is listed as `element`: Co-Simulation alone lists no
    /// derivatives, and of the initial unknowns neither the states nor the derivatives (the
    /// FMI 2.0 locals among them).
    fn listed(&self, element: &str, index: Option<&str>) -> bool {
        match element {
            "ContinuousStateDerivative" => self.model_exchange,
            "InitialUnknown" => {
                self.model_exchange || index.and_then(|i| self.variable_at(i)).is_none_or(|v| v.causality != "local")
            }
            _ => true,
        }
    }

    /// A ScalarVariable's type element: the FMI 3.0 variable, its attributes merged.
    fn variable(&self, element: &str, attrs: Attributes, place: &mut Place) -> Result<Vec<Event<'static>>, String> {
        let kind = kind_of(element);
        let mut merged = place.variable.take().ok_or("a type element outside a ScalarVariable")?;
        let name = merged.iter().find(|(k, _)| k == "name").map(|(_, v)| v.clone()).unwrap_or_default();
        let structural = self.structural.contains_key(&name);
        if self.intermediate.contains(&name.as_str()) {
            merged.push(("intermediateUpdate".into(), "true".into()));
        }
        if structural {
            for (key, value) in merged.iter_mut() {
                if key == "causality" {
                    *value = "structuralParameter".into();
                }
            }
        }
        let mut start = None;
        for (key, value) in attrs {
            match key.as_str() {
                "derivative" => merged.push((key, self.reference_of(&value)?)),
                // FMI 3.0 gives a String's start as a child element.
                "start" if kind == Kind::String => start = Some(value),
                _ => merged.push((key, value)),
            }
        }
        let name = if structural { "UInt64" } else { type_element(kind) };
        Ok(match start {
            None => vec![start_of(name, &merged, true)],
            Some(value) => vec![
                start_of(name, &merged, false),
                start_of("Start", &[("value".to_owned(), value)], true),
                Event::End(BytesEnd::new(name)),
            ],
        })
    }

    /// An array's variable element, with its Dimension.
    fn array(&self, a: &Array) -> Vec<Event<'static>> {
        let reference_of = |name: &str| self.arrays.iter().find(|s| s.name == name).map(|s| s.value_reference);
        let (vr, derivative) = (a.value_reference.to_string(), a.derivative_of.and_then(reference_of));
        let derivative = derivative.map(|d| d.to_string());
        let mut attrs = owned(&[
            ("name", a.name),
            ("valueReference", &vr),
            ("causality", a.causality),
            ("variability", "continuous"),
            ("initial", "calculated"),
            ("description", a.description),
        ]);
        for (key, value) in [("declaredType", a.declared_type), ("derivative", derivative.as_deref())] {
            if let Some(value) = value {
                attrs.push((key.to_owned(), value.to_owned()));
            }
        }
        let dimension = match a.length {
            Length::Structural(p) => reference("Dimension", self.structural.get(p).copied().unwrap_or_default()),
            Length::Fixed(n) => start_of("Dimension", &[("start".to_owned(), n.to_string())], true),
        };
        vec![start_of("Float64", &attrs, false), dimension, Event::End(BytesEnd::new("Float64"))]
    }

    /// An Unknown's attributes in FMI 3.0 as `element`: value references for indices. An
    /// output's or a derivative's dependencies gain the state arrays FMI 3.0 adds, which
    /// FMI 2.0's lists cannot name and the detailed forms' laws may read.
    fn unknown(&self, element: &str, attrs: &[(String, String)]) -> Result<Attributes, String> {
        let mut out = Vec::new();
        for (key, value) in attrs {
            match key.as_str() {
                "index" => out.insert(0, ("valueReference".to_owned(), self.reference_of(value)?)),
                "dependencies" => {
                    let mut refs =
                        value.split_whitespace().map(|i| self.reference_of(i)).collect::<Result<Vec<_>, _>>()?;
                    if matches!(element, "Output" | "ContinuousStateDerivative") && self.model_exchange {
                        let states = self.arrays.iter().filter_map(|a| a.derivative_of);
                        let of = |name| self.arrays.iter().find(|s| s.name == name).map(|s| s.value_reference);
                        refs.extend(states.filter_map(of).map(|vr| vr.to_string()));
                    }
                    out.push((key.clone(), refs.join(" ")));
                }
                _ => out.push((key.clone(), value.clone())),
            }
        }
        Ok(out)
    }

    /// The FMI 3.0 events for the source's end tag `name`: none for what the translation
    /// folds into another element or drops, the same end for what it passes through; the
    /// event indicators close ModelStructure (its last elements in FMI 3.0).
    fn end_of(&self, name: &str, place: &mut Place) -> Vec<Event<'static>> {
        match name {
            "SimpleType" => place.simple_type = None,
            "ScalarVariable" | "Real" | "Integer" | "Boolean" | "String" | "Unknown" => {}
            "ModelStructure" if self.model_exchange => {
                let mut events: Vec<_> = self.indicators.iter().map(|vr| reference("EventIndicator", *vr)).collect();
                events.push(Event::End(BytesEnd::new("ModelStructure")));
                return events;
            }
            // The arrays after the variables, outputs, derivatives and initial unknowns FMI 2.0
            // declares.
            "ModelVariables" => {
                let mut events = Vec::new();
                for a in &self.arrays {
                    events.extend(self.array(a));
                }
                events.push(Event::End(BytesEnd::new("ModelVariables")));
                return events;
            }
            "Outputs" | "InitialUnknowns" | "Derivatives" => {
                place.unknowns = None;
                let (element, listed): (_, fn(&Array) -> bool) = match name {
                    "Outputs" => ("Output", |a| a.causality == "output"),
                    "Derivatives" => ("ContinuousStateDerivative", |a| a.derivative_of.is_some()),
                    _ => ("InitialUnknown", |_| true),
                };
                let listed = |a: &&&Array| listed(a) && (self.model_exchange || a.causality == "output");
                return self.arrays.iter().filter(listed).map(|a| reference(element, a.value_reference)).collect();
            }
            _ => return vec![Event::End(BytesEnd::new(name.to_owned()))],
        }
        vec![]
    }
}

/// The root element's attributes in FMI 3.0: the GUID is the instantiation token, and
/// numberOfEventIndicators is gone (the indicators are named in ModelStructure).
fn root(attrs: &[(String, String)]) -> Attributes {
    let mut a = owned(&[("fmiVersion", "3.0")]);
    for (from, to) in [
        ("modelName", "modelName"),
        ("guid", "instantiationToken"),
        ("description", "description"),
        ("version", "version"),
        ("generationTool", "generationTool"),
        ("generationDateAndTime", "generationDateAndTime"),
        ("variableNamingConvention", "variableNamingConvention"),
    ] {
        if let Some((_, v)) = attrs.iter().find(|(k, _)| k == from) {
            a.push((to.to_owned(), v.clone()));
        }
    }
    a
}

/// An empty `element` naming a variable by its value reference.
fn reference(element: &str, vr: u32) -> Event<'static> {
    start_of(element, &[("valueReference".to_owned(), vr.to_string())], true)
}

fn unknowns(place: &mut Place, element: &'static str) -> Vec<Event<'static>> {
    place.unknowns = Some(element);
    vec![]
}

//! The FMI 3.0 model description, derived from the FMI 2.0 one: the same variables, units,
//! types, categories and experiment, in FMI 3.0's schema. Value references are unique across
//! types, so each variable keeps its value reference in both FMUs; `time`, which FMI 3.0
//! requires as the independent variable, is the one variable FMI 2.0 does not declare.

use crate::model::{Kind, ModelDescription};
use quick_xml::events::{BytesDecl, BytesStart, Event};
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
const CO_SIMULATION_ATTRIBUTES: [(&str, &str); 7] = [
    ("modelIdentifier", "modelIdentifier"),
    ("needsExecutionTool", "needsExecutionTool"),
    ("canHandleVariableCommunicationStepSize", "canHandleVariableCommunicationStepSize"),
    ("canBeInstantiatedOnlyOncePerProcess", "canBeInstantiatedOnlyOncePerProcess"),
    ("canGetAndSetFMUstate", "canGetAndSetFMUState"),
    ("canSerializeFMUstate", "canSerializeFMUState"),
    ("maxOutputDerivativeOrder", "maxOutputDerivativeOrder"),
];

/// The FMI 3.0 modelDescription.xml of the FMI 2.0 one `fmi2` (its GUID filled in, parsed as
/// `md`): Co-Simulation. `Err` lists what FMI 3.0 cannot express as the source stands.
pub fn model_description(fmi2: &str, md: &ModelDescription) -> Result<String, Vec<String>> {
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
    if !problems.is_empty() {
        return Err(problems);
    }
    // ModelStructure and `derivative` name variables by 1-based index in FMI 2.0, by value
    // reference in FMI 3.0.
    let reference_of = |index: &str| -> Result<String, String> {
        index
            .parse::<usize>()
            .ok()
            .and_then(|i| vars.get(i.wrapping_sub(1)))
            .map(|v| v.value_reference.to_string())
            .ok_or_else(|| format!("index {index} is not a variable"))
    };
    // Co-Simulation's initial unknowns are its outputs and calculated parameters; the states
    // and derivatives among FMI 2.0's (locals) are Model Exchange's.
    let model_exchange_only = |index: &str| {
        index.parse::<usize>().ok().and_then(|i| vars.get(i.wrapping_sub(1))).is_some_and(|v| v.causality == "local")
    };
    translate(fmi2, &reference_of, &model_exchange_only).map_err(|e| vec![e])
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

/// Translates the events of the FMI 2.0 document; `reference_of` maps an index to a value
/// reference, `model_exchange_only` tells the initial unknowns Co-Simulation does not list.
fn translate(
    fmi2: &str,
    reference_of: &dyn Fn(&str) -> Result<String, String>,
    model_exchange_only: &dyn Fn(&str) -> bool,
) -> Result<String, String> {
    let mut reader = Reader::from_str(fmi2);
    reader.config_mut().trim_text(true);
    let mut out = Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut place = Place::default();
    let write = |out: &mut Writer<Vec<u8>>, event: Event| out.write_event(event).map_err(|e| e.to_string());
    write(&mut out, Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    loop {
        let event = reader.read_event().map_err(|e| format!("the FMI 2.0 description does not parse: {e}"))?;
        match event {
            Event::Eof => break,
            Event::Decl(_) | Event::Comment(_) | Event::Text(_) => {}
            Event::Start(e) => {
                for event in element(&e, false, &mut place, reference_of, model_exchange_only)? {
                    write(&mut out, event)?;
                }
            }
            Event::Empty(e) => {
                for event in element(&e, true, &mut place, reference_of, model_exchange_only)? {
                    write(&mut out, event)?;
                }
            }
            Event::End(e) => {
                let name = e.name().as_ref().to_owned();
                if let Some(end) = end_of(&name, &mut place) {
                    write(&mut out, Event::End(quick_xml::events::BytesEnd::new(end)))?;
                }
            }
            other => return Err(format!("unexpected XML content: {other:?}")),
        }
    }
    String::from_utf8(out.into_inner()).map_err(|e| e.to_string())
}

fn attributes(e: &BytesStart) -> Result<Vec<(String, String)>, String> {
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

/// The FMI 3.0 events for the source element `e` (`empty`: it has no content).
fn element(
    e: &BytesStart,
    empty: bool,
    place: &mut Place,
    reference_of: &dyn Fn(&str) -> Result<String, String>,
    model_exchange_only: &dyn Fn(&str) -> bool,
) -> Result<Vec<Event<'static>>, String> {
    let name = e.name().as_ref().to_owned();
    let attrs = attributes(e)?;
    let get = |key: &str| attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let kept = |keys: &[(&str, &str)]| -> Vec<(String, String)> {
        keys.iter().filter_map(|&(from, to)| get(from).map(|v| (to.to_owned(), v))).collect()
    };
    Ok(match name.as_str() {
        "fmiModelDescription" => {
            let mut a = vec![("fmiVersion".to_owned(), "3.0".to_owned())];
            for (from, to) in [
                ("modelName", "modelName"),
                ("guid", "instantiationToken"),
                ("description", "description"),
                ("version", "version"),
                ("generationTool", "generationTool"),
                ("generationDateAndTime", "generationDateAndTime"),
                ("variableNamingConvention", "variableNamingConvention"),
            ] {
                if let Some(v) = get(from) {
                    a.push((to.to_owned(), v));
                }
            }
            vec![start_of("fmiModelDescription", &a, empty)]
        }
        // Co-Simulation only, until the FMI 3.0 Model Exchange interface exists.
        "ModelExchange" => vec![],
        "CoSimulation" => vec![start_of("CoSimulation", &kept(&CO_SIMULATION_ATTRIBUTES), empty)],
        "SimpleType" => {
            place.simple_type = get("name");
            vec![]
        }
        "Real" | "Integer" | "Boolean" | "String" if place.simple_type.is_some() => {
            let kind = kind_of(&name);
            let mut a = vec![("name".to_owned(), place.simple_type.clone().unwrap_or_default())];
            a.extend(attrs);
            vec![start_of(&format!("{}Type", type_element(kind)), &a, true)]
        }
        "ModelVariables" => {
            // The independent variable first: FMI 3.0 requires exactly one.
            let time = [
                ("name", "time"),
                ("valueReference", "0"),
                ("causality", "independent"),
                ("variability", "continuous"),
                ("description", "Simulation time"),
            ];
            let time: Vec<_> = time.iter().map(|&(k, v)| (k.to_owned(), v.to_owned())).collect();
            vec![start_of("ModelVariables", &[], false), start_of("Float64", &time, true)]
        }
        "ScalarVariable" => {
            place.variable = Some(attrs);
            vec![]
        }
        "Real" | "Integer" | "Boolean" | "String" => variable(&name, attrs, place, reference_of)?,
        "ModelStructure" => vec![start_of("ModelStructure", &[], empty)],
        "Outputs" => unknowns(place, "Output"),
        "Derivatives" => unknowns(place, "ContinuousStateDerivative"),
        "InitialUnknowns" => unknowns(place, "InitialUnknown"),
        "Unknown" => match place.unknowns {
            // FMI 3.0 lists the derivatives for Model Exchange only.
            Some("ContinuousStateDerivative") | None => vec![],
            Some("InitialUnknown") if get("index").is_some_and(|i| model_exchange_only(&i)) => vec![],
            Some(element) => vec![start_of(element, &unknown(&attrs, reference_of)?, true)],
        },
        // Units, their display units, the log categories and the experiment are the same.
        _ => vec![start_of(&name, &attrs, empty)],
    })
}

fn kind_of(element: &str) -> Kind {
    match element {
        "Real" => Kind::Real,
        "Integer" => Kind::Integer,
        "Boolean" => Kind::Boolean,
        _ => Kind::String,
    }
}

/// A ScalarVariable's type element: the FMI 3.0 variable, its attributes merged.
fn variable(
    element: &str,
    attrs: Vec<(String, String)>,
    place: &mut Place,
    reference_of: &dyn Fn(&str) -> Result<String, String>,
) -> Result<Vec<Event<'static>>, String> {
    let kind = kind_of(element);
    let mut merged = place.variable.take().ok_or("a type element outside a ScalarVariable")?;
    let mut start = None;
    for (key, value) in attrs {
        match key.as_str() {
            "derivative" => merged.push((key, reference_of(&value)?)),
            // FMI 3.0 gives a String's start as a child element.
            "start" if kind == Kind::String => start = Some(value),
            _ => merged.push((key, value)),
        }
    }
    let name = type_element(kind);
    Ok(match start {
        None => vec![start_of(name, &merged, true)],
        Some(value) => vec![
            start_of(name, &merged, false),
            start_of("Start", &[("value".to_owned(), value)], true),
            Event::End(quick_xml::events::BytesEnd::new(name)),
        ],
    })
}

fn unknowns(place: &mut Place, element: &'static str) -> Vec<Event<'static>> {
    place.unknowns = Some(element);
    vec![]
}

/// An Unknown's attributes in FMI 3.0: value references for indices.
fn unknown(
    attrs: &[(String, String)],
    reference_of: &dyn Fn(&str) -> Result<String, String>,
) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    for (key, value) in attrs {
        match key.as_str() {
            "index" => out.insert(0, ("valueReference".to_owned(), reference_of(value)?)),
            "dependencies" => {
                let refs: Result<Vec<_>, _> = value.split_whitespace().map(reference_of).collect();
                out.push((key.clone(), refs?.join(" ")));
            }
            _ => out.push((key.clone(), value.clone())),
        }
    }
    Ok(out)
}

/// The FMI 3.0 end tag for the source's end tag `name`: none for what the translation
/// folds into another element or drops, the same for what it passes through.
fn end_of(name: &str, place: &mut Place) -> Option<String> {
    match name {
        "SimpleType" => place.simple_type = None,
        "Outputs" | "Derivatives" | "InitialUnknowns" => place.unknowns = None,
        "ScalarVariable" | "Real" | "Integer" | "Boolean" | "String" | "Unknown" | "ModelExchange" => {}
        _ => return Some(name.to_owned()),
    }
    None
}

//! SSP 1.0 parameter files (.ssv, presets/*.ssv): the start values they hold, and the
//! `source` attributes of a system description (.ssd). Shared by the xtask and
//! tests/c_host.rs (which includes this file); it needs quick-xml only.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

/// One start value, in the type the file declares.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
}

impl std::fmt::Display for Value {
    /// As the host of examples/c-host and fmpy's command line read them: a Real in plain
    /// decimal form (no exponent, which argparse could take for an option), `true`/`false`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(n) => write!(f, "{n}"),
            Value::Boolean(b) => write!(f, "{b}"),
        }
    }
}

fn attribute(element: &BytesStart, name: &str) -> Result<Option<String>, String> {
    let found = element.try_get_attribute(name).map_err(|e| format!("attribute {name}: {e}"))?;
    found
        .map(|a| a.normalized_value(XmlVersion::Implicit1_0).map(|v| v.into_owned()))
        .transpose()
        .map_err(|e| format!("attribute {name}: {e}"))
}

fn value(kind: &str, text: &str) -> Result<Value, String> {
    let bad = |e: &dyn std::fmt::Display| format!("value \"{text}\": {e}");
    match kind {
        "Real" => text.trim().parse().map(Value::Real).map_err(|e| bad(&e)),
        "Integer" => text.trim().parse().map(Value::Integer).map_err(|e| bad(&e)),
        "Boolean" => match text.trim() {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            _ => Err(bad(&"not an xs:boolean")),
        },
        other => Err(format!("an SSP {other} is no start value of these FMUs")),
    }
}

/// The parameters of an .ssv's ParameterSet, in file order: (name, value). Elements are
/// matched by their local names, whatever prefix the file binds the SSP namespaces to.
pub fn parameters(text: &str) -> Result<Vec<(String, Value)>, String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let (mut out, mut current, mut root_seen) = (Vec::new(), None::<String>, false);
    loop {
        let event = reader.read_event().map_err(|e| format!("at byte {}: {e}", reader.buffer_position()))?;
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let name = e.local_name();
                let local = name.into_inner();
                if !root_seen {
                    if local != "ParameterSet" {
                        return Err("the root element is not an ssv:ParameterSet".into());
                    }
                    root_seen = true;
                } else if local == "Parameter" {
                    current = Some(attribute(e, "name")?.ok_or("a Parameter without a name")?);
                } else if let Some(name) = &current
                    && matches!(local, "Real" | "Integer" | "Boolean" | "String" | "Enumeration")
                {
                    let text = attribute(e, "value")?.ok_or(format!("{name}: no value"))?;
                    out.push((name.clone(), value(local, &text).map_err(|e| format!("{name}: {e}"))?));
                }
            }
            Event::End(ref e) if e.local_name().into_inner() == "Parameter" => current = None,
            Event::Eof => break,
            _ => {}
        }
    }
    if root_seen { Ok(out) } else { Err("no ssv:ParameterSet".into()) }
}

/// Every `source` attribute of a system description, in document order: the files it
/// references (components, parameter bindings).
pub fn sources(ssd: &str) -> Result<Vec<String>, String> {
    let mut reader = quick_xml::Reader::from_str(ssd);
    let mut out = Vec::new();
    loop {
        match reader.read_event().map_err(|e| format!("at byte {}: {e}", reader.buffer_position()))? {
            Event::Start(ref e) | Event::Empty(ref e) => out.extend(attribute(e, "source")?),
            Event::Eof => return Ok(out),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SET: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- a comment -->
<p:ParameterSet version="1.0" name="s" xmlns:p="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <p:Parameters>
    <p:Parameter name="a.b"><p:Real value="6.28319e-05" unit="m2"/></p:Parameter>
    <p:Parameter name="n" description="x &amp; y"><p:Integer value=" 10 "/></p:Parameter>
    <p:Parameter name="on"><p:Boolean value="true"/></p:Parameter>
  </p:Parameters>
  <p:Annotations><Annotation type="t"><Real value="1"/></Annotation></p:Annotations>
</p:ParameterSet>"#;

    #[test]
    fn reads_each_type_whatever_the_prefix() {
        let got = parameters(SET).unwrap();
        assert_eq!(
            got,
            vec![
                ("a.b".into(), Value::Real(6.28319e-05)),
                ("n".into(), Value::Integer(10)),
                ("on".into(), Value::Boolean(true)),
            ]
        );
        assert_eq!(got[0].1.to_string(), "0.0000628319");
    }

    #[test]
    fn refuses_what_is_not_a_parameter_set() {
        assert!(parameters("<ssd:SystemStructureDescription/>").unwrap_err().contains("not an ssv:ParameterSet"));
        assert!(parameters("").is_err());
        let bad = SET.replace("6.28319e-05", "six");
        assert!(parameters(&bad).unwrap_err().starts_with("a.b: value \"six\""), "{bad}");
        let string = SET.replace(r#"<p:Boolean value="true"/>"#, r#"<p:String value="x"/>"#);
        assert!(parameters(&string).unwrap_err().contains("no start value"));
    }

    #[test]
    fn lists_the_sources_of_a_system() {
        let ssd = r#"<ssd:SystemStructureDescription xmlns:ssd="x"><ssd:System name="s"><ssd:Elements>
            <ssd:Component name="a" source="resources/a.fmu"><ssd:ParameterBindings>
            <ssd:ParameterBinding source="resources/a.ssv"/></ssd:ParameterBindings></ssd:Component>
            </ssd:Elements></ssd:System></ssd:SystemStructureDescription>"#;
        assert_eq!(sources(ssd).unwrap(), ["resources/a.fmu", "resources/a.ssv"]);
    }
}

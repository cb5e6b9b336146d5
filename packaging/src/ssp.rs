//! `BicycleClosedLoop.ssp`: both FMUs wired by variable name (SSP 1.0).
//!
//! The connections are derived, not listed: every output of one component is
//! connected to the input of the same name of the other.

use model_description::{Causality, ModelDescription, Value};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

/// One component of the system: its name in the SSD, its FMU file, its description.
pub struct Component<'a> {
    /// Element name in the SSD (e.g. `bicycle`).
    pub name: &'a str,
    /// Path of the FMU inside the `.ssp` (e.g. `resources/BicycleLPV.fmu`).
    pub source: String,
    /// The FMU's model description.
    pub description: &'a ModelDescription,
}

/// A start value set through the SSD's inline parameter set.
pub struct Parameter<'a> {
    /// Component name.
    pub component: &'a str,
    /// Variable name.
    pub variable: &'a str,
    /// Value (Real).
    pub value: f64,
}

/// The connectors of `component`: its wired inputs and outputs only. fmpy 0.3.32's
/// SSD reader wires an undriven input connector to the previous connection's
/// source, so an unconnected input must not be listed; it keeps its start value.
fn connectors<'a>(
    component: &'a Component<'a>,
    wired: &[(&str, &str, &str)],
) -> Vec<(&'a str, &'static str, bool)> {
    component
        .description
        .variables
        .iter()
        .filter_map(|v| {
            let name = v.name.as_str();
            let kind = match v.causality {
                Causality::Input if wired.iter().any(|w| w.2 == component.name && w.1 == name) => {
                    "input"
                }
                Causality::Output if wired.iter().any(|w| w.0 == component.name && w.1 == name) => {
                    "output"
                }
                _ => return None,
            };
            Some((name, kind, matches!(v.value, Value::Real { .. })))
        })
        .collect()
}

/// The connections `(from component, variable, to component)` by matching names.
pub fn connections<'a>(components: &'a [Component<'a>]) -> Vec<(&'a str, &'a str, &'a str)> {
    let mut out = Vec::new();
    for from in components {
        for to in components.iter().filter(|c| c.name != from.name) {
            for var in &from.description.variables {
                let wired = var.causality == Causality::Output
                    && to.description.variables.iter().any(|w| {
                        w.name == var.name
                            && w.causality == Causality::Input
                            && w.base_type() == var.base_type()
                    });
                if wired {
                    out.push((from.name, var.name.as_str(), to.name));
                }
            }
        }
    }
    out
}

type Xml = Writer<Vec<u8>>;

fn start(w: &mut Xml, tag: &str, attrs: &[(&str, &str)]) -> Result<(), String> {
    let mut e = BytesStart::new(tag);
    e.extend_attributes(attrs.iter().copied());
    w.write_event(Event::Start(e)).map_err(|e| e.to_string())
}

fn empty(w: &mut Xml, tag: &str, attrs: &[(&str, &str)]) -> Result<(), String> {
    let mut e = BytesStart::new(tag);
    e.extend_attributes(attrs.iter().copied());
    w.write_event(Event::Empty(e)).map_err(|e| e.to_string())
}

fn end(w: &mut Xml, tag: &str) -> Result<(), String> {
    w.write_event(Event::End(BytesEnd::new(tag)))
        .map_err(|e| e.to_string())
}

const SSV_NAMESPACE: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// An `ssv:ParameterSet` of Real values; `namespace` holds the `xmlns:ssv`
/// declaration when the set is a file of its own.
fn parameter_set(
    w: &mut Xml,
    name: &str,
    namespace: &[(&str, &str)],
    values: &[(&str, f64)],
) -> Result<(), String> {
    let mut attrs = namespace.to_vec();
    attrs.extend([("version", "1.0"), ("name", name)]);
    start(w, "ssv:ParameterSet", &attrs)?;
    start(w, "ssv:Parameters", &[])?;
    for (variable, value) in values {
        start(w, "ssv:Parameter", &[("name", variable)])?;
        // `{}` prints the shortest decimal that reads back to the same double.
        empty(w, "ssv:Real", &[("value", &format!("{value}"))])?;
        end(w, "ssv:Parameter")?;
    }
    end(w, "ssv:Parameters")?;
    end(w, "ssv:ParameterSet")
}

/// A parameter file (`.ssv`, SSP 1.0): `values` by variable name, for an SSD's
/// parameter binding or an importer that reads parameter sets.
pub fn parameter_values(name: &str, values: &[(&str, f64)]) -> Result<String, String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(|e| e.to_string())?;
    parameter_set(&mut w, name, &[("xmlns:ssv", SSV_NAMESPACE)], values)?;
    String::from_utf8(w.into_inner()).map_err(|e| e.to_string())
}

/// The `SystemStructure.ssd` text.
pub fn system_structure(
    name: &str,
    components: &[Component<'_>],
    parameters: &[Parameter<'_>],
    stop_time: f64,
) -> Result<String, String> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(|e| e.to_string())?;
    start(
        &mut w,
        "ssd:SystemStructureDescription",
        &[
            (
                "xmlns:ssc",
                "http://ssp-standard.org/SSP1/SystemStructureCommon",
            ),
            (
                "xmlns:ssd",
                "http://ssp-standard.org/SSP1/SystemStructureDescription",
            ),
            ("xmlns:ssv", SSV_NAMESPACE),
            ("version", "1.0"),
            ("name", name),
        ],
    )?;
    start(&mut w, "ssd:System", &[("name", name)])?;
    let wired = connections(components);
    start(&mut w, "ssd:Elements", &[])?;
    for c in components {
        start(
            &mut w,
            "ssd:Component",
            &[
                ("name", c.name),
                ("type", "application/x-fmu-sharedlibrary"),
                ("source", &c.source),
            ],
        )?;
        start(&mut w, "ssd:Connectors", &[])?;
        for (var, kind, real) in connectors(c, &wired) {
            start(&mut w, "ssd:Connector", &[("name", var), ("kind", kind)])?;
            empty(&mut w, if real { "ssc:Real" } else { "ssc:Boolean" }, &[])?;
            end(&mut w, "ssd:Connector")?;
        }
        end(&mut w, "ssd:Connectors")?;
        let own: Vec<&Parameter<'_>> = parameters
            .iter()
            .filter(|p| p.component == c.name)
            .collect();
        if !own.is_empty() {
            start(&mut w, "ssd:ParameterBindings", &[])?;
            start(&mut w, "ssd:ParameterBinding", &[])?;
            start(&mut w, "ssd:ParameterValues", &[])?;
            let values: Vec<(&str, f64)> = own.iter().map(|p| (p.variable, p.value)).collect();
            parameter_set(&mut w, "initial", &[], &values)?;
            end(&mut w, "ssd:ParameterValues")?;
            end(&mut w, "ssd:ParameterBinding")?;
            end(&mut w, "ssd:ParameterBindings")?;
        }
        end(&mut w, "ssd:Component")?;
    }
    end(&mut w, "ssd:Elements")?;
    start(&mut w, "ssd:Connections", &[])?;
    for &(from, var, to) in &wired {
        empty(
            &mut w,
            "ssd:Connection",
            &[
                ("startElement", from),
                ("startConnector", var),
                ("endElement", to),
                ("endConnector", var),
            ],
        )?;
    }
    end(&mut w, "ssd:Connections")?;
    end(&mut w, "ssd:System")?;
    empty(
        &mut w,
        "ssd:DefaultExperiment",
        &[("startTime", "0"), ("stopTime", &format!("{stop_time}"))],
    )?;
    end(&mut w, "ssd:SystemStructureDescription")?;
    String::from_utf8(w.into_inner()).map_err(|e| e.to_string())
}

//! The XML reader: parses a modelDescription.xml written by [`crate::ModelDescription::to_xml`]
//! (or any FMI 2.0 CS description within the supported subset) back into the types.

use crate::types::*;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::HashMap;
use std::fmt;

/// A parsed description together with what the writer derives (GUID, ModelStructure).
#[derive(Clone, PartialEq, Debug)]
pub struct ParsedModelDescription {
    pub description: ModelDescription,
    pub guid: String,
    /// `<ModelStructure><Outputs>` indices as read.
    pub outputs: Vec<usize>,
    /// `<ModelStructure><InitialUnknowns>` indices as read.
    pub initial_unknowns: Vec<usize>,
}

/// Why a modelDescription.xml could not be read.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct ParseError(pub String);

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "modelDescription.xml: {}", self.0)
    }
}

impl std::error::Error for ParseError {}

/// The text of a modelDescription.xml read as bytes: UTF-8 (a leading byte-order mark
/// dropped), or an error naming the first byte that is not.
pub fn xml_text(bytes: &[u8]) -> Result<&str, ParseError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        perr(format!(
            "not UTF-8 text: the byte 0x{:02X} at offset {at} is not valid UTF-8 (FMI 2.0 \
             requires UTF-8)",
            bytes[at]
        ))
    })
}

fn perr(m: impl Into<String>) -> ParseError {
    ParseError(m.into())
}

/// Attributes of one element as owned, unescaped strings.
struct Attrs {
    tag: String,
    map: HashMap<String, String>,
}

impl Attrs {
    fn of(e: &BytesStart) -> Result<Attrs, ParseError> {
        let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let mut map = HashMap::new();
        for a in e.attributes() {
            let a = a.map_err(|err| perr(format!("<{tag}>: bad attribute: {err}")))?;
            let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
            let value = a
                .unescape_value()
                .map_err(|err| perr(format!("<{tag} {key}>: {err}")))?
                .into_owned();
            map.insert(key, value);
        }
        Ok(Attrs { tag, map })
    }
    fn opt(&self, k: &str) -> Option<String> {
        self.map.get(k).cloned()
    }
    fn req(&self, k: &str) -> Result<String, ParseError> {
        self.opt(k)
            .ok_or_else(|| perr(format!("<{}> lacks the attribute {k}", self.tag)))
    }
    fn parse<T: std::str::FromStr>(&self, k: &str) -> Result<Option<T>, ParseError> {
        self.map
            .get(k)
            .map(|s| {
                s.trim()
                    .parse::<T>()
                    .map_err(|_| perr(format!("<{} {k}=\"{s}\">: not a valid number", self.tag)))
            })
            .transpose()
    }
    fn f64(&self, k: &str) -> Result<Option<f64>, ParseError> {
        self.parse(k)
    }
    fn i32(&self, k: &str) -> Result<Option<i32>, ParseError> {
        self.parse(k)
    }
    fn bool(&self, k: &str) -> Result<Option<bool>, ParseError> {
        self.map
            .get(k)
            .map(|s| match s.as_str() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                _ => Err(perr(format!("<{} {k}=\"{s}\">: not a boolean", self.tag))),
            })
            .transpose()
    }
}

impl ModelDescription {
    /// Parses a modelDescription.xml.
    pub fn from_xml(xml: &str) -> Result<ParsedModelDescription, ParseError> {
        let mut reader = Reader::from_str(xml);
        let mut md = ModelDescription::new("", "", "");
        md.log_categories.clear();
        md.default_experiment = None;
        md.description = None;
        let mut guid = None;
        let mut outputs = Vec::new();
        let mut initial_unknowns = Vec::new();
        let mut stack: Vec<String> = Vec::new();
        let mut current_var: Option<ScalarVariable> = None;
        let mut current_enum: Option<EnumerationType> = None;
        let mut current_unit: Option<UnitDefinition> = None;
        let mut seen_root = false;

        loop {
            let ev = reader
                .read_event()
                .map_err(|e| perr(format!("at byte {}: {e}", reader.buffer_position())))?;
            let (start, empty) = match &ev {
                Event::Start(e) => (Some(e.clone()), false),
                Event::Empty(e) => (Some(e.clone()), true),
                Event::End(_) => {
                    let tag = stack.pop().unwrap_or_default();
                    match tag.as_str() {
                        "ScalarVariable" => md.variables.extend(current_var.take()),
                        "SimpleType" => md.enumerations.extend(current_enum.take()),
                        "Unit" => md.units.extend(current_unit.take()),
                        _ => {}
                    }
                    continue;
                }
                Event::Eof => break,
                // FMI 2.0 uses no DTD; refusing one keeps entity declarations (the
                // "billion laughs") from ever being expanded.
                Event::DocType(_) => {
                    return Err(perr(format!(
                        "at byte {}: a <!DOCTYPE> declaration is not allowed (FMI 2.0 uses \
                         none; its entity declarations could expand without bound)",
                        reader.buffer_position()
                    )))
                }
                _ => continue,
            };
            let Some(e) = start else { continue };
            let a = Attrs::of(&e)?;
            let parent = stack.last().map(String::as_str).unwrap_or("");
            match (parent, a.tag.as_str()) {
                ("", "fmiModelDescription") => {
                    seen_root = true;
                    if a.opt("fmiVersion").as_deref() != Some("2.0") {
                        return Err(perr("fmiVersion must be \"2.0\""));
                    }
                    md.model_name = a.req("modelName")?;
                    guid = Some(a.req("guid")?);
                    md.description = a.opt("description");
                    md.author = a.opt("author");
                    md.generation_tool = a.opt("generationTool").unwrap_or_default();
                }
                ("fmiModelDescription", "CoSimulation") => {
                    md.model_identifier = a.req("modelIdentifier")?;
                    let cs = &mut md.co_simulation;
                    let b = |k: &str| a.bool(k).map(|v| v.unwrap_or(false));
                    cs.can_handle_variable_communication_step_size =
                        b("canHandleVariableCommunicationStepSize")?;
                    cs.can_interpolate_inputs = b("canInterpolateInputs")?;
                    cs.max_output_derivative_order =
                        a.parse("maxOutputDerivativeOrder")?.unwrap_or(0);
                    cs.can_run_asynchronuously = b("canRunAsynchronuously")?;
                    cs.can_be_instantiated_only_once_per_process =
                        b("canBeInstantiatedOnlyOncePerProcess")?;
                    cs.can_not_use_memory_management_functions =
                        b("canNotUseMemoryManagementFunctions")?;
                    cs.can_get_and_set_fmu_state = b("canGetAndSetFMUstate")?;
                    cs.can_serialize_fmu_state = b("canSerializeFMUstate")?;
                    cs.provides_directional_derivative = b("providesDirectionalDerivative")?;
                }
                ("UnitDefinitions", "Unit") => {
                    let u = UnitDefinition {
                        name: a.req("name")?,
                        base_unit: None,
                    };
                    if empty {
                        md.units.push(u);
                    } else {
                        current_unit = Some(u);
                    }
                }
                ("Unit", "BaseUnit") => {
                    let e = |k: &str| a.i32(k).map(|v| v.unwrap_or(0));
                    let b = BaseUnit {
                        kg: e("kg")?,
                        m: e("m")?,
                        s: e("s")?,
                        a: e("A")?,
                        k: e("K")?,
                        mol: e("mol")?,
                        cd: e("cd")?,
                        rad: e("rad")?,
                        factor: a.f64("factor")?.unwrap_or(1.0),
                        offset: a.f64("offset")?.unwrap_or(0.0),
                    };
                    if let Some(u) = &mut current_unit {
                        u.base_unit = Some(b);
                    }
                }
                ("TypeDefinitions", "SimpleType") => {
                    current_enum = Some(EnumerationType {
                        name: a.req("name")?,
                        description: a.opt("description"),
                        items: Vec::new(),
                    });
                }
                ("SimpleType", t) if t != "Enumeration" => {
                    return Err(perr(format!(
                        "only Enumeration type definitions are supported, found <{t}>"
                    )))
                }
                ("Enumeration", "Item") => {
                    let item = EnumerationItem {
                        name: a.req("name")?,
                        value: a.i32("value")?.ok_or_else(|| perr("<Item> lacks value"))?,
                        description: a.opt("description"),
                    };
                    if let Some(e) = &mut current_enum {
                        e.items.push(item);
                    }
                }
                ("LogCategories", "Category") => md.log_categories.push(LogCategory {
                    name: a.req("name")?,
                    description: a.opt("description"),
                }),
                ("fmiModelDescription", "DefaultExperiment") => {
                    md.default_experiment = Some(DefaultExperiment {
                        start_time: a.f64("startTime")?.unwrap_or(0.0),
                        stop_time: a.f64("stopTime")?.unwrap_or(1.0),
                        step_size: a.f64("stepSize")?.unwrap_or(1e-6),
                    });
                }
                ("ModelVariables", "ScalarVariable") => {
                    let name = a.req("name")?;
                    let c = a.req("causality").unwrap_or_else(|_| "local".into());
                    let v = a.req("variability").unwrap_or_else(|_| "continuous".into());
                    let causality = Causality::parse(&c)
                        .ok_or_else(|| perr(format!("\"{name}\": unknown causality \"{c}\"")))?;
                    let variability = Variability::parse(&v)
                        .ok_or_else(|| perr(format!("\"{name}\": unknown variability \"{v}\"")))?;
                    let initial =
                        match a.opt("initial") {
                            None => None,
                            Some(i) => Some(Initial::parse(&i).ok_or_else(|| {
                                perr(format!("\"{name}\": unknown initial \"{i}\""))
                            })?),
                        };
                    current_var = Some(ScalarVariable {
                        value_reference: a
                            .parse("valueReference")?
                            .ok_or_else(|| perr(format!("\"{name}\" lacks valueReference")))?,
                        name,
                        description: a.opt("description"),
                        causality,
                        variability,
                        initial,
                        // Replaced by the type element below.
                        kind: VarKind::Boolean { start: None },
                    });
                }
                ("ScalarVariable", t) => {
                    let kind = match t {
                        "Real" => VarKind::Real {
                            unit: a.opt("unit"),
                            min: a.f64("min")?,
                            max: a.f64("max")?,
                            nominal: a.f64("nominal")?,
                            start: a.f64("start")?,
                        },
                        "Integer" => VarKind::Integer {
                            min: a.i32("min")?,
                            max: a.i32("max")?,
                            start: a.i32("start")?,
                        },
                        "Boolean" => VarKind::Boolean {
                            start: a.bool("start")?,
                        },
                        "Enumeration" => VarKind::Enumeration {
                            type_name: a.req("declaredType")?,
                            start: a.i32("start")?,
                        },
                        "String" => VarKind::String {
                            start: a.opt("start"),
                        },
                        _ => return Err(perr(format!("unknown variable type <{t}>"))),
                    };
                    if let Some(v) = &mut current_var {
                        v.kind = kind;
                    }
                }
                ("Outputs", "Unknown") | ("InitialUnknowns", "Unknown") => {
                    let i: usize = a
                        .parse("index")?
                        .ok_or_else(|| perr("<Unknown> lacks index"))?;
                    if parent == "Outputs" {
                        &mut outputs
                    } else {
                        &mut initial_unknowns
                    }
                    .push(i);
                }
                _ => {}
            }
            if !empty {
                stack.push(a.tag);
            } else if a.tag == "ScalarVariable" {
                // <ScalarVariable .../> without a type element is not valid FMI.
                return Err(perr("a <ScalarVariable> has no type element"));
            }
        }
        if !seen_root {
            return Err(perr("no <fmiModelDescription> root element"));
        }
        Ok(ParsedModelDescription {
            description: md,
            guid: guid.unwrap_or_default(),
            outputs,
            initial_unknowns,
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::*;

    #[test]
    fn round_trip_of_the_fixture() {
        let md = fixture();
        let xml = md.to_xml();
        let parsed = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(parsed.description, md);
        assert_eq!(parsed.guid, md.guid());
        assert_eq!(parsed.outputs, md.output_indices());
        assert_eq!(parsed.initial_unknowns, md.initial_unknown_indices());
        // And the writer reproduces the golden file byte for byte.
        assert_eq!(xml, include_str!("../golden/Fmi2Example.xml"));
    }

    #[test]
    fn escaped_description_survives() {
        let md = fixture();
        let xml = md.to_xml();
        assert!(xml.contains("Drive u &lt;&quot;input&quot;&gt; &amp; more"));
        let parsed = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(
            parsed
                .description
                .variable_named("u")
                .unwrap()
                .description
                .as_deref(),
            Some("Drive u <\"input\"> & more")
        );
    }

    #[test]
    fn example_structure() {
        let md = fixture();
        // x, steps, below_half are outputs (indices 10..12); tau (13) is a calculated
        // parameter, so InitialUnknowns = outputs (initial=calculated) + tau.
        assert_eq!(md.output_indices(), vec![10, 11, 12]);
        assert_eq!(md.initial_unknown_indices(), vec![10, 11, 12, 13]);
    }

    #[test]
    fn malformed_xml_is_an_error() {
        assert!(ModelDescription::from_xml("<fmiModelDescription fmiVersion=\"2.0\"").is_err());
        assert!(ModelDescription::from_xml("<other/>").is_err());
        let xml = fixture()
            .to_xml()
            .replace("valueReference=\"1\"", "valueReference=\"x\"");
        let e = ModelDescription::from_xml(&xml).unwrap_err();
        assert!(e.to_string().contains("valueReference"), "{e}");
    }
}

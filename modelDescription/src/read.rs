//! The XML reader: any FMI 2.0 modelDescription.xml (every element of §2.2 a
//! Co-Simulation importer uses; `<ModelExchange>`, source files and variable annotations
//! are read past) into the types. A variable's `declaredType` is resolved as it is read:
//! the attributes it does not give come from its type. Every error names its line.

use crate::structure::{DependencyKind, ModelStructure, Unknown};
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
    /// `<ModelStructure>` as read.
    pub structure: ModelStructure,
    /// The line of each variable's `<ScalarVariable>`, in the order of
    /// `description.variables`.
    pub variable_lines: Vec<usize>,
    /// `fmiVersion` as written: `"2.0"`, or `"3.0"` and the like for FMI 3.0, whose
    /// `guid` above is its `instantiationToken`.
    pub fmi_version: String,
}

/// Why a modelDescription.xml could not be read: what, and on which line.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct ParseError {
    /// 1-based line of the element concerned, if there is one.
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "modelDescription.xml line {l}: {}", self.message),
            None => write!(f, "modelDescription.xml: {}", self.message),
        }
    }
}

impl std::error::Error for ParseError {}

/// The text of a modelDescription.xml read as bytes: UTF-8 (a leading byte-order mark
/// dropped), or an error naming the first byte that is not.
pub fn xml_text(bytes: &[u8]) -> Result<&str, ParseError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        ParseError {
            line: Some(1 + bytes[..at].iter().filter(|&&b| b == b'\n').count()),
            message: format!(
                "not UTF-8 text: the byte 0x{:02X} at offset {at} is not valid UTF-8 (FMI 2.0 \
                 requires UTF-8)",
                bytes[at]
            ),
        }
    })
}

/// Attributes of one element as owned, unescaped strings.
pub(crate) struct Attrs {
    pub(crate) tag: String,
    map: HashMap<String, String>,
}

impl Attrs {
    fn of(e: &BytesStart) -> Result<Attrs, String> {
        let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let mut map = HashMap::new();
        for a in e.attributes() {
            let a = a.map_err(|err| format!("<{tag}>: bad attribute: {err}"))?;
            let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
            let value = a
                .unescape_value()
                .map_err(|err| format!("<{tag} {key}>: {err}"))?
                .into_owned();
            if map.insert(key.clone(), value).is_some() {
                return Err(format!("<{tag}> has the attribute {key} twice"));
            }
        }
        Ok(Attrs { tag, map })
    }
    pub(crate) fn opt(&self, k: &str) -> Option<String> {
        self.map.get(k).cloned()
    }
    pub(crate) fn req(&self, k: &str) -> Result<String, String> {
        self.opt(k)
            .ok_or_else(|| format!("<{}> lacks the attribute {k}", self.tag))
    }
    pub(crate) fn parse<T: std::str::FromStr>(
        &self,
        k: &str,
        what: &str,
    ) -> Result<Option<T>, String> {
        self.map
            .get(k)
            .map(|s| {
                s.trim()
                    .parse::<T>()
                    .map_err(|_| format!("<{} {k}=\"{s}\">: not {what}", self.tag))
            })
            .transpose()
    }
    pub(crate) fn f64(&self, k: &str) -> Result<Option<f64>, String> {
        self.parse(k, "a number (xs:double)")
    }
    pub(crate) fn i32(&self, k: &str) -> Result<Option<i32>, String> {
        self.parse(k, "a 32-bit integer")
    }
    pub(crate) fn u32(&self, k: &str) -> Result<Option<u32>, String> {
        self.parse(k, "an unsigned 32-bit integer")
    }
    pub(crate) fn bool(&self, k: &str) -> Result<Option<bool>, String> {
        self.map
            .get(k)
            .map(|s| match s.trim() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                _ => Err(format!(
                    "<{} {k}=\"{s}\">: not a boolean (true, false, 1 or 0)",
                    self.tag
                )),
            })
            .transpose()
    }
    /// A whitespace-separated list (`dependencies="1 2 5"`).
    fn list<T>(&self, k: &str, item: impl Fn(&str) -> Option<T>) -> Result<Option<Vec<T>>, String> {
        self.map
            .get(k)
            .map(|s| {
                s.split_whitespace()
                    .map(|w| {
                        item(w).ok_or_else(|| format!("<{} {k}>: \"{w}\" is not valid", self.tag))
                    })
                    .collect()
            })
            .transpose()
    }
}

/// Byte offset to line, forward only (offsets arrive in order), so a long file is
/// counted once.
struct Lines<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, pos: usize) -> usize {
        let pos = pos.min(self.text.len());
        if pos < self.pos {
            return 1 + self.text[..pos].iter().filter(|&&b| b == b'\n').count();
        }
        self.line += self.text[self.pos..pos]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.pos = pos;
        self.line
    }
}

/// A `<SimpleType>` being read: its name and description until its element comes.
pub(crate) struct OpenType {
    pub(crate) name: String,
    pub(crate) description: Option<String>,
    pub(crate) done: bool,
}

/// What the reader holds between elements.
pub(crate) struct State {
    pub(crate) md: ModelDescription,
    pub(crate) guid: Option<String>,
    pub(crate) structure: ModelStructure,
    pub(crate) var: Option<ScalarVariable>,
    pub(crate) var_typed: bool,
    pub(crate) var_line: usize,
    pub(crate) variable_lines: Vec<usize>,
    pub(crate) open_type: Option<OpenType>,
    pub(crate) open_enum: Option<EnumerationType>,
    pub(crate) unit: Option<UnitDefinition>,
    pub(crate) seen_root: bool,
    /// `fmiVersion`; the file is read as FMI 3.0 if it starts with "3." (see `read3`).
    pub(crate) fmi_version: String,
    pub(crate) fmi3: bool,
    /// FMI 3.0's `<ModelStructure>` entries, by value reference: (element, value
    /// reference, line), turned into indices once the variables are known.
    pub(crate) structure3: Vec<(String, u32, usize)>,
    /// The line of `<ModelStructure>`, where a missing output is reported.
    pub(crate) structure_line: Option<usize>,
}

type Step = Result<(), String>;

impl State {
    /// One start (or empty) element under `parent`, at `line`.
    pub(crate) fn element(&mut self, parent: &str, a: &Attrs, line: usize) -> Step {
        if self.fmi3 {
            return self.element3(parent, a, line);
        }
        self.element2(parent, a, line)
    }

    /// An element of FMI 2.0 (and the ones FMI 3.0 shares with it).
    pub(crate) fn element2(&mut self, parent: &str, a: &Attrs, line: usize) -> Step {
        match (parent, a.tag.as_str()) {
            ("", "fmiModelDescription") => self.root(a)?,
            ("", other) => {
                return Err(format!(
                    "the root element is <{other}>, not <fmiModelDescription>"
                ))
            }
            ("fmiModelDescription", "CoSimulation") => self.co_simulation(a)?,
            ("fmiModelDescription", "ModelStructure") => self.structure_line = Some(line),
            ("UnitDefinitions", "Unit") => {
                self.unit = Some(UnitDefinition {
                    name: a.req("name")?,
                    base_unit: None,
                    display_units: Vec::new(),
                })
            }
            ("Unit", "BaseUnit") => {
                let b = base_unit(a)?;
                if let Some(u) = &mut self.unit {
                    u.base_unit = Some(b);
                }
            }
            ("Unit", "DisplayUnit") => {
                let d = DisplayUnit {
                    name: a.req("name")?,
                    factor: a.f64("factor")?.unwrap_or(1.0),
                    offset: a.f64("offset")?.unwrap_or(0.0),
                };
                if let Some(u) = &mut self.unit {
                    u.display_units.push(d);
                }
            }
            ("TypeDefinitions", "SimpleType") => {
                let name = a.req("name")?;
                if self.md.simple_type(&name).is_some() || self.md.enumeration(&name).is_some() {
                    return Err(format!("the type \"{name}\" is defined twice"));
                }
                self.open_type = Some(OpenType {
                    name,
                    description: a.opt("description"),
                    done: false,
                });
            }
            ("SimpleType", t) => self.simple_type(t, a)?,
            ("Enumeration", "Item") => {
                let item = EnumerationItem {
                    name: a.req("name")?,
                    value: a.i32("value")?.ok_or("<Item> lacks the attribute value")?,
                    description: a.opt("description"),
                };
                if let Some(e) = &mut self.open_enum {
                    e.items.push(item);
                }
            }
            ("LogCategories", "Category") => self.md.log_categories.push(LogCategory {
                name: a.req("name")?,
                description: a.opt("description"),
            }),
            ("fmiModelDescription", "DefaultExperiment") => {
                self.md.default_experiment = Some(DefaultExperiment {
                    start_time: a.f64("startTime")?.unwrap_or(0.0),
                    stop_time: a.f64("stopTime")?.unwrap_or(1.0),
                    step_size: a.f64("stepSize")?.unwrap_or(1e-6),
                    tolerance: a.f64("tolerance")?,
                });
            }
            ("ModelVariables", "ScalarVariable") => {
                self.scalar_variable(a)?;
                self.var_line = line;
            }
            ("ScalarVariable", t) => self.variable_type(t, a)?,
            ("Outputs" | "Derivatives" | "InitialUnknowns", "Unknown") => {
                let u = unknown(a, line)?;
                match parent {
                    "Outputs" => &mut self.structure.outputs,
                    "Derivatives" => &mut self.structure.derivatives,
                    _ => &mut self.structure.initial_unknowns,
                }
                .push(u);
            }
            _ => {}
        }
        Ok(())
    }

    /// The end of `tag`.
    fn end(&mut self, tag: &str) -> Step {
        let tag = if self.fmi3 {
            crate::read3::end_tag(tag)
        } else {
            tag
        };
        match tag {
            "ScalarVariable" => {
                if let Some(v) = self.var.take() {
                    if !self.var_typed {
                        return Err(format!(
                            "the variable \"{}\" has no type element (<Real>, <Integer>, \
                             <Boolean>, <String> or <Enumeration>)",
                            v.name
                        ));
                    }
                    self.md.variables.push(v);
                    self.variable_lines.push(self.var_line);
                }
            }
            "SimpleType" => {
                if let Some(t) = self.open_type.take() {
                    if !t.done {
                        return Err(format!(
                            "the type \"{}\" has no element (<Real>, <Integer>, <Boolean>, \
                             <String> or <Enumeration>)",
                            t.name
                        ));
                    }
                }
                if let Some(e) = self.open_enum.take() {
                    if e.items.is_empty() {
                        return Err(format!("the enumeration \"{}\" has no <Item>", e.name));
                    }
                    self.md.enumerations.push(e);
                }
            }
            "Unit" => self.md.units.extend(self.unit.take()),
            _ => {}
        }
        Ok(())
    }

    fn root(&mut self, a: &Attrs) -> Step {
        self.seen_root = true;
        match a.opt("fmiVersion").as_deref() {
            Some("2.0") => {}
            Some(v) if v.starts_with("3.") => self.fmi3 = true,
            Some(v) => {
                return Err(format!(
                    "fmiVersion=\"{v}\": this reader reads FMI 2.0 (fmiVersion=\"2.0\") \
                     and FMI 3.0 (\"3.0\")"
                ))
            }
            None => return Err("<fmiModelDescription> lacks the attribute fmiVersion".into()),
        }
        self.fmi_version = a.req("fmiVersion")?;
        self.md.model_name = a.req("modelName")?;
        self.guid = Some(a.req(if self.fmi3 {
            "instantiationToken"
        } else {
            "guid"
        })?);
        self.md.description = a.opt("description");
        self.md.author = a.opt("author");
        self.md.generation_tool = a.opt("generationTool").unwrap_or_default();
        Ok(())
    }

    pub(crate) fn co_simulation(&mut self, a: &Attrs) -> Step {
        self.md.model_identifier = a.req("modelIdentifier")?;
        let cs = &mut self.md.co_simulation;
        let b = |k: &str| a.bool(k).map(|v| v.unwrap_or(false));
        cs.can_handle_variable_communication_step_size =
            b("canHandleVariableCommunicationStepSize")?;
        cs.can_interpolate_inputs = b("canInterpolateInputs")?;
        cs.max_output_derivative_order = a
            .parse("maxOutputDerivativeOrder", "an unsigned integer")?
            .unwrap_or(0);
        cs.can_run_asynchronuously = b("canRunAsynchronuously")?;
        cs.can_be_instantiated_only_once_per_process = b("canBeInstantiatedOnlyOncePerProcess")?;
        cs.can_not_use_memory_management_functions = b("canNotUseMemoryManagementFunctions")?;
        cs.can_get_and_set_fmu_state = b("canGetAndSetFMUstate")?;
        cs.can_serialize_fmu_state = b("canSerializeFMUstate")?;
        cs.provides_directional_derivative = b("providesDirectionalDerivative")?;
        Ok(())
    }

    /// The element of a `<SimpleType>`.
    pub(crate) fn simple_type(&mut self, t: &str, a: &Attrs) -> Step {
        let Some(open) = &mut self.open_type else {
            return Ok(());
        };
        if open.done {
            return Err(format!(
                "the type \"{}\" has a second element <{t}>; a SimpleType has one",
                open.name
            ));
        }
        open.done = true;
        let (name, description) = (open.name.clone(), open.description.clone());
        let kind = match t {
            "Real" => SimpleTypeKind::Real {
                quantity: a.opt("quantity"),
                unit: a.opt("unit"),
                display_unit: a.opt("displayUnit"),
                relative_quantity: a.bool("relativeQuantity")?.unwrap_or(false),
                min: a.f64("min")?,
                max: a.f64("max")?,
                nominal: a.f64("nominal")?,
                unbounded: a.bool("unbounded")?.unwrap_or(false),
            },
            "Integer" => SimpleTypeKind::Integer {
                quantity: a.opt("quantity"),
                min: a.i32("min")?,
                max: a.i32("max")?,
            },
            "Boolean" => SimpleTypeKind::Boolean,
            "String" => SimpleTypeKind::String,
            "Enumeration" => {
                self.open_enum = Some(EnumerationType {
                    name,
                    description,
                    quantity: a.opt("quantity"),
                    items: Vec::new(),
                });
                return Ok(());
            }
            other => {
                return Err(format!(
                    "the type \"{name}\" has the element <{other}>; FMI 2.0 knows Real, \
                     Integer, Boolean, String and Enumeration"
                ))
            }
        };
        self.md.simple_types.push(SimpleType {
            name,
            description,
            kind,
        });
        Ok(())
    }

    pub(crate) fn scalar_variable(&mut self, a: &Attrs) -> Step {
        let name = a.req("name")?;
        let c = a.opt("causality").unwrap_or_else(|| "local".into());
        let v = a.opt("variability").unwrap_or_else(|| "continuous".into());
        let causality = Causality::parse(&c).ok_or_else(|| {
            format!(
                "\"{name}\": causality=\"{c}\" is not one of parameter, calculatedParameter, \
                 input, output, local, independent"
            )
        })?;
        let variability = Variability::parse(&v).ok_or_else(|| {
            format!(
                "\"{name}\": variability=\"{v}\" is not one of constant, fixed, tunable, \
                 discrete, continuous"
            )
        })?;
        let initial = match a.opt("initial") {
            None => None,
            Some(i) => Some(Initial::parse(&i).ok_or_else(|| {
                format!("\"{name}\": initial=\"{i}\" is not one of exact, approx, calculated")
            })?),
        };
        let value_reference = a
            .u32("valueReference")?
            .ok_or_else(|| format!("\"{name}\" lacks the attribute valueReference"))?;
        self.var = Some(ScalarVariable {
            value_reference,
            name,
            description: a.opt("description"),
            causality,
            variability,
            initial,
            // Replaced by the type element.
            kind: VarKind::Boolean { start: None },
            declared_type: None,
        });
        self.var_typed = false;
        Ok(())
    }

    /// The type element of a variable, its `declaredType` resolved.
    pub(crate) fn variable_type(&mut self, t: &str, a: &Attrs) -> Step {
        if !matches!(t, "Real" | "Integer" | "Boolean" | "String" | "Enumeration") {
            // <Annotations> and the like: not the type.
            return Ok(());
        }
        let Some(var) = &self.var else {
            return Ok(());
        };
        if self.var_typed {
            return Err(format!(
                "the variable \"{}\" has a second type element <{t}>",
                var.name
            ));
        }
        let declared = a.opt("declaredType");
        let md = &self.md;
        // The declared type, which must be of the variable's own kind.
        let inherited = match &declared {
            None if t == "Enumeration" => {
                return Err(format!(
                    "the enumeration variable \"{}\" lacks declaredType",
                    var.name
                ))
            }
            None => None,
            Some(d) => {
                let found = match (md.simple_type(d), md.enumeration(d)) {
                    (Some(s), _) => s.kind.type_name(),
                    (None, Some(_)) => "Enumeration",
                    (None, None) => {
                        return Err(format!(
                            "the variable \"{}\" has declaredType=\"{d}\", which \
                             <TypeDefinitions> does not define",
                            var.name
                        ))
                    }
                };
                if found != t {
                    return Err(format!(
                        "the variable \"{}\" is <{t}> but its declaredType \"{d}\" is a \
                         {found} type",
                        var.name
                    ));
                }
                md.simple_type(d).map(|s| &s.kind)
            }
        };
        let kind = match (t, inherited) {
            ("Real", inherited) => {
                let none = SimpleTypeKind::Real {
                    quantity: None,
                    unit: None,
                    display_unit: None,
                    relative_quantity: false,
                    min: None,
                    max: None,
                    nominal: None,
                    unbounded: false,
                };
                let SimpleTypeKind::Real {
                    quantity,
                    unit,
                    display_unit,
                    relative_quantity,
                    min,
                    max,
                    nominal,
                    unbounded,
                } = inherited.unwrap_or(&none)
                else {
                    unreachable!("checked to be a Real type above")
                };
                VarKind::Real {
                    unit: a.opt("unit").or_else(|| unit.clone()),
                    min: a.f64("min")?.or(*min),
                    max: a.f64("max")?.or(*max),
                    nominal: a.f64("nominal")?.or(*nominal),
                    start: a.f64("start")?,
                    quantity: a.opt("quantity").or_else(|| quantity.clone()),
                    display_unit: a.opt("displayUnit").or_else(|| display_unit.clone()),
                    relative_quantity: a.bool("relativeQuantity")?.unwrap_or(*relative_quantity),
                    unbounded: a.bool("unbounded")?.unwrap_or(*unbounded),
                    derivative: a.u32("derivative")?,
                    reinit: a.bool("reinit")?.unwrap_or(false),
                }
            }
            ("Integer", inherited) => {
                let (quantity, min, max) = match inherited {
                    Some(SimpleTypeKind::Integer { quantity, min, max }) => {
                        (quantity.clone(), *min, *max)
                    }
                    _ => (None, None, None),
                };
                VarKind::Integer {
                    min: a.i32("min")?.or(min),
                    max: a.i32("max")?.or(max),
                    start: a.i32("start")?,
                    quantity: a.opt("quantity").or(quantity),
                }
            }
            ("Boolean", _) => VarKind::Boolean {
                start: a.bool("start")?,
            },
            ("String", _) => VarKind::String {
                start: a.opt("start"),
            },
            _ => {
                let type_name = declared.clone().unwrap_or_default();
                let quantity = md.enumeration(&type_name).and_then(|e| e.quantity.clone());
                VarKind::Enumeration {
                    start: a.i32("start")?,
                    quantity: a.opt("quantity").or(quantity),
                    min: a.i32("min")?,
                    max: a.i32("max")?,
                    type_name,
                }
            }
        };
        if let Some(v) = &mut self.var {
            v.declared_type = declared.filter(|_| t != "Enumeration");
            v.kind = kind;
        }
        self.var_typed = true;
        Ok(())
    }
}

fn base_unit(a: &Attrs) -> Result<BaseUnit, String> {
    let e = |k: &str| a.i32(k).map(|v| v.unwrap_or(0));
    Ok(BaseUnit {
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
    })
}

fn unknown(a: &Attrs, line: usize) -> Result<Unknown, String> {
    Ok(Unknown {
        index: a
            .parse("index", "a variable index (1, 2, …)")?
            .ok_or("<Unknown> lacks the attribute index")?,
        dependencies: a.list("dependencies", |w| w.parse().ok())?,
        dependencies_kind: a.list("dependenciesKind", DependencyKind::parse)?,
        line,
    })
}

impl ModelDescription {
    /// Parses a modelDescription.xml.
    pub fn from_xml(xml: &str) -> Result<ParsedModelDescription, ParseError> {
        let mut reader = Reader::from_str(xml);
        let mut lines = Lines {
            text: xml.as_bytes(),
            pos: 0,
            line: 1,
        };
        let mut md = ModelDescription::new("", "", "");
        md.log_categories.clear();
        md.default_experiment = None;
        md.description = None;
        md.generation_tool.clear();
        let mut s = State {
            md,
            guid: None,
            structure: ModelStructure::default(),
            var: None,
            var_typed: false,
            var_line: 0,
            variable_lines: Vec::new(),
            open_type: None,
            open_enum: None,
            unit: None,
            seen_root: false,
            fmi_version: String::new(),
            fmi3: false,
            structure3: Vec::new(),
            structure_line: None,
        };
        let mut stack: Vec<String> = Vec::new();
        loop {
            let before = reader.buffer_position() as usize;
            let ev = reader.read_event().map_err(|e| ParseError {
                line: Some(lines.at(reader.error_position() as usize)),
                message: format!("not well-formed XML: {e}"),
            })?;
            let at = |lines: &mut Lines, message: String| ParseError {
                line: Some(lines.at(before)),
                message,
            };
            let (e, empty) = match ev {
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(_) => {
                    let tag = stack.pop().unwrap_or_default();
                    s.end(&tag).map_err(|m| at(&mut lines, m))?;
                    continue;
                }
                Event::Eof => break,
                // FMI 2.0 uses no DTD; refusing one keeps entity declarations (the
                // "billion laughs") from ever being expanded.
                Event::DocType(_) => {
                    return Err(at(
                        &mut lines,
                        "a <!DOCTYPE> declaration is not allowed (FMI 2.0 uses none; its                          entity declarations could expand without bound)"
                            .into(),
                    ))
                }
                _ => continue,
            };
            let a = Attrs::of(&e).map_err(|m| at(&mut lines, m))?;
            let parent = stack.last().map(String::as_str).unwrap_or("");
            let line = lines.at(before);
            let opaque = matches!(
                (parent, a.tag.as_str()),
                ("VendorAnnotations", "Tool") | ("ScalarVariable", "Annotations")
            ) || (s.fmi3 && a.tag == "Annotations");
            if opaque {
                // Kept as written (a tool's annotation) or read past (a variable's):
                // whatever they hold is not this reader's to interpret.
                let inner = if empty {
                    String::new()
                } else {
                    reader
                        .read_text(e.name())
                        .map_err(|err| ParseError {
                            line: Some(lines.at(reader.error_position() as usize)),
                            message: format!("inside <{}> of line {line}: {err}", a.tag),
                        })?
                        .into_owned()
                };
                if a.tag == "Tool" {
                    let name = a.req("name").map_err(|m| at(&mut lines, m))?;
                    s.md.vendor_annotations
                        .push(ToolAnnotation { name, xml: inner });
                }
                continue;
            }
            s.element(parent, &a, line).map_err(|m| ParseError {
                line: Some(line),
                message: m,
            })?;
            if empty {
                s.end(&a.tag).map_err(|m| ParseError {
                    line: Some(line),
                    message: m,
                })?;
            } else {
                stack.push(a.tag);
            }
        }
        if !s.seen_root {
            return Err(ParseError {
                line: None,
                message: "no <fmiModelDescription> root element".into(),
            });
        }
        if s.fmi3 {
            s.fmi3_structure();
        }
        let end_line = s.structure_line.unwrap_or_else(|| lines.at(xml.len()));
        if let Some((line, message)) = s.structure.check(&s.md, end_line).into_iter().next() {
            return Err(ParseError {
                line: Some(line),
                message,
            });
        }
        Ok(ParsedModelDescription {
            description: s.md,
            guid: s.guid.unwrap_or_default(),
            structure: s.structure,
            variable_lines: s.variable_lines,
            fmi_version: s.fmi_version,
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
        assert_eq!(parsed.structure.output_indices(), md.output_indices());
        assert_eq!(
            parsed.structure.initial_unknown_indices(),
            md.initial_unknown_indices()
        );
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

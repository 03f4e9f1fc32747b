//! SSP 1.0 import: an `.ssp` archive (its `SystemStructure.ssd` and the FMUs it carries)
//! read as a system, so `composer run`, `check` and `list` take one like a `.mo` file.
//!
//! What is read:
//! - the root system and nested systems (`ssd:System` inside `ssd:Elements`), whose
//!   components are flattened: a component `c` of the nested system `s` becomes `s_c`;
//! - components of type `application/x-fmu-sharedlibrary` (the default) with their
//!   `source` inside the archive;
//! - parameter bindings on components and on systems, inline (`ssd:ParameterValues`)
//!   or in an `.ssv` file of the archive (`source`), with an optional `prefix`; on a
//!   system the names are `component.variable` relative to it;
//! - connections, traced through the connectors of nested systems to the component
//!   output that drives each component input;
//! - `ssd:DefaultExperiment` (start and stop time) and the communication step from the
//!   `composer.experiment` annotation that `composer export-ssp` writes; without it the
//!   step is Modelica's default, (stop − start)/500, and a note says so.
//!
//! Refused, naming the element: connections with a transformation (the master couples
//! values unchanged), parameter mappings, signal dictionaries, components that are not
//! FMUs, inputs of the root system (the composer runs closed systems), a DOCTYPE, more
//! than [`MAX_DEPTH`] nested elements.
//!
//! The system is rebuilt as Modelica text (components with their bindings as
//! modifications, `connect` equations, the experiment annotation) and loaded by the same
//! checks as a `.mo` file, with the archive's FMUs as the only catalog.

use crate as system;
use crate::ssp::STEP_ANNOTATION;
use crate::{FmuEntry, MemoryCatalog, System};
use model_description::VarKind;
use quick_xml::events::Event;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The deepest nesting of XML elements read.
pub const MAX_DEPTH: usize = 64;

/// The largest `SystemStructure.ssd` or `.ssv` read \[bytes\].
pub const MAX_XML_BYTES: u64 = 16 << 20;

/// An XML element: its local name (namespace prefix dropped), attributes and children.
#[derive(Debug, Default)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

impl Node {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }

    fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn local(name: &[u8]) -> String {
    let s = String::from_utf8_lossy(name);
    s.rsplit(':').next().unwrap_or("").to_string()
}

/// Parses XML text into its root element.
fn parse_xml(file: &str, text: &str) -> Result<Node, String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Node> = vec![Node::default()];
    let err = |e: &dyn std::fmt::Display, pos: u64| format!("{file}: at byte {pos}: {e}");
    loop {
        let pos = reader.buffer_position();
        let event = reader.read_event().map_err(|e| err(&e, pos))?;
        let open = |e: &quick_xml::events::BytesStart| -> Result<Node, String> {
            let mut attrs = Vec::new();
            for a in e.attributes() {
                let a = a.map_err(|x| err(&x, pos))?;
                let value = a.unescape_value().map_err(|x| err(&x, pos))?.into_owned();
                attrs.push((local(a.key.as_ref()), value));
            }
            Ok(Node {
                name: local(e.name().as_ref()),
                attrs,
                children: Vec::new(),
            })
        };
        match event {
            Event::DocType(_) => {
                return Err(format!(
                    "{file}: has a DOCTYPE: entity declarations are not read (SSP files have none)"
                ))
            }
            Event::Start(e) => {
                if stack.len() > MAX_DEPTH {
                    return Err(format!("{file}: elements nested deeper than {MAX_DEPTH}"));
                }
                stack.push(open(&e)?);
            }
            Event::Empty(e) => {
                let node = open(&e)?;
                stack
                    .last_mut()
                    .expect("the document node")
                    .children
                    .push(node);
            }
            Event::End(_) => {
                let node = stack.pop().expect("balanced by quick-xml");
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => return Err(format!("{file}: unbalanced end tag")),
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let doc = stack
        .pop()
        .filter(|_| stack.is_empty())
        .ok_or_else(|| format!("{file}: the document ends inside an element"))?;
    doc.children
        .into_iter()
        .next()
        .ok_or_else(|| format!("{file}: no root element"))
}

fn read_xml(dir: &Path, relative: &str, archive: &Path) -> Result<Node, String> {
    let name = format!("{}/{relative}", archive.display());
    let path = dir.join(relative);
    let meta = std::fs::metadata(&path).map_err(|_| format!("{name}: not in the archive"))?;
    if meta.len() > MAX_XML_BYTES {
        return Err(format!(
            "{name}: {} bytes, beyond the limit of {MAX_XML_BYTES}",
            meta.len()
        ));
    }
    let bytes = std::fs::read(&path).map_err(|e| format!("{name}: {e}"))?;
    let text = model_description::xml_text(&bytes).map_err(|e| format!("{name}: {e}"))?;
    parse_xml(&name, text)
}

/// A value of a parameter binding, as its ssv element gives it.
#[derive(Clone, Debug, PartialEq)]
enum Binding {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
    Enumeration(String),
}

/// The parameters of an `ssv:ParameterSet` element: name → value.
fn parameter_set(set: &Node, file: &str) -> Result<Vec<(String, Binding)>, String> {
    let mut out = Vec::new();
    let Some(params) = set.child("Parameters") else {
        return Ok(out);
    };
    for p in params.all("Parameter") {
        let name = p
            .attr("name")
            .ok_or_else(|| format!("{file}: a Parameter without a name"))?
            .to_string();
        let Some(v) = p.children.first() else {
            return Err(format!("{file}: parameter `{name}` has no value"));
        };
        let value = v.attr("value").unwrap_or("");
        let bad = |what: &str| format!("{file}: parameter `{name}`: `{value}` is not {what}");
        let b = match v.name.as_str() {
            "Real" => Binding::Real(
                value
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad("a finite Real"))?,
            ),
            "Integer" => Binding::Integer(value.trim().parse().map_err(|_| bad("an Integer"))?),
            "Boolean" => Binding::Boolean(match value.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("a Boolean (true or false)")),
            }),
            "String" => Binding::String(value.to_string()),
            "Enumeration" => Binding::Enumeration(value.trim().to_string()),
            other => {
                return Err(format!(
                    "{file}: parameter `{name}`: the type {other} is not read (Real, Integer, \
                     Boolean, String, Enumeration)"
                ))
            }
        };
        out.push((name, b));
    }
    Ok(out)
}

/// Where a connection end is: a component's connector, or a (nested) system's.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum End {
    Component(String, String),
    System(Vec<String>, String),
}

impl End {
    fn show(&self) -> String {
        match self {
            End::Component(c, v) => format!("{c}.{v}"),
            End::System(p, v) if p.is_empty() => format!("the root system's connector {v}"),
            End::System(p, v) => format!("system {}'s connector {v}", p.join(".")),
        }
    }
}

/// What the SSD describes, flattened.
#[derive(Debug, Default)]
struct Flat {
    /// Component name (flattened) → its FMU inside the archive.
    components: Vec<(String, String)>,
    /// Component name → (variable, value), in document order.
    bindings: BTreeMap<String, Vec<(String, Binding)>>,
    edges: Vec<(End, End)>,
}

fn flat_name(path: &[String], name: &str) -> String {
    path.iter()
        .map(String::as_str)
        .chain([name])
        .collect::<Vec<_>>()
        .join("_")
}

struct Reader<'a> {
    dir: &'a Path,
    archive: &'a Path,
    ssd: String,
}

impl Reader<'_> {
    fn bindings(&self, node: &Node, what: &str) -> Result<Vec<(String, Binding)>, String> {
        let mut out = Vec::new();
        let Some(bs) = node.child("ParameterBindings") else {
            return Ok(out);
        };
        for b in bs.all("ParameterBinding") {
            if b.child("ParameterMapping").is_some() {
                return Err(format!(
                    "{}: {what}: a ParameterMapping is not read; bind the parameters by their \
                     own names",
                    self.ssd
                ));
            }
            let prefix = b.attr("prefix").unwrap_or("");
            let mut set = match (b.attr("source"), b.child("ParameterValues")) {
                (Some(src), _) => {
                    let src = src.trim_start_matches("./");
                    let node = read_xml(self.dir, src, self.archive)?;
                    parameter_set(&node, &format!("{}/{src}", self.archive.display()))?
                }
                (None, Some(values)) => match values.child("ParameterSet") {
                    Some(set) => parameter_set(set, &self.ssd)?,
                    None => Vec::new(),
                },
                (None, None) => Vec::new(),
            };
            for (name, _) in &mut set {
                if !prefix.is_empty() {
                    *name = name
                        .strip_prefix(prefix)
                        .ok_or_else(|| {
                            format!(
                                "{}: {what}: parameter `{name}` does not start with the binding's \
                                 prefix `{prefix}`",
                                self.ssd
                            )
                        })?
                        .to_string();
                }
            }
            out.extend(set);
        }
        Ok(out)
    }

    fn system(&self, node: &Node, path: &[String], flat: &mut Flat) -> Result<(), String> {
        let here = if path.is_empty() {
            "the root system".to_string()
        } else {
            format!("system {}", path.join("."))
        };
        let mut local_components: HashMap<String, String> = HashMap::new();
        let mut subsystems: Vec<String> = Vec::new();
        if let Some(elements) = node.child("Elements") {
            for e in &elements.children {
                let name = e
                    .attr("name")
                    .ok_or_else(|| format!("{}: an element of {here} has no name", self.ssd))?;
                match e.name.as_str() {
                    "Component" => {
                        let ty = e.attr("type").unwrap_or("application/x-fmu-sharedlibrary");
                        if ty != "application/x-fmu-sharedlibrary" {
                            return Err(format!(
                                "{}: component `{name}` of {here} is of type {ty}; the composer \
                                 runs FMUs (application/x-fmu-sharedlibrary)",
                                self.ssd
                            ));
                        }
                        let source = e.attr("source").ok_or_else(|| {
                            format!("{}: component `{name}` has no source", self.ssd)
                        })?;
                        let full = flat_name(path, name);
                        flat.components
                            .push((full.clone(), source.trim_start_matches("./").to_string()));
                        let b = self.bindings(e, &format!("component `{name}`"))?;
                        flat.bindings.entry(full.clone()).or_default().extend(b);
                        local_components.insert(name.to_string(), full);
                    }
                    "System" => {
                        let mut sub = path.to_vec();
                        sub.push(name.to_string());
                        self.system(e, &sub, flat)?;
                        subsystems.push(name.to_string());
                    }
                    other => {
                        return Err(format!(
                            "{}: the element {other} `{name}` of {here} is not read (components \
                             and systems are)",
                            self.ssd
                        ))
                    }
                }
            }
        }
        // A system's bindings name `component.variable` (or `sub.component.variable`)
        // relative to it.
        for (name, value) in self.bindings(node, &here)? {
            let parts: Vec<&str> = name.split('.').collect();
            let Some((var, elems)) = parts.split_last().filter(|(_, e)| !e.is_empty()) else {
                return Err(format!(
                    "{}: {here} binds `{name}`: a system's parameter names are \
                     component.variable",
                    self.ssd
                ));
            };
            let mut full_path = path.to_vec();
            full_path.extend(elems[..elems.len() - 1].iter().map(|s| s.to_string()));
            let comp = flat_name(&full_path, elems[elems.len() - 1]);
            if !flat.components.iter().any(|(c, _)| *c == comp) {
                return Err(format!(
                    "{}: {here} binds `{name}`, but it has no component `{}`",
                    self.ssd,
                    elems.join(".")
                ));
            }
            flat.bindings
                .entry(comp)
                .or_default()
                .push((var.to_string(), value));
        }
        if let Some(connections) = node.child("Connections") {
            for c in connections.all("Connection") {
                let end = |element: Option<&str>, connector: Option<&str>| -> Result<End, String> {
                    let connector = connector
                        .ok_or_else(|| {
                            format!("{}: a connection of {here} lacks a connector", self.ssd)
                        })?
                        .to_string();
                    Ok(match element {
                        None | Some("") => End::System(path.to_vec(), connector),
                        Some(e) if local_components.contains_key(e) => {
                            End::Component(local_components[e].clone(), connector)
                        }
                        Some(e) if subsystems.iter().any(|s| s == e) => {
                            let mut p = path.to_vec();
                            p.push(e.to_string());
                            End::System(p, connector)
                        }
                        Some(e) => {
                            return Err(format!(
                                "{}: a connection of {here} names the element `{e}`, which it \
                                 does not have",
                                self.ssd
                            ))
                        }
                    })
                };
                let from = end(c.attr("startElement"), c.attr("startConnector"))?;
                let to = end(c.attr("endElement"), c.attr("endConnector"))?;
                if let Some(t) = c.children.first() {
                    return Err(format!(
                        "{}: the connection {} → {} has a {}: the composer's master couples \
                         values unchanged; remove the transformation (or scale inside a \
                         component)",
                        self.ssd,
                        from.show(),
                        to.show(),
                        t.name
                    ));
                }
                flat.edges.push((from, to));
            }
        }
        Ok(())
    }
}

/// A value as a Modelica expression for the variable `var` of `model`.
fn modelica_value(
    b: &Binding,
    model: &model_description::ModelDescription,
    var: &str,
) -> Result<String, String> {
    Ok(match b {
        Binding::Real(x) => format!("{x:e}"),
        Binding::Integer(n) => n.to_string(),
        Binding::Boolean(v) => v.to_string(),
        Binding::String(s) => format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"")),
        Binding::Enumeration(item) => {
            let ty = match model.variable_named(var).map(|v| &v.kind) {
                Some(VarKind::Enumeration { type_name, .. }) => type_name.clone(),
                Some(_) => return Err(format!("`{var}` is not an enumeration")),
                None => return Err(format!("the FMU has no variable `{var}`")),
            };
            format!("{}.{}", system::written(&ty), system::written(item))
        }
    })
}

/// An imported SSP: the system, and the folder its FMUs were unpacked to (kept while
/// the system is used).
#[derive(Debug)]
pub struct Imported {
    pub system: System,
    /// What the import decided where the SSD is silent (printed by the command line).
    pub notes: Vec<String>,
    _dir: tempfile::TempDir,
}

/// An SSP archive that cannot be read as a system, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ImportError(pub String);

/// Reads the SSP archive `path` as a system.
pub fn import(path: &Path) -> Result<Imported, ImportError> {
    read_archive(path).map_err(ImportError)
}

fn read_archive(path: &Path) -> Result<Imported, String> {
    let (dir, entries) =
        fmu_archive::unpack(path, &fmu_archive::Limits::DEFAULT).map_err(|e| e.to_string())?;
    if !entries.iter().any(|e| e == "SystemStructure.ssd") {
        return Err(format!(
            "{}: not an SSP archive: no SystemStructure.ssd at its root (it has {})",
            path.display(),
            entries
                .iter()
                .take(8)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let root = read_xml(dir.path(), "SystemStructure.ssd", path)?;
    let ssd = format!("{}/SystemStructure.ssd", path.display());
    if root.name != "SystemStructureDescription" {
        return Err(format!(
            "{ssd}: the root element is {}, not ssd:SystemStructureDescription",
            root.name
        ));
    }
    let version = root.attr("version").unwrap_or("");
    if !version.starts_with("1.") {
        return Err(format!(
            "{ssd}: SSP version `{version}`; this reads SSP 1.0"
        ));
    }
    let system_node = root
        .child("System")
        .ok_or_else(|| format!("{ssd}: no ssd:System"))?;
    let name = root
        .attr("name")
        .or(system_node.attr("name"))
        .unwrap_or("SSP")
        .to_string();
    let reader = Reader {
        dir: dir.path(),
        archive: path,
        ssd: ssd.clone(),
    };
    let mut flat = Flat::default();
    reader.system(system_node, &[], &mut flat)?;
    // The FMUs: one catalog type per archive entry.
    let mut catalog = MemoryCatalog::new();
    let mut type_of: HashMap<String, String> = HashMap::new();
    let mut used_types: Vec<String> = Vec::new();
    for (_, source) in &flat.components {
        if type_of.contains_key(source) {
            continue;
        }
        let stem = Path::new(source)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("Fmu");
        let mut ty: String = stem
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        if !ty.starts_with(|c: char| c.is_ascii_alphabetic()) {
            ty.insert(0, 'F');
        }
        while used_types.contains(&ty) {
            ty.push('_');
        }
        let fmu = dir.path().join(source);
        if !fmu.is_file() {
            return Err(format!(
                "{ssd}: a component's source {source} is not in the archive"
            ));
        }
        let entry: FmuEntry =
            system::read_fmu(&fmu).map_err(|e| format!("{}/{source}: {e}", path.display()))?;
        catalog.insert(&ty, entry);
        used_types.push(ty.clone());
        type_of.insert(source.clone(), ty);
    }
    // Each component input: traced back through system connectors to its source.
    let by_target: HashMap<&End, &End> = flat.edges.iter().map(|(f, t)| (t, f)).collect();
    let mut connects = Vec::new();
    for (_, to) in &flat.edges {
        let End::Component(..) = to else { continue };
        let mut from = by_target[to];
        let mut hops = 0;
        while let End::System(p, c) = from {
            if p.is_empty() {
                return Err(format!(
                    "{ssd}: {} is driven by the root system's input {c}: the composer runs \
                     closed systems; connect it to a component's output",
                    to.show()
                ));
            }
            from = by_target.get(from).ok_or_else(|| {
                format!(
                    "{ssd}: {} is connected to {}, which nothing drives",
                    to.show(),
                    from.show()
                )
            })?;
            hops += 1;
            if hops > flat.edges.len() {
                return Err(format!(
                    "{ssd}: the connections to {} form a loop",
                    to.show()
                ));
            }
        }
        connects.push((from.show(), to.show()));
    }
    // The experiment.
    let mut notes = Vec::new();
    let exp = root.child("DefaultExperiment");
    let number = |n: Option<&Node>, key: &str| -> Result<Option<f64>, String> {
        match n.and_then(|n| n.attr(key)) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .map(Some)
                .ok_or_else(|| format!("{ssd}: DefaultExperiment {key} `{v}` is not a number")),
        }
    };
    let start = number(exp, "startTime")?.unwrap_or(0.0);
    let stop = number(exp, "stopTime")?.ok_or_else(|| {
        format!(
            "{ssd}: no DefaultExperiment stopTime: add <ssd:DefaultExperiment startTime=\"0\" \
             stopTime=\"...\"/>"
        )
    })?;
    let step_node = exp
        .and_then(|e| e.child("Annotations"))
        .and_then(|a| {
            a.all("Annotation")
                .find(|x| x.attr("type") == Some(STEP_ANNOTATION))
        })
        .and_then(|a| a.child("Experiment"));
    let step = match number(step_node, "stepSize")? {
        Some(h) => h,
        None => {
            let h = (stop - start) / 500.0;
            notes.push(format!(
                "{ssd} gives no communication step (SSP 1.0 has no attribute for it; the \
                 `{STEP_ANNOTATION}` annotation carries it): using (stop − start)/500 = {}",
                readable::seconds(h)
            ));
            h
        }
    };
    // The system as Modelica text, checked like a .mo file.
    let mut text = format!("model {}\n", system::written(&name));
    for (comp, source) in &flat.components {
        let ty = &type_of[source];
        let model = catalog_model(&catalog, ty);
        let mut mods = Vec::new();
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (var, value) in flat.bindings.get(comp).into_iter().flatten() {
            let v = modelica_value(value, &model, var)
                .map_err(|e| format!("{ssd}: component `{comp}`, parameter `{var}`: {e}"))?;
            // A later binding of the same name wins, as SSP has it.
            match seen.get(var.as_str()) {
                Some(&i) => mods[i] = format!("{} = {v}", system::written(var)),
                None => {
                    seen.insert(var, mods.len());
                    mods.push(format!("{} = {v}", system::written(var)));
                }
            }
        }
        text.push_str(&format!(
            "  {} {}{};\n",
            system::written(ty),
            system::written(comp),
            if mods.is_empty() {
                String::new()
            } else {
                format!("({})", mods.join(", "))
            }
        ));
    }
    text.push_str("equation\n");
    for (from, to) in &connects {
        let w = |e: &str| {
            let (c, v) = e.split_once('.').expect("component.variable");
            format!("{}.{}", system::written(c), system::written(v))
        };
        text.push_str(&format!("  connect({}, {});\n", w(from), w(to)));
    }
    text.push_str(&format!(
        "  annotation(experiment(StartTime = {start:e}, StopTime = {stop:e}, Interval = {step:e}));\nend {};\n",
        system::written(&name)
    ));
    let system =
        system::load_str(&ssd, &text, dir.path(), &catalog).map_err(|d| d.render(false))?;
    Ok(Imported {
        system,
        notes,
        _dir: dir,
    })
}

fn catalog_model(
    catalog: &MemoryCatalog,
    ty: &str,
) -> std::sync::Arc<model_description::ModelDescription> {
    use system::Catalog;
    catalog.find(ty).map(|e| e.model).expect("inserted above")
}

/// Whether `path` names an SSP archive (by its extension).
pub fn is_ssp(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="x" xmlns:ssv="y" version="1.0" name="S">
  <ssd:System name="S">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="a"><ssv:Parameters>
            <ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter>
            <ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:System name="n"><ssd:Elements>
        <ssd:Component name="b" source="resources/B.fmu"/>
      </ssd:Elements>
      <ssd:Connections><ssd:Connection startConnector="i" endElement="b" endConnector="u"/></ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="n" endConnector="i"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>"#;

    /// Parses and flattens an SSD text (no archive: `.ssv` sources are not found).
    fn flatten(text: &str) -> Result<Flat, String> {
        let root = parse_xml("t.ssd", text)?;
        let dir = std::env::temp_dir();
        let reader = Reader {
            dir: &dir,
            archive: Path::new("t.ssp"),
            ssd: "t.ssd".into(),
        };
        let mut flat = Flat::default();
        let system = root.child("System").ok_or("no System")?;
        reader.system(system, &[], &mut flat)?;
        Ok(flat)
    }

    #[test]
    fn the_reference_ssd_flattens() {
        let flat = flatten(SSD).unwrap();
        let names: Vec<&str> = flat.components.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(names, ["a", "n_b"]);
        assert_eq!(flat.bindings["a"][0], ("k".to_string(), Binding::Real(2.5)));
        assert_eq!(flat.edges.len(), 2);
        let deep = "<a>".repeat(MAX_DEPTH + 2);
        assert!(parse_xml("d", &deep).unwrap_err().contains("deeper"));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(
            std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1500)
        ))]

        /// Bytes of the reference SSD replaced, deleted or inserted: an Err or a flat
        /// system, never a panic.
        #[test]
        fn mutated_ssds_never_panic(edits in proptest::collection::vec(
            (0usize..SSD.len(), 0u8..3, proptest::char::any()), 1..8)
        ) {
            let mut text: Vec<char> = SSD.chars().collect();
            for (at, kind, c) in edits {
                let at = at % text.len().max(1);
                match kind {
                    0 => text[at] = c,
                    1 => { text.remove(at); }
                    _ => text.insert(at, c),
                }
                if text.is_empty() { text.push('<'); }
            }
            let s: String = text.into_iter().collect();
            let _ = flatten(&s);
        }

        /// Random text: never a panic.
        #[test]
        fn random_text_never_panics(s in "\\PC{0,400}") {
            let _ = flatten(&s);
        }
    }
}

//! SSP 1.0 export: a system as an `.ssp` archive, `SystemStructure.ssd` with its
//! components (each FMU under `resources/`), their input and output connectors, the
//! connections, the start values as inline parameter bindings and the experiment's
//! start and stop time (the communication step in a `composer.experiment`
//! annotation, which SSP 1.0's DefaultExperiment has no attribute for).
//!
//! Every component's binding is one `ssv:ParameterSet` named [`PARAMETER_SET`]: a host
//! that applies one named set (Ecos) applies them all, one that takes each component's
//! first (libcosim) the same. A value takes the form of its FMU variable: an
//! Enumeration's is `ssv:Enumeration` (its item), an Integer's `ssv:Integer`, so the
//! FMUs' Integer form (`cargo xtask fmu --integer-enums`) gives an archive of Integers
//! only, which hosts that read no enumeration load.

use crate::{System, Value};
use model_description::{Causality, VarKind};
use std::io::Write;
use std::path::Path;

/// The name of every component's parameter set.
pub const PARAMETER_SET: &str = "start";

/// The annotation type that carries the communication step.
pub const STEP_ANNOTATION: &str = "composer.experiment";

/// Text for a double-quoted XML attribute (the one escaper, modelDescription's).
fn esc(s: &str) -> String {
    model_description::escape_attr(s)
}

fn real(x: f64) -> String {
    // Shortest round-trip digits: the value reads back to the same double.
    format!("{x:e}")
}

/// The text of `SystemStructure.ssd` for `system`, with each component's FMU at
/// `resources/<Type>.fmu`.
pub fn ssd(system: &System) -> String {
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<ssd:SystemStructureDescription \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         version=\"1.0\" name=\"{}\" generationTool=\"composer\">\n",
        esc(&system.name)
    ));
    x.push_str(&format!("  <ssd:System name=\"{}\"", esc(&system.name)));
    if let Some(d) = &system.description {
        x.push_str(&format!(" description=\"{}\"", esc(d)));
    }
    x.push_str(">\n    <ssd:Elements>\n");
    for c in &system.components {
        x.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" \
             source=\"resources/{}.fmu\">\n",
            esc(&c.name),
            esc(&c.type_name)
        ));
        // SSP 1.0 wants at least one child in <Connectors> and <Connections>: an empty
        // list is left out.
        let mut connectors = String::new();
        for v in &c.model.variables {
            let kind = match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                Causality::Parameter => "parameter",
                _ => continue,
            };
            let ty = match &v.kind {
                VarKind::Real { .. } => "<ssc:Real/>".to_string(),
                VarKind::Integer { .. } => "<ssc:Integer/>".to_string(),
                VarKind::Boolean { .. } => "<ssc:Boolean/>".to_string(),
                VarKind::String { .. } => "<ssc:String/>".to_string(),
                VarKind::Enumeration { type_name, .. } => {
                    format!("<ssc:Enumeration name=\"{}\"/>", esc(type_name))
                }
            };
            connectors.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\">{ty}</ssd:Connector>\n",
                esc(&v.name)
            ));
        }
        if !connectors.is_empty() {
            x.push_str(&format!(
                "        <ssd:Connectors>\n{connectors}        </ssd:Connectors>\n"
            ));
        }
        if !c.start_values.is_empty() {
            x.push_str(
                "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            \
                 <ssd:ParameterValues>\n",
            );
            x.push_str(&format!(
                "              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">\n                \
                 <ssv:Parameters>\n"
            ));
            for sv in &c.start_values {
                let value = match &sv.value {
                    Value::Real(r) => format!("<ssv:Real value=\"{}\"/>", real(*r)),
                    Value::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
                    Value::Boolean(b) => format!("<ssv:Boolean value=\"{b}\"/>"),
                    Value::String(s) => format!("<ssv:String value=\"{}\"/>", esc(s)),
                    Value::Enumeration { item, .. } => {
                        format!("<ssv:Enumeration value=\"{}\"/>", esc(item))
                    }
                };
                x.push_str(&format!(
                    "                  <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>\n",
                    esc(&sv.name)
                ));
            }
            x.push_str(
                "                </ssv:Parameters>\n              </ssv:ParameterSet>\n            \
                 </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        \
                 </ssd:ParameterBindings>\n",
            );
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n");
    if !system.connections.is_empty() {
        x.push_str("    <ssd:Connections>\n");
    }
    for k in &system.connections {
        x.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" \
             endConnector=\"{}\"/>\n",
            esc(&system.components[k.from.component].name),
            esc(&k.from.variable),
            esc(&system.components[k.to.component].name),
            esc(&k.to.variable)
        ));
    }
    if !system.connections.is_empty() {
        x.push_str("    </ssd:Connections>\n");
    }
    let e = system.experiment;
    x.push_str("  </ssd:System>\n");
    x.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"{STEP_ANNOTATION}\"><Experiment stepSize=\"{}\"/></ssc:Annotation>\n    \
         </ssd:Annotations>\n  </ssd:DefaultExperiment>\n",
        real(e.start_time),
        real(e.stop_time),
        real(e.interval)
    ));
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// An SSP archive that could not be written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ExportError(pub String);

/// Writes `system` as the SSP archive `out` (to `out.part`, renamed when complete).
pub fn export(system: &System, out: &Path) -> Result<(), ExportError> {
    write_archive(system, out).map_err(ExportError)
}

fn write_archive(system: &System, out: &Path) -> Result<(), String> {
    let part = out.with_extension("ssp.part");
    let result = (|| -> Result<(), String> {
        let file = std::fs::File::create(&part).map_err(|e| format!("{}: {e}", part.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default();
        let err = |e: &dyn std::fmt::Display| format!("{}: {e}", out.display());
        zip.start_file("SystemStructure.ssd", options)
            .map_err(|e| err(&e))?;
        zip.write_all(ssd(system).as_bytes()).map_err(|e| err(&e))?;
        let mut done = std::collections::BTreeSet::new();
        for c in &system.components {
            if !done.insert(c.type_name.clone()) {
                continue;
            }
            if !c.fmu.is_file() {
                return Err(format!(
                    "component `{}`: {} is not an .fmu file (an SSP archive carries packed FMUs)",
                    c.name,
                    c.fmu.display()
                ));
            }
            let bytes = std::fs::read(&c.fmu).map_err(|e| format!("{}: {e}", c.fmu.display()))?;
            zip.start_file(
                format!("resources/{}.fmu", c.type_name),
                zip::write::SimpleFileOptions::default()
                    .compression_method(zip::CompressionMethod::Stored),
            )
            .map_err(|e| err(&e))?;
            zip.write_all(&bytes).map_err(|e| err(&e))?;
        }
        zip.finish().map_err(|e| err(&e))?;
        std::fs::rename(&part, out).map_err(|e| format!("{}: {e}", out.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&part);
    }
    result
}

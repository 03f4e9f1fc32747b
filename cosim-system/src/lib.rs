//! The system language: a co-simulation system written as a Modelica model (a subset
//! of Modelica; grammar and rules in `SYSTEM_LANGUAGE.md`), read into a
//! validated [`System`]; SSP 1.0 archives written from it ([`ssp`]) and read into it
//! ([`ssp_import`]).
//!
//! ```modelica
//! model ClosedLoop "the 3D closed loop"
//!   parameter Integer seed = 1 "the plant's random stream";
//!   AtomCavity plant(motion = Motion.three_d, seed = seed);
//!   FeedbackController controller(strategy = Strategy.wait_cycle);
//! equation
//!   connect(plant.transmission, controller.transmission);
//!   connect(controller.drive, plant.drive);
//!   annotation(experiment(StartTime = 0, StopTime = 5e-3, Interval = 1e-6));
//! end ClosedLoop;
//! ```
//!
//! A component's type names an FMU, found through a [`Catalog`] (on the command line a
//! [`SearchPath`]); the components step in their declaration order (Gauss–Seidel: each
//! sees the outputs of those declared before it from the same step). Every problem is a
//! [`Diagnostic`] with its file, line and column, the offending text and a hint.

mod ast;
pub mod catalog;
mod connect;
pub mod diagnostics;
mod eval;
mod experiment;
mod lexer;
mod parser;
mod resolve;
mod value;

pub mod ssp;
pub mod ssp_import;

pub use catalog::{read_fmu, Catalog, CatalogError, FmuEntry, MemoryCatalog, SearchPath};
pub use diagnostics::{Diagnostic, Diagnostics, Kind, Severity, Source};
pub use lexer::written;
pub use value::{real, Value};

use model_description::ModelDescription;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A validated system: what a master needs to load, connect and step the FMUs.
#[derive(Clone, Debug)]
pub struct System {
    /// The model's name.
    pub name: String,
    /// The model's description string.
    pub description: Option<String>,
    /// The components in declaration order, which is the Gauss–Seidel stepping order.
    pub components: Vec<Component>,
    /// Output → input, in the order of the `connect` equations.
    pub connections: Vec<Connection>,
    /// The simulated interval and the communication step.
    pub experiment: Experiment,
    /// The system's own parameters, evaluated, in declaration order.
    pub parameters: Vec<(String, Value)>,
    /// What loaded but looks unintended (e.g. an input fed by nothing).
    pub warnings: Diagnostics,
    origin: Option<Origin>,
}

/// What [`System::set`] re-resolves from.
#[derive(Clone, Debug)]
struct Origin {
    source: Arc<Source>,
    model: Arc<ast::Model>,
    dir: PathBuf,
    overrides: Vec<resolve::Override>,
    catalog: MemoryCatalog,
}

/// One FMU instance of the system.
#[derive(Clone, Debug)]
pub struct Component {
    /// The instance name (`plant`).
    pub name: String,
    /// The type, which is the FMU's model name (`AtomCavity`).
    pub type_name: String,
    /// The declaration's description string.
    pub description: Option<String>,
    /// Where the FMU is.
    pub fmu: PathBuf,
    /// The FMU's GUID (FMI 2.0) or instantiationToken (FMI 3.0).
    pub guid: String,
    /// The FMU's `fmiVersion` (`2.0`, `3.0`).
    pub fmi_version: String,
    /// The FMU's model description.
    pub model: Arc<ModelDescription>,
    /// The start values the system sets, in the order written (overrides last).
    pub start_values: Vec<StartValue>,
    /// The rules of FMI 2.0 the FMU's description breaks (see [`FmuEntry::rule_breaks`]).
    pub rule_breaks: Vec<String>,
}

/// A system's file and its overrides ([`System::source`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SystemSource {
    /// The file's name as diagnostics show it.
    pub name: String,
    pub text: String,
    /// The `--set` assignments applied, in order (`seed=7`).
    pub overrides: Vec<String>,
}

/// A start value the system sets on a component's parameter or input.
#[derive(Clone, Debug, PartialEq)]
pub struct StartValue {
    pub name: String,
    pub value_reference: u32,
    pub value: Value,
}

/// One end of a connection.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Endpoint {
    /// Index into [`System::components`].
    pub component: usize,
    /// The variable's name.
    pub variable: String,
    /// The variable's value reference.
    pub value_reference: u32,
}

/// An output feeding an input: after `from`'s component steps, the master copies the
/// value to `to`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    /// An output.
    pub from: Endpoint,
    /// An input.
    pub to: Endpoint,
}

/// `annotation(experiment(...))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// t0 \[s\] (`StartTime`, 0 when not given).
    pub start_time: f64,
    /// t_end \[s\] (`StopTime`).
    pub stop_time: f64,
    /// The communication step h \[s\] (`Interval`).
    pub interval: f64,
    /// The relative tolerance every FMU gets in fmi2SetupExperiment (`Tolerance`, or
    /// `composer run --tolerance`); `None`: each FMU's own DefaultExperiment tolerance,
    /// and none where it declares none.
    pub tolerance: Option<f64>,
}

impl Experiment {
    /// The number of communication steps, (t_end − t0)/h (a whole number by validation).
    pub fn steps(&self) -> u64 {
        ((self.stop_time - self.start_time) / self.interval).round() as u64
    }
}

/// Reads and validates the system file at `path`.
pub fn load(path: &Path, catalog: &dyn Catalog) -> Result<System, Diagnostics> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        let source = Source::new(name.clone(), "");
        Diagnostics::from(
            Diagnostic::error(
                Kind::Unreadable,
                &source,
                0..0,
                format!("cannot read the system file {name}: {e}"),
            )
            .hint("check the path"),
        )
    })?;
    let dir = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    load_str(&name, &text, &dir, catalog)
}

/// Validates a system given as text; `name` is shown in diagnostics, and `dir` is where
/// relative FMU paths start.
pub fn load_str(
    name: &str,
    text: &str,
    dir: &Path,
    catalog: &dyn Catalog,
) -> Result<System, Diagnostics> {
    let source = Source::new(name, text);
    let model = Arc::new(parser::parse_model(&source)?);
    build(source, model, dir.to_path_buf(), Vec::new(), catalog)
}

fn build(
    source: Arc<Source>,
    model: Arc<ast::Model>,
    dir: PathBuf,
    overrides: Vec<resolve::Override>,
    catalog: &dyn Catalog,
) -> Result<System, Diagnostics> {
    let (system, diags) = resolve::resolve(&model, &source, &dir, &overrides, catalog);
    let mut system = system.ok_or(diags.clone())?;
    let mut memory = MemoryCatalog::new();
    for c in &system.components {
        memory.insert(
            &c.type_name,
            FmuEntry {
                path: c.fmu.clone(),
                model: Arc::clone(&c.model),
                guid: c.guid.clone(),
                fmi_version: c.fmi_version.clone(),
                rule_breaks: c.rule_breaks.clone(),
            },
        );
    }
    system.warnings = diags;
    system.origin = Some(Origin {
        source,
        model,
        dir,
        overrides,
        catalog: memory,
    });
    Ok(system)
}

impl System {
    /// Applies an override as the command line's `--set` gives it: `seed=7` sets a
    /// parameter of the system (everything that uses it follows), `plant.seed=7` a
    /// component's parameter or input. The value is an expression over the system's
    /// parameters, validated as a modification in the file is; on an error the system
    /// is unchanged.
    pub fn set(&mut self, assignment: &str) -> Result<(), Diagnostics> {
        let origin = self
            .origin
            .as_ref()
            .expect("a loaded system keeps its origin");
        let source = Source::new("--set", assignment);
        let (target, value) = parser::parse_assignment(&source)?;
        let mut overrides = origin.overrides.clone();
        overrides.push(resolve::Override {
            source,
            target,
            value,
        });
        *self = build(
            Arc::clone(&origin.source),
            Arc::clone(&origin.model),
            origin.dir.clone(),
            overrides,
            &origin.catalog,
        )?;
        Ok(())
    }

    /// The system file this system was read from and the overrides applied since, in
    /// order (`None` for a system imported from SSP, which keeps no source): loading the
    /// text again ([`load_str`]) against the same FMUs and applying the overrides with
    /// [`System::set`] gives this system.
    pub fn source(&self) -> Option<SystemSource> {
        let o = self.origin.as_ref()?;
        Some(SystemSource {
            name: o.source.name().to_owned(),
            text: o.source.text().to_owned(),
            overrides: o
                .overrides
                .iter()
                .map(|ov| ov.source.text().to_owned())
                .collect(),
        })
    }

    /// What the system's parameter `name` sets: (component index, variable name) of every
    /// start value that changes when the system is resolved again with the parameter
    /// changed (directly or through an expression). `Err` if there is no such parameter,
    /// or the system was not read from a system file (an imported SSP keeps no parameters
    /// of its own).
    pub fn bindings(&self, name: &str) -> Result<Vec<(usize, String)>, String> {
        let value = self
            .parameter(name)
            .ok_or_else(|| format!("the system has no parameter `{name}`"))?;
        if self.origin.is_none() {
            return Err(format!(
                "`{name}`: an imported system keeps no parameters of its own"
            ));
        }
        let changed = match value {
            Value::Real(x) => Value::Real(if *x == 0.0 { 1.0 } else { x * 2.0 + 1.0 }),
            Value::Integer(x) => Value::Integer(x.wrapping_add(1)),
            Value::Boolean(b) => Value::Boolean(!b),
            Value::String(s) => Value::String(format!("{s}_")),
            Value::Enumeration { .. } => {
                return Err(format!(
                    "`{name}`: an enumeration parameter (set it with --set at export)"
                ))
            }
        };
        let mut probe = self.clone();
        // A Value displays as the system language writes it.
        probe
            .set(&format!("{name}={changed}"))
            .map_err(|d| format!("`{name}`: {d}"))?;
        let mut out = Vec::new();
        for (i, (before, after)) in self.components.iter().zip(&probe.components).enumerate() {
            for a in &after.start_values {
                if self.start_value(&before.name, &a.name) != Some(&a.value) {
                    out.push((i, a.name.clone()));
                }
            }
        }
        Ok(out)
    }

    /// The component called `name`.
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// The value the system sets on `component.variable`, if it sets one.
    pub fn start_value(&self, component: &str, variable: &str) -> Option<&Value> {
        self.component(component)?
            .start_values
            .iter()
            .find(|s| s.name == variable)
            .map(|s| &s.value)
    }

    /// The value of one of the system's own parameters.
    pub fn parameter(&self, name: &str) -> Option<&Value> {
        self.parameters
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

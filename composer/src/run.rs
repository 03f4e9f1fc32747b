//! One run of a system: its FMUs loaded through `fmi2-import`, instantiated, given their
//! start values, coupled by the master and recorded as CSV.

use crate::fmi_slave::FmiSlave;
use crate::master::{Component, Connection, Ended, Experiment, Kind, Master, MasterError, Scheme};
use crate::system::{self, System};
use fmi2_import::Fmu;
use model_description::{Causality, ModelDescription, VarKind};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The FMI base type a variable travels as.
pub fn kind_of(kind: &VarKind) -> Kind {
    match kind {
        VarKind::Real { .. } => Kind::Real,
        VarKind::Integer { .. } | VarKind::Enumeration { .. } => Kind::Integer,
        VarKind::Boolean { .. } => Kind::Boolean,
        VarKind::String { .. } => Kind::String,
    }
}

/// The FMUs of a process, each extracted and loaded once and shared by every instance.
#[derive(Debug, Default)]
pub struct FmuCache {
    fmus: HashMap<PathBuf, Fmu>,
}

impl FmuCache {
    /// The loaded FMU at `path` (opened on first use).
    pub fn get(&mut self, path: &Path) -> Result<Fmu, RunError> {
        if let Some(f) = self.fmus.get(path) {
            return Ok(f.clone());
        }
        let fmu = Fmu::open(path).map_err(|e| RunError::Load {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        self.fmus.insert(path.to_owned(), fmu.clone());
        Ok(fmu)
    }
}

/// What went wrong in a run.
#[derive(Debug)]
pub enum RunError {
    /// An FMU could not be opened or loaded.
    Load { path: PathBuf, message: String },
    /// An FMU does not match what the system file was checked against.
    Mismatch { component: String, message: String },
    /// fmi2Instantiate failed.
    Instantiate { component: String, message: String },
    /// A start value was refused.
    StartValue {
        component: String,
        variable: String,
        message: String,
    },
    /// A `--record` name that is no variable.
    Record { name: String, message: String },
    /// The master failed.
    Master(MasterError),
    /// Writing the results.
    Output { path: PathBuf, message: String },
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Load { path, message } => {
                write!(f, "cannot load the FMU {}: {message}", path.display())
            }
            RunError::Mismatch { component, message } => {
                write!(f, "component `{component}`: {message}")
            }
            RunError::Instantiate { component, message } => {
                write!(f, "component `{component}`: {message}")
            }
            RunError::StartValue {
                component,
                variable,
                message,
            } => write!(
                f,
                "component `{component}`: setting the start value of `{variable}` failed: \
                 {message}"
            ),
            RunError::Record { name, message } => write!(f, "--record {name}: {message}"),
            RunError::Master(e) => write!(f, "{e}"),
            RunError::Output { path, message } => {
                write!(f, "cannot write {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for RunError {}

impl From<MasterError> for RunError {
    fn from(e: MasterError) -> Self {
        RunError::Master(e)
    }
}

/// One recorded column: `component.variable`.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub component: usize,
    pub value_reference: u32,
    pub kind: Kind,
    pub name: String,
}

/// The columns for `--record comp.var,...`, or every output of every component.
pub fn columns(system: &System, record: &[String]) -> Result<Vec<Column>, RunError> {
    let column = |ci: usize, v: &model_description::ScalarVariable| Column {
        component: ci,
        value_reference: v.value_reference,
        kind: kind_of(&v.kind),
        name: format!("{}.{}", system.components[ci].name, v.name),
    };
    if record.is_empty() {
        let mut out = Vec::new();
        for (ci, c) in system.components.iter().enumerate() {
            for v in c
                .model
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
            {
                out.push(column(ci, v));
            }
        }
        return Ok(out);
    }
    record
        .iter()
        .map(|name| {
            let (comp, var) = name.split_once('.').ok_or_else(|| RunError::Record {
                name: name.clone(),
                message: "write it as component.variable, e.g. plant.rho".into(),
            })?;
            let ci = system
                .components
                .iter()
                .position(|c| c.name == comp)
                .ok_or_else(|| RunError::Record {
                    name: name.clone(),
                    message: format!(
                        "the system has no component `{comp}`; it has {}",
                        system
                            .components
                            .iter()
                            .map(|c| format!("`{}`", c.name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })?;
            let md: &ModelDescription = &system.components[ci].model;
            let v = md.variable_named(var).ok_or_else(|| RunError::Record {
                name: name.clone(),
                message: format!(
                    "{} has no variable `{var}`{}",
                    system.components[ci].type_name,
                    system::diagnostics::did_you_mean(
                        var,
                        md.variables.iter().map(|v| v.name.as_str())
                    )
                    .map_or(String::new(), |s| format!("; did you mean `{s}`?"))
                ),
            })?;
            Ok(column(ci, v))
        })
        .collect()
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    pub scheme: Scheme,
    /// Columns to record (empty: every output).
    pub record: Vec<String>,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    pub ended: Ended,
    /// Time of the last communication point \[s\].
    pub end_time: f64,
    pub steps: u64,
    /// The component that ended the run, if one did.
    pub ended_by: Option<String>,
    /// From a component with `triggered`, `trigger_time` and `switch_count` outputs (the
    /// controller): its trigger time \[s\] and level changes after the trigger.
    pub trigger_time: Option<f64>,
    pub switches_after_trigger: Option<i32>,
}

impl RunSummary {
    /// Dwell from the trigger to the end of the run \[s\] (to the stop time if the run was
    /// not ended by a component: then it is a lower bound).
    pub fn dwell(&self) -> Option<f64> {
        self.trigger_time.map(|t0| self.end_time - t0)
    }
}

impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.ended_by {
            Some(c) => write!(f, "`{c}` ended the run at t = {:e} s", self.end_time)?,
            None => write!(f, "reached the stop time {:e} s", self.end_time)?,
        }
        write!(f, " ({} steps)", self.steps)?;
        match (self.trigger_time, self.dwell()) {
            (Some(t0), Some(d)) => {
                write!(
                    f,
                    "; triggered at {:.1} us, dwell {:.1} us",
                    t0 * 1e6,
                    d * 1e6
                )?;
                if self.ended_by.is_none() {
                    write!(f, " (still trapped at the stop time)")?;
                }
            }
            _ => write!(f, "; no trigger")?,
        }
        if let (Some(s), Some(_)) = (self.switches_after_trigger, self.trigger_time) {
            write!(f, ", {s} switches after the trigger")?;
        }
        Ok(())
    }
}

/// Builds the master of `system`: every component instantiated from `cache` with its start
/// values set, the connections typed, the experiment's integer ticks.
pub fn build(system: &System, cache: &mut FmuCache, scheme: Scheme) -> Result<Master, RunError> {
    let slaves = instantiate(system, cache)?;
    Ok(assemble(
        system,
        slaves
            .into_iter()
            .map(|s| Box::new(s) as Box<dyn crate::master::Slave>)
            .collect(),
        scheme,
    ))
}

/// Every component of `system` instantiated from `cache` with its start values set, in
/// the stepping order (the first half of [`build`]).
pub fn instantiate(system: &System, cache: &mut FmuCache) -> Result<Vec<FmiSlave>, RunError> {
    let mut slaves = Vec::with_capacity(system.components.len());
    for c in &system.components {
        let fmu = cache.get(&c.fmu)?;
        if fmu.guid() != c.guid {
            return Err(RunError::Mismatch {
                component: c.name.clone(),
                message: format!(
                    "{} changed since the system was checked (GUID {} now, {} then); run again",
                    c.fmu.display(),
                    fmu.guid(),
                    c.guid
                ),
            });
        }
        let inst = fmu
            .instantiate(&c.name)
            .map_err(|e| RunError::Instantiate {
                component: c.name.clone(),
                message: e.to_string(),
            })?;
        let mut slave = FmiSlave::new(inst);
        for sv in &c.start_values {
            crate::master::Slave::set(&mut slave, sv.value_reference, &sv.value).map_err(|e| {
                RunError::StartValue {
                    component: c.name.clone(),
                    variable: sv.name.clone(),
                    message: format!(
                        "{}{}",
                        e.message,
                        e.last_log.map_or(String::new(), |l| format!(" ({l})"))
                    ),
                }
            })?;
        }
        slaves.push(slave);
    }
    Ok(slaves)
}

/// The master of `system` over `slaves`, one per component in the stepping order (the
/// second half of [`build`]): the connections typed, the experiment's integer ticks.
pub fn assemble(
    system: &System,
    slaves: Vec<Box<dyn crate::master::Slave>>,
    scheme: Scheme,
) -> Master {
    assert_eq!(
        slaves.len(),
        system.components.len(),
        "one slave per component"
    );
    let components = system
        .components
        .iter()
        .zip(slaves)
        .map(|(c, slave)| Component {
            name: c.name.clone(),
            slave,
        })
        .collect();
    let connections = system
        .connections
        .iter()
        .map(|c| {
            let v = system.components[c.from.component]
                .model
                .variable(c.from.value_reference)
                .expect("a resolved connection names a variable of its FMU");
            Connection {
                from: (c.from.component, c.from.value_reference),
                to: (c.to.component, c.to.value_reference),
                kind: kind_of(&v.kind),
            }
        })
        .collect();
    let e = system.experiment;
    Master::new(
        components,
        connections,
        scheme,
        Experiment {
            start: e.start_time,
            stop: e.stop_time,
            step: e.interval,
        },
    )
}

/// The CSV text of one value (Reals in Rust's shortest round-trip form, so a reader gets
/// the exact bits back; Booleans as 0/1).
fn cell(v: &crate::master::Value, out: &mut String) {
    use crate::master::Value;
    use std::fmt::Write as _;
    let _ = match v {
        Value::Real(x) => write!(out, "{x}"),
        Value::Integer(x) | Value::Enumeration { value: x, .. } => write!(out, "{x}"),
        Value::Boolean(b) => write!(out, "{}", u8::from(*b)),
        Value::String(s) => write!(out, "\"{}\"", s.replace('"', "\"\"")),
    };
}

/// Runs `system`, writing the CSV to `out` (the header `time,component.variable,...`,
/// then one row per communication point). Returns the summary.
pub fn run(
    system: &System,
    cache: &mut FmuCache,
    options: &RunOptions,
    out: &mut dyn Write,
) -> Result<RunSummary, RunError> {
    let columns = columns(system, &options.record)?;
    let mut master = build(system, cache, options.scheme)?;
    master.initialize()?;
    let header: Vec<&str> = std::iter::once("time")
        .chain(columns.iter().map(|c| c.name.as_str()))
        .collect();
    let write_err = |e: std::io::Error| MasterError {
        component: "composer".into(),
        call: "writing the CSV".into(),
        time: f64::NAN,
        message: e.to_string(),
        last_log: None,
    };
    writeln!(out, "{}", header.join(",")).map_err(write_err)?;
    let mut line = String::new();
    let mut last = (0u64, system.experiment.start_time);
    let ended = master.run(|n, t, m| {
        line.clear();
        cell(&crate::master::Value::Real(t), &mut line);
        for c in &columns {
            line.push(',');
            cell(&m.get(c.component, c.value_reference, c.kind)?, &mut line);
        }
        line.push('\n');
        out.write_all(line.as_bytes()).map_err(write_err)?;
        last = (n, t);
        Ok(())
    })?;
    out.flush().map_err(write_err)?;
    Ok(summarize(system, &mut master, ended, last)?)
}

/// The summary: how the run ended, and the trigger of any component that has one.
fn summarize(
    system: &System,
    master: &mut Master,
    ended: Ended,
    (steps, end_time): (u64, f64),
) -> Result<RunSummary, MasterError> {
    let ended_by = match ended {
        Ended::Terminated { component, .. } => Some(system.components[component].name.clone()),
        Ended::StopTime => None,
    };
    let mut summary = RunSummary {
        ended,
        end_time,
        steps,
        ended_by,
        trigger_time: None,
        switches_after_trigger: None,
    };
    for (ci, c) in system.components.iter().enumerate() {
        let out = |name: &str| {
            c.model
                .variable_named(name)
                .filter(|v| v.causality == Causality::Output)
                .map(|v| (v.value_reference, kind_of(&v.kind)))
        };
        let (Some(triggered), Some(time), Some(count)) =
            (out("triggered"), out("trigger_time"), out("switch_count"))
        else {
            continue;
        };
        use crate::master::Value;
        if master.get(ci, triggered.0, triggered.1)? == Value::Boolean(true) {
            if let Value::Real(t0) = master.get(ci, time.0, time.1)? {
                summary.trigger_time = Some(t0);
            }
            if let Value::Integer(n) = master.get(ci, count.0, count.1)? {
                // The trigger's own exlo -> high change is not a switch of the strategy.
                summary.switches_after_trigger = Some(n - 1);
            }
        }
        break;
    }
    Ok(summary)
}

/// Runs `system` into the file `path`: written to `path.part` and renamed when the run
/// completes, so a failed run leaves no file that looks complete (its rows up to the
/// failure stay in `path.part`, named in the error).
pub fn run_to_file(
    system: &System,
    cache: &mut FmuCache,
    options: &RunOptions,
    path: &Path,
) -> Result<RunSummary, RunError> {
    let part = {
        let mut p = path.as_os_str().to_owned();
        p.push(".part");
        PathBuf::from(p)
    };
    let file = std::fs::File::create(&part).map_err(|e| RunError::Output {
        path: part.clone(),
        message: e.to_string(),
    })?;
    let mut w = std::io::BufWriter::new(file);
    let summary = match run(system, cache, options, &mut w) {
        Ok(s) => s,
        Err(e) => {
            drop(w);
            return Err(match e {
                RunError::Master(mut m) => {
                    m.message = format!(
                        "{}; the rows up to the failure are in {}",
                        m.message,
                        part.display()
                    );
                    RunError::Master(m)
                }
                other => {
                    let _ = std::fs::remove_file(&part);
                    other
                }
            });
        }
    };
    drop(w);
    std::fs::rename(&part, path).map_err(|e| RunError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    Ok(summary)
}

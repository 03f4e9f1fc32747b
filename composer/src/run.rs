//! One run of a system: its master built ([`crate::build`]), stepped to the stop time or
//! until a component ends it, recorded as CSV or Arrow IPC ([`crate::record`],
//! [`crate::sink`]), and summed up in one line, to which a study may add what it reads
//! at the end ([`EndReport`]).

use crate::build::build;
use crate::record::{columns, Recorder};
use crate::sink::{CsvSink, Format, Sink};
use cosim_master::fmus::{FmuCache, LoadError};
use cosim_master::{Ended, Master, MasterError, Scheme};
use cosim_system::System;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What went wrong in a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An FMU could not be opened or loaded.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// An FMU does not match what the system file was checked against.
    #[error("component `{component}`: {message}")]
    Mismatch { component: String, message: String },
    /// fmi2Instantiate failed.
    #[error("component `{component}`: {message}")]
    Instantiate { component: String, message: String },
    /// A start value was refused.
    #[error("component `{component}`: setting the start value of `{variable}` failed: {message}")]
    StartValue {
        component: String,
        variable: String,
        message: String,
    },
    /// A system parameter that could not be set (e.g. an ensemble's `seed`).
    #[error("{0}")]
    Parameter(String),
    /// A `--record` name that is no variable.
    #[error("--record {name}: {message}")]
    Record { name: String, message: String },
    /// The master failed.
    #[error(transparent)]
    Master(#[from] MasterError),
    /// Writing the results.
    #[error("cannot write {}: {message}", path.display())]
    Output { path: PathBuf, message: String },
}

/// What a study reads from a run at its end, for the run's summary line (the paper's
/// study: the trigger, the dwell and the switches of a feedback controller).
pub trait EndReport: Send + Sync + std::fmt::Debug {
    /// The text to add to the summary, if this system has what the report reads.
    fn report(
        &self,
        system: &System,
        master: &mut Master,
        summary: &RunSummary,
    ) -> Result<Option<String>, MasterError>;
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    pub scheme: Scheme,
    /// Columns to record (empty: every output).
    pub record: Vec<String>,
    /// What is added to the summary at the end of the run.
    pub end_reports: Vec<Arc<dyn EndReport>>,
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
    /// What the [`EndReport`]s of [`RunOptions`] added, in their order.
    pub notes: Vec<String>,
}

impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let end = readable::seconds(self.end_time);
        match &self.ended_by {
            Some(c) => write!(f, "`{c}` ended the run at t = {end}")?,
            None => write!(f, "reached the stop time {end}")?,
        }
        write!(f, " ({} steps)", self.steps)?;
        for note in &self.notes {
            write!(f, "; {note}")?;
        }
        Ok(())
    }
}

/// Runs `system`, writing the CSV to `out` (the header `time,component.variable,...`,
/// then one row per communication point). Returns the summary.
pub fn run(
    system: &System,
    cache: &mut FmuCache,
    options: &RunOptions,
    out: &mut dyn Write,
) -> Result<RunSummary, RunError> {
    run_into(system, cache, options, &mut CsvSink::new(out))
}

/// Runs `system`, its rows into `sink` (finished also when the run fails, so the rows
/// up to the failure stay readable). Returns the summary.
pub fn run_into(
    system: &System,
    cache: &mut FmuCache,
    options: &RunOptions,
    sink: &mut dyn Sink,
) -> Result<RunSummary, RunError> {
    let columns = columns(system, &options.record)?;
    let mut master = build(system, cache, options.scheme)?;
    master.initialize()?;
    let write_err = |e: std::io::Error| MasterError {
        component: "composer".into(),
        call: "writing the results".into(),
        time: f64::NAN,
        message: e.to_string(),
        last_log: None,
    };
    sink.header(&columns).map_err(write_err)?;
    let mut recorder = Recorder::new(&columns);
    let mut last = (0u64, system.experiment.start_time);
    let ended = master.run(|n, t, m| {
        recorder.read(&columns, m)?;
        sink.row(t, &mut recorder).map_err(write_err)?;
        last = (n, t);
        Ok(())
    });
    let finished = sink.finish().map_err(write_err);
    let ended = ended?;
    finished?;
    let (steps, end_time) = last;
    let mut summary = RunSummary {
        ended_by: match ended {
            Ended::Terminated { component, .. } => Some(system.components[component].name.clone()),
            Ended::StopTime => None,
        },
        ended,
        end_time,
        steps,
        notes: Vec::new(),
    };
    for r in &options.end_reports {
        if let Some(note) = r.report(system, &mut master, &summary)? {
            summary.notes.push(note);
        }
    }
    Ok(summary)
}

/// Runs `system` into the file `path`, CSV or Arrow IPC as its extension says
/// ([`Format::of`]): written to `path.part` and renamed when the run completes, so a
/// failed run leaves no file that looks complete (its rows up to the failure stay in
/// `path.part`, named in the error).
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
    let format = Format::of(path).map_err(|message| RunError::Output {
        path: path.to_owned(),
        message,
    })?;
    let file = std::fs::File::create(&part).map_err(|e| RunError::Output {
        path: part.clone(),
        message: e.to_string(),
    })?;
    let mut w = std::io::BufWriter::new(file);
    let result = run_into(system, cache, options, &mut *format.sink(&mut w));
    let summary = match result {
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

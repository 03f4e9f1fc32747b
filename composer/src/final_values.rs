//! The observer for any system: each run's row is how it ended and the value of every
//! recorded variable at its last communication point; the ensemble's `summary.json` has
//! each numeric column's mean, standard error, minimum and maximum over the runs.
//!
//! ```text
//! drop,seed,ended_by,time,oscillator.x,...
//! 0,1,,1,0.3934693402873666,...
//! ```

use crate::csv::fields;
use crate::ensemble::{Manifest, Observer, Row};
use crate::record::{columns, Column, Recorder};
use crate::run::RunError;
use cosim_master::{Ended, Master, MasterError};
use cosim_system::System;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Every output (or the `--record` selection) at the end of each run.
#[derive(Debug)]
pub struct FinalValues {
    columns: Vec<Column>,
    names: Vec<String>,
}

impl FinalValues {
    /// The observer of `system` recording `record` (`component.variable` names; empty:
    /// every output of every component).
    pub fn new(system: &System, record: &[String]) -> Result<FinalValues, RunError> {
        let columns = columns(system, record)?;
        let names = system.components.iter().map(|c| c.name.clone()).collect();
        Ok(FinalValues { columns, names })
    }
}

/// One run: its last row, once it is there.
#[derive(Debug)]
pub struct Last {
    recorder: Recorder,
    line: String,
}

impl Observer for FinalValues {
    type Run = Last;

    fn header(&self) -> String {
        let mut h = String::from("drop,seed,ended_by,time");
        for c in &self.columns {
            h.push(',');
            h.push_str(&c.name);
        }
        h
    }

    fn start(&self, _: &System) -> Last {
        Last {
            recorder: Recorder::new(&self.columns),
            line: String::new(),
        }
    }

    fn sample(&self, run: &mut Last, n: u64, t: f64, m: &mut Master) -> Result<(), MasterError> {
        if m.ended().is_some() || n == m.experiment().steps() {
            run.line.clear();
            run.recorder.row(t, &self.columns, m, &mut run.line)?;
        }
        Ok(())
    }

    fn finish(&self, run: Last, drop: u64, seed: u64, ended: Ended, _: f64) -> String {
        let by = match ended {
            Ended::Terminated { component, .. } => self.names[component].as_str(),
            Ended::StopTime => "",
        };
        format!("{drop},{seed},{by},{}", run.line)
    }
}

/// One numeric column over the runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ColumnStats {
    pub name: String,
    pub n: usize,
    pub mean: f64,
    pub standard_error: Option<f64>,
    pub min: f64,
    pub max: f64,
}

/// `summary.json` of an ensemble observed by [`FinalValues`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub ensemble: Manifest,
    pub runs: usize,
    /// Runs a component ended before the stop time.
    pub ended_early: usize,
    pub columns: Vec<ColumnStats>,
}

/// A report that cannot be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {error}", path.display())]
pub struct ReportError {
    pub path: PathBuf,
    #[source]
    pub error: std::io::Error,
}

/// The statistics of `rows` (with `header`), written to `dir/summary.json`.
pub fn report(
    dir: &Path,
    manifest: &Manifest,
    header: &str,
    rows: &[Row],
) -> Result<Summary, ReportError> {
    let names: Vec<String> = fields(header);
    let table: Vec<Vec<String>> = rows.iter().map(|r| fields(&r.text)).collect();
    let columns = (3..names.len())
        .filter_map(|j| {
            let xs: Vec<f64> = table
                .iter()
                .map(|f| f.get(j).and_then(|x| x.parse::<f64>().ok()))
                .collect::<Option<_>>()?;
            let n = xs.len();
            if n == 0 {
                return None;
            }
            let mean = xs.iter().sum::<f64>() / n as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
            Some(ColumnStats {
                name: names[j].clone(),
                n,
                mean,
                standard_error: (n > 1).then(|| (var / n as f64).sqrt()),
                min: xs.iter().copied().fold(f64::INFINITY, f64::min),
                max: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            })
        })
        .collect();
    let summary = Summary {
        ensemble: manifest.clone(),
        runs: rows.len(),
        ended_early: table
            .iter()
            .filter(|f| f.get(2).is_some_and(|b| !b.is_empty()))
            .count(),
        columns,
    };
    let path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("a summary encodes") + "\n";
    std::fs::write(&path, text).map_err(|error| ReportError { path, error })?;
    Ok(summary)
}

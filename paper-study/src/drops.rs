//! The paper's atom drops as an ensemble's rows: the [`Drops`] observer finds the
//! controller and the plant of a system by their outputs, follows the trigger, the
//! switches and the energy windows of each drop ([`crate::observe`]), and writes one
//! [`DropRow`] per drop to `drops.csv`.

use crate::closed_loop::{EARLY_WINDOW, THREE_D_LATE_WINDOW, TWO_D_LATE_WINDOW};
use crate::observe::{DropObserver, Sample};
use composer::ensemble::{EnsembleError, Observer, Row};
use cosim_master::{Ended, Kind, Master, MasterError, Value};
use cosim_system::System;
use model_description::Causality;
use std::path::Path;

/// A system without the paper's controller and plant.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct NotADropSystem(pub String);

/// A line of `drops.csv` that is not a drop's row.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct RowError(pub String);

/// The columns of `drops.csv`.
pub const HEADER: &str = "drop,seed,triggered,trigger_time,dwell_time,escape_reason,switches,\
                          m,m_prime,energy_early,energy_late,energy_late_prime,rho_at_trigger";

/// What one drop did (times in s from the start of the run, energies in J).
#[derive(Clone, Debug, PartialEq)]
pub struct DropRow {
    pub drop: u64,
    pub seed: u64,
    pub trigger_time: Option<f64>,
    /// From the trigger to the end of the drop (the escape, or the stop time if still
    /// trapped: then `escape_reason` is `stop_time`).
    pub dwell_time: Option<f64>,
    /// `escaped` (a component ended the run) or `stop_time`.
    pub escape_reason: &'static str,
    pub switches: Option<u64>,
    pub m: Option<f64>,
    pub m_prime: Option<f64>,
    pub energy_early: Option<f64>,
    pub energy_late: Option<f64>,
    pub energy_late_prime: Option<f64>,
    pub rho_at_trigger: Option<f64>,
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v:e}"))
}

impl DropRow {
    /// The CSV line (no newline); Reals in their shortest exact form.
    pub fn to_csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.drop,
            self.seed,
            u8::from(self.trigger_time.is_some()),
            opt(self.trigger_time),
            opt(self.dwell_time),
            self.escape_reason,
            self.switches.map_or(String::new(), |s| s.to_string()),
            opt(self.m),
            opt(self.m_prime),
            opt(self.energy_early),
            opt(self.energy_late),
            opt(self.energy_late_prime),
            opt(self.rho_at_trigger),
        )
    }

    /// Parses a line written by [`DropRow::to_csv`].
    pub fn parse(line: &str) -> Result<DropRow, RowError> {
        Self::parse_fields(line).map_err(RowError)
    }

    fn parse_fields(line: &str) -> Result<DropRow, String> {
        let f = composer::csv::fields(line);
        if f.len() != 13 {
            return Err(format!("{} fields, expected 13", f.len()));
        }
        let real = |i: usize| -> Result<Option<f64>, String> {
            if f[i].is_empty() {
                Ok(None)
            } else {
                f[i].parse()
                    .map(Some)
                    .map_err(|_| format!("field {} `{}` is not a number", i + 1, f[i]))
            }
        };
        let whole = |i: usize| -> Result<u64, String> {
            f[i].parse()
                .map_err(|_| format!("field {} `{}` is not a whole number", i + 1, f[i]))
        };
        Ok(DropRow {
            drop: whole(0)?,
            seed: whole(1)?,
            trigger_time: real(3)?,
            dwell_time: real(4)?,
            escape_reason: match f[5].as_str() {
                "escaped" => "escaped",
                "stop_time" => "stop_time",
                other => return Err(format!("escape reason `{other}`")),
            },
            switches: if f[6].is_empty() {
                None
            } else {
                Some(whole(6)?)
            },
            m: real(7)?,
            m_prime: real(8)?,
            energy_early: real(9)?,
            energy_late: real(10)?,
            energy_late_prime: real(11)?,
            rho_at_trigger: real(12)?,
        })
    }
}

/// The components an ensemble reads: the controller (trigger, switches, ρ̇_est) and the
/// plant (ρ, total energy), by their outputs.
#[derive(Clone, Copy, Debug)]
struct Roles {
    controller: usize,
    triggered: u32,
    trigger_time: u32,
    switch_count: u32,
    rho_dot_est: u32,
    plant: usize,
    rho: u32,
    total_energy: u32,
}

impl Roles {
    fn find(system: &System) -> Result<Roles, NotADropSystem> {
        let output = |ci: usize, name: &str| {
            system.components[ci]
                .model
                .variable_named(name)
                .filter(|v| v.causality == Causality::Output)
                .map(|v| v.value_reference)
        };
        let n = system.components.len();
        let controller = (0..n).find_map(|ci| {
            Some((
                ci,
                output(ci, "triggered")?,
                output(ci, "trigger_time")?,
                output(ci, "switch_count")?,
                output(ci, "rho_dot_est")?,
            ))
        });
        let plant =
            (0..n).find_map(|ci| Some((ci, output(ci, "rho")?, output(ci, "total_energy")?)));
        match (controller, plant) {
            (Some((c, tr, tt, sc, rd)), Some((p, rho, e))) => Ok(Roles {
                controller: c,
                triggered: tr,
                trigger_time: tt,
                switch_count: sc,
                rho_dot_est: rd,
                plant: p,
                rho,
                total_energy: e,
            }),
            _ => Err(NotADropSystem(format!(
                "system `{}`: the paper's drops need a component with the outputs triggered, \
                 trigger_time, switch_count and rho_dot_est (a FeedbackController) and one \
                 with rho and total_energy (an AtomCavity)",
                system.name
            ))),
        }
    }
}

fn real(m: &mut Master, c: usize, vr: u32) -> Result<f64, MasterError> {
    match m.get(c, vr, Kind::Real)? {
        Value::Real(x) => Ok(x),
        other => unreachable!("a Real read gives a Real, not {other:?}"),
    }
}

/// The paper's drops of one system: its controller's and plant's outputs found.
#[derive(Clone, Copy, Debug)]
pub struct Drops {
    roles: Roles,
}

impl Drops {
    /// The observer of `system`, or why it has no drops to observe.
    pub fn new(system: &System) -> Result<Drops, NotADropSystem> {
        Ok(Drops {
            roles: Roles::find(system)?,
        })
    }
}

/// One drop in progress.
#[derive(Debug)]
pub struct DropRun {
    observer: DropObserver,
}

impl Observer for Drops {
    type Run = DropRun;

    fn header(&self) -> String {
        HEADER.to_string()
    }

    fn start(&self, system: &System) -> DropRun {
        DropRun {
            observer: DropObserver::new(
                system.experiment.interval,
                EARLY_WINDOW,
                &[THREE_D_LATE_WINDOW, TWO_D_LATE_WINDOW],
            ),
        }
    }

    fn sample(&self, run: &mut DropRun, n: u64, t: f64, m: &mut Master) -> Result<(), MasterError> {
        if n == 0 || m.ended().is_some() {
            // Before the first sample, and the end point at which the controller did not
            // step: no sample of the controller.
            return Ok(());
        }
        let r = self.roles;
        let sample = Sample {
            triggered: m.get(r.controller, r.triggered, Kind::Boolean)? == Value::Boolean(true),
            trigger_time: real(m, r.controller, r.trigger_time)?,
            switch_count: match m.get(r.controller, r.switch_count, Kind::Integer)? {
                Value::Integer(k) => k.max(0) as u64,
                _ => 0,
            },
            rho_dot_est: real(m, r.controller, r.rho_dot_est)?,
        };
        let rho = real(m, r.plant, r.rho)?;
        let mut energy_err = None;
        run.observer.sample(t, &sample, rho, || {
            real(m, r.plant, r.total_energy).unwrap_or_else(|e| {
                energy_err = Some(e);
                f64::NAN
            })
        });
        energy_err.map_or(Ok(()), Err)
    }

    fn finish(&self, run: DropRun, drop: u64, seed: u64, ended: Ended, end: f64) -> String {
        let observer = run.observer;
        let escaped = matches!(ended, Ended::Terminated { .. });
        let (m, mp) = (observer.merit(0), observer.merit(1));
        let triggered = observer.trigger_time().is_some();
        DropRow {
            drop,
            seed,
            trigger_time: observer.trigger_time(),
            dwell_time: observer.trigger_time().map(|t0| end - t0),
            escape_reason: if escaped { "escaped" } else { "stop_time" },
            switches: triggered.then(|| observer.switches()),
            m: m.map(|x| x.ratio),
            m_prime: mp.map(|x| x.ratio),
            energy_early: m.or(mp).map(|x| x.energy_early),
            energy_late: m.map(|x| x.energy_late),
            energy_late_prime: mp.map(|x| x.energy_late),
            rho_at_trigger: observer.rho_at_trigger(),
        }
        .to_csv()
    }
}

/// The drops of an ensemble's rows.
pub fn parse_rows(rows: &[Row]) -> Result<Vec<DropRow>, RowError> {
    rows.iter()
        .map(|r| DropRow::parse(&r.text).map_err(|e| RowError(format!("drop {}: {e}", r.drop))))
        .collect()
}

/// Reads a finished `drops.csv` back (for reports and checks).
pub fn read_rows(path: &Path) -> Result<Vec<DropRow>, EnsembleError> {
    let (header, rows) = composer::ensemble::read_rows(path)?;
    if header != HEADER {
        return Err(EnsembleError::Resume(format!(
            "{}: the header is not that of the paper's drops.csv",
            path.display()
        )));
    }
    parse_rows(&rows).map_err(|e| EnsembleError::Resume(format!("{}: {e}", path.display())))
}

/// Runs the ensemble `spec` of the paper's drops of `system` (its file's text `text`,
/// its `overrides`) and returns its manifest and rows in drop order.
pub fn run_drops(
    system: &System,
    text: &str,
    overrides: &[String],
    spec: &composer::ensemble::Spec,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(composer::ensemble::Manifest, Vec<DropRow>), EnsembleError> {
    let drops = Drops::new(system).map_err(|e| EnsembleError::System(e.0))?;
    let (manifest, rows) =
        composer::ensemble::run_ensemble(system, text, overrides, spec, &drops, progress)?;
    let rows = parse_rows(&rows).map_err(|e| EnsembleError::Resume(e.0))?;
    Ok((manifest, rows))
}

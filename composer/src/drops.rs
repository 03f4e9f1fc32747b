//! Ensembles of atom drops from a system file, through the FMI master.
//!
//! Drop i (0-based) of an ensemble with first seed S runs the system with its parameter
//! `seed` set to S + i, on fresh FMU instances: results depend on (S, i) only, never on
//! the number of jobs or the order in which drops finish.
//!
//! Files in the output folder:
//! * `ensemble.json`: what the ensemble is (system, its hash, overrides, seed, drops,
//!   version); `--resume` refuses a folder of another ensemble;
//! * `drops.csv`: one row per finished drop, appended and flushed as each finishes, so an
//!   interrupted run loses at most the drops in flight; when all are done it is rewritten
//!   in drop order, so an interrupted and resumed run ends with the same bytes as an
//!   uninterrupted one;
//! * `summary.json` and the figures, from the rows (see [`crate::report`]);
//! * with `--trajectories K`, `trajectories/drop-NNNNNN.csv`: the first K drops' whole
//!   runs, as `composer run` writes them (every output at every communication point).

use crate::master::{Ended, Kind, Master, MasterError, Scheme, Value};
use crate::observe::{DropObserver, Sample};
use crate::run::{build, run_to_file, FmuCache, RunError, RunOptions};
use crate::system::System;
use model_description::Causality;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The early window of both figures of merit, and the late windows of M (3D) and M′ (2D),
/// from the trigger \[s\] (the paper's 15–215, 415–615 and 1015–1215 µs).
pub const EARLY_WINDOW: (f64, f64) = (15e-6, 215e-6);
pub const M_LATE_WINDOW: (f64, f64) = (415e-6, 615e-6);
pub const M_PRIME_LATE_WINDOW: (f64, f64) = (1015e-6, 1215e-6);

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
    pub fn parse(line: &str) -> Result<DropRow, String> {
        let f: Vec<&str> = line.split(',').collect();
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
            escape_reason: match f[5] {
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
    fn find(system: &System) -> Result<Roles, String> {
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
            _ => Err(format!(
                "system `{}`: an ensemble needs a component with the outputs triggered, \
                 trigger_time, switch_count and rho_dot_est (a FeedbackController) and one \
                 with rho and total_energy (an AtomCavity)",
                system.name
            )),
        }
    }
}

fn real(m: &mut Master, c: usize, vr: u32) -> Result<f64, MasterError> {
    match m.get(c, vr, Kind::Real)? {
        Value::Real(x) => Ok(x),
        other => unreachable!("a Real read gives a Real, not {other:?}"),
    }
}

/// Runs drop `drop` (seed `seed`) of `base` on fresh instances from `cache`.
fn run_one(
    base: &System,
    roles: Roles,
    cache: &mut FmuCache,
    drop: u64,
    seed: u64,
) -> Result<DropRow, RunError> {
    let mut system = base.clone();
    system
        .set(&format!("seed={seed}"))
        .map_err(|d| RunError::Mismatch {
            component: "seed".into(),
            message: d.render(false),
        })?;
    let mut master = build(&system, cache, Scheme::GaussSeidel)?;
    master.initialize()?;
    let e = system.experiment;
    let dt = e.interval;
    let mut observer = DropObserver::new(dt, EARLY_WINDOW, &[M_LATE_WINDOW, M_PRIME_LATE_WINDOW]);
    let r = roles;
    let ended = master.run(|n, t, m| {
        if n == 0 || m.ended().is_some() {
            // Before the first sample, and the end point at which the controller did not
            // step: no sample of the controller.
            return Ok(());
        }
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
        observer.sample(t, &sample, rho, || {
            real(m, r.plant, r.total_energy).unwrap_or_else(|e| {
                energy_err = Some(e);
                f64::NAN
            })
        });
        energy_err.map_or(Ok(()), Err)
    })?;
    let escape = match ended {
        Ended::Terminated { at, .. } => Some(at),
        Ended::StopTime => None,
    };
    let end = escape.unwrap_or(e.stop_time);
    let (m, mp) = (observer.merit(0), observer.merit(1));
    let triggered = observer.trigger_time().is_some();
    Ok(DropRow {
        drop,
        seed,
        trigger_time: observer.trigger_time(),
        dwell_time: observer.trigger_time().map(|t0| end - t0),
        escape_reason: if escape.is_some() {
            "escaped"
        } else {
            "stop_time"
        },
        switches: triggered.then(|| observer.switches()),
        m: m.map(|x| x.ratio),
        m_prime: mp.map(|x| x.ratio),
        energy_early: m.or(mp).map(|x| x.energy_early),
        energy_late: m.map(|x| x.energy_late),
        energy_late_prime: mp.map(|x| x.energy_late),
        rho_at_trigger: observer.rho_at_trigger(),
    })
}

/// What an ensemble is; written to `ensemble.json` and checked by `--resume`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    pub system: String,
    /// FNV-1a 64 of the system file's text and the overrides, hex.
    pub system_hash: String,
    pub overrides: Vec<String>,
    pub seed: u64,
    pub drops: u64,
    pub version: String,
    /// The shard this folder holds, for a sharded ensemble (absent otherwise, and in
    /// the merged folder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

/// Shard `index` of `count`: the contiguous drops
/// ⌊index·N/count⌋ .. ⌊(index + 1)·N/count⌋ of an ensemble of N drops. A drop's seed is
/// S + i whatever the split, so the shards together are the unsharded ensemble.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// Parses `K/N` (0 ≤ K < N).
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`{text}` is not K/N"))?;
        let number = |x: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{x}` in `{text}` is not a whole number"))
        };
        let (index, count) = (number(k)?, number(n)?);
        if count == 0 || index >= count {
            return Err(format!(
                "`{text}`: K/N needs N >= 1 and 0 <= K < N (shards are numbered from 0, as \
                 SLURM_ARRAY_TASK_ID)"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The drops of this shard in an ensemble of `drops`.
    pub fn range(&self, drops: u64) -> std::ops::Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(drops) / u128::from(self.count)) as u64;
        at(self.index)..at(self.index + 1)
    }

    /// The folder of this shard inside the ensemble's folder.
    pub fn folder(&self) -> String {
        format!("shard-{}", self.index)
    }
}

impl Manifest {
    pub fn new(system: &System, text: &str, overrides: &[String], seed: u64, drops: u64) -> Self {
        let mut h: u64 = 0xcbf29ce484222325;
        for b in text.bytes().chain(overrides.join("\n").bytes()) {
            h = (h ^ u64::from(b)).wrapping_mul(0x100000001b3);
        }
        Manifest {
            system: system.name.clone(),
            system_hash: format!("{h:016x}"),
            overrides: overrides.to_vec(),
            seed,
            drops,
            version: env!("CARGO_PKG_VERSION").into(),
            shard: None,
        }
    }

    /// The drops this folder holds: all, or its shard's.
    pub fn range(&self) -> std::ops::Range<u64> {
        self.shard.map_or(0..self.drops, |s| s.range(self.drops))
    }
}

/// A failure of an ensemble.
#[derive(Debug)]
pub enum EnsembleError {
    /// The system cannot be run as an ensemble.
    System(String),
    /// `--resume` of a folder that holds another ensemble, or a corrupt `drops.csv`.
    Resume(String),
    /// A drop failed (the rows of the drops that finished are kept).
    Drop {
        drop: u64,
        seed: u64,
        error: RunError,
    },
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

impl std::fmt::Display for EnsembleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnsembleError::System(m) | EnsembleError::Resume(m) => f.write_str(m),
            EnsembleError::Drop { drop, seed, error } => write!(
                f,
                "drop {drop} (seed {seed}): {error}; the finished drops are kept: rerun with \
                 --resume to run only the missing ones"
            ),
            EnsembleError::Io { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for EnsembleError {}

fn io(path: &Path) -> impl Fn(std::io::Error) -> EnsembleError + '_ {
    move |error| EnsembleError::Io {
        path: path.to_owned(),
        error,
    }
}

/// The rows already in `drops.csv` (for `--resume`); a last line without its newline (a
/// row being written when the run stopped) is cut off the file.
fn existing_rows(
    path: &Path,
    range: &std::ops::Range<u64>,
) -> Result<BTreeMap<u64, DropRow>, EnsembleError> {
    let mut rows = BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(rows);
    };
    let complete = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    if complete.len() != text.len() {
        std::fs::write(path, complete).map_err(io(path))?;
    }
    for (i, line) in complete.lines().enumerate() {
        if i == 0 {
            if line != HEADER {
                return Err(EnsembleError::Resume(format!(
                    "{}: the header is not that of drops.csv; remove the folder or choose \
                     another --out",
                    path.display()
                )));
            }
            continue;
        }
        let row = DropRow::parse(line)
            .map_err(|e| EnsembleError::Resume(format!("{}:{}: {e}", path.display(), i + 1)))?;
        if !range.contains(&row.drop) {
            return Err(EnsembleError::Resume(format!(
                "{}:{}: drop {} is not one of this folder's drops {}..{}",
                path.display(),
                i + 1,
                row.drop,
                range.start,
                range.end
            )));
        }
        rows.insert(row.drop, row);
    }
    Ok(rows)
}

/// How to run an ensemble.
#[derive(Clone, Debug)]
pub struct Spec {
    pub drops: u64,
    pub seed: u64,
    pub jobs: usize,
    pub out: PathBuf,
    pub resume: bool,
    /// Run only this shard's drops (into `out`, which is then the shard's folder).
    pub shard: Option<Shard>,
    /// Write the whole trajectory (every output, each communication point) of the first
    /// this many drops to `out/trajectories/drop-NNNNNN.csv`.
    pub trajectories: u64,
}

/// Runs the ensemble `spec` of `system` (its file's text `text`, its `overrides`),
/// calling `progress(done, total)` after each drop; returns its manifest and the rows in
/// drop order.
pub fn run_ensemble(
    system: &System,
    text: &str,
    overrides: &[String],
    spec: &Spec,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Manifest, Vec<DropRow>), EnsembleError> {
    if !system.parameters.iter().any(|(n, _)| n == "seed") {
        return Err(EnsembleError::System(format!(
            "system `{}` has no parameter `seed`: an ensemble sets `seed` = S + i for drop i; \
             declare `parameter Integer seed = 1;` and pass it to the plant (`seed = seed`)",
            system.name
        )));
    }
    let roles = Roles::find(system).map_err(EnsembleError::System)?;
    let mut manifest = Manifest::new(system, text, overrides, spec.seed, spec.drops);
    manifest.shard = spec.shard;
    let range = manifest.range();
    let manifest_path = spec.out.join("ensemble.json");
    let csv_path = spec.out.join("drops.csv");
    let mut done = BTreeMap::new();
    if spec.resume {
        let old: Manifest = std::fs::read(&manifest_path)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .ok_or_else(|| {
                EnsembleError::Resume(format!(
                    "--resume: {} holds no ensemble.json; run without --resume",
                    spec.out.display()
                ))
            })?;
        if old != manifest {
            return Err(EnsembleError::Resume(format!(
                "--resume: {} holds another ensemble ({} drops of `{}`, seed {}, hash {}, \
                 overrides {:?}); this one is {} drops of `{}`, seed {}, hash {}, overrides \
                 {:?}",
                spec.out.display(),
                old.drops,
                old.system,
                old.seed,
                old.system_hash,
                old.overrides,
                manifest.drops,
                manifest.system,
                manifest.seed,
                manifest.system_hash,
                manifest.overrides
            )));
        }
        done = existing_rows(&csv_path, &range)?;
    } else {
        std::fs::create_dir_all(&spec.out).map_err(io(&spec.out))?;
        for f in ["drops.csv", "summary.json"] {
            let p = spec.out.join(f);
            if p.exists() {
                return Err(EnsembleError::Resume(format!(
                    "{} exists: add --resume to complete that ensemble, or choose another --out",
                    p.display()
                )));
            }
        }
        let text = serde_json::to_string_pretty(&manifest).expect("a manifest encodes");
        std::fs::write(&manifest_path, text + "\n").map_err(io(&manifest_path))?;
        std::fs::write(&csv_path, format!("{HEADER}\n")).map_err(io(&csv_path))?;
    }
    let missing: Vec<u64> = range.clone().filter(|i| !done.contains_key(i)).collect();
    let total = range.end - range.start;
    // Every FMU opened once, before the drops: the workers share its library.
    let mut cache = FmuCache::default();
    for c in &system.components {
        cache.get(&c.fmu).map_err(|error| EnsembleError::Drop {
            drop: 0,
            seed: spec.seed,
            error,
        })?;
    }
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&csv_path)
        .map_err(io(&csv_path))?;
    let writer = Mutex::new(std::io::BufWriter::new(file));
    let finished = std::sync::atomic::AtomicU64::new(done.len() as u64);
    progress(done.len() as u64, total);
    // An FMU that allows one instance per process runs its drops one after another.
    let once = system.components.iter().any(|c| {
        c.model
            .co_simulation
            .can_be_instantiated_only_once_per_process
    });
    let jobs = if once { 1 } else { spec.jobs.max(1) };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| EnsembleError::System(format!("cannot start {} jobs: {e}", spec.jobs)))?;
    let results: Vec<Result<DropRow, EnsembleError>> = pool.install(|| {
        missing
            .par_iter()
            .map_init(
                || cache.clone(),
                |cache, &drop| {
                    let seed = spec.seed + drop;
                    let row = run_one(system, roles, cache, drop, seed)
                        .map_err(|error| EnsembleError::Drop { drop, seed, error })?;
                    {
                        let mut w = writer.lock().expect("no writer panicked");
                        writeln!(w, "{}", row.to_csv())
                            .and_then(|()| w.flush())
                            .map_err(io(&csv_path))?;
                    }
                    let n = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    progress(n, total);
                    Ok(row)
                },
            )
            .collect()
    });
    drop(writer);
    for r in results {
        let row = r?;
        done.insert(row.drop, row);
    }
    // All drops are in: drops.csv in drop order, written whole and renamed into place.
    let mut text = String::from(HEADER);
    text.push('\n');
    for row in done.values() {
        text.push_str(&row.to_csv());
        text.push('\n');
    }
    let tmp = spec.out.join("drops.csv.tmp");
    std::fs::write(&tmp, text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, &csv_path).map_err(io(&csv_path))?;
    write_trajectories(system, &cache, spec, &pool)?;
    Ok((manifest, done.into_values().collect()))
}

/// The CSV of drop `drop`'s trajectory in the ensemble folder `out`.
pub fn trajectory_path(out: &Path, drop: u64) -> PathBuf {
    out.join("trajectories").join(format!("drop-{drop:06}.csv"))
}

/// The first `spec.trajectories` drops again, recording every output: the same drops as
/// the rows (a drop depends on its seed only). A file already there is complete (each is
/// written to `.part` and renamed), so `--resume` skips it.
fn write_trajectories(
    system: &System,
    cache: &FmuCache,
    spec: &Spec,
    pool: &rayon::ThreadPool,
) -> Result<(), EnsembleError> {
    let range = spec.shard.map_or(0..spec.drops, |s| s.range(spec.drops));
    let todo: Vec<u64> = (range.start..spec.trajectories.min(range.end))
        .filter(|&i| !trajectory_path(&spec.out, i).exists())
        .collect();
    if todo.is_empty() {
        return Ok(());
    }
    let dir = spec.out.join("trajectories");
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    pool.install(|| {
        todo.par_iter().try_for_each_init(
            || cache.clone(),
            |cache, &drop| {
                let seed = spec.seed + drop;
                let mut s = system.clone();
                s.set(&format!("seed={seed}"))
                    .map_err(|d| EnsembleError::System(d.render(false)))?;
                let path = trajectory_path(&spec.out, drop);
                run_to_file(&s, cache, &RunOptions::default(), &path)
                    .map(|_| ())
                    .map_err(|error| EnsembleError::Drop { drop, seed, error })
            },
        )
    })
}

/// Reads a finished `drops.csv` back (for reports and checks).
pub fn read_rows(path: &Path) -> Result<Vec<DropRow>, EnsembleError> {
    let f = std::fs::File::open(path).map_err(io(path))?;
    let mut rows = Vec::new();
    for (i, line) in std::io::BufReader::new(f).lines().enumerate() {
        let line = line.map_err(io(path))?;
        if i == 0 {
            continue;
        }
        rows.push(
            DropRow::parse(&line)
                .map_err(|e| EnsembleError::Resume(format!("{}:{}: {e}", path.display(), i + 1)))?,
        );
    }
    Ok(rows)
}

//! Ensembles: a system run many times, drop i (0-based) of an ensemble with first seed S
//! with its parameter `seed` set to S + i, on fresh FMU instances, each run reduced to one
//! row by an [`Observer`] (what a study computes per run, as libcosim's observers). The
//! results depend on (S, i) only, never on the number of jobs or the order in which
//! drops finish.
//!
//! Files in the output folder:
//! * `ensemble.json`: what the ensemble is (system, its hash, overrides, seed, drops,
//!   version); `--resume` refuses a folder of another ensemble;
//! * `drops.csv`: the observer's header, then one row per finished drop, appended and
//!   flushed as each finishes, so an interrupted run loses at most the drops in flight;
//!   when all are done it is rewritten in drop order, so an interrupted and resumed run
//!   ends with the same bytes as an uninterrupted one;
//! * with `--trajectories K`, `trajectories/drop-NNNNNN.csv`: the first K drops' whole
//!   runs, as `composer run` writes them (every output at every communication point).
//!
//! What the rows are reduced to (`summary.json`, figures) is the study's, not this
//! module's.

use crate::build::build;
use crate::run::{run_to_file, RunError, RunOptions};
use cosim_master::fmus::FmuCache;
use cosim_master::{Ended, Master, MasterError, Scheme};
use cosim_system::System;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The file of the rows, in an ensemble's folder.
pub const ROWS: &str = "drops.csv";

/// What a study computes from each run of an ensemble: a state per run, fed every
/// communication point, reduced to one CSV row at the end.
pub trait Observer: Sync {
    /// The state of one run.
    type Run: Send;
    /// The header of `drops.csv`, without its newline: `drop,seed,` and then the
    /// observer's columns.
    fn header(&self) -> String;
    /// The state at the start of a run of `system`.
    fn start(&self, system: &System) -> Self::Run;
    /// Communication point `n` (0 is the start) at time `t` \[s\], after the step to it.
    fn sample(
        &self,
        run: &mut Self::Run,
        n: u64,
        t: f64,
        master: &mut Master,
    ) -> Result<(), MasterError>;
    /// The row of drop `drop` (seed `seed`), without its newline, its first fields the
    /// drop and the seed; `end_time` is the time the run ended \[s\] (the stop time, or
    /// when a component ended it).
    fn finish(&self, run: Self::Run, drop: u64, seed: u64, ended: Ended, end_time: f64) -> String;
}

/// A line of `drops.csv` that is not a row: its drop or seed is not a whole number.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct BadRow(pub String);

/// One row of `drops.csv`: the drop and seed it is of (its first two fields), and its
/// text (no newline).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Row {
    pub drop: u64,
    pub seed: u64,
    pub text: String,
}

impl Row {
    /// The row `text`, whose first fields are its drop and its seed.
    pub fn parse(text: &str) -> Result<Row, BadRow> {
        Self::parse_text(text).map_err(BadRow)
    }
    fn parse_text(text: &str) -> Result<Row, String> {
        let mut fields = text.split(',');
        let mut whole = |what: &str| {
            let f = fields.next().unwrap_or("");
            f.parse()
                .map_err(|_| format!("the {what} field `{f}` is not a whole number"))
        };
        let drop = whole("drop")?;
        let seed = whole("seed")?;
        Ok(Row {
            drop,
            seed,
            text: text.to_string(),
        })
    }
}

/// Runs drop `drop` (seed `seed`) of `base` on fresh instances from `cache`.
fn run_one<O: Observer>(
    base: &System,
    observer: &O,
    cache: &mut FmuCache,
    drop: u64,
    seed: u64,
) -> Result<Row, RunError> {
    let mut system = base.clone();
    system
        .set(&format!("seed={seed}"))
        .map_err(|d| RunError::Parameter(d.render(false)))?;
    let mut master = build(&system, cache, Scheme::GaussSeidel)?;
    master.initialize()?;
    let mut run = observer.start(&system);
    let ended = master.run(|n, t, m| observer.sample(&mut run, n, t, m))?;
    let end_time = match ended {
        Ended::Terminated { at, .. } => at,
        Ended::StopTime => system.experiment.stop_time,
    };
    Ok(Row {
        drop,
        seed,
        text: observer.finish(run, drop, seed, ended, end_time),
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
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| ShardError(format!("`{text}` is not K/N")))?;
        let number = |x: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| ShardError(format!("`{x}` in `{text}` is not a whole number")))
        };
        let (index, count) = (number(k)?, number(n)?);
        if count == 0 || index >= count {
            return Err(ShardError(format!(
                "`{text}`: K/N needs N >= 1 and 0 <= K < N (shards are numbered from 0, as \
                 SLURM_ARRAY_TASK_ID)"
            )));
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

/// `--shard` that is not K/N with 0 ≤ K < N.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ShardError(pub String);

/// A failure of an ensemble.
#[derive(Debug, thiserror::Error)]
pub enum EnsembleError {
    /// The system cannot be run as an ensemble.
    #[error("{0}")]
    System(String),
    /// `--resume` of a folder that holds another ensemble, or a corrupt `drops.csv`.
    #[error("{0}")]
    Resume(String),
    /// A drop failed (the rows of the drops that finished are kept).
    #[error(
        "drop {drop} (seed {seed}): {error}; the finished drops are kept: rerun with \
         --resume to run only the missing ones"
    )]
    Drop {
        drop: u64,
        seed: u64,
        #[source]
        error: RunError,
    },
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
}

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
    header: &str,
    range: &std::ops::Range<u64>,
) -> Result<BTreeMap<u64, Row>, EnsembleError> {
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
            if line != header {
                return Err(EnsembleError::Resume(format!(
                    "{}: the header is not that of this ensemble's drops.csv; remove the \
                     folder or choose another --out",
                    path.display()
                )));
            }
            continue;
        }
        let row = Row::parse(line)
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
pub fn run_ensemble<O: Observer>(
    system: &System,
    text: &str,
    overrides: &[String],
    spec: &Spec,
    observer: &O,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Manifest, Vec<Row>), EnsembleError> {
    if !system.parameters.iter().any(|(n, _)| n == "seed") {
        return Err(EnsembleError::System(format!(
            "system `{}` has no parameter `seed`: an ensemble sets `seed` = S + i for drop i; \
             declare `parameter Integer seed = 1;` and pass it to the plant (`seed = seed`)",
            system.name
        )));
    }
    let header = observer.header();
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
        done = existing_rows(&csv_path, &header, &range)?;
    } else {
        std::fs::create_dir_all(&spec.out).map_err(io(&spec.out))?;
        for f in [ROWS, "summary.json"] {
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
        std::fs::write(&csv_path, format!("{header}\n")).map_err(io(&csv_path))?;
    }
    let missing: Vec<u64> = range.clone().filter(|i| !done.contains_key(i)).collect();
    let total = range.end - range.start;
    // Every FMU opened once, before the drops: the workers share its library.
    let mut cache = FmuCache::default();
    for c in &system.components {
        cache.get(&c.fmu).map_err(|error| EnsembleError::Drop {
            drop: 0,
            seed: spec.seed,
            error: error.into(),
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
    let results: Vec<Result<Row, EnsembleError>> = pool.install(|| {
        missing
            .par_iter()
            .map_init(
                || cache.clone(),
                |cache, &drop| {
                    let seed = spec.seed + drop;
                    let row = run_one(system, observer, cache, drop, seed)
                        .map_err(|error| EnsembleError::Drop { drop, seed, error })?;
                    {
                        let mut w = writer.lock().expect("no writer panicked");
                        writeln!(w, "{}", row.text)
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
    let mut text = header;
    text.push('\n');
    for row in done.values() {
        text.push_str(&row.text);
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

/// Reads a finished `drops.csv` back: its header and its rows.
pub fn read_rows(path: &Path) -> Result<(String, Vec<Row>), EnsembleError> {
    let f = std::fs::File::open(path).map_err(io(path))?;
    let mut rows = Vec::new();
    let mut header = String::new();
    for (i, line) in std::io::BufReader::new(f).lines().enumerate() {
        let line = line.map_err(io(path))?;
        if i == 0 {
            header = line;
            continue;
        }
        rows.push(
            Row::parse(&line)
                .map_err(|e| EnsembleError::Resume(format!("{}:{}: {e}", path.display(), i + 1)))?,
        );
    }
    Ok((header, rows))
}

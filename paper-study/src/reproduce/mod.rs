//! The reproduction of the paper's results: every data set at the paper's size through
//! the FMI master, reduced to the paper's tables and figures side by side with its
//! numbers, and written as one Markdown report with its SVG figures.
//!
//! Everything runs once per [`plan::Reading`] of the paper's drive levels (on resonance,
//! at the probe frequency), each into its own folder; the overview compares them.
//!
//! The steps of one reading, in order:
//! 1. the model's characteristic numbers (well depths, trap frequencies, the detector's
//!    sensitivity) from the cavity physics;
//! 2. the ρ cycles of the trapped atoms of the 2D constant-drive sets (period against
//!    amplitude, Fig. 3b), whose median period sets the timescale factor s;
//! 3. every ensemble ([`plan`]): Table I (3D), the strategies beyond it, the 2D sets of
//!    section IV.E, and the timescale study (the controller timings scaled by s);
//! 4. the statistics ([`analysis`]) and the report ([`markdown`], [`figures`]).
//!
//! The ensembles' folders (drops.csv, summary.json, per-set figures) go to
//! `DATA/<reading>/<set>`; each reading's report, its figures and `results.json` (every
//! number in it) to `OUT/<reading>/`, and the overview of both (`README.md`, with
//! `results.json` holding both readings) to `OUT`.

pub mod analysis;
pub mod figures;
pub mod markdown;
pub mod orbit;
pub mod plan;

use crate::drops::{run_drops, DropRow};
use crate::report::Summary;
use composer::build::build;
use composer::ensemble::Spec;
use cosim_master::fmus::FmuCache;
use cosim_master::{Kind, Value};
use cosim_system::{self as system, SearchPath, System};
use model_description::Causality;
use plan::{DataSet, Plan, Reading};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run a reproduction.
#[derive(Clone, Debug)]
pub struct Options {
    /// The folder of the example system files.
    pub examples: PathBuf,
    /// Extra folders searched for the FMUs (as `--fmu-path`).
    pub fmu_path: Vec<PathBuf>,
    /// The ensembles' folders go here, one per data set.
    pub data: PathBuf,
    /// The report (README.md), its figures and results.json go here.
    pub out: PathBuf,
    pub jobs: usize,
    /// The fraction of the paper's drop counts to run (1 for the reproduction; smaller
    /// for a quick look or a test).
    pub fraction: f64,
    /// Complete the data sets already in `data` instead of starting afresh.
    pub resume: bool,
    /// The readings of the drive levels to run, in order.
    pub readings: Vec<Reading>,
    /// The command line, the source revision: printed in the report.
    pub command: String,
    pub revision: String,
}

/// One data set's results.
#[derive(Debug)]
pub struct SetResult {
    pub set: DataSet,
    pub summary: Summary,
    pub rows: Vec<DropRow>,
    /// Wall time of its ensemble \[s\].
    pub wall: f64,
}

/// Everything one reading's report is made of.
#[derive(Debug)]
pub struct Reproduction {
    pub options: Options,
    pub reading: Reading,
    pub plan: Plan,
    pub model: analysis::ModelNumbers,
    pub periods: analysis::Periods,
    pub sets: Vec<SetResult>,
    /// Wall time of this reading \[s\].
    pub wall: f64,
}

/// Loads an example system with overrides.
fn load(options: &Options, set: &DataSet) -> Result<(System, String), String> {
    let path = options.examples.join(format!("{}.mo", set.system));
    let catalog = SearchPath::standard(&path, &options.fmu_path);
    let mut s =
        system::load(&path, &catalog).map_err(|d| format!("{}: {}", set.id, d.render(false)))?;
    for a in &set.applied() {
        s.set(a)
            .map_err(|d| format!("{}: {}", set.id, d.render(false)))?;
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((s, text))
}

/// A data set's folder keeps the wall time \[s\] of the runs that made it here, so that
/// `--resume` reports a reused set's time rather than the resuming run's.
const WALL_FILE: &str = "wall_s.txt";

/// Runs one data set's ensemble into the data folder of `reading`.
fn run_set(options: &Options, reading: Reading, set: &DataSet) -> Result<SetResult, String> {
    let (system, text) = load(options, set)?;
    let out = options.data.join(reading.name()).join(set.id);
    if !options.resume && out.exists() {
        std::fs::remove_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    let resume = options.resume && out.join("ensemble.json").exists();
    let spec = Spec {
        drops: set.drops,
        seed: set.seed,
        jobs: options.jobs,
        out: out.clone(),
        resume,
        shard: None,
        trajectories: 0,
    };
    // A resumed set's time is the runs that made it, not only this one's.
    let wall_file = out.join(WALL_FILE);
    let earlier = if resume {
        std::fs::read_to_string(&wall_file)
            .ok()
            .and_then(|t| t.trim().parse::<f64>().ok())
            .unwrap_or(0.0)
    } else {
        0.0
    };
    let start = Instant::now();
    let (manifest, rows) = run_drops(&system, &text, &set.applied(), &spec, &|_, _| {})
        .map_err(|e| format!("{}: {e}", set.id))?;
    let wall = earlier + start.elapsed().as_secs_f64();
    std::fs::write(&wall_file, format!("{wall}\n"))
        .map_err(|e| format!("{}: {e}", wall_file.display()))?;
    let summary = crate::report::write(&out, &manifest, &rows).map_err(|e| e.to_string())?;
    Ok(SetResult {
        set: set.clone(),
        summary,
        rows,
        wall,
    })
}

/// ρ(t) of one drop from its trigger to its end, sampled every communication step
/// (empty when the drop does not trigger).
fn rho_after_trigger(
    system: &System,
    cache: &mut FmuCache,
    seed: u64,
) -> Result<(Vec<f64>, f64), String> {
    let mut s = system.clone();
    s.set(&format!("seed={seed}"))
        .map_err(|d| d.render(false))?;
    let find = |output: &str| {
        s.components.iter().enumerate().find_map(|(ci, c)| {
            c.model
                .variable_named(output)
                .filter(|v| v.causality == Causality::Output)
                .map(|v| (ci, v.value_reference))
        })
    };
    let (Some(rho), Some(triggered)) = (find("rho"), find("triggered")) else {
        return Err(format!("`{}` has no rho or triggered output", s.name));
    };
    let mut master =
        build(&s, cache, cosim_master::Scheme::GaussSeidel).map_err(|e| e.to_string())?;
    master.initialize().map_err(|e| e.to_string())?;
    let mut samples = Vec::new();
    let mut on = false;
    master
        .run(|n, _, m| {
            if n == 0 || m.ended().is_some() {
                return Ok(());
            }
            if !on {
                on = m.get(triggered.0, triggered.1, Kind::Boolean)? == Value::Boolean(true);
            }
            if on {
                if let Value::Real(r) = m.get(rho.0, rho.1, Kind::Real)? {
                    samples.push(r);
                }
            }
            Ok(())
        })
        .map_err(|e| e.to_string())?;
    Ok((samples, s.experiment.interval))
}

/// The ρ cycles of the trapped atoms of `set`'s first `drops` drops (from 15 µs after
/// the trigger, as the figures of merit).
fn cycles_of(options: &Options, set: &DataSet, drops: u64) -> Result<Vec<orbit::Cycle>, String> {
    let (system, _) = load(options, set)?;
    let mut cache = FmuCache::default();
    for c in &system.components {
        cache.get(&c.fmu).map_err(|e| e.to_string())?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let per_drop: Vec<Result<Vec<orbit::Cycle>, String>> = pool.install(|| {
        (0..drops)
            .into_par_iter()
            .map_init(
                || cache.clone(),
                |cache, i| {
                    let (rho, dt) = rho_after_trigger(&system, cache, set.seed + i)?;
                    let skip = (crate::closed_loop::EARLY_WINDOW.0 / dt).round() as usize;
                    Ok(orbit::cycles(
                        rho.get(skip..).unwrap_or(&[]),
                        dt,
                        analysis::CYCLE_BAND,
                    ))
                },
            )
            .collect()
    });
    let mut all = Vec::new();
    for c in per_drop {
        all.extend(c?);
    }
    Ok(all)
}

/// Runs the reproduction under every reading of `options`; `progress` hears a line as
/// each step starts.
pub fn run(options: Options, progress: &dyn Fn(&str)) -> Result<Vec<Reproduction>, String> {
    // The FMUs stay loaded for the whole reproduction, so the coefficient tables their
    // libraries build once per drive level serve every set: the importer unloads a
    // library when its last user lets go, and each ensemble would rebuild them (seconds
    // at the probe reading's drives).
    let mut keep = FmuCache::default();
    for reading in &options.readings {
        for set in &Plan::paper(*reading, options.fraction, 1.0).sets {
            let (system, _) = load(&options, set)?;
            for c in &system.components {
                keep.get(&c.fmu).map_err(|e| e.to_string())?;
            }
        }
    }
    options
        .readings
        .clone()
        .into_iter()
        .map(|reading| run_reading(options.clone(), reading, progress))
        .collect()
}

/// Runs every step under one reading.
fn run_reading(
    options: Options,
    reading: Reading,
    progress: &dyn Fn(&str),
) -> Result<Reproduction, String> {
    let start = Instant::now();
    let data = options.data.join(reading.name());
    std::fs::create_dir_all(&data).map_err(|e| format!("{}: {e}", data.display()))?;
    let progress = |line: &str| progress(&format!("{}: {line}", reading.name()));
    let base = Plan::paper(reading, options.fraction, 1.0);
    let mut periods = analysis::Periods::default();
    for set in base.period_sets() {
        let drops = plan::period_drops(options.fraction);
        progress(&format!(
            "rho cycles of {} ({} drops, seeds {}..)",
            set.id, drops, set.seed
        ));
        let cycles = cycles_of(&options, set, drops)?;
        periods.add(reading, set, drops, cycles);
    }
    progress("the model's characteristic numbers");
    let model = analysis::ModelNumbers::compute(reading, &periods).map_err(|e| e.0)?;
    let scale = periods.timescale_factor();
    let plan = Plan::paper(reading, options.fraction, scale);
    let mut sets = Vec::new();
    for set in &plan.sets {
        progress(&format!(
            "{}: {} drops of {}{}",
            set.id,
            set.drops,
            set.system,
            match set.overrides.as_slice() {
                [] => String::new(),
                own => format!(" ({})", own.join(" ")),
            }
        ));
        sets.push(run_set(&options, reading, set)?);
    }
    Ok(Reproduction {
        options,
        reading,
        plan,
        model,
        periods,
        sets,
        wall: start.elapsed().as_secs_f64(),
    })
}

/// The reproduction could not be run or written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ReproduceError(pub String);

/// Writes each reading's report, its figures and results.json into
/// `OUT/<reading>/`, and the overview of all of them into `OUT`; returns the overview's
/// path.
pub fn write(readings: &[Reproduction]) -> Result<PathBuf, ReproduceError> {
    write_report(readings).map_err(ReproduceError)
}

fn write_report(readings: &[Reproduction]) -> Result<PathBuf, String> {
    let first = readings.first().ok_or("no reading was run")?;
    let out = &first.options.out;
    let mut all = Vec::new();
    for r in readings {
        let dir = out.join(r.reading.name());
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let results = analysis::Results::of(r);
        figures::write_all(&dir, r)?;
        let json = serde_json::to_string_pretty(&results).map_err(|e| e.to_string())? + "\n";
        write_file(&dir.join("results.json"), &json)?;
        write_file(&dir.join("README.md"), &markdown::report(&results))?;
        all.push(results);
    }
    #[derive(serde::Serialize)]
    struct Overview<'a> {
        readings: &'a [analysis::Results],
    }
    let json =
        serde_json::to_string_pretty(&Overview { readings: &all }).map_err(|e| e.to_string())?;
    write_file(&out.join("results.json"), &(json + "\n"))?;
    let path = out.join("README.md");
    write_file(&path, &markdown::overview(&all))?;
    Ok(path)
}

fn write_file(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

//! The command line: clap parsing; the subcommands check their values before any work.

use cavity_qed::params::DriveReference;
use clap::{Args, Parser, Subcommand};
use cli_support::finite;
use std::path::PathBuf;

/// Co-simulates systems of FMI 2.0 and 3.0 Co-Simulation FMUs described in Modelica: the
/// atom-cavity plant and its feedback controller, or any other FMUs
#[derive(Debug, Parser)]
#[command(name = "composer", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a system file through the FMI master and write its outputs as CSV
    ///
    /// Loads every component's FMU, sets the start values of the system file (and of
    /// --set), steps them with the experiment's communication step (Gauss-Seidel in the
    /// declared order, or --jacobi) and writes `time` and one `component.variable` column
    /// per recorded variable, one row per communication point. Prints one summary line.
    Run(RunArgs),
    /// Export a system file as an SSP 1.0 archive (SystemStructure.ssd and the FMUs)
    ExportSsp(ExportSspArgs),
    /// Export a system file as one FMI 2.0 Co-Simulation FMU (a composite FMU)
    ///
    /// The FMU holds the system's FMUs byte for byte (as an SSP archive in its
    /// resources) and, as its binary, the composer's master over them: fmi2DoStep of h
    /// runs h / Interval steps of the system (h a whole multiple of its step), so any FMI
    /// tool runs the closed loop as one unit, with the results of `composer run`. Its
    /// variables are `component.variable`: every output and every unconnected input, or
    /// those --expose names (outputs, parameters, unconnected inputs).
    ExportFmu(ExportFmuArgs),
    /// Check a system file against its FMUs without running it
    Check(SystemArgs),
    /// List the components of a system and their variables (causality, type, unit, start)
    List(SystemArgs),
    /// Draw a CSV written by `composer run` like the paper's Figs. 6-8 (SVG)
    Plot(PlotArgs),
    /// Run N atom drops of a system through the FMI master and reduce them to the
    /// paper's statistics
    ///
    /// Drop i runs the system with its parameter `seed` = S + i on fresh FMU instances,
    /// on J jobs; the results do not depend on J. Writes DIR/drops.csv (one row per drop,
    /// flushed as each finishes), DIR/summary.json, and histograms of M, M' and the dwell
    /// times and the survival curve as SVG. An interrupted ensemble is completed with
    /// --resume, which runs only the missing drops and ends with the same files.
    ///
    /// Sweeps: a --set whose value is a list (`controller.lim=0.02,0.04` or `{...}`) or a
    /// range (`plant.drive_hi=0.2:0.1:0.5`, start:step:stop) runs the ensemble at every
    /// point of the product of the swept values, each in its own sub-folder of DIR
    /// (`00_controller.lim=0.02`, ...), with DIR/sweep.csv tabulating the points.
    Ensemble(EnsembleArgs),
    /// Run every data set of the paper at its size and write the reproduction report
    ///
    /// Table I (3D), the 2D sets of section IV.E, the strategies beyond the paper, the
    /// model's characteristic numbers, the rho period distribution (Fig. 3b) and the
    /// timescale study, as Markdown with SVG figures and results.json in --out; the
    /// ensembles' folders in --data.
    Reproduce(ReproduceArgs),
    /// Join the shards of an ensemble (DIR/shard-K/, from `ensemble --shard K/N`) into
    /// the files one run writes, byte for byte; a sweep's folder merges every point
    ///
    /// Refuses missing or incomplete shards, duplicate drops, and shards of different
    /// systems, overrides, seeds, sizes or versions, saying what to rerun.
    Merge(MergeArgs),
    /// Run an ensemble (or a sweep) on a Slurm cluster: one job array of shards and a
    /// merge job after it
    ///
    /// Writes DIR/slurm/array.sh (task t runs sweep point t / M, shard t % M of M, with
    /// --resume) and DIR/slurm/merge.sh (`composer merge DIR`); --submit submits both
    /// with sbatch, the merge with --dependency=afterok. After a failed task, rerun with
    /// --resume --submit: only the unfinished shards run again. The composer binary, the
    /// system file, its FMUs and DIR must be on a file system every node sees.
    Slurm(SlurmArgs),
}

/// A system file and where its FMUs are found.
#[derive(Debug, Args)]
pub struct SystemArgs {
    /// The system file (a Modelica model; see docs/composer.md)
    #[arg(value_name = "SYSTEM.mo")]
    pub system: PathBuf,
    /// A folder searched for a component type's FMU (`<Type>.fmu` or an unpacked
    /// `<Type>/`), before COMPOSER_FMU_PATH, the system file's folder and a checkout's
    /// target/fmu/ (repeatable)
    #[arg(long, value_name = "DIR")]
    pub fmu_path: Vec<PathBuf>,
    /// Set a parameter or input start value, as in the system file: `plant.seed=7`,
    /// `controller.strategy=Strategy.naive`, or a system parameter `seed=7` (repeatable)
    /// (`ensemble` and `slurm`: a list `a,b,c` or a range `start:step:stop` sweeps it;
    /// `--sweep` is the same flag)
    #[arg(long = "set", visible_alias = "sweep", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Print no warnings (unconnected inputs, nothing recorded); errors still print
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// Stop time [s], instead of the experiment annotation's StopTime
    #[arg(long, value_name = "T", value_parser = finite, allow_negative_numbers = true)]
    pub stop_time: Option<f64>,
    /// Relative tolerance passed to every FMU's fmi2SetupExperiment, instead of the
    /// experiment annotation's Tolerance [default: the annotation's, else each FMU's
    /// DefaultExperiment tolerance, else none]
    #[arg(long, value_name = "TOL", value_parser = finite)]
    pub tolerance: Option<f64>,
    /// The file to write: CSV, or the Arrow IPC file format (Feather v2) when it ends in
    /// .arrow, .feather or .ipc (pandas.read_feather, polars.read_ipc) [default:
    /// SYSTEM.csv beside the system file]
    #[arg(long, value_name = "FILE.csv|FILE.arrow")]
    pub out: Option<PathBuf>,
    /// The variables to record, `component.variable,...` [default: every output]
    #[arg(long, value_name = "COMP.VAR,...", value_delimiter = ',')]
    pub record: Vec<String>,
    /// Couple by Jacobi (every input from the outputs of the previous communication
    /// point: one step of delay on every connection) instead of Gauss-Seidel
    #[arg(long)]
    pub jacobi: bool,
}

#[derive(Debug, Args)]
pub struct ExportSspArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// The archive to write
    #[arg(short = 'o', long = "out", value_name = "FILE.ssp")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ExportFmuArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// The FMU to write
    #[arg(short = 'o', long = "out", value_name = "FILE.fmu")]
    pub out: PathBuf,
    /// The composite's variables, `component.variable,...` [default: every output and
    /// every unconnected input]
    #[arg(long, value_name = "COMP.VAR,...", value_delimiter = ',')]
    pub expose: Vec<String>,
    /// Couple by Jacobi instead of Gauss-Seidel (as `composer run --jacobi`)
    #[arg(long)]
    pub jacobi: bool,
    /// The composite FMU binary [default: libfmu_composite.so beside this program]
    #[arg(long, value_name = "FILE.so")]
    pub binary: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A CSV written by `composer run`
    #[arg(value_name = "FILE.csv")]
    pub csv: PathBuf,
    /// The SVG to write [default: FILE.svg beside the CSV]
    #[arg(short = 'o', long = "out", value_name = "FILE.svg")]
    pub out: Option<PathBuf>,
    /// Radius of the mode-waist circle in the transverse-plane panel [um]
    #[arg(long, value_name = "W", default_value_t = 14.0, value_parser = finite, allow_negative_numbers = true)]
    pub waist_um: f64,
    /// Title above the figure [default: the CSV's file name]
    #[arg(long)]
    pub title: Option<String>,
}

#[derive(Debug, Args)]
pub struct EnsembleArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// Number of drops (>= 1)
    #[arg(long, value_name = "N")]
    pub drops: u64,
    /// Seed of drop 0: drop i has seed S + i
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Parallel jobs, 1 to 4 x the available cores [default: the available cores]
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// The output folder
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Complete the ensemble in DIR: run only the drops missing from its drops.csv
    #[arg(long)]
    pub resume: bool,
    /// Also write the first K drops' whole runs (every output at every communication
    /// point) to DIR/trajectories/drop-NNNNNN.csv, for figures
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub trajectories: u64,
    /// Run only shard K of N (0 <= K < N): the contiguous drops floor(K D/N) ..
    /// floor((K+1) D/N), into DIR/shard-K/; `composer merge DIR` joins the shards into
    /// the files one run writes. With --resume a shard starts afresh if it has no folder
    #[arg(long, value_name = "K/N", value_parser = composer::ensemble::Shard::parse)]
    pub shard: Option<composer::ensemble::Shard>,
    /// Run only point P (0-based, in the order of DIR/sweep.json) of a sweep
    #[arg(long, value_name = "P")]
    pub point: Option<u64>,
}

impl EnsembleArgs {
    /// The checked number of jobs.
    pub fn jobs(&self) -> Result<usize, cli_support::Failure> {
        checked_jobs(self.jobs)
    }
}

/// `--jobs`, checked: 1 to 4 × the available cores, the cores when not given.
pub fn checked_jobs(jobs: Option<usize>) -> Result<usize, cli_support::Failure> {
    let cores = available_cores();
    let jobs = jobs.unwrap_or(cores);
    let most = 4 * cores;
    if !(1..=most).contains(&jobs) {
        return Err(cli_support::Failure::invalid(
            "--jobs",
            jobs,
            format!("1..={most} (4 x the {cores} available cores)"),
        ));
    }
    Ok(jobs)
}

/// The processors this process may use.
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// The folder of the example system files
    #[arg(long, value_name = "DIR", default_value = "examples")]
    pub examples: PathBuf,
    /// A folder searched for the FMUs, as in `composer run` (repeatable)
    #[arg(long, value_name = "DIR")]
    pub fmu_path: Vec<PathBuf>,
    /// The ensembles' folders (drops.csv, summary.json, figures), one per data set
    #[arg(long, value_name = "DIR", default_value = "target/reproduction")]
    pub data: PathBuf,
    /// Where the report (README.md), its figures and results.json go
    #[arg(long, value_name = "DIR", default_value = "docs/reproduction")]
    pub out: PathBuf,
    /// Parallel jobs [default: the available cores]
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// The fraction of the paper's drop counts (1: the reproduction; less for a quick
    /// look, and the report says so)
    #[arg(long, value_name = "F", default_value_t = 1.0, value_parser = finite)]
    pub fraction: f64,
    /// Complete the data sets already in --data instead of running them afresh
    #[arg(long)]
    pub resume: bool,
    /// The readings of the paper's drive levels to run, comma-separated: photons in the
    /// empty cavity on resonance, or at the probe frequency
    #[arg(long, value_enum, value_name = "READING", value_delimiter = ',', default_values_t = [DriveReference::Resonance, DriveReference::Probe])]
    pub reading: Vec<DriveReference>,
    /// The source revision to print in the report [default: unknown]
    #[arg(long, value_name = "REV", default_value = "unknown")]
    pub revision: String,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The ensemble's folder (the --out of its shards)
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
}

#[derive(Debug, Args)]
pub struct SlurmArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// Number of drops of each ensemble (>= 1)
    #[arg(long, value_name = "N")]
    pub drops: u64,
    /// Seed of drop 0: drop i has seed S + i, whatever the shards
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Shards of each ensemble (array tasks per sweep point), 1..=N
    #[arg(long, value_name = "M")]
    pub shards: u64,
    /// The output folder, on a shared file system
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Threads of each task (its --cpus-per-task)
    #[arg(long, value_name = "J", default_value_t = 1)]
    pub jobs: usize,
    /// Slurm partition (sbatch --partition)
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,
    /// Time limit of each task (sbatch --time, e.g. 1:00:00)
    #[arg(long, value_name = "T")]
    pub time: Option<String>,
    /// Submit the array and the merge job with sbatch
    #[arg(long)]
    pub submit: bool,
    /// Only the shards not yet complete in DIR
    #[arg(long)]
    pub resume: bool,
}

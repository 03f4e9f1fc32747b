//! The command line: clap parsing, then validation into a [`Setting`] with errors in the
//! flags' own units.

use cavity_qed::cli::{check_writable, finite, shown, Failure};
use cavity_qed::{MotionMode, ParameterError};
use clap::{Args, Parser, Subcommand};
use composer::Setting;
use feedback::{Level, Strategy};
use std::path::PathBuf;

/// Co-simulates systems of FMI 2.0 Co-Simulation FMUs described in Modelica: the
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
    /// Check a system file against its FMUs without running it
    Check(SystemArgs),
    /// List the components of a system and their variables (causality, type, unit, start)
    List(SystemArgs),
    /// Draw a CSV written by `composer run` like the paper's Figs. 6-8 (SVG)
    Plot(PlotArgs),
    /// Run atom drops with the controller in the loop and print the statistics
    ///
    /// Runs N drops (seeds S, S+1, ...) at 1 us information steps and prints the trigger
    /// fraction, the dwell statistics, the figure of merit M and the energy change. The
    /// results do not depend on --threads.
    Ensemble(EnsembleArgs),
}

/// A system file and where its FMUs are found.
#[derive(Debug, Args)]
pub struct SystemArgs {
    /// The system file (a Modelica model; see the README's "System language")
    #[arg(value_name = "SYSTEM.mo")]
    pub system: PathBuf,
    /// A folder searched for a component type's FMU (`<Type>.fmu` or an unpacked
    /// `<Type>/`), before COMPOSER_FMU_PATH, the system file's folder and a checkout's
    /// target/fmu/ (repeatable)
    #[arg(long, value_name = "DIR")]
    pub fmu_path: Vec<PathBuf>,
    /// Set a parameter or input start value, as in the system file: `plant.seed=7`,
    /// `controller.strategy=Strategy.naive`, or a system parameter `seed=7` (repeatable)
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub system: SystemArgs,
    /// Stop time [s], instead of the experiment annotation's StopTime
    #[arg(long, value_name = "T", value_parser = finite, allow_negative_numbers = true)]
    pub stop_time: Option<f64>,
    /// The CSV to write [default: SYSTEM.csv beside the system file]
    #[arg(long, value_name = "FILE.csv")]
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
    /// Number of drops (>= 1)
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub drops: u64,
    /// Seed of the first drop
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Worker threads, 1 to 4 x the available cores [default: the available cores]
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Switching strategy
    #[arg(long, value_enum, default_value_t = Strategy::WaitCycle)]
    pub strategy: Strategy,
    /// three_d: levels hi/lo, M over 415-615 us, drops cut off at 5 ms; two_d (the
    /// paper's IV.E): x held at an antinode, levels exhi/hi, substeps of 1/30 us, M' over
    /// 1015-1215 us, cut off at 30 ms; frozen: the atom held at its start (checks)
    #[arg(long, value_enum, default_value_t = MotionMode::ThreeD)]
    pub motion: MotionMode,
    /// Open-loop switching interval [us] (only with --strategy open_loop) [default: 45]
    #[arg(long, value_name = "P", value_parser = finite, allow_negative_numbers = true)]
    pub open_loop_period_us: Option<f64>,
    /// Level held after the trigger (only with --strategy constant) [default: hi; exhi
    /// with --motion two_d]
    #[arg(long, value_enum)]
    pub constant_level: Option<Level>,
    /// Longest simulated time per drop [ms] (> 0) [default: 5; 30 with --motion two_d]
    #[arg(long, value_name = "M", value_parser = finite, allow_negative_numbers = true)]
    pub max_time_ms: Option<f64>,
    /// Longest dynamical substep [ns], 0.001 to 1000 [default: 5; 33.33 (1/30 us) with
    /// --motion two_d]
    #[arg(long, value_name = "H", value_parser = finite, allow_negative_numbers = true)]
    pub max_substep_ns: Option<f64>,
    /// Height of the MOT above the cavity axis [mm] [default: 1.2]
    #[arg(long, value_name = "H", value_parser = finite, allow_negative_numbers = true)]
    pub mot_height_mm: Option<f64>,
    /// Temperature of the released atoms [uK] [default: 10]
    #[arg(long, value_name = "T", value_parser = finite, allow_negative_numbers = true)]
    pub temperature_uk: Option<f64>,
    /// Full width of the aperture between the mirrors [um] [default: 20]
    #[arg(long, value_name = "A", value_parser = finite, allow_negative_numbers = true)]
    pub aperture_um: Option<f64>,
    /// Trigger threshold on the trigger filter's transmission [photons] [default: 0.02]
    #[arg(long, value_name = "T", value_parser = finite, allow_negative_numbers = true)]
    pub trigger_threshold: Option<f64>,
    /// Cut-off of the trigger's RC low-pass [kHz] [default: 10]
    #[arg(long, value_name = "F", value_parser = finite, allow_negative_numbers = true)]
    pub trigger_cutoff_khz: Option<f64>,
    /// Overall detection efficiency, 0 < E <= 1 [default: 0.3]
    #[arg(long, value_name = "E", value_parser = finite, allow_negative_numbers = true)]
    pub detection_efficiency: Option<f64>,
    /// Also write one CSV line per drop to this file (checked before the run)
    #[arg(long, value_name = "FILE.csv")]
    pub records: Option<PathBuf>,
}

/// The available cores.
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A flag with a value in its own units, its factor to SI units, the parameter (as the
/// library names it) and the field it sets.
struct Scaled {
    flag: &'static str,
    value: Option<f64>,
    unit: f64,
    name: &'static str,
    set: fn(&mut Setting, f64),
}

/// The drop distribution of a preset (every preset drops atoms).
fn drop_of(s: &mut Setting) -> &mut cavity_qed::DropDistribution {
    s.plant.drop.as_mut().expect("the presets drop atoms")
}

impl EnsembleArgs {
    fn scaled(&self) -> [Scaled; 8] {
        let s = |flag, value, unit, name, set| Scaled {
            flag,
            value,
            unit,
            name,
            set,
        };
        [
            s(
                "--open-loop-period-us",
                self.open_loop_period_us,
                1e-6,
                "open_loop_period",
                |s, v| s.controller.open_loop_period = v,
            ),
            s(
                "--max-substep-ns",
                self.max_substep_ns,
                1e-9,
                "max_substep",
                |s, v| s.plant.max_substep = v,
            ),
            s(
                "--mot-height-mm",
                self.mot_height_mm,
                1e-3,
                "drop_mot_height",
                |s, v| drop_of(s).mot_height = v,
            ),
            s(
                "--temperature-uk",
                self.temperature_uk,
                1e-6,
                "drop_temperature",
                |s, v| drop_of(s).temperature = v,
            ),
            s(
                "--aperture-um",
                self.aperture_um,
                1e-6,
                "drop_aperture",
                |s, v| drop_of(s).aperture = v,
            ),
            s(
                "--trigger-threshold",
                self.trigger_threshold,
                1.0,
                "trigger_threshold",
                |s, v| s.controller.trigger_threshold = v,
            ),
            s(
                "--trigger-cutoff-khz",
                self.trigger_cutoff_khz,
                1e3,
                "trigger_cutoff",
                |s, v| s.controller.trigger_cutoff = v,
            ),
            s(
                "--detection-efficiency",
                self.detection_efficiency,
                1.0,
                "detection_efficiency",
                |s, v| s.plant.detection_efficiency = v,
            ),
        ]
    }

    /// The flag that sets the library parameter `name`, and its value as the user gave it.
    fn flag_of(&self, name: &str) -> Option<(&'static str, f64)> {
        self.scaled()
            .into_iter()
            .find(|s| s.name == name)
            .and_then(|s| Some((s.flag, s.value?)))
    }

    /// The library's complaint about a parameter, as the flag that set it.
    fn parameter_error(&self, e: &ParameterError) -> Failure {
        match self.flag_of(e.name) {
            Some((flag, v)) => Failure::invalid(flag, shown(v), &e.allowed),
            None => Failure::Usage(e.to_string()),
        }
    }

    /// The number of threads, checked.
    pub fn threads(&self) -> Result<usize, Failure> {
        let cores = available_cores();
        let threads = self.threads.unwrap_or(cores);
        let most = 4 * cores;
        if !(1..=most).contains(&threads) {
            return Err(Failure::invalid(
                "--threads",
                threads,
                format!("1..={most} (4 x the {cores} available cores)"),
            ));
        }
        Ok(threads)
    }

    /// The checked setting: the preset of `--motion`, with every flag given applied.
    pub fn setting(&self) -> Result<Setting, Failure> {
        if self.drops == 0 {
            return Err(Failure::invalid("--drops", 0, "a whole number >= 1"));
        }
        self.seed.checked_add(self.drops - 1).ok_or_else(|| {
            Failure::flag(
                "--seed",
                format!("{} + {} drops overflows", self.seed, self.drops),
            )
        })?;
        self.only_with(
            "--open-loop-period-us",
            self.open_loop_period_us.is_some(),
            Strategy::OpenLoop,
        )?;
        self.only_with(
            "--constant-level",
            self.constant_level.is_some(),
            Strategy::Constant,
        )?;
        if self.constant_level == Some(Level::ExLo) {
            return Err(Failure::invalid(
                "--constant-level",
                "exlo",
                "lo, hi or exhi (a trapping level)",
            ));
        }
        let mut s = Setting::for_motion(self.motion);
        s.controller.strategy = self.strategy;
        if let Some(level) = self.constant_level {
            s.controller.constant_level = level;
        }
        if let Some(ms) = self.max_time_ms {
            if ms <= 0.0 {
                return Err(Failure::invalid(
                    "--max-time-ms",
                    shown(ms),
                    "a finite value > 0",
                ));
            }
            s.max_time = ms * 1e-3;
        }
        if let Some(h) = self.mot_height_mm {
            let start_mm = drop_of(&mut s).start_height * 1e3;
            if h <= start_mm {
                return Err(Failure::invalid(
                    "--mot-height-mm",
                    shown(h),
                    format!("above the drop's start, {start_mm} mm"),
                ));
            }
        }
        if let Some(h) = self.max_substep_ns {
            if !(1e-3..=1e3).contains(&h) {
                return Err(Failure::invalid(
                    "--max-substep-ns",
                    shown(h),
                    "0.001 to 1000 ns",
                ));
            }
        }
        for sc in self.scaled() {
            if let Some(v) = sc.value {
                (sc.set)(&mut s, v * sc.unit);
            }
        }
        s.plant.validate().map_err(|e| self.parameter_error(&e))?;
        if let Err(feedback::Error::InvalidParameter {
            name,
            value,
            allowed,
        }) = s.controller.validate()
        {
            return Err(self.parameter_error(&ParameterError {
                name,
                value,
                allowed: allowed.into(),
            }));
        }
        if let Some(file) = &self.records {
            check_writable("--records", file)?;
        }
        Ok(s)
    }

    /// `flag`, if `given`, belongs to `strategy` only: an error under any other.
    fn only_with(&self, flag: &str, given: bool, strategy: Strategy) -> Result<(), Failure> {
        if given && self.strategy != strategy {
            return Err(Failure::flag(
                flag,
                format!(
                    "only used by --strategy {} (not {})",
                    name(strategy),
                    name(self.strategy)
                ),
            ));
        }
        Ok(())
    }
}

/// A strategy's name on the command line.
fn name(strategy: Strategy) -> String {
    use clap::ValueEnum;
    strategy
        .to_possible_value()
        .map_or_else(|| format!("{strategy:?}"), |v| v.get_name().to_string())
}

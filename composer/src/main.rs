//! `composer`: runs drops of the closed loop and prints the paper's statistics.
//!
//! ```text
//! composer ensemble --drops 2000 --strategy wait_cycle --motion three_d
//! ```

use cavity_qed::{MotionMode, PlantParameters};
use composer::{run_ensemble, LoopConfig};
use feedback::{Level, Params, Strategy};
use std::process::ExitCode;

const USAGE: &str = "\
usage: composer ensemble [--drops N] [--seed S] [--threads T] [--strategy NAME] [--motion MODE]
                         [--open-loop-period-us P] [--max-time-ms M] [--substeps K]
                         [--mot-height-mm H] [--temperature-uk T] [--aperture-um A]
                         [--trigger-threshold T] [--trigger-cutoff-khz F] [--detection-efficiency E]
                         [--constant-level lo|hi|exhi] [--records FILE.csv]

Runs N atom drops (seeds S, S+1, ...) of the plant with the controller in the loop, 1 us
information steps, and prints the trigger fraction, the dwell statistics and the figure of
merit M of the paper.
--strategy  constant | open_loop | naive | perfect_sensing | wait_cycle (default)
--motion    three_d (default; levels hi/lo, M over 415-615 us) |
            two_d (the paper's IV.E: levels exhi/hi, 30 substeps, M' over 1015-1215 us)";

struct UsageError(String);

fn value<T: std::str::FromStr>(flag: &str, v: Option<&String>) -> Result<T, UsageError> {
    let v = v.ok_or_else(|| UsageError(format!("{flag}: missing value")))?;
    v.parse()
        .map_err(|_| UsageError(format!("{flag}: `{v}` is not a valid value")))
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(UsageError(m)) if m.is_empty() => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Err(UsageError(m)) => {
            eprintln!("composer: {m}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), UsageError> {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    match it.next().map(String::as_str) {
        Some("ensemble") => {}
        None | Some("-h" | "--help") => return Err(UsageError(String::new())),
        Some(other) => {
            return Err(UsageError(format!(
                "unknown command `{other}` (expected `ensemble`)"
            )))
        }
    }
    let mut plant = PlantParameters::default();
    let mut ctrl = Params::default();
    let (mut drops, mut seed, mut threads) = (
        200u64,
        1u64,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
    );
    let mut two_d = false;
    let mut max_time: Option<f64> = None;
    let mut substeps: Option<u32> = None;
    let mut records_file: Option<String> = None;
    let mut constant_level: Option<Level> = None;
    let mut drop = plant.drop.expect("the default plant drops atoms");
    while let Some(flag) = it.next() {
        let v = it.next();
        match flag.as_str() {
            "--drops" => drops = value(flag, v)?,
            "--seed" => seed = value(flag, v)?,
            "--threads" => threads = value(flag, v)?,
            "--strategy" => {
                ctrl.strategy = match value::<String>(flag, v)?.as_str() {
                    "constant" => Strategy::Constant,
                    "open_loop" => Strategy::OpenLoop,
                    "naive" => Strategy::Naive,
                    "perfect_sensing" => Strategy::PerfectSensing,
                    "wait_cycle" => Strategy::WaitCycle,
                    other => return Err(UsageError(format!("--strategy: `{other}` is not one of constant, open_loop, naive, perfect_sensing, wait_cycle"))),
                }
            }
            "--motion" => {
                two_d = match value::<String>(flag, v)?.as_str() {
                    "three_d" => false,
                    "two_d" => true,
                    other => return Err(UsageError(format!("--motion: `{other}` is not three_d or two_d"))),
                }
            }
            "--open-loop-period-us" => ctrl.open_loop_period = value::<f64>(flag, v)? * 1e-6,
            "--max-time-ms" => max_time = Some(value::<f64>(flag, v)? * 1e-3),
            "--substeps" => substeps = Some(value(flag, v)?),
            "--mot-height-mm" => drop.mot_height = value::<f64>(flag, v)? * 1e-3,
            "--temperature-uk" => drop.temperature = value::<f64>(flag, v)? * 1e-6,
            "--aperture-um" => drop.aperture = value::<f64>(flag, v)? * 1e-6,
            "--trigger-threshold" => ctrl.trigger_threshold = value(flag, v)?,
            "--detection-efficiency" => plant.detection_efficiency = value(flag, v)?,
            "--trigger-cutoff-khz" => ctrl.trigger_cutoff = value::<f64>(flag, v)? * 1e3,
            "--constant-level" => {
                constant_level = Some(match value::<String>(flag, v)?.as_str() {
                    "lo" => Level::Lo,
                    "hi" => Level::Hi,
                    "exhi" => Level::ExHi,
                    other => return Err(UsageError(format!("--constant-level: `{other}` is not lo, hi or exhi"))),
                })
            }
            "--records" => records_file = Some(value(flag, v)?),
            "-h" | "--help" => return Err(UsageError(String::new())),
            other => return Err(UsageError(format!("unknown flag `{other}` (see --help)"))),
        }
    }
    plant.drop = Some(drop);
    if two_d {
        plant.motion = MotionMode::TwoD;
        plant.substeps = 30;
        (ctrl.level_high, ctrl.level_low, ctrl.constant_level) =
            (Level::ExHi, Level::Hi, Level::ExHi);
    }
    if let Some(level) = constant_level {
        ctrl.constant_level = level;
    }
    if let Some(s) = substeps {
        plant.substeps = s;
    }
    plant.validate().map_err(|e| UsageError(e.to_string()))?;
    let mut cfg = LoopConfig::new(plant, ctrl).map_err(UsageError)?;
    if two_d {
        cfg.late_window = (1015e-6, 1215e-6);
        cfg.max_time = 30e-3;
    }
    if let Some(m) = max_time {
        cfg.max_time = m;
    }
    let start = std::time::Instant::now();
    let s = run_ensemble(&cfg, seed, drops, threads).map_err(UsageError)?;
    let wall = start.elapsed().as_secs_f64();
    let us = |e: composer::stats::Estimate| {
        format!("{:.1} ± {:.1} us", e.mean * 1e6, e.standard_error * 1e6)
    };
    let triggered = s
        .records
        .iter()
        .filter(|r| r.trigger_time.is_some())
        .count();
    let with_m = s
        .records
        .iter()
        .filter(|r| r.figure_of_merit.is_some())
        .count();
    let censored = s.records.iter().filter(|r| r.censored).count();
    println!(
        "strategy {:?}, motion {}, {} drops (seeds {}..{}), {} threads, {:.1} s wall",
        ctrl.strategy,
        if two_d { "two_d" } else { "three_d" },
        drops,
        seed,
        seed + drops - 1,
        threads,
        wall
    );
    println!(
        "triggered:            {triggered} ({:.1} ± {:.1} %)",
        100.0 * s.trigger_fraction.mean,
        100.0 * s.trigger_fraction.standard_error
    );
    println!(
        "dwell past the late window (have M): {with_m} ({:.1} ± {:.1} % of triggered)",
        100.0 * s.long_dwell_fraction.mean,
        100.0 * s.long_dwell_fraction.standard_error
    );
    println!(
        "mean dwell:           {} ({censored} cut off at {:.1} ms)",
        us(s.mean_dwell),
        cfg.max_time * 1e3
    );
    println!("exponential lifetime: {}", us(s.lifetime));
    println!(
        "figure of merit M:    {:.3} ± {:.3} (n = {})",
        s.figure_of_merit.mean, s.figure_of_merit.standard_error, s.figure_of_merit.n
    );
    let rho_trig: Vec<f64> = s.records.iter().filter_map(|r| r.rho_at_trigger).collect();
    let near = rho_trig
        .iter()
        .filter(|&&r| r < cfg.plant.cavity.waist)
        .count();
    println!(
        "rho at trigger:       {:.2} ± {:.2} um; {near} of {} within w0",
        composer::stats::estimate(&rho_trig).mean * 1e6,
        composer::stats::estimate(&rho_trig).standard_error * 1e6,
        rho_trig.len()
    );
    let uk = |e: composer::stats::Estimate| {
        format!(
            "{:.1} ± {:.1} uK",
            e.mean / cavity_qed::K_B * 1e6,
            e.standard_error / cavity_qed::K_B * 1e6
        )
    };
    println!(
        "energy change:        {} x k_B (late − early window; early-window energy {} x k_B)",
        uk(s.energy_change),
        uk(s.early_energy)
    );
    if let Some(file) = records_file {
        let mut csv = String::from(
            "seed,trigger_time_s,escape_time_s,dwell_s,censored,figure_of_merit,switches\n",
        );
        let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
        for r in &s.records {
            csv.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                r.seed,
                opt(r.trigger_time),
                opt(r.escape_time),
                opt(r.dwell),
                r.censored,
                opt(r.figure_of_merit),
                r.switches
            ));
        }
        std::fs::write(&file, csv)
            .map_err(|e| UsageError(format!("--records: cannot write `{file}`: {e}")))?;
        println!("records:              {file}");
    }
    Ok(())
}

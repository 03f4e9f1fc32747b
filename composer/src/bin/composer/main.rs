//! `composer`: co-simulates a system file's FMUs, checks and lists systems, plots runs,
//! and runs ensembles of drops with the paper's statistics.
//!
//! ```text
//! composer run examples/WaitCycle3D.mo --set seed=7 --out drop7.csv
//! composer plot drop7.csv -o drop7.svg
//! composer ensemble --drops 2000 --strategy wait_cycle --motion three_d
//! ```

mod args;
mod systems;

use args::{Cli, Command, EnsembleArgs};
use cavity_qed::cli::{self, print, Failure};
use composer::stats::{estimate, Estimate};
use composer::{run_ensemble, EnsembleSummary, LoopConfig};

fn main() -> std::process::ExitCode {
    let cli: Cli = cli::parse("composer");
    cli::finish(
        "composer",
        match cli.command {
            Command::Run(a) => systems::run(&a),
            Command::Check(a) => systems::check(&a),
            Command::List(a) => systems::list(&a),
            Command::Plot(a) => systems::plot(&a),
            Command::Ensemble(a) => ensemble(&a),
        },
    )
}

/// `composer ensemble`: every flag is checked (and the records file opened) before the
/// drops run.
fn ensemble(a: &EnsembleArgs) -> Result<(), Failure> {
    let threads = a.threads()?;
    let cfg = a.setting()?.build().map_err(Failure::Usage)?;
    let start = std::time::Instant::now();
    let s = run_ensemble(&cfg, a.seed, a.drops, threads).map_err(Failure::Other)?;
    let wall = start.elapsed().as_secs_f64();
    print(&summary(a, &cfg, &s, threads, wall))?;
    if let Some(file) = &a.records {
        std::fs::write(file, records_csv(&s)).map_err(|e| {
            Failure::Other(format!("--records: cannot write `{}`: {e}", file.display()))
        })?;
        print(&format!("records:              {}\n", file.display()))?;
    }
    Ok(())
}

/// The printed statistics.
fn summary(
    a: &EnsembleArgs,
    cfg: &LoopConfig,
    s: &EnsembleSummary,
    threads: usize,
    wall: f64,
) -> String {
    let us = |e: Estimate| format!("{:.1} ± {:.1} us", e.mean * 1e6, e.standard_error * 1e6);
    let uk = |e: Estimate| {
        let k = cavity_qed::K_B;
        format!(
            "{:.1} ± {:.1} uK",
            e.mean / k * 1e6,
            e.standard_error / k * 1e6
        )
    };
    let count =
        |f: &dyn Fn(&composer::DropRecord) -> bool| s.records.iter().filter(|r| f(r)).count();
    let triggered = count(&|r| r.trigger_time.is_some());
    let with_m = count(&|r| r.figure_of_merit.is_some());
    let censored = count(&|r| r.censored);
    let rho_trig: Vec<f64> = s.records.iter().filter_map(|r| r.rho_at_trigger).collect();
    let near = rho_trig
        .iter()
        .filter(|&&r| r < cfg.plant.cavity.waist)
        .count();
    let rho = estimate(&rho_trig);
    let motion = match cfg.plant.motion {
        cavity_qed::MotionMode::ThreeD => "three_d",
        cavity_qed::MotionMode::TwoD => "two_d",
        cavity_qed::MotionMode::Frozen => "frozen",
    };
    [
        format!(
            "strategy {:?}, motion {motion}, {} drops (seeds {}..{}), {threads} threads, {wall:.1} s wall",
            cfg.controller.strategy,
            a.drops,
            a.seed,
            a.seed + a.drops - 1,
        ),
        format!(
            "triggered:            {triggered} ({:.1} ± {:.1} %)",
            100.0 * s.trigger_fraction.mean,
            100.0 * s.trigger_fraction.standard_error
        ),
        format!(
            "dwell past the late window (have M): {with_m} ({:.1} ± {:.1} % of triggered)",
            100.0 * s.long_dwell_fraction.mean,
            100.0 * s.long_dwell_fraction.standard_error
        ),
        format!(
            "mean dwell:           {} ({censored} cut off at {:.1} ms)",
            us(s.mean_dwell),
            cfg.max_time * 1e3
        ),
        format!("exponential lifetime: {}", us(s.lifetime)),
        format!(
            "figure of merit M:    {:.3} ± {:.3} (n = {})",
            s.figure_of_merit.mean, s.figure_of_merit.standard_error, s.figure_of_merit.n
        ),
        format!(
            "rho at trigger:       {:.2} ± {:.2} um; {near} of {} within w0",
            rho.mean * 1e6,
            rho.standard_error * 1e6,
            rho_trig.len()
        ),
        format!(
            "energy change:        {} x k_B (late − early window; early-window energy {} x k_B)",
            uk(s.energy_change),
            uk(s.early_energy)
        ),
    ]
    .map(|line| line + "\n")
    .concat()
}

/// One CSV line per drop (times in s, in their shortest exact decimal form).
fn records_csv(s: &EnsembleSummary) -> String {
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
    csv
}

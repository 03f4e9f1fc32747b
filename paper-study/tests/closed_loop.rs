//! The in-process closed loop (the reference the FMI path is checked against):
//! determinism, and the bookkeeping of trigger, dwell and figure of merit.

use cavity_qed::{MotionMode, PlantParameters};
use feedback::{Params, Strategy};
use paper_study::stats::fraction;
use paper_study::{run_drop, LoopConfig};
use rayon::prelude::*;

fn config() -> LoopConfig {
    LoopConfig::new(PlantParameters::default(), Params::default()).unwrap()
}

#[test]
fn a_drop_is_deterministic_in_its_seed() {
    let cfg = config();
    assert_eq!(run_drop(&cfg, 5).unwrap(), run_drop(&cfg, 5).unwrap());
    assert_ne!(run_drop(&cfg, 5).unwrap(), run_drop(&cfg, 6).unwrap());
}

#[test]
fn a_noiseless_atom_on_the_axis_triggers_and_its_dwell_runs_from_the_trigger() {
    // No shot noise, an atom held where the exlo transmission peaks (0.034 photons, above
    // the trigger threshold): the filtered transmission rises to it and the trap
    // triggers; the frozen
    // atom never escapes, so the drop is cut off at max_time (censored) and has an M.
    let plant = PlantParameters {
        motion: MotionMode::Frozen,
        drop: None,
        position: [0.0, 4.5e-6, 0.0], // near the peak of T(rho) at exlo (g ≈ 0.9 g0)
        shot_noise: false,
        ..PlantParameters::default()
    };
    let ctrl = Params {
        strategy: Strategy::OpenLoop,
        ..Params::default()
    };
    let mut cfg = LoopConfig::new(plant, ctrl).unwrap();
    cfg.max_time = 1e-3;
    let r = run_drop(&cfg, 1).unwrap();
    let t0 = r.trigger_time.expect("the trap triggers");
    assert!(t0 > 0.0 && t0 < 100e-6, "trigger at {t0}");
    assert!(r.censored && r.escape_time.is_none());
    assert!((r.dwell.unwrap() - (1e-3 - t0)).abs() < 1e-12);
    // Open loop switches every 45 µs after the trigger: ~ (1 ms − t0)/45 µs switches.
    let expected = ((1e-3 - t0) / 45e-6).floor() as u64;
    assert!(
        r.switches.abs_diff(expected) <= 1,
        "{} switches, expected ~{expected}",
        r.switches
    );
    assert!(r.figure_of_merit.is_some());
}

#[test]
fn at_the_defaults_drops_trigger_on_atoms_not_on_noise_at_the_papers_rate() {
    // The calibration the README documents: about 27 % of drops trigger (the paper's
    // Table I: 534 of 2000), and a trigger means an atom near the axis, not shot noise.
    let cfg = config();
    let records: Vec<_> = (1..=400u64)
        .into_par_iter()
        .map(|seed| run_drop(&cfg, seed).unwrap())
        .collect();
    let triggered = records.iter().filter(|r| r.trigger_time.is_some()).count();
    let f = fraction(triggered, records.len());
    assert!(
        (f.mean - 0.27).abs() < 4.0 * f.standard_error,
        "trigger fraction {:.3} ± {:.3}",
        f.mean,
        f.standard_error
    );
    let rho: Vec<f64> = records.iter().filter_map(|r| r.rho_at_trigger).collect();
    let near = rho
        .iter()
        .filter(|&&r| r < PlantParameters::default().cavity.waist)
        .count();
    assert!(
        near as f64 >= 0.95 * rho.len() as f64,
        "{near} of {} triggers within w0",
        rho.len()
    );
}

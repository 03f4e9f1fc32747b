//! The shipped example systems run through the FMI master (the packaged FMUs, loaded by
//! `fmi2-import`) give exactly what the in-process closed loop gives: the same trigger
//! time, end time and switch count, bit for bit, for every strategy, in 3D and 2D.
//!
//! Needs the packaged FMUs in `target/fmu/` (`cargo xtask fmu`, which `cargo xtask test`
//! runs before the Rust tests).

use composer::master::Scheme;
use composer::reproduce::plan::Reading;
use composer::run::{run, FmuCache, RunOptions};
use composer::system::{self, SearchPath};
use composer::{run_drop, Setting};
use feedback::{Level, Strategy};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn require_fmus() {
    for name in ["AtomCavity", "FeedbackController"] {
        let p = root().join("target/fmu").join(format!("{name}.fmu"));
        assert!(
            p.exists(),
            "{} is missing: run `cargo xtask fmu` first (`cargo xtask test` does)",
            p.display()
        );
    }
}

/// The in-process setting that the example `file` describes (the examples read the
/// paper's levels at the probe frequency, with that reading's calibration).
fn setting(file: &str) -> Setting {
    let (mut s, strategy) = match file {
        "WaitCycle3D" => (Setting::three_d(), Strategy::WaitCycle),
        "OpenLoop45us3D" => (Setting::three_d(), Strategy::OpenLoop),
        "OpenLoop35us3D" => (Setting::three_d(), Strategy::OpenLoop),
        "Naive3D" => (Setting::three_d(), Strategy::Naive),
        "PerfectSensing3D" => (Setting::three_d(), Strategy::PerfectSensing),
        "WaitCycle2D" => (Setting::two_d(), Strategy::WaitCycle),
        "ConstantExhi2D" => (Setting::two_d(), Strategy::Constant),
        "ConstantHi2D" => (Setting::two_d(), Strategy::Constant),
        "OpenLoop40us2D" => (Setting::two_d(), Strategy::OpenLoop),
        other => panic!("no in-process setting for {other}"),
    };
    s.controller.strategy = strategy;
    match file {
        "OpenLoop35us3D" => s.controller.open_loop_period = 35e-6,
        "OpenLoop40us2D" => s.controller.open_loop_period = 40e-6,
        "ConstantHi2D" => s.controller.constant_level = Level::Hi,
        _ => {}
    }
    s.read(Reading::Probe)
}

fn compare(file: &str, seeds: std::ops::RangeInclusive<u64>, stop_time: f64) {
    require_fmus();
    let path = root().join("examples").join(format!("{file}.mo"));
    let catalog = SearchPath::standard(&path, &[]);
    let base = system::load(&path, &catalog).unwrap_or_else(|d| panic!("{}", d.render(false)));
    let mut setting = setting(file);
    setting.max_time = stop_time;
    let cfg = setting.build().unwrap();
    let mut cache = FmuCache::default();
    let options = RunOptions {
        scheme: Scheme::GaussSeidel,
        record: vec!["plant.rho".into()],
    };
    let mut triggered = 0;
    for seed in seeds {
        let mut s = base.clone();
        s.set(&format!("seed={seed}"))
            .unwrap_or_else(|d| panic!("{}", d.render(false)));
        s.experiment.stop_time = stop_time;
        let fmi = run(&s, &mut cache, &options, &mut std::io::sink()).unwrap();
        let want = run_drop(&cfg, seed).unwrap();
        let what = format!("{file}, seed {seed}: FMI {fmi:?}, in process {want:?}");
        assert_eq!(fmi.trigger_time, want.trigger_time, "{what}");
        match want.escape_time {
            Some(te) => {
                assert_eq!(fmi.ended_by.as_deref(), Some("plant"), "{what}");
                assert_eq!(fmi.end_time, te, "{what}");
            }
            None => assert_eq!(fmi.ended_by, None, "{what}"),
        }
        if want.trigger_time.is_some() {
            triggered += 1;
            assert_eq!(
                fmi.switches_after_trigger,
                Some(want.switches as i32),
                "{what}"
            );
        }
    }
    assert!(
        triggered >= 1,
        "{file}: no drop triggered; choose other seeds"
    );
}

#[test]
fn closed_loop_3d_examples_match_the_in_process_loop() {
    for file in [
        "WaitCycle3D",
        "OpenLoop45us3D",
        "OpenLoop35us3D",
        "Naive3D",
        "PerfectSensing3D",
    ] {
        compare(file, 1..=12, 5e-3);
    }
}

#[test]
fn two_d_examples_match_the_in_process_loop() {
    for file in [
        "WaitCycle2D",
        "ConstantExhi2D",
        "ConstantHi2D",
        "OpenLoop40us2D",
    ] {
        compare(file, 1..=4, 3e-3);
    }
}

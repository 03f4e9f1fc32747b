//! The shipped example systems run through the FMI master (the packaged FMUs, loaded by
//! `fmi2-import`) give exactly what the in-process closed loop gives: the same trigger
//! time, end time and switch count, bit for bit, for every strategy, in 3D and 2D.
//!
//! Runs the packaged FMUs in `target/fmu/` (built by `test_fmus` if missing).

use composer::build::build;
use cosim_master::fmus::FmuCache;
use cosim_master::Ended;
use cosim_master::Scheme;
use cosim_system::{self as system, SearchPath};
use feedback::{Level, Strategy};
use paper_study::reproduce::plan::Reading;
use paper_study::{run_drop, Setting};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn require_fmus() {
    test_fmus::dir();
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
    let mut triggered = 0;
    for seed in seeds {
        let mut s = base.clone();
        s.set(&format!("seed={seed}"))
            .unwrap_or_else(|d| panic!("{}", d.render(false)));
        s.experiment.stop_time = stop_time;
        let mut master = build(&s, &mut cache, Scheme::GaussSeidel).unwrap();
        master.initialize().unwrap();
        let ended = master.run(|_, _, _| Ok(())).unwrap();
        let fmi = paper_study::trigger::read(&s, &mut master)
            .unwrap()
            .expect("the controller has a trigger");
        let want = run_drop(&cfg, seed).unwrap();
        let what = format!("{file}, seed {seed}: FMI {ended:?} {fmi:?}, in process {want:?}");
        assert_eq!(fmi.trigger_time, want.trigger_time, "{what}");
        match want.escape_time {
            Some(te) => assert_eq!(
                ended,
                Ended::Terminated {
                    component: 0,
                    at: te
                },
                "{what}"
            ),
            None => assert_eq!(ended, Ended::StopTime, "{what}"),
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

//! FeedbackController.fmu through its C functions, as an importer calls them: every
//! strategy in a synthetic closed loop against the pure `feedback::Controller`, step-size
//! handling, parameter errors, FMU state, misuse, and the lookup-table error.

mod common;

use cavity_qed::{shared_table, Mode, Parameters, DEFAULT_INTERVALS};
use common::{Fmu, ERROR, OK};
use feedback::{Controller, Inputs, Level, LevelTables, Outputs, Params, Strategy};
use feedback_controller::{build_tables, samples_per_step, NOT_YET, TABLE_RHO_MAX_WAISTS};
use feedback_controller::{LEVEL, STRATEGY};
use fmi2_export::Logger;
use model_description::VarKind;

const DT: f64 = 1e-6;

/// Everything the FMU reports after a step, in the `feedback::Outputs` shape.
fn read_outputs(f: &Fmu) -> Outputs {
    let trigger_time = f.real("trigger_time");
    let triggered = f.boolean("triggered");
    let cycle = f.real("cycle_length");
    Outputs {
        drive: f.real("drive"),
        level: Level::from_index(f.int("level") as usize).unwrap(),
        transmission_filtered: f.real("transmission_filtered"),
        transmission_trigger: f.real("transmission_trigger"),
        rho_est: f.real("rho_est"),
        rho_dot_est: f.real("rho_dot_est"),
        rho_dot_true_filtered: f.real("rho_dot_true_filtered"),
        triggered,
        trigger_time: if triggered { trigger_time } else { f64::NAN },
        switch_count: f.int("switch_count") as u64,
        clamp: feedback::Clamp::None, // compared through `clamped` below
        clamp_count: f.int("clamp_count") as u64,
        window_ready: f.boolean("window_ready"),
        cycle_length: (cycle != NOT_YET).then_some(cycle),
        filter: None, // model_based only; not compared here
    }
}

/// Outputs compared bit for bit (NaN trigger_time before the trigger compared as such).
fn same(a: &Outputs, b: &Outputs) -> bool {
    let bits = |x: f64| if x.is_nan() { u64::MAX } else { x.to_bits() };
    a.drive.to_bits() == b.drive.to_bits()
        && a.level == b.level
        && a.transmission_filtered.to_bits() == b.transmission_filtered.to_bits()
        && a.transmission_trigger.to_bits() == b.transmission_trigger.to_bits()
        && a.rho_est.to_bits() == b.rho_est.to_bits()
        && a.rho_dot_est.to_bits() == b.rho_dot_est.to_bits()
        && a.rho_dot_true_filtered.to_bits() == b.rho_dot_true_filtered.to_bits()
        && a.triggered == b.triggered
        && bits(a.trigger_time) == bits(b.trigger_time)
        && a.switch_count == b.switch_count
        && a.clamp_count == b.clamp_count
        && a.window_ready == b.window_ready
        && a.cycle_length.map(f64::to_bits) == b.cycle_length.map(f64::to_bits)
}

/// A synthetic atom: far from the mode for 100 µs, then oscillating radially about
/// 0.6 w0 with amplitude 0.4 w0 and a 60 µs period. Returns (ρ [m], ρ̇ [m/s]) at sample k.
/// It spends ≈ 22 µs of each period inside ρ < 0.45 w0, where the exlo transmission
/// exceeds 0.02: long enough for the 10 kHz trigger filter (τ ≈ 16 µs) to cross the
/// threshold during its first approach to the axis.
fn atom(k: usize) -> (f64, f64) {
    let w0 = Parameters::default().waist;
    if k < 100 {
        return (3.0 * w0, 0.0);
    }
    let omega = 2.0 * std::f64::consts::PI / 60e-6;
    let t = (k - 100) as f64 * DT;
    (
        w0 * (0.6 + 0.4 * (omega * t).sin()),
        w0 * 0.4 * omega * (omega * t).cos(),
    )
}

/// Runs `n` samples of the synthetic closed loop through the FMU (configured by
/// `configure` before initialisation) and through a `feedback::Controller` with the same
/// tables, asserting identical outputs at every sample; returns the FMU's outputs.
fn closed_loop(configure: impl Fn(&Fmu), params: Params, n: usize) -> Vec<Outputs> {
    let f = Fmu::new();
    configure(&f);
    f.init(0.0);
    let cavity = Parameters::default();
    let tables = build_tables(&params, &cavity, &Logger::silent()).unwrap();
    let plant_tables = tables.clone();
    let mut reference = Controller::new(params, tables).unwrap();
    let mut level = Level::ExLo;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let (rho, rho_dot) = atom(k);
        // The transmission of the interval ending at t_k, under the drive then in force.
        let transmission = plant_tables.get(level).unwrap().t_of(rho);
        let t = k as f64 * DT;
        assert_eq!(f.set_real("transmission", transmission), OK);
        assert_eq!(f.set_real("rho_true", rho), OK);
        assert_eq!(f.set_real("rho_dot_true", rho_dot), OK);
        assert_eq!(f.step(t, DT), OK, "{}", f.last());
        let got = read_outputs(&f);
        // A step from t to t + dt is the controller's sample at t + dt.
        let want = reference
            .step(&Inputs {
                time: t + DT,
                transmission,
                rho_true: rho,
                rho_dot_true: rho_dot,
            })
            .unwrap();
        assert!(
            same(&got, &want),
            "sample {k}: FMU {got:?}\nreference {want:?}"
        );
        assert_eq!(f.boolean("clamped"), want.clamp != feedback::Clamp::None);
        level = got.level;
        out.push(got);
    }
    out
}

fn trigger_index(out: &[Outputs]) -> usize {
    out.iter()
        .position(|o| o.triggered)
        .expect("the trigger fired")
}

#[test]
fn table_defaults_are_the_controllers_and_the_plants() {
    let md = common::model_description();
    let start = |v: &str| match &md.variable_named(v).unwrap().kind {
        VarKind::Real { start, .. } => start.unwrap(),
        VarKind::Enumeration { start, .. } => start.unwrap() as f64,
        k => panic!("{k:?}"),
    };
    let p = Params::default();
    let c = Parameters::default();
    let expected = [
        ("dt", p.dt),
        ("lowpass_cutoff", p.lowpass_cutoff),
        ("slope_window", p.slope_window),
        ("trigger_threshold", p.trigger_threshold),
        ("trigger_cutoff", p.trigger_cutoff),
        ("n_exlo", p.n_exlo),
        ("n_lo", p.n_lo),
        ("n_hi", p.n_hi),
        ("n_exhi", p.n_exhi),
        ("open_loop_period", p.open_loop_period),
        ("lim", p.lim),
        ("delta", p.delta),
        ("box_filter", p.box_filter),
        ("initial_switch_delay", p.initial_switch_delay),
        ("wait_offset", p.wait_offset),
        ("strategy", p.strategy.index() as f64),
        ("constant_level", p.constant_level.index() as f64),
        ("level_high", p.level_high.index() as f64),
        ("level_low", p.level_low.index() as f64),
        ("g0", c.g0),
        ("kappa", c.kappa),
        ("gamma", c.gamma),
        ("detuning_cavity", c.detuning_cavity),
        ("detuning_probe", c.detuning_probe),
        ("wavelength", c.wavelength),
        ("waist", c.waist),
    ];
    for (v, want) in expected {
        assert_eq!(start(v), want, "{v:?}");
    }
    assert_eq!(p.strategy, Strategy::WaitCycle);
    // The FMU's enumeration values are the feedback crate's indices.
    for l in Level::ALL {
        let e = md.enumeration("Level").unwrap();
        assert_eq!(e.items[l.index()].name, l.to_string());
    }
}

#[test]
fn start_values_reach_the_controller_and_initial_outputs_are_finite() {
    let f = Fmu::new();
    f.init(0.0);
    assert_eq!(f.real("drive"), 0.05);
    assert_eq!(f.int("level"), LEVEL.to_fmi(Level::ExLo));
    assert_eq!(f.int("strategy"), STRATEGY.to_fmi(Strategy::WaitCycle));
    assert!(!f.boolean("triggered"));
    assert_eq!(f.real("trigger_time"), NOT_YET);
    assert_eq!(f.real("cycle_length"), NOT_YET);
    assert_eq!(f.real("transmission_filtered"), 0.0);
    assert_eq!(f.real("transmission_trigger"), 0.0);
    assert_eq!(f.real("trigger_cutoff"), 10e3);
    assert_eq!(
        f.real("rho_est"),
        TABLE_RHO_MAX_WAISTS * Parameters::default().waist
    );
    assert_eq!(f.int("switch_count"), 0);
}

#[test]
fn constant_holds_its_level_after_the_trigger() {
    let params = Params {
        strategy: Strategy::Constant,
        constant_level: Level::ExHi,
        ..Params::default()
    };
    let out = closed_loop(
        |f| {
            assert_eq!(
                f.set_int("strategy", STRATEGY.to_fmi(Strategy::Constant)),
                OK
            );
            assert_eq!(f.set_int("constant_level", LEVEL.to_fmi(Level::ExHi)), OK);
        },
        params,
        600,
    );
    let k0 = trigger_index(&out);
    assert!(k0 > 100, "triggered on the empty cavity at {k0}");
    assert!(out[..k0]
        .iter()
        .all(|o| o.level == Level::ExLo && o.drive == 0.05));
    assert!(out[k0..]
        .iter()
        .all(|o| o.level == Level::ExHi && o.drive == 0.6 && o.switch_count == 1));
    assert_eq!(out[k0].trigger_time, (k0 + 1) as f64 * DT);
}

#[test]
fn trigger_cutoff_reaches_the_controller_and_sets_the_trigger_sample() {
    // The synthetic atom appears at k = 100; a faster trigger filter crosses the threshold
    // sooner. Each run is compared sample by sample with a reference controller with the
    // same trigger_cutoff (transmission_trigger included).
    let mut k0s = Vec::new();
    for fc in [5e3, 10e3, 40e3] {
        let params = Params {
            trigger_cutoff: fc,
            ..Params::default()
        };
        let out = closed_loop(
            |f| assert_eq!(f.set_real("trigger_cutoff", fc), OK),
            params,
            300,
        );
        let k0 = trigger_index(&out);
        assert!(out[k0].transmission_trigger > params.trigger_threshold);
        assert!(out[k0 - 1].transmission_trigger <= params.trigger_threshold);
        k0s.push(k0);
    }
    assert!(
        k0s[0] > k0s[1] && k0s[1] > k0s[2] && k0s[2] > 100,
        "{k0s:?}"
    );
}

#[test]
fn open_loop_switches_every_period() {
    let params = Params {
        strategy: Strategy::OpenLoop,
        open_loop_period: 35e-6,
        ..Params::default()
    };
    let out = closed_loop(
        |f| {
            assert_eq!(
                f.set_int("strategy", STRATEGY.to_fmi(Strategy::OpenLoop)),
                OK
            );
            assert_eq!(f.set_real("open_loop_period", 35e-6), OK);
        },
        params,
        800,
    );
    let k0 = trigger_index(&out);
    for (k, o) in out.iter().enumerate().skip(k0) {
        let want = if ((k - k0) / 35) % 2 == 0 {
            Level::Hi
        } else {
            Level::Lo
        };
        assert_eq!(o.level, want, "sample {k}");
        assert_eq!(o.drive, if want == Level::Hi { 0.3 } else { 0.15 });
    }
    assert_eq!(out.last().unwrap().switch_count, 1 + (799 - k0 as u64) / 35);
}

#[test]
fn naive_switches_on_the_estimated_velocity() {
    let params = Params {
        strategy: Strategy::Naive,
        ..Params::default()
    };
    let out = closed_loop(
        |f| assert_eq!(f.set_int("strategy", STRATEGY.to_fmi(Strategy::Naive)), OK),
        params,
        1500,
    );
    let k0 = trigger_index(&out);
    let last = out.last().unwrap();
    // 1400 µs of a 60 µs oscillation: about two switches per period once the window is full.
    assert!(last.switch_count >= 20, "{}", last.switch_count);
    assert!(out[k0 + 40..].iter().all(|o| o.window_ready));
    assert!(out[..k0 + 39].iter().all(|o| !o.window_ready));
}

#[test]
fn perfect_sensing_switches_on_the_true_velocity() {
    let params = Params {
        strategy: Strategy::PerfectSensing,
        ..Params::default()
    };
    let out = closed_loop(
        |f| {
            assert_eq!(
                f.set_int("strategy", STRATEGY.to_fmi(Strategy::PerfectSensing)),
                OK
            )
        },
        params,
        1500,
    );
    assert!(out.last().unwrap().switch_count >= 20);
    // The box filter of a sinusoid lags it by half the box: the switches to high come
    // when the true ρ̇ (0.5 w0 ω cos) has risen through lim about 5 µs before.
    let k0 = trigger_index(&out);
    let ups: Vec<usize> = (k0 + 1..out.len())
        .filter(|&k| out[k].level == Level::Hi && out[k - 1].level == Level::Lo)
        .collect();
    assert!(!ups.is_empty());
    for k in ups {
        assert!(
            atom(k).1 > 0.05,
            "up-switch at {k} with rho_dot_true {}",
            atom(k).1
        );
    }
}

#[test]
fn wait_cycle_measures_cycles_and_schedules_switches() {
    let out = closed_loop(|_| {}, Params::default(), 2000);
    let k0 = trigger_index(&out);
    // The forced high → low switch 45 µs after the trigger.
    assert_eq!(out[k0 + 44].level, Level::Hi);
    assert_eq!(out[k0 + 45].level, Level::Lo);
    let last = out.last().unwrap();
    let cycle = last.cycle_length.expect("a cycle was measured");
    // The crossings of a 60 µs oscillation repeat every 60 µs (to a sample or two).
    assert!((cycle - 60e-6).abs() <= 2e-6, "{cycle}");
    assert!(last.switch_count >= 10, "{}", last.switch_count);
}

#[test]
fn a_multiple_of_dt_takes_that_many_samples_and_other_steps_are_errors() {
    assert_eq!(samples_per_step(1e-6, 1e-6), Some(1));
    assert_eq!(samples_per_step(3e-6, 1e-6), Some(3));
    assert_eq!(samples_per_step(1.5e-6, 1e-6), None);
    assert_eq!(samples_per_step(0.5e-6, 1e-6), None);

    let run = |h_samples: usize| {
        let f = Fmu::new();
        f.init(0.0);
        let mut outs = Vec::new();
        let mut k = 0;
        while k < 600 {
            let x = 0.001 + 0.05 * ((k / 6) % 7) as f64 / 6.0;
            assert_eq!(f.set_real("transmission", x), OK);
            assert_eq!(
                f.step(k as f64 * DT, h_samples as f64 * DT),
                OK,
                "{}",
                f.last()
            );
            k += h_samples;
            outs.push(read_outputs(&f));
        }
        outs
    };
    let fine = run(1);
    let coarse = run(3);
    assert!(fine.iter().any(|o| o.triggered));
    for (i, c) in coarse.iter().enumerate() {
        assert!(same(c, &fine[3 * i + 2]), "coarse step {i}");
    }

    let f = Fmu::new();
    f.init(0.0);
    assert_eq!(f.step(0.0, 1.5e-6), ERROR);
    let msg = f.last();
    assert!(
        msg.contains("h = 1.5e-6 s") && msg.contains("dt = 1e-6 s"),
        "{msg}"
    );
    // The instance is in the Error state; fmi2Reset recovers it.
    assert_eq!(f.step(0.0, 1e-6), ERROR);
    assert_eq!(f.reset(), OK);
    f.init(0.0);
    assert_eq!(f.step(0.0, 1e-6), OK);
}

#[test]
fn bad_parameters_name_themselves() {
    let case = |configure: &dyn Fn(&Fmu), words: &[&str]| {
        let f = Fmu::new();
        configure(&f);
        assert_eq!(f.try_init(0.0), ERROR);
        let msg = f.last();
        for w in words {
            assert!(msg.contains(w), "{w:?} not in {msg:?}");
        }
    };
    case(
        &|f| assert_eq!(f.set_real("slope_window", 40.5e-6), OK),
        &["slope_window", "4.05e-5", "whole number of samples"],
    );
    case(
        &|f| assert_eq!(f.set_int("level_low", LEVEL.to_fmi(Level::Hi)), OK),
        &["level_low", "different from level_high"],
    );
    case(
        &|f| assert_eq!(f.set_int("level_high", LEVEL.to_fmi(Level::ExLo)), OK),
        &["level_high", "exlo = 0"],
    );
    case(
        &|f| assert_eq!(f.set_real("n_lo", 0.0), OK),
        &["n_lo", "> 0"],
    );
    case(
        &|f| assert_eq!(f.set_real("kappa", 0.0), OK),
        &["kappa", "> 0"],
    );
    case(
        &|f| assert_eq!(f.set_real("trigger_cutoff", 0.0), OK),
        &["trigger_cutoff", "finite value > 0"],
    );
    // Out of the declared range: rejected by the layer at the set, naming the variable.
    let f = Fmu::new();
    assert_eq!(f.set_real("n_hi", 25.0), ERROR);
    assert!(f.last().contains("n_hi"), "{}", f.last());
    assert_eq!(f.set_real("dt", -1e-6), ERROR);
    assert!(f.last().contains("dt"), "{}", f.last());
    assert_eq!(f.set_real("trigger_cutoff", -1e4), ERROR);
    assert!(f.last().contains("trigger_cutoff"), "{}", f.last());
    assert_eq!(f.set_int("strategy", 9), ERROR);
    assert!(f.last().contains("strategy"), "{}", f.last());
}

#[test]
fn misuse_is_an_error_not_a_crash() {
    let f = Fmu::new();
    f.init(0.0);
    // A fixed parameter after initialisation.
    assert_eq!(f.set_real("lim", 0.1), ERROR);
    assert!(f.last().contains("lim"), "{}", f.last());
    assert_eq!(
        f.set_int("strategy", STRATEGY.to_fmi(Strategy::Naive)),
        ERROR
    );
    // An output is not settable.
    assert_eq!(f.set_real("drive", 0.1), ERROR);
    // NaN / inf inputs, named.
    assert_eq!(f.set_real("transmission", f64::NAN), ERROR);
    assert!(f.last().contains("transmission"), "{}", f.last());
    assert_eq!(f.set_real("rho_dot_true", f64::INFINITY), ERROR);
    assert!(f.last().contains("rho_dot_true"), "{}", f.last());
    // Negative transmission is legal.
    assert_eq!(f.set_real("transmission", -0.3), OK);
    assert_eq!(f.step(0.0, DT), OK);
    assert!(f.real("transmission_filtered") < 0.0);
    assert!(f.boolean("clamped"));
    // Unknown value reference.
    let mut x = [0.0];
    let e = f.0.get_real(&[999], &mut x).unwrap_err();
    assert_eq!(e.status(), Some(ERROR));
    assert!(f.last().contains("999"), "{}", f.last());
}

#[test]
fn fmu_state_restores_the_run_exactly() {
    let drive = |f: &Fmu, from: usize, n: usize| -> Vec<Outputs> {
        (from..from + n)
            .map(|k| {
                let x = 0.03 * (1.0 + (k as f64 * 0.37).sin()) - 0.005;
                assert_eq!(f.set_real("transmission", x), OK);
                assert_eq!(f.set_real("rho_dot_true", (k as f64).cos()), OK);
                assert_eq!(f.step(k as f64 * DT, DT), OK, "{}", f.last());
                read_outputs(f)
            })
            .collect()
    };
    let f = Fmu::new();
    assert_eq!(f.set_int("strategy", STRATEGY.to_fmi(Strategy::Naive)), OK);
    f.init(0.0);
    drive(&f, 0, 150);
    let s = f.get_state();
    let bytes = f.serialize(&s);
    let first = drive(&f, 150, 400);
    assert!(first.iter().any(|o| o.triggered && o.window_ready));
    assert_eq!(f.set_state(&s), OK);
    assert_eq!(f.real("time"), 150.0 * DT);
    let again = drive(&f, 150, 400);
    for (a, b) in first.iter().zip(&again) {
        assert!(same(a, b));
    }
    f.free_state(s);

    // Serialised into a fresh instance (initialised with other parameters: all restored).
    let g = Fmu::new();
    g.init(0.0);
    let s = g.deserialize(&bytes).unwrap();
    assert_eq!(g.set_state(&s), OK);
    assert_eq!(g.int("strategy"), STRATEGY.to_fmi(Strategy::Naive));
    let third = drive(&g, 150, 400);
    for (a, b) in first.iter().zip(&third) {
        assert!(same(a, b));
    }
    g.free_state(s);

    // A corrupted buffer is an error with a message, not a crash.
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x55;
    assert!(g.deserialize(&bad).is_err());
    assert!(g.deserialize(&bytes[..bytes.len() - 9]).is_err());
}

#[test]
fn setup_logs_the_branch_inverted() {
    let f = Fmu::new();
    f.log_all();
    f.init(0.0);
    let log = f.messages().join("\n");
    for level in ["exlo", "hi", "lo"] {
        assert!(
            log.contains(&format!("level {level} (n_{level}")),
            "{level}: {log}"
        );
    }
    assert!(log.contains("inverting the outer branch"), "{log}");
    assert!(
        !log.contains("level exhi"),
        "exhi is unreachable by default: {log}"
    );
}

#[test]
fn instances_on_many_threads_are_independent() {
    let run = |strategy: i32| {
        let f = Fmu::new();
        assert_eq!(f.set_int("strategy", strategy), OK);
        f.init(0.0);
        (0..500)
            .map(|k| {
                let x = if (k / 50) % 2 == 1 { 0.05 } else { 0.0 };
                assert_eq!(f.set_real("transmission", x), OK);
                assert_eq!(f.step(k as f64 * DT, DT), OK);
                (f.real("drive"), f.real("rho_dot_est"))
            })
            .collect::<Vec<_>>()
    };
    let serial: Vec<_> = (0..5).map(run).collect();
    let threads: Vec<_> = (0..5).map(|s| std::thread::spawn(move || run(s))).collect();
    for (s, t) in serial.into_iter().zip(threads) {
        assert_eq!(s, t.join().unwrap());
    }
}

/// The T → ρ tables' interpolation error, measured against the exact inverse of the
/// physics core's T(ρ) (bisection on the same Hermite-interpolated coefficient table).
#[test]
fn lookup_error_is_negligible() {
    let cavity = Parameters::default();
    let w0 = cavity.waist;
    let mode = Mode::new(&cavity);
    let params = Params::default();
    let mut tables = LevelTables::new();
    for level in Level::ALL {
        let samples = feedback::cavity::transmission_samples(&cavity, params.drive(level)).unwrap();
        tables.insert_samples(level, &samples).unwrap();
    }
    for level in Level::ALL {
        let n = params.drive(level);
        let table = shared_table(&cavity, n, DEFAULT_INTERVALS).unwrap();
        let t_of = |rho: f64| table.transmission_at(mode.coupling_at_rho(rho));
        let map = tables.get(level).unwrap();
        let (peak, max) = (map.rho_peak(), map.rho_max());
        assert!(
            peak > 0.2 * w0 && peak < 0.45 * w0,
            "{level}: peak at {}",
            peak / w0
        );
        let mut worst_side: f64 = 0.0;
        let mut worst_all: f64 = 0.0;
        let probes = 20_000;
        for i in 0..probes {
            // Off-grid points across the whole branch.
            let rho = peak + (max - peak) * (i as f64 + 0.5) / probes as f64;
            let (est, _) = map.rho_of(t_of(rho));
            let err = (est - rho).abs();
            worst_all = worst_all.max(err);
            if rho >= peak + 0.05 * w0 {
                worst_side = worst_side.max(err);
            }
        }
        eprintln!(
            "level {level}: rho_peak = {:.4} w0, max |rho_est - rho| = {:.3e} m for rho >= \
             rho_peak + 0.05 w0, {:.3e} m over the whole branch",
            peak / w0,
            worst_side,
            worst_all
        );
        assert!(worst_side <= 2e-10, "{level}: {worst_side:e} m");
        assert!(worst_all <= max / 2000.0, "{level}: {worst_all:e} m");
    }
}

#[test]
fn model_based_runs_the_filter_and_its_fmu_state_restores_it_exactly() {
    // The Kalman filter, and the particle filter (its random stream is in the state too).
    for particles in [0, 64] {
        model_based_round_trip(particles);
    }
}

fn model_based_round_trip(particles: u32) {
    let params = Params {
        strategy: Strategy::ModelBased,
        level_high: Level::ExHi,
        level_low: Level::Hi,
        estimator_lead: 10e-6,
        estimator_particles: particles,
        ..Params::default()
    };
    // A bright oscillating atom after 100 dark samples (the trigger fires on it).
    let x = |k: usize| {
        if k < 100 {
            0.0
        } else {
            0.13 + 0.04 * (k as f64 * 2.0 * std::f64::consts::PI / 110.0).sin()
        }
    };
    let drive = |f: &Fmu, from: usize, n: usize| -> Vec<[f64; 5]> {
        (from..from + n)
            .map(|k| {
                assert_eq!(f.set_real("transmission", x(k)), OK);
                assert_eq!(f.step(k as f64 * DT, DT), OK, "{}", f.last());
                [
                    f.real("drive"),
                    f.real("rho_filter"),
                    f.real("rho_dot_filter"),
                    f.real("rho_dot_filter_sd"),
                    f.real("angular_momentum_filter"),
                ]
            })
            .collect()
    };
    let configure = |f: &Fmu| {
        assert_eq!(
            f.set_int("strategy", STRATEGY.to_fmi(Strategy::ModelBased)),
            OK
        );
        assert_eq!(f.set_int("level_high", LEVEL.to_fmi(Level::ExHi)), OK);
        assert_eq!(f.set_int("level_low", LEVEL.to_fmi(Level::Hi)), OK);
        assert_eq!(f.set_real("estimator_lead", 10e-6), OK);
        assert_eq!(f.set_int("estimator_particles", particles as i32), OK);
    };
    let f = Fmu::new();
    configure(&f);
    f.init(0.0);
    let head = drive(&f, 0, 300);
    // The FMU is the library's controller, bit for bit.
    let mut reference = feedback::cavity::controller(&params, &Parameters::default()).unwrap();
    for (k, got) in head.iter().enumerate() {
        let want = reference
            .step(&Inputs {
                time: (k + 1) as f64 * DT,
                transmission: x(k),
                rho_true: 0.0,
                rho_dot_true: 0.0,
            })
            .unwrap();
        let fl = want.filter.map_or([0.0; 4], |e| {
            [e.rho, e.rho_dot, e.rho_dot_sd, e.angular_momentum]
        });
        assert_eq!(got[0].to_bits(), want.drive.to_bits(), "drive at {k}");
        for i in 0..4 {
            assert_eq!(
                got[i + 1].to_bits(),
                fl[i].to_bits(),
                "filter output {i} at {k} ({particles} particles)"
            );
        }
    }
    assert!(head[299][3] > 0.0 && head[299][1] > 0.0, "the filter runs");
    let s = f.get_state();
    let bytes = f.serialize(&s);
    let first = drive(&f, 300, 300);
    assert_eq!(f.set_state(&s), OK);
    assert_eq!(drive(&f, 300, 300), first);
    f.free_state(s);
    let g = Fmu::new();
    g.init(0.0);
    let s = g.deserialize(&bytes).unwrap();
    assert_eq!(g.set_state(&s), OK);
    assert_eq!(drive(&g, 300, 300), first);
    g.free_state(s);
}

#[test]
fn the_probe_reading_builds_its_tables_at_the_converted_drives() {
    // Levels read at the probe frequency are the same controller as their resonant
    // equivalents read on resonance, bit for bit.
    let probe = Parameters {
        drive_reference: cavity_qed::params::DriveReference::Probe,
        ..Parameters::default()
    };
    let to_res = |n: f64| probe.resonant_drive(n);
    let d = Params::default();
    let (a, b) = (Fmu::new(), Fmu::new());
    a.set_int("drive_reference", 2);
    for (name, n) in [("n_exlo", d.n_exlo), ("n_lo", d.n_lo), ("n_hi", d.n_hi)] {
        assert_eq!(b.set_real(name, to_res(n)), OK);
    }
    a.init(0.0);
    b.init(0.0);
    let mut out = (Vec::new(), Vec::new());
    for k in 0..400 {
        let (rho, rho_dot) = atom(k);
        let t = shared_table(&probe, to_res(d.n_exlo), DEFAULT_INTERVALS)
            .unwrap()
            .transmission_at(Mode::new(&probe).coupling_at_rho(rho));
        for (f, o) in [(&a, &mut out.0), (&b, &mut out.1)] {
            f.set_real("transmission", t);
            f.set_real("rho_true", rho);
            f.set_real("rho_dot_true", rho_dot);
            assert_eq!(f.step(k as f64 * DT, DT), OK);
            o.push((
                f.real("rho_est").to_bits(),
                f.int("level"),
                f.boolean("triggered"),
            ));
        }
    }
    assert_eq!(out.0, out.1);
    assert!(out.0.iter().any(|o| o.2), "the synthetic atom triggers");
    // Its drive output stays in the reading's own count: n_exlo until the trigger.
    let c = Fmu::new();
    c.set_int("drive_reference", 2);
    c.init(0.0);
    assert_eq!(c.real("drive"), d.n_exlo);
}

#[test]
fn a_level_beyond_the_converged_range_and_a_plant_on_another_reading_are_refused() {
    // 0.7 photons at the probe frequency is 21.8 on resonance: beyond the 20 converged.
    let f = Fmu::new();
    f.log_all();
    f.set_int("drive_reference", 2);
    f.set_int("level_high", LEVEL.to_fmi(Level::ExHi));
    f.set_int("level_low", LEVEL.to_fmi(Level::Hi));
    f.set_real("n_exhi", 0.7);
    assert_eq!(f.try_init(0.0), ERROR);
    let last = f.last();
    assert!(
        last.contains("n_exhi = 0.7 (drive_reference = probe) is out of range")
            && last.contains("0.641589 photons at the probe frequency"),
        "{last}"
    );
    // A plant that counts its drive on resonance, connected to a probe controller.
    let g = Fmu::new();
    g.log_all();
    g.set_int("drive_reference", 2);
    g.init(0.0);
    g.set_int("plant_drive_reference", 1);
    assert_eq!(g.step(0.0, DT), ERROR);
    let last = g.last();
    assert!(
        last.contains("the plant counts its drive as drive_reference = resonance")
            && last.contains("this controller as drive_reference = probe")
            && last.contains("give both FMUs the same drive_reference"),
        "{last}"
    );
    // The same reading, or no plant connected (0), steps.
    let h = Fmu::new();
    h.init(0.0);
    for (k, code) in [0, 1].into_iter().enumerate() {
        h.set_int("plant_drive_reference", code);
        assert_eq!(h.step(k as f64 * DT, DT), OK);
    }
}

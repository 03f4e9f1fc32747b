//! Parameter validation, input checking, and bit-exact save/load.

mod common;

use common::model_tables;
use feedback::strategy::Crossing;
use feedback::{Controller, Error, Inputs, Level, Params, Snapshot, Strategy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rejected(p: Params) -> (&'static str, f64) {
    match p.validate() {
        Err(Error::InvalidParameter { name, value, .. }) => (name, value),
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn defaults_are_the_papers_and_valid() {
    let p = Params::default();
    let s = p.validate().unwrap();
    assert_eq!(
        (
            s.slope_window,
            s.open_loop_period,
            s.box_filter,
            s.initial_switch_delay,
            s.wait_offset
        ),
        (40, 45, 10, 45, 20)
    );
    assert_eq!((p.n_exlo, p.n_lo, p.n_hi, p.n_exhi), (0.05, 0.15, 0.3, 0.6));
    assert_eq!((p.lim, p.delta), (0.05, 0.03));
    assert_eq!(
        (p.lowpass_cutoff, p.trigger_cutoff, p.trigger_threshold),
        (100e3, 10e3, 0.02)
    );
}

#[test]
fn invalid_parameters_are_named_with_their_value() {
    let d = Params::default();
    assert_eq!(rejected(Params { dt: -1e-6, ..d }), ("dt", -1e-6));
    assert_eq!(rejected(Params { dt: f64::NAN, ..d }).0, "dt");
    assert_eq!(
        rejected(Params {
            lowpass_cutoff: 0.0,
            ..d
        }),
        ("lowpass_cutoff", 0.0)
    );
    assert_eq!(rejected(Params { lim: -0.01, ..d }), ("lim", -0.01));
    assert_eq!(
        rejected(Params {
            delta: f64::INFINITY,
            ..d
        })
        .0,
        "delta"
    );
    assert_eq!(rejected(Params { n_lo: 0.0, ..d }), ("n_lo", 0.0));
    assert_eq!(rejected(Params { n_exhi: -0.6, ..d }), ("n_exhi", -0.6));
    assert_eq!(
        rejected(Params {
            trigger_threshold: 0.0,
            ..d
        })
        .0,
        "trigger_threshold"
    );
    assert_eq!(
        rejected(Params {
            trigger_cutoff: 0.0,
            ..d
        }),
        ("trigger_cutoff", 0.0)
    );
    assert_eq!(
        rejected(Params {
            trigger_cutoff: -1e4,
            ..d
        }),
        ("trigger_cutoff", -1e4)
    );
    for bad in [f64::NAN, f64::INFINITY] {
        assert_eq!(
            rejected(Params {
                trigger_cutoff: bad,
                ..d
            })
            .0,
            "trigger_cutoff"
        );
    }
    assert_eq!(
        rejected(Params {
            slope_window: 1e-6,
            ..d
        }),
        ("slope_window", 1e-6)
    );
    assert_eq!(
        rejected(Params {
            slope_window: 40.5e-6,
            ..d
        }),
        ("slope_window", 40.5e-6)
    );
    assert_eq!(
        rejected(Params {
            open_loop_period: 0.0,
            ..d
        })
        .0,
        "open_loop_period"
    );
    assert_eq!(
        rejected(Params {
            open_loop_period: -45e-6,
            ..d
        })
        .0,
        "open_loop_period"
    );
    assert_eq!(
        rejected(Params {
            box_filter: 10.2e-6,
            ..d
        })
        .0,
        "box_filter"
    );
    assert_eq!(
        rejected(Params {
            initial_switch_delay: f64::NAN,
            ..d
        })
        .0,
        "initial_switch_delay"
    );
    assert_eq!(
        rejected(Params {
            wait_offset: -20e-6,
            ..d
        })
        .0,
        "wait_offset"
    );
    assert_eq!(
        rejected(Params {
            level_low: Level::Hi,
            ..d
        })
        .0,
        "level_low"
    );
    assert_eq!(
        rejected(Params {
            constant_level: Level::ExLo,
            ..d
        })
        .0,
        "constant_level"
    );
    // Whole samples within 1e-9 relative: 35 µs / 1 µs = 34.99999999999999 is fine,
    // a zero wait_offset too.
    assert!(Params {
        open_loop_period: 35e-6,
        wait_offset: 0.0,
        ..d
    }
    .validate()
    .is_ok());
    assert!(Params {
        slope_window: 40e-6 * (1.0 + 1e-10),
        ..d
    }
    .validate()
    .is_ok());
    assert!(Params {
        slope_window: 40e-6 * (1.0 + 1e-8),
        ..d
    }
    .validate()
    .is_err());
    // The message says what is allowed.
    let msg = Params { lim: -1.0, ..d }
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("lim") && msg.contains("-1e0") && msg.contains(">= 0"),
        "{msg}"
    );
}

#[test]
fn non_finite_input_is_an_error_naming_it_and_changes_nothing() {
    let p = Params::default();
    let mut c = Controller::new(p, model_tables(&p)).unwrap();
    let ok = Inputs {
        time: 0.0,
        transmission: 0.001,
        rho_true: 1e-5,
        rho_dot_true: 0.0,
    };
    c.step(&ok).unwrap();
    let before = c.clone();
    for (name, inputs) in [
        (
            "transmission",
            Inputs {
                transmission: f64::NAN,
                ..ok
            },
        ),
        (
            "rho_true",
            Inputs {
                rho_true: f64::INFINITY,
                ..ok
            },
        ),
        (
            "rho_dot_true",
            Inputs {
                rho_dot_true: f64::NEG_INFINITY,
                ..ok
            },
        ),
        (
            "time",
            Inputs {
                time: f64::NAN,
                ..ok
            },
        ),
    ] {
        match c.step(&inputs) {
            Err(Error::NonFiniteInput { name: n, .. }) => assert_eq!(n, name),
            other => panic!("expected NonFiniteInput for {name}, got {other:?}"),
        }
        assert_eq!(c, before, "a rejected input leaves the state untouched");
    }
    assert!(c
        .step(&Inputs {
            transmission: f64::NAN,
            ..ok
        })
        .unwrap_err()
        .to_string()
        .contains("transmission"));
}

#[test]
fn negative_noisy_transmission_is_legal_and_clamps_to_rho_max() {
    let p = Params {
        lowpass_cutoff: 1e12,
        ..Params::default()
    };
    let mut c = Controller::new(p, model_tables(&p)).unwrap();
    let out = c
        .step(&Inputs {
            time: 0.0,
            transmission: -0.003,
            rho_true: 1e-5,
            rho_dot_true: 0.0,
        })
        .unwrap();
    assert_eq!(out.transmission_filtered, -0.003);
    assert_eq!(out.rho_est, 2.0 * common::W0);
    assert_eq!(out.clamp, feedback::Clamp::BelowRange);
    assert_eq!(out.clamp_count, 1);
    let peak = c.tables().get(Level::ExLo).unwrap().t_peak();
    let out = c
        .step(&Inputs {
            time: 1e-6,
            transmission: 0.9 * peak,
            rho_true: 1e-5,
            rho_dot_true: 0.0,
        })
        .unwrap();
    assert_eq!(out.clamp, feedback::Clamp::None);
    assert_eq!(out.clamp_count, 1);
}

/// A noisy run that triggers and switches, for the save/load tests.
fn noisy_run(
    steps: u64,
    c: &mut Controller,
    rng: &mut ChaCha8Rng,
    from: u64,
) -> Vec<feedback::Outputs> {
    let dt = c.params().dt;
    (from..from + steps)
        .map(|k| {
            let t = k as f64 * dt;
            let rho = 9e-6 + 2e-6 * (2.0 * std::f64::consts::PI * t / 50e-6).sin();
            let level = c.level();
            let clean = if k < 50 {
                0.0016
            } else {
                c.tables().get(level).unwrap().t_of(rho)
            };
            let noise = 0.01 * (rng.gen::<f64>() - 0.5);
            c.step(&Inputs {
                time: t,
                transmission: clean + noise,
                rho_true: rho,
                rho_dot_true: 0.1 * (t * 1e5).cos(),
            })
            .unwrap()
        })
        .collect()
}

#[test]
fn save_load_is_bit_exact_and_continues_identically() {
    for strategy in Strategy::ALL {
        if strategy == Strategy::ModelBased {
            continue; // needs the radial model: tests/model_based.rs saves and loads it
        }
        // A threshold the exlo transmission at ρ ≈ 7–11 µm exceeds.
        let p = Params {
            strategy,
            trigger_threshold: 0.004,
            ..Params::default()
        };
        let mut c = Controller::new(p, model_tables(&p)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        noisy_run(777, &mut c, &mut rng, 0);
        assert!(c.trigger_index().is_some(), "{strategy:?} triggered");
        if matches!(strategy, Strategy::Naive | Strategy::WaitCycle) {
            // The Schmitt trigger's state travels too.
            let s = c.snapshot();
            assert!(s.switcher.hysteresis.started && s.switcher.hysteresis.side.is_some());
        }
        // Through the bytes of the FMUs' codec (postcard), as an FMU state travels.
        let bytes = postcard::to_allocvec(&c.snapshot()).unwrap();
        let snapshot: Snapshot = postcard::from_bytes(&bytes).unwrap();
        let mut restored = Controller::restore(snapshot).unwrap();
        assert_eq!(restored, c);
        assert_eq!(postcard::to_allocvec(&restored.snapshot()).unwrap(), bytes);
        // Both continue on the same inputs to the same bits.
        let mut rng2 = rng.clone();
        let a = noisy_run(1500, &mut c, &mut rng, 777);
        let b = noisy_run(1500, &mut restored, &mut rng2, 777);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(format!("{x:?}"), format!("{y:?}"));
        }
        if strategy != Strategy::Constant {
            assert!(a.last().unwrap().switch_count > 3, "{strategy:?} switched");
        }
    }
}

#[test]
fn inconsistent_or_altered_state_is_an_error_not_a_panic() {
    let p = Params {
        trigger_threshold: 0.004,
        ..Params::default()
    };
    let mut c = Controller::new(p, common::model_tables_n(&p, 101)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    noisy_run(300, &mut c, &mut rng, 0);
    assert!(c.trigger_index().is_some());
    let bytes = postcard::to_allocvec(&c.snapshot()).unwrap();
    // A snapshot whose parts disagree is Corrupt, naming the part.
    let corrupt = |f: &dyn Fn(&mut Snapshot), needle: &str| {
        let mut s = c.snapshot();
        f(&mut s);
        match Controller::restore(s) {
            Err(Error::Corrupt { reason }) => assert!(reason.contains(needle), "{reason}"),
            other => panic!("expected Corrupt ({needle}), got {other:?}"),
        }
    };
    corrupt(&|s| s.lowpass = f64::NAN, "low-pass state NaN");
    corrupt(
        &|s| s.trigger_lowpass = f64::INFINITY,
        "trigger low-pass state inf",
    );
    corrupt(
        &|s| {
            s.switcher.hysteresis.started = false;
            s.switcher.hysteresis.side = Some(Crossing::Down);
        },
        "hysteresis side set before any sample",
    );
    corrupt(&|s| s.switcher.hysteresis.upper = 1.0, "hysteresis limits");
    // The table of the level in force missing: the parameters need it.
    let mut s = c.snapshot();
    s.tables[s.level.index()] = None;
    assert!(matches!(
        Controller::restore(s),
        Err(Error::MissingTable { .. })
    ));
    // Every truncation and every flipped byte of the encoded snapshot is an error (from
    // the codec or from restore), never a panic.
    for len in 0..bytes.len() {
        let r = postcard::from_bytes::<Snapshot>(&bytes[..len]).map(Controller::restore);
        assert!(!matches!(r, Ok(Ok(_))), "length {len} restored");
    }
    for i in (0..bytes.len()).step_by(7) {
        let mut b = bytes.clone();
        b[i] ^= 0xff;
        if let Ok(s) = postcard::from_bytes::<Snapshot>(&b) {
            let _ = Controller::restore(s);
        }
    }
}

#[test]
fn trigger_filter_state_is_saved_and_restored() {
    // Saved mid-rise of the trigger filter, before the trigger: the restored controller
    // has the same T_trig and triggers at the same sample.
    let p = Params::default();
    let mut c = Controller::new(p, model_tables(&p)).unwrap();
    let input = |k: u64, t: f64| Inputs {
        time: k as f64 * 1e-6,
        transmission: t,
        rho_true: 5e-6,
        rho_dot_true: 0.0,
    };
    for k in 0..105 {
        let out = c
            .step(&input(k, if k < 100 { 0.0016 } else { 0.04 }))
            .unwrap();
        assert!(!out.triggered);
    }
    let mut restored = Controller::restore(c.snapshot()).unwrap();
    assert_eq!(restored, c);
    let mut fresh = Controller::new(p, model_tables(&p)).unwrap();
    fresh.step(&input(0, 0.0)).unwrap();
    assert_ne!(
        c.snapshot().trigger_lowpass,
        fresh.snapshot().trigger_lowpass
    );
    for k in 105..200 {
        let (a, b) = (
            c.step(&input(k, 0.04)).unwrap(),
            restored.step(&input(k, 0.04)).unwrap(),
        );
        assert_eq!(
            a.transmission_trigger.to_bits(),
            b.transmission_trigger.to_bits()
        );
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
    assert_eq!(c.trigger_index(), Some(110));
    assert_eq!(restored.trigger_index(), Some(110));
}

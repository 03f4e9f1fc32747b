//! The plant: exactness in frozen mode, determinism, state continuation, and the
//! integrator's statistics (diffusion, energy conservation, substep independence).

use cavity_qed::{CoefficientTable, Mechanics, MotionMode, Plant, PlantParameters, SampleOutcome};

const DT: f64 = 1e-6;

fn at_rest(motion: MotionMode, r: [f64; 3], v: [f64; 3]) -> PlantParameters {
    PlantParameters {
        motion,
        drop: None,
        position: r,
        velocity: v,
        ..PlantParameters::default()
    }
}

/// Runs up to `samples` steps at `drive`; returns the record of (r, v, transmission).
fn record(p: PlantParameters, drive: f64, samples: usize) -> Vec<([f64; 3], [f64; 3], f64)> {
    let mut plant = Plant::new(p, drive).unwrap();
    let mut out = Vec::new();
    for _ in 0..samples {
        let outcome = plant.step(drive, DT).unwrap();
        out.push((
            plant.position(),
            plant.velocity(),
            plant.sample().transmission,
        ));
        if outcome != SampleOutcome::Continue {
            break;
        }
    }
    out
}

#[test]
fn frozen_mode_reproduces_the_physics_core_at_every_position() {
    let base = PlantParameters::default();
    let table = CoefficientTable::new(&base.cavity, 0.3).unwrap();
    let mech = Mechanics::new(&base.cavity, &table);
    for r in [
        [0.0, 0.0, 0.0],
        [30e-9, 4e-6, -3e-6],
        [-0.1e-6, 9e-6, 2e-6],
        [0.2e-6, -1e-6, 12e-6],
    ] {
        let p = PlantParameters {
            shot_noise: false,
            ..at_rest(MotionMode::Frozen, r, [0.0; 3])
        };
        let mut plant = Plant::new(p, 0.3).unwrap();
        for _ in 0..5 {
            assert_eq!(plant.step(0.3, DT).unwrap(), SampleOutcome::Continue);
        }
        assert_eq!(plant.position(), r, "a frozen atom does not move");
        let expected = mech.at(r);
        assert_eq!(plant.local().force, expected.force, "force at {r:?}");
        assert_eq!(plant.local().g, expected.g);
        assert_eq!(
            plant.sample().transmission_ideal,
            table.transmission_at(expected.g)
        );
        // The noiseless detected signal is |<a>|² from the interpolated amplitude.
        let t = plant.sample().transmission;
        assert!(
            (t - table.transmission_at(expected.g)).abs() < 1e-6 * t.max(1e-3),
            "{t}"
        );
    }
}

#[test]
fn the_same_seed_gives_bit_identical_runs_even_on_many_threads() {
    let p = |seed| PlantParameters {
        seed,
        ..PlantParameters::default()
    };
    let a = record(p(7), 0.3, 300);
    assert_eq!(a, record(p(7), 0.3, 300), "rerun");
    assert_ne!(a, record(p(8), 0.3, 300), "another seed");
    let sequential: Vec<_> = (1..=4).map(|s| record(p(s), 0.3, 200)).collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (1..=4)
            .map(|s| scope.spawn(move || record(p(s), 0.3, 200)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(sequential, parallel);
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    let p = PlantParameters {
        seed: 11,
        ..at_rest(MotionMode::ThreeD, [10e-9, 2e-6, 1e-6], [0.0, 0.02, 0.0])
    };
    let mut original = Plant::new(p, 0.3).unwrap();
    let drives = [0.3, 0.15, 0.3, 0.05];
    for k in 0..40 {
        original.step(drives[k % 4], DT).unwrap();
    }
    let saved = original.state();
    let run = |plant: &mut Plant| -> Vec<([f64; 3], f64)> {
        (0..40)
            .map(|k| {
                plant.step(drives[(k + 1) % 4], DT).unwrap();
                (plant.position(), plant.sample().transmission)
            })
            .collect()
    };
    let expected = run(&mut original);
    // Restored into a plant that has met none of the later drives' tables.
    let mut restored = Plant::new(p, 0.05).unwrap();
    restored.set_state(&saved).unwrap();
    assert_eq!(run(&mut restored), expected);
    let mut again = Plant::from_state(p, &saved).unwrap();
    assert_eq!(run(&mut again), expected);
}

#[test]
fn momentum_diffusion_grows_the_momentum_variance_at_2_d_t() {
    // A very heavy atom barely moves, so force and diffusion stay those of its start:
    // ⟨p⟩ = F t and Cov(p) = 2 D t (friction β/m is negligible at this mass).
    let mut base = at_rest(MotionMode::ThreeD, [30e-9, 4e-6, -3e-6], [0.0; 3]);
    base.cavity.mass *= 1e6;
    base.gravity = 0.0;
    base.max_substep = DT / 50.0;
    base.shot_noise = false;
    let table = CoefficientTable::new(&base.cavity, 0.3).unwrap();
    let local = Mechanics::new(&base.cavity, &table).at(base.position);
    let d = local.diffusion_tensor();
    let samples = 20;
    let t = samples as f64 * DT;
    let n = 2000;
    let mut p_all = Vec::with_capacity(n);
    for seed in 0..n as u64 {
        let mut plant = Plant::new(PlantParameters { seed, ..base }, 0.3).unwrap();
        for _ in 0..samples {
            plant.step(0.3, DT).unwrap();
        }
        p_all.push(plant.velocity().map(|v| v * base.cavity.mass));
    }
    let mean: Vec<f64> = (0..3)
        .map(|i| p_all.iter().map(|p| p[i]).sum::<f64>() / n as f64)
        .collect();
    let cov = |i: usize, j: usize| {
        p_all
            .iter()
            .map(|p| (p[i] - mean[i]) * (p[j] - mean[j]))
            .sum::<f64>()
            / (n - 1) as f64
    };
    for i in 0..3 {
        let expected = 2.0 * d[i][i] * t;
        let se = expected * (2.0 / (n - 1) as f64).sqrt();
        let got = cov(i, i);
        assert!(
            (got - expected).abs() < 4.0 * se,
            "axis {i}: Var(p) {got:e} vs 2Dt {expected:e} (se {se:e})"
        );
        let f_t = local.force[i] * t;
        let se_mean = (expected / n as f64).sqrt();
        assert!(
            (mean[i] - f_t).abs() < 4.0 * se_mean + 1e-3 * f_t.abs(),
            "axis {i}: <p> {} vs F t {f_t}",
            mean[i]
        );
    }
    // The dipole part is rank one along ∇g: the y-z covariance follows it.
    let expected_yz = 2.0 * d[1][2] * t;
    let se_yz = (2.0 * d[1][1] * t * 2.0 * d[2][2] * t / n as f64).sqrt();
    assert!(
        (cov(1, 2) - expected_yz).abs() < 4.0 * se_yz,
        "Cov(py, pz) {} vs {expected_yz}",
        cov(1, 2)
    );
}

#[test]
fn energy_is_conserved_without_noise_and_friction_to_second_order() {
    let drift = |substeps: u32| {
        let p = PlantParameters {
            max_substep: DT / substeps as f64,
            dissipation: false,
            shot_noise: false,
            ..at_rest(MotionMode::ThreeD, [40e-9, 3e-6, 2e-6], [0.01, 0.03, -0.02])
        };
        let mut plant = Plant::new(p, 0.3).unwrap();
        let e0 = plant.total_energy();
        let mut worst = 0.0f64;
        for _ in 0..200 {
            assert_eq!(
                plant.step(0.3, DT).unwrap(),
                SampleOutcome::Continue,
                "a conservative atom stays trapped"
            );
            worst = worst.max((plant.total_energy() - e0).abs());
        }
        worst / plant.coefficients().potential_at(p.cavity.g0).abs()
    };
    let (coarse, fine) = (drift(50), drift(100));
    eprintln!("energy drift: 50 substeps {coarse:e}, 100 substeps {fine:e}");
    assert!(
        fine < 1e-4,
        "energy drift {fine:e} of the trap depth at 100 substeps"
    );
    // Velocity Verlet: halving the step divides the energy error by about four.
    assert!(
        coarse / fine > 2.5,
        "error ratio {} between 50 and 100 substeps",
        coarse / fine
    );
}

#[test]
fn halving_the_substep_leaves_the_mean_dwell_time_unchanged() {
    let dwell = |substeps: u32| -> (f64, f64) {
        let times: Vec<f64> = (0..120u64)
            .map(|seed| {
                let p = PlantParameters {
                    max_substep: DT / substeps as f64,
                    seed,
                    ..at_rest(MotionMode::ThreeD, [0.0, 2e-6, 0.0], [0.0, 0.0, 0.05])
                };
                let mut plant = Plant::new(p, 0.3).unwrap();
                for k in 0..3000 {
                    if let SampleOutcome::Escaped { fraction } = plant.step(0.3, DT).unwrap() {
                        return (k as f64 + fraction) * DT;
                    }
                }
                3000.0 * DT
            })
            .collect();
        let n = times.len() as f64;
        let mean = times.iter().sum::<f64>() / n;
        let sd = (times.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        (mean, sd / n.sqrt())
    };
    let (m1, e1) = dwell(100);
    let (m2, e2) = dwell(200);
    eprintln!("mean dwell: 100 substeps {m1:e} ± {e1:e}, 200 substeps {m2:e} ± {e2:e}");
    assert!(
        (m1 - m2).abs() < 3.0 * (e1 * e1 + e2 * e2).sqrt(),
        "mean dwell {m1:e} ± {e1:e} vs {m2:e} ± {e2:e}"
    );
    assert!(m1 > 10e-6, "the atom is trapped for a while");
}

#[test]
fn the_papers_20_nm_per_root_hz_calibrates_to_the_documented_efficiency() {
    // The README documents η ≈ 0.0154 as the efficiency that gives the paper's sensitivity,
    // and why the default is higher; this pins that number and the calibration's place.
    use cavity_qed::detection::{calibrate_efficiency, position_sensitivity};
    use cavity_qed::plant::DEFAULT_DETECTION_EFFICIENCY;
    let p = PlantParameters::default().cavity;
    let table = CoefficientTable::new(&p, 0.3).unwrap();
    let cal = calibrate_efficiency(&table, &p, DT, 20e-9);
    assert!(
        (cal.efficiency / 0.01535 - 1.0).abs() < 0.01,
        "calibrated η = {}",
        cal.efficiency
    );
    let s = position_sensitivity(cal.transmission, cal.slope, p.kappa, cal.efficiency, DT);
    assert!((s / 20e-9 - 1.0).abs() < 1e-9, "sensitivity {s:e} m/√Hz");
    // On the side of the mode: outside the transmission peak, inside the waist.
    assert!(
        cal.rho > 0.3 * p.waist && cal.rho < p.waist,
        "ρ = {}",
        cal.rho
    );
    // The default η is better than that calibration (see DEFAULT_DETECTION_EFFICIENCY).
    let default = position_sensitivity(
        cal.transmission,
        cal.slope,
        p.kappa,
        DEFAULT_DETECTION_EFFICIENCY,
        DT,
    );
    assert!(
        default < 20e-9 / 3.0,
        "default sensitivity {default:e} m/√Hz"
    );
}

/// Mean ± standard error.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[test]
fn the_physics_does_not_depend_on_the_communication_step() {
    // The dynamical step is bounded by max_substep, not tied to the communication step:
    // 1 µs, 10 µs and 1 ms steps give the same dwell and the same energy at escape,
    // within their standard errors. (With a fixed 200 substeps per step, 1 ms steps
    // took 5 µs substeps and gave several times the energy at escape.) The streams
    // differ between the step sizes (shot noise is drawn once per step), so the three
    // ensembles are independent samples of the same physics.
    let total = 3e-3;
    let ensemble = |dt: f64| -> (Vec<f64>, Vec<f64>) {
        let (mut dwell, mut energy) = (Vec::new(), Vec::new());
        for seed in 0..300u64 {
            let p = PlantParameters {
                seed,
                ..at_rest(MotionMode::ThreeD, [0.0, 2e-6, 0.0], [0.0, 0.0, 0.05])
            };
            let mut plant = Plant::new(p, 0.3).unwrap();
            for k in 0..(total / dt).round() as usize {
                if let SampleOutcome::Escaped { fraction } = plant.step(0.3, dt).unwrap() {
                    dwell.push((k as f64 + fraction) * dt);
                    energy.push(plant.total_energy());
                    break;
                }
            }
        }
        (dwell, energy)
    };
    let (d1, e1) = ensemble(1e-6);
    assert!(d1.len() > 250, "most atoms escape within {total} s");
    let (m_d1, s_d1) = mean_se(&d1);
    let (m_e1, s_e1) = mean_se(&e1);
    let k_uk = cavity_qed::K_B * 1e-6;
    for dt in [10e-6, 1e-3] {
        let (d, e) = ensemble(dt);
        let (m_d, s_d) = mean_se(&d);
        let (m_e, s_e) = mean_se(&e);
        eprintln!(
            "dt {dt:e}: {} escapes, dwell {m_d:e} ± {s_d:e} s (1 us: {m_d1:e} ± {s_d1:e}), \
             energy at escape {:.1} ± {:.1} uK (1 us: {:.1} ± {:.1})",
            d.len(),
            m_e / k_uk,
            s_e / k_uk,
            m_e1 / k_uk,
            s_e1 / k_uk
        );
        let fraction = |n: usize| n as f64 / 300.0;
        let se_f = (fraction(d1.len()) * (1.0 - fraction(d1.len())) / 300.0).sqrt();
        assert!(
            (fraction(d.len()) - fraction(d1.len())).abs() < 4.0 * se_f.max(1.0 / 300.0),
            "escape fraction at dt {dt:e}"
        );
        assert!(
            (m_d - m_d1).abs() < 4.0 * s_d.hypot(s_d1),
            "mean dwell at dt {dt:e}: {m_d:e} vs {m_d1:e}"
        );
        assert!(
            (m_e - m_e1).abs() < 4.0 * s_e.hypot(s_e1),
            "energy at escape at dt {dt:e}: {m_e:e} vs {m_e1:e}"
        );
    }
}

#[test]
fn a_long_communication_step_conserves_energy_as_well_as_many_short_ones() {
    // Without dissipation, 1 ms in one step and in 1000 steps of 1 µs take the same
    // 5 ns substeps: both keep the energy to the integrator's accuracy.
    let p = PlantParameters {
        dissipation: false,
        shot_noise: false,
        ..at_rest(MotionMode::ThreeD, [40e-9, 3e-6, 2e-6], [0.01, 0.03, -0.02])
    };
    let drift = |dt: f64| {
        let mut plant = Plant::new(p, 0.3).unwrap();
        let e0 = plant.total_energy();
        for _ in 0..(1e-3 / dt).round() as usize {
            assert_eq!(plant.step(0.3, dt).unwrap(), SampleOutcome::Continue);
        }
        ((plant.total_energy() - e0) / plant.coefficients().potential_at(p.cavity.g0)).abs()
    };
    let (short, long) = (drift(1e-6), drift(1e-3));
    eprintln!("energy drift over 1 ms: 1 us steps {short:e}, one 1 ms step {long:e}");
    assert!(short < 1e-4 && long < 1e-4, "{short:e}, {long:e}");
}

#[test]
fn after_the_escape_a_step_at_another_drive_changes_nothing_reported() {
    let p = PlantParameters {
        seed: 3,
        ..at_rest(MotionMode::ThreeD, [0.0, 2e-6, 0.0], [0.0, 0.0, 0.3])
    };
    let mut plant = Plant::new(p, 0.3).unwrap();
    let escaped = (0..20_000).any(|_| plant.step(0.3, DT).unwrap() != SampleOutcome::Continue);
    assert!(escaped && plant.escaped(), "the atom escapes within 20 ms");
    let report = |p: &Plant| {
        let l = p.local();
        (
            p.position(),
            p.velocity(),
            p.excited(),
            l.force,
            p.potential_energy(),
            p.total_energy(),
            p.sample(),
        )
    };
    let at_escape = format!("{:?}", report(&plant));
    assert_eq!(
        plant.step(0.05, DT).unwrap(),
        SampleOutcome::Escaped { fraction: 0.0 }
    );
    assert_eq!(format!("{:?}", report(&plant)), at_escape);
    assert!(
        plant.step(-1.0, DT).is_err(),
        "a drive out of range is still refused"
    );
}

//! The estimators on their own: the RC low-pass against its closed-form step response, the
//! sliding least-squares slope against exact O(N) computations on long random inputs, the
//! lookup table's branch and clamping.

mod common;

use feedback::lowpass::RcLowPass;
use feedback::slope::LsqSlope;
use feedback::{Clamp, Controller, Inputs, Params, TransmissionMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn lowpass_matches_closed_form_step_response() {
    // From rest (y₋₁ = 0), a step of height u at k = 0 gives y_k = u (1 − β^{k+1}),
    // β = exp(−2π f_c Δt).
    let (fc, dt, u) = (100e3, 1e-6, 0.3);
    let beta = (-2.0 * std::f64::consts::PI * fc * dt).exp();
    let mut f = RcLowPass::new(fc, dt);
    assert!(
        (f.alpha() - (1.0 - beta)).abs() <= 1e-16,
        "alpha = 1 - beta"
    );
    for k in 0..200 {
        let y = f.push(u);
        let exact = u * (1.0 - beta.powi(k + 1));
        assert!(
            (y - exact).abs() <= 1e-14 * u,
            "k = {k}: {y} vs closed form {exact}"
        );
    }
}

#[test]
fn lowpass_alpha_is_paper_value() {
    // 100 kHz sampled at 1 MHz: α = 1 − exp(−0.2π) ≈ 0.4665.
    let f = RcLowPass::new(100e3, 1e-6);
    assert!((f.alpha() - (1.0 - (-0.2 * std::f64::consts::PI).exp())).abs() < 1e-16);
    assert!((f.alpha() - 0.466_512_9).abs() < 1e-6);
}

#[test]
fn controller_filter_outputs_are_the_two_lowpasses() {
    let params = Params::default();
    let mut c = Controller::new(params, common::model_tables(&params)).unwrap();
    let mut f = RcLowPass::new(params.lowpass_cutoff, params.dt);
    let mut g = RcLowPass::new(params.trigger_cutoff, params.dt);
    assert_eq!(c.lowpass_alpha(), f.alpha());
    assert_eq!(c.trigger_lowpass_alpha(), g.alpha());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for k in 0..2000 {
        // Noisy and partly negative: legal.
        let t = 0.005 * rng.gen::<f64>() - 0.002;
        let out = c
            .step(&Inputs {
                time: k as f64 * 1e-6,
                transmission: t,
                rho_true: 1e-5,
                rho_dot_true: 0.0,
            })
            .unwrap();
        assert_eq!(out.transmission_filtered, f.push(t));
        // The trigger filter runs on every sample, independently of the estimator filter.
        assert_eq!(out.transmission_trigger, g.push(t));
    }
}

/// Exact slope of samples y_j = m_j · 2^-60 (m_j integers < 2^53): the numerator
/// Σ (2j − (n−1)) m_j is an exact i128, so the only roundings are the final conversion and
/// division.
fn exact_slope(m: &[i64], dt: f64) -> f64 {
    let n = m.len() as i128;
    let num: i128 = m
        .iter()
        .enumerate()
        .map(|(j, &v)| (2 * j as i128 - (n - 1)) * v as i128)
        .sum();
    let k = (n * (n * n - 1) / 6) as f64;
    (num as f64) * 2f64.powi(-60) / (k * dt)
}

fn check_against_exact(n: usize, samples: usize, offset: i64, spread: i64, seed: u64) {
    let dt = 1e-6;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m: Vec<i64> = (0..samples)
        .map(|_| offset + rng.gen_range(-spread..=spread))
        .collect();
    let mut s = LsqSlope::new(n, dt);
    let mut worst: f64 = 0.0;
    for k in 0..samples {
        s.push(m[k] as f64 * 2f64.powi(-60));
        let have = k + 1;
        let got = s.slope();
        if have < 2 {
            assert_eq!(got, None);
            continue;
        }
        let w = have.min(n);
        let exact = exact_slope(&m[k + 1 - w..=k], dt);
        let got = got.unwrap();
        let err = if exact == 0.0 {
            got.abs()
        } else {
            ((got - exact) / exact).abs()
        };
        worst = worst.max(err);
        assert!(
            err <= 1e-14,
            "N = {n}, k = {k}: slope {got:e} vs exact {exact:e} (rel {err:e})"
        );
    }
    eprintln!("N = {n}, offset {offset}, spread {spread}: worst relative error {worst:e}");
}

#[test]
fn slope_is_exact_on_long_random_input_without_drift() {
    // 300 000 samples each. Offsets 2^53/2 with a spread of 2^20 mimic ρ ≈ 8 µm moving by
    // ~nm: a naive running-sum implementation loses ~12 digits to cancellation and drifts.
    check_against_exact(40, 300_000, 0, 1 << 52, 1);
    check_against_exact(40, 300_000, 1 << 52, 1 << 20, 2);
    check_against_exact(400, 300_000, 1 << 52, 1 << 30, 3);
    check_against_exact(2, 100_000, 1 << 40, 1 << 35, 4);
}

#[test]
fn slope_matches_direct_formula_on_random_floats() {
    // Arbitrary f64 samples (not on a grid): compare with the independent centred two-pass
    // O(N) formula, to 1e-12 of the slope's natural scale.
    let dt = 1e-6;
    for (n, offset, spread, seed) in [
        (40, 0.0, 1.0, 11),
        (40, 8e-6, 1e-7, 12),
        (400, 8e-6, 1e-6, 13),
    ] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let y: Vec<f64> = (0..200_000)
            .map(|_| offset + spread * (2.0 * rng.gen::<f64>() - 1.0))
            .collect();
        // Typical |slope| of a window of uniform noise: spread·√(12/N³)/Δt/√3.
        let scale = spread * (12.0 / (n as f64).powi(3)).sqrt() / dt / 3f64.sqrt();
        let mut s = LsqSlope::new(n, dt);
        for k in 0..y.len() {
            s.push(y[k]);
            if k + 1 >= n {
                let direct = common::direct_slope(&y[k + 1 - n..=k], dt);
                let got = s.slope().unwrap();
                assert!(
                    (got - direct).abs() <= 1e-12 * direct.abs().max(scale),
                    "N = {n}, k = {k}: {got:e} vs direct {direct:e}"
                );
            }
        }
    }
}

#[test]
fn slope_of_a_line_is_its_gradient() {
    let dt = 1e-6;
    let mut s = LsqSlope::new(40, dt);
    for k in 0..1000 {
        // ρ = 8 µm + 0.05 m/s · t: exact in the window at every k.
        s.push(8e-6 + 0.05 * (k as f64 * dt));
        if k >= 1 {
            assert!((s.slope().unwrap() - 0.05).abs() < 1e-9, "k = {k}");
        }
    }
}

#[test]
fn lookup_inverts_the_outer_branch_and_clamps() {
    let map = TransmissionMap::from_fn(common::model_t(0.3), 2.0 * common::W0, 2001).unwrap();
    // The model peaks at g ≈ 0.9 g0: ρ_peak ≈ w0 √ln(1/0.9) ≈ 0.32 w0 (0.331 w0 on this grid).
    let rho_peak = map.rho_peak();
    assert!(
        (rho_peak / common::W0 - 0.331).abs() < 0.002,
        "{rho_peak:e}"
    );
    // Exact round trip on the outer branch.
    for i in 0..=100 {
        let rho = rho_peak + (map.rho_max() - rho_peak) * i as f64 / 100.0;
        let (back, clamp) = map.rho_of(map.t_of(rho));
        assert_eq!(clamp, Clamp::None);
        assert!((back - rho).abs() <= 1e-12 * rho, "{rho:e} -> {back:e}");
    }
    // An atom inside the peak reads as on the outer branch at the same T; the peak value
    // itself maps to ρ_peak without clamping.
    assert_eq!(map.rho_of(map.t_peak()), (rho_peak, Clamp::None));
    // Above the peak: ρ_peak, reported.
    assert_eq!(map.rho_of(map.t_peak() * 1.5), (rho_peak, Clamp::AbovePeak));
    // Below the range, and negative (shot noise at low signal): ρ_max, reported.
    assert_eq!(map.rho_of(map.t_min()), (map.rho_max(), Clamp::None));
    assert_eq!(
        map.rho_of(map.t_min() * 0.5),
        (map.rho_max(), Clamp::BelowRange)
    );
    assert_eq!(map.rho_of(-0.01), (map.rho_max(), Clamp::BelowRange));
}

#[test]
fn lookup_interpolates_linearly_between_samples() {
    // Outer branch T = 1 − ρ/2 on [1, 2] sampled at 3 points, inner rise on [0, 1].
    let samples = [(0.0, 0.2), (1.0, 0.5), (1.5, 0.25), (2.0, 0.0)];
    let map = TransmissionMap::from_samples(&samples).unwrap();
    assert_eq!(map.rho_peak(), 1.0);
    assert_eq!(map.rho_of(0.375), (1.25, Clamp::None));
    assert_eq!(map.rho_of(0.1), (1.8, Clamp::None));
    // 0.2 is also T(0) on the inner branch: the outer branch is used.
    assert!((map.rho_of(0.2).0 - 1.6).abs() < 1e-15);
}

#[test]
fn lookup_rejects_bad_tables_naming_the_sample() {
    use feedback::Error;
    let reason = |s: &[(f64, f64)]| match TransmissionMap::from_samples(s) {
        Err(Error::InvalidTable { reason, .. }) => reason,
        other => panic!("expected InvalidTable, got {other:?}"),
    };
    assert!(reason(&[(0.0, 1.0)]).contains("at least 2"));
    assert!(reason(&[(1e-6, 1.0), (2e-6, 0.5)]).contains("start at 0"));
    assert!(reason(&[(0.0, 1.0), (0.0, 0.5)]).contains("strictly increasing at sample 1"));
    assert!(reason(&[(0.0, 1.0), (1.0, f64::NAN)]).contains("sample 1"));
    assert!(reason(&[(0.0, 0.1), (1.0, 0.5)]).contains("no outer branch"));
    assert!(reason(&[(0.0, 1.0), (1.0, 0.5), (2.0, 0.5)]).contains("sample 2"));
    // Missing level table at construction.
    let params = Params::default();
    let mut tables = feedback::LevelTables::new();
    tables
        .insert_fn(feedback::Level::ExLo, common::model_t(0.05), 28e-6, 101)
        .unwrap();
    assert_eq!(
        Controller::new(params, tables).unwrap_err(),
        Error::MissingTable {
            level: feedback::Level::Hi
        }
    );
}

#[test]
fn accelerated_lookup_agrees_with_plain_interpolation() {
    // Reference: a plain linear scan of the outer branch.
    let map = TransmissionMap::from_fn(common::model_t(0.15), 2.0 * common::W0, 3001).unwrap();
    let branch: Vec<(f64, f64)> = map.samples().skip_while(|s| s.0 < map.rho_peak()).collect();
    let reference = |t: f64| {
        for w in branch.windows(2) {
            let ((r0, t0), (r1, t1)) = (w[0], w[1]);
            if t <= t0 && t > t1 {
                return r0 + (t - t0) * (r1 - r0) / (t1 - t0);
            }
        }
        map.rho_max()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut queries: Vec<f64> = branch.iter().map(|s| s.1).collect();
    queries
        .extend((0..20_000).map(|_| map.t_min() + (map.t_peak() - map.t_min()) * rng.gen::<f64>()));
    for t in queries {
        let (rho, clamp) = map.rho_of(t);
        assert_eq!(clamp, Clamp::None);
        assert_eq!(rho, reference(t), "T = {t:e}");
    }
}

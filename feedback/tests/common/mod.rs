//! Shared test fixtures: a model transmission map and a synthetic closed-loop plant.
#![allow(dead_code)]

use feedback::{Controller, Inputs, Level, LevelTables, Outputs, Params, TransmissionMap};

/// Cavity mode waist w0 [m].
pub const W0: f64 = 14e-6;

/// A model T(ρ) [photons] at an antinode for drive `n`: the weak-drive (linear-response)
/// transmission n κ² / |κ + iΔcp + g²/(γ + iΔap)|² with g = g0 exp(−ρ²/w0²) and the paper's
/// rates (in 2π·MHz; only ratios matter). Non-monotonic: it peaks near g ≈ 0.9 g0.
pub fn model_t(n: f64) -> impl Fn(f64) -> f64 {
    move |rho: f64| {
        let (kappa, gamma, dcp, dap, g0) = (14.2, 2.6, 78.0, 125.0, 110.0);
        let g = g0 * (-(rho * rho) / (W0 * W0)).exp();
        // g²/(γ + iΔap) = g² (γ − iΔap)/(γ² + Δap²)
        let q = g * g / (gamma * gamma + dap * dap);
        let re = kappa + q * gamma;
        let im = dcp - q * dap;
        n * kappa * kappa / (re * re + im * im)
    }
}

/// Tables for every level from [`model_t`], 2001 samples out to 2 w0.
pub fn model_tables(params: &Params) -> LevelTables {
    model_tables_n(params, 2001)
}

/// Tables for every level from [`model_t`], `n` samples out to 2 w0.
pub fn model_tables_n(params: &Params, n: usize) -> LevelTables {
    let mut tables = LevelTables::new();
    for level in Level::ALL {
        tables
            .insert_fn(level, model_t(params.drive(level)), 2.0 * W0, n)
            .unwrap();
    }
    tables
}

/// The model map of `level` as the controller holds it.
pub fn map(c: &Controller, level: Level) -> &TransmissionMap {
    c.tables().get(level).unwrap()
}

/// One recorded sample of a synthetic run.
#[derive(Debug, Clone)]
pub struct Record {
    pub k: u64,
    pub inputs: Inputs,
    pub out: Outputs,
}

/// Runs `c` for `n` samples on a synthetic plant: before sample `k_arrive` the cavity is
/// dark (T = 0); from it on T_k is the table's forward map (the exact inverse of the
/// lookup) of ρ(t_k), for the level that was in force during the sample. So ρ_est = ρ
/// to rounding when the low-pass is transparent.
pub fn run(
    c: &mut Controller,
    n: u64,
    k_arrive: u64,
    rho: impl Fn(f64) -> f64,
    rho_dot: impl Fn(f64) -> f64,
) -> Vec<Record> {
    let dt = c.params().dt;
    let mut records = Vec::with_capacity(n as usize);
    for k in 0..n {
        let t = k as f64 * dt;
        let level = c.level();
        let transmission = if k < k_arrive {
            0.0
        } else {
            map(c, level).t_of(rho(t))
        };
        let inputs = Inputs {
            time: t,
            transmission,
            rho_true: rho(t),
            rho_dot_true: rho_dot(t),
        };
        let out = c.step(&inputs).unwrap();
        records.push(Record { k, inputs, out });
    }
    records
}

/// The samples at which the output level changed, with the new level (trigger included).
pub fn switches(records: &[Record]) -> Vec<(u64, Level)> {
    let mut prev = Level::ExLo;
    let mut out = Vec::new();
    for r in records {
        if r.out.level != prev {
            out.push((r.k, r.out.level));
            prev = r.out.level;
        }
    }
    out
}

/// Parameters with transparent low-passes (α = 1 exactly), so T_f = T_trig = T and the
/// tests see the lookup, slope and strategy alone.
pub fn transparent(strategy: feedback::Strategy) -> Params {
    Params {
        strategy,
        lowpass_cutoff: 1e12,
        trigger_cutoff: 1e12,
        trigger_threshold: 1e-4,
        ..Params::default()
    }
}

/// The exact least-squares slope of `y` (spacing `dt`) by the direct O(n) centred formula.
pub fn direct_slope(y: &[f64], dt: f64) -> f64 {
    let n = y.len() as f64;
    let c = (n - 1.0) / 2.0;
    let mean = y.iter().sum::<f64>() / n;
    let mut num = 0.0;
    let mut den = 0.0;
    for (j, &v) in y.iter().enumerate() {
        let u = j as f64 - c;
        num += u * (v - mean);
        den += u * u;
    }
    num / (den * dt)
}

/// A `model_based` controller of the default cavity at exhi/hi with `particles` particles
/// (0: the Kalman filter), already triggered and filtering, and 4096 noisy samples of an
/// atom oscillating about 5 µm to step it with (the benchmarks' workload; the filter's
/// cost does not depend on the values).
pub fn model_based_workload(particles: u32) -> (Controller, Vec<Inputs>) {
    use rand::{Rng, SeedableRng};
    let params = Params {
        strategy: feedback::Strategy::ModelBased,
        estimator_particles: particles,
        level_high: Level::ExHi,
        level_low: Level::Hi,
        ..Params::default()
    };
    let mut ctl =
        feedback::cavity::controller(&params, &cavity_qed::Parameters::default()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let inputs: Vec<Inputs> = (0..4096)
        .map(|k| {
            let t = k as f64 * 1e-6;
            let rho = 5e-6 + 3e-6 * (2.0 * std::f64::consts::PI * t / 100e-6).sin();
            let clean = ctl.tables().get(Level::ExHi).unwrap().t_of(rho);
            Inputs {
                time: t,
                transmission: clean + 0.07 * (rng.gen::<f64>() - 0.5),
                rho_true: rho,
                rho_dot_true: 0.0,
            }
        })
        .collect();
    for i in &inputs {
        ctl.step(i).unwrap();
    }
    assert!(ctl.estimator().unwrap().filter.is_some());
    (ctl, inputs)
}

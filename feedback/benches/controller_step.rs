//! One `Controller::step` (wait-cycle, the most work per sample of the paper's strategies)
//! with a 40-sample and a 400-sample slope window: the running sums make the cost
//! independent of the window. And one step of `model_based` (its Kalman filter included),
//! with the radial model and tables of the default cavity at exhi/hi: the Kalman filter,
//! and the particle filter with 64, 128 and 256 particles.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use feedback::{Controller, Inputs, Params, Strategy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller_step");
    for window in [40, 400] {
        let params = Params {
            strategy: Strategy::WaitCycle,
            slope_window: window as f64 * 1e-6,
            trigger_threshold: 0.004,
            ..Params::default()
        };
        let mut ctl = Controller::new(params, common::model_tables(&params)).unwrap();
        // A noisy oscillating atom, pre-computed so the bench times the step alone.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let inputs: Vec<Inputs> = (0..4096)
            .map(|k| {
                let t = k as f64 * 1e-6;
                let rho = 9e-6 + 2e-6 * (2.0 * std::f64::consts::PI * t / 50e-6).sin();
                let clean = common::map(&ctl, feedback::Level::Hi).t_of(rho);
                Inputs {
                    time: t,
                    transmission: clean + 0.01 * (rng.gen::<f64>() - 0.5),
                    rho_true: rho,
                    rho_dot_true: 0.0,
                }
            })
            .collect();
        // Trigger and fill the window first.
        for i in &inputs {
            ctl.step(i).unwrap();
        }
        assert!(ctl.trigger_index().is_some());
        let mut k = 0;
        group.bench_function(format!("window_{window}"), |b| {
            b.iter(|| {
                k = (k + 1) & 4095;
                black_box(ctl.step(black_box(&inputs[k])).unwrap())
            })
        });
    }
    // model_based, with the real model (the filter's cost does not depend on the values).
    for particles in [0, 64, 128, 256] {
        let (mut ctl, inputs) = common::model_based_workload(particles);
        let mut k = 0;
        let name = if particles == 0 {
            "model_based".to_string()
        } else {
            format!("model_based_{particles}_particles")
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) & 4095;
                black_box(ctl.step(black_box(&inputs[k])).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

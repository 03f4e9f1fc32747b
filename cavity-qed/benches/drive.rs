//! The drive as a continuous input (README, "The drive as a continuous input"): a 1 ms 3D
//! run (1000 steps of 1 µs, 200 substeps each, a trapped atom, dissipation on) with the
//! drive changing every step, a sine between 0.05 and 0.6, against the same run at a
//! fixed drive; and what the coefficient surface costs to build.
//!
//! `cargo bench -p cavity-qed --bench drive` prints, in this order: the first sine run in
//! a fresh process (it builds the node tables its drives need), the build of the rest of
//! the drive range, then the median of interleaved repetitions of each kind of run.
//! `cargo bench -p cavity-qed --bench drive -- build` times the build of the whole range
//! from nothing, alone.

use cavity_qed::{shared_surface, MotionMode, Plant, PlantParameters, SampleOutcome};
use std::hint::black_box;
use std::time::{Duration, Instant};

const DT: f64 = 1e-6;
const STEPS: usize = 1000;
const REPETITIONS: usize = 15;

fn params(seed: u64) -> PlantParameters {
    PlantParameters {
        motion: MotionMode::ThreeD,
        seed,
        drop: None,
        position: [40e-9, 3e-6, 2e-6],
        velocity: [0.01, 0.03, -0.02],
        ..PlantParameters::default()
    }
}

/// The sine between 0.05 and 0.6, period 200 µs, at step `k`.
fn sine(k: usize) -> f64 {
    0.325 + 0.275 * (2.0 * std::f64::consts::PI * k as f64 / 200.0).sin()
}

/// One 1 ms run with `drive(k)` in force over step k; an atom that escapes is replaced by
/// a fresh one (the next seed) for the remaining steps. Returns the time and the seed.
fn run(drive: &dyn Fn(usize) -> f64, seed: &mut u64) -> Duration {
    let start = Instant::now();
    let mut plant = Plant::new(params(*seed), drive(0)).unwrap();
    for k in 0..STEPS {
        if let SampleOutcome::Escaped { .. } = plant.step(black_box(drive(k)), DT).unwrap() {
            *seed += 1;
            plant = Plant::new(params(*seed), drive(k + 1)).unwrap();
        }
    }
    black_box(plant.position());
    start.elapsed()
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    let p = params(1);
    let surface = shared_surface(&p.cavity, p.table_intervals).unwrap();
    let threads = rayon::current_num_threads();
    if std::env::args().any(|a| a == "build") {
        let t = Instant::now();
        surface.build_all().unwrap();
        println!(
            "build of the whole drive range [0, 5]: {} node tables, {:.2} s on {threads} threads",
            surface.built(),
            t.elapsed().as_secs_f64()
        );
        return;
    }
    let mut seed = 1;
    let first = run(&sine, &mut seed);
    println!(
        "first 1 ms sine run in a fresh process: {:.3} s ({} node tables built, {threads} threads)",
        first.as_secs_f64(),
        surface.built()
    );
    let before = surface.built();
    let t = Instant::now();
    surface.build_all().unwrap();
    println!(
        "build of the rest of the drive range: {} more node tables, {:.2} s on {threads} threads",
        surface.built() - before,
        t.elapsed().as_secs_f64()
    );
    let kinds: [(&str, &dyn Fn(usize) -> f64); 4] = [
        ("fixed 0.3 (a node)", &|_| 0.3),
        ("fixed 0.05 (a node)", &|_| 0.05),
        ("fixed 0.32 (between nodes)", &|_| 0.32),
        ("sine 0.05..0.6, new drive every step", &sine),
    ];
    let mut times = vec![Vec::new(); kinds.len()];
    for _ in 0..REPETITIONS {
        for (i, (_, drive)) in kinds.iter().enumerate() {
            let mut seed = 1;
            times[i].push(run(*drive, &mut seed));
        }
    }
    let medians: Vec<Duration> = times.into_iter().map(median).collect();
    for ((name, _), m) in kinds.iter().zip(&medians) {
        println!(
            "1 ms 3D run, {name}: {:.2} ms (median of {REPETITIONS}), {:.2}x fixed 0.3",
            m.as_secs_f64() * 1e3,
            m.as_secs_f64() / medians[0].as_secs_f64()
        );
    }
}

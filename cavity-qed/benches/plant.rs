//! Criterion benchmarks of the plant's integrator: one 3D dynamical substep (a trapped
//! atom, conservative and with friction and diffusion), one 2D substep, one 1 µs
//! communication step at the default substep bound, and `Plant::new` at a cached drive and
//! at a new drive between the coefficient surface's nodes (the surface's build is timed
//! by the `drive` bench).
//!
//! `cargo bench -p cavity-qed --bench plant`. The substep benches run one 1 µs sample of
//! `SUBSTEPS` substeps per iteration and report it as `SUBSTEPS` elements, so criterion's
//! throughput line gives substeps per second; time per substep = time / `SUBSTEPS`.

use cavity_qed::{MotionMode, Plant, PlantParameters, SampleOutcome};
use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};

const DT: f64 = 1e-6;
const DRIVE: f64 = 0.3;
/// Substeps per sample in the per-substep benches (the sample's fixed costs — exact mode
/// factors, shot noise, bookkeeping — are then < 1 % of an iteration).
const SUBSTEPS: u32 = 1000;

/// A trapped atom near the axis (the start of the energy-conservation test: it stays
/// bound indefinitely without dissipation).
fn trapped(motion: MotionMode, substeps: u32, dissipation: bool) -> PlantParameters {
    PlantParameters {
        motion,
        max_substep: DT / substeps as f64,
        dissipation,
        drop: None,
        position: [40e-9, 3e-6, 2e-6],
        velocity: [0.01, 0.03, -0.02],
        ..PlantParameters::default()
    }
}

/// Benches `step` on a plant built from `p`; an atom that escapes (only possible with
/// dissipation on: heating) is replaced by a fresh copy of the start, outside the timing
/// of the steps that matter (a rare, cheap clone).
fn bench_steps(c: &mut Criterion, group: &str, name: &str, p: PlantParameters, elements: u64) {
    let start = Plant::new(p, DRIVE).unwrap();
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(elements));
    let mut plant = start.clone();
    let mut seed = p.seed;
    g.bench_function(name, |b| {
        b.iter(|| {
            if let SampleOutcome::Escaped { .. } = plant.step(black_box(DRIVE), DT).unwrap() {
                seed += 1;
                plant = Plant::new(PlantParameters { seed, ..p }, DRIVE).unwrap();
            }
            black_box(plant.position())
        })
    });
    g.finish();
}

fn substeps(c: &mut Criterion) {
    bench_steps(
        c,
        "substep",
        "3D trapped, conservative",
        trapped(MotionMode::ThreeD, SUBSTEPS, false),
        SUBSTEPS as u64,
    );
    bench_steps(
        c,
        "substep",
        "3D trapped, dissipation",
        trapped(MotionMode::ThreeD, SUBSTEPS, true),
        SUBSTEPS as u64,
    );
    bench_steps(
        c,
        "substep",
        "2D trapped, dissipation",
        trapped(MotionMode::TwoD, SUBSTEPS, true),
        SUBSTEPS as u64,
    );
    // The same level read at the probe frequency (n = 9.35 on resonance, 16 Fock states):
    // the substep reads the same six cubics, so it should cost the same.
    let mut probe = trapped(MotionMode::ThreeD, SUBSTEPS, true);
    probe.cavity.drive_reference = cavity_qed::params::DriveReference::Probe;
    bench_steps(
        c,
        "substep",
        "3D trapped, dissipation, hi read at the probe",
        probe,
        SUBSTEPS as u64,
    );
}

fn communication_step(c: &mut Criterion) {
    let d = cavity_qed::plant::substeps_per_step(DT, PlantParameters::default().max_substep)
        .expect("a 1 us step");
    bench_steps(
        c,
        "1 us step",
        &format!("3D, default {d} substeps, dissipation"),
        trapped(MotionMode::ThreeD, d, true),
        1,
    );
    bench_steps(
        c,
        "1 us step",
        &format!("2D, default {d} substeps, dissipation"),
        trapped(MotionMode::TwoD, d, true),
        1,
    );
}

fn construction(c: &mut Criterion) {
    let p = PlantParameters::default();
    let mut g = c.benchmark_group("Plant::new");
    // Warm: the process-wide table cache already holds the drive's table.
    Plant::new(p, DRIVE).unwrap();
    g.bench_function("default parameters, table cached", |b| {
        b.iter(|| black_box(Plant::new(black_box(p), DRIVE).unwrap()))
    });
    // A drive never seen before each iteration, between two nodes of the coefficient
    // surface: the stencil's tables are built once (before the timing), then each new
    // drive takes its weights and a buffer for its combined intervals.
    Plant::new(p, 0.3 + 1e-9).unwrap();
    let mut k = 0u64;
    g.bench_function("default parameters, a new drive between nodes", |b| {
        b.iter_batched(
            || {
                k += 1;
                0.3 + 1e-9 * k as f64
            },
            |drive| black_box(Plant::new(p, drive).unwrap()),
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(benches, substeps, communication_step, construction);
criterion_main!(benches);

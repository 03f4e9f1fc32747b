//! Fixed-seed runs of the plant, pinned bit for bit.
//!
//! Each scenario runs whole trajectories (drops, a trapped atom, 2D, frozen, conservative)
//! at 1 µs communication steps and folds every sample's position, velocity and
//! transmissions, and the escape time, into a 64-bit FNV-1a digest of their bit patterns.
//! The digests were recorded before the plant was split into modules and its generator
//! replaced by `rand_xoshiro`; any change to the random stream, the integrator's
//! arithmetic or the substep count at 1 µs changes them.

use cavity_qed::{MotionMode, Plant, PlantParameters, SampleOutcome};

const DT: f64 = 1e-6;

/// FNV-1a over 64-bit words.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f64s(&mut self, xs: &[f64]) {
        for x in xs {
            self.word(x.to_bits());
        }
    }
}

/// `p` with `n` dynamical substeps per 1 µs communication step.
fn with_substeps(p: PlantParameters, n: u32) -> PlantParameters {
    PlantParameters {
        max_substep: DT / n as f64,
        ..p
    }
}

/// The drive schedule of a closed-loop-like run: exlo, then hi, then hi/lo switching.
fn drive_at(k: usize) -> f64 {
    match k {
        0..60 => 0.05,
        60..150 => 0.3,
        _ if (k / 45) % 2 == 0 => 0.3,
        _ => 0.15,
    }
}

/// Runs up to `samples` steps; returns (digest, steps taken, escape time or -1).
fn run(p: PlantParameters, samples: usize, drive: impl Fn(usize) -> f64) -> (u64, usize, f64) {
    let mut plant = Plant::new(p, drive(0)).unwrap();
    let mut d = Digest::new();
    d.f64s(&plant.position());
    d.f64s(&plant.velocity());
    for k in 0..samples {
        let outcome = plant.step(drive(k), DT).unwrap();
        d.f64s(&plant.position());
        d.f64s(&plant.velocity());
        let s = plant.sample();
        d.f64s(&[s.transmission, s.transmission_ideal, plant.total_energy()]);
        if let SampleOutcome::Escaped { fraction } = outcome {
            let at = (k as f64 + fraction) * DT;
            d.f64s(&[at]);
            return (d.0, k + 1, at);
        }
    }
    (d.0, samples, -1.0)
}

fn scenarios() -> Vec<(&'static str, (u64, usize, f64))> {
    let base = PlantParameters::default();
    let mut out = Vec::new();
    for seed in 1..=6 {
        let p = PlantParameters { seed, ..base };
        out.push(("3D drop", run(p, 3000, drive_at)));
    }
    for seed in [3, 17] {
        let p = PlantParameters {
            seed,
            motion: MotionMode::TwoD,
            ..with_substeps(base, 30)
        };
        out.push(("2D drop, 30 substeps", run(p, 3000, |_| 0.6)));
    }
    let trapped = PlantParameters {
        seed: 9,
        drop: None,
        position: [20e-9, 2e-6, -1e-6],
        velocity: [0.02, 0.01, 0.0],
        ..base
    };
    out.push(("3D trapped", run(trapped, 2000, |_| 0.3)));
    out.push((
        "3D trapped, 100 substeps",
        run(with_substeps(trapped, 100), 1000, drive_at),
    ));
    out.push((
        "3D conservative, no shot noise",
        run(
            PlantParameters {
                dissipation: false,
                shot_noise: false,
                ..trapped
            },
            1000,
            |_| 0.3,
        ),
    ));
    out.push((
        "frozen",
        run(
            PlantParameters {
                motion: MotionMode::Frozen,
                ..trapped
            },
            300,
            drive_at,
        ),
    ));
    out
}

#[test]
fn fixed_seed_runs_are_bit_identical_to_the_recorded_ones() {
    let expected: [(u64, usize, f64); 12] = [
        (0x0a7bf52a4a3e6f06, 117, 1.16035e-4),            // 3D drop
        (0x103144d98e016d79, 202, 2.0187e-4),             // 3D drop
        (0xa2ba396c5923483d, 392, 3.91365e-4),            // 3D drop
        (0x29cf21bf7ddd3566, 107, 1.0606e-4),             // 3D drop
        (0xb4679aded79477a2, 118, 1.1748999999999999e-4), // 3D drop
        (0xb341390986bbd9fb, 197, 1.9693e-4),             // 3D drop
        (0x18b9dc3a2ca7bce0, 379, 3.7876666666666664e-4), // 2D drop, 30 substeps
        (0x914cb14b1b24b486, 374, 3.7349999999999997e-4), // 2D drop, 30 substeps
        (0x2c5be0ae15334a7a, 87, 8.673e-5),               // 3D trapped
        (0xf8a72985b288f7c3, 183, 1.8293999999999998e-4), // 3D trapped, 100 substeps
        (0xf5b400a1e96ca6d6, 1000, -1e0),                 // 3D conservative, no shot noise
        (0xc505e1b30bbb01c5, 300, -1e0),                  // frozen
    ];
    let got = scenarios();
    for (name, g) in &got {
        eprintln!("({:#018x}, {}, {:e}), // {name}", g.0, g.1, g.2);
    }
    assert_eq!(got.len(), expected.len());
    for ((name, g), e) in got.iter().zip(expected) {
        assert_eq!(g.0, e.0, "{name}: digest");
        assert_eq!(g.1, e.1, "{name}: steps");
        assert_eq!(
            g.2.to_bits(),
            e.2.to_bits(),
            "{name}: escape time {:e}",
            g.2
        );
    }
}

//! A fixed workload for comparing builds: 3000 samples of 1000 substeps of a trapped atom
//! (3D), conservative and with dissipation; prints ns per substep (best of 5).
use cavity_qed::{MotionMode, Plant, PlantParameters, SampleOutcome};
use std::time::Instant;

fn main() {
    for dissipation in [false, true] {
        let p = PlantParameters {
            motion: MotionMode::ThreeD,
            max_substep: 1e-9,
            dissipation,
            drop: None,
            position: [40e-9, 3e-6, 2e-6],
            velocity: [0.01, 0.03, -0.02],
            ..PlantParameters::default()
        };
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let mut plant = Plant::new(p, 0.3).unwrap();
            let t = Instant::now();
            for _ in 0..std::env::var("STEPS").map_or(3000, |s| s.parse().unwrap()) {
                if let SampleOutcome::Escaped { .. } = plant.step(0.3, 1e-6).unwrap() {
                    plant = Plant::new(p, 0.3).unwrap();
                }
            }
            best = best.min(t.elapsed().as_secs_f64() / 3e6 * 1e9);
        }
        println!("dissipation {dissipation}: {best:.1} ns per substep");
    }
}

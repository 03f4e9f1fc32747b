//! The best time of one `model_based` controller step over many batches: a figure that a
//! noisy machine moves less than criterion's mean (a benchmark, not a test). Prints the
//! best of 200 batches of 2000 steps, in ns, for each particle count given (0: the Kalman
//! filter), the workload of `benches/controller_step.rs`:
//!
//! ```text
//! cargo run --release -p feedback --example step_best -- 0 64 256
//! ```

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Instant;

fn main() {
    let counts: Vec<u32> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("a particle count"))
        .collect();
    for particles in if counts.is_empty() {
        vec![0, 256]
    } else {
        counts
    } {
        let (mut ctl, inputs) = common::model_based_workload(particles);
        let (mut best, mut k) = (f64::INFINITY, 0);
        for _ in 0..200 {
            let start = Instant::now();
            for _ in 0..2000 {
                k = (k + 1) & 4095;
                black_box(ctl.step(black_box(&inputs[k])).unwrap());
            }
            best = best.min(start.elapsed().as_secs_f64() / 2000.0);
        }
        println!("{particles} particles: {:.1} ns", best * 1e9);
    }
}

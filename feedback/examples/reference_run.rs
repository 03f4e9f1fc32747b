//! Writes a long seeded run of the controller for the scipy/numpy cross-test
//! (`tests/python/test_feedback_reference.py`).
//!
//! Usage: `cargo run -p feedback --example reference_run -- OUT.bin [SAMPLES]`
//!
//! OUT.bin: a header of 6 little-endian f64 (dt, lowpass_cutoff, trigger_cutoff,
//! trigger_threshold, slope window N, trigger sample k0), then SAMPLES rows of 6 f64:
//! transmission, transmission_filtered, transmission_trigger, rho_est, rho_dot_est,
//! window_ready (0/1). The transmission is uniform noise over [−0.01, 0.3]
//! photons, so ρ_est roams the whole outer branch of the tables, clamps included.

#[path = "../tests/common/mod.rs"]
mod common;

use std::io::Write;

use feedback::{Controller, Inputs, Params};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: reference_run OUT.bin [SAMPLES]")?;
    let samples: u64 = args.next().map_or(Ok(200_000), |s| s.parse())?;
    let params = Params::default();
    let mut c = Controller::new(params, common::model_tables(&params))?;
    let mut rng = ChaCha8Rng::seed_from_u64(2005);
    let mut rows = Vec::with_capacity(samples as usize);
    for k in 0..samples {
        let out = c.step(&Inputs {
            time: k as f64 * params.dt,
            transmission: -0.01 + 0.31 * rng.gen::<f64>(),
            rho_true: 0.0,
            rho_dot_true: 0.0,
        })?;
        rows.push(out);
    }
    let k0 = c.trigger_index().ok_or("the run did not trigger")?;
    // Replay the same seeded stream to write the inputs next to the outputs.
    let mut rng = ChaCha8Rng::seed_from_u64(2005);
    let mut bytes = Vec::with_capacity(48 + rows.len() * 48);
    for v in [
        params.dt,
        params.lowpass_cutoff,
        params.trigger_cutoff,
        params.trigger_threshold,
        c.samples().slope_window as f64,
        k0 as f64,
    ] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    for out in &rows {
        let t = -0.01 + 0.31 * rng.gen::<f64>();
        for v in [
            t,
            out.transmission_filtered,
            out.transmission_trigger,
            out.rho_est,
            out.rho_dot_est,
            out.window_ready as u8 as f64,
        ] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::File::create(&path)?.write_all(&bytes)?;
    eprintln!("wrote {} samples (trigger at {k0}) to {path}", rows.len());
    Ok(())
}

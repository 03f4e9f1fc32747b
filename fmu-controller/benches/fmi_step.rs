//! Cost of one controller sample through the FMI interface, as an importer pays it per
//! 1 µs communication step: fmi2SetReal of the three inputs, fmi2DoStep, fmi2GetReal of
//! `drive`. Run with `cargo bench -p fmu-controller --bench fmi_step`; it prints ns per
//! step next to the cost of `feedback::Controller::step` alone, measured in the same run.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{vr, Fmu, OK};
use feedback::{Controller, Inputs, Params};
use fmi2_export::Logger;
use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 1e-6;
const STEPS: usize = 2_000_000;

/// A deterministic transmission record crossing the trigger threshold, with negatives.
fn transmission(k: usize) -> f64 {
    let x = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
    0.06 * (x as f64 / (1u64 << 53) as f64) - 0.01
}

fn main() {
    let f = Fmu::new();
    f.init(0.0);
    let inputs = [vr("transmission"), vr("rho_true"), vr("rho_dot_true")];
    let drive = vr("drive");
    let set_real = common::raw().set_real;
    let do_step = common::raw().do_step;
    let get_real = common::raw().get_real;
    let c = f.c();
    let mut sink = 0.0;
    let start = Instant::now();
    for k in 0..STEPS {
        let values = [transmission(k), 5e-6, 0.01];
        let mut d = 0.0;
        // SAFETY: valid instance; 3 VRs with 3 values; 1 VR with 1 slot. The raw calls
        // are what an importer pays per step, without the safe API's checks.
        unsafe {
            assert_eq!(set_real(c, inputs.as_ptr(), 3, values.as_ptr()), OK);
            assert_eq!(do_step(c, k as f64 * DT, DT, 1), OK);
            assert_eq!(get_real(c, &drive, 1, &mut d), OK);
        }
        sink += d;
    }
    let fmi = start.elapsed().as_secs_f64() / STEPS as f64;

    let params = Params::default();
    let tables =
        feedback_controller::build_tables(&params, &Default::default(), &Logger::silent()).unwrap();
    let mut c = Controller::new(params, tables).unwrap();
    let start = Instant::now();
    for k in 0..STEPS {
        let o = c
            .step(&Inputs {
                time: k as f64 * DT,
                transmission: transmission(k),
                rho_true: 5e-6,
                rho_dot_true: 0.01,
            })
            .unwrap();
        sink += o.drive;
    }
    let pure = start.elapsed().as_secs_f64() / STEPS as f64;
    black_box(sink);
    println!(
        "FMI set(3) + doStep + get(1): {:.0} ns per 1 us step; feedback::Controller::step \
         alone: {:.0} ns; ratio {:.2} ({STEPS} steps each)",
        fmi * 1e9,
        pure * 1e9,
        fmi / pure
    );
}

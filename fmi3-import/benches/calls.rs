//! What a step costs through the FMI 3.0 importer against the FMI 2.0 one, on one binary:
//! `Fmi2Example` (a one-line model, so the calls dominate) from `target/fmu/` and from
//! `target/fmu/fmi3/` (`cargo xtask fmu` first). Each step: set the input `u`, doStep,
//! get the output `x`, through the safe `Instance` API of each crate. Rounds alternate
//! between the two so that the machine's drift hits both; prints ns a step and the ratio.
//!
//! `cargo bench -p fmi3-import --bench calls`

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

const STEPS: usize = 1_000_000;
const ROUNDS: usize = 5;
const H: f64 = 1e-6;

fn fmu_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu")
}

fn vr(md: &model_description::ModelDescription, name: &str) -> u32 {
    md.variable_named(name)
        .unwrap_or_else(|| panic!("no {name}"))
        .value_reference
}

fn main() {
    let dir = fmu_dir();
    let f2 = fmi2_import::Fmu::open(dir.join("Fmi2Example.fmu")).expect("cargo xtask fmu first");
    let f3 =
        fmi3_import::Fmu::open(dir.join("fmi3/Fmi2Example.fmu")).expect("cargo xtask fmu first");
    let (u, x) = (
        vr(f2.model_description(), "u"),
        vr(f2.model_description(), "x"),
    );
    let i2 = f2.instantiate("fmi2").unwrap();
    i2.setup_experiment(None, 0.0, None).unwrap();
    i2.enter_initialization_mode().unwrap();
    i2.exit_initialization_mode().unwrap();
    let i3 = f3.instantiate("fmi3").unwrap();
    i3.enter_initialization_mode(None, 0.0, None).unwrap();
    i3.exit_initialization_mode().unwrap();
    let (mut t2, mut t3) = (Vec::new(), Vec::new());
    let (mut k2, mut k3) = (0usize, 0usize);
    for _ in 0..ROUNDS {
        let start = Instant::now();
        let mut out = [0.0];
        for _ in 0..STEPS {
            i2.set_real(&[u], &[0.5]).unwrap();
            i2.do_step(k2 as f64 * H, H, true).unwrap();
            i2.get_real(&[x], &mut out).unwrap();
            black_box(out[0]);
            k2 += 1;
        }
        t2.push(start.elapsed().as_secs_f64() / STEPS as f64);
        let start = Instant::now();
        for _ in 0..STEPS {
            i3.set_float64(&[u], &[0.5]).unwrap();
            i3.do_step(k3 as f64 * H, H).unwrap();
            i3.get_float64(&[x], &mut out).unwrap();
            black_box(out[0]);
            k3 += 1;
        }
        t3.push(start.elapsed().as_secs_f64() / STEPS as f64);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (m2, m3) = (median(&mut t2), median(&mut t3));
    println!(
        "set + doStep + get, median of {ROUNDS} alternating rounds of {STEPS}: FMI 2.0 \
         (fmi2-import) {:.1} ns, FMI 3.0 (fmi3-import) {:.1} ns, ratio {:.2}",
        m2 * 1e9,
        m3 * 1e9,
        m3 / m2
    );
}

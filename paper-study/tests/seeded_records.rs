//! Fixed-seed drops of the closed loop, pinned bit for bit: the records (trigger, escape
//! and dwell times, M, switches, ρ at the trigger, window energies) of whole drops in the
//! 3D and 2D settings are folded into an FNV-1a digest of their exact (round-trip)
//! decimal form. Recorded before the plant's refactoring; see
//! `cavity-qed/tests/seeded_runs.rs`. The two wait-cycle digests were re-recorded when the
//! controller's hysteresis became a Schmitt trigger and wait-cycle began switching at the
//! crossings before its first measured cycle (the plant and the other strategies' digests
//! did not move).

use cavity_qed::PlantParameters;
use feedback::{Params, Strategy};
use paper_study::{run_drop, LoopConfig, Setting};

fn digest(cfg: &LoopConfig, seeds: std::ops::RangeInclusive<u64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for seed in seeds {
        let r = run_drop(cfg, seed).unwrap();
        for b in format!("{r:?}").bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn three_d(strategy: Strategy) -> LoopConfig {
    let ctrl = Params {
        strategy,
        open_loop_period: 35e-6,
        ..Params::default()
    };
    LoopConfig::new(PlantParameters::default(), ctrl).unwrap()
}

/// The 2D setting: the library's preset, which replaced the command line's own (motion
/// two_d, 30 substeps per µs, levels exhi/hi, M′ over 1015–1215 µs, 30 ms) bit for bit.
fn two_d(strategy: Strategy) -> LoopConfig {
    let mut s = Setting::two_d();
    s.controller.strategy = strategy;
    s.build().unwrap()
}

#[test]
fn fixed_seed_drops_are_bit_identical_to_the_recorded_ones() {
    let got = [
        (
            "3D wait_cycle",
            digest(&three_d(Strategy::WaitCycle), 1..=40),
        ),
        (
            "3D open_loop 35 us",
            digest(&three_d(Strategy::OpenLoop), 1..=20),
        ),
        (
            "2D constant exhi",
            digest(&two_d(Strategy::Constant), 100..=115),
        ),
        (
            "2D wait_cycle",
            digest(&two_d(Strategy::WaitCycle), 100..=115),
        ),
    ];
    // Seed 106 of the 2D sets stays through the late window: its M and window energies
    // are part of the digest. Re-based once when the windows became whole sample counts
    // from the trigger (they had been compared as floats, t + dt − t_trigger against the
    // window's bounds, which put a sample at a bound in or out by round-off); the two
    // wait-cycle digests also moved with the stateful (Schmitt) hysteresis.
    let expected: [u64; 4] = [
        0xc4c4c996c30c888e,
        0xf20be8432f65598f,
        0x91f95bdacb70c0d9,
        0xed03774c7e998a24,
    ];
    for (name, g) in &got {
        eprintln!("{g:#018x}, // {name}");
    }
    for ((name, g), e) in got.iter().zip(expected) {
        assert_eq!(*g, e, "{name}");
    }
}

//! Crossing statistics of the hysteresis on the controller's own signal, in closed-loop
//! drops (the in-process loop of `paper_study::run_drop`, stepped here sample by sample):
//!
//! ```text
//! cargo run --release -p composer --example crossing_stats -- [MOTION] [STRATEGY] [DROPS]
//! cargo run --release -p composer --example crossing_stats -- two_d wait_cycle 500
//! ```
//!
//! Per triggered drop, on the signal the strategy acts on (ρ̇_est once the slope window is
//! full; the box-filtered true ρ̇ for perfect sensing), it counts:
//! - **edge events**: the stateless two-threshold edge test (s_{k−1} < +lim ≤ s_k is an
//!   up, s_{k−1} > −(lim+δ) ≥ s_k a down) — what the signal does, whatever the detector;
//! - **registered crossings**: those of `feedback::strategy::Hysteresis`, the detector the
//!   controller runs, fed the same samples (checked against the controller's own measured
//!   cycle for wait-cycle);
//! - a **repeat** is an event or crossing of the same kind as the one before it;
//! - the **measured cycles**: the gaps between successive registered crossings of one
//!   kind, what wait-cycle takes as "the previous recorded" cycle;
//! - the **noise of ρ̇_est**: its rms difference from the same least-squares slope of the
//!   plant's true ρ (the noise-free estimate, pushed from the trigger on like ρ_est), and
//!   the crossings and cycles the same detector registers on that noise-free estimate;
//! - the **true ρ period**: the gaps between successive maxima of the plant's true ρ
//!   (a maximum counts once ρ has fallen 50 nm below it, a minimum once ρ has risen 50 nm);
//! - for wait-cycle, the **hold after the forced switch**: from the forced high→low switch
//!   to the next level change, and the **longest hold** in the 500 µs after the forced
//!   switch: the longest time at one level there, for atoms still trapped at its end.

use cavity_qed::{MotionMode, Plant, PlantParameters, SampleOutcome};
use clap::ValueEnum;
use feedback::slope::LsqSlope;
use feedback::strategy::{Crossing, Hysteresis};
use feedback::{Controller, Inputs, Level, Strategy};
use paper_study::{LoopConfig, Setting};
use rayon::prelude::*;

/// What one drop contributed.
#[derive(Default)]
struct DropStats {
    triggered: bool,
    events: u64,
    event_repeats: u64,
    crossings: u64,
    crossing_repeats: u64,
    /// Measured cycles \[samples\].
    cycles: Vec<u64>,
    /// True ρ periods \[samples\].
    periods: Vec<u64>,
    /// Ready samples, and the sum of (ρ̇_est − noise-free estimate)² over them \[m²/s²\].
    ready: u64,
    noise_sq: f64,
    /// Crossings registered on the noise-free estimate, and its measured cycles.
    clean_crossings: u64,
    clean_cycles: Vec<u64>,
    /// Wait-cycle: samples from the forced switch to the next level change (None: the
    /// atom escaped first, or no forced switch).
    hold: Option<u64>,
    /// Wait-cycle: the forced switch happened and the atom escaped before another switch.
    hold_censored: bool,
    /// Wait-cycle: the longest time at one level in the `LONGEST_HOLD_SPAN` after the
    /// forced switch, for atoms that stayed through it \[samples\].
    longest_hold: Option<u64>,
}

/// The span after the forced switch over which the longest hold is taken \[samples\].
const LONGEST_HOLD_SPAN: u64 = 500;

/// Turning points of ρ with a hysteresis of `h`: the sample indices of the maxima.
struct Maxima {
    h: f64,
    rising: bool,
    extreme: (u64, f64),
    last_max: Option<u64>,
}

impl Maxima {
    fn push(&mut self, k: u64, rho: f64, periods: &mut Vec<u64>) {
        if self.rising {
            if rho > self.extreme.1 {
                self.extreme = (k, rho);
            } else if rho < self.extreme.1 - self.h {
                if let Some(prev) = self.last_max.replace(self.extreme.0) {
                    periods.push(self.extreme.0 - prev);
                }
                self.rising = false;
                self.extreme = (k, rho);
            }
        } else if rho < self.extreme.1 {
            self.extreme = (k, rho);
        } else if rho > self.extreme.1 + self.h {
            self.rising = true;
            self.extreme = (k, rho);
        }
    }
}

fn run(cfg: &LoopConfig, seed: u64) -> DropStats {
    let p = cfg.controller;
    let dt = p.dt;
    let mut controller = Controller::new(p, cfg.tables.clone()).unwrap();
    let mut plant = Plant::new(PlantParameters { seed, ..cfg.plant }, p.n_exlo).unwrap();
    let mut drive = p.n_exlo;
    let mut st = DropStats::default();
    let mut detector = Hysteresis::new(p.lim, p.delta);
    let mut clean_detector = Hysteresis::new(p.lim, p.delta);
    let window = controller.samples().slope_window as usize;
    let mut clean = LsqSlope::new(window, dt);
    let (mut clean_up, mut clean_down) = (None::<u64>, None::<u64>);
    let (upper, lower) = (p.lim, -(p.lim + p.delta));
    let mut prev_signal: Option<f64> = None;
    let (mut last_event, mut last_crossing) = (None::<Crossing>, None::<Crossing>);
    let (mut last_up, mut last_down) = (None::<u64>, None::<u64>);
    let mut maxima = Maxima {
        h: 50e-9,
        rising: true,
        extreme: (0, f64::NEG_INFINITY),
        last_max: None,
    };
    let mut forced_at: Option<u64> = None;
    let mut last_change = 0;
    let mut longest = 0;
    let mut level = Level::ExLo;
    let steps = (cfg.max_time / dt).round() as u64;
    for k in 0..steps {
        if let SampleOutcome::Escaped { .. } = plant.step(drive, dt).unwrap() {
            break;
        }
        let out = controller
            .step(&Inputs {
                time: (k + 1) as f64 * dt,
                transmission: plant.sample().transmission,
                rho_true: plant.rho(),
                rho_dot_true: plant.rho_dot(),
            })
            .unwrap();
        drive = out.drive;
        if !out.triggered {
            level = out.level;
            continue;
        }
        st.triggered = true;
        maxima.push(k, plant.rho(), &mut st.periods);
        clean.push(plant.rho());
        if out.window_ready && p.strategy != Strategy::PerfectSensing {
            let c = clean.slope().unwrap();
            st.ready += 1;
            st.noise_sq += (out.rho_dot_est - c).powi(2);
            if let Some(x) = clean_detector.update(c) {
                st.clean_crossings += 1;
                let last = match x {
                    Crossing::Up => &mut clean_up,
                    Crossing::Down => &mut clean_down,
                };
                if let Some(prev) = last.replace(k) {
                    st.clean_cycles.push(k - prev);
                }
            }
        }
        if p.strategy == Strategy::WaitCycle {
            if let Some(f) = forced_at {
                if k <= f + LONGEST_HOLD_SPAN {
                    longest = longest.max(k - last_change);
                    if k == f + LONGEST_HOLD_SPAN {
                        st.longest_hold = Some(longest);
                    }
                }
            }
            if out.level != level {
                if level == p.level_high && out.level == p.level_low && forced_at.is_none() {
                    forced_at = Some(k);
                } else if let (Some(f), None) = (forced_at, st.hold) {
                    st.hold = Some(k - f);
                }
                last_change = k;
            }
        }
        level = out.level;
        let signal = match p.strategy {
            Strategy::PerfectSensing => Some(out.rho_dot_true_filtered),
            _ => out.window_ready.then_some(out.rho_dot_est),
        };
        let Some(s) = signal else { continue };
        let event = match prev_signal {
            Some(q) if q < upper && s >= upper => Some(Crossing::Up),
            Some(q) if q > lower && s <= lower => Some(Crossing::Down),
            _ => None,
        };
        prev_signal = Some(s);
        if let Some(e) = event {
            st.events += 1;
            st.event_repeats += u64::from(last_event == Some(e));
            last_event = Some(e);
        }
        if let Some(c) = detector.update(s) {
            st.crossings += 1;
            st.crossing_repeats += u64::from(last_crossing == Some(c));
            last_crossing = Some(c);
            let last = match c {
                Crossing::Up => &mut last_up,
                Crossing::Down => &mut last_down,
            };
            if let Some(prev) = last.replace(k) {
                let cycle = k - prev;
                st.cycles.push(cycle);
                if p.strategy == Strategy::WaitCycle {
                    // The detector here is the controller's: same crossings, same cycle.
                    assert_eq!(out.cycle_length, Some(cycle as f64 * dt), "seed {seed}");
                }
            }
        }
    }
    st.hold_censored = forced_at.is_some() && st.hold.is_none();
    st
}

/// Median and quartiles of `v` (sorted in place), in µs for samples of `dt`.
fn quartiles(v: &mut [u64], dt: f64) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.sort_unstable();
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize] as f64 * dt * 1e6;
    format!(
        "median {:.0} us (quartiles {:.0}-{:.0} us, n = {})",
        q(0.5),
        q(0.25),
        q(0.75),
        v.len()
    )
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or(default.into());
    let motion = MotionMode::from_str(&arg(0, "two_d"), false).expect("motion");
    let strategy = Strategy::from_str(&arg(1, "wait_cycle"), false).expect("strategy");
    let drops: u64 = arg(2, "500").parse().expect("drops");
    let mut setting = Setting::for_motion(motion);
    setting.controller.strategy = strategy;
    let cfg = setting.build().unwrap();
    let dt = cfg.controller.dt;
    let stats: Vec<DropStats> = (1..=drops)
        .into_par_iter()
        .map(|seed| run(&cfg, seed))
        .collect();
    let sum = |f: &dyn Fn(&DropStats) -> u64| stats.iter().map(f).sum::<u64>();
    let pct = |a: u64, b: u64| 100.0 * a as f64 / b.max(1) as f64;
    let (events, event_repeats) = (sum(&|s| s.events), sum(&|s| s.event_repeats));
    let (crossings, repeats) = (sum(&|s| s.crossings), sum(&|s| s.crossing_repeats));
    let mut cycles: Vec<u64> = stats.iter().flat_map(|s| s.cycles.clone()).collect();
    let short = cycles.iter().filter(|&&c| (c as f64) * dt < 50e-6).count() as u64;
    let mut periods: Vec<u64> = stats.iter().flat_map(|s| s.periods.clone()).collect();
    println!(
        "{motion:?} {strategy:?}, {drops} drops (seeds 1..{drops}), {} triggered",
        sum(&|s| u64::from(s.triggered))
    );
    println!(
        "edge events on the signal: {events}, of which same kind as the one before: {event_repeats} ({:.1} %)",
        pct(event_repeats, events)
    );
    println!(
        "crossings the controller registers: {crossings}, repeats: {repeats} ({:.1} %)",
        pct(repeats, crossings)
    );
    println!(
        "measured cycles: {}; shorter than 50 us: {:.1} %",
        quartiles(&mut cycles, dt),
        pct(short, cycles.len() as u64)
    );
    if strategy != Strategy::PerfectSensing {
        let ready = sum(&|s| s.ready);
        let noise_sq: f64 = stats.iter().map(|s| s.noise_sq).sum();
        let mut clean_cycles: Vec<u64> =
            stats.iter().flat_map(|s| s.clean_cycles.clone()).collect();
        println!(
            "rho_dot_est noise (rms difference from the noise-free estimate): {:.3} m/s; \
             the noise-free estimate registers {} crossings, cycles {}",
            (noise_sq / ready.max(1) as f64).sqrt(),
            sum(&|s| s.clean_crossings),
            quartiles(&mut clean_cycles, dt)
        );
    }
    println!("true rho period: {}", quartiles(&mut periods, dt));
    if strategy == Strategy::WaitCycle {
        let mut holds: Vec<u64> = stats.iter().filter_map(|s| s.hold).collect();
        println!(
            "hold at the low level after the forced switch: {}; {} escaped before the next switch",
            quartiles(&mut holds, dt),
            sum(&|s| u64::from(s.hold_censored))
        );
        let mut longest: Vec<u64> = stats.iter().filter_map(|s| s.longest_hold).collect();
        println!(
            "longest hold in the {:.0} us after the forced switch: {}",
            LONGEST_HOLD_SPAN as f64 * dt * 1e6,
            quartiles(&mut longest, dt)
        );
    }
}

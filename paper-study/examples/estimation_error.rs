//! The error of every ρ̇ estimate against the plant's true ρ̇, in closed-loop drops (the
//! in-process loop, stepped sample by sample as `crossing_stats` does):
//!
//! ```text
//! cargo run --release -p paper-study --example estimation_error -- [MOTION] [STRATEGY] [DROPS] [LEAD_US] [PROCESS_NOISE] [LIM] [DELTA] [ETA] [FIRST_SEED] [PARTICLES] [READING]
//! cargo run --release -p paper-study --example estimation_error -- two_d model_based 2000
//! ```
//!
//! READING is `resonance` (the default) or `probe`: what the drive levels count, with
//! that reading's calibration (`Setting::read`, as the example systems set it); `-` for
//! an argument keeps its default.
//!
//! From the trigger to the loss, per sample: the paper's ρ̇_est (least-squares slope, once
//! its window is full), the box-filtered true ρ̇ (perfect sensing's signal) and, with the
//! model_based strategy, its filter's ρ̇ and reported standard deviation (the particle
//! filter, or the Kalman filter with PARTICLES = 0). It prints the bias and rms of each
//! against the true ρ̇, the filter's mean e²/σ² (1 for a consistent filter), and the mean
//! dwell as a cross-check of the FMI ensemble.

use cavity_qed::params::DriveReference;
use cavity_qed::{MotionMode, Plant, PlantParameters, SampleOutcome};
use clap::ValueEnum;
use feedback::{Inputs, Strategy};
use paper_study::reproduce::plan::Reading;
use paper_study::{LoopConfig, Setting};
use rayon::prelude::*;

#[derive(Default, Clone, Copy)]
struct Acc {
    n: u64,
    sum: f64,
    sum_sq: f64,
    nees: f64,
}

impl Acc {
    fn add(&mut self, e: f64) {
        self.n += 1;
        self.sum += e;
        self.sum_sq += e * e;
    }
    fn merge(&mut self, o: &Acc) {
        self.n += o.n;
        self.sum += o.sum;
        self.sum_sq += o.sum_sq;
        self.nees += o.nees;
    }
    fn line(&self, name: &str) -> String {
        let n = self.n.max(1) as f64;
        format!(
            "{name}: bias {:+.4} m/s, rms {:.4} m/s over {} samples",
            self.sum / n,
            (self.sum_sq / n).sqrt(),
            self.n
        )
    }
}

#[derive(Default)]
struct DropStats {
    triggered: bool,
    dwell: f64,
    switches: u64,
    lsq: Acc,
    boxed: Acc,
    filter: Acc,
    /// The filter's error in the spans [0, 50), [50, 200), [200, 1000), [1000, ∞) µs
    /// after the trigger.
    filter_by_time: [Acc; 4],
}

fn run(cfg: &LoopConfig, seed: u64) -> DropStats {
    let p = cfg.controller;
    let dt = p.dt;
    let mut controller = feedback::cavity::controller(&p, &cfg.plant.cavity).unwrap();
    let mut plant = Plant::new(PlantParameters { seed, ..cfg.plant }, p.n_exlo).unwrap();
    let mut drive = p.n_exlo;
    let mut st = DropStats::default();
    let steps = (cfg.max_time / dt).round() as u64;
    let mut trigger_k = None;
    let mut switches_at_trigger = 0;
    for k in 0..steps {
        if let SampleOutcome::Escaped { .. } = plant.step(drive, dt).unwrap() {
            break;
        }
        let truth = plant.rho_dot();
        let out = controller
            .step(&Inputs {
                time: (k + 1) as f64 * dt,
                transmission: plant.sample().transmission,
                rho_true: plant.rho(),
                rho_dot_true: truth,
            })
            .unwrap();
        drive = out.drive;
        if !out.triggered {
            continue;
        }
        if trigger_k.is_none() {
            trigger_k = Some(k);
            switches_at_trigger = out.switch_count;
        }
        st.triggered = true;
        st.dwell = (k - trigger_k.unwrap()) as f64 * dt;
        st.switches = out.switch_count - switches_at_trigger;
        if out.window_ready {
            st.lsq.add(out.rho_dot_est - truth);
        }
        st.boxed.add(out.rho_dot_true_filtered - truth);
        if let Some(f) = out.filter {
            let e = f.rho_dot - truth;
            st.filter.add(e);
            st.filter.nees += e * e / (f.rho_dot_sd * f.rho_dot_sd).max(1e-30);
            let since = k - trigger_k.unwrap();
            let span = [50, 200, 1000].iter().take_while(|&&b| since >= b).count();
            st.filter_by_time[span].add(e);
        }
    }
    st
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // `-` keeps an argument's default.
    let given = |i: usize| args.get(i).filter(|a| a.as_str() != "-");
    let arg = |i: usize, default: &str| given(i).cloned().unwrap_or(default.into());
    let motion = MotionMode::from_str(&arg(0, "two_d"), false).expect("motion");
    let strategy = Strategy::from_str(&arg(1, "model_based"), false).expect("strategy");
    let drops: u64 = arg(2, "500").parse().expect("drops");
    let lead: f64 = arg(3, "0").parse().expect("lead [us]");
    let process_noise: f64 = arg(4, "1").parse().expect("process noise scale");
    let mut setting = Setting::for_motion(motion);
    let reference = DriveReference::from_str(&arg(10, "resonance"), false).expect("reading");
    if Reading::of(reference) == Reading::Probe {
        setting = setting.read(Reading::Probe);
    }
    setting.controller.strategy = strategy;
    setting.controller.estimator_lead = lead * 1e-6;
    setting.controller.process_noise = process_noise;
    if let Some(lim) = given(5) {
        setting.controller.lim = lim.parse().expect("lim [m/s]");
    }
    if let Some(delta) = given(6) {
        setting.controller.delta = delta.parse().expect("delta [m/s]");
    }
    if let Some(eta) = given(7) {
        // The detection efficiency of the plant and the one the filter assumes.
        let eta: f64 = eta.parse().expect("detection efficiency");
        setting.plant.detection_efficiency = eta;
        setting.controller.detection_efficiency = eta;
    }
    if let Some(n) = given(9) {
        setting.controller.estimator_particles = n.parse().expect("particles");
    }
    let cfg = setting.build().unwrap();
    let first: u64 = given(8).map_or(1, |s| s.parse().expect("first seed"));
    let stats: Vec<DropStats> = (first..first + drops)
        .into_par_iter()
        .map(|seed| run(&cfg, seed))
        .collect();
    let trig: Vec<&DropStats> = stats.iter().filter(|s| s.triggered).collect();
    let n = trig.len().max(1) as f64;
    let dwell = trig.iter().map(|s| s.dwell).sum::<f64>() / n;
    let dwell_sd = (trig.iter().map(|s| (s.dwell - dwell).powi(2)).sum::<f64>() / n).sqrt();
    let time: f64 = trig.iter().map(|s| s.dwell).sum();
    let switches: u64 = trig.iter().map(|s| s.switches).sum();
    let mut acc = [Acc::default(); 3];
    let mut by_time = [Acc::default(); 4];
    for s in &trig {
        for (a, b) in by_time.iter_mut().zip(&s.filter_by_time) {
            a.merge(b);
        }
        acc[0].merge(&s.lsq);
        acc[1].merge(&s.boxed);
        acc[2].merge(&s.filter);
    }
    println!(
        "{motion:?} {strategy:?} lead {lead} us, {drops} drops (seeds {first}..{}), {} triggered; \
         mean dwell {:.1} ± {:.1} us; {:.2} switches per ms trapped",
        first + drops - 1,
        trig.len(),
        dwell * 1e6,
        dwell_sd / n.sqrt() * 1e6,
        switches as f64 / (time * 1e3).max(1e-12)
    );
    println!("{}", acc[0].line("rho_dot_est (least-squares slope)"));
    println!("{}", acc[1].line("box-filtered true rho_dot"));
    if acc[2].n > 0 {
        println!(
            "{}; mean e^2/sd^2 {:.2}",
            acc[2].line("model-based filter rho_dot"),
            acc[2].nees / acc[2].n as f64
        );
        for (a, span) in by_time.iter().zip(["0-50", "50-200", "200-1000", ">1000"]) {
            println!(
                "  {}",
                a.line(&format!("filter {span} us after the trigger"))
            );
        }
    }
}

//! Each strategy on synthetic inputs whose right answer is known in closed form.
//!
//! The plant is a pure sinusoid ρ(t) = ρ0 + A sin(ω(t − t0) + φ), t0 the trigger time, fed
//! through the exact inverse of the controller's own table with a transparent low-pass, so
//! ρ_est = ρ to rounding.
//!
//! The least-squares slope over the N samples t_k − jΔt (j = 0 … N−1) of a sinusoid is a
//! delayed, scaled sinusoid. With u_j = (j − c)Δt about the window centre
//! t_c = t_k − (N−1)Δt/2, c = (N−1)/2:
//!
//! ```text
//! Σ u_j ρ_j = A Σ u_j sin(ω(t_c + u_j − t0) + φ)
//!           = A cos(ω(t_c − t0) + φ) Σ u_j sin(ω u_j)     (the Σ u_j cos(ω u_j) term is 0 by symmetry)
//! ρ̇_est(t_k) = A ω G cos(ω(t_k − (N−1)Δt/2 − t0) + φ),   G = Σ u_j sin(ω u_j) / (ω Σ u_j²)
//! ```
//!
//! i.e. the true ρ̇ = A ω cos(ω(t − t0) + φ) delayed by exactly (N−1)Δt/2 and scaled by G
//! (→ 3(sin x − x cos x)/x³, x = ωW/2, for a continuous window). Likewise the M-sample box
//! filter of the true ρ̇ is A ω D cos(ω(t_k − (M−1)Δt/2 − t0) + φ) with the Dirichlet gain
//! D = sin(Mω Δt/2)/(M sin(ω Δt/2)). Crossing samples follow by solving cos θ = level on
//! the rising (sin θ < 0) or falling (sin θ > 0) side and taking the first sample at or
//! after the continuous solution. On such a sinusoid the crossings alternate up, down, up,
//! so the hysteresis's Schmitt state never discards one: the closed forms are those of the
//! plain edge test. The noisy signals at the end are where the state matters.

mod common;

use std::f64::consts::PI;

use common::{run, switches, transparent, Record};
use feedback::strategy::{Crossing, Hysteresis};
use feedback::{Controller, Level, Params, Strategy};

const DT: f64 = 1e-6;
const RHO0: f64 = 9e-6;
const A: f64 = 2e-6;
const PHI: f64 = 0.3;
/// The atom arrives (T rises above threshold) at this sample: the trigger sample.
const K0: u64 = 100;

struct Sine {
    omega: f64,
}

impl Sine {
    fn period(p: f64) -> Self {
        Sine {
            omega: 2.0 * PI / p,
        }
    }
    fn rho(&self) -> impl Fn(f64) -> f64 + '_ {
        move |t| RHO0 + A * (self.omega * (t - K0 as f64 * DT) + PHI).sin()
    }
    fn rho_dot(&self) -> impl Fn(f64) -> f64 + '_ {
        move |t| A * self.omega * (self.omega * (t - K0 as f64 * DT) + PHI).cos()
    }
}

/// G: gain of the N-sample least-squares slope on a sinusoid of angular frequency ω.
fn lsq_gain(n: usize, omega: f64) -> f64 {
    let c = (n as f64 - 1.0) / 2.0;
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..n {
        let u = (j as f64 - c) * DT;
        num += u * (omega * u).sin();
        den += u * u;
    }
    num / (omega * den)
}

/// Crossing samples of s_k = B cos(ω (k − K0 − delay) Δt + φ), for samples in
/// [first, end): up-crossings of `upper`, down-crossings of `lower`.
fn analytic_crossings(
    b: f64,
    omega: f64,
    delay: f64,
    upper: f64,
    lower: f64,
    first: u64,
    end: u64,
) -> Vec<(u64, Crossing)> {
    assert!(
        b > upper && b > -lower,
        "the sinusoid must reach both limits"
    );
    let samples_per_rad = 1.0 / (omega * DT);
    let mut out = Vec::new();
    // θ of the rising crossing of `upper`: cos θ = upper/b with sin θ < 0.
    let rising = 2.0 * PI - (upper / b).acos();
    let falling = (lower / b).acos();
    for (theta, kind) in [(rising, Crossing::Up), (falling, Crossing::Down)] {
        for m in -2..200 {
            let k_cont = K0 as f64 + delay + (theta + 2.0 * PI * m as f64 - PHI) * samples_per_rad;
            let frac = k_cont - k_cont.floor();
            assert!(
                frac > 1e-6 && frac < 1.0 - 1e-6,
                "borderline crossing at {k_cont}: pick another phase"
            );
            let k = k_cont.ceil() as u64;
            if k_cont > 0.0 && k >= first && k < end {
                out.push((k, kind));
            }
        }
    }
    out.sort();
    out
}

/// The hysteresis rule applied to a list of crossings, starting at `high` after the trigger.
fn naive_switches(params: &Params, crossings: &[(u64, Crossing)]) -> Vec<(u64, Level)> {
    let mut level = params.level_high;
    let mut out = vec![(K0, params.level_high)];
    for &(k, c) in crossings {
        let target = match c {
            Crossing::Up => params.level_high,
            Crossing::Down => params.level_low,
        };
        if target != level {
            out.push((k, target));
            level = target;
        }
    }
    out
}

fn controller(params: Params) -> Controller {
    Controller::new(params, common::model_tables(&params)).unwrap()
}

#[test]
fn trigger_fires_at_the_sample_the_trigger_filter_step_response_predicts() {
    // Empty cavity at exlo (0.0016 photons), then an atom brings T to u = 0.04 at k = 100.
    // Either filter from rest: y_k = e (1 − β^{k+1}) for k < 100, then
    // y_k = u + (y_99 − u) β^{k−99}, β = exp(−2π f_c Δt). The trigger uses the trigger
    // filter (trigger_cutoff), not the estimator's.
    let params = Params::default();
    let (e, u) = (0.0016, 0.04);
    let step_response = |fc: f64| {
        let beta = (-2.0 * PI * fc * params.dt).exp();
        move |k: i32| {
            let y99 = e * (1.0 - beta.powi(100));
            if k < 100 {
                e * (1.0 - beta.powi(k + 1))
            } else {
                u + (y99 - u) * beta.powi(k - 99)
            }
        }
    };
    let slow = step_response(params.trigger_cutoff);
    let fast = step_response(params.lowpass_cutoff);
    let first_above =
        |y: &dyn Fn(i32) -> f64| (0..).find(|&k| y(k) > params.trigger_threshold).unwrap() as u64;
    let expected = first_above(&slow);
    // τ = 15.9 µs: 0.02 of the 0.04 rise (from 0.0016) is reached after τ ln(0.0384/0.02)
    // ≈ 10.4 µs, on the 11th sample of the rise; T_f would have crossed on the second.
    assert_eq!(
        expected, 110,
        "the 10 kHz trigger filter crosses 0.02 at k = 110"
    );
    assert_eq!(first_above(&fast), 101);
    let mut c = controller(params);
    let mut prev_level = Level::ExLo;
    for k in 0..300u64 {
        let t = 5e-3 + k as f64 * params.dt; // a time origin that is not 0
        let out = c
            .step(&feedback::Inputs {
                time: t,
                transmission: if k < 100 { e } else { u },
                rho_true: 5e-6,
                rho_dot_true: 0.0,
            })
            .unwrap();
        let y = slow(k as i32);
        assert!(
            (out.transmission_trigger - y).abs() <= 1e-15,
            "k = {k}: T_trig {} vs closed form {y}",
            out.transmission_trigger
        );
        assert!((out.transmission_filtered - fast(k as i32)).abs() <= 1e-15);
        if k < expected {
            assert!(!out.triggered && out.trigger_time.is_nan(), "k = {k}");
            assert_eq!(
                (out.level, out.drive, out.switch_count),
                (Level::ExLo, 0.05, 0)
            );
            assert_eq!(out.rho_dot_est, 0.0);
        } else {
            assert!(out.triggered, "k = {k}");
            assert_eq!(out.trigger_time, 5e-3 + expected as f64 * params.dt);
            assert_eq!(c.trigger_index(), Some(expected));
        }
        if k == expected {
            assert_eq!(
                (prev_level, out.level, out.drive),
                (Level::ExLo, Level::Hi, 0.3)
            );
            assert_eq!(out.switch_count, 1);
        }
        prev_level = out.level;
    }
}

#[test]
fn trigger_never_untriggers() {
    let params = transparent(Strategy::Constant);
    let mut c = controller(params);
    let sine = Sine::period(50e-6);
    let rho = sine.rho();
    // Atom present 100..150, then the cavity goes dark again (atom lost): stays triggered.
    let rec = run(
        &mut c,
        400,
        K0,
        |t| if t < 150e-6 { rho(t) } else { 30e-6 },
        |_| 0.0,
    );
    assert!(rec[399].out.triggered);
    assert_eq!(rec[399].out.level, Level::Hi);
    assert_eq!(switches(&rec), vec![(K0, Level::Hi)]);
}

#[test]
fn constant_holds_its_level() {
    for level in [Level::Hi, Level::ExHi, Level::Lo] {
        let params = Params {
            constant_level: level,
            ..transparent(Strategy::Constant)
        };
        let mut c = controller(params);
        let sine = Sine::period(50e-6);
        let rec = run(&mut c, 3000, K0, sine.rho(), sine.rho_dot());
        assert_eq!(switches(&rec), vec![(K0, level)]);
        assert_eq!(rec.last().unwrap().out.drive, params.drive(level));
    }
}

#[test]
fn open_loop_switches_exactly_every_period() {
    // 35 µs / 1 µs is 34.99999999999999 in f64: accepted as 35 samples, and counted as
    // integers, so a million samples later there is still no drift.
    for (period, high, low) in [
        (45e-6, Level::Hi, Level::Lo),
        (35e-6, Level::Hi, Level::Lo),
        (40e-6, Level::ExHi, Level::Hi),
    ] {
        let params = Params {
            open_loop_period: period,
            level_high: high,
            level_low: low,
            ..transparent(Strategy::OpenLoop)
        };
        let p = (period / DT).round() as u64;
        let mut c = controller(params);
        let n = 1_000_000;
        let rec = run(&mut c, n, K0, |_| RHO0, |_| 0.0);
        let got = switches(&rec);
        let expected: Vec<(u64, Level)> = (0..)
            .map(|m| (K0 + m * p, if m % 2 == 1 { low } else { high }))
            .take_while(|&(k, _)| k < n)
            .collect();
        assert_eq!(got.len(), expected.len());
        assert_eq!(got, expected, "period {period:e}");
        assert_eq!(
            got[1],
            (K0 + p, low),
            "first switch high→low one period after"
        );
    }
}

#[test]
fn lsq_slope_of_sinusoid_is_delayed_scaled_sinusoid() {
    let params = transparent(Strategy::Constant);
    let sine = Sine::period(50e-6);
    let n = 40;
    let g = lsq_gain(n, sine.omega);
    // Continuous-window limit as a sanity check of G.
    let x = sine.omega * 40e-6 / 2.0;
    assert!(
        (g - 3.0 * (x.sin() - x * x.cos()) / x.powi(3)).abs() < 2e-3,
        "G = {g}"
    );
    let mut c = controller(params);
    let rec = run(&mut c, 2000, K0, sine.rho(), sine.rho_dot());
    for r in &rec[(K0 as usize + n - 1)..] {
        let theta = sine.omega * (r.k as f64 - K0 as f64 - (n as f64 - 1.0) / 2.0) * DT + PHI;
        let expected = A * sine.omega * g * theta.cos();
        assert!(r.out.window_ready);
        assert!(
            (r.out.rho_dot_est - expected).abs() < 1e-9 * A * sine.omega,
            "k = {}: {} vs {}",
            r.k,
            r.out.rho_dot_est,
            expected
        );
        assert!(
            (r.out.rho_est - r.inputs.rho_true).abs() < 1e-15,
            "ρ_est = ρ"
        );
    }
}

#[test]
fn window_fills_from_the_trigger() {
    let params = transparent(Strategy::Naive);
    let sine = Sine::period(50e-6);
    let mut c = controller(params);
    let rec = run(&mut c, 300, K0, sine.rho(), sine.rho_dot());
    for r in &rec {
        let since = r.k as i64 - K0 as i64 + 1; // samples in the window
        assert_eq!(r.out.window_ready, since >= 40, "k = {}", r.k);
        if since < 2 {
            assert_eq!(r.out.rho_dot_est, 0.0, "k = {}", r.k);
        } else {
            let w = since.min(40) as usize;
            let y: Vec<f64> = rec[r.k as usize + 1 - w..=r.k as usize]
                .iter()
                .map(|r| r.out.rho_est)
                .collect();
            let direct = common::direct_slope(&y, DT);
            assert!(
                (r.out.rho_dot_est - direct).abs() < 1e-12 * 0.3,
                "k = {}",
                r.k
            );
        }
    }
    // While the window fills, naive does not act, even though ρ̇_est swings.
    assert!(switches(&rec).iter().all(|&(k, _)| k == K0 || k >= K0 + 40));
}

/// The analytic hysteresis crossings of the 40-sample least-squares slope of `sine` (the
/// delayed, scaled sinusoid) before `end`; the first possible one is the second ready
/// sample, K0 + 40.
fn lsq_slope_crossings(params: &Params, sine: &Sine, end: u64) -> Vec<(u64, Crossing)> {
    let n = 40;
    analytic_crossings(
        A * sine.omega * lsq_gain(n, sine.omega),
        sine.omega,
        (n as f64 - 1.0) / 2.0,
        params.lim,
        -(params.lim + params.delta),
        K0 + n as u64,
        end,
    )
}

#[test]
fn naive_switches_at_the_analytic_crossings_of_the_lsq_slope() {
    let params = transparent(Strategy::Naive);
    for period in [50e-6, 62e-6] {
        let sine = Sine::period(period);
        let end = 3000;
        let crossings = lsq_slope_crossings(&params, &sine, end);
        let mut c = controller(params);
        let rec = run(&mut c, end, K0, sine.rho(), sine.rho_dot());
        let expected = naive_switches(&params, &crossings);
        assert!(expected.len() > 50);
        assert_eq!(switches(&rec), expected, "period {period:e}");
    }
}

#[test]
fn perfect_sensing_switches_at_the_analytic_crossings_of_the_box_filtered_true_rho_dot() {
    let params = transparent(Strategy::PerfectSensing);
    let sine = Sine::period(50e-6);
    let m = 10;
    let d = (m as f64 * sine.omega * DT / 2.0).sin() / (m as f64 * (sine.omega * DT / 2.0).sin());
    let end = 3000;
    // The box runs from sample 0, so it is full at the trigger; the hysteresis sees its first
    // sample at the trigger, so the first possible crossing is K0 + 1.
    let crossings = analytic_crossings(
        A * sine.omega * d,
        sine.omega,
        (m as f64 - 1.0) / 2.0,
        params.lim,
        -(params.lim + params.delta),
        K0 + 1,
        end,
    );
    let mut c = controller(params);
    let rec = run(&mut c, end, K0, sine.rho(), sine.rho_dot());
    let expected = naive_switches(&params, &crossings);
    assert!(expected.len() > 50);
    assert_eq!(switches(&rec), expected);
    // The box output is the Dirichlet-scaled, delayed true ρ̇.
    let r = &rec[500];
    let theta = sine.omega * (r.k as f64 - K0 as f64 - (m as f64 - 1.0) / 2.0) * DT + PHI;
    assert!((r.out.rho_dot_true_filtered - A * sine.omega * d * theta.cos()).abs() < 1e-12);
}

/// Wait-cycle reference: the reading documented in `strategy.rs`, applied to crossings
/// computed independently of the controller. Crossings up to the forced switch's sample
/// only measure; after it, a crossing with no measured cycle yet switches at once.
fn wait_cycle_switches(
    params: &Params,
    crossings: &[(u64, Crossing)],
    end: u64,
) -> Vec<(u64, Level)> {
    let offset = (params.wait_offset / DT).round() as u64;
    let delay = (params.initial_switch_delay / DT).round() as u64;
    // (due, seq, target)
    let mut scheduled: Vec<(u64, usize, Level)> = vec![(K0 + delay, 0, params.level_low)];
    let (mut last_up, mut last_down, mut cycle) = (None::<u64>, None::<u64>, None::<u64>);
    for (i, &(k, c)) in crossings.iter().enumerate() {
        let last = if c == Crossing::Up {
            &mut last_up
        } else {
            &mut last_down
        };
        if let Some(prev) = *last {
            cycle = Some(k - prev);
        }
        *last = Some(k);
        if k <= K0 + delay {
            continue;
        }
        let target = if c == Crossing::Up {
            params.level_high
        } else {
            params.level_low
        };
        // Same-kind crossing replaces a pending one of that kind (one not yet fired: a
        // switch due at this very sample fires after the crossing is handled).
        scheduled.retain(|&(due, _, t)| !(t == target && due >= k));
        let wait = cycle.map_or(0, |p| p.saturating_sub(offset));
        scheduled.push((k + wait, i + 1, target));
    }
    scheduled.sort();
    let mut level = params.level_high;
    let mut out = vec![(K0, level)];
    for (due, _, target) in scheduled.into_iter().filter(|s| s.0 < end) {
        if target != level {
            out.push((due, target));
            level = target;
        }
    }
    out
}

/// The first crossing after which wait-cycle knows a cycle: the second of one kind.
fn first_cycle_crossing(crossings: &[(u64, Crossing)]) -> u64 {
    crossings
        .iter()
        .enumerate()
        .find(|(i, (_, c))| crossings[..*i].iter().any(|(_, d)| d == c))
        .unwrap()
        .1
         .0
}

#[test]
fn wait_cycle_schedules_previous_cycle_minus_offset_after_each_crossing() {
    let params = transparent(Strategy::WaitCycle);
    let sine = Sine::period(50e-6);
    let end = 3000;
    let crossings = lsq_slope_crossings(&params, &sine, end);
    let mut c = controller(params);
    let rec = run(&mut c, end, K0, sine.rho(), sine.rho_dot());
    let got = switches(&rec);
    assert_eq!(
        got,
        wait_cycle_switches(&params, &crossings, rec.len() as u64)
    );
    // Concretely: the forced switch at K0 + 45; until a cycle is known (the second
    // crossing of one kind) each crossing switches at its own sample; from then on every
    // switch is exactly (50 − 20) = 30 samples after a crossing of its kind, same-kind
    // switches 50 apart.
    let second = first_cycle_crossing(&crossings);
    assert_eq!(got[1], (K0 + 45, Level::Lo));
    let kind = |level: Level| {
        if level == Level::Hi {
            Crossing::Up
        } else {
            Crossing::Down
        }
    };
    let (naive, predicted): (Vec<_>, Vec<_>) = got[2..].iter().partition(|&&(k, _)| k < second);
    assert!(!naive.is_empty() && predicted.len() > 50, "{got:?}");
    for &(k, level) in &naive {
        assert!(crossings.contains(&(k, kind(level))), "switch at {k}");
    }
    for &(k, level) in &predicted {
        assert!(
            crossings.contains(&(k - 30, kind(level))),
            "switch at {k} to {level}"
        );
    }
    for w in predicted.windows(3) {
        assert_eq!(w[2].0 - w[0].0, 50);
    }
    // The cycle is known from the second crossing of one kind on.
    for r in &rec {
        assert_eq!(r.out.cycle_length.is_some(), r.k >= second, "k = {}", r.k);
    }
    assert!((rec[2999].out.cycle_length.unwrap() - 50e-6).abs() < 1e-18);
}

/// Crossings of the controller's own ρ̇_est, found independently from ρ_est by the direct
/// least-squares formula and the Schmitt rule: an edge through a limit counts unless the
/// signal was last beyond that same limit (the first ready sample sets that side).
fn direct_crossings(rec: &[Record], params: &Params) -> Vec<(u64, Crossing)> {
    let n = 40;
    let (upper, lower) = (params.lim, -(params.lim + params.delta));
    let mut s_prev: Option<f64> = None;
    let mut side: Option<Crossing> = None;
    let mut out = Vec::new();
    for r in &rec[(K0 as usize + n - 1)..] {
        let k = r.k as usize;
        let y: Vec<f64> = rec[k + 1 - n..=k]
            .iter()
            .map(|r| r.inputs.rho_true)
            .collect();
        let s = common::direct_slope(&y, DT);
        if let Some(p) = s_prev {
            if p < upper && s >= upper && side != Some(Crossing::Up) {
                out.push((r.k, Crossing::Up));
            }
            if p > lower && s <= lower && side != Some(Crossing::Down) {
                out.push((r.k, Crossing::Down));
            }
        }
        if s >= upper {
            side = Some(Crossing::Up);
        } else if s <= lower {
            side = Some(Crossing::Down);
        }
        s_prev = Some(s);
    }
    out
}

#[test]
fn wait_cycle_adapts_when_the_period_changes() {
    // Phase-continuous step in the period: 50 µs until t_switch, then 70 µs.
    let params = transparent(Strategy::WaitCycle);
    let t0 = K0 as f64 * DT;
    let t_switch = t0 + 600e-6;
    let (w1, w2) = (2.0 * PI / 50e-6, 2.0 * PI / 70e-6);
    let phase = move |t: f64| {
        if t < t_switch {
            w1 * (t - t0) + PHI
        } else {
            w1 * (t_switch - t0) + w2 * (t - t_switch) + PHI
        }
    };
    let rho = move |t: f64| RHO0 + A * phase(t).sin();
    let mut c = controller(params);
    let end = 2500;
    let rec = run(&mut c, end, K0, rho, |_| 0.0);
    let crossings = direct_crossings(&rec, &params);
    let got = switches(&rec);
    assert_eq!(
        got,
        wait_cycle_switches(&params, &crossings, rec.len() as u64)
    );
    // Each switch after the forced one is (most recent same-kind gap − 20) after a crossing.
    let waits: Vec<(u64, u64)> = got[2..]
        .iter()
        .map(|&(k, level)| {
            let kind = if level == Level::Hi {
                Crossing::Up
            } else {
                Crossing::Down
            };
            let (i, &(kc, _)) = crossings
                .iter()
                .enumerate()
                .rev()
                .find(|(_, &(kc, c))| c == kind && kc <= k)
                .unwrap();
            // The most recent measured cycle at crossing i (none yet: the switch is at
            // the crossing).
            let cycle = (0..=i).rev().find_map(|j| {
                let (kj, cj) = crossings[j];
                crossings[..j]
                    .iter()
                    .rev()
                    .find(|(_, c)| *c == cj)
                    .map(|(kp, _)| kj - kp)
            });
            assert_eq!(k - kc, cycle.map_or(0, |c| c - 20), "switch at {k}");
            (k, k - kc)
        })
        .collect();
    let second = first_cycle_crossing(&crossings);
    let early: Vec<u64> = waits
        .iter()
        .filter(|w| w.0 >= second && w.0 < 650)
        .map(|w| w.1)
        .collect();
    assert!(waits.iter().filter(|w| w.0 < second).all(|w| w.1 == 0));
    let late: Vec<u64> = waits.iter().filter(|w| w.0 > 1000).map(|w| w.1).collect();
    assert!(early.iter().all(|&w| w == 30), "{early:?}");
    assert!(
        !late.is_empty() && late.iter().all(|&w| w == 50),
        "{late:?}"
    );
    assert!((rec[end as usize - 1].out.cycle_length.unwrap() - 70e-6).abs() < 1e-18);
}

#[test]
fn wait_cycle_with_no_measured_cycle_switches_at_the_crossings_after_the_forced_switch() {
    // ρ̇ crosses once each way, then the atom sits still: no cycle is ever measured. After
    // the forced switch each crossing switches at its own sample (the naive rule): the
    // down-crossing finds the level already low, the up-crossing puts it high.
    let params = transparent(Strategy::WaitCycle);
    let t0 = K0 as f64 * DT;
    let rho = move |t: f64| {
        let x = ((t - t0) / 100e-6).clamp(0.0, 1.0);
        RHO0 + 2.0 * A * (2.0 * PI * x).sin()
    };
    let mut c = controller(params);
    let rec = run(&mut c, 1500, K0, rho, |_| 0.0);
    let crossings = direct_crossings(&rec, &params);
    assert_eq!(crossings.len(), 2, "{crossings:?}");
    assert_eq!(
        (crossings[0].1, crossings[1].1),
        (Crossing::Down, Crossing::Up)
    );
    assert!(crossings[0].0 > K0 + 45);
    assert_eq!(
        switches(&rec),
        vec![
            (K0, Level::Hi),
            (K0 + 45, Level::Lo),
            (crossings[1].0, Level::Hi)
        ]
    );
    assert!(rec.iter().all(|r| r.out.cycle_length.is_none()));
}

#[test]
fn wait_cycle_crossings_up_to_the_forced_switch_only_measure() {
    // Phases of a 50 µs sinusoid that put crossings between the first ready sample
    // (K0 + 39) and the forced switch (K0 + 45): the forced switch still fires at K0 + 45,
    // exactly, and those crossings start the cycle measurement without switching.
    let params = transparent(Strategy::WaitCycle);
    let omega = 2.0 * PI / 50e-6;
    let t0 = K0 as f64 * DT;
    let mut early = [0, 0];
    for i in 0..16 {
        let phi = 0.05 + 2.0 * PI * i as f64 / 16.0;
        let rho = move |t: f64| RHO0 + A * (omega * (t - t0) + phi).sin();
        let mut c = controller(params);
        let rec = run(&mut c, 1000, K0, rho, |_| 0.0);
        let crossings = direct_crossings(&rec, &params);
        let got = switches(&rec);
        assert_eq!(
            got,
            wait_cycle_switches(&params, &crossings, rec.len() as u64),
            "phase {phi}"
        );
        assert_eq!(got[1], (K0 + 45, Level::Lo), "phase {phi}");
        for &(k, kind) in crossings.iter().filter(|(k, _)| *k < K0 + 45) {
            early[(kind == Crossing::Up) as usize] += 1;
            assert!(got.iter().all(|&(ks, _)| ks != k), "phase {phi}: {got:?}");
        }
    }
    assert!(early[0] > 0 && early[1] > 0, "{early:?}");
}

#[test]
fn wait_cycle_wait_at_most_zero_switches_at_the_crossing() {
    // wait_offset (60 µs) longer than the cycle (50 µs): the switches coincide with the
    // crossings, i.e. the naive rule, after the forced switch.
    let params = Params {
        wait_offset: 60e-6,
        ..transparent(Strategy::WaitCycle)
    };
    let sine = Sine::period(50e-6);
    let mut c = controller(params);
    let rec = run(&mut c, 2000, K0, sine.rho(), sine.rho_dot());
    let crossings = direct_crossings(&rec, &params);
    let got = switches(&rec);
    assert_eq!(
        got,
        wait_cycle_switches(&params, &crossings, rec.len() as u64)
    );
    for &(k, _) in &got[2..] {
        assert!(crossings.iter().any(|&(kc, _)| kc == k), "switch at {k}");
    }
}

/// Uniform noise in [−1, 1) as a pure function of the sample index (SplitMix64).
fn noise(k: u64) -> f64 {
    let mut z = k.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// The stateless two-threshold edge test (the detector before the Schmitt trigger).
fn edge_events(signal: &[f64], upper: f64, lower: f64) -> Vec<(usize, Crossing)> {
    let mut out = Vec::new();
    for (k, w) in signal.windows(2).enumerate() {
        if w[0] < upper && w[1] >= upper {
            out.push((k + 1, Crossing::Up));
        } else if w[0] > lower && w[1] <= lower {
            out.push((k + 1, Crossing::Down));
        }
    }
    out
}

fn hysteresis_crossings(h: &mut Hysteresis, signal: &[f64]) -> Vec<(usize, Crossing)> {
    signal
        .iter()
        .enumerate()
        .filter_map(|(k, &s)| h.update(s).map(|c| (k, c)))
        .collect()
}

#[test]
fn a_dithering_sinusoid_gives_one_crossing_per_real_turning_point() {
    // s_k = B cos(2π k/P) + u_k, u uniform in ±0.03 m/s: near each passage through a limit
    // the noise carries s in and out of the band many times, but never across the whole
    // band (0.13 m/s wide, more than twice the noise).
    let (lim, delta) = (0.05, 0.03);
    let (upper, lower) = (lim, -(lim + delta));
    let (b, period, n) = (0.2, 400.0, 12_000);
    let clean = |k: usize| b * (2.0 * PI * k as f64 / period).cos();
    let signal: Vec<f64> = (0..n).map(|k| clean(k) + 0.03 * noise(k as u64)).collect();
    // The real passages: where the clean signal crosses each limit (once per period each).
    let real: Vec<(usize, Crossing)> =
        edge_events(&(0..n).map(clean).collect::<Vec<_>>(), upper, lower);
    // 30 periods from cos 0 = B, beyond +lim: a down-crossing, then an up-crossing in each.
    assert_eq!(real.len(), 2 * (n / 400));
    assert_eq!(real[0].1, Crossing::Down);
    let edges = edge_events(&signal, upper, lower);
    assert!(
        edges.len() > 3 * real.len(),
        "the noise makes {} edges of {} passages",
        edges.len(),
        real.len()
    );
    let got = hysteresis_crossings(&mut Hysteresis::new(lim, delta), &signal);
    assert_eq!(got.len(), real.len(), "{got:?}");
    for (&(k, c), &(kr, cr)) in got.iter().zip(&real) {
        assert_eq!(c, cr);
        // Within the dither zone of the real passage: where |clean − limit| < 0.03.
        let limit = if c == Crossing::Up { upper } else { lower };
        assert!(
            (clean(k) - limit).abs() < 0.03,
            "crossing at {k}, real at {kr}"
        );
        // The first edge of its kind in that zone, i.e. the stateless test's first one.
        assert!(edges.contains(&(k, c)));
    }
}

#[test]
fn the_hysteresis_starts_on_the_side_of_its_first_sample() {
    let (upper, lower) = (0.05, -0.08);
    // First sample beyond +lim: a dip into the band and back is no crossing; the first
    // crossing is the down-crossing.
    let above = [0.06, 0.04, 0.07, 0.0, 0.06, -0.09, -0.07, -0.1, 0.06];
    // First sample beyond −(lim + δ): the same, mirrored.
    let below = [-0.09, -0.07, -0.1, 0.0, -0.09, 0.06, 0.04, 0.07, -0.09];
    // First sample inside the band: either crossing may come first.
    let inside_up = [0.0, 0.06, 0.04, 0.07, -0.09];
    let inside_down = [0.0, -0.09, -0.07, -0.1, 0.06];
    for (signal, expected) in [
        (&above[..], vec![(5, Crossing::Down), (8, Crossing::Up)]),
        (&below[..], vec![(5, Crossing::Up), (8, Crossing::Down)]),
        (&inside_up[..], vec![(1, Crossing::Up), (4, Crossing::Down)]),
        (
            &inside_down[..],
            vec![(1, Crossing::Down), (4, Crossing::Up)],
        ),
    ] {
        let mut h = Hysteresis::new(upper, -lower - upper);
        assert_eq!((h.upper, h.lower), (upper, lower));
        assert_eq!(hysteresis_crossings(&mut h, signal), expected, "{signal:?}");
    }
    // Exactly at a limit counts as beyond it (the edge s_{k−1} < +lim ≤ s_k).
    let mut h = Hysteresis::new(0.05, 0.03);
    assert_eq!(h.update(0.0), None);
    assert_eq!(h.update(0.05), Some(Crossing::Up));
    assert_eq!(h.update(-0.08), Some(Crossing::Down));
}

#[test]
fn perfect_sensing_ignores_a_dither_back_across_the_limit_it_starts_beyond() {
    // The box is full at the trigger, where ρ̇ is already below −(lim + δ) = −0.08 m/s:
    // the hysteresis starts on the down side and the level stays high through a dither
    // back into the band and out again (the stateless edge test took the second exit for
    // a down-crossing and switched low). The first real turning points then switch as
    // usual: up through +lim (already high), down through −(lim + δ) to low.
    let params = transparent(Strategy::PerfectSensing);
    let t0 = K0 as f64 * DT;
    let rho_dot = move |t: f64| {
        let us = (t - t0) * 1e6;
        match us {
            u if u < 40.0 => -0.1,
            u if u < 80.0 => -0.07, // inside the band
            u if u < 120.0 => -0.1, // out again: no crossing
            u if u < 160.0 => 0.1,  // up-crossing: high, already in force
            _ => -0.1,              // down-crossing: low
        }
    };
    let mut c = controller(params);
    let rec = run(&mut c, 400, K0, |_| RHO0, rho_dot);
    // Each step of ρ̇ reaches the 10-sample box output over 10 samples; the crossing
    // samples are where the box mean passes the limits.
    let box_crosses = |from: f64, to: f64, limit: f64, step_at: u64| {
        let frac = (limit - from) / (to - from);
        step_at + (frac * 10.0).ceil() as u64 - 1
    };
    let down = box_crosses(0.1, -0.1, -0.08, K0 + 160);
    assert_eq!(switches(&rec), vec![(K0, Level::Hi), (down, Level::Lo)]);
    let dither = box_crosses(-0.07, -0.1, -0.08, K0 + 80);
    assert!(rec[dither as usize].out.rho_dot_true_filtered <= -0.08);
    assert!(rec[dither as usize - 1].out.rho_dot_true_filtered > -0.08);
}

#[test]
fn wait_cycle_on_a_noisy_sinusoid_registers_one_crossing_per_turning_point() {
    // ρ = 14 µm + 3 µm sin(2π t/117 µs) plus white noise uniform in ±3 µm: ρ̇_est, its
    // 40-sample slope, carries ≈ 0.024 m/s rms of noise, and at about a third of the limit
    // passages it goes in and out of the band more than once (as in the model's drops).
    // The crossings the controller registers are one per passage of the noise-free ρ̇_est,
    // and every measured cycle is the true one to within the crossings' jitter.
    let params = transparent(Strategy::WaitCycle);
    let period = 117e-6;
    let omega = 2.0 * PI / period;
    let t0 = K0 as f64 * DT;
    let rho_at = move |a: f64| {
        move |t: f64| {
            let k = (t / DT).round() as u64;
            14e-6 + 3e-6 * (omega * (t - t0) + PHI).sin() + a * noise(k)
        }
    };
    let end = 12_000;
    let (upper, lower) = (params.lim, -(params.lim + params.delta));
    let run_with = |a: f64| {
        let mut c = controller(params);
        let rec = run(&mut c, end, K0, rho_at(a), |_| 0.0);
        let ready: Vec<(u64, f64)> = rec
            .iter()
            .filter(|r| r.out.window_ready)
            .map(|r| (r.k, r.out.rho_dot_est))
            .collect();
        let signal: Vec<f64> = ready.iter().map(|r| r.1).collect();
        let edges: Vec<(u64, Crossing)> = edge_events(&signal, upper, lower)
            .into_iter()
            .map(|(i, c)| (ready[i].0, c))
            .collect();
        (rec, edges)
    };
    let (_, real) = run_with(0.0);
    let (rec, edges) = run_with(3e-6);
    let repeats = edges.windows(2).filter(|w| w[0].1 == w[1].1).count();
    assert!(
        repeats * 4 > edges.len(),
        "{repeats} repeats of {} edges",
        edges.len()
    );
    // The registered crossings, as the controller measures them: its cycle_length changes
    // (or is re-measured) at each; here the Schmitt rule applied to the stateless edges.
    let mut schmitt: Vec<(u64, Crossing)> = Vec::new();
    for &(k, c) in &edges {
        if schmitt.last().is_none_or(|l| l.1 != c) {
            schmitt.push((k, c));
        }
    }
    assert_eq!(schmitt.len(), real.len());
    for (&(k, c), &(kr, cr)) in schmitt.iter().zip(&real) {
        assert_eq!(c, cr);
        assert!(k.abs_diff(kr) <= 12, "crossing at {k}, noise-free at {kr}");
    }
    // The controller's measured cycles: the gaps between those crossings of one kind.
    let measured: Vec<u64> = schmitt
        .iter()
        .zip(schmitt.iter().skip(2))
        .map(|(a, b)| b.0 - a.0)
        .collect();
    for w in schmitt.windows(3) {
        let r = &rec[w[2].0 as usize];
        assert_eq!(r.out.cycle_length, Some((w[2].0 - w[0].0) as f64 * DT));
    }
    for &m in &measured {
        assert!(m.abs_diff(117) <= 15, "cycle {m} of {measured:?}");
    }
    // Two switches per cycle, but for the hand-over from the naive switches.
    let got = switches(&rec);
    let n_cycles = (end - K0) as f64 * DT / period;
    assert!(
        (got.len() as f64 - 2.0 * n_cycles).abs() <= 5.0,
        "{} switches in {n_cycles:.1} cycles",
        got.len()
    );
}

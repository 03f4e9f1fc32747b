//! The switching strategies (paper section III and IV, Table I), as integer sample logic.
//!
//! Time is counted in samples from the trigger sample k₀ (the sample whose filtered
//! transmission first exceeded the threshold), so every delay is exact, without drift.
//!
//! # Hysteresis (naive, perfect sensing, and the crossings of wait-cycle)
//!
//! The paper: "lo→hi when ρ̇ → +lim from below, hi→lo when ρ̇ → −(lim+δ) from above".
//! Read literally as edge events on consecutive samples of the signal s:
//! - **up-crossing** at sample k when s_{k−1} < +lim ≤ s_k;
//! - **down-crossing** at sample k when s_{k−1} > −(lim+δ) ≥ s_k.
//!
//! Only samples where the signal is ready count (ρ̇_est: the slope window is full;
//! perfect sensing: the box filter is full, and only from the trigger on), so the first
//! ready sample can never be a crossing: a ρ̇ already beyond a limit when the estimator
//! becomes ready waits for the next crossing.
//!
//! # Wait a cycle (C1/C2, section IV.C) — the reading implemented
//!
//! 1. The trigger puts `level_high` in force and schedules the one forced high→low switch
//!    `initial_switch_delay` (45 µs) after it.
//! 2. Every crossing of ρ̇_est is a detected turning point of ρ, late by the estimator delay
//!    (≈ half the window): an up-crossing detects a minimum of ρ (time to go high), a
//!    down-crossing a maximum (time to go low).
//! 3. The cycle length is measured between successive crossings of the same kind (up to up,
//!    down to down: one oscillation of ρ). The most recent measurement of either kind is
//!    "the previous recorded" cycle.
//! 4. A crossing schedules its switch (up → `level_high`, down → `level_low`) at
//!    crossing + (previous cycle − `wait_offset`): the next turning point of the same kind
//!    is one cycle after the detected one, which happened ≈ wait_offset before its
//!    detection.
//!
//! Decisions where the paper is silent:
//! - **No cycle measured yet** (before the second crossing of one kind): the crossing only
//!   starts the measurement; no switch is scheduled — there is nothing to predict from.
//! - **Wait ≤ 0** (a measured cycle ≤ wait_offset, shorter than any real ρ oscillation): the
//!   switch happens at the crossing sample itself — the prediction degenerates to the naive
//!   rule, rather than being dropped.
//! - **A new crossing before a scheduled switch fired**: there is one pending slot per
//!   direction. A crossing of the other kind schedules into the other slot, so both fire
//!   (crossings alternate about every half cycle, while the waits are nearly a whole cycle:
//!   they always overlap). A crossing of the same kind replaces that slot's pending switch:
//!   it is a newer detection of the same kind of turning point with a newer cycle length.
//! - Due switches fire in order of due sample, ties in order of scheduling; a switch to the
//!   level already in force changes nothing and is not counted.

use crate::params::{Level, Params, Samples, Strategy};

/// A crossing of a hysteresis limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Crossing {
    /// The signal rose through +lim.
    Up,
    /// The signal fell through −(lim + δ).
    Down,
}

/// Edge detector for the asymmetric hysteresis limits +lim and −(lim + δ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// Upper limit +lim \[m/s\].
    pub upper: f64,
    /// Lower limit −(lim + δ) \[m/s\].
    pub lower: f64,
    /// The previous ready sample of the signal.
    pub prev: Option<f64>,
}

impl Hysteresis {
    /// Limits +lim and −(lim + δ) \[m/s\], no history.
    pub fn new(lim: f64, delta: f64) -> Self {
        Hysteresis {
            upper: lim,
            lower: -(lim + delta),
            prev: None,
        }
    }

    /// Feeds the next ready sample `s` \[m/s\]; returns the crossing it completes, if any.
    #[inline]
    pub fn update(&mut self, s: f64) -> Option<Crossing> {
        let crossing = match self.prev {
            Some(p) if p < self.upper && s >= self.upper => Some(Crossing::Up),
            Some(p) if p > self.lower && s <= self.lower => Some(Crossing::Down),
            _ => None,
        };
        self.prev = Some(s);
        crossing
    }
}

/// A switch scheduled by wait-cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Pending {
    /// Sample index at which it fires.
    pub due: u64,
    /// Scheduling order, to break ties between switches due at the same sample.
    pub seq: u64,
}

/// The state of the switching logic after the trigger.
#[derive(Debug, Clone, PartialEq)]
pub struct Switcher {
    /// The hysteresis edge detector (naive, perfect sensing, wait-cycle).
    pub hysteresis: Hysteresis,
    /// Sample of the last up-crossing (wait-cycle).
    pub last_up: Option<u64>,
    /// Sample of the last down-crossing (wait-cycle).
    pub last_down: Option<u64>,
    /// The most recent measured cycle length \[samples\] (wait-cycle).
    pub cycle: Option<u64>,
    /// Pending switch to `level_high` (wait-cycle).
    pub pending_high: Option<Pending>,
    /// Pending switch to `level_low` (wait-cycle; also the forced first switch).
    pub pending_low: Option<Pending>,
    /// Scheduling counter for [`Pending::seq`].
    pub seq: u64,
}

impl Switcher {
    /// Fresh logic with the hysteresis limits of `params`.
    pub fn new(params: &Params) -> Self {
        Switcher {
            hysteresis: Hysteresis::new(params.lim, params.delta),
            last_up: None,
            last_down: None,
            cycle: None,
            pending_high: None,
            pending_low: None,
            seq: 0,
        }
    }

    /// Called at the trigger sample `k0`: schedules wait-cycle's forced switch.
    pub fn on_trigger(&mut self, params: &Params, samples: &Samples, k0: u64) {
        if params.strategy == Strategy::WaitCycle {
            self.pending_low = Some(self.schedule(k0 + samples.initial_switch_delay));
        }
    }

    fn schedule(&mut self, due: u64) -> Pending {
        self.seq += 1;
        Pending { due, seq: self.seq }
    }

    /// One sample `k` after (or at) the trigger `k0`, with the level in force `level` and
    /// the strategy's signal `signal` \[m/s\] when ready. Returns the level to put in force.
    pub fn step(
        &mut self,
        params: &Params,
        samples: &Samples,
        k: u64,
        k0: u64,
        level: Level,
        signal: Option<f64>,
    ) -> Level {
        match params.strategy {
            Strategy::Constant => level,
            Strategy::OpenLoop => {
                // The m-th period boundary after the trigger: odd m → low, even m → high.
                let m = (k - k0) / samples.open_loop_period;
                if m % 2 == 1 {
                    params.level_low
                } else {
                    params.level_high
                }
            }
            Strategy::Naive | Strategy::PerfectSensing => {
                match signal.and_then(|s| self.hysteresis.update(s)) {
                    Some(Crossing::Up) => params.level_high,
                    Some(Crossing::Down) => params.level_low,
                    None => level,
                }
            }
            Strategy::WaitCycle => {
                if let Some(crossing) = signal.and_then(|s| self.hysteresis.update(s)) {
                    self.on_crossing(samples, k, crossing);
                }
                self.fire_due(params, k, level)
            }
        }
    }

    fn on_crossing(&mut self, samples: &Samples, k: u64, crossing: Crossing) {
        let last = match crossing {
            Crossing::Up => &mut self.last_up,
            Crossing::Down => &mut self.last_down,
        };
        if let Some(prev) = last.replace(k) {
            self.cycle = Some(k - prev);
        }
        if let Some(cycle) = self.cycle {
            let wait = cycle.saturating_sub(samples.wait_offset);
            let pending = Some(self.schedule(k + wait));
            match crossing {
                Crossing::Up => self.pending_high = pending,
                Crossing::Down => self.pending_low = pending,
            }
        }
    }

    fn fire_due(&mut self, params: &Params, k: u64, mut level: Level) -> Level {
        let due = |p: &Option<Pending>| p.filter(|p| p.due <= k);
        let mut fired = [
            due(&self.pending_high).map(|p| (p, params.level_high)),
            due(&self.pending_low).map(|p| (p, params.level_low)),
        ];
        fired.sort_by_key(|f| f.map(|(p, _)| (p.due, p.seq)));
        for (p, target) in fired.into_iter().flatten() {
            level = target;
            if Some(p) == self.pending_high {
                self.pending_high = None;
            }
            if Some(p) == self.pending_low {
                self.pending_low = None;
            }
        }
        level
    }
}

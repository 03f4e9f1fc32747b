//! The switching strategies (paper section III and IV, Table I), as integer sample logic.
//!
//! Time is counted in samples from the trigger sample k₀ (the sample whose filtered
//! transmission first exceeded the threshold), so every delay is exact, without drift.
//!
//! # Hysteresis (naive, perfect sensing, and the crossings of wait-cycle)
//!
//! The paper: "lo→hi when ρ̇ → +lim from below, hi→lo when ρ̇ → −(lim+δ) from above",
//! its "asymmetric hysteresis limits". A hysteresis is a Schmitt trigger: it has a state,
//! the side of the band (−(lim+δ), +lim) the signal was last seen beyond, and a crossing
//! is a change of that side. After an up-crossing only a down-crossing counts, and vice
//! versa. On consecutive ready samples s of the signal:
//! - **up-crossing** at sample k when s_{k−1} < +lim ≤ s_k and the side is not already up;
//! - **down-crossing** at sample k when s_{k−1} > −(lim+δ) ≥ s_k and the side is not
//!   already down.
//!
//! So a noisy signal that dithers about one limit (in and out of the band several times
//! near a turning point) gives one crossing, not one per dither: without the state each
//! dither was a new crossing of the same kind, and in wait-cycle it measured a "cycle" of
//! a few µs.
//!
//! Only samples where the signal is ready count (ρ̇_est: the slope window is full;
//! perfect sensing: the box filter is full, and only from the trigger on), so the first
//! ready sample can never be a crossing: a ρ̇ already beyond a limit when the estimator
//! becomes ready waits for the next crossing.
//!
//! **The initial state is the first ready sample's side.** Beyond +lim it is up, beyond
//! −(lim+δ) down; inside the band there is no side yet, and either crossing may come
//! first. A signal already beyond a limit at its first ready sample has crossed that limit
//! before the estimator was ready; a dither back across that limit is not a new turning
//! point, and with no state it would be taken for one (in wait-cycle, a crossing with the
//! wrong time, starting a wrong cycle measurement). The next crossing that counts is the
//! other kind.
//!
//! # Wait a cycle (C1/C2, section IV.C) — the reading implemented
//!
//! 1. The trigger puts `level_high` in force and schedules the one forced high→low switch
//!    `initial_switch_delay` (45 µs) after it.
//! 2. Every crossing of ρ̇_est is a detected turning point of ρ, late by the estimator delay
//!    (≈ half the window): an up-crossing detects a minimum of ρ (time to go high), a
//!    down-crossing a maximum (time to go low). With the Schmitt trigger, crossings
//!    alternate up, down, up, …
//! 3. The cycle length is measured between successive crossings of the same kind (up to up,
//!    down to down: one oscillation of ρ). The most recent measurement of either kind is
//!    "the previous recorded" cycle.
//! 4. After the forced switch, a crossing schedules its switch (up → `level_high`, down →
//!    `level_low`) at crossing + (previous cycle − `wait_offset`): the next turning point
//!    of the same kind is one cycle after the detected one, which happened ≈ wait_offset
//!    before its detection.
//!
//! Decisions where the paper is silent:
//! - **Until the forced switch has fired** (crossings at samples up to and including its
//!   sample), crossings only measure: they record their times (and cycles), and schedule
//!   nothing. The paper: "the potential switches exlo→hi on the initial trigger, hi→lo a
//!   fixed time later, and lo↔hi thereafter based on the last zero-crossing time of
//!   ρ̇_est". The forced switch is "a single switching event a fixed time after the
//!   initial trap turn-on"; no crossing moves or cancels it.
//! - **No cycle measured yet** (after the forced switch, before the second crossing of
//!   one kind): the wait is 0, so the crossing switches at its own sample, the naive
//!   rule. Scheduling nothing would hold the atom at the low level until the first
//!   predicted switch, one and a half to two and a half ρ periods after the forced one
//!   (a median of 159 µs in the 2D drops, measured with that rule), and the paper
//!   imposes the forced switch precisely so as not to lose cooling cycles while no
//!   cycle is known: "Since each switching time is now set by the detected signal from
//!   the previous cycle, the first switching opportunity (first minimum of T and
//!   maximum of ρ) will be missed in this strategy. Rather than miss this cooling
//!   cycle, we impose a single switching event a fixed time after the initial trap
//!   turn-on." From the forced switch on, every switch is "based on the last
//!   zero-crossing time"; with no cycle to wait for, that is the crossing time itself.
//!   The crossing that measures the first cycle already schedules, so the turning point
//!   it detects gets no switch of its own: the hand-over from the naive to the
//!   predicted switches holds one level for about 1.5 cycles − `wait_offset`, once.
//! - **Wait ≤ 0** (a measured cycle ≤ wait_offset, shorter than any real ρ oscillation): the
//!   switch happens at the crossing sample itself — the prediction degenerates to the naive
//!   rule, rather than being dropped.
//! - **A new crossing before a scheduled switch fired**: there is one pending slot per
//!   direction. A crossing of the other kind schedules into the other slot, so both fire
//!   (crossings alternate about every half cycle, while the waits are nearly a whole cycle:
//!   they always overlap). A crossing of the same kind replaces that slot's pending switch
//!   (with alternating crossings, one a cycle later: the slot's switch has fired by then
//!   unless the cycle shrank by more than `wait_offset`).
//! - Due switches fire in order of due sample, ties in order of scheduling; a switch to the
//!   level already in force changes nothing and is not counted.

use crate::params::{Level, Params, Samples, Strategy};

/// A crossing of a hysteresis limit; also the side of the band a signal was last beyond.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Crossing {
    /// The signal rose through +lim.
    Up,
    /// The signal fell through −(lim + δ).
    Down,
}

/// Schmitt trigger on the asymmetric hysteresis limits +lim and −(lim + δ).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hysteresis {
    /// Upper limit +lim \[m/s\].
    pub upper: f64,
    /// Lower limit −(lim + δ) \[m/s\].
    pub lower: f64,
    /// Whether a ready sample has been seen (the first can never be a crossing).
    pub started: bool,
    /// The side of the band the signal was last beyond: [`Crossing::Up`] above +lim,
    /// [`Crossing::Down`] below −(lim + δ); `None` while every sample has been inside.
    pub side: Option<Crossing>,
}

impl Hysteresis {
    /// Limits +lim and −(lim + δ) \[m/s\], no history.
    pub fn new(lim: f64, delta: f64) -> Self {
        Hysteresis {
            upper: lim,
            lower: -(lim + delta),
            started: false,
            side: None,
        }
    }

    /// Feeds the next ready sample `s` \[m/s\]; returns the crossing it completes, if any.
    ///
    /// A sample beyond a limit sets the side; it is a crossing when the side changes and a
    /// sample came before it. Such a previous sample was on the other side or inside the
    /// band, so it was short of the limit: the crossing is the edge s_{k−1} < +lim ≤ s_k
    /// (or s_{k−1} > −(lim+δ) ≥ s_k) of the module documentation.
    #[inline]
    pub fn update(&mut self, s: f64) -> Option<Crossing> {
        let beyond = if s >= self.upper {
            Some(Crossing::Up)
        } else if s <= self.lower {
            Some(Crossing::Down)
        } else {
            None
        };
        let mut crossing = None;
        if let Some(side) = beyond {
            if self.started && self.side != Some(side) {
                crossing = Some(side);
            }
            self.side = Some(side);
        }
        self.started = true;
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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Switcher {
    /// The hysteresis Schmitt trigger (naive, perfect sensing, wait-cycle).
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
            Strategy::Naive | Strategy::PerfectSensing | Strategy::ModelBased => {
                match signal.and_then(|s| self.hysteresis.update(s)) {
                    Some(Crossing::Up) => params.level_high,
                    Some(Crossing::Down) => params.level_low,
                    None => level,
                }
            }
            Strategy::WaitCycle => {
                if let Some(crossing) = signal.and_then(|s| self.hysteresis.update(s)) {
                    let forced_done = k > k0 + samples.initial_switch_delay;
                    self.on_crossing(samples, k, crossing, forced_done);
                }
                self.fire_due(params, k, level)
            }
        }
    }

    /// A crossing at sample `k`: measures the cycle, and once the forced switch has fired
    /// (`forced_done`) schedules its switch, at once while no cycle is known.
    fn on_crossing(&mut self, samples: &Samples, k: u64, crossing: Crossing, forced_done: bool) {
        let last = match crossing {
            Crossing::Up => &mut self.last_up,
            Crossing::Down => &mut self.last_down,
        };
        if let Some(prev) = last.replace(k) {
            self.cycle = Some(k - prev);
        }
        if !forced_done {
            return;
        }
        let wait = self
            .cycle
            .map_or(0, |cycle| cycle.saturating_sub(samples.wait_offset));
        let pending = Some(self.schedule(k + wait));
        match crossing {
            Crossing::Up => self.pending_high = pending,
            Crossing::Down => self.pending_low = pending,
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

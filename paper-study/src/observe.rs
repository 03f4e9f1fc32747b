//! What one drop is reduced to, sample by sample: the trigger, the switches after it, and
//! the variance of ρ̇_est and the mean energy over the windows the paper's figures of merit
//! compare. The in-process loop and the FMI ensembles feed the same observer, so the two
//! paths compute the same statistics by the same arithmetic.

/// Running sums over one window.
#[derive(Clone, Copy, Debug, Default)]
struct WindowStats {
    n: u64,
    sum: f64,
    sum_sq: f64,
    energy: f64,
}

impl WindowStats {
    fn add(&mut self, x: f64, e: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
        self.energy += e;
    }
    fn variance(&self) -> f64 {
        let n = self.n as f64;
        (self.sum_sq - self.sum * self.sum / n) / (n - 1.0)
    }
    fn mean_energy(&self) -> f64 {
        self.energy / self.n as f64
    }
}

/// The controller's outputs after one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub triggered: bool,
    /// Time of the trigger sample \[s\] (read when `triggered`).
    pub trigger_time: f64,
    /// Level changes so far, the trigger's included.
    pub switch_count: u64,
    /// ρ̇_est \[m/s\].
    pub rho_dot_est: f64,
}

/// The figure of merit of one late window: σ²(ρ̇_est; early) / σ²(ρ̇_est; late), and the
/// window means of the total energy \[J\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Merit {
    pub ratio: f64,
    pub energy_early: f64,
    pub energy_late: f64,
}

/// A window `[start, stop)` in whole samples from the trigger.
type Window = (i64, i64);

/// The reduction of one drop (see the module docs).
///
/// Windows are counted in whole samples from the trigger sample, (t − t_trigger)/dt
/// rounded: two paths whose sample times differ in their last bit (k·dt + dt against
/// (k + 1)·dt) put every sample in the same window, and a window of 200 µs always holds
/// 200 samples.
#[derive(Clone, Debug)]
pub struct DropObserver {
    dt: f64,
    early: Window,
    lates: Vec<Window>,
    trigger_time: Option<f64>,
    rho_at_trigger: Option<f64>,
    switches_at_trigger: u64,
    switches: u64,
    early_stats: WindowStats,
    late_stats: Vec<WindowStats>,
}

impl DropObserver {
    /// Windows in seconds from the trigger, `[start, stop)`; `dt` the sampling interval
    /// \[s\] (a window is complete when it holds all of its samples).
    pub fn new(dt: f64, early: (f64, f64), lates: &[(f64, f64)]) -> Self {
        let samples = |w: (f64, f64)| ((w.0 / dt).round() as i64, (w.1 / dt).round() as i64);
        DropObserver {
            dt,
            early: samples(early),
            lates: lates.iter().map(|w| samples(*w)).collect(),
            trigger_time: None,
            rho_at_trigger: None,
            switches_at_trigger: 0,
            switches: 0,
            early_stats: WindowStats::default(),
            late_stats: vec![WindowStats::default(); lates.len()],
        }
    }

    /// One sample taken at `time` \[s\] (the end of its interval) with the atom at `rho`
    /// \[m\]; `energy` \[J\] is asked for only inside a window.
    pub fn sample(&mut self, time: f64, s: &Sample, rho: f64, energy: impl FnOnce() -> f64) {
        if s.triggered && self.trigger_time.is_none() {
            self.trigger_time = Some(s.trigger_time);
            self.rho_at_trigger = Some(rho);
            self.switches_at_trigger = s.switch_count;
        }
        let Some(t0) = self.trigger_time else { return };
        let since = ((time - t0) / self.dt).round() as i64;
        let inside = |w: Window| since >= w.0 && since < w.1;
        let window = if inside(self.early) {
            Some(&mut self.early_stats)
        } else {
            self.lates
                .iter()
                .position(|w| inside(*w))
                .map(|i| &mut self.late_stats[i])
        };
        if let Some(w) = window {
            w.add(s.rho_dot_est, energy());
        }
        self.switches = s.switch_count - self.switches_at_trigger;
    }

    pub fn trigger_time(&self) -> Option<f64> {
        self.trigger_time
    }
    pub fn rho_at_trigger(&self) -> Option<f64> {
        self.rho_at_trigger
    }
    /// Level switches after the trigger.
    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// The figure of merit against late window `i`, when both windows are complete.
    pub fn merit(&self, i: usize) -> Option<Merit> {
        let full = |w: &WindowStats, win: Window| w.n as i64 >= win.1 - win.0;
        let (early, late) = (&self.early_stats, &self.late_stats[i]);
        (self.trigger_time.is_some() && full(early, self.early) && full(late, self.lates[i])).then(
            || Merit {
                ratio: early.variance() / late.variance(),
                energy_early: early.mean_energy(),
                energy_late: late.mean_energy(),
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_count_from_the_trigger_and_give_the_variance_ratio() {
        let dt = 1.0;
        let mut o = DropObserver::new(dt, (2.0, 6.0), &[(10.0, 14.0)]);
        let mut energies = 0;
        // Before the trigger nothing counts; trigger at t = 3 with 1 switch.
        for k in 1..=30 {
            let t = k as f64;
            let x = if (5.0..9.0).contains(&t) {
                [1.0, 3.0, 1.0, 3.0][(k - 5) as usize]
            } else if (13.0..17.0).contains(&t) {
                [0.0, 1.0, 0.0, 1.0][(k - 13) as usize]
            } else {
                100.0
            };
            let s = Sample {
                triggered: t >= 3.0,
                trigger_time: 3.0,
                switch_count: if t >= 20.0 { 3 } else { 1 },
                rho_dot_est: x,
            };
            o.sample(t, &s, 7e-6, || {
                energies += 1;
                t
            });
        }
        assert_eq!(o.trigger_time(), Some(3.0));
        assert_eq!(o.rho_at_trigger(), Some(7e-6));
        assert_eq!(o.switches(), 2);
        // Early window: since in [2, 6) → t = 5..8: values 1, 3, 1, 3 (variance 4/3);
        // late: since in [10, 14) → t = 13..16: 0, 1, 0, 1 (variance 1/3).
        let m = o.merit(0).unwrap();
        assert!((m.ratio - 4.0).abs() < 1e-12, "{m:?}");
        assert_eq!(m.energy_early, 6.5);
        assert_eq!(m.energy_late, 14.5);
        // The energy was asked for only inside the windows.
        assert_eq!(energies, 8);
    }

    #[test]
    fn an_incomplete_window_gives_no_merit() {
        let mut o = DropObserver::new(1.0, (0.0, 4.0), &[(5.0, 9.0)]);
        for k in 1..=7 {
            let s = Sample {
                triggered: true,
                trigger_time: 1.0,
                switch_count: 1,
                rho_dot_est: k as f64,
            };
            o.sample(k as f64, &s, 0.0, || 0.0);
        }
        assert_eq!(o.merit(0), None);
    }
}

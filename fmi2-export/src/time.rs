//! The instance clock: time as t = t_anchor + n·h with an integer step count, so a
//! million 1 µs steps land on 1 s exactly instead of accumulating rounding error.
//!
//! The same answer whatever the host: importers compute communication points and step
//! sizes in their own ways (fmpy passes (n+1)·h − t_n, which varies in its last bits;
//! others pass a constant h and add it up). The model never sees the importer's numbers:
//!
//! * the communication point passed on to the model is the clock's own t_anchor + n·h
//!   (the importer's is only checked against it, to [`REL_TOL`]);
//! * the step size is snapped to the time base, whole ticks of 1/[`TICKS_PER_SECOND`]
//!   = 1 ns, when it lies within [`SNAP_ULPS`] ulps (of the larger of the step and the
//!   current time) of one ([`snap_step`]): fmpy's 1 µs steps then reach the model as the
//!   double nearest 1 µs, as a constant-h host passes it, and both give bit-identical
//!   results. A step that is not near a whole tick (1/3 µs, say) is used as given.

/// Relative tolerance for comparing communication points and step sizes: importers
/// compute t_n = t0 + n·h in their own way, which differs from ours by a few ulps.
pub const REL_TOL: f64 = 1e-9;
/// Absolute floor of that tolerance, for times near 0.
pub const ABS_TOL: f64 = 1e-15;

/// Ticks of the time base per second: step sizes snap to whole nanoseconds.
pub const TICKS_PER_SECOND: f64 = 1e9;
/// How near a whole tick a step size must be to snap, in ulps of the larger of the step
/// and the current time (an importer's rounding of t_n + h is a few ulps of t).
pub const SNAP_ULPS: f64 = 16.0;

/// The step size `h` from the time `now` as the model gets it: the double nearest a
/// whole number of ticks when `h` lies within [`SNAP_ULPS`] of one, else `h` itself.
pub fn snap_step(now: f64, h: f64) -> f64 {
    let ticks = (h * TICKS_PER_SECOND).round();
    // Whole tick counts are exact below 2^53.
    if !(1.0..9_007_199_254_740_992.0).contains(&ticks) {
        return h;
    }
    let snapped = ticks / TICKS_PER_SECOND;
    let scale = h.abs().max(now.abs()).max((now + h).abs());
    if (snapped - h).abs() <= SNAP_ULPS * f64::EPSILON * scale {
        snapped
    } else {
        h
    }
}

/// Whether `a` and `b` agree to [`REL_TOL`] (plus [`ABS_TOL`]).
pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= REL_TOL * a.abs().max(b.abs()) + ABS_TOL
}

/// See the module docs. While the importer keeps the step size (to [`REL_TOL`]), the
/// time is `anchor + n·h`; a different step size re-anchors at the current time.
#[derive(Clone, Copy, PartialEq, Debug, serde::Serialize, serde::Deserialize)]
pub struct SimClock {
    anchor: f64,
    h: f64,
    n: u64,
}

impl SimClock {
    pub fn new(start: f64) -> Self {
        SimClock {
            anchor: start,
            h: 0.0,
            n: 0,
        }
    }
    /// The current time.
    pub fn now(&self) -> f64 {
        self.anchor + self.n as f64 * self.h
    }
    /// Whether an importer's communication point matches [`Self::now`].
    pub fn matches(&self, t: f64) -> bool {
        close(t, self.now())
    }
    /// Records a completed step of size `h`.
    pub fn advance(&mut self, h: f64) {
        if self.n > 0 && (h - self.h).abs() <= REL_TOL * self.h {
            self.n += 1;
        } else {
            self.anchor = self.now();
            self.h = h;
            self.n = 1;
        }
    }
    /// Moves the clock to `t` (an early end inside a step).
    pub fn jump_to(&mut self, t: f64) {
        self.anchor = t;
        self.h = 0.0;
        self.n = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmpy_and_constant_steps_snap_to_the_same_step() {
        for (t0, h, n) in [
            (0.0, 1e-6, 2_000_000u64),
            (0.1, 1e-6, 10_000),
            (0.0, 1e-3, 10_000),
            (0.0, 2.5e-5, 10_000),
        ] {
            let mut t = t0;
            for i in 0..n {
                // fmpy: the next point computed from the start, the step as the difference.
                let next = t0 + (i + 1) as f64 * h;
                let fmpy = next - t;
                assert_eq!(snap_step(t, fmpy), h, "t0 {t0}, h {h}, step {i}: {fmpy:e}");
                assert_eq!(snap_step(t, h), h);
                t = next;
            }
        }
    }

    #[test]
    fn steps_off_the_time_base_are_used_as_given() {
        for h in [
            1e-6 / 3.0,
            1.0 / 3.0,
            1e-6 / 30.0,
            1e-10,
            1e-12,
            1e9,
            f64::MAX,
        ] {
            assert_eq!(snap_step(0.0, h), h, "{h:e}");
            assert_eq!(snap_step(1e-3, h), h, "{h:e}");
        }
        // Off by more than the tolerance: a different step on purpose.
        let h = 1e-6 * (1.0 + 1e-9);
        assert_eq!(snap_step(0.0, h), h);
    }

    #[test]
    fn a_million_microsecond_steps_end_on_one_second() {
        let mut c = SimClock::new(0.0);
        let mut naive = 0.0;
        for _ in 0..1_000_000 {
            c.advance(1e-6);
            naive += 1e-6;
        }
        assert_eq!(c.now(), 1.0);
        assert!(
            (naive - 1.0f64).abs() > 1e-12,
            "the naive sum drifts: {naive}"
        );
    }

    #[test]
    fn importer_rounding_is_tolerated_and_real_mismatches_are_not() {
        let mut c = SimClock::new(0.0);
        // fmpy's step sizes: ((n+1)·dt - n·dt) differ from dt by ulps.
        let dt = 1e-6;
        for n in 0..1000u64 {
            let t = n as f64 * dt;
            assert!(c.matches(t), "step {n}: {t} vs {}", c.now());
            c.advance((n + 1) as f64 * dt - t);
        }
        assert!(!c.matches(c.now() + 0.5 * dt));
        assert!(!c.matches(c.now() - 1e-3 * dt));
    }

    #[test]
    fn step_size_change_reanchors() {
        let mut c = SimClock::new(1.0);
        c.advance(0.5);
        c.advance(0.5);
        c.advance(0.25);
        assert_eq!(c.now(), 2.25);
        c.jump_to(2.3);
        assert_eq!(c.now(), 2.3);
    }
}

//! The instance clock: time as t = t_anchor + n·h with an integer step count, so a
//! million 1 µs steps land on 1 s exactly instead of accumulating rounding error.

/// Relative tolerance for comparing communication points and step sizes: importers
/// compute t_n = t0 + n·h in their own way, which differs from ours by a few ulps.
pub const REL_TOL: f64 = 1e-9;
/// Absolute floor of that tolerance, for times near 0.
pub const ABS_TOL: f64 = 1e-15;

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

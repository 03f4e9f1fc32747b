//! ρ̇_est: the slope of the least-squares line through the last N samples (paper section
//! IV: an FIR filter "that takes the slope of a linear least squares fit to ρ_est(t) over a
//! window of fixed size"; the estimate belongs to the middle of the window, so its delay is
//! (N − 1)Δt/2 ≈ half the window).
//!
//! With the window's samples y_j, j = 0 (oldest) … n−1 (newest, the current sample), at
//! times t_j = t₀ + j Δt, and c = (n−1)/2:
//!
//! ```text
//! slope = Σ (j − c) y_j / (Δt Σ (j − c)²) = 6 (2 S₁ − (n−1) S₀) / (Δt n (n² − 1)),
//! S₀ = Σ y_j,  S₁ = Σ j y_j.
//! ```
//!
//! S₀ and S₁ are kept as running sums over a ring buffer, O(1) per sample: sliding the
//! window drops y₀ and renumbers j → j − 1, so S₁ ← S₁ − (S₀ − y₀) + (N−1) y_new and
//! S₀ ← S₀ − y₀ + y_new. The sums are double-double (see `dd.rs`) and (N−1)·y is an exact
//! product, so there is no drift, and the numerator 2 S₁ − (n−1) S₀, whose terms cancel
//! when the samples ride on a large offset, is formed before the one rounding to f64: the
//! slope is within a few ulps of the exact least-squares slope of the f64 samples, however
//! long the run.
//!
//! Cross-test: `np.polyfit(dt*np.arange(n), y[k-n+1:k+1], 1)[0]` (a window-local time axis:
//! the slope does not depend on the time origin, and polyfit is better conditioned
//! without a large offset in t).

use crate::dd::Dd;

/// Sliding-window least-squares slope with O(1) updates.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqSlope {
    /// Sample interval Δt \[s\].
    dt: f64,
    /// Ring buffer of the last `len` samples, N long; `buf[head]` is the oldest once full
    /// (`head` is 0 while filling).
    buf: Vec<f64>,
    head: usize,
    len: usize,
    s0: Dd,
    s1: Dd,
}

impl LsqSlope {
    /// An empty window of `n` ≥ 2 samples spaced `dt` \[s\]; n ≤ [`crate::params::MAX_WINDOW_SAMPLES`].
    pub fn new(n: usize, dt: f64) -> Self {
        assert!((2..=crate::params::MAX_WINDOW_SAMPLES as usize).contains(&n));
        Self::from_raw(n, dt, vec![0.0; n], 0, 0, Dd::ZERO, Dd::ZERO).expect("an empty window")
    }

    /// Window length N \[samples\].
    pub fn window(&self) -> usize {
        self.buf.len()
    }

    /// The window holds N samples.
    pub fn is_full(&self) -> bool {
        self.len == self.buf.len()
    }

    /// Adds the newest sample `y`, dropping the oldest once the window is full.
    #[inline]
    pub fn push(&mut self, y: f64) {
        let n = self.buf.len();
        if self.len < n {
            // Filling (head = 0): y gets index j = len.
            self.s1 = self.s1.add(Dd::small_int_times(self.len as u64, y));
            self.s0 = self.s0.add_f64(y);
            self.buf[self.len] = y;
            self.len += 1;
        } else {
            let old = self.buf[self.head];
            self.s1 = self
                .s1
                .add(self.s0.neg())
                .add_f64(old)
                .add(Dd::small_int_times(n as u64 - 1, y));
            self.s0 = self.s0.add_f64(-old).add_f64(y);
            self.buf[self.head] = y;
            self.head += 1;
            if self.head == n {
                self.head = 0;
            }
        }
    }

    /// The least-squares slope \[units of y per second\] through the samples held, or `None`
    /// with fewer than 2 (a line needs two points).
    #[inline]
    pub fn slope(&self) -> Option<f64> {
        if self.len < 2 {
            return None;
        }
        let n = self.len as u64;
        let num = self
            .s1
            .add(self.s1)
            .add(self.s0.scale_small_int(n - 1).neg())
            .value();
        // k = n (n² − 1) / 6 = 2 Σ (j − c)²: an exact integer (n ≤ 100000, and (n−1) n (n+1)
        // is divisible by 6), and num = 2 Σ (j − c) y_j, so slope = num / (k Δt).
        let k = (n * (n * n - 1) / 6) as f64;
        Some(num / (k * self.dt))
    }

    /// The raw state (ring buffer, head, len, S₀ and S₁ as hi/lo pairs), for serialisation.
    pub(crate) fn raw(&self) -> (&[f64], usize, usize, Dd, Dd) {
        (&self.buf, self.head, self.len, self.s0, self.s1)
    }

    /// Restores a raw state written by [`LsqSlope::raw`] into a window of `n` samples;
    /// `None` if it is inconsistent (or n is outside 2..=[`crate::params::MAX_WINDOW_SAMPLES`]).
    pub(crate) fn from_raw(
        n: usize,
        dt: f64,
        buf: Vec<f64>,
        head: usize,
        len: usize,
        s0: Dd,
        s1: Dd,
    ) -> Option<Self> {
        let ok = (2..=crate::params::MAX_WINDOW_SAMPLES as usize).contains(&n)
            && buf.len() == n
            && head < n
            && len <= n
            && (len == n || head == 0);
        ok.then_some(LsqSlope {
            dt,
            buf,
            head,
            len,
            s0,
            s1,
        })
    }
}

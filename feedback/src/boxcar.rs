//! The box filter (moving average) on the true ρ̇ for the perfect-sensing strategy (paper
//! section IV.A: "a 10-µs box filter is applied to ρ̇ in order to remove some oscillations
//! caused by x motion"). O(1) per sample over a ring buffer; the running sum is
//! double-double so it does not drift (see `dd.rs`).

use crate::dd::Dd;

/// Moving average of the last M samples, the current one included.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxFilter {
    buf: Vec<f64>,
    head: usize,
    len: usize,
    sum: Dd,
}

impl BoxFilter {
    /// An empty filter of `m` ≥ 1 samples.
    pub fn new(m: usize) -> Self {
        assert!(m >= 1);
        BoxFilter {
            buf: vec![0.0; m],
            head: 0,
            len: 0,
            sum: Dd::ZERO,
        }
    }

    /// Adds a sample and returns the mean of the samples held (fewer than M until full).
    #[inline]
    pub fn push(&mut self, x: f64) -> f64 {
        let m = self.buf.len();
        if self.len < m {
            self.buf[self.len] = x;
            self.len += 1;
        } else {
            self.sum = self.sum.add_f64(-self.buf[self.head]);
            self.buf[self.head] = x;
            self.head += 1;
            if self.head == m {
                self.head = 0;
            }
        }
        self.sum = self.sum.add_f64(x);
        self.mean()
    }

    /// The mean of the samples held (0 when empty).
    pub fn mean(&self) -> f64 {
        if self.len == 0 {
            0.0
        } else {
            self.sum.value() / self.len as f64
        }
    }

    /// The filter holds M samples.
    pub fn is_full(&self) -> bool {
        self.len == self.buf.len()
    }

    /// The raw state, for serialisation.
    pub(crate) fn raw(&self) -> (&[f64], usize, usize, Dd) {
        (&self.buf, self.head, self.len, self.sum)
    }

    /// Restores a raw state written by [`BoxFilter::raw`]; `None` if inconsistent.
    pub(crate) fn from_raw(buf: Vec<f64>, head: usize, len: usize, sum: Dd) -> Option<Self> {
        let m = buf.len();
        let ok = m >= 1 && head < m && len <= m && (len == m || head == 0);
        ok.then_some(BoxFilter {
            buf,
            head,
            len,
            sum,
        })
    }
}

//! Double-double ("f64 + f64") accumulators for the running sums of the sliding windows.
//!
//! Why: a running sum that adds the newest sample and subtracts the oldest one drifts like
//! a random walk of rounding errors (≈ √n · ε · |sum| after n updates), and the least-squares
//! numerator `2 Σ j·y − (N−1) Σ y` then cancels catastrophically when the samples sit on a
//! large offset (ρ ≈ 8 µm moving by nm). Keeping each sum as an unevaluated pair hi + lo
//! with error-free transformations makes every update exact to ≈ 2⁻¹⁰⁵ |sum|, so after
//! 10⁹ updates the accumulated drift is still ≈ 10⁻²³ relative: the sums are, for every
//! practical purpose, the exact sums of the samples in the window. Each update stays O(1).

/// An unevaluated sum `hi + lo` with |lo| ≤ ulp(hi)/2.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Dd {
    pub hi: f64,
    pub lo: f64,
}

/// Knuth's TwoSum: `s + e == a + b` exactly.
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

/// Veltkamp's split: `hi + lo == a` exactly, each with at most 26 significant bits, so a
/// product of either with an integer below 2²⁶ is exact.
#[inline]
fn split(a: f64) -> (f64, f64) {
    const FACTOR: f64 = 134_217_729.0; // 2^27 + 1
    let c = FACTOR * a;
    let hi = c - (c - a);
    (hi, a - hi)
}

impl Dd {
    pub const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };

    /// The nearest f64 to the pair.
    #[inline]
    pub fn value(self) -> f64 {
        self.hi + self.lo
    }

    /// `self + b`, b an f64.
    #[inline]
    pub fn add_f64(self, b: f64) -> Dd {
        let (s, e) = two_sum(self.hi, b);
        Dd::renormalise(s, e + self.lo)
    }

    /// `self + b`, both double-double.
    #[inline]
    pub fn add(self, b: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, b.hi);
        let (t, f) = two_sum(self.lo, b.lo);
        let (s, e) = two_sum(s, e + t);
        Dd::renormalise(s, e + f)
    }

    /// `-self`.
    #[inline]
    pub fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }

    /// `m · y` exactly as a pair, for an integer m < 2²⁶ (both halves of the split of y
    /// times m are exact products; only their final sum is rounded into the pair).
    #[inline]
    pub fn small_int_times(m: u64, y: f64) -> Dd {
        debug_assert!(m < (1 << 26));
        let m = m as f64;
        let (hi, lo) = split(y);
        let (s, e) = two_sum(m * hi, m * lo);
        Dd { hi: s, lo: e }
    }

    /// `m · self` for an integer m < 2²⁶; exact in hi, one rounding of ≈ 2⁻¹⁰⁶ in lo.
    #[inline]
    pub fn scale_small_int(self, m: u64) -> Dd {
        Dd::small_int_times(m, self.hi).add_f64(m as f64 * self.lo)
    }

    /// TwoSum rather than the cheaper FastTwoSum: after a cancellation of the high parts
    /// |e| may exceed |s|, where FastTwoSum is not exact.
    #[inline]
    fn renormalise(s: f64, e: f64) -> Dd {
        let (hi, lo) = two_sum(s, e);
        Dd { hi, lo }
    }
}

//! Linear interpolation in tables whose rows hold (value, increment to the next row)
//! pairs, at many places at once: for every i and every pair q,
//!
//! ```text
//! out[q][i] = row[2q] + fraction[i] · row[2q + 1],   row = table[index[i]]
//! ```
//!
//! # Why a crate of its own
//!
//! A loop over such lookups does not vectorise by itself: the compiler's cost model for
//! x86-64 declines gathers, and rightly so on the processors measured (an AVX-512 or AVX2
//! gather of a row's values took longer than the scalar loads). What is faster is to load
//! each row whole and transpose eight rows into columns in registers (an `f32` row of
//! eight values is one 256-bit load, half of it 128 bits; with `f64` rows the same scheme
//! four rows at a time took about half the scalar loop's time, and an AVX-512 version,
//! eight rows at a time, was slower than it). That takes explicit intrinsics, hence
//! `unsafe`, kept here behind one safe function so that the callers keep
//! `forbid(unsafe_code)`.
//!
//! Tables of `f32` ([`Element`]) take the AVX2 path where the processor has it; tables of
//! `f64` the scalar path (no caller reads an `f64` table in a hot loop any more).

//! # Same bits everywhere
//!
//! Each output is one multiplication and one addition, rounded as written (no fused
//! multiply–add), on every path: the AVX2 path gives the scalar path's bits.
//!
//! # Indices
//!
//! An index past the table's end reads its last row (clamped, not checked): the loads
//! stay inside the table whatever the caller passes.

use std::ops::{Add, Mul};

/// A table's element type: `f32` (with a vector path) or `f64` (sealed).
pub trait Element: Copy + Add<Output = Self> + Mul<Output = Self> + private::Sealed {
    /// The vector path of [`lerp`] where the processor has one (the arguments checked),
    /// else the scalar path.
    #[doc(hidden)]
    fn lerp_checked<const W: usize, const Q: usize>(
        table: &[[Self; W]],
        index: &[u32],
        fraction: &[Self],
        out: [&mut [Self]; Q],
    );
}

mod private {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

impl Element for f64 {
    fn lerp_checked<const W: usize, const Q: usize>(
        table: &[[f64; W]],
        index: &[u32],
        fraction: &[f64],
        out: [&mut [f64]; Q],
    ) {
        scalar(table, index, fraction, out, 0);
    }
}

impl Element for f32 {
    fn lerp_checked<const W: usize, const Q: usize>(
        table: &[[f32; W]],
        index: &[u32],
        fraction: &[f32],
        out: [&mut [f32]; Q],
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2.
            return unsafe { avx2_f32::lerp(table, index, fraction, out) };
        }
        scalar(table, index, fraction, out, 0);
    }
}

/// For every i and q < `Q`: `out[q][i] = t[2q] + fraction[i] * t[2q + 1]` with
/// `t = table[min(index[i], table.len() − 1)]`.
///
/// # Panics
/// If the table is empty, 2·`Q` > `W`, or `index`, `fraction` and the outputs differ in
/// length.
pub fn lerp<T: Element, const W: usize, const Q: usize>(
    table: &[[T; W]],
    index: &[u32],
    fraction: &[T],
    out: [&mut [T]; Q],
) {
    const { assert!(2 * Q <= W, "each output needs a (value, increment) pair") };
    assert!(!table.is_empty(), "lerp in an empty table");
    let n = index.len();
    assert!(
        fraction.len() == n && out.iter().all(|o| o.len() == n),
        "lerp: {n} indices, {} fractions, outputs of {:?}",
        fraction.len(),
        out.each_ref().map(|o| o.len())
    );
    T::lerp_checked(table, index, fraction, out);
}

/// The scalar path from element `from` on (also the vector paths' remainder).
#[inline(always)]
fn scalar<T: Element, const W: usize, const Q: usize>(
    table: &[[T; W]],
    index: &[u32],
    fraction: &[T],
    out: [&mut [T]; Q],
    from: usize,
) {
    let last = table.len() - 1;
    for (q, o) in out.into_iter().enumerate() {
        for i in from..index.len() {
            let row = &table[(index[i] as usize).min(last)];
            o[i] = row[2 * q] + fraction[i] * row[2 * q + 1];
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2_f32 {
    use std::arch::x86_64::*;

    /// [`super::lerp`] of `f32` tables eight elements at a time: rows of 8 values with 2
    /// or 4 pairs (each half row a 128-bit load) and rows of one pair (a 64-bit load),
    /// transposed in registers; other shapes, and the remainder, by the scalar path.
    ///
    /// Safe to call where AVX2 is enabled; `index`, `fraction` and every output of one
    /// length and the table not empty, as [`super::lerp`] checks (or it panics).
    #[target_feature(enable = "avx2")]
    pub(super) fn lerp<const W: usize, const Q: usize>(
        table: &[[f32; W]],
        index: &[u32],
        fraction: &[f32],
        out: [&mut [f32]; Q],
    ) {
        let n = index.len();
        let whole = n - n % 8;
        let last = table.len() - 1;
        match (W, Q) {
            (8, 2) | (8, 4) => {
                for k in (0..whole).step_by(8) {
                    // One bounds check for the eight, not one each.
                    let at: &[u32; 8] = index[k..k + 8].try_into().expect("eight");
                    let rows: [&[f32; W]; 8] =
                        std::array::from_fn(|j| &table[(at[j] as usize).min(last)]);
                    let f = load_eight(&fraction[k..k + 8]);
                    // Values 0–3 of each row, then (with four pairs) 4–7.
                    for half in 0..Q / 2 {
                        let from = 4 * half;
                        let [v0, d0, v1, d1] = transpose([
                            halves(rows[0], rows[4], from),
                            halves(rows[1], rows[5], from),
                            halves(rows[2], rows[6], from),
                            halves(rows[3], rows[7], from),
                        ]);
                        store(&mut out[2 * half][k..k + 8], v0, d0, f);
                        store(&mut out[2 * half + 1][k..k + 8], v1, d1, f);
                    }
                }
            }
            (2, 1) => {
                for k in (0..whole).step_by(8) {
                    let at: &[u32; 8] = index[k..k + 8].try_into().expect("eight");
                    let p: [i64; 8] =
                        std::array::from_fn(|j| pair(&table[(at[j] as usize).min(last)]));
                    // [v₀ d₀ v₁ d₁ | v₄ d₄ v₅ d₅] and [v₂ d₂ v₃ d₃ | v₆ d₆ v₇ d₇].
                    let a = _mm256_castsi256_ps(_mm256_set_epi64x(p[5], p[4], p[1], p[0]));
                    let b = _mm256_castsi256_ps(_mm256_set_epi64x(p[7], p[6], p[3], p[2]));
                    // Even elements of each 128 bits: the values, in order; odd: increments.
                    let v = _mm256_shuffle_ps::<0b10_00_10_00>(a, b);
                    let d = _mm256_shuffle_ps::<0b11_01_11_01>(a, b);
                    store(&mut out[0][k..k + 8], v, d, load_eight(&fraction[k..k + 8]));
                }
            }
            _ => return super::scalar(table, index, fraction, out, 0),
        }
        super::scalar(table, index, fraction, out, whole);
    }

    /// Values from..from + 4 of rows `a` and `b`, in the low and the high 128 bits.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn halves<const W: usize>(a: &[f32; W], b: &[f32; W], from: usize) -> __m256 {
        assert!(from + 4 <= W);
        // SAFETY: values from..from + 4 of each row are inside it.
        unsafe {
            _mm256_set_m128(
                _mm_loadu_ps(b.as_ptr().add(from)),
                _mm_loadu_ps(a.as_ptr().add(from)),
            )
        }
    }

    /// A row of two values as the 64 bits of one load.
    #[inline(always)]
    fn pair<const W: usize>(row: &[f32; W]) -> i64 {
        assert!(W >= 2);
        // SAFETY: the row holds two f32, 8 bytes; an unaligned read.
        unsafe { std::ptr::read_unaligned(row.as_ptr().cast::<i64>()) }
    }

    /// Rows r₀…r₃ (low 128 bits) and r₄…r₇ (high 128 bits) of four values each into the
    /// columns (r₀[j] … r₇[j]), j = 0…3.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn transpose([r0, r1, r2, r3]: [__m256; 4]) -> [__m256; 4] {
        // (r₀[0] r₁[0] r₀[1] r₁[1]), (r₀[2] r₁[2] r₀[3] r₁[3]), the same of r₂, r₃.
        let (a, b) = (_mm256_unpacklo_ps(r0, r1), _mm256_unpackhi_ps(r0, r1));
        let (c, d) = (_mm256_unpacklo_ps(r2, r3), _mm256_unpackhi_ps(r2, r3));
        [
            _mm256_shuffle_ps::<0b01_00_01_00>(a, c),
            _mm256_shuffle_ps::<0b11_10_11_10>(a, c),
            _mm256_shuffle_ps::<0b01_00_01_00>(b, d),
            _mm256_shuffle_ps::<0b11_10_11_10>(b, d),
        ]
    }

    /// `out` (eight values) = v + f·d, the multiplication and the addition rounded apart.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn store(out: &mut [f32], v: __m256, d: __m256, f: __m256) {
        assert_eq!(out.len(), 8);
        // SAFETY: eight values.
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), _mm256_add_ps(v, _mm256_mul_ps(f, d))) }
    }

    /// Eight values from a slice of eight.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn load_eight(v: &[f32]) -> __m256 {
        assert_eq!(v.len(), 8);
        // SAFETY: eight values.
        unsafe { _mm256_loadu_ps(v.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// What the tests need of an element type beyond [`Element`].
    trait Testable: Element + std::fmt::Debug {
        const NAN: Self;
        fn bits(self) -> u64;
        /// A value of some magnitude and sign from 64 random bits.
        fn random(s: u64) -> Self;
        fn of(x: f64) -> Self;
    }

    impl Testable for f64 {
        const NAN: f64 = f64::NAN;
        fn bits(self) -> u64 {
            self.to_bits()
        }
        fn random(s: u64) -> f64 {
            f64::from_bits((s >> 2) | 0x3000_0000_0000_0000) * if s & 1 == 1 { -1.0 } else { 1.0 }
        }
        fn of(x: f64) -> f64 {
            x
        }
    }

    impl Testable for f32 {
        const NAN: f32 = f32::NAN;
        fn bits(self) -> u64 {
            u64::from(self.to_bits())
        }
        fn random(s: u64) -> f32 {
            f32::from_bits(((s >> 34) as u32) | 0x3000_0000) * if s & 1 == 1 { -1.0 } else { 1.0 }
        }
        fn of(x: f64) -> f32 {
            x as f32
        }
    }

    /// The definition, written out.
    fn reference<T: Testable, const W: usize, const Q: usize>(
        table: &[[T; W]],
        index: &[u32],
        fraction: &[T],
    ) -> Vec<Vec<T>> {
        let last = table.len() - 1;
        (0..Q)
            .map(|q| {
                index
                    .iter()
                    .zip(fraction)
                    .map(|(&i, &f)| {
                        let row = table[(i as usize).min(last)];
                        row[2 * q] + f * row[2 * q + 1]
                    })
                    .collect()
            })
            .collect()
    }

    /// Every path this processor has, and the dispatch, against the definition.
    fn check<T: Testable, const W: usize, const Q: usize>(
        table: &[[T; W]],
        index: &[u32],
        fraction: &[T],
        vector: Option<Path<T, W, Q>>,
    ) {
        let mut paths: Vec<(&str, Path<T, W, Q>)> = vec![
            ("dispatch", lerp::<T, W, Q>),
            ("scalar", |t, i, f, o| scalar(t, i, f, o, 0)),
        ];
        paths.extend(vector.map(|v| ("vector", v)));
        let want = reference::<T, W, Q>(table, index, fraction);
        for (name, path) in paths {
            let mut out: [Vec<T>; Q] = std::array::from_fn(|_| vec![T::NAN; index.len()]);
            path(table, index, fraction, out.each_mut().map(|o| &mut o[..]));
            for q in 0..Q {
                for i in 0..index.len() {
                    assert_eq!(out[q][i].bits(), want[q][i].bits(), "{name}: q {q}, i {i}");
                }
            }
        }
    }

    type Path<T, const W: usize, const Q: usize> = fn(&[[T; W]], &[u32], &[T], [&mut [T]; Q]);

    /// The AVX2 path of f32 tables, where the processor has it.
    fn avx2_f32<const W: usize, const Q: usize>() -> Option<Path<f32, W, Q>> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2.
            return Some(|t, i, f, o| unsafe { avx2_f32::lerp(t, i, f, o) });
        }
        None
    }

    fn rows<T: Testable, const W: usize>(n: usize, seed: u64) -> Vec<[T; W]> {
        // Values of every magnitude and sign, so that a wrong column or rounding shows.
        let mut s = seed | 1;
        (0..n)
            .map(|_| {
                std::array::from_fn(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    T::random(s)
                })
            })
            .collect()
    }

    proptest! {
        #[test]
        fn every_shape_gives_the_definitions_bits(
            len in 1usize..40,
            index in proptest::collection::vec(0u32..48, 0..37),
            seed in any::<u64>(),
        ) {
            let fraction: Vec<f64> = index.iter().map(|&i| (i as f64 * 0.618).fract()).collect();
            check::<f64, 8, 2>(&rows(len, seed), &index, &fraction, None);
            check::<f64, 8, 4>(&rows(len, seed), &index, &fraction, None);
            check::<f64, 2, 1>(&rows(len, seed), &index, &fraction, None);
            // Shapes without a vector path.
            check::<f64, 8, 3>(&rows(len, seed), &index, &fraction, None);
            check::<f64, 4, 2>(&rows(len, seed), &index, &fraction, None);
            let fraction: Vec<f32> = fraction.iter().map(|&f| f32::of(f)).collect();
            check::<f32, 8, 2>(&rows(len, seed), &index, &fraction, avx2_f32());
            check::<f32, 8, 4>(&rows(len, seed), &index, &fraction, avx2_f32());
            check::<f32, 2, 1>(&rows(len, seed), &index, &fraction, avx2_f32());
            check::<f32, 8, 3>(&rows(len, seed), &index, &fraction, avx2_f32());
            check::<f32, 4, 2>(&rows(len, seed), &index, &fraction, avx2_f32());
        }
    }

    #[test]
    fn indices_past_the_end_read_the_last_row() {
        let table = [[1.0, 2.0], [3.0, 4.0]];
        let mut out = [0.0; 5];
        lerp(&table, &[0, 1, 2, u32::MAX, 7], &[0.5; 5], [&mut out]);
        assert_eq!(out, [2.0, 5.0, 5.0, 5.0, 5.0]);
    }

    #[test]
    #[should_panic(expected = "3 indices, 2 fractions")]
    fn lengths_must_agree() {
        let mut out = [0.0; 3];
        lerp(&[[1.0, 2.0]], &[0, 0, 0], &[0.0, 0.0], [&mut out]);
    }
}

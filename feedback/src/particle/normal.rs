//! Standard normal draws for the filter's process noise and its regularisation: the
//! inverse normal CDF tabulated on 4096 equal bins of probability and interpolated
//! linearly, so a draw is one 32-bit uniform and one table lookup, with no branch and no
//! rejection (the loop over particles vectorises; a ziggurat draw per particle cost the
//! filter more than its likelihood).
//!
//! The distribution is symmetric (mean 0 to rounding), scaled to variance 1, and bounded
//! at ±3.99 σ: its outer bins carry the Gaussian tail's probability (1/4096 each) with
//! the tail's conditional mean. For a velocity kick whose variance is what the model's
//! diffusion accumulates, the variance is what matters; the tail beyond 3.99 σ (one
//! Gaussian draw in 15 000) is a truncation of the filter's own process noise, not of the
//! plant's physics.

use super::streams::{self, Streams};
use std::sync::OnceLock;

/// log₂ of the number of bins: the top bits of a 32-bit uniform pick the bin.
const BITS: u32 = 12;
const BINS: usize = 1 << BITS;
/// The remaining bits place the draw inside its bin.
const FRACTION_BITS: u32 = 32 - BITS;

/// Φ⁻¹(p), the standard normal quantile, by bisection on Φ(x) = erfc(−x/√2)/2 (to the
/// last bit: a one-off for the table).
fn quantile(p: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "quantile({p}) is outside (0, 1)");
    if p > 0.5 {
        return -quantile(1.0 - p);
    }
    let cdf = |x: f64| 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2);
    let (mut lo, mut hi) = (-40.0f64, 0.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The table: per bin its lower node and the increment to its upper node, scaled so the
/// distribution's variance is 1 (computed in f64, each rounded once to the filter's f32).
fn table() -> &'static [[f32; 2]; BINS] {
    static T: OnceLock<Box<[[f32; 2]; BINS]>> = OnceLock::new();
    T.get_or_init(|| {
        // Nodes z_j = Φ⁻¹(j / BINS) inside; antisymmetric by construction.
        let mut z = vec![0.0; BINS + 1];
        for j in 1..BINS / 2 {
            z[j] = quantile(j as f64 / BINS as f64);
            z[BINS - j] = -z[j];
        }
        // The outer node: the last bin's mean, (z_{N−1} + z_N)/2, is the tail's
        // conditional mean E[Z | Z > z_{N−1}] = φ(z_{N−1}) · BINS.
        let inner = z[BINS - 1];
        let tail_mean =
            (-0.5 * inner * inner).exp() / (2.0 * std::f64::consts::PI).sqrt() * BINS as f64;
        z[BINS] = 2.0 * tail_mean - inner;
        z[0] = -z[BINS];
        // E[(a + f(b − a))²] over f uniform on [0, 1] is (a² + ab + b²)/3, per bin.
        let variance = z
            .windows(2)
            .map(|w| (w[0] * w[0] + w[0] * w[1] + w[1] * w[1]) / 3.0)
            .sum::<f64>()
            / BINS as f64;
        let scale = variance.sqrt().recip();
        let rows: Vec<[f32; 2]> = z
            .windows(2)
            .map(|w| [(w[0] * scale) as f32, ((w[1] - w[0]) * scale) as f32])
            .collect();
        rows.try_into().expect("BINS rows")
    })
}

/// The bin of a 32-bit uniform `u` (its top bits) and the place in it (the rest, offset
/// by half a step, so that u and !u give opposite draws).
#[inline(always)]
fn bin(u: u32) -> (u32, f32) {
    // Through i32 (exact: FRACTION_BITS < 24, the bits of an f32), whose conversion has a
    // vector instruction.
    let f = (((u & ((1 << FRACTION_BITS) - 1)) as i32) as f32 + 0.5)
        * (1.0 / (1u64 << FRACTION_BITS) as f32);
    (u >> FRACTION_BITS, f)
}

/// The draw of one 32-bit uniform `u`.
#[cfg(test)]
fn draw(tab: &[[f32; 2]; BINS], u: u32) -> f32 {
    let (i, f) = bin(u);
    let [v, d] = tab[i as usize];
    v + f * d
}

/// Working space of [`fill`].
#[derive(Debug, Clone, Default)]
pub(super) struct Draws {
    raw: Vec<u64>,
    bin: Vec<u32>,
    fraction: Vec<f32>,
}

/// Fills `out` with standard normal draws from `rng` (two per 64-bit output).
pub(super) fn fill(rng: &mut Streams, space: &mut Draws, out: &mut [f32]) {
    let n = out.len();
    space.raw.resize(n.div_ceil(2), 0);
    streams::fill(rng, &mut space.raw);
    space.bin.resize(n, 0);
    space.fraction.resize(n, 0.0);
    bins_of(&space.raw, &mut space.bin, &mut space.fraction);
    lerp_rows::lerp(&table()[..], &space.bin, &space.fraction, [out]);
}

vectorised! {
/// The bins and places of the 32-bit halves of `raw`, as many as `bins` holds: the low
/// halves of all of `raw` first, then the high halves.
fn bins_of(raw: &[u64], bins: &mut [u32], fractions: &mut [f32]) {
    let (n, m) = (bins.len(), raw.len());
    assert!(n <= 2 * m && fractions.len() == n);
    let (low_bins, high_bins) = bins.split_at_mut(m.min(n));
    let (low_fractions, high_fractions) = fractions.split_at_mut(m.min(n));
    for j in 0..low_bins.len() {
        (low_bins[j], low_fractions[j]) = bin(raw[j] as u32);
    }
    for j in 0..high_bins.len() {
        (high_bins[j], high_fractions[j]) = bin((raw[j] >> 32) as u32);
    }
}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quantile_is_scipys() {
        // scipy.stats.norm.ppf.
        for (p, want) in [
            (0.975, 1.959_963_984_540_054),
            (0.001, -3.090_232_306_167_813_5),
            (0.5, 0.0),
            (1.0 / 4096.0, -3.487_104_104_114_431),
        ] {
            assert!((quantile(p) - want).abs() < 1e-12, "{p}: {}", quantile(p));
        }
    }

    #[test]
    fn draws_have_mean_0_variance_1_and_the_normal_cdf() {
        let mut rng = Streams::seed_from_u64(7);
        let (mut space, mut out) = (Draws::default(), vec![0.0; 1 << 22]);
        fill(&mut rng, &mut space, &mut out);
        let out: Vec<f64> = out.into_iter().map(f64::from).collect();
        let n = out.len() as f64;
        let mean = out.iter().sum::<f64>() / n;
        let var = out.iter().map(|x| x * x).sum::<f64>() / n - mean * mean;
        // Standard errors: 1/√n = 4.9e-4 for the mean, √(2/n) = 6.9e-4 for the variance.
        assert!(mean.abs() < 2.5e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 3.5e-3, "variance {var}");
        // Φ(−1), Φ(0), Φ(1.96) (scipy.stats.norm.cdf); standard error ≤ 2.5e-4.
        for (x, want) in [
            (-1.0, 0.158_655_253_931_457_05),
            (0.0, 0.5),
            (1.96, 0.975_002_104_851_780_1),
        ] {
            let below = out.iter().filter(|&&v| v < x).count() as f64 / n;
            assert!(
                (below - want).abs() < 1.5e-3,
                "P(Z < {x}) = {below} vs {want}"
            );
        }
        // Bounded, and symmetric: u and !u give opposite draws (to rounding).
        let tab = table();
        let bound = f64::from(tab[BINS - 1][0] + tab[BINS - 1][1]);
        assert!((bound - 3.99).abs() < 0.01, "{bound}");
        assert!(out.iter().all(|v| v.abs() <= bound));
        for u in [0u32, 1, 12345, 1 << 31, u32::MAX] {
            // To the f32 rounding of nodes up to 4 in size.
            assert!((draw(tab, u) + draw(tab, !u)).abs() < 1e-6, "{u}");
        }
        // The table's own variance is 1 to the rounding of its entries.
        let v: f64 = tab
            .iter()
            .map(|&[a, d]| {
                let (a, d) = (f64::from(a), f64::from(d));
                (a * a + a * (a + d) + (a + d) * (a + d)) / 3.0
            })
            .sum::<f64>()
            / BINS as f64;
        assert!((v - 1.0).abs() < 1e-6, "{v}");
    }
}

//! The paper's statistics over a set of drops.

/// Mean and its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimate {
    /// The mean.
    pub mean: f64,
    /// Its standard error (sample standard deviation / √n).
    pub standard_error: f64,
    /// Number of values.
    pub n: usize,
}

/// Mean ± standard error of `values` (NaN mean for none).
pub fn estimate(values: &[f64]) -> Estimate {
    let n = values.len();
    if n == 0 {
        return Estimate {
            mean: f64::NAN,
            standard_error: f64::NAN,
            n,
        };
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        f64::NAN
    };
    Estimate {
        mean,
        standard_error: (var / n as f64).sqrt(),
        n,
    }
}

/// Maximum-likelihood lifetime of an exponential distribution of dwell times, some of
/// them censored (cut off while still trapped): τ = (total observed time) / (losses), with
/// the standard error τ/√losses.
pub fn lifetime(dwells: &[(f64, bool)]) -> Estimate {
    let total: f64 = dwells.iter().map(|d| d.0).sum();
    let losses = dwells.iter().filter(|d| !d.1).count();
    let tau = total / losses as f64;
    Estimate {
        mean: tau,
        standard_error: tau / (losses as f64).sqrt(),
        n: dwells.len(),
    }
}

/// Kaplan–Meier survival of `dwells` ((time, censored) each; a censored one is still
/// there at its time) as the corners of its step curve from (0, 1): at each time, in
/// order, the value before and after it. A loss lowers the curve by 1/(those still at
/// risk); a censored one only leaves the risk set.
pub fn kaplan_meier(dwells: &[(f64, bool)]) -> Vec<(f64, f64)> {
    let mut d = dwells.to_vec();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut points = vec![(0.0, 1.0)];
    let (mut s, mut at_risk) = (1.0f64, d.len() as f64);
    for (t, censored) in d {
        points.push((t, s));
        if !censored {
            s *= 1.0 - 1.0 / at_risk;
        }
        at_risk -= 1.0;
        points.push((t, s));
    }
    points
}

/// Binomial fraction k/n with its standard error.
pub fn fraction(k: usize, n: usize) -> Estimate {
    let p = k as f64 / n as f64;
    Estimate {
        mean: p,
        standard_error: (p * (1.0 - p) / n as f64).sqrt(),
        n,
    }
}

/// The Mann–Whitney U test of two independent samples, two-sided, by the normal
/// approximation with the tie correction and the continuity correction (scipy's
/// `mannwhitneyu(a, b, method="asymptotic")`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MannWhitney {
    /// U of the first sample: the pairs (a, b) with a > b, ties counting one half.
    pub u: f64,
    /// The normal deviate of U (positive when `a` tends to be larger).
    pub z: f64,
    /// The two-sided p value.
    pub p: f64,
    /// U / (n_a n_b): the probability that a value of `a` exceeds one of `b`.
    pub effect: f64,
}

/// Mann–Whitney U of `a` against `b` (`None` when either is empty or every value ties).
pub fn mann_whitney(a: &[f64], b: &[f64]) -> Option<MannWhitney> {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut all: Vec<(f64, bool)> = a
        .iter()
        .map(|&x| (x, true))
        .chain(b.iter().map(|&x| (x, false)))
        .collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    let n = all.len();
    // Average ranks over runs of ties; Σ(t³ − t) for the variance.
    let (mut rank_sum_a, mut ties) = (0.0, 0.0);
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && all[j].0 == all[i].0 {
            j += 1;
        }
        let rank = (i + j + 1) as f64 / 2.0; // ranks i+1 ..= j
        rank_sum_a += rank * all[i..j].iter().filter(|v| v.1).count() as f64;
        let t = (j - i) as f64;
        ties += t * t * t - t;
        i = j;
    }
    let u = rank_sum_a - na * (na + 1.0) / 2.0;
    let mean = na * nb / 2.0;
    let nf = n as f64;
    let var = na * nb / 12.0 * ((nf + 1.0) - ties / (nf * (nf - 1.0)));
    if var <= 0.0 || !var.is_finite() {
        return None;
    }
    let d = u - mean;
    // The continuity correction moves |U − mean| half a unit towards 0, never past it.
    let z = (d.abs() - 0.5).max(0.0) * d.signum() / var.sqrt();
    Some(MannWhitney {
        u,
        z,
        p: libm::erfc(z.abs() / std::f64::consts::SQRT_2).min(1.0),
        effect: u / (na * nb),
    })
}

/// A percentile bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Interval {
    pub estimate: f64,
    pub lo: f64,
    pub hi: f64,
}

/// The 95 % percentile bootstrap interval of mean(a) − mean(b): `resamples` resamplings
/// of each sample with replacement, from a xoshiro256++ stream seeded with `seed` (the
/// same inputs give the same interval).
pub fn bootstrap_mean_difference(
    a: &[f64],
    b: &[f64],
    resamples: usize,
    seed: u64,
) -> Option<Interval> {
    use rand::{Rng, SeedableRng};
    if a.is_empty() || b.is_empty() || resamples == 0 {
        return None;
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut resample = |v: &[f64]| {
        (0..v.len())
            .map(|_| v[rng.gen_range(0..v.len())])
            .sum::<f64>()
            / v.len() as f64
    };
    let mut d: Vec<f64> = (0..resamples).map(|_| resample(a) - resample(b)).collect();
    d.sort_by(f64::total_cmp);
    let at = |q: f64| d[((q * resamples as f64) as usize).min(resamples - 1)];
    Some(Interval {
        estimate: mean(a) - mean(b),
        lo: at(0.025),
        hi: at(0.975),
    })
}

/// The median of `values` (NaN for none).
pub fn median(values: &[f64]) -> f64 {
    quantile(values, 0.5)
}

/// The `q` quantile of `values` by linear interpolation between order statistics
/// (numpy's default); NaN for none.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let h = q * (v.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < v.len() {
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kaplan_meier_by_hand() {
        // Four atoms: lost at 1 and 3, still there at 2 (censored) and lost at 4. S falls
        // to 3/4 at 1; the censored one leaves 2 at risk, so S = 3/4 · 1/2 at 3, then 0.
        let km = kaplan_meier(&[(3.0, false), (1.0, false), (4.0, false), (2.0, true)]);
        assert_eq!(
            km,
            [
                (0.0, 1.0),
                (1.0, 1.0),
                (1.0, 0.75),
                (2.0, 0.75),
                (2.0, 0.75),
                (3.0, 0.75),
                (3.0, 0.375),
                (4.0, 0.375),
                (4.0, 0.0)
            ]
        );
        assert_eq!(kaplan_meier(&[]), [(0.0, 1.0)]);
    }

    #[test]
    fn mann_whitney_by_hand() {
        // a = {1, 2, 4}, b = {3, 5}: pairs a > b: (4 > 3) = 1, so U = 1 of 6.
        let r = mann_whitney(&[1.0, 2.0, 4.0], &[3.0, 5.0]).unwrap();
        assert_eq!(r.u, 1.0);
        // mean 3, var = 3·2/12·6 = 3; z = (1 − 3 + 0.5)/√3.
        assert!((r.z - (-1.5 / 3f64.sqrt())).abs() < 1e-15, "{r:?}");
        // p = erfc(|z|/√2) = 2(1 − Φ(0.866)) = 0.38648…
        assert!((r.p - 0.386_476).abs() < 1e-5, "{r:?}");
        // Ties: a = {1, 2, 2}, b = {2, 3}: U = 0·… + 1.5 + 1.5·… by pairs: a1=1 beats none;
        // a2 = a3 = 2 tie with b1 = 2 (½ each): U = 1.
        let t = mann_whitney(&[1.0, 2.0, 2.0], &[2.0, 3.0]).unwrap();
        assert_eq!(t.u, 1.0);
        // Σ(t³ − t) = 24 for the triple 2: var = 6/12·(6 − 24/20) = 2.4.
        assert!((t.z - (-1.5 / 2.4f64.sqrt())).abs() < 1e-15, "{t:?}");
        // |U − mean| below ½: the corrected deviate is 0 and p = 1, as scipy gives.
        let c = mann_whitney(&[1.0, 4.0], &[2.0, 3.0]).unwrap();
        assert_eq!((c.u, c.z, c.p), (2.0, 0.0, 1.0));
        let c = mann_whitney(&[1.0, 2.0, 6.0], &[3.0, 4.0, 5.0]).unwrap();
        // 6 beats 3, 4 and 5: U = 3, mean 4.5, |d| = 1.5 corrected to 1; var = 9/12·7.
        assert_eq!(c.u, 3.0);
        assert!((c.z - (-1.0 / 5.25f64.sqrt())).abs() < 1e-15, "{c:?}");
        assert!((c.p - 0.662_520_583_540_057).abs() < 1e-12, "{c:?}"); // scipy
        assert!(mann_whitney(&[1.0], &[]).is_none());
        assert!(mann_whitney(&[1.0, 1.0], &[1.0]).is_none(), "all tied");
        // Separated samples: a tiny p, effect 1.
        let a: Vec<f64> = (0..50).map(|i| 100.0 + i as f64).collect();
        let b: Vec<f64> = (0..50).map(f64::from).collect();
        let s = mann_whitney(&a, &b).unwrap();
        assert_eq!(s.effect, 1.0);
        assert!(s.p < 1e-15 && s.z > 8.0, "{s:?}");
    }

    #[test]
    fn bootstrap_covers_the_difference_and_is_reproducible() {
        let a: Vec<f64> = (0..400)
            .map(|i| 2.0 + ((i * 37) % 100) as f64 / 100.0)
            .collect();
        let b: Vec<f64> = (0..300).map(|i| ((i * 53) % 100) as f64 / 100.0).collect();
        let r = bootstrap_mean_difference(&a, &b, 4000, 9).unwrap();
        assert!((r.estimate - 2.0).abs() < 0.02, "{r:?}");
        assert!(r.lo < r.estimate && r.estimate < r.hi, "{r:?}");
        // The standard error of the difference is √(σa²/na + σb²/nb) ≈ 0.022 for uniform
        // [0, 1) values: the interval is about ±1.96 of it.
        let se = (1.0 / 12.0 / 400.0 + 1.0 / 12.0 / 300.0f64).sqrt();
        assert!(
            ((r.hi - r.lo) / (2.0 * 1.96 * se) - 1.0).abs() < 0.15,
            "{r:?}"
        );
        assert_eq!(bootstrap_mean_difference(&a, &b, 4000, 9), Some(r));
        assert!(bootstrap_mean_difference(&a, &[], 10, 1).is_none());
    }

    #[test]
    fn quantiles_as_numpy() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(median(&v), 2.5);
        assert_eq!(quantile(&v, 0.25), 1.75);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn exponential_lifetime_recovers_tau_with_censoring() {
        // Deterministic exponential quantiles, cut off at 2τ.
        let tau = 3.0;
        let n = 20000;
        let dwells: Vec<(f64, bool)> = (0..n)
            .map(|i| {
                let u = (i as f64 + 0.5) / n as f64;
                let t = -tau * (1.0 - u).ln();
                (t.min(2.0 * tau), t > 2.0 * tau)
            })
            .collect();
        let est = lifetime(&dwells);
        assert!((est.mean - tau).abs() < 3.0 * est.standard_error, "{est:?}");
    }

    #[test]
    fn estimate_of_constant_values() {
        let e = estimate(&[2.0, 2.0, 2.0]);
        assert_eq!((e.mean, e.standard_error, e.n), (2.0, 0.0, 3));
        assert!(estimate(&[]).mean.is_nan());
        let f = fraction(27, 100);
        assert!(
            (f.mean - 0.27).abs() < 1e-15
                && (f.standard_error - (0.27f64 * 0.73 / 100.0).sqrt()).abs() < 1e-15
        );
    }
}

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

/// Binomial fraction k/n with its standard error.
pub fn fraction(k: usize, n: usize) -> Estimate {
    let p = k as f64 / n as f64;
    Estimate {
        mean: p,
        standard_error: (p * (1.0 - p) / n as f64).sqrt(),
        n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

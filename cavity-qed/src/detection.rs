//! Heterodyne detection with shot noise (the paper, sections IV and VI).
//!
//! The current integrated over one information sample of length Δt is
//! I = √(2κη) ā + (ξ₁ + iξ₂)/√(2Δt), with ā the field amplitude averaged over the sample
//! and ξ standard normal; the detected transmission in photon units is
//! T = (|I|² − 1/Δt)/(2κη), an unbiased estimate of |ā|² with variance
//! T/(κηΔt) + 1/(2κηΔt)² (signal-dependent, as the paper describes).

use num_complex::Complex64 as C64;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// One detected sample T \[photons\] of the mean amplitude `a_mean` over `dt` \[s\], with
/// cavity decay rate `kappa` \[rad/s\] and overall detection efficiency `eta`.
pub fn heterodyne_sample(a_mean: C64, kappa: f64, eta: f64, dt: f64, rng: &mut impl Rng) -> f64 {
    let scale = (2.0 * kappa * eta).sqrt();
    let x1: f64 = StandardNormal.sample(rng);
    let x2: f64 = StandardNormal.sample(rng);
    let noise = C64::new(x1, x2) / (2.0 * dt).sqrt();
    let current = a_mean * scale + noise;
    (current.norm_sqr() - 1.0 / dt) / (scale * scale)
}

/// The variance of [`heterodyne_sample`] for a true transmission `t` = |ā|².
pub fn heterodyne_variance(t: f64, kappa: f64, eta: f64, dt: f64) -> f64 {
    t / (kappa * eta * dt) + 1.0 / (2.0 * kappa * eta * dt).powi(2)
}

/// Position sensitivity \[m/√Hz\] (one-sided spectral density of the ρ estimate from one
/// sample) at a point where the transmission is `t` with slope `dt_drho` \[photons/m\]:
/// √(2 Var(T) Δt) / |dT/dρ|.
pub fn position_sensitivity(t: f64, dt_drho: f64, kappa: f64, eta: f64, dt: f64) -> f64 {
    (2.0 * heterodyne_variance(t, kappa, eta, dt) * dt).sqrt() / dt_drho.abs()
}

/// The efficiency η at which [`position_sensitivity`] equals `target` \[m/√Hz\]: the root
/// of Var(T) = a/η + b/η² with a = T/(κΔt), b = 1/(2κΔt)².
pub fn efficiency_for_sensitivity(t: f64, dt_drho: f64, kappa: f64, dt: f64, target: f64) -> f64 {
    let var = (target * dt_drho).powi(2) / (2.0 * dt);
    let a = t / (kappa * dt);
    let b = 1.0 / (2.0 * kappa * dt).powi(2);
    // b x² + a x − var = 0 for x = 1/η > 0.
    let x = (-a + (a * a + 4.0 * b * var).sqrt()) / (2.0 * b);
    1.0 / x
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn detected_transmission_is_unbiased_with_the_stated_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (kappa, eta, dt) = (2.0 * std::f64::consts::PI * 14.2e6, 0.05, 1e-6);
        let a = C64::new(-0.2, -0.25);
        let n = 200_000;
        let samples: Vec<f64> = (0..n)
            .map(|_| heterodyne_sample(a, kappa, eta, dt, &mut rng))
            .collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let expected_var = heterodyne_variance(a.norm_sqr(), kappa, eta, dt);
        let se_mean = (expected_var / n as f64).sqrt();
        assert!(
            (mean - a.norm_sqr()).abs() < 4.0 * se_mean,
            "mean {mean} vs {}",
            a.norm_sqr()
        );
        // The variance of a sample variance is ~ (μ4 − σ⁴)/n; 5 % is > 10 standard errors here.
        assert!(
            (var / expected_var - 1.0).abs() < 0.05,
            "var {var} vs {expected_var}"
        );
    }

    #[test]
    fn efficiency_inverts_sensitivity() {
        let (kappa, dt) = (2.0 * std::f64::consts::PI * 14.2e6, 1e-6);
        let eta = efficiency_for_sensitivity(0.08, 2.0e4, kappa, dt, 20e-9);
        let back = position_sensitivity(0.08, 2.0e4, kappa, eta, dt);
        assert!((back / 20e-9 - 1.0).abs() < 1e-12);
    }
}

/// The detection-efficiency calibration: where on the side of the mode the position
/// sensitivity is quoted, and the η that gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EfficiencyCalibration {
    /// Distance from the axis where |dT/dρ| is largest on the outer branch \[m\].
    pub rho: f64,
    /// Transmission there \[photons\].
    pub transmission: f64,
    /// |dT/dρ| there \[photons/m\].
    pub slope: f64,
    /// The efficiency η that gives the target sensitivity there (> 1 when the target is
    /// below [`EfficiencyCalibration::best_sensitivity`]: unreachable).
    pub efficiency: f64,
    /// The sensitivity at η = 1 there \[m/√Hz\], the best any detector reaches (infinite
    /// without a signal, e.g. at zero drive).
    pub best_sensitivity: f64,
}

/// Calibrates η so that the position sensitivity on the side of the mode (where the
/// transmission falls fastest with ρ, at an antinode) is `target` \[m/√Hz\] for samples
/// of length `dt` \[s\] at `drive`. The paper quotes ≈ 20 nm/√Hz (section VI).
pub fn calibrate_efficiency(
    table: &crate::CoefficientTable,
    p: &crate::Parameters,
    dt: f64,
    target: f64,
) -> EfficiencyCalibration {
    let map = crate::antinode_map(&crate::Mode::new(p), table, 3.0 * p.waist, 30001);
    let peak = map
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.transmission.total_cmp(&b.1.transmission))
        .map_or(0, |(i, _)| i);
    let (mut best, mut at) = (0.0, peak);
    for i in peak.max(1)..map.len() - 1 {
        let slope =
            (map[i + 1].transmission - map[i - 1].transmission) / (map[i + 1].rho - map[i - 1].rho);
        if slope.abs() > best {
            (best, at) = (slope.abs(), i);
        }
    }
    let t = map[at].transmission;
    EfficiencyCalibration {
        rho: map[at].rho,
        transmission: t,
        slope: best,
        efficiency: efficiency_for_sensitivity(t, best, p.kappa, dt, target),
        best_sensitivity: position_sensitivity(t, best, p.kappa, 1.0, dt),
    }
}

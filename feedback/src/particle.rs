//! The particle filter of the `model_based` strategy (`estimator_particles` > 0): the
//! same model as the EKF of [`crate::estimator`] (the 2D motion at an antinode in the
//! model's own potential, its momentum diffusion as process noise), but the posterior is
//! a cloud of weighted particles instead of one Gaussian, and each sample is weighed by
//! the detector's exact likelihood instead of a linearised Gaussian one.
//!
//! # Why
//!
//! T(ρ) peaks at ρ_peak ≈ 5 µm, and a trapped atom spends much of its time inside the
//! peak: after a passage through it, or near the axis, the posterior has two branches
//! (inside and outside the peak, with the same T and dT/dt). The EKF keeps one of them and
//! is wrong, by several of its σ, in ≈ 6 % of synthetic runs at any instant. Particles keep
//! both until the dynamics (the period and turning points differ) tell them apart.
//!
//! # The likelihood
//!
//! The detector (`cavity_qed::detection`) integrates the heterodyne current over Δt,
//! I = √(2κη) ā + (ξ₁ + iξ₂)/√(2Δt), and reports t = (|I|² − 1/Δt)/(2κη). So
//! w = |I|² is a noncentral χ² with two degrees of freedom: noncentrality a² = 2κηT and
//! variance s² = 1/(2Δt) per quadrature, whose density gives, up to a term in t alone,
//!
//! ```text
//! ln p(t | T) = −2kT + ln I₀(x),   x = √(8k(2kt + 1)) · √T,   k = κηΔt.
//! ```
//!
//! At the paper's κ and η = 0.3, k = 27, so one sample of T ≈ 0.1 has x ≈ 12: far from
//! Gaussian in its tails (the EKF clips innovations beyond 10 σ for that reason; here
//! there is nothing to clip).
//!
//! # Per sample, and every four
//!
//! Per particle per sample: one kick–drift step, then one lookup on a grid uniform in
//! s = ρ² (no square root on the hot path) that gives both √T at the new position and the
//! next kick's a(ρ)/ρ (one cache line per cell), one lookup of ln I₀, and an exponential
//! for the estimate; ≈ 41 ns in all (10.7 µs for 256 particles, 65× the paper's pipeline
//! in the same bench run). Every [`NOISE_EVERY`] samples the process noise is added (the
//! velocity variance the model's diffusion accumulates over those samples, two normal
//! draws per particle), and the cloud is resampled (systematic) if its effective size
//! fell below half, after which |ℓ| is regularised (Liu & West's kernel shrinkage): the
//! angular momentum changes only by slow diffusion, and resampling alone collapsed it.

use crate::estimator::{interp, Estimate, LevelModel, RadialEkf, RadialModel};
use crate::params::Level;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// Samples between process-noise kicks (and resampling checks). The model's velocity
/// diffusion is ≈ 1.5e-5 (m/s)² per µs at the trap centre, so one kick is ≈ 0.008 m/s,
/// against a posterior spread of ρ̇ of ≈ 0.05 m/s.
pub const NOISE_EVERY: u32 = 4;

/// The prior's spread of the tangential speed \[m/s\], |N(0, this²)|: wider than the EKF's
/// (whose linearisation needs a tight start); particles can only go where the prior and
/// the slow diffusion of ℓ put them.
pub const PRIOR_SD_V_T: f64 = 0.1;

/// Bandwidth h of the regularisation of |ℓ| after a resampling (a fraction of the
/// cloud's spread; the shrinkage of Liu & West, see the module's documentation).
pub const REGULARISE_L: f64 = 0.3;

/// Particles closer to the axis than this \[µm\] are not regularised (ℓ/ρ is ill-defined).
pub const REGULARISE_MIN_RHO: f64 = 0.5;

/// Resample when the effective number of particles falls below this fraction.
pub const RESAMPLE_BELOW: f64 = 0.5;

/// Grid points in s = ρ² per table.
const GRID: usize = 4096;

/// The upper end of the ln I₀ table; beyond it the asymptotic series.
const LN_I0_MAX: f64 = 256.0;
/// Points per unit of x in the ln I₀ table.
const LN_I0_PER_UNIT: f64 = 32.0;

/// One grid cell: a(ρ)/ρ \[1/µs²\] (a′(0) on the axis), √T \[√photons\], and the radial and
/// tangential velocity-diffusion rates \[µm²/µs³\], each value followed by its increment to
/// the next cell: one cache line holds all a particle needs.
type Cell = [f64; 8];

/// One level's tables on a grid uniform in s = ρ² ∈ [0, ρ_max²] (µm and µs units); s
/// beyond the grid is clamped to its last cell.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelGrid {
    /// 1 / (grid step in s) \[1/µm²\].
    inv_ds: f64,
    /// The largest √T on the grid.
    sqrt_t_max: f64,
    cells: Box<[Cell; GRID]>,
}

impl LevelGrid {
    /// The tables of `m` resampled on a grid uniform in ρ².
    pub fn new(m: &LevelModel) -> Self {
        let s_max = m.rho_max() * m.rho_max();
        let ds = s_max / (GRID - 1) as f64;
        // The EKF's interpolation of the same tables, a(ρ)/ρ with its rule on the axis.
        let value = |j: usize| {
            let rho = (j.min(GRID - 1) as f64 * ds).sqrt();
            let on_rho = |y: &[f64]| interp(y, rho / m.step).0;
            [
                RadialEkf::accel(m, rho).1,
                on_rho(&m.transmission).max(0.0).sqrt(),
                on_rho(&m.radial_diffusion),
                on_rho(&m.tangential_diffusion),
            ]
        };
        let cells: Vec<Cell> = (0..GRID)
            .map(|j| {
                let (v, next) = (value(j), value(j + 1));
                std::array::from_fn(|q| {
                    if q % 2 == 0 {
                        v[q / 2]
                    } else {
                        next[q / 2] - v[q / 2]
                    }
                })
            })
            .collect();
        LevelGrid {
            inv_ds: 1.0 / ds,
            sqrt_t_max: cells.iter().fold(0.0, |a, c| a.max(c[2])),
            cells: cells.try_into().expect("GRID cells"),
        }
    }

    /// The largest T on the grid \[photons\].
    pub fn transmission_max(&self) -> f64 {
        self.sqrt_t_max * self.sqrt_t_max
    }

    /// The cell of s = ρ² \[µm²\] and the fraction of the way to the next.
    #[inline(always)]
    fn at(&self, s: f64) -> (&Cell, f64) {
        let u = s * self.inv_ds;
        let i = (u as usize).min(GRID - 1);
        // Beyond the grid the fraction is clamped too (the last cell's increments are 0).
        (&self.cells[i], (u - i as f64).min(1.0))
    }
}

/// The grids of every level of a [`RadialModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grids {
    levels: [Option<LevelGrid>; 4],
}

impl Grids {
    /// The grids of `model`'s levels.
    pub fn new(model: &RadialModel) -> Self {
        Grids {
            levels: std::array::from_fn(|i| model.levels[i].as_ref().map(LevelGrid::new)),
        }
    }

    /// `level`'s grid.
    pub fn get(&self, level: Level) -> Option<&LevelGrid> {
        self.levels[level.index()].as_ref()
    }
}

/// ln I₀(x) − x on [0, [`LN_I0_MAX`]]: each value with its increment to the next.
fn ln_i0_table() -> &'static [[f64; 2]] {
    static T: OnceLock<Vec<[f64; 2]>> = OnceLock::new();
    T.get_or_init(|| {
        let n = (LN_I0_MAX * LN_I0_PER_UNIT) as usize;
        let v = |j: usize| ln_i0_minus_x(j as f64 / LN_I0_PER_UNIT);
        (0..=n).map(|j| [v(j), v(j + 1) - v(j)]).collect()
    })
}

/// ln I₀(x) − x for x ≥ 0: the power series up to x = 50 (its largest term ≈ e^x / √x, no
/// overflow), the asymptotic series beyond (its first omitted term < 1e-12 there).
pub fn ln_i0_minus_x(x: f64) -> f64 {
    if x <= 50.0 {
        let q = x * x / 4.0;
        let (mut term, mut sum, mut j) = (1.0f64, 1.0f64, 1.0f64);
        while term > 1e-17 * sum {
            term *= q / (j * j);
            sum += term;
            j += 1.0;
        }
        sum.ln() - x
    } else {
        let r = 1.0 / (8.0 * x);
        // I₀(x) ≈ e^x / √(2πx) · Σ_j ((2j − 1)!!)² r^j / j!.
        let series = 1.0
            + r * (1.0
                + r * (4.5 + r * (37.5 + r * (459.375 + r * (7441.875 + r * 150_077.812_5)))));
        series.ln() - 0.5 * (2.0 * std::f64::consts::PI * x).ln()
    }
}

/// c = √(8k(2kt + 1)) of a detected sample `t` \[photons\] with k = κηΔt, so that
/// x = c√T in [`ln_likelihood`]. w = |I|² ≥ 0 makes 2kt + 1 ≥ 0 for a real detector; a
/// value below is taken as w = 0.
#[inline(always)]
fn likelihood_scale(t: f64, k: f64) -> f64 {
    (8.0 * k * (2.0 * k * t + 1.0).max(0.0)).sqrt()
}

/// ln p(t | T) of one detected sample `t` at true transmission `transmission` \[photons\],
/// k = κηΔt, up to a term in t alone (the module's documentation): what the filter's
/// weights use, here with ln I₀ computed rather than from the table.
pub fn ln_likelihood(t: f64, transmission: f64, k: f64) -> f64 {
    let st = transmission.max(0.0).sqrt();
    let x = likelihood_scale(t, k) * st;
    -2.0 * k * st * st + x + ln_i0_minus_x(x)
}

/// ln I₀(x) − x from the table (x ≥ 0).
#[inline(always)]
fn ln_i0_minus_x_fast(tab: &[[f64; 2]], x: f64) -> f64 {
    let u = x * LN_I0_PER_UNIT;
    let i = u as usize;
    match tab.get(i) {
        Some(&[v, d]) => v + (u - i as f64) * d,
        None => ln_i0_minus_x(x),
    }
}

/// Weighted sums over the cloud for its [`Estimate`] (µm, µs units inside).
#[derive(Default)]
struct Moments {
    w: f64,
    rho: f64,
    rho_dot: f64,
    rho_dot_sq: f64,
    l: f64,
    rho_ddot: f64,
}

impl Moments {
    /// One particle (y, z, v_y, v_z) with s = ρ² and a = a(ρ)/ρ, of weight `w`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add(&mut self, w: f64, y: f64, z: f64, vy: f64, vz: f64, s: f64, a: f64) {
        let rho = s.sqrt().max(1e-9);
        let rd = (y * vy + z * vz) / rho;
        let l = y * vz - z * vy;
        self.w += w;
        self.rho += w * rho;
        self.rho_dot += w * rd;
        self.rho_dot_sq += w * rd * rd;
        self.l += w * l.abs();
        // ρ̈ = a(ρ) + ℓ²/ρ³ = (a/ρ)·ρ + ℓ²/ρ³.
        self.rho_ddot += w * (a * rho + l * l / (rho * s.max(1e-18)));
    }

    /// The estimate, SI units.
    fn estimate(&self) -> Estimate {
        let rho_dot = self.rho_dot / self.w;
        Estimate {
            rho: self.rho / self.w * 1e-6,
            rho_dot,
            rho_dot_sd: (self.rho_dot_sq / self.w - rho_dot * rho_dot)
                .max(0.0)
                .sqrt(),
            angular_momentum: self.l / self.w * 1e-6,
            rho_ddot: self.rho_ddot / self.w * 1e6,
        }
    }
}

/// e^x for the weights, −700 ≤ x ≤ 709 (0 below): 2ⁿ·e^r with n = round(x/ln 2) and
/// |r| ≤ ln 2 / 2, e^r by its Taylor polynomial of degree 7 (relative error < 1e-8, against
/// the 1e-6 the weights need). The rounding and 2ⁿ are bit operations on x/ln 2 + 1.5·2⁵²
/// (baseline x86-64 has no rounding instruction, and `as` casts saturate); measured faster
/// than `f64::exp`, which the filter spent a quarter of its time in.
#[inline(always)]
pub fn exp_weight(x: f64) -> f64 {
    if x < -700.0 {
        return 0.0;
    }
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * std::f64::consts::LOG2_E + SHIFT;
    let n = shifted - SHIFT;
    // The low bits of `shifted` are n in two's complement.
    let n_int = shifted.to_bits().wrapping_sub(SHIFT.to_bits()) as i64;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    p * f64::from_bits(((n_int + 1023) as u64) << 52)
}

/// Working space: not part of the state, so every two compare equal.
#[derive(Debug, Clone, Default)]
struct Scratch(Vec<f64>);

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The cloud: particles (y, z, v_y, v_z) \[µm, µm/µs\] in the transverse plane, their
/// log-weights, and the filter's own random stream (process noise, resampling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cloud {
    /// y \[µm\].
    pub y: Vec<f64>,
    /// z \[µm\].
    pub z: Vec<f64>,
    /// v_y \[µm/µs\].
    pub vy: Vec<f64>,
    /// v_z \[µm/µs\].
    pub vz: Vec<f64>,
    /// a(ρ)/ρ at each particle's position under [`Cloud::accel_level`] \[1/µs²\]: the
    /// next kick's, looked up with the transmission.
    pub accel: Vec<f64>,
    /// The level `accel` was looked up under (none before the first sample).
    pub accel_level: Option<Level>,
    /// Log-weights, up to a common constant (the largest is 0 after each sample).
    pub log_w: Vec<f64>,
    /// Samples since the last process-noise kick.
    pub since_noise: u32,
    /// The filter's random stream.
    pub rng: Xoshiro256PlusPlus,
    /// Working space of [`Cloud::step`] (not state).
    #[serde(skip)]
    scratch: Scratch,
}

impl Cloud {
    /// `n` particles from the prior of [`crate::estimator`] for ρ and ρ̇, the tangential speed
    /// from [`PRIOR_SD_V_T`], each placed on +y
    /// (the model is symmetric under rotations about the axis), seeded with `seed`.
    pub fn prior(n: usize, seed: u64) -> Self {
        use crate::estimator::{PRIOR_RHO, PRIOR_RHO_DOT, PRIOR_SD_RHO, PRIOR_SD_RHO_DOT};
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut c = Cloud {
            y: Vec::with_capacity(n),
            z: vec![0.0; n],
            vy: Vec::with_capacity(n),
            vz: Vec::with_capacity(n),
            accel: vec![0.0; n],
            accel_level: None,
            log_w: vec![0.0; n],
            since_noise: 0,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            scratch: Scratch::default(),
        };
        for _ in 0..n {
            let g = |rng: &mut Xoshiro256PlusPlus| rng.sample::<f64, _>(StandardNormal);
            c.y.push((PRIOR_RHO + PRIOR_SD_RHO * g(&mut rng)).abs().max(0.05));
            c.vy.push(PRIOR_RHO_DOT + PRIOR_SD_RHO_DOT * g(&mut rng));
            c.vz.push((PRIOR_SD_V_T * g(&mut rng)).abs());
        }
        c.rng = rng;
        c
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Whether the cloud has no particles.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Whether the cloud is usable: ≥ 1 particle, all arrays of one length, every value
    /// finite, the largest log-weight 0 (as every step leaves it).
    pub fn is_valid(&self) -> bool {
        let n = self.y.len();
        let arrays = [
            &self.y,
            &self.z,
            &self.vy,
            &self.vz,
            &self.accel,
            &self.log_w,
        ];
        n > 0
            && arrays.iter().all(|v| v.len() == n)
            && arrays.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && self.log_w.iter().all(|&w| w <= 0.0)
            && self.log_w.contains(&0.0)
            && self.since_noise < NOISE_EVERY
    }

    /// One sample: every particle moves `dt_us` \[µs\] under `level` (grid `g`, the level
    /// in force during the sample) and is weighed by the likelihood of the detected `t`
    /// \[photons\], with `k` = κηΔt; every [`NOISE_EVERY`] samples the process noise
    /// (scaled by `process_noise`) and, if needed, a resampling. Returns the estimate.
    pub fn step(
        &mut self,
        g: &LevelGrid,
        level: Level,
        dt_us: f64,
        k: f64,
        process_noise: f64,
        t: f64,
    ) -> Estimate {
        if self.accel_level != Some(level) {
            // The first sample, or the drive switched: the kick is the new level's.
            for i in 0..self.len() {
                let (cell, f) = g.at(self.y[i] * self.y[i] + self.z[i] * self.z[i]);
                self.accel[i] = cell[0] + f * cell[1];
            }
            self.accel_level = Some(level);
        }
        let ln_i0 = ln_i0_table();
        let h = dt_us;
        // ln p(t | T) = −2kT + x + (ln I₀(x) − x), x = c√T (see `ln_likelihood`).
        let c = likelihood_scale(t, k);
        let two_k = 2.0 * k;
        let n = self.len();
        let st = &mut self.scratch.0;
        st.resize(n, 0.0);
        // Three passes, each a short chain the processor can overlap across particles
        // (one pass with all of it measured 1.4× slower).
        {
            // 1. Kick (a(ρ)/ρ at the position the last sample reached), drift, and look up
            //    √T and the next kick's a(ρ)/ρ at the new position.
            let (ys, zs, vys, vzs, acc) = (
                &mut self.y[..n],
                &mut self.z[..n],
                &mut self.vy[..n],
                &mut self.vz[..n],
                &mut self.accel[..n],
            );
            let st = &mut st[..n];
            for i in 0..n {
                let a = acc[i];
                let vy = vys[i] + h * a * ys[i];
                let vz = vzs[i] + h * a * zs[i];
                let y = ys[i] + h * vy;
                let z = zs[i] + h * vz;
                let (cell, f) = g.at(y * y + z * z);
                st[i] = cell[2] + f * cell[3];
                acc[i] = cell[0] + f * cell[1];
                (ys[i], zs[i], vys[i], vzs[i]) = (y, z, vy, vz);
            }
        }
        // 2. The likelihood of t.
        let mut best = f64::NEG_INFINITY;
        for (lw, &st) in self.log_w[..n].iter_mut().zip(&st[..n]) {
            let x = c * st;
            *lw += -two_k * st * st + x + ln_i0_minus_x_fast(ln_i0, x);
            best = if *lw > best { *lw } else { best };
        }
        // 3. Normalise (the largest log-weight 0) and take the estimate.
        for lw in &mut self.log_w[..n] {
            *lw -= best;
        }
        let e = self.estimate();
        self.since_noise += 1;
        if self.since_noise == NOISE_EVERY {
            self.since_noise = 0;
            self.resample_if_needed();
            self.kick(g, NOISE_EVERY as f64 * dt_us * process_noise);
        }
        e
    }

    /// The weighted means of ρ, ρ̇, |ℓ| and ρ̈ with the spread of ρ̇, SI units.
    pub fn estimate(&self) -> Estimate {
        let mut m = Moments::default();
        let n = self.len();
        let (ys, zs, vys, vzs, acc, lws) = (
            &self.y[..n],
            &self.z[..n],
            &self.vy[..n],
            &self.vz[..n],
            &self.accel[..n],
            &self.log_w[..n],
        );
        for i in 0..n {
            let (y, z) = (ys[i], zs[i]);
            m.add(
                exp_weight(lws[i]),
                y,
                z,
                vys[i],
                vzs[i],
                y * y + z * z,
                acc[i],
            );
        }
        // The largest weight is exp(0) = 1 in a valid cloud, so the sum is ≥ 1.
        m.estimate()
    }

    /// Systematic resampling when the effective number of particles is below
    /// [`RESAMPLE_BELOW`] of the cloud's.
    fn resample_if_needed(&mut self) {
        let n = self.len();
        let (sum, sum_sq) = self
            .log_w
            .iter()
            .map(|&w| exp_weight(w))
            .fold((0.0, 0.0), |(s, q), w| (s + w, q + w * w));
        if sum * sum >= RESAMPLE_BELOW * n as f64 * sum_sq {
            return;
        }
        let step = sum / n as f64;
        let mut next = self.rng.gen::<f64>() * step;
        let mut acc = 0.0;
        let mut pick = Vec::with_capacity(n);
        for (j, lw) in self.log_w.iter().enumerate() {
            acc += exp_weight(*lw);
            while next < acc && pick.len() < n {
                pick.push(j);
                next += step;
            }
        }
        // Rounding can leave the last slot(s): fill with the last particle.
        while pick.len() < n {
            pick.push(n - 1);
        }
        let mut old = vec![0.0; n];
        for v in [
            &mut self.y,
            &mut self.z,
            &mut self.vy,
            &mut self.vz,
            &mut self.accel,
        ] {
            old.copy_from_slice(v);
            for (dst, &src) in v.iter_mut().zip(&pick) {
                *dst = old[src];
            }
        }
        self.log_w.iter_mut().for_each(|w| *w = 0.0);
        self.regularise_angular_momentum();
    }

    /// After a resampling, the kernel shrinkage of Liu & West on |ℓ| (the angular momentum
    /// changes only by the slow tangential diffusion, so resampling alone would collapse it
    /// onto a few values): |ℓ|ᵢ → a|ℓ|ᵢ + (1 − a)·mean + h·sd·ε with a = √(1 − h²), which
    /// keeps the cloud's mean and variance of |ℓ|. The sign of ℓ and ρ, ρ̇ are kept;
    /// particles within [`REGULARISE_MIN_RHO`] of the axis are left alone.
    fn regularise_angular_momentum(&mut self) {
        let n = self.len() as f64;
        let l: Vec<f64> = (0..self.len())
            .map(|i| self.y[i] * self.vz[i] - self.z[i] * self.vy[i])
            .collect();
        let (sum, sum_sq) = l
            .iter()
            .map(|li| li.abs())
            .fold((0.0, 0.0), |(s, q), m| (s + m, q + m * m));
        let mean = sum / n;
        let sd = (sum_sq / n - mean * mean).max(0.0).sqrt();
        let h = REGULARISE_L;
        let a = (1.0 - h * h).sqrt();
        for (i, &li) in l.iter().enumerate() {
            let (y, z) = (self.y[i], self.z[i]);
            let rho = (y * y + z * z).sqrt();
            let eps: f64 = self.rng.sample(StandardNormal);
            if rho < REGULARISE_MIN_RHO {
                continue;
            }
            let m = li.abs();
            let target = (a * m + (1.0 - a) * mean + h * sd * eps).abs();
            // v_t = ℓ/ρ along t̂ = (−z, y)/ρ.
            let dvt = (target - m) * li.signum() / rho;
            self.vy[i] -= dvt * z / rho;
            self.vz[i] += dvt * y / rho;
        }
    }

    /// The process noise of `span_us` \[µs\] (already scaled): a velocity kick of variance
    /// span·2D_ρρ/m² along r̂ and span·2D_tt/m² across it, at each particle's ρ.
    fn kick(&mut self, g: &LevelGrid, span_us: f64) {
        if span_us == 0.0 {
            return;
        }
        for i in 0..self.len() {
            let (y, z) = (self.y[i], self.z[i]);
            let s = y * y + z * z;
            let (cell, f) = g.at(s);
            let rho = s.sqrt();
            let (ey, ez) = if rho > 0.0 {
                (y / rho, z / rho)
            } else {
                (1.0, 0.0)
            };
            let kr = (span_us * (cell[4] + f * cell[5])).sqrt()
                * self.rng.sample::<f64, _>(StandardNormal);
            let kt = (span_us * (cell[6] + f * cell[7])).sqrt()
                * self.rng.sample::<f64, _>(StandardNormal);
            self.vy[i] += kr * ey - kt * ez;
            self.vz[i] += kr * ez + kt * ey;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_likelihood_is_scipys_noncentral_chi2() {
        // scipy.stats.ncx2.logpdf(w, 2, 4kT₁) − ncx2.logpdf(w, 2, 4kT₂) with
        // w = 2(2kt + 1), k = 26.77: the detector's |I|² in units of its noise.
        let k = 26.77;
        for (t, t1, t2, want) in [
            (0.1, 0.1, 0.05, 0.561_379_389_520_832_6),
            (0.0, 0.02, 0.18, 5.040_354_329_499_65),
            (0.3, 0.15, 0.08, 2.407_132_902_607_634),
            (-0.01, 0.09, 0.01, -2.938_783_450_731_749_6),
        ] {
            let got = ln_likelihood(t, t1, k) - ln_likelihood(t, t2, k);
            assert!((got - want).abs() < 1e-9, "t = {t}: {got} vs {want}");
            // The hot loop's form, ln I₀ from the table.
            let c = likelihood_scale(t, k);
            let fast = |tt: f64| {
                let x = c * tt.sqrt();
                -2.0 * k * tt + x + ln_i0_minus_x_fast(ln_i0_table(), x)
            };
            assert!((fast(t1) - fast(t2) - want).abs() < 1e-4, "t = {t}");
        }
    }

    #[test]
    fn exp_weight_is_exp_to_1e_8() {
        for j in 0..=40_000 {
            let x = -700.0 + j as f64 * 0.035;
            let (got, want) = (exp_weight(x), x.exp());
            assert!(
                (got - want).abs() <= 1e-8 * want,
                "{x}: {got:e} vs {want:e}"
            );
        }
        assert_eq!(exp_weight(0.0), 1.0);
        assert_eq!(exp_weight(-800.0), 0.0);
    }

    #[test]
    fn ln_i0_matches_scipy_on_both_sides_of_the_series_switch() {
        // numpy.log(scipy.special.i0e(x)) = ln I₀(x) − x.
        for (x, want) in [
            (1.0, -0.764_085_641_492_821_3),
            (10.0, -2.057_027_916_881_304_4),
            (30.0, -2.615_298_566_828_064),
            (31.0, -2.631_832_537_633_586_7),
            (50.0, -2.872_424_498_128_195_7),
            (51.0, -2.882_375_833_509_921),
            (100.0, -3.220_267_310_057_416_4),
        ] {
            assert!(
                (ln_i0_minus_x(x) - want).abs() < 1e-10,
                "{x}: {}",
                ln_i0_minus_x(x)
            );
        }
        let tab = ln_i0_table();
        for x in [0.0, 0.3, 2.7, 11.1, 47.0, 255.9, 300.0] {
            assert!(
                (ln_i0_minus_x_fast(tab, x) - ln_i0_minus_x(x)).abs() < 2e-4,
                "{x}"
            );
        }
    }
}

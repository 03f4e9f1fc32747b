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
//! next kick's a(ρ)/ρ (half a cache line per cell), one lookup of ln I₀, and an
//! exponential for the estimate. Every [`NOISE_EVERY`] samples the process noise is added
//! (the velocity variance the model's diffusion accumulates over those samples, two
//! normal draws per particle from a table, `particle/normal.rs`, from eight generators
//! side by side, `particle/streams.rs`), then the cloud is resampled (systematic, without
//! a data-dependent branch) if its effective size fell below half, after which |ℓ| is
//! regularised (Liu & West's kernel shrinkage): the angular momentum changes only by
//! slow diffusion, and resampling alone collapsed it.
//!
//! # f32, and its error budget
//!
//! The cloud, the grid's cells, the ln I₀ and normal tables and every pass over them are
//! f32 (tables computed in f64 and rounded once); the inputs (Δt, k, t) are rounded once
//! per sample, and the estimate's sums are folded across lanes in f64. What the rounding
//! (2⁻²⁴ ≈ 6e-8 relative) costs, against what the filter resolves:
//!
//! - Positions ≤ 45 µm (the grid's end): 4e-6 µm a step, ≈ 4e-4 µm as a random walk over
//!   the 30 000 samples of a 30 ms run, against ≈ 4 µm of position information per sample
//!   and a process-noise kick of ≈ 0.008 µm/µs every 4 µs. Velocities ≤ 1 µm/µs: 6e-8.
//! - The grid position u = s/Δs ≤ 4095: a 2.4e-4 cell (Δs ≈ 0.5 µm², so 1.2e-5 µm at
//!   ρ = 5 µm), 2e-7 photons of T on its slope, against σ_T ≈ 0.07 photons a sample.
//! - ln p(t | T) with x = c√T ≤ 256: ≤ 1.5e-5 a sample, against the O(1) differences
//!   between particles that weigh them; e^{log w} to 5e-7 relative (`exp_weight`'s test),
//!   weights below e⁻⁸⁷ of the best are 0.
//! - The estimate: each sum ≤ 1e-6 relative, so σ²(ρ̇) = E[ρ̇²] − E[ρ̇]² to ≤ 1e-6·E[ρ̇²]
//!   ≈ 1e-7 (m/s)², 4e-5 of lim² at the readiness threshold lim = 0.05 m/s.
//!
//! Measured against the f64 filter it replaced (the same model, streams and seeds): the
//! synthetic calibration (`cargo test --release -p feedback --test model_based --
//! --nocapture`) gives the same rms, bias, coverage and NEES within their sampling
//! errors, and the closed-loop dwell is unchanged (`composer ensemble
//! examples/ModelBased2D.mo --drops 2000 --seed 1`: 13.11 ± 0.36 ms against 13.34 ± 0.36
//! ms, paired on the 708 triggered seeds p = 0.62; under the resonance reading 2.76 ±
//! 0.11 against 2.82 ± 0.11 ms, p = 0.57, 656 of 1339 dwells identical; over 2076
//! triggered pairs of three seed ranges −0.44 ± 0.27 ms, p = 0.10), and so is the
//! closed-loop ρ̇ error (rms 0.0811 against 0.0812 m/s, `docs/physics.md`).
//!
//! # Cost
//!
//! Each pass is a loop of one kind over arrays (`particle/kernels.rs`), vectorised for
//! AVX-512 (sixteen particles a register) or AVX2 where the processor has them, with the
//! same bits everywhere; the table reads load whole cells and transpose them in
//! registers (the `lerp-rows` crate: the processor's gathers were slower than scalar
//! loads); the process noise's diffusion rates (their square roots, tabulated) come from
//! the cells the last step of its 4 already read; the grids are built once per model in
//! a process ([`Grids::shared`]). The step at 256 particles against the f64 filter
//! before it, both built from one source and run alternating in one script on a 2-core
//! machine (`cargo run --release -p feedback --example step_best -- 0 256`, the best of
//! 200 batches of 2000 steps, four quiet rounds): 0.73–0.76 µs against 1.10–1.12 µs, the
//! Kalman filter 0.32–0.33 µs; `cargo bench -p feedback --bench controller_step`, four
//! rounds as the machine's load came and went: 0.92 / 0.95 / 1.44 / 1.05 µs against
//! 1.14 / 1.40 / 1.33 / 1.65 µs (the Kalman filter 0.35–0.58 µs); `valgrind
//! --tool=callgrind --toggle-collect=feedback::controller::Controller::step
//! target/release/examples/step_best 256` (AVX2 paths, a count that noise does not move;
//! its total over the 404 096 steps): 15 800 instructions a step against 24 900.

/// Compiles the function inside for AVX-512 and for AVX2 besides the baseline, and calls
/// the best the processor has (`multiversion`): the targets of every pass, in one place.
macro_rules! vectorised {
    ($(#[$meta:meta])* $vis:vis fn $($rest:tt)*) => {
        $(#[$meta])*
        #[multiversion::multiversion(targets(
            "x86_64+avx512f+avx512vl+avx512dq+avx512bw+avx2+fma+avx+sse4.2",
            "x86_64+avx2+fma+avx+sse4.2"
        ))]
        $vis fn $($rest)*
    };
}

mod grid;
mod kernels;
mod likelihood;
mod normal;
mod streams;

pub use grid::{Grids, LevelGrid};
pub use likelihood::{exp_weight, ln_i0_minus_x, ln_likelihood};

use crate::estimator::Estimate;
use crate::params::Level;
use kernels::{Arrays, View};
use rand::{Rng, RngCore, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use streams::Streams;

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

/// Working space of the passes over the cloud (not part of the state).
#[derive(Debug, Default)]
struct Scratch {
    /// √T at each particle's new position.
    sqrt_t: Vec<f32>,
    /// Each particle's weight e^{log_w} (after the sample's normalisation).
    w: Vec<f32>,
    /// Each particle's ℓ (the regularisation's).
    l: Vec<f32>,
    /// Per-particle table positions.
    at: kernels::Lookups,
    /// The square roots of the radial and tangential diffusion rates at each particle
    /// (a noise step's).
    sd_r: Vec<f32>,
    sd_t: Vec<f32>,
    /// Standard normal draws, and their working space.
    normals: Vec<f32>,
    draws: normal::Draws,
    /// The resampling's cumulative weights and picks, and one array being permuted.
    cumulative: Vec<f32>,
    pick: Vec<u32>,
    old: Vec<f32>,
}

/// The cloud: particles (y, z, v_y, v_z) \[µm, µm/µs\] in the transverse plane, their
/// log-weights, and the filter's own random stream (process noise, resampling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cloud {
    /// y \[µm\].
    pub y: Vec<f32>,
    /// z \[µm\].
    pub z: Vec<f32>,
    /// v_y \[µm/µs\].
    pub vy: Vec<f32>,
    /// v_z \[µm/µs\].
    pub vz: Vec<f32>,
    /// a(ρ)/ρ at each particle's position under [`Cloud::accel_level`] \[1/µs²\]: the
    /// next kick's, looked up with the transmission.
    pub accel: Vec<f32>,
    /// The level `accel` was looked up under (none before the first sample).
    pub accel_level: Option<Level>,
    /// Log-weights, up to a common constant (the largest is 0 after each sample).
    pub log_w: Vec<f32>,
    /// Samples since the last process-noise kick.
    pub since_noise: u32,
    /// The filter's random streams.
    pub rng: Streams,
    /// Working space of [`Cloud::step`] (not state).
    #[serde(skip)]
    scratch: Work,
}

/// The working space of [`Cloud::step`], boxed so that taking it out for a step moves a
/// pointer (the cloud's arrays and it are borrowed apart); not state: every two compare
/// equal, and a clone starts without.
#[derive(Debug, Default)]
struct Work(Option<Box<Scratch>>);

impl Clone for Work {
    fn clone(&self) -> Self {
        Work(None)
    }
}

impl PartialEq for Work {
    fn eq(&self, _: &Self) -> bool {
        true
    }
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
            rng: Streams::seed_from_u64(0),
            scratch: Work::default(),
        };
        for _ in 0..n {
            let g = |rng: &mut Xoshiro256PlusPlus| rng.sample::<f64, _>(StandardNormal);
            // Drawn in f64, rounded once.
            c.y.push((PRIOR_RHO + PRIOR_SD_RHO * g(&mut rng)).abs().max(0.05) as f32);
            c.vy.push((PRIOR_RHO_DOT + PRIOR_SD_RHO_DOT * g(&mut rng)) as f32);
            c.vz.push((PRIOR_SD_V_T * g(&mut rng)).abs() as f32);
        }
        c.rng = Streams::seed_from_u64(rng.next_u64());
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

    /// The particle arrays, borrowed for one pass.
    fn arrays(&mut self) -> Arrays<'_> {
        Arrays {
            y: &mut self.y,
            z: &mut self.z,
            vy: &mut self.vy,
            vz: &mut self.vz,
            accel: &mut self.accel,
        }
    }

    /// The particle arrays, read only.
    fn view(&self) -> View<'_> {
        View {
            y: &self.y,
            z: &self.z,
            vy: &self.vy,
            vz: &self.vz,
            accel: &self.accel,
        }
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
        let n = self.len();
        let mut s = self.scratch.0.take().unwrap_or_default();
        s.sqrt_t.resize(n, 0.0);
        s.w.resize(n, 0.0);
        if self.accel_level != Some(level) {
            // The first sample, or the drive switched: the kick is the new level's.
            kernels::look_up_accel(self.arrays(), g);
            self.accel_level = Some(level);
        }
        // 1. Kick, drift, and look up √T and the next kick's a(ρ)/ρ at the new position
        //    (and, before the process noise, its diffusion rates: the same cells).
        let noise_step = self.since_noise + 1 == NOISE_EVERY;
        let diffusion = noise_step.then(|| (resized(&mut s.sd_r, n), resized(&mut s.sd_t, n)));
        kernels::advance(
            self.arrays(),
            g,
            dt_us as f32,
            &mut s.sqrt_t,
            diffusion,
            &mut s.at,
        );
        // 2. The likelihood of t, and the normalisation (the largest log-weight 0).
        kernels::weigh(&mut self.log_w, &s.sqrt_t, t, k, g.sqrt_t_max, &mut s.at);
        // 3. The weights and the estimate.
        let e = kernels::estimate(self.view(), &self.log_w, &mut s.w);
        self.since_noise += 1;
        if self.since_noise == NOISE_EVERY {
            self.since_noise = 0;
            self.kick((NOISE_EVERY as f64 * dt_us * process_noise) as f32, &mut s);
            self.resample_if_needed(&mut s);
        }
        self.scratch.0 = Some(s);
        e
    }

    /// The weighted means of ρ, ρ̇, |ℓ| and ρ̈ with the spread of ρ̇, SI units.
    pub fn estimate(&self) -> Estimate {
        let n = self.len();
        kernels::estimate(self.view(), &self.log_w, &mut vec![0.0; n])
    }

    /// Systematic resampling when the effective number of particles is below
    /// [`RESAMPLE_BELOW`] of the cloud's, from the weights in `s.w` (the last sample's).
    fn resample_if_needed(&mut self, s: &mut Scratch) {
        let n = self.len();
        let (sum, sum_sq) = kernels::sum_and_sum_of_squares(&s.w);
        if sum * sum >= RESAMPLE_BELOW * n as f64 * sum_sq {
            return;
        }
        let u = self.rng.uniform() as f32;
        kernels::systematic_picks(&s.w, u, &mut s.cumulative, &mut s.pick);
        for v in [
            &mut self.y,
            &mut self.z,
            &mut self.vy,
            &mut self.vz,
            &mut self.accel,
        ] {
            s.old.clear();
            s.old.extend(s.pick.iter().map(|&j| v[j as usize]));
            std::mem::swap(v, &mut s.old);
        }
        self.log_w.iter_mut().for_each(|w| *w = 0.0);
        normal::fill(&mut self.rng, &mut s.draws, resized(&mut s.normals, n));
        kernels::regularise_angular_momentum(self.arrays(), &s.normals, &mut s.l);
    }

    /// The process noise of `span_us` \[µs\] (already scaled): a velocity kick of variance
    /// span·2D_ρρ/m² along r̂ and span·2D_tt/m² across it, at each particle's ρ.
    fn kick(&mut self, span_us: f32, s: &mut Scratch) {
        if span_us == 0.0 {
            return;
        }
        let n = self.len();
        normal::fill(&mut self.rng, &mut s.draws, resized(&mut s.normals, 2 * n));
        kernels::kick(self.arrays(), span_us, &s.sd_r, &s.sd_t, &s.normals);
    }
}

/// `v` resized to `n` (new entries 0).
fn resized(v: &mut Vec<f32>, n: usize) -> &mut [f32] {
    v.resize(n, 0.0);
    &mut v[..]
}

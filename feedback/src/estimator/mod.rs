//! The model-based estimator of the `model_based` strategy (issue 13; the paper's sections
//! IV.D and VI ask for it): a filter on the radial motion in the model's own potential,
//! observing the detected transmission itself: an extended Kalman filter, or the particle
//! filter of [`crate::particle`] on the same model.
//!
//! # Model
//!
//! The 2D motion of section IV.E, in the transverse plane at an antinode: the state is
//! (y, z, v_y, v_z) \[µm, µm/µs\] and the dynamics are the model's own central force,
//!
//! ```text
//! r̈ = a(ρ) r/ρ,   a(ρ) = −U′(ρ)/m at the drive level in force,
//! ```
//!
//! the radial equation ρ̈ = a(ρ) + ℓ²/ρ³ (ℓ = L/m) written in Cartesian coordinates, so
//! that an atom passing close to the axis (small ℓ) is no singularity. The model is
//! symmetric under rotations about the axis and under the mirror z → −z, so after every
//! step the frame is rotated to put the mean on +y and mirrored to make the tangential
//! velocity ≥ 0 (exact operations on a Gaussian): the filter estimates ρ, ρ̇ and |ℓ|, not
//! the angle or the sign of ℓ. The mirror matters: at ℓ = 0 exactly ρ depends on ℓ only at
//! second order, and a linearised filter whose mean sat there would never learn ℓ.
//!
//! Process noise is the model's momentum diffusion: white acceleration with the velocity
//! variance rates 2 D_ρρ(ρ)/m² along r̂ (D_ρρ = ħ²(∂ρg)² D̃ + ħ²k²γ⟨σ†σ⟩·3/10) and
//! 2 D_tt/m² across it (the recoil part only: the dipole force is radial). Friction and
//! gravity are not modelled (gravity is < 1 % of the trap's radial force at a waist; the
//! friction changes the energy by a few % per period); [`crate::Params::process_noise`]
//! scales the diffusion.
//!
//! Observation: the detected transmission T_k of the sample, T_k = T_level(ρ) + noise
//! with the heterodyne variance T/(κηΔt) + 1/(2κηΔt)² (`cavity_qed::detection`), at the
//! level in force while it was taken. The drive in force is the known input of both the
//! dynamics and the observation. An innovation beyond [`GATE`] σ is clipped (the
//! heterodyne noise has an exponential tail); one beyond [`REJECT`] σ is an error.
//!
//! # Two filters on this model
//!
//! T(ρ) is not monotonic (it peaks at ρ_peak ≈ 0.36 w0), so the sign of dT/dρ is not
//! known from T alone; neither filter inverts T: both predict ρ with the dynamics and use
//! T for a small correction each µs (σ_T ≈ 0.06–0.1 photons per sample at η = 0.3 against
//! a peak of ≈ 0.18 at exhi). A trapped 2D atom spends much of its time inside ρ_peak.
//!
//! - [`RadialEkf`] (`estimator_particles` = 0): one Gaussian. It can take the wrong branch
//!   after a passage through the peak or the axis. Measured on synthetic trajectories
//!   (tests/model_based.rs): the ρ̇ error is unbiased with an rms of ≈ 0.06 m/s, but
//!   heavy-tailed (≈ 6 % of the runs beyond 3 reported σ, NEES 2–3× its χ² bound;
//!   `estimator_nees_is_within_chi2_bounds` fails and is ignored). A two-hypothesis
//!   version (the EKF and its mirror on the other branch) and an unscented update were
//!   measured and gave nothing (README). Its step is the cheap one (≈ 4× the paper's
//!   pipeline).
//! - [`crate::particle::Cloud`] (`estimator_particles` > 0, default 256): a weighted cloud,
//!   which keeps both branches until the dynamics tell them apart, weighed by the
//!   detector's exact likelihood. On the same synthetic trajectories its ρ̇ error is
//!   0.041–0.049 m/s rms with a small bias (≤ 0.16 of the rms) and a reported σ right by
//!   coverage (tested), but heavy-tailed: a run in several hundred loses the true branch.
//!   Its step is ≈ 2.1 Kalman filter steps at 256 particles, in f32 with an error budget
//!   ([`crate::particle`]).
//!
//! Units inside are µm and µs (every state component O(1)).

use crate::error::Error;
use crate::params::Level;
use crate::particle::{Cloud, Grids};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The innovation gate in standard deviations of the predicted T (see
/// [`RadialEkf::stepped`]); [`REJECT`] σ is not a detected transmission at all.
pub const GATE: f64 = 10.0;
/// Innovations beyond this many σ are an error ([`Estimator::step`]).
pub const REJECT: f64 = 1e4;

/// Substeps of the prediction per sample (symplectic Euler, kick then drift).
pub const SUBSTEPS: usize = 4;

/// The prior at the trigger, in µm and µs: ρ ~ N(RHO0, SD_RHO0²) etc. The trigger fires as
/// the atom falls into the mode, strongly coupled (median ρ at the trigger ≈ 4 µm in the
/// plant's drops), moving inward at ≈ 0.1–0.2 m/s.
pub const PRIOR_RHO: f64 = 5.0;
/// Prior standard deviation of ρ \[µm\].
pub const PRIOR_SD_RHO: f64 = 3.0;
/// Prior mean of ρ̇ \[µm/µs = m/s\].
pub const PRIOR_RHO_DOT: f64 = -0.1;
/// Prior standard deviation of ρ̇ \[m/s\].
pub const PRIOR_SD_RHO_DOT: f64 = 0.15;
/// Prior mean of the tangential speed \[m/s\] (≥ 0: only |ℓ| is estimated).
pub const PRIOR_V_T: f64 = 0.05;
/// Prior standard deviation of the tangential speed \[m/s\].
pub const PRIOR_SD_V_T: f64 = 0.05;
/// Prior standard deviation of the position across the radius \[µm\] (the frame's
/// angle is arbitrary; this only keeps the covariance regular).
pub const PRIOR_SD_TANGENT: f64 = 0.1;

mod ekf;
mod m4;
mod motion;

pub use ekf::*;
pub(crate) use m4::*;
pub use motion::*;

/// The filter's estimate, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// ρ \[m\].
    pub rho: f64,
    /// ρ̇ \[m/s\].
    pub rho_dot: f64,
    /// Standard deviation of ρ̇ as the filter reports it \[m/s\].
    pub rho_dot_sd: f64,
    /// Specific angular momentum |ℓ| = |y v_z − z v_y| \[m²/s\].
    pub angular_momentum: f64,
    /// The radial acceleration the model predicts now, a(ρ) + v_t²/ρ \[m/s²\].
    pub rho_ddot: f64,
}

/// The filter in use: the EKF ([`RadialEkf`]) or a particle cloud
/// ([`crate::particle::Cloud`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Filter {
    /// The extended Kalman filter.
    Kalman(RadialEkf),
    /// The particle filter (boxed: the cloud with its working space is several times the
    /// Kalman filter's size).
    Particles(Box<Cloud>),
}

impl Filter {
    /// Whether the state is usable (see [`RadialEkf::is_valid`], [`Cloud::is_valid`]).
    pub fn is_valid(&self) -> bool {
        match self {
            Filter::Kalman(f) => f.is_valid(),
            Filter::Particles(c) => c.is_valid(),
        }
    }
}

/// The estimator the controller runs: model, sample interval, detector and the filter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimator {
    /// The model.
    pub model: RadialModel,
    /// Sample interval \[s\].
    pub dt: f64,
    /// Detection efficiency η of the heterodyne detector.
    pub eta: f64,
    /// Scale of the process noise (1 = the model's momentum diffusion).
    pub process_noise: f64,
    /// Particles of the particle filter; 0 runs the EKF.
    pub particles: usize,
    /// The model's tables on the particle filter's grid (derived from `model`, shared
    /// by every estimator of the same model).
    #[serde(skip)]
    grids: Option<Arc<Grids>>,
    /// The filter, from the trigger on.
    pub filter: Option<Filter>,
}

impl Estimator {
    /// An estimator not yet started, with `particles` particles (0: the EKF).
    pub fn new(
        model: RadialModel,
        dt: f64,
        eta: f64,
        process_noise: f64,
        particles: usize,
    ) -> Result<Self, Error> {
        model.check()?;
        for (name, value) in [("dt", dt), ("detection_efficiency", eta)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    allowed: "a finite value > 0",
                });
            }
        }
        if !(process_noise.is_finite() && process_noise >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "process_noise",
                value: process_noise,
                allowed: "a finite value >= 0",
            });
        }
        let grids = (particles > 0).then(|| Grids::shared(&model));
        Ok(Estimator {
            model,
            dt,
            eta,
            process_noise,
            particles,
            grids,
            filter: None,
        })
    }

    /// The heterodyne variance of one sample at true transmission `t` \[photons²\].
    #[inline]
    pub fn measurement_variance(&self, t: f64) -> f64 {
        let k = self.model.kappa * self.eta * self.dt;
        t / k + 1.0 / (4.0 * k * k)
    }

    /// The filter's prior (at the trigger); `seed` seeds a particle cloud's random stream.
    pub fn prior(&self, seed: u64) -> Filter {
        if self.particles > 0 {
            Filter::Particles(Box::new(Cloud::prior(self.particles, seed)))
        } else {
            Filter::Kalman(RadialEkf::prior())
        }
    }

    /// Starts the filter from its prior (at the trigger), seeded with `seed`.
    pub fn start(&mut self, seed: u64) {
        self.filter = Some(self.prior(seed));
    }

    /// One sample `t` \[photons\] taken under `level`, starting the filter from its prior
    /// seeded with `seed` if it has not started. A non-finite `t`, a level without a
    /// model, or a step that would leave the state invalid is an error and leaves the
    /// state unchanged.
    pub fn step(&mut self, level: Level, t: f64, seed: u64) -> Result<Estimate, Error> {
        if !t.is_finite() {
            return Err(Error::NonFiniteInput {
                name: "transmission",
                value: t,
            });
        }
        let m = self.model.get(level).ok_or(Error::MissingTable { level })?;
        if self.particles > 0 && self.grids.is_none() {
            // Derived from the model, not saved with it: an estimator deserialised on its
            // own (Controller::restore rebuilds them) builds them here, once.
            self.grids = Some(Grids::shared(&self.model));
        }
        // Stepped in place, each branch checking before it changes anything; a refused
        // first sample leaves the filter unstarted.
        let started = self.filter.is_some();
        let mut filter = self.filter.take().unwrap_or_else(|| self.prior(seed));
        let result = match &mut filter {
            Filter::Kalman(ekf) => self.kalman_step(ekf, m, level, t).map(|(next, e)| {
                *ekf = next;
                e
            }),
            Filter::Particles(cloud) => self.particle_step(cloud, level, t),
        };
        if result.is_ok() || started {
            self.filter = Some(filter);
        }
        result
    }

    /// The particle cloud stepped by one sample `t` \[photons\] under `level`, unless `t`
    /// is one no level's transmission could give: 10⁴ σ ([`REJECT`]) beyond the grid's
    /// brightest T (there is no single expected T to compare with).
    fn particle_step(&self, cloud: &mut Cloud, level: Level, t: f64) -> Result<Estimate, Error> {
        let g = self
            .grids
            .as_ref()
            .and_then(|g| g.get(level))
            .expect("the grids cover every level of the model, built by new or by step");
        let t_max = g.transmission_max();
        let (lo, hi) = (
            -REJECT * self.measurement_variance(0.0).sqrt(),
            t_max + REJECT * self.measurement_variance(t_max).sqrt(),
        );
        if !(lo..=hi).contains(&t) {
            return Err(Error::Estimator {
                reason: format!(
                    "T = {t:e} photons is outside [{lo:.3e}, {hi:.3e}], {REJECT:e} standard \
                     deviations beyond any transmission under {level}: not a detected \
                     transmission"
                ),
            });
        }
        let k = self.model.kappa * self.eta * self.dt;
        Ok(cloud.step(g, level, self.dt * 1e6, k, self.process_noise, t))
    }

    /// The EKF `from` stepped by one sample `t` \[photons\] taken under `level` (model `m`),
    /// and its estimate. Errors as [`Estimator::step`].
    fn kalman_step(
        &self,
        from: &RadialEkf,
        m: &LevelModel,
        level: Level,
        t: f64,
    ) -> Result<(RadialEkf, Estimate), Error> {
        let t_hat = interp(&m.transmission, norm(from.x[0], from.x[1]) / m.step)
            .0
            .max(0.0);
        let spread = self.measurement_variance(t_hat).sqrt();
        if (t - t_hat).abs() > REJECT * spread.max(t_hat) {
            return Err(Error::Estimator {
                reason: format!(
                    "T = {t:e} photons is {:.1e} standard deviations from the {t_hat:e} the \
                     filter expects under {level}: not a detected transmission",
                    (t - t_hat).abs() / spread
                ),
            });
        }
        let next = from.stepped(m, self.dt * 1e6, self.process_noise, t, |t| {
            self.measurement_variance(t)
        });
        if !next.is_valid() {
            return Err(Error::Estimator {
                reason: format!(
                    "the filter step from x = {:?} with T = {t:e} under {level} gave an \
                     invalid state {:?}",
                    from.x, next.x
                ),
            });
        }
        let e = next.estimate(m);
        Ok((next, e))
    }

    /// The present estimate under `level`, if started.
    pub fn estimate(&self, level: Level) -> Option<Estimate> {
        let m = self.model.get(level)?;
        match self.filter.as_ref()? {
            Filter::Kalman(f) => Some(f.estimate(m)),
            Filter::Particles(c) => Some(c.estimate()),
        }
    }
}

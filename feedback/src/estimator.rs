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
//!   unbiased, 0.041–0.049 m/s rms, and consistent (NEES within its χ² bounds, tested);
//!   in 2D closed loop it keeps atoms 1.36× as long as the EKF (README). Its step costs
//!   ≈ 41 ns per particle per sample: 10.7 µs at 256, 65× the paper's pipeline in the
//!   same bench run.
//!
//! Units inside are µm and µs (every state component O(1)).

use crate::error::Error;
use crate::params::Level;
use crate::particle::{Cloud, Grids};
use serde::{Deserialize, Serialize};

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

/// One drive level's radial model on a uniform grid ρ_i = i·step (µm, µs units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelModel {
    /// Grid spacing \[µm\].
    pub step: f64,
    /// T(ρ_i) at an antinode \[photons\].
    pub transmission: Vec<f64>,
    /// a(ρ_i) = −U′(ρ_i)/m \[µm/µs²\].
    pub accel: Vec<f64>,
    /// Rate of radial velocity variance 2 D_ρρ/m² \[µm²/µs³\].
    pub radial_diffusion: Vec<f64>,
    /// Rate of tangential velocity variance 2 D_tt/m² \[µm²/µs³\].
    pub tangential_diffusion: Vec<f64>,
}

/// Value and slope of a piecewise-linear table at `u` = ρ/step (clamped to the grid).
#[inline]
pub(crate) fn interp(y: &[f64], u: f64) -> (f64, f64) {
    let last = y.len() - 2;
    let u = u.max(0.0);
    let i = (u as usize).min(last);
    let f = (u - i as f64).min(1.0);
    let d = y[i + 1] - y[i];
    (y[i] + f * d, d)
}

impl LevelModel {
    /// A model from samples at ρ_i = i·step, SI units: ρ step \[m\], T \[photons\],
    /// a \[m/s²\], the two velocity-diffusion rates \[m²/s³\].
    pub fn from_si(
        step: f64,
        transmission: Vec<f64>,
        accel: Vec<f64>,
        radial_diffusion: Vec<f64>,
        tangential_diffusion: Vec<f64>,
    ) -> Result<Self, Error> {
        let m = LevelModel {
            step: step * 1e6,
            transmission,
            accel: accel.into_iter().map(|a| a * 1e-6).collect(),
            radial_diffusion: radial_diffusion.into_iter().map(|d| d * 1e-6).collect(),
            tangential_diffusion: tangential_diffusion.into_iter().map(|d| d * 1e-6).collect(),
        };
        m.check()?;
        Ok(m)
    }

    fn check(&self) -> Result<(), Error> {
        let bad = |reason: String| {
            Err(Error::InvalidTable {
                level: None,
                reason: format!("radial model: {reason}"),
            })
        };
        let n = self.transmission.len();
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad(format!("grid step {} um must be finite and > 0", self.step));
        }
        if n < 2
            || self.accel.len() != n
            || self.radial_diffusion.len() != n
            || self.tangential_diffusion.len() != n
        {
            return bad(format!(
                "need >= 2 samples of each quantity, all of one length (T has {n})"
            ));
        }
        for i in 0..n {
            let (t, a, dr, dt) = (
                self.transmission[i],
                self.accel[i],
                self.radial_diffusion[i],
                self.tangential_diffusion[i],
            );
            if !(t.is_finite() && a.is_finite() && dr.is_finite() && dt.is_finite())
                || t < 0.0
                || dr < 0.0
                || dt < 0.0
            {
                return bad(format!(
                    "sample {i}: T = {t:e}, a = {a:e}, diffusion = ({dr:e}, {dt:e}) must be \
                     finite, T and diffusion >= 0"
                ));
            }
        }
        Ok(())
    }

    /// The outer edge of the grid \[µm\].
    pub fn rho_max(&self) -> f64 {
        self.step * (self.transmission.len() - 1) as f64
    }
}

/// The estimator's model: the per-level radial models and the detector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadialModel {
    /// Per level, in [`Level::ALL`] order.
    pub levels: [Option<LevelModel>; 4],
    /// Cavity field decay rate κ \[rad/s\].
    pub kappa: f64,
}

impl RadialModel {
    /// An empty model for cavity decay rate `kappa` \[rad/s\].
    pub fn new(kappa: f64) -> Self {
        RadialModel {
            levels: [None, None, None, None],
            kappa,
        }
    }

    /// Sets `level`'s model.
    pub fn insert(&mut self, level: Level, model: LevelModel) {
        self.levels[level.index()] = Some(model);
    }

    /// `level`'s model.
    pub fn get(&self, level: Level) -> Option<&LevelModel> {
        self.levels[level.index()].as_ref()
    }

    /// Checks every table and κ.
    pub fn check(&self) -> Result<(), Error> {
        if !(self.kappa.is_finite() && self.kappa > 0.0) {
            return Err(Error::InvalidParameter {
                name: "kappa",
                value: self.kappa,
                allowed: "a finite value > 0",
            });
        }
        for (level, m) in Level::ALL.iter().zip(&self.levels) {
            if let Some(m) = m {
                m.check().map_err(|e| match e {
                    Error::InvalidTable { reason, .. } => Error::InvalidTable {
                        level: Some(*level),
                        reason,
                    },
                    other => other,
                })?;
            }
        }
        Ok(())
    }
}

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

type M4 = [[f64; 4]; 4];

/// √(a² + b²) for the µm-scale coordinates here (no overflow or underflow to guard
/// against, so not the slower `f64::hypot`).
#[inline]
fn norm(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

#[inline]
fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] + a[i][3] * b[3][j];
        }
    }
    c
}

#[inline]
fn mul_t(a: &M4, b: &M4) -> M4 {
    // a · bᵀ
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2] + a[i][3] * b[j][3];
        }
    }
    c
}

/// The EKF in the transverse plane: state (y, z \[µm\], v_y, v_z \[µm/µs\]) in a frame
/// rotated about the axis so that the mean lies on +y (the model is symmetric under
/// rotations about the axis, so the angle is not estimated, and the rotation of a Gaussian
/// is exact), and its covariance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadialEkf {
    /// The state mean (z = 0 after every step: the frame follows the mean).
    pub x: [f64; 4],
    /// The state covariance (symmetric).
    pub p: [[f64; 4]; 4],
}

impl RadialEkf {
    /// The prior at the trigger (see [`PRIOR_RHO`]): the atom at ρ on +y, moving inward
    /// with ρ̇ = [`PRIOR_RHO_DOT`], tangential speed 0 ± [`PRIOR_SD_V_T`].
    pub fn prior() -> Self {
        let mut p = [[0.0; 4]; 4];
        p[0][0] = PRIOR_SD_RHO * PRIOR_SD_RHO;
        p[1][1] = PRIOR_SD_TANGENT * PRIOR_SD_TANGENT;
        p[2][2] = PRIOR_SD_RHO_DOT * PRIOR_SD_RHO_DOT;
        p[3][3] = PRIOR_SD_V_T * PRIOR_SD_V_T;
        RadialEkf {
            x: [PRIOR_RHO, 0.0, PRIOR_RHO_DOT, PRIOR_V_T],
            p,
        }
    }

    /// Whether the state is usable: finite, the covariance symmetric with a non-negative
    /// diagonal.
    pub fn is_valid(&self) -> bool {
        let finite =
            self.x.iter().all(|v| v.is_finite()) && self.p.iter().flatten().all(|v| v.is_finite());
        finite
            && (0..4).all(|i| self.p[i][i] >= 0.0)
            && (0..4).all(|i| (0..4).all(|j| self.p[i][j] == self.p[j][i]))
    }

    /// The radial acceleration a(ρ), a(ρ)/ρ and a′(ρ) (a/ρ → a′(0) on the axis).
    #[inline]
    pub(crate) fn accel(m: &LevelModel, rho: f64) -> (f64, f64, f64) {
        let u = rho / m.step;
        let (a, da) = interp(&m.accel, u);
        let da = da / m.step;
        let over = if u > 1.0 {
            a / rho
        } else {
            // a(0) = 0: the first interval's slope.
            (m.accel[1] - m.accel[0]) / m.step
        };
        (a, over, da)
    }

    /// One sample: predicts over `dt_us` \[µs\] under `m` (the level in force during the
    /// sample), then updates with the detected transmission `t` \[photons\] whose noise
    /// variance is `var(T̂)`. Returns the new state; `self` is not changed.
    #[inline]
    pub fn stepped(
        &self,
        m: &LevelModel,
        dt_us: f64,
        process_noise: f64,
        t: f64,
        var: impl Fn(f64) -> f64,
    ) -> RadialEkf {
        let [mut y, mut z, mut vy, mut vz] = self.x;
        let h = dt_us / SUBSTEPS as f64;
        // The Jacobian of the whole step from the force gradient G = ∂A/∂r averaged over
        // the substeps: F = exp([[0, 1], [G, 0]] T) to O((G T²)²) ≈ 1e-6 relative.
        let mut gm = [[0.0; 2]; 2];
        for _ in 0..SUBSTEPS {
            let rho = norm(y, z);
            let (_, over, da) = Self::accel(m, rho);
            // A(r) = a(ρ) r/ρ; ∂A/∂r = a′ r̂r̂ᵀ + (a/ρ)(1 − r̂r̂ᵀ).
            let (ey, ez) = if rho > 0.0 {
                (y / rho, z / rho)
            } else {
                (1.0, 0.0)
            };
            let w = 1.0 / SUBSTEPS as f64;
            gm[0][0] += w * (over + (da - over) * ey * ey);
            gm[0][1] += w * (da - over) * ey * ez;
            gm[1][1] += w * (over + (da - over) * ez * ez);
            // kick: v += h A(r); drift: r += h v.
            vy += h * over * y;
            vz += h * over * z;
            y += h * vy;
            z += h * vz;
        }
        gm[1][0] = gm[0][1];
        let tt = dt_us;
        let (c2, c3) = (tt * tt / 2.0, tt * tt * tt / 6.0);
        let f: M4 = [
            [
                1.0 + c2 * gm[0][0],
                c2 * gm[0][1],
                tt + c3 * gm[0][0],
                c3 * gm[0][1],
            ],
            [
                c2 * gm[1][0],
                1.0 + c2 * gm[1][1],
                c3 * gm[1][0],
                tt + c3 * gm[1][1],
            ],
            [
                tt * gm[0][0],
                tt * gm[0][1],
                1.0 + c2 * gm[0][0],
                c2 * gm[0][1],
            ],
            [
                tt * gm[1][0],
                tt * gm[1][1],
                c2 * gm[1][0],
                1.0 + c2 * gm[1][1],
            ],
        ];
        let mut p = mul_t(&mul(&f, &self.p), &f);
        // Process noise: white acceleration, 2D/m² along r̂ and across it.
        let rho = norm(y, z);
        let u = rho / m.step;
        let (ey, ez) = if rho > 0.0 {
            (y / rho, z / rho)
        } else {
            (1.0, 0.0)
        };
        let s_r = process_noise * interp(&m.radial_diffusion, u).0;
        let s_t = process_noise * interp(&m.tangential_diffusion, u).0;
        let s = [
            [s_r * ey * ey + s_t * ez * ez, (s_r - s_t) * ey * ez],
            [(s_r - s_t) * ey * ez, s_r * ez * ez + s_t * ey * ey],
        ];
        let dt = dt_us;
        let (c_rr, c_rv, c_vv) = (dt * dt * dt / 3.0, dt * dt / 2.0, dt);
        for i in 0..2 {
            for j in 0..2 {
                p[i][j] += s[i][j] * c_rr;
                p[i][j + 2] += s[i][j] * c_rv;
                p[i + 2][j] += s[i][j] * c_rv;
                p[i + 2][j + 2] += s[i][j] * c_vv;
            }
        }

        // Update with T: H = T′(ρ) (ŷ, ẑ, 0, 0).
        let (t_hat, dt_step) = interp(&m.transmission, u);
        let slope = dt_step / m.step;
        let hv = [slope * ey, slope * ez, 0.0, 0.0];
        let r = var(t_hat.max(0.0));
        let ph: [f64; 4] = std::array::from_fn(|i| p[i][0] * hv[0] + p[i][1] * hv[1]);
        let s_inn = hv[0] * ph[0] + hv[1] * ph[1] + r;
        let k: [f64; 4] = std::array::from_fn(|i| ph[i] / s_inn);
        // Gate: an innovation beyond GATE σ (impossible under the detector's model, but
        // the heterodyne noise has an exponential tail) is clipped to GATE σ.
        let limit = GATE * s_inn.sqrt();
        let innov = (t - t_hat).clamp(-limit, limit);
        let x = [
            y + k[0] * innov,
            z + k[1] * innov,
            vy + k[2] * innov,
            vz + k[3] * innov,
        ];
        // P' = P − (P Hᵀ)(P Hᵀ)ᵀ / S (H is rank one; symmetric by construction).
        let mut pn = p;
        for i in 0..4 {
            for j in 0..4 {
                pn[i][j] -= ph[i] * ph[j] / s_inn;
            }
        }
        // Rotate the frame about the axis so that the mean lies on +y.
        let rho = norm(x[0], x[1]);
        let (c, sn) = if rho > 0.0 {
            (x[0] / rho, x[1] / rho)
        } else {
            (1.0, 0.0)
        };
        // R = [[c, s], [−s, c]] on (y, z) and on (v_y, v_z).
        let rot: M4 = [
            [c, sn, 0.0, 0.0],
            [-sn, c, 0.0, 0.0],
            [0.0, 0.0, c, sn],
            [0.0, 0.0, -sn, c],
        ];
        let mut xr = [rho, 0.0, c * x[2] + sn * x[3], -sn * x[2] + c * x[3]];
        let mut pr = mul_t(&mul(&rot, &pn), &rot);
        // Mirror z → −z so that the tangential velocity is ≥ 0: the model is symmetric
        // under it, so only |ℓ| is estimated; at ℓ = 0 exactly the linearisation would see
        // no effect of ℓ on ρ at all (ρ depends on it at second order only).
        if xr[3] < 0.0 {
            xr[3] = -xr[3];
            for i in [1, 3] {
                for j in 0..4 {
                    pr[i][j] = -pr[i][j];
                    pr[j][i] = -pr[j][i];
                }
            }
        }
        for i in 0..4 {
            for j in 0..i {
                let s = 0.5 * (pr[i][j] + pr[j][i]);
                pr[i][j] = s;
                pr[j][i] = s;
            }
        }
        RadialEkf { x: xr, p: pr }
    }

    /// The estimate in SI units under `m`.
    pub fn estimate(&self, m: &LevelModel) -> Estimate {
        let [y, z, vy, vz] = self.x;
        let rho = norm(y, z);
        let (ey, ez) = if rho > 0.0 {
            (y / rho, z / rho)
        } else {
            (1.0, 0.0)
        };
        let rho_dot = ey * vy + ez * vz;
        let vt = -ez * vy + ey * vz;
        // ∂ρ̇/∂r = (v − ρ̇ r̂)/ρ = v_t t̂/ρ, ∂ρ̇/∂v = r̂.
        let rr = rho.max(m.step);
        let grad = [-ez * vt / rr, ey * vt / rr, ey, ez];
        let mut var = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                var += grad[i] * self.p[i][j] * grad[j];
            }
        }
        let (a, _, _) = Self::accel(m, rho);
        Estimate {
            rho: rho * 1e-6,
            rho_dot,
            rho_dot_sd: var.max(0.0).sqrt(),
            angular_momentum: (y * vz - z * vy).abs() * 1e-6,
            rho_ddot: (a + vt * vt / rr) * 1e6,
        }
    }
}

/// The filter in use: the EKF ([`RadialEkf`]) or a particle cloud
/// ([`crate::particle::Cloud`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Filter {
    /// The extended Kalman filter.
    Kalman(RadialEkf),
    /// The particle filter.
    Particles(Cloud),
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
    /// The model's tables on the particle filter's grid (derived from `model`).
    #[serde(skip)]
    grids: Option<Grids>,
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
        let grids = (particles > 0).then(|| Grids::new(&model));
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
            Filter::Particles(Cloud::prior(self.particles, seed))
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
            self.grids = Some(Grids::new(&self.model));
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

//! The extended Kalman filter on the radial motion ([`RadialEkf`]).

use super::*;
use serde::{Deserialize, Serialize};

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

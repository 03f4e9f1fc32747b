//! The stochastic velocity-Verlet substep loop of one information sample, and the
//! incremental mode factors that keep transcendental functions off its critical path
//! (see the module docs of [`crate::plant`] for the scheme).

use super::Plant;
use crate::geometry::Mode;
use crate::params::HBAR;
use crate::surface::{DriveTable, Hot, Near};
use num_complex::Complex64 as C64;
use rand_distr::{Distribution, StandardNormal};

/// The mode's position-dependent factors sin(kx), cos(kx) and exp(−ρ²/w0²).
///
/// Within one sample the atom moves by a tiny fraction of a wavelength per substep, so
/// the integrator advances the factors by the rotation and the Gaussian ratio of the step
/// ([`small_rotation`], [`small_exp_neg`]: short, exact-to-rounding series in the small
/// increments) instead of calling sin_cos and exp anew; this takes the transcendental
/// functions off the substep's critical path. They are recomputed exactly at the start of
/// every sample, so rounding cannot accumulate over more than one sample's substeps;
/// increments too large for the series fall back to the exact functions.
#[derive(Clone, Copy, Debug)]
pub(super) struct ModePhase {
    pub(super) sin: f64,
    pub(super) cos: f64,
    pub(super) gauss: f64,
}

/// Largest |k Δx| for the rotation series (error < 3e-15 relative at the bound).
const MAX_PHASE_STEP: f64 = 0.1;
/// Largest |Δ(ρ²)/w0²| for the exponential series (error < 3e-17 relative at the bound;
/// a typical substep has |Δ(ρ²)/w0²| ~ 1e-5, a fast atom at the escape radius ~ 1e-3).
const MAX_GAUSS_STEP: f64 = 5e-3;

impl ModePhase {
    pub(super) fn exact(mode: &Mode, r: [f64; 3]) -> Self {
        let (sin, cos) = (mode.k * r[0]).sin_cos();
        let gauss = (-(r[1] * r[1] + r[2] * r[2]) * mode.inv_waist_sq).exp();
        Self { sin, cos, gauss }
    }
}

/// (sin d, cos d) for |d| ≤ [`MAX_PHASE_STEP`]: Taylor series to d⁷ and d⁸, in Estrin's
/// form (powers d², d⁴ in parallel) rather than Horner's, because the substep is bound by
/// the latency of its dependency chain and Estrin halves the depth (multiplications only:
/// a division costs as much as the rest of the substep).
#[inline(always)]
fn small_rotation(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let d4 = d2 * d2;
    let sd = d * ((1.0 - d2 * (1.0 / 6.0)) + d4 * ((1.0 / 120.0) - d2 * (1.0 / 5040.0)));
    let cd = (1.0 - d2 * 0.5) + d4 * (((1.0 / 24.0) - d2 * (1.0 / 720.0)) + d4 * (1.0 / 40320.0));
    (sd, cd)
}

/// exp(−u) for |u| ≤ [`MAX_GAUSS_STEP`]: Taylor series to u⁵ in Estrin's form (depth
/// five operations instead of ten for the former degree-8 Horner).
#[inline(always)]
fn small_exp_neg(u: f64) -> f64 {
    let u2 = u * u;
    let u4 = u2 * u2;
    ((1.0 - u) + u2 * (0.5 - u * (1.0 / 6.0))) + u4 * ((1.0 / 24.0) - u * (1.0 / 120.0))
}

/// sin_cos for the integrator's rare large steps, out of line: a call in the loop body
/// clobbers every vector register, and keeping it out of line keeps the spills it forces
/// out of the hot path.
#[cold]
#[inline(never)]
fn exact_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// exp for the integrator's rare large steps, out of line (see [`exact_sin_cos`]).
#[cold]
#[inline(never)]
fn exact_exp(x: f64) -> f64 {
    x.exp()
}

#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Plant {
    /// Runs the `n` substeps of one sample of length `dt`; returns (Σ⟨a⟩ over substeps, substeps taken, lost).
    /// `PLANAR`: the 2D mode (x and vₓ stay 0).
    ///
    /// This is the kick–drift–kick of the module docs, rearranged for speed without
    /// changing it (only rounding differs). The substep is a serial dependency chain
    /// (v → r → mode factors → g → table → force → v), so its time is the chain's
    /// latency, not its operation count; everything here shortens that chain:
    /// - Force, friction and dipole noise are all along ∇g, so each kick is a scalar S
    ///   times ∇g: F − βv = ħ(−⟨X⟩ − β̃ ∇g·v) ∇g.
    /// - The closing kick of one substep and the opening kick of the next act at the
    ///   same position and are fused: with s = ∇g·v, the opening kick's friction needs
    ///   ∇g·v after the closing kick, which is s + |∇g|²·(closing scalar) + ∇g·(recoil
    ///   noise) − (h/2)g ∂_y g, known without first forming that velocity. The velocity
    ///   at the full step (for the escape test and the sample's end) is formed aside.
    /// - The square roots of the diffusion coefficients (the slowest operations left)
    ///   enter last: their factors are multiplied out beforehand.
    /// - The mode factors advance by short Estrin-form series (see [`ModePhase`]), and the
    ///   table lookup guesses its interval ([`CoefficientTable::dynamics_near`]).
    /// - The four normal deviates of a substep come from xoshiro256++ (see
    ///   [`super::generator`]) and do not depend on the chain, so the processor draws
    ///   them while the chain waits on latencies. (Drawing a sample's deviates up front
    ///   into a buffer measured slower: that loop cannot overlap with the chain.)
    ///
    /// The loop is compiled once per coefficient source ([`Near`]): a drive that is a
    /// node of the coefficient surface reads that node's table, any other drive the
    /// plant's combined intervals (taken out of the plant for the loop).
    pub(super) fn integrate<const PLANAR: bool>(&mut self, dt: f64, n: u32) -> (C64, u32, bool) {
        let mut coefficients = std::mem::replace(&mut self.coefficients, DriveTable::EMPTY);
        let out = match coefficients.hot() {
            Hot::Node(table) => self.substeps::<PLANAR, _>(table, dt, n),
            Hot::Blend(blend) => self.substeps::<PLANAR, _>(blend, dt, n),
        };
        self.coefficients = coefficients;
        // Exact mechanics at the sample's end (not the incrementally advanced factors):
        // the next sample's opening kick then depends only on (r, v, drive), which is what
        // the plant's state ([`super::PlantState`]) carries, so a restored plant continues bit for bit.
        self.local = self.mechanics(self.r);
        out
    }

    /// The substep loop of [`Self::integrate`], reading the coefficients from `table`.
    #[inline(always)]
    fn substeps<const PLANAR: bool, L: Near>(
        &mut self,
        mut table: L,
        dt: f64,
        n: u32,
    ) -> (C64, u32, bool) {
        let h = dt / n as f64;
        let m = self.p.cavity.mass;
        let half_kick = 0.5 * h / m;
        let half_fall = 0.5 * h * self.p.gravity;
        // Dissipation off: friction and noise amplitudes are zero (the deviates are still
        // drawn, so the stream advances the same way in both cases).
        let on = if self.p.dissipation { 1.0 } else { 0.0 };
        // Velocity change along ∇g per half kick: k_force ⟨X⟩ − k_fric β̃ (∇g·v).
        let k_force = -HBAR * half_kick;
        let k_fric = on * HBAR * half_kick;
        // Noise: (1/m)√(2h) (√(ħ²D̃) ∇g ξ₀ + √(ħ²k²γ⟨σ†σ⟩) Q^½ ξ).
        let noise_scale = on * (2.0 * h).sqrt() / m;
        let k_dipole = noise_scale * HBAR;
        let k_recoil = noise_scale * self.recoil_rate.sqrt();
        const Q_ROOT: [f64; 3] = [
            0.632_455_532_033_675_9,
            0.547_722_557_505_166_1,
            0.547_722_557_505_166_1,
        ];
        let q_scale = [
            if PLANAR { 0.0 } else { k_recoil * Q_ROOT[0] },
            k_recoil * Q_ROOT[1],
            k_recoil * Q_ROOT[2],
        ];
        let (half_length, radius_sq) = (0.5 * self.p.cavity_length, self.p.escape_radius.powi(2));
        let mode = self.mode;
        let (k, inv_w2, g0) = (mode.k, mode.inv_waist_sq, mode.g0);

        // The generator runs on a local copy, so its state stays in registers (through
        // `&mut self.rng` it is stored back after every deviate).
        let mut rng = self.rng.clone();

        let mut r = self.r;
        // Exact at the start of every sample; advanced incrementally within it.
        let phase = ModePhase::exact(&mode, r);
        let (mut sin, mut cos, mut radial) = (phase.sin, phase.cos, g0 * phase.gauss);
        // No interval yet: the first substep locates it.
        let mut interval = usize::MAX;
        // The opening half kick, with the mechanics at the start (exact: see the end).
        let l = &self.local;
        let mut vh = self.v;
        let fr = l.friction_scale * dot(l.grad_g, vh);
        for i in 0..3 {
            vh[i] += half_kick * (l.force[i] - fr * l.grad_g[i]);
        }
        vh[1] -= half_fall;
        let mut v_full = self.v;
        let (mut re_sum, mut im_sum) = (0.0, 0.0);
        let (mut taken, mut lost) = (n, false);
        for s in 0..n {
            // Four draws written out, in order: through `std::array::from_fn` the draws
            // were left out of line once the loop was compiled per coefficient source,
            // which cost a quarter of the substep.
            let xi: [f64; 4] = [
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            ];
            // Drift, and the mode factors at the new position.
            let dr = [if PLANAR { 0.0 } else { h * vh[0] }, h * vh[1], h * vh[2]];
            if !PLANAR {
                let d = k * dr[0];
                if d.abs() <= MAX_PHASE_STEP {
                    let (sd, cd) = small_rotation(d);
                    (sin, cos) = (sin * cd + cos * sd, cos * cd - sin * sd);
                } else {
                    (sin, cos) = exact_sin_cos(k * (r[0] + dr[0]));
                }
            }
            // Δ(ρ²)/w0² without cancellation: ((2y + Δy)Δy + (2z + Δz)Δz)/w0².
            let u = ((2.0 * r[1] + dr[1]) * dr[1] + (2.0 * r[2] + dr[2]) * dr[2]) * inv_w2;
            for i in 0..3 {
                r[i] += dr[i];
            }
            if u.abs() <= MAX_GAUSS_STEP {
                radial *= small_exp_neg(u);
            } else {
                radial = g0 * exact_exp(-(r[1] * r[1] + r[2] * r[2]) * inv_w2);
            }
            // g = g0 cos(kx) exp(−ρ²/w0²) and ∇g (as Mode::coupling_from).
            let g = radial * cos;
            let transverse = -2.0 * inv_w2 * g;
            let grad = [-k * radial * sin, transverse * r[1], transverse * r[2]];
            let [x_mean, diffusion, friction, excited, re_a, im_a] =
                table.dynamics_near(g, &mut interval);
            re_sum += re_a;
            im_sum += im_a;

            // The fused kicks. Closing: v₁ = v + S₀∇g + n − (h/2)g ŷ with
            // S₀ = A − C s + dipole, A = k_force⟨X⟩, C = k_fric β̃, s = ∇g·v,
            // n = √⟨σ†σ⟩ q (recoil). Opening: v′ = v₁ + (A − C s₁)∇g − (h/2)g ŷ,
            // s₁ = ∇g·v₁ = s − (h/2)g ∂_y g + |∇g|² S₀ + √⟨σ†σ⟩ ∇g·q. Collected:
            // v′ = v + n − h g ŷ + ∇g [(A − C s)(1 − C|∇g|²) + A − C s_g
            //                          + dipole (1 − C|∇g|²) − C (∇g·q) √⟨σ†σ⟩]
            // (s_g = s − (h/2)g ∂_y g). (Moving the square roots further down the
            // expression tree measured no faster.)
            let a = k_force * x_mean;
            let c = k_fric * friction;
            let sv = dot(grad, vh);
            let s_g = sv - half_fall * grad[1];
            let one_minus = 1.0 - c * dot(grad, grad);
            let q = [q_scale[0] * xi[1], q_scale[1] * xi[2], q_scale[2] * xi[3]];
            let closing = a - c * sv;
            let deterministic = closing * one_minus + (a - c * s_g);
            let root_d = diffusion.max(0.0).sqrt();
            let root_e = excited.max(0.0).sqrt();
            let dipole_factor = k_dipole * xi[0];
            let noise = root_d * (dipole_factor * one_minus) - (c * dot(grad, q)) * root_e;
            let total = deterministic + noise;
            let closing_total = closing + root_d * dipole_factor;
            for i in 0..3 {
                let base = vh[i] + root_e * q[i];
                v_full[i] = base + grad[i] * closing_total;
                vh[i] = base + grad[i] * total;
            }
            v_full[1] -= half_fall;
            vh[1] -= 2.0 * half_fall;
            if PLANAR {
                (v_full[0], vh[0]) = (0.0, 0.0);
            }

            let rho_sq = r[1] * r[1] + r[2] * r[2];
            if r[0].abs() >= half_length
                || (rho_sq >= radius_sq && r[1] * v_full[1] + r[2] * v_full[2] > 0.0)
            {
                (taken, lost) = (s + 1, true);
                break;
            }
        }
        self.rng = rng;
        self.r = r;
        self.v = v_full;
        (C64::new(re_sum, im_sum), taken, lost)
    }
}

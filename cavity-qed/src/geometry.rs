//! The cavity mode: g(r) = g0 cos(kx) exp(−ρ²/w0²) with x along the axis and
//! ρ² = y² + z² (y vertical), its gradient, and the mechanical coefficients at a position
//! (the paper, section II).

use crate::params::{Parameters, HBAR};
use crate::table::CoefficientTable;

/// The mode geometry, precomputed from [`Parameters`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Peak coupling g0 \[rad/s\].
    pub g0: f64,
    /// Wavenumber k \[1/m\].
    pub k: f64,
    /// 1/w0² \[1/m²\].
    pub inv_waist_sq: f64,
}

impl Mode {
    /// The mode of `p`.
    pub fn new(p: &Parameters) -> Self {
        Self {
            g0: p.g0,
            k: p.wavenumber(),
            inv_waist_sq: 1.0 / (p.waist * p.waist),
        }
    }

    /// Coupling g at `r` = (x, y, z) \[m\] → \[rad/s\], and its gradient ∇g \[rad/(s m)\].
    #[inline]
    pub fn coupling(&self, r: [f64; 3]) -> (f64, [f64; 3]) {
        let (sin, cos) = (self.k * r[0]).sin_cos();
        let gauss = (-(r[1] * r[1] + r[2] * r[2]) * self.inv_waist_sq).exp();
        self.coupling_from(r, sin, cos, gauss)
    }

    /// g and ∇g at `r` from the mode factors sin(kx), cos(kx) and exp(−ρ²/w0²) there
    /// (for callers that track the factors incrementally).
    #[inline]
    pub fn coupling_from(&self, r: [f64; 3], sin: f64, cos: f64, gauss: f64) -> (f64, [f64; 3]) {
        let radial = self.g0 * gauss;
        let g = radial * cos;
        let transverse = -2.0 * self.inv_waist_sq * g;
        (
            g,
            [-self.k * radial * sin, transverse * r[1], transverse * r[2]],
        )
    }

    /// Coupling at an antinode (x = 0) at distance ρ from the axis \[rad/s\].
    pub fn coupling_at_rho(&self, rho: f64) -> f64 {
        self.g0 * (-rho * rho * self.inv_waist_sq).exp()
    }
}

/// The mechanical coefficients at one position, in the rank-one form the integrator uses.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Local {
    /// Coupling g \[rad/s\].
    pub g: f64,
    /// ∇g \[rad/(s m)\].
    pub grad_g: [f64; 3],
    /// Mean dipole force F = −ħ ∇g ⟨X⟩ \[N\].
    pub force: [f64; 3],
    /// ħβ̃ \[J s\]: the friction tensor is β = ħβ̃ ∇g∇gᵀ \[kg/s\].
    pub friction_scale: f64,
    /// ħ²D̃ \[J² s\]: the dipole diffusion tensor is ħ²D̃ ∇g∇gᵀ \[kg² m²/s³\].
    pub dipole_diffusion_scale: f64,
    /// ħ²k²γ⟨σ†σ⟩ \[kg² m²/s³\]: the recoil diffusion tensor is this times Q = (3𝟙 + x̂x̂)/10.
    pub recoil_diffusion: f64,
    /// Field amplitude ⟨a⟩ as (Re, Im) \[√photons\], for the heterodyne detection.
    pub a: [f64; 2],
}

impl Local {
    /// The friction tensor β_ij = ħ ∂ᵢg ∂ⱼg β̃ \[kg/s\].
    pub fn friction_tensor(&self) -> [[f64; 3]; 3] {
        let gg = self.grad_g;
        std::array::from_fn(|i| std::array::from_fn(|j| self.friction_scale * gg[i] * gg[j]))
    }

    /// The diffusion tensor D_ij = ħ² ∂ᵢg ∂ⱼg D̃ + ħ²k²γ⟨σ†σ⟩ Q_ij \[kg² m²/s³\], with
    /// d⟨pᵢpⱼ⟩/dt ⊃ 2Dᵢⱼ.
    pub fn diffusion_tensor(&self) -> [[f64; 3]; 3] {
        let gg = self.grad_g;
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let q = (if i == j { 3.0 } else { 0.0 } + if i == 0 && j == 0 { 1.0 } else { 0.0 })
                    / 10.0;
                self.dipole_diffusion_scale * gg[i] * gg[j] + self.recoil_diffusion * q
            })
        })
    }
}

/// Coefficients at positions, for one drive level's table.
#[derive(Clone, Copy, Debug)]
pub struct Mechanics<'a> {
    /// The mode geometry.
    pub mode: Mode,
    /// The table of the drive level in force.
    pub table: &'a CoefficientTable,
    /// ħ²k²γ \[kg² m²/s³\].
    pub recoil_rate: f64,
}

impl<'a> Mechanics<'a> {
    /// Mechanics of `p` with the coefficients of `table`.
    pub fn new(p: &Parameters, table: &'a CoefficientTable) -> Self {
        let k = p.wavenumber();
        Self {
            mode: Mode::new(p),
            table,
            recoil_rate: HBAR * HBAR * k * k * p.gamma,
        }
    }

    /// Force, friction and diffusion at `r` \[m\].
    #[inline]
    pub fn at(&self, r: [f64; 3]) -> Local {
        let (g, grad_g) = self.mode.coupling(r);
        local_coefficients(self.table, self.recoil_rate, g, grad_g)
    }
}

/// The mechanical coefficients for coupling `g` with gradient `grad_g`, from `table`;
/// `recoil_rate` = ħ²k²γ \[kg² m²/s³\].
#[inline]
pub fn local_coefficients(
    table: &CoefficientTable,
    recoil_rate: f64,
    g: f64,
    grad_g: [f64; 3],
) -> Local {
    local_from(table.dynamics_at(g), recoil_rate, g, grad_g)
}

/// [`local_coefficients`] from the looked-up (⟨X⟩, D̃, β̃, ⟨σ†σ⟩, Re⟨a⟩, Im⟨a⟩) at `g`.
#[inline]
pub(crate) fn local_from(dynamics: [f64; 6], recoil_rate: f64, g: f64, grad_g: [f64; 3]) -> Local {
    let [x_mean, diffusion, friction, excited, re_a, im_a] = dynamics;
    let f = -HBAR * x_mean;
    Local {
        g,
        grad_g,
        force: [f * grad_g[0], f * grad_g[1], f * grad_g[2]],
        friction_scale: HBAR * friction,
        // D̃ > 0 and ⟨σ†σ⟩ ≥ 0; interpolation could undershoot zero by its error near g = 0,
        // so clamp to keep the noise amplitudes real.
        dipole_diffusion_scale: HBAR * HBAR * diffusion.max(0.0),
        recoil_diffusion: recoil_rate * excited.max(0.0),
        a: [re_a, im_a],
    }
}

//! The master-equation steady state at one coupling g and drive, with everything the
//! motion needs from it (the paper's Eq. 2; see the README's physics section):
//!
//! - ⟨a⟩, |⟨a⟩|², ⟨a†a⟩, ⟨σ†σ⟩, ⟨X⟩ with X = a†σ + σ†a;
//! - ∂gρ_ss = i L⁻¹\[X, ρ_ss\], hence the exact g-derivative of every expectation value;
//! - friction β̃ = Tr\[X L⁻¹ ∂gρ_ss\] \[s²\];
//! - diffusion D̃ = −Re Tr\[X L⁻¹(Xρ_ss − ⟨X⟩ρ_ss)\] = Re ∫₀^∞ ⟨δX(τ)δX(0)⟩dτ \[s\].
//!
//! L⁻¹Y denotes the traceless solution of L x = Y for traceless Y. One LU factorisation
//! of the bordered banded Liouvillian serves the steady state and the three solves.

use crate::banded::{BorderedBand, SingularError};
use crate::liouvillian::{assemble, Basis, Operators, Rates};
use num_complex::Complex64 as C64;

/// Everything known about the steady state at one (g, drive).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SteadyState {
    /// Field amplitude ⟨a⟩ (ε real and positive) \[√photons\].
    pub a: C64,
    /// Mean-field transmission |⟨a⟩|² \[photons\].
    pub abs_a_sq: f64,
    /// Intracavity photon number ⟨a†a⟩.
    pub photons: f64,
    /// Excited-state population ⟨σ†σ⟩.
    pub excited: f64,
    /// ⟨X⟩ = ⟨a†σ + σ†a⟩ (negative where the atom is pulled to high g).
    pub x_mean: f64,
    /// Momentum-diffusion coefficient D̃ \[s\].
    pub diffusion: f64,
    /// Friction coefficient β̃ \[s²\] (positive damps, negative heats).
    pub friction: f64,
    /// d⟨a⟩/dg \[√photons · s/rad\].
    pub da: C64,
    /// d|⟨a⟩|²/dg \[photons · s/rad\].
    pub dabs_a_sq: f64,
    /// d⟨a†a⟩/dg \[s/rad\].
    pub dphotons: f64,
    /// d⟨σ†σ⟩/dg \[s/rad\].
    pub dexcited: f64,
    /// d⟨X⟩/dg \[s/rad\].
    pub dx_mean: f64,
}

/// Reusable workspace for steady-state solves in one basis (no allocation per solve).
#[derive(Clone, Debug)]
pub struct Solver {
    ops: Operators,
    band: BorderedBand,
    rho: Vec<C64>,
    work: Vec<C64>,
    vec: Vec<C64>,
    drho: Vec<C64>,
}

impl Solver {
    /// A solver for N = `fock` Fock states.
    pub fn new(fock: usize) -> Self {
        let basis = Basis { fock };
        let n = basis.unknowns();
        let bw = basis.half_bandwidth();
        let d = basis.dim();
        Self {
            ops: Operators::new(basis),
            band: BorderedBand::new(n, bw, bw),
            rho: vec![C64::new(0.0, 0.0); d * d],
            work: vec![C64::new(0.0, 0.0); d * d],
            vec: vec![C64::new(0.0, 0.0); n],
            drho: vec![C64::new(0.0, 0.0); d * d],
        }
    }

    /// The last steady-state density matrix, row-major d×d (valid after [`Self::solve`]).
    pub fn rho(&self) -> &[C64] {
        &self.rho
    }

    /// Solves for the steady state and its derived quantities at `rates`.
    pub fn solve(&mut self, rates: &Rates) -> Result<SteadyState, SingularError> {
        let basis = self.ops.basis;
        let d = basis.dim();
        self.band.clear();
        assemble(basis, rates, &mut self.band);
        self.band.factor()?;

        // ρ_ss: zero right-hand side, trace 1.
        self.vec.fill(C64::new(0.0, 0.0));
        self.band.solve(&mut self.vec, C64::new(1.0, 0.0));
        unvec(basis, &self.vec, &mut self.rho);
        let rho = &self.rho;
        let at = |i: usize, j: usize| rho[i * d + j];
        let a = self.ops.a.expect(at);
        let photons = self.ops.n.expect(at).re;
        let excited = self.ops.ee.expect(at).re;
        let x_mean = self.ops.x.expect(at).re;

        // ∂gρ = i L⁻¹ [X, ρ].
        self.ops.x.mul_left(&self.rho, d, &mut self.work);
        self.ops
            .x
            .mul_right_add(&self.rho, d, C64::new(-1.0, 0.0), &mut self.work);
        for w in self.work.iter_mut() {
            *w *= C64::new(0.0, 1.0);
        }
        self.solve_traceless_in_place();
        self.drho.copy_from_slice(&self.work);
        let drho = &self.drho;
        let dat = |i: usize, j: usize| drho[i * d + j];
        let da = self.ops.a.expect(dat);
        let dphotons = self.ops.n.expect(dat).re;
        let dexcited = self.ops.ee.expect(dat).re;
        let dx_mean = self.ops.x.expect(dat).re;

        // β̃ = Tr[X L⁻¹ ∂gρ].
        self.work.copy_from_slice(&self.drho);
        self.solve_traceless_in_place();
        let work = &self.work;
        let friction = self.ops.x.expect(|i, j| work[i * d + j]).re;

        // D̃ = −Re Tr[X L⁻¹ (Xρ − ⟨X⟩ρ)].
        self.ops.x.mul_left(&self.rho, d, &mut self.work);
        for (w, r) in self.work.iter_mut().zip(&self.rho) {
            *w -= x_mean * r;
        }
        self.solve_traceless_in_place();
        let work = &self.work;
        let diffusion = -self.ops.x.expect(|i, j| work[i * d + j]).re;

        Ok(SteadyState {
            a,
            abs_a_sq: a.norm_sqr(),
            photons,
            excited,
            x_mean,
            diffusion,
            friction,
            da,
            dabs_a_sq: 2.0 * (a.conj() * da).re,
            dphotons,
            dexcited,
            dx_mean,
        })
    }

    /// Replaces `self.work` (a traceless d×d operator) by L⁻¹ of it.
    fn solve_traceless_in_place(&mut self) {
        let basis = self.ops.basis;
        vectorise(basis, &self.work, &mut self.vec);
        self.band.solve(&mut self.vec, C64::new(0.0, 0.0));
        unvec(basis, &self.vec, &mut self.work);
    }
}

fn vectorise(basis: Basis, m: &[C64], v: &mut [C64]) {
    let d = basis.dim();
    for i in 0..d {
        for j in 0..d {
            v[basis.u(i, j)] = m[i * d + j];
        }
    }
}

fn unvec(basis: Basis, v: &[C64], m: &mut [C64]) {
    let d = basis.dim();
    for i in 0..d {
        for j in 0..d {
            m[i * d + j] = v[basis.u(i, j)];
        }
    }
}

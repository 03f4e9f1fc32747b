//! The master equation of the paper (its Eq. 2) in a truncated Fock basis, as a banded
//! superoperator.
//!
//! Basis of the joint space: |n, s⟩ with photon number n = 0..N−1 and atomic state
//! s ∈ {g = 0, e = 1}, at index `b = 2n + s` (d = 2N states). In the frame rotating at the
//! probe frequency, with ħ = 1 and rates in rad/s,
//!
//! ```text
//! H0 = Δcp a†a + Δap σ†σ + g (a σ† + a† σ) + ε (a + a†),   C = √(2κ) a, √(2γ) σ
//! dρ/dt = L ρ = −i (Heff ρ − ρ Heff†) + Σ C ρ C†,   Heff = H0 − (i/2) Σ C†C
//! ```
//!
//! ρ is vectorised as `u(i, j) = (d−1−i)·d + (d−1−j)`: row-major with the basis reversed,
//! so that ρ_00 (vacuum, ground state) is the last unknown — the banded solver needs the
//! unknown that carries the trace condition last. Every coupling moves i and j by at most
//! two basis steps, so the half bandwidth is 2d + 2.

use num_complex::Complex64 as C64;

const ZERO: C64 = C64::new(0.0, 0.0);

/// The truncated joint basis of N Fock states times the two-level atom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Basis {
    /// Number of Fock states N.
    pub fock: usize,
}

impl Basis {
    /// Dimension d = 2N of the joint Hilbert space.
    pub fn dim(&self) -> usize {
        2 * self.fock
    }

    /// Number of unknowns d² of the vectorised density matrix.
    pub fn unknowns(&self) -> usize {
        self.dim() * self.dim()
    }

    /// Half bandwidth of the vectorised Liouvillian.
    pub fn half_bandwidth(&self) -> usize {
        2 * self.dim() + 2
    }

    /// Position of ρ_ij in the vectorised density matrix.
    #[inline]
    pub fn u(&self, i: usize, j: usize) -> usize {
        let d = self.dim();
        (d - 1 - i) * d + (d - 1 - j)
    }

    /// Basis index of |n, s⟩.
    #[inline]
    pub fn b(n: usize, s: usize) -> usize {
        2 * n + s
    }
}

/// A sparse operator on the joint space: its nonzero entries (row, column, value).
#[derive(Clone, Debug, Default)]
pub struct SparseOp {
    /// Nonzero entries (i, k, value) of the matrix ⟨i|O|k⟩.
    pub entries: Vec<(usize, usize, C64)>,
}

impl SparseOp {
    /// ⟨O⟩ = Tr(O ρ) for ρ given by its dense matrix accessor.
    pub fn expect(&self, rho: impl Fn(usize, usize) -> C64) -> C64 {
        self.entries.iter().map(|&(i, k, v)| v * rho(k, i)).sum()
    }

    /// The product O·M for a dense d×d matrix M (row-major), into `out`.
    pub fn mul_left(&self, m: &[C64], d: usize, out: &mut [C64]) {
        out.fill(ZERO);
        for &(i, k, v) in &self.entries {
            for j in 0..d {
                out[i * d + j] += v * m[k * d + j];
            }
        }
    }

    /// The product M·O for a dense d×d matrix M (row-major), added into `out`, scaled by `s`.
    pub fn mul_right_add(&self, m: &[C64], d: usize, s: C64, out: &mut [C64]) {
        for &(k, j, v) in &self.entries {
            for i in 0..d {
                out[i * d + j] += s * m[i * d + k] * v;
            }
        }
    }
}

/// The operators of the model in the truncated basis.
#[derive(Clone, Debug)]
pub struct Operators {
    /// The basis they act on.
    pub basis: Basis,
    /// Field annihilation operator a.
    pub a: SparseOp,
    /// Photon number a†a (diagonal).
    pub n: SparseOp,
    /// Excited-state projector σ†σ (diagonal).
    pub ee: SparseOp,
    /// The coupling operator X = a†σ + σ†a (the force is −ħ∇g ⟨X⟩).
    pub x: SparseOp,
}

impl Operators {
    /// Builds a, a†a, σ†σ and X for `basis`.
    pub fn new(basis: Basis) -> Self {
        let nf = basis.fock;
        let mut a = SparseOp::default();
        let mut n_op = SparseOp::default();
        let mut ee = SparseOp::default();
        let mut x = SparseOp::default();
        for n in 0..nf {
            for s in 0..2 {
                let b = Basis::b(n, s);
                if n > 0 {
                    a.entries
                        .push((Basis::b(n - 1, s), b, C64::new((n as f64).sqrt(), 0.0)));
                }
                if n > 0 {
                    n_op.entries.push((b, b, C64::new(n as f64, 0.0)));
                }
                if s == 1 {
                    ee.entries.push((b, b, C64::new(1.0, 0.0)));
                }
            }
            if n > 0 {
                // σ†a |n, g⟩ = √n |n−1, e⟩ and its adjoint a†σ |n−1, e⟩ = √n |n, g⟩.
                let v = C64::new((n as f64).sqrt(), 0.0);
                x.entries.push((Basis::b(n - 1, 1), Basis::b(n, 0), v));
                x.entries.push((Basis::b(n, 0), Basis::b(n - 1, 1), v));
            }
        }
        Self {
            basis,
            a,
            n: n_op,
            ee,
            x,
        }
    }
}

/// The model's rates for one evaluation, all in rad/s.
#[derive(Clone, Copy, Debug)]
pub struct Rates {
    /// Δcp = ωc − ωp.
    pub delta_cp: f64,
    /// Δap = ωa − ωp.
    pub delta_ap: f64,
    /// Atom-field coupling g at the atom's position (signed).
    pub g: f64,
    /// Drive amplitude ε (real, positive).
    pub epsilon: f64,
    /// Cavity field decay rate κ.
    pub kappa: f64,
    /// Atomic dipole decay rate γ.
    pub gamma: f64,
}

impl Rates {
    /// The rates of `p` at coupling `g` \[rad/s\] and a drive of `drive` photons in the
    /// empty cavity on resonance.
    pub fn new(p: &crate::Parameters, g: f64, drive: f64) -> Self {
        Self {
            delta_cp: p.delta_cp(),
            delta_ap: p.delta_ap(),
            g,
            epsilon: p.epsilon(drive),
            kappa: p.kappa,
            gamma: p.gamma,
        }
    }
}

/// Writes the Liouvillian for `rates` into the band of `m` (which must be cleared and
/// have the basis's bandwidth), adds the trace border, and returns nothing: `m` is then
/// ready to factor.
pub fn assemble(basis: Basis, r: &Rates, m: &mut crate::banded::BorderedBand) {
    let d = basis.dim();
    let nf = basis.fock;
    // Heff as a list of nonzero entries per row.
    let mut heff: Vec<Vec<(usize, C64)>> = vec![Vec::new(); d];
    for n in 0..nf {
        for s in 0..2 {
            let b = Basis::b(n, s);
            let (nn, ss) = (n as f64, s as f64);
            let diag = C64::new(
                r.delta_cp * nn + r.delta_ap * ss,
                -(r.kappa * nn + r.gamma * ss),
            );
            heff[b].push((b, diag));
            if n + 1 < nf {
                // ε (a + a†) between |n, s⟩ and |n+1, s⟩.
                let e = C64::new(r.epsilon * (nn + 1.0).sqrt(), 0.0);
                heff[b].push((Basis::b(n + 1, s), e));
                heff[Basis::b(n + 1, s)].push((b, e));
            }
        }
        if n + 1 < nf {
            // g (a σ† + a† σ) between |n+1, g⟩ and |n, e⟩.
            let c = C64::new(r.g * ((n + 1) as f64).sqrt(), 0.0);
            heff[Basis::b(n + 1, 0)].push((Basis::b(n, 1), c));
            heff[Basis::b(n, 1)].push((Basis::b(n + 1, 0), c));
        }
    }
    // Collapse operators, real, as lists of (target, source, amplitude).
    let mut cavity_decay: Vec<(usize, usize, f64)> = Vec::new();
    for n in 1..nf {
        for s in 0..2 {
            let amp = (2.0 * r.kappa * n as f64).sqrt();
            cavity_decay.push((Basis::b(n - 1, s), Basis::b(n, s), amp));
        }
    }
    let spontaneous: Vec<(usize, usize, f64)> = (0..nf)
        .map(|n| (Basis::b(n, 0), Basis::b(n, 1), (2.0 * r.gamma).sqrt()))
        .collect();
    let minus_i = C64::new(0.0, -1.0);
    let plus_i = C64::new(0.0, 1.0);
    for i in 0..d {
        for j in 0..d {
            let row = basis.u(i, j);
            // −i Heff ρ: (i, j) ← (k, j)
            for &(k, v) in &heff[i] {
                m.add(row, basis.u(k, j), minus_i * v);
            }
            // +i ρ Heff†: (i, j) ← (i, k) with (Heff†)_kj = conj(Heff_jk)
            for &(k, v) in &heff[j] {
                m.add(row, basis.u(i, k), plus_i * v.conj());
            }
        }
    }
    // C ρ C†: ρ_ij ← C_ik ρ_kl C_jl, every pair of entries of the same collapse operator.
    for jumps in [&cavity_decay, &spontaneous] {
        for &(ti, si, ai) in jumps.iter() {
            for &(tj, sj, aj) in jumps.iter() {
                m.add(basis.u(ti, tj), basis.u(si, sj), C64::new(ai * aj, 0.0));
            }
        }
    }
    // Trace border: Tr ρ = Σ ρ_ii; the border column sits on ρ_00's row, which is last.
    for i in 0..d {
        m.set_border_row(basis.u(i, i), C64::new(1.0, 0.0));
    }
    m.set_border_col(basis.u(0, 0), C64::new(1.0, 0.0));
}

//! Helpers shared by the integration tests: an independent dense Liouvillian built with
//! nalgebra Kronecker products (no code shared with the banded assembly).
#![allow(dead_code)]

use cavity_qed::Parameters;
use nalgebra::DMatrix;
use num_complex::Complex64 as C64;

pub type M = DMatrix<C64>;

pub fn destroy(n: usize) -> M {
    let mut a = M::zeros(n, n);
    for k in 1..n {
        a[(k - 1, k)] = C64::new((k as f64).sqrt(), 0.0);
    }
    a
}

pub fn kron(a: &M, b: &M) -> M {
    a.kronecker(b)
}

/// Operators on Fock(N) ⊗ atom(g, e), in the basis order |n⟩⊗|s⟩ (index 2n + s).
#[derive(Debug)]
pub struct Ops {
    pub a: M,
    pub sm: M,
    pub x: M,
    pub id: M,
}

pub fn ops(n: usize) -> Ops {
    let a = kron(&destroy(n), &M::identity(2, 2));
    let sm = kron(&M::identity(n, n), &destroy(2));
    let x = a.adjoint() * &sm + sm.adjoint() * &a;
    Ops {
        a,
        sm,
        x,
        id: M::identity(2 * n, 2 * n),
    }
}

pub fn hamiltonian(p: &Parameters, o: &Ops, g: f64, drive: f64) -> M {
    let eps = p.epsilon(drive);
    let n_op = o.a.adjoint() * &o.a;
    let ee = o.sm.adjoint() * &o.sm;
    let c = |v: f64| C64::new(v, 0.0);
    n_op * c(p.delta_cp()) + ee * c(p.delta_ap()) + &o.x * c(g) + (&o.a + o.a.adjoint()) * c(eps)
}

/// Row-major vectorisation: vec(AρB) = (A ⊗ Bᵀ) vec(ρ).
pub fn liouvillian(p: &Parameters, o: &Ops, g: f64, drive: f64) -> M {
    let h = hamiltonian(p, o, g, drive);
    let i = C64::new(0.0, 1.0);
    let mut l = (kron(&h, &o.id) - kron(&o.id, &h.transpose())) * (-i);
    for (c, rate) in [(&o.a, p.kappa), (&o.sm, p.gamma)] {
        let c = c * C64::new((2.0 * rate).sqrt(), 0.0);
        let cdc = c.adjoint() * &c;
        l += kron(&c, &c.conjugate())
            - (kron(&cdc, &o.id) + kron(&o.id, &cdc.transpose())) * C64::new(0.5, 0.0);
    }
    l
}

/// Steady state by dense LU with the trace condition replacing the first equation.
pub fn steady_dense(l: &M, d: usize) -> M {
    let n = d * d;
    let mut m = l.clone();
    let mut rhs = nalgebra::DVector::<C64>::zeros(n);
    for c in 0..n {
        m[(0, c)] = C64::new(0.0, 0.0);
    }
    for k in 0..d {
        m[(0, k * d + k)] = C64::new(1.0, 0.0);
    }
    rhs[0] = C64::new(1.0, 0.0);
    let v = m.lu().solve(&rhs).expect("nonsingular");
    M::from_fn(d, d, |i, j| v[i * d + j])
}

pub fn expect(op: &M, rho: &M) -> C64 {
    (op * rho).trace()
}

//! The steady state and its derived coefficients, checked against analytic limits, an
//! independent dense construction, symmetry, and convergence.

mod common;
use cavity_qed::liouvillian::Rates;
use cavity_qed::{choose_fock, Parameters, Solver, FOCK_TOLERANCE};
use common::*;
use num_complex::Complex64 as C64;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn empty_cavity_limit_is_analytic() {
    let p = Parameters::default();
    let mut s = Solver::new(8);
    for drive in [0.05, 0.3, 0.6] {
        let ss = s.solve(&Rates::new(&p, 0.0, drive)).unwrap();
        let expected = C64::new(0.0, -p.epsilon(drive)) / C64::new(p.kappa, p.delta_cp());
        assert!(
            (ss.a - expected).norm() < 1e-12 * expected.norm(),
            "{} vs {}",
            ss.a,
            expected
        );
        // A coherent state: ⟨a†a⟩ = |⟨a⟩|², and the atom is not involved at g = 0.
        assert!(rel(ss.photons, expected.norm_sqr()) < 1e-9);
        assert!(ss.excited.abs() < 1e-15 && ss.x_mean.abs() < 1e-15);
    }
}

#[test]
fn parity_x_is_odd_everything_else_even() {
    let p = Parameters::default();
    let mut s = Solver::new(8);
    for f in [0.2, 0.55, 0.9, 1.0] {
        let plus = s.solve(&Rates::new(&p, f * p.g0, 0.3)).unwrap();
        let minus = s.solve(&Rates::new(&p, -f * p.g0, 0.3)).unwrap();
        assert!(rel(-minus.x_mean, plus.x_mean) < 1e-9);
        assert!(rel(minus.abs_a_sq, plus.abs_a_sq) < 1e-9);
        assert!(rel(minus.excited, plus.excited) < 1e-9);
        assert!(rel(minus.photons, plus.photons) < 1e-9);
        assert!(rel(minus.diffusion, plus.diffusion) < 1e-8);
        assert!(rel(minus.friction, plus.friction) < 1e-8);
        // ⟨a⟩ itself flips the sign of its atom-induced part; |⟨a⟩|² does not.
    }
}

#[test]
fn density_matrix_has_unit_trace_and_is_hermitian() {
    let p = Parameters::default();
    let mut s = Solver::new(8);
    let d = 16;
    for (f, drive) in [(0.9, 0.3), (0.5, 0.6), (1.0, 0.05)] {
        s.solve(&Rates::new(&p, f * p.g0, drive)).unwrap();
        let rho = s.rho();
        let trace: C64 = (0..d).map(|i| rho[i * d + i]).sum();
        assert!((trace - 1.0).norm() < 1e-13, "trace {trace}");
        for i in 0..d {
            for j in 0..d {
                assert!((rho[i * d + j] - rho[j * d + i].conj()).norm() < 1e-13);
            }
            assert!(rho[i * d + i].re > -1e-14, "negative population at {i}");
        }
    }
}

#[test]
fn banded_solver_matches_an_independent_dense_liouvillian() {
    let p = Parameters::default();
    let n = 6;
    let o = ops(n);
    let mut s = Solver::new(n);
    for (f, drive) in [(0.9, 0.3), (0.35, 0.6), (1.0, 0.15)] {
        let g = f * p.g0;
        let l = liouvillian(&p, &o, g, drive);
        let rho = steady_dense(&l, 2 * n);
        let ss = s.solve(&Rates::new(&p, g, drive)).unwrap();
        let dense_a = expect(&o.a, &rho);
        assert!(
            (ss.a - dense_a).norm() < 1e-11 * dense_a.norm(),
            "{} vs {}",
            ss.a,
            dense_a
        );
        assert!(rel(ss.x_mean, expect(&o.x, &rho).re) < 1e-11);
        assert!(rel(ss.excited, expect(&(o.sm.adjoint() * &o.sm), &rho).re) < 1e-11);
        // The derivative: central difference of the dense steady state.
        let dg = 1e-5 * p.g0;
        let up = steady_dense(&liouvillian(&p, &o, g + dg, drive), 2 * n);
        let down = steady_dense(&liouvillian(&p, &o, g - dg, drive), 2 * n);
        let dx = (expect(&o.x, &up).re - expect(&o.x, &down).re) / (2.0 * dg);
        assert!(
            rel(ss.dx_mean, dx) < 1e-6,
            "d<X>/dg {} vs {}",
            ss.dx_mean,
            dx
        );
    }
}

#[test]
fn diffusion_is_positive_everywhere_in_the_mode() {
    let p = Parameters::default();
    for drive in [0.05, 0.15, 0.3, 0.6] {
        let mut s = Solver::new(choose_fock(&p, drive).unwrap().fock_states);
        for k in 1..=50 {
            let ss = s
                .solve(&Rates::new(&p, k as f64 / 50.0 * p.g0, drive))
                .unwrap();
            assert!(
                ss.diffusion > 0.0,
                "D̃ = {} at g/g0 = {}, drive {drive}",
                ss.diffusion,
                k as f64 / 50.0
            );
        }
    }
}

#[test]
fn friction_changes_sign_near_the_dressed_state_resonance() {
    // β̃ > 0 (damping) on one side of the lower dressed-state resonance, < 0 on the other.
    let p = Parameters::default();
    let mut s = Solver::new(8);
    let signs: Vec<f64> = (1..=40)
        .map(|k| {
            s.solve(&Rates::new(&p, k as f64 / 40.0 * p.g0, 0.3))
                .unwrap()
                .friction
                .signum()
        })
        .collect();
    assert!(signs.contains(&1.0) && signs.contains(&-1.0), "{signs:?}");
}

#[test]
fn fock_truncation_is_converged_where_chosen() {
    let p = Parameters::default();
    for drive in [0.05, 0.3, 0.6] {
        let choice = choose_fock(&p, drive).unwrap();
        assert!(choice.automatic && choice.change_to_next < FOCK_TOLERANCE);
        // Two more states still agree to the tolerance (the check is not fooled by one step).
        let mut a = Solver::new(choice.fock_states);
        let mut b = Solver::new(choice.fock_states + 2);
        for f in [0.6, 0.9, 1.0] {
            let r = Rates::new(&p, f * p.g0, drive);
            let (x, y) = (a.solve(&r).unwrap(), b.solve(&r).unwrap());
            assert!(rel(x.photons, y.photons) < 10.0 * FOCK_TOLERANCE);
            assert!(rel(x.x_mean, y.x_mean) < 10.0 * FOCK_TOLERANCE);
        }
    }
    // Larger drives need more photons.
    assert!(choose_fock(&p, 0.6).unwrap().fock_states > choose_fock(&p, 0.05).unwrap().fock_states);
    // A fixed truncation that is too small is rejected with the number that would do.
    let small = Parameters {
        fock_states: Some(4),
        ..p
    };
    let e = choose_fock(&small, 0.6).unwrap_err();
    assert_eq!(e.name, "fock_states");
    assert!(e.allowed.contains(">="), "{}", e.allowed);
}

//! Friction checked against its definition: integrate the master equation while g is
//! ramped slowly, and compare the lag of ⟨X⟩ behind its steady state with ġ·β̃.

mod common;
use cavity_qed::liouvillian::Rates;
use cavity_qed::{Parameters, Solver};
use common::*;
use nalgebra::DVector;
use num_complex::Complex64 as C64;

#[test]
fn lag_of_x_under_a_slow_ramp_equals_gdot_times_friction() {
    let p = Parameters::default();
    let n = 6;
    let d = 2 * n;
    let o = ops(n);
    let drive = 0.3;
    // Two couplings: one where β̃ damps and one where it heats.
    for g_mid_frac in [0.7, 0.95] {
        let g_mid = g_mid_frac * p.g0;
        // L(g) = L0 + g·LX exactly (the Hamiltonian is linear in g).
        let l0 = liouvillian(&p, &o, 0.0, drive);
        let lx = liouvillian(&p, &o, 1.0, drive) - &l0;
        let mut solver = Solver::new(n);
        let beta = solver
            .solve(&Rates::new(&p, g_mid, drive))
            .unwrap()
            .friction;
        // Ramp so the first-order lag is ~1e-3 of ⟨X⟩ (second-order terms ~1e-3 of it).
        let gdot = 2e12; // rad/s²
        let t_settle = 1.5e-6; // s: many relaxation times of the slowest mode
        let g_start = g_mid - gdot * t_settle;
        let mut rho = {
            let r = steady_dense(&liouvillian(&p, &o, g_start, drive), d);
            DVector::from_iterator(
                d * d,
                (0..d)
                    .flat_map(|i| (0..d).map(move |j| (i, j)))
                    .map(|(i, j)| r[(i, j)]),
            )
        };
        let dt = 2e-10;
        let steps = (t_settle / dt).round() as usize;
        let deriv = |t: f64, v: &DVector<C64>| -> DVector<C64> {
            let g = g_start + gdot * t;
            &l0 * v + (&lx * v) * C64::new(g, 0.0)
        };
        let mut t = 0.0;
        for _ in 0..steps {
            let k1 = deriv(t, &rho);
            let k2 = deriv(t + dt / 2.0, &(&rho + &k1 * C64::new(dt / 2.0, 0.0)));
            let k3 = deriv(t + dt / 2.0, &(&rho + &k2 * C64::new(dt / 2.0, 0.0)));
            let k4 = deriv(t + dt, &(&rho + &k3 * C64::new(dt, 0.0)));
            rho += (k1 + k2 * C64::new(2.0, 0.0) + k3 * C64::new(2.0, 0.0) + k4)
                * C64::new(dt / 6.0, 0.0);
            t += dt;
        }
        let g_end = g_start + gdot * t;
        let r = nalgebra::DMatrix::from_fn(d, d, |i, j| rho[i * d + j]);
        let x_dyn = expect(&o.x, &r).re;
        let x_ss = solver.solve(&Rates::new(&p, g_end, drive)).unwrap().x_mean;
        let lag = x_dyn - x_ss;
        let expected = gdot * beta;
        assert!(
            (lag - expected).abs() < 0.02 * expected.abs(),
            "g/g0 = {g_mid_frac}: lag {lag:.6e} vs ġβ̃ = {expected:.6e}"
        );
    }
}

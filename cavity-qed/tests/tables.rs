//! Coefficient tables: interpolation error against direct solves, the potential against
//! an independent quadrature, and the position-dependent mechanics against finite
//! differences.

use cavity_qed::liouvillian::Rates;
use cavity_qed::{
    antinode_map, choose_fock, CoefficientTable, Mechanics, Mode, Parameters, Solver, HBAR,
};

#[test]
fn interpolation_error_is_below_one_part_per_million() {
    let p = Parameters::default();
    for drive in [0.05, 0.15, 0.3, 0.6] {
        let table = CoefficientTable::new(&p, drive).unwrap();
        let mut s = Solver::new(table.fock().fock_states);
        let (mut worst_x, mut worst_t, mut max_x, mut max_t) = (0f64, 0f64, 0f64, 0f64);
        let (mut worst_e, mut max_e, mut worst_a, mut max_a) = (0f64, 0f64, 0f64, 0f64);
        let (mut worst_d_rel, mut worst_b, mut max_b) = (0f64, 0f64, 0f64);
        let probes = 2001;
        for i in 0..probes {
            // Off-grid points (an irrational offset), the sign of g alternating.
            let f = (i as f64 + 0.6180339887) / probes as f64;
            let g = if i % 2 == 0 { f * p.g0 } else { -f * p.g0 };
            let exact = s.solve(&Rates::new(&p, g, drive)).unwrap();
            let c = table.at(g);
            worst_x = worst_x.max((c.x_mean - exact.x_mean).abs());
            worst_t = worst_t.max((c.abs_a_sq - exact.abs_a_sq).abs());
            max_x = max_x.max(exact.x_mean.abs());
            max_t = max_t.max(exact.abs_a_sq);
            // Pointwise too, wherever the value is not itself tiny.
            if exact.x_mean.abs() > 1e-3 * max_x {
                assert!(
                    ((c.x_mean - exact.x_mean) / exact.x_mean).abs() < 1e-6,
                    "⟨X⟩ at g/g0 = {f}, drive {drive}"
                );
            }
            assert!(
                ((c.abs_a_sq - exact.abs_a_sq) / exact.abs_a_sq).abs() < 1e-6,
                "T at g/g0 = {f}, drive {drive}"
            );
            assert!(
                ((c.diffusion - exact.diffusion) / exact.diffusion).abs() < 1e-5,
                "D̃ at g/g0 = {f}"
            );
            worst_d_rel =
                worst_d_rel.max(((c.diffusion - exact.diffusion) / exact.diffusion).abs());
            worst_b = worst_b.max((c.friction - exact.friction).abs());
            max_b = max_b.max(exact.friction.abs());
            worst_e = worst_e.max((c.excited - exact.excited).abs());
            worst_a = worst_a.max((c.a - exact.a).norm());
            max_a = max_a.max(exact.a.norm());
            max_e = max_e.max(exact.excited);
        }
        // The README's table of interpolation errors is this line's output
        // (`cargo test --release -p cavity-qed --test tables -- --nocapture`).
        eprintln!(
            "interpolation error, drive {drive}, {probes} off-grid points: <X> {:.1e}, |<a>|^2 {:.1e}, D~ pointwise {:.1e}, beta~ {:.1e} (of the largest value)",
            worst_x / max_x,
            worst_t / max_t,
            worst_d_rel,
            worst_b / max_b
        );
        assert!(worst_x < 1e-6 * max_x && worst_t < 1e-6 * max_t && worst_e < 1e-6 * max_e);
        assert!(worst_b < 1e-5 * max_b, "β̃: {worst_b:e} of {max_b:e}");
        assert!(worst_a < 1e-6 * max_a, "<a>: {worst_a:e} of {max_a:e}");
    }
}

#[test]
fn potential_matches_gauss_legendre_quadrature_of_direct_solves() {
    let p = Parameters::default();
    let drive = 0.3;
    let table = CoefficientTable::new(&p, drive).unwrap();
    let mut s = Solver::new(choose_fock(&p, drive).unwrap().fock_states);
    // 64-point composite 4-point Gauss-Legendre on [0, g0].
    let nodes = [
        (-0.861136311594053, 0.347854845137454),
        (-0.339981043584856, 0.652145154862546),
        (0.339981043584856, 0.652145154862546),
        (0.861136311594053, 0.347854845137454),
    ];
    let panels = 64;
    let h = p.g0 / panels as f64;
    let mut u = 0.0;
    for k in 0..panels {
        let mid = (k as f64 + 0.5) * h;
        for (x, w) in nodes {
            let g = mid + 0.5 * h * x;
            u += 0.5 * h * w * s.solve(&Rates::new(&p, g, drive)).unwrap().x_mean;
        }
    }
    u *= HBAR;
    let tab = table.potential_at(p.g0);
    assert!(
        ((tab - u) / u).abs() < 1e-6,
        "U(g0): table {tab:e}, quadrature {u:e}"
    );
    assert!(u < 0.0, "the potential is attractive");
    assert_eq!(
        table.potential_at(-0.4 * p.g0),
        table.potential_at(0.4 * p.g0)
    );
}

#[test]
fn force_is_minus_the_gradient_of_the_potential() {
    let p = Parameters::default();
    let table = CoefficientTable::new(&p, 0.3).unwrap();
    let mech = Mechanics::new(&p, &table);
    let u = |r: [f64; 3]| table.potential_at(mech.mode.coupling(r).0);
    for r in [
        [10e-9, 3e-6, -2e-6],
        [-40e-9, -6e-6, 5e-6],
        [100e-9, 1e-6, 9e-6],
    ] {
        let local = mech.at(r);
        for axis in 0..3 {
            let step = if axis == 0 { 1e-11 } else { 1e-9 };
            let (mut a, mut b) = (r, r);
            a[axis] += step;
            b[axis] -= step;
            let numeric = -(u(a) - u(b)) / (2.0 * step);
            let f = local.force[axis];
            assert!(
                (f - numeric).abs()
                    < 1e-5
                        * f.abs()
                            .max(1e-3 * local.force.iter().map(|v| v.abs()).fold(0.0, f64::max)),
                "axis {axis} at {r:?}: {f:e} vs {numeric:e}"
            );
        }
    }
}

#[test]
fn gradient_of_g_matches_finite_differences_and_tensors_are_consistent() {
    let p = Parameters::default();
    let mode = Mode::new(&p);
    let r = [73e-9, 4.1e-6, -2.3e-6];
    let (_, grad) = mode.coupling(r);
    for axis in 0..3 {
        let step = 1e-12;
        let (mut a, mut b) = (r, r);
        a[axis] += step;
        b[axis] -= step;
        let numeric = (mode.coupling(a).0 - mode.coupling(b).0) / (2.0 * step);
        assert!(
            (grad[axis] - numeric).abs() < 1e-6 * grad[axis].abs(),
            "axis {axis}"
        );
    }
    let table = CoefficientTable::new(&p, 0.3).unwrap();
    let local = Mechanics::new(&p, &table).at(r);
    let d = local.diffusion_tensor();
    let beta = local.friction_tensor();
    // Symmetric; recoil part has trace ħ²k²γ⟨σ†σ⟩ (Tr Q = 1).
    let gg: f64 = local.grad_g.iter().map(|v| v * v).sum();
    let trace = d[0][0] + d[1][1] + d[2][2];
    let expected = local.dipole_diffusion_scale * gg + local.recoil_diffusion;
    assert!((trace - expected).abs() < 1e-12 * expected);
    for i in 0..3 {
        for j in 0..3 {
            assert!((d[i][j] - d[j][i]).abs() <= 1e-15 * d[i][j].abs());
            assert!((beta[i][j] - beta[j][i]).abs() <= 1e-15 * beta[i][j].abs());
        }
    }
}

#[test]
fn antinode_transmission_peaks_off_axis_near_the_dressed_state_resonance() {
    let p = Parameters::default();
    let table = CoefficientTable::new(&p, 0.3).unwrap();
    let map = antinode_map(&Mode::new(&p), &table, 2.0 * p.waist, 2001);
    let peak = map
        .iter()
        .max_by(|a, b| a.transmission.total_cmp(&b.transmission))
        .unwrap();
    let g_peak = p.g0 * (-(peak.rho / p.waist).powi(2)).exp();
    assert!(
        peak.rho > 0.0 && (0.8..0.97).contains(&(g_peak / p.g0)),
        "peak at g/g0 = {}",
        g_peak / p.g0
    );
    // The potential is deepest on axis and vanishes far out.
    assert!(
        map[0].potential < map[1000].potential
            && map[2000].potential.abs() < 1e-3 * map[0].potential.abs()
    );
}

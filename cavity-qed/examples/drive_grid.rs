//! How the coefficient surface's drive grid was chosen (README, "The drive as a
//! continuous input"): the error of local Lagrange interpolation in the drive alone, from
//! direct solves at the nodes to direct solves at 80 drives in (0, N_MAX] × 12 couplings,
//! each error relative to the quantity's largest magnitude over those couplings.
//!
//! `cargo run --release -p cavity-qed --example drive_grid -- [c] [intervals] [n|u] [pin]`
//! (defaults 0.3 32 u pin: the grid of `cavity_qed::surface`). Nodes are uniform in
//! u = ln(1 + n/c) on [0, 5] (the lowest at 1e-4); `n` interpolates in n instead of u;
//! `nopin` leaves the paper's levels off the grid. The quantities interpolated are q/n
//! and ⟨a⟩/√n.

use cavity_qed::liouvillian::Rates;
use cavity_qed::{choose_fock, Parameters, Solver};
use rayon::prelude::*;

const N_MAX: f64 = 5.0;
const NAMES: [&str; 8] = [
    "<X>", "D~", "beta~", "<s+s>", "Re<a>", "Im<a>", "|<a>|^2", "<a+a>",
];
const ODD: [bool; 8] = [false, false, false, false, true, true, false, false];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let c: f64 = args.get(1).map_or(0.3, |s| s.parse().unwrap());
    let intervals: usize = args.get(2).map_or(32, |s| s.parse().unwrap());
    let in_u = args.get(3).is_none_or(|s| s != "n");
    let pin = args.get(4).is_none_or(|s| s != "nopin");
    let p = Parameters::default();
    let gs: Vec<f64> = [
        0.05, 0.2, 0.5, 0.7, 0.8, 0.85, 0.88, 0.9, 0.92, 0.95, 0.97, 1.0,
    ]
    .iter()
    .map(|f| f * p.g0)
    .collect();
    let scaled = |n: f64| -> Vec<[f64; 8]> {
        let mut s = Solver::new(choose_fock(&p, n).unwrap().fock_states);
        gs.iter()
            .map(|&g| {
                let e = s.solve(&Rates::new(&p, g, n)).unwrap();
                let q = [
                    e.x_mean,
                    e.diffusion,
                    e.friction,
                    e.excited,
                    e.a.re,
                    e.a.im,
                    e.abs_a_sq,
                    e.photons,
                ];
                std::array::from_fn(|i| q[i] / if ODD[i] { n.sqrt() } else { n })
            })
            .collect()
    };
    let du = (N_MAX / c).ln_1p() / intervals as f64;
    let mut nodes: Vec<f64> = (0..=intervals)
        .map(|j| c * (j as f64 * du).exp_m1())
        .collect();
    nodes[0] = 1e-4;
    nodes[intervals] = N_MAX;
    if pin {
        for level in [0.05, 0.15, 0.3, 0.6] {
            nodes[((level / c).ln_1p() / du).round() as usize] = level;
        }
    }
    let x = |n: f64| if in_u { (n / c).ln_1p() } else { n };
    let tests: Vec<f64> = (0..80)
        .map(|i| N_MAX * ((i as f64 + 0.618034) / 80.0).powi(2))
        .collect();
    let exact: Vec<_> = tests.par_iter().map(|&n| scaled(n)).collect();
    let at_nodes: Vec<_> = nodes.par_iter().map(|&n| scaled(n)).collect();
    for stencil in [6usize, 8, 10] {
        let mut worst = [0f64; 8];
        let mut worst_at = [0f64; 8];
        for (t, &n) in tests.iter().enumerate() {
            let below = nodes.partition_point(|&m| m <= n).saturating_sub(1);
            let first = below
                .saturating_sub(stencil / 2 - 1)
                .min(nodes.len() - stencil);
            let xs: Vec<f64> = nodes[first..first + stencil]
                .iter()
                .map(|&m| x(m))
                .collect();
            let w: Vec<f64> = (0..stencil)
                .map(|a| {
                    (0..stencil)
                        .filter(|&b| b != a)
                        .map(|b| (x(n) - xs[b]) / (xs[a] - xs[b]))
                        .product()
                })
                .collect();
            for q in 0..8 {
                let scale = exact[t].iter().map(|v| v[q].abs()).fold(0.0, f64::max);
                for gi in 0..gs.len() {
                    let v: f64 = (0..stencil)
                        .map(|i| w[i] * at_nodes[first + i][gi][q])
                        .sum();
                    let e = (v - exact[t][gi][q]).abs() / scale;
                    if e > worst[q] {
                        (worst[q], worst_at[q]) = (e, n);
                    }
                }
            }
        }
        println!(
            "c {c}, {intervals} intervals, in {}, {}pinned, degree {}:",
            if in_u { "u" } else { "n" },
            if pin { "" } else { "not " },
            stencil - 1
        );
        for q in 0..8 {
            println!(
                "  {:8} {:.1e} (at n = {:.3})",
                NAMES[q], worst[q], worst_at[q]
            );
        }
    }
}

//! Criterion benchmarks of the physics core: one steady state with D̃ and β̃, one full
//! coefficient table, a table lookup, and the mechanics at a position.
//!
//! `cargo bench -p cavity-qed`; the QuTiP peer comparison is `scripts/bench_qutip.py`.

use cavity_qed::liouvillian::Rates;
use cavity_qed::{CoefficientTable, Mechanics, Parameters, Solver};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn steady_state(c: &mut Criterion) {
    let p = Parameters::default();
    for fock in [7, 8] {
        let mut solver = Solver::new(fock);
        let r = Rates::new(&p, 0.9 * p.g0, 0.3);
        c.bench_function(&format!("steady state + D + beta, N={fock}"), |b| {
            b.iter(|| black_box(solver.solve(black_box(&r)).unwrap()))
        });
    }
}

fn table(c: &mut Criterion) {
    let p = Parameters::default();
    let mut group = c.benchmark_group("table build");
    group.sample_size(10);
    for drive in [0.05, 0.3, 0.6] {
        group.bench_function(format!("drive {drive}"), |b| {
            b.iter(|| black_box(CoefficientTable::new(&p, black_box(drive)).unwrap()))
        });
    }
    group.finish();
}

fn lookups(c: &mut Criterion) {
    let p = Parameters::default();
    let table = CoefficientTable::new(&p, 0.3).unwrap();
    let gs: Vec<f64> = (0..1024)
        .map(|i| p.g0 * ((i * 7919) % 1024) as f64 / 1024.0)
        .collect();
    c.bench_function("all coefficients at g (table)", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(table.at(black_box(gs[i])))
        })
    });
    // Successive g along a path, as the integrator meets them (the table stays in L1).
    let path: Vec<f64> = (0..1024)
        .map(|i| p.g0 * (0.5 + 0.4 * (i as f64 / 1024.0 * std::f64::consts::TAU).sin()))
        .collect();
    c.bench_function("all coefficients at g (table), successive g", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(table.at(black_box(path[i])))
        })
    });
    let mech = Mechanics::new(&p, &table);
    let rs: Vec<[f64; 3]> = (0..1024)
        .map(|i| {
            let f = i as f64 / 1024.0;
            [
                40e-9 * (f - 0.5),
                10e-6 * (f * 13.0).sin(),
                10e-6 * (f * 7.0).cos(),
            ]
        })
        .collect();
    c.bench_function("force + friction + diffusion at r", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(mech.at(black_box(rs[i])))
        })
    });
}

criterion_group!(benches, steady_state, table, lookups);
criterion_main!(benches);

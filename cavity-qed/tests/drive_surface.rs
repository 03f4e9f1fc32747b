//! The coefficient surface (the drive as a continuous input): accuracy at random drives
//! and couplings against direct solves, bounded memory whatever the drive sequence, and a
//! plant whose drive changes every step (deterministic, restorable, exact at the nodes).

use cavity_qed::cache::{cached_tables, CAPACITY};
use cavity_qed::liouvillian::Rates;
use cavity_qed::params::MAX_DRIVE;
use cavity_qed::surface::{drive_nodes, pinned_levels, NODES};
use cavity_qed::{
    choose_fock, shared_surface, shared_table, MotionMode, Parameters, Plant, PlantParameters,
    Solver, DEFAULT_INTERVALS,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

#[test]
fn coefficients_at_random_drives_and_couplings_match_direct_solves() {
    let p = Parameters::default();
    let surface = shared_surface(&p, DEFAULT_INTERVALS).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let nodes = drive_nodes(&p);
    // Random drives over the whole range, denser at low drive (n = 20 v², v uniform), and
    // the hard places: just beside a node, just above the lowest node, tiny drives, the
    // top of the range and beside the probe reading's hi.
    let mut drives: Vec<f64> = (0..40)
        .map(|_| MAX_DRIVE * rng.gen::<f64>().powi(2))
        .collect();
    drives.extend([
        1e-5,
        2e-4,
        0.3 + 1e-9,
        0.05 - 1e-9,
        MAX_DRIVE - 1e-3,
        nodes[7] * 1.001,
        9.35,
    ]);
    // Worst errors: ⟨X⟩, |⟨a⟩|², ⟨σ†σ⟩, ⟨a⟩, ⟨a†a⟩, U (of the largest magnitude over g at
    // that drive), D̃ pointwise, β̃ (of the largest).
    // The couplings of each drive drawn first, in order, so the drives can be checked in
    // parallel (each is independent: 31 direct solves and its table).
    let cases: Vec<(usize, f64, Vec<f64>)> = drives
        .iter()
        .enumerate()
        .map(|(d, &drive)| {
            let mut points: Vec<f64> = (0..=10).map(|i| p.g0 * i as f64 / 10.0).collect();
            points.extend((0..20).map(|_| p.g0 * rng.gen_range(-1.0..1.0)));
            (d, drive, points)
        })
        .collect();
    let check = |&(d, drive, ref points): &(usize, f64, Vec<f64>)| -> [(f64, f64); 8] {
        let mut worst = [0f64; 8];
        let mut worst_at = [0f64; 8];
        let table = surface.at_drive(drive).unwrap();
        assert!(!table.is_node());
        let mut s = Solver::new(choose_fock(&p, drive).unwrap().fock_states);
        let exact: Vec<_> = points
            .iter()
            .map(|&g| s.solve(&Rates::new(&p, g, drive)).unwrap())
            .collect();
        let max = |f: &dyn Fn(&cavity_qed::SteadyState) -> f64| {
            exact.iter().map(|e| f(e).abs()).fold(0.0, f64::max)
        };
        let scale = [
            max(&|e| e.x_mean),
            max(&|e| e.abs_a_sq),
            max(&|e| e.excited),
            max(&|e| e.a.norm()),
            max(&|e| e.photons),
            max(&|e| e.friction),
        ];
        for (&g, e) in points.iter().zip(&exact) {
            let c = table.at(g);
            let errs = [
                (c.x_mean - e.x_mean).abs() / scale[0],
                (c.abs_a_sq - e.abs_a_sq).abs() / scale[1],
                (c.excited - e.excited).abs() / scale[2],
                (c.a - e.a).norm() / scale[3],
                (c.photons - e.photons).abs() / scale[4],
                0.0,
                if e.diffusion > 0.0 {
                    ((c.diffusion - e.diffusion) / e.diffusion).abs()
                } else {
                    c.diffusion.abs()
                },
                (c.friction - e.friction).abs() / scale[5],
            ];
            for (i, &err) in errs.iter().enumerate() {
                if err > worst[i] {
                    worst[i] = err;
                    worst_at[i] = drive;
                }
            }
            let tag = format!("drive {drive}, g/g0 = {}", g / p.g0);
            assert!(errs[..5].iter().all(|&x| x < 1e-6), "{tag}: {errs:?}");
            assert!(errs[6] < 1e-5 && errs[7] < 1e-5, "{tag}: {errs:?}");
            // Pointwise where the value is not itself tiny.
            if e.x_mean.abs() > 1e-3 * scale[0] {
                let rel = ((c.x_mean - e.x_mean) / e.x_mean).abs();
                assert!(rel < 1e-6, "⟨X⟩ pointwise {rel:e}, {tag}");
            }
            let rel_t = ((c.abs_a_sq - e.abs_a_sq) / e.abs_a_sq).abs();
            assert!(rel_t < 1e-6, "T pointwise {rel_t:e}, {tag}");
        }
        // U against the table at this drive built directly (the reference the former
        // one-table-per-drive plant used), at a few drives (each is a table build).
        if d % 4 == 0 {
            let direct = shared_table(&p, drive, DEFAULT_INTERVALS).unwrap();
            let u_scale = direct.potential_at(p.g0).abs();
            for &g in points {
                let err = (table.potential_at(g) - direct.potential_at(g)).abs() / u_scale;
                if err > worst[5] {
                    worst[5] = err;
                    worst_at[5] = drive;
                }
                assert!(
                    err < 1e-6,
                    "U at drive {drive}, g/g0 = {}: {err:e}",
                    g / p.g0
                );
            }
        }
        std::array::from_fn(|i| (worst[i], worst_at[i]))
    };
    let per_drive: Vec<[(f64, f64); 8]> = cases.par_iter().map(check).collect();
    // The worst over all drives, the first drive that reached it (as a serial loop).
    let mut worst = [0f64; 8];
    let mut worst_at = [0f64; 8];
    for w in &per_drive {
        for (i, &(err, at)) in w.iter().enumerate() {
            if err > worst[i] {
                worst[i] = err;
                worst_at[i] = at;
            }
        }
    }
    // The README's accuracy line is this output
    // (`cargo test --release -p cavity-qed --test drive_surface -- --nocapture`).
    let names = [
        "<X>",
        "|<a>|^2",
        "<s+s>",
        "<a>",
        "<a+a>",
        "U",
        "D~ pointwise",
        "beta~",
    ];
    for ((name, e), at) in names.iter().zip(worst).zip(worst_at) {
        eprintln!(
            "surface, {} random drives: {name} max error {e:.1e} (at n = {at:.4})",
            drives.len()
        );
    }
}

#[test]
fn the_paper_levels_are_nodes_with_their_own_tables() {
    let p = Parameters::default();
    let surface = shared_surface(&p, DEFAULT_INTERVALS).unwrap();
    for level in pinned_levels(&p) {
        let t = surface.at_drive(level).unwrap();
        assert!(t.is_node(), "{level}");
        let direct = shared_table(&p, level, DEFAULT_INTERVALS).unwrap();
        for i in 0..=50 {
            let g = p.g0 * (i as f64 / 50.0 - 0.3);
            assert_eq!(t.at(g), direct.at(g), "drive {level}, g {g}");
        }
    }
}

#[test]
fn ten_thousand_distinct_drives_do_not_grow_the_caches() {
    let p = PlantParameters {
        motion: MotionMode::Frozen,
        drop: None,
        position: [0.0, 3e-6, 0.0],
        ..PlantParameters::default()
    };
    let mut plant = Plant::new(p, 0.05).unwrap();
    let surface = shared_surface(&p.cavity, p.table_intervals).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for i in 0..10_000 {
        let drive = if i % 2 == 0 {
            rng.gen_range(0.0..5.0)
        } else {
            0.05 + 0.55 * rng.gen::<f64>()
        };
        plant.step(drive, 1e-6).unwrap();
        assert!(surface.built() <= NODES);
    }
    assert!(surface.built() <= NODES);
    assert!(surface.bytes() <= surface.max_bytes());
    assert!(cached_tables() <= CAPACITY);
    eprintln!(
        "after 10^4 drives: {} node tables, {:.1} MB of at most {:.1} MB; {} tables in the table cache",
        surface.built(),
        surface.bytes() as f64 / 1e6,
        surface.max_bytes() as f64 / 1e6,
        cached_tables()
    );
}

#[test]
fn a_plant_with_a_drive_changing_every_step_is_deterministic_and_restorable() {
    let p = PlantParameters {
        drop: None,
        position: [40e-9, 3e-6, 2e-6],
        velocity: [0.01, 0.03, -0.02],
        ..PlantParameters::default()
    };
    let drive = |k: usize| 0.325 + 0.275 * (k as f64 * 2e-6 * std::f64::consts::PI * 5.0).sin();
    let run = |from: Option<(usize, cavity_qed::PlantState)>| {
        let (start, mut plant) = match from {
            None => (0, Plant::new(p, drive(0)).unwrap()),
            Some((k, s)) => (k, Plant::from_state(p, &s).unwrap()),
        };
        let mut out = Vec::new();
        let mut saved = None;
        for k in start..200 {
            if k == 100 {
                saved = Some(plant.state());
            }
            plant.step(drive(k), 1e-6).unwrap();
            out.push((
                plant.position().map(f64::to_bits),
                plant.sample().transmission.to_bits(),
            ));
        }
        (out, saved)
    };
    let (a, saved) = run(None);
    let (b, _) = run(None);
    assert_eq!(a, b);
    let (c, _) = run(Some((100, saved.unwrap())));
    assert_eq!(&a[100..], &c[..]);
}

#[test]
fn threads_meeting_the_same_nodes_never_wait_on_each_other_forever() {
    // Off the pool, a table is solved in parallel on it; a worker that waited for that
    // table's slot while holding the build's tasks on its stack hung two tests of this
    // file for good. Here, for several fresh cavities (fresh tables), one thread builds
    // a stencil of nodes in parallel while another asks for the same nodes one by one,
    // directly and through the surface, at once; all must finish.
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for k in 0..6 {
            let p = Parameters {
                waist: 14e-6 * (1.0 + 1e-3 * (k + 1) as f64),
                ..Parameters::default()
            };
            let surface = shared_surface(&p, 40).unwrap();
            let nodes = drive_nodes(&p);
            let between = 0.5 * (nodes[9] + nodes[10]);
            std::thread::scope(|s| {
                s.spawn(|| surface.at_drive(between).unwrap());
                s.spawn(|| {
                    for &n in &nodes[6..14] {
                        shared_table(&p, n, 40).unwrap();
                        surface.at_drive(n).unwrap();
                    }
                });
            });
        }
        done.send(()).unwrap();
    });
    finished
        .recv_timeout(std::time::Duration::from_secs(300))
        .expect("two threads building the same drive nodes waited on each other forever");
}

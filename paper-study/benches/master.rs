//! What the co-simulation master costs, measured against a peer run in the same process.
//!
//! ```text
//! cargo xtask fmu                          # packages the FMUs into target/fmu/
//! cargo bench -p composer --bench master [-- --steps 200000 --reps 7 --seeds 24]
//!                                        [--only ring|loop] [--fmu-dir DIR]
//! ```
//!
//! `--fmu-dir` takes the FMUs from another folder than `target/fmu/` (to compare two
//! builds in one session).
//!
//! 1. **Overhead per FMU per step, trivial FMUs.** N `Fmi2Example` FMUs (k = 1 s⁻¹,
//!    x0 = 1, so x stays near 1 in the ring and no subnormal arithmetic creeps in) in a
//!    ring, `x` of one into `u` of the next, stepped at 1 µs by [`Master::run`] with
//!    Gauss–Seidel (and Jacobi). The peer run steps the same instances in a tight loop
//!    of bare `fmi2DoStep` calls through `fmi2-import`'s function table, alternating
//!    with the master's segments (the master's experiment is moved on, so both continue
//!    the FMUs' clocks). overhead = (master − peer) / (N · steps): the pulls
//!    (fmi2GetReal + fmi2SetReal per connection, the FMU's side of them included), the
//!    safe API's status and log bookkeeping, and the master's loop. A third segment, the
//!    floor, makes the same get, set and doStep calls raw: less the peer, it is the
//!    FMU's own cost of the get and set, which no master avoids. Also: the same
//!    through [`run::run`] (the CSV of one column into a sink), i.e. what `composer run`
//!    pays per step apart from the file.
//! 2. **The real 3D closed loop.** [`paper_study::run_drop`] with [`Setting::three_d`]
//!    against `examples/WaitCycle3D.mo` through [`run::run`] (the packaged AtomCavity
//!    and FeedbackController FMUs, `--record plant.rho` into a sink), the same seeds in
//!    turn, both checked to give the same trigger and end times. The FMUs' instantiation
//!    and initialisation per drop is timed on its own too (a master built, initialised
//!    and dropped), and the ratio printed without it.
//!
//! Times are medians over repetitions; ratios are taken within one repetition, so a
//! change of the machine's load between repetitions cancels.

use composer::run::{self, RunOptions};
use cosim_master::fmus::FmuCache;
use cosim_master::Experiment;
use cosim_system::{self as system, SearchPath, System};
use fmi2_import::sys::{fmi2Component, fmi2OK};
use fmi2_import::Fmu;
use paper_study::{run_drop, Setting};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

const H: f64 = 1e-6;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the crate lies in the workspace")
        .to_path_buf()
}

/// The packaged FMUs' folder; exits with the fix if one is missing.
fn fmu_dir() -> PathBuf {
    let dir = std::env::args()
        .skip_while(|a| a != "--fmu-dir")
        .nth(1)
        .map_or_else(|| root().join("target/fmu"), PathBuf::from);
    for name in ["Fmi2Example", "AtomCavity", "FeedbackController"] {
        let p = dir.join(format!("{name}.fmu"));
        if !p.exists() {
            eprintln!(
                "error: {} is missing: package the FMUs first with `cargo xtask fmu`",
                p.display()
            );
            std::process::exit(1);
        }
    }
    dir
}

/// `--name value` from the command line (cargo bench adds `--bench`, ignored).
fn arg(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name} takes a whole number, not {v}"))
        })
        .unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The ring of `n` example FMUs as a system file.
fn ring_source(n: usize) -> String {
    let mut s = format!("model Ring{n} \"{n} example FMUs in a ring\"\n");
    for i in 0..n {
        s += &format!("  Fmi2Example c{i}(k = 1, x0 = 1);\n");
    }
    s += "equation\n";
    for i in 0..n {
        s += &format!("  connect(c{i}.x, c{}.u);\n", (i + 1) % n);
    }
    s += "  annotation(experiment(StartTime = 0, StopTime = 1, Interval = 1e-6));\n";
    s + &format!("end Ring{n};\n")
}

fn ring(n: usize, catalog: &SearchPath) -> System {
    system::load_str(&format!("Ring{n}.mo"), &ring_source(n), &root(), catalog)
        .unwrap_or_else(|d| panic!("{}", d.render(false)))
}

/// One row of goal 1: medians over `reps` of the master's and the peer's time per FMU
/// per step, and of their difference.
struct Overhead {
    master: f64,
    peer: f64,
    overhead: f64,
    floor: f64,
}

fn ring_overhead(
    sys: &System,
    cache: &mut FmuCache,
    scheme: cosim_master::Scheme,
    steps: u64,
    reps: u64,
) -> Overhead {
    let n = sys.components.len();
    // FMI 2.0 slaves made here (not by composer::build::instantiate, which hands out
    // trait objects), so that the peer can reach their raw instances.
    let slaves: Vec<cosim_master::fmi_slave::FmiSlave> = sys
        .components
        .iter()
        .map(|c| {
            let fmu = cache.get(&c.fmu).unwrap().fmi2().expect("FMI 2.0").clone();
            let mut s = cosim_master::fmi_slave::FmiSlave::new(fmu.instantiate(&c.name).unwrap());
            for sv in &c.start_values {
                cosim_master::Slave::set(&mut s, sv.value_reference, &sv.value).unwrap();
            }
            s
        })
        .collect();
    // The peer's handles on the same instances: the FMU (its function table) and the raw
    // component, valid while the master owns the instances.
    let raw: Vec<(Fmu, fmi2Component)> = slaves
        .iter()
        .map(|s| (s.instance().fmu().clone(), s.instance().raw()))
        .collect();
    let mut master = composer::build::assemble(
        sys,
        slaves
            .into_iter()
            .map(|s| Box::new(s) as Box<dyn cosim_master::Slave>)
            .collect(),
        scheme,
    );
    master.initialize().unwrap();
    let mut tick = 0u64;
    let per = |secs: f64| secs / (n as u64 * steps) as f64;
    let (mut m, mut p, mut d, mut fl) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let md = &sys.components[0].model;
    let vr = |name: &str| md.variable_named(name).unwrap().value_reference;
    let (x, u) = (vr("x"), vr("u"));
    // One warm-up round, then `reps` measured rounds of master, peer and floor.
    for rep in 0..=reps {
        master.experiment = Experiment {
            start: tick as f64 * H,
            stop: (tick + steps) as f64 * H,
            step: H,
            tolerance: None,
        };
        assert_eq!(master.experiment.steps(), steps);
        let tm = master_segment(&mut master);
        tick += steps;
        let tp = peer_segment(&raw, tick, steps);
        tick += steps;
        let tf = floor_segment(&raw, (x, u), tick, steps);
        tick += steps;
        if rep > 0 {
            m.push(per(tm));
            p.push(per(tp));
            d.push(per(tm - tp));
            fl.push(per(tf - tp));
        }
    }
    black_box(&master);
    Overhead {
        master: median(m),
        peer: median(p),
        overhead: median(d),
        floor: median(fl),
    }
}

/// The master's segment: its experiment's steps from its start (a function of its own,
/// like the other two segments, for `valgrind --tool=callgrind --collect-atstart=no
/// --toggle-collect=master::master_segment`).
#[inline(never)]
fn master_segment(master: &mut cosim_master::Master) -> f64 {
    let start = Instant::now();
    master.run(|_, _, _| Ok(())).unwrap();
    start.elapsed().as_secs_f64()
}

/// The peer: bare fmi2DoStep of every instance, `steps` steps from tick `from`.
#[inline(never)]
fn peer_segment(raw: &[(Fmu, fmi2Component)], from: u64, steps: u64) -> f64 {
    let start = Instant::now();
    for k in from..from + steps {
        let t = k as f64 * H;
        for (fmu, c) in raw {
            // SAFETY: a live instance of this library (the master owns it and is not
            // running); plain values.
            let status = unsafe { (fmu.functions().do_step)(*c, t, H, 1) };
            assert_eq!(status, fmi2OK);
        }
    }
    start.elapsed().as_secs_f64()
}

/// The floor of any FMI master on this ring: the pulls and steps as raw calls, one
/// fmi2GetReal (x of the previous instance), one fmi2SetReal (u) and one fmi2DoStep per
/// instance and step.
#[inline(never)]
fn floor_segment(raw: &[(Fmu, fmi2Component)], (x, u): (u32, u32), from: u64, steps: u64) -> f64 {
    let n = raw.len();
    let start = Instant::now();
    for k in from..from + steps {
        let t = k as f64 * H;
        for (i, (fmu, c)) in raw.iter().enumerate() {
            let f = fmu.functions();
            let src = raw[(i + n - 1) % n].1;
            let mut v = 0.0;
            // SAFETY: as in `peer_segment`; one value reference and one value each.
            unsafe {
                assert_eq!((f.get_real)(src, &x, 1, &mut v), fmi2OK);
                assert_eq!((f.set_real)(*c, &u, 1, &v), fmi2OK);
                assert_eq!((f.do_step)(*c, t, H, 1), fmi2OK);
            }
        }
    }
    start.elapsed().as_secs_f64()
}

/// `run::run` (one column of CSV into a sink) per FMU per step: medians of the time and
/// of the time less the bare doSteps of the peer (measured by `ring_overhead`).
fn ring_run(sys: &System, cache: &mut FmuCache, steps: u64, reps: u64) -> f64 {
    let mut s = sys.clone();
    s.experiment.stop_time = steps as f64 * H;
    let options = RunOptions {
        record: vec!["c0.x".into()],
        ..RunOptions::default()
    };
    let mut times = Vec::new();
    for rep in 0..=reps {
        let start = Instant::now();
        let summary = run::run(&s, cache, &options, &mut std::io::sink()).unwrap();
        let t = start.elapsed().as_secs_f64();
        assert_eq!(summary.steps, steps);
        if rep > 0 {
            times.push(t / (s.components.len() as u64 * steps) as f64);
        }
    }
    median(times)
}

fn main() {
    let dir = fmu_dir();
    let steps = arg("--steps", 200_000);
    let reps = arg("--reps", 7);
    let seeds = arg("--seeds", 24);
    let catalog = SearchPath::new(vec![dir]);
    let mut cache = FmuCache::default();

    let only = std::env::args()
        .position(|a| a == "--only")
        .and_then(|i| std::env::args().nth(i + 1))
        .unwrap_or_default();
    if only.is_empty() || only == "ring" {
        ring_part(&catalog, &mut cache, steps, reps);
    }
    if only.is_empty() || only == "loop" {
        loop_part(&catalog, &mut cache, seeds, reps);
    }
}

fn ring_part(catalog: &SearchPath, cache: &mut FmuCache, steps: u64, reps: u64) {
    println!(
        "1. master overhead per FMU per 1 us step, Fmi2Example ring ({steps} steps, median \
         of {reps})"
    );
    for n in [2, 4] {
        let sys = ring(n, catalog);
        for (name, scheme) in [
            ("Gauss-Seidel", cosim_master::Scheme::GaussSeidel),
            ("Jacobi", cosim_master::Scheme::Jacobi),
        ] {
            let o = ring_overhead(&sys, cache, scheme, steps, reps);
            println!(
                "   N = {n}, {name:<12}: master {:6.1} ns, bare doStep {:5.1} ns, overhead \
                 {:5.1} ns per FMU per step (goal <= 50 ns; raw get+set floor {:5.1} ns)",
                o.master * 1e9,
                o.peer * 1e9,
                o.overhead * 1e9,
                o.floor * 1e9
            );
        }
        let r = ring_run(&sys, cache, steps, reps);
        println!(
            "   N = {n}, run::run with a CSV column into a sink: {:6.1} ns per FMU per step",
            r * 1e9
        );
    }
}

fn loop_part(catalog: &SearchPath, cache: &mut FmuCache, seeds: u64, reps: u64) {
    println!("2. 3D closed loop (WaitCycle3D), FMI master against the in-process loop");
    let path = root().join("examples/WaitCycle3D.mo");
    let base = system::load(&path, catalog).unwrap_or_else(|d| panic!("{}", d.render(false)));
    let cfg = Setting::three_d().build().unwrap();
    assert_eq!(base.experiment.stop_time, cfg.max_time);
    let options = RunOptions {
        record: vec!["plant.rho".into()],
        end_reports: vec![std::sync::Arc::new(paper_study::trigger::Trigger)],
        ..RunOptions::default()
    };
    let systems: Vec<System> = (1..=seeds)
        .map(|seed| {
            let mut s = base.clone();
            s.set(&format!("seed={seed}"))
                .unwrap_or_else(|d| panic!("{}", d.render(false)));
            s
        })
        .collect();
    // Warm-up: every drop once each way, so the one-time work is done before the timing
    // (the process-wide table caches, one in each FMU's copy of cavity-qed, fill as a
    // drop first puts a level in force).
    for (seed, s) in (1..=seeds).zip(&systems) {
        run_drop(&cfg, seed).unwrap();
        run::run(s, cache, &options, &mut std::io::sink()).unwrap();
    }
    let (mut ratios, mut stepping_ratios) = (Vec::new(), Vec::new());
    let (mut fmi_times, mut loop_times, mut setup_times) = (Vec::new(), Vec::new(), Vec::new());
    let mut steps_total = 0;
    for _ in 0..reps.min(5) {
        let (mut fmi, mut inproc, mut setup) = (0.0, 0.0, 0.0);
        steps_total = 0;
        for (seed, s) in (1..=seeds).zip(&systems) {
            let start = Instant::now();
            let want = in_process_drop(&cfg, seed);
            inproc += start.elapsed().as_secs_f64();
            let start = Instant::now();
            let got = fmi_drop(s, cache, &options);
            fmi += start.elapsed().as_secs_f64();
            let start = Instant::now();
            fmi_setup(s, cache);
            setup += start.elapsed().as_secs_f64();
            assert_eq!(
                got.notes.iter().any(|n| n.starts_with("triggered at")),
                want.trigger_time.is_some(),
                "seed {seed}: {:?}",
                got.notes
            );
            assert_eq!(
                got.end_time,
                want.escape_time.unwrap_or(cfg.max_time),
                "seed {seed}"
            );
            steps_total += got.steps;
        }
        ratios.push(fmi / inproc);
        stepping_ratios.push((fmi - setup) / inproc);
        fmi_times.push(fmi);
        loop_times.push(inproc);
        setup_times.push(setup);
    }
    let r = median(ratios);
    let ms = |v: Vec<f64>| median(v) * 1e3;
    println!(
        "   {seeds} drops ({steps_total} steps): in process {:.1} ms, FMI master {:.1} ms; \
         FMI / in process = {r:.3} ({:+.1} %, goal within 5 %)",
        ms(loop_times),
        ms(fmi_times),
        (r - 1.0) * 100.0
    );
    println!(
        "   of which the FMUs' instantiation and initialisation (both FMUs, every drop): \
         {:.1} ms; without it, FMI / in process = {:.3}",
        ms(setup_times),
        median(stepping_ratios)
    );
}

/// What a drop through the FMI master costs before its first step: both FMUs
/// instantiated with their start values, initialised, and freed.
#[inline(never)]
fn fmi_setup(s: &System, cache: &mut FmuCache) {
    let mut master = composer::build::build(s, cache, cosim_master::Scheme::GaussSeidel).unwrap();
    master.initialize().unwrap();
}

/// One measured drop in process (a function of its own, for profilers).
#[inline(never)]
fn in_process_drop(cfg: &paper_study::LoopConfig, seed: u64) -> paper_study::DropRecord {
    run_drop(cfg, seed).unwrap()
}

/// One measured drop through the FMI master (a function of its own, for profilers:
/// `valgrind --tool=callgrind --collect-atstart=no --toggle-collect=master::fmi_drop`).
#[inline(never)]
fn fmi_drop(s: &System, cache: &mut FmuCache, options: &RunOptions) -> run::RunSummary {
    run::run(s, cache, options, &mut std::io::sink()).unwrap()
}

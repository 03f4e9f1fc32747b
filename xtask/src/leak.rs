//! `cargo xtask leak-check [--quick] [--native-only] [--require-valgrind] [--no-build]`:
//! thousands of instantiate → initialise → step → FMU state → reset → terminate → free
//! cycles of every packaged FMU leave nothing behind.
//!
//! The host is `tests/fmu-host`, a thin binary over `fmi2-import` that extracts each
//! `target/fmu/*.fmu`, loads its `binaries/linux64/<id>.so` and drives it through the C
//! functions (cycles and error paths: see its crate docs). Two kinds of evidence:
//!
//! 1. **Native, many cycles**: the host measures the heap in use (glibc `mallinfo2`, the
//!    FMU shares its malloc) and the RSS after a warm-up and at the end, and fails if
//!    either grew (heap limit 4 KiB; glibc's tcache is turned off with
//!    `GLIBC_TUNABLES=glibc.malloc.tcache_count=0` so parked chunks do not count as in use).
//! 2. **valgrind memcheck, fewer cycles** (it runs the plant ~50× slower):
//!    `--leak-check=full --errors-for-leak-kinds=definite,indirect --error-exitcode=1`, so
//!    a definite or indirect leak, or any invalid read/write/free, fails the run. Nothing
//!    is suppressed. The models' process-wide caches (cavity-qed's tables and surfaces,
//!    the controller's T(ρ) maps) are freed when a binary is unloaded with no instance
//!    alive (`Model::release_process_caches`, from fmi2-export's `.fini_array` hook), so
//!    the host's dlopen/dlclose rounds leave nothing; those of the load kept until exit
//!    show up as "possibly lost" (hashbrown's table pointer points into its allocation)
//!    or "still reachable", a constant amount independent of the cycle count; neither
//!    kind fails the run.
//!    Before the FMUs, a self-test runs the host with `--leak-on-purpose` and requires
//!    valgrind to report it and exit non-zero, so a broken checker cannot pass silently.
//!
//! valgrind is not a Rust dependency: on a fresh machine `apt-get install -y valgrind`.
//! Without it the valgrind part is skipped with a message (the native part still runs),
//! unless `--require-valgrind` is given (CI should pass it).
//!
//! `--quick` (used by `cargo xtask test`) runs fewer cycles: well under a minute on two
//! cores. `--no-build` checks `target/fmu/*.fmu` with `target/release/fmu-host` as they
//! are instead of building them first. Logs go to `target/leak-check/`.

use crate::run_checked;
use anyhow::{bail, Context, Result};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;
use std::time::Instant;

/// Cycle counts for one FMU (by model name), native and under valgrind, and the measured
/// seconds per cycle (for scheduling the longest job first).
struct Plan {
    model: &'static str,
    native: u64,
    valgrind: u64,
    quick_native: u64,
    quick_valgrind: u64,
    native_s: f64,
    valgrind_s: f64,
}

/// Per-cycle cost, measured on one core: Fmi2Example ~0.15 ms native / ~5 ms valgrind,
/// FeedbackController ~2.6 ms / ~0.2 s (+6 s to build its tables once), AtomCavity
/// ~15 ms / ~0.4 s (+2 s). An FMU not listed gets [`DEFAULT_PLAN`].
const PLANS: &[Plan] = &[
    Plan {
        model: "Fmi2Example",
        native: 20_000,
        valgrind: 2_000,
        quick_native: 2_000,
        quick_valgrind: 200,
        native_s: 1.5e-4,
        valgrind_s: 5e-3,
    },
    Plan {
        model: "FeedbackController",
        native: 5_000,
        valgrind: 500,
        quick_native: 1_000,
        quick_valgrind: 60,
        native_s: 2.6e-3,
        valgrind_s: 0.2,
    },
    Plan {
        model: "AtomCavity",
        native: 2_000,
        valgrind: 200,
        quick_native: 300,
        quick_valgrind: 30,
        native_s: 15e-3,
        valgrind_s: 0.4,
    },
];

const DEFAULT_PLAN: Plan = Plan {
    model: "",
    native: 2_000,
    valgrind: 100,
    quick_native: 200,
    quick_valgrind: 20,
    native_s: 15e-3,
    valgrind_s: 0.4,
};

/// Steps per cycle under valgrind (natively the host's default, 8); the FMU state round
/// trip happens at the middle step either way.
const VALGRIND_STEPS: &str = "4";

/// `dlopen` → one cycle → `dlclose` rounds before the main run (both modes).
const RELOADS: &str = "2";

const VALGRIND_ARGS: &[&str] = &[
    "--leak-check=full",
    "--errors-for-leak-kinds=definite,indirect",
    "--show-leak-kinds=definite,indirect",
    "--error-exitcode=1",
    "--num-callers=30",
];

#[derive(Debug, Default, clap::Args)]
pub struct Args {
    /// Fewer cycles: well under a minute on two cores (what `cargo xtask test` runs)
    #[arg(long)]
    pub quick: bool,
    /// The native part only: skip valgrind
    #[arg(long)]
    pub native_only: bool,
    /// Fail when valgrind is not installed instead of skipping its part (for CI)
    #[arg(long)]
    pub require_valgrind: bool,
    /// Check target/fmu/*.fmu and target/release/fmu-host as they are instead of building
    /// them first
    #[arg(long)]
    pub no_build: bool,
}

pub fn run(root: &Path, args: &Args) -> Result<()> {
    let &Args {
        quick,
        native_only,
        require_valgrind,
        no_build,
    } = args;
    let started = Instant::now();
    let fmus = if no_build {
        packaged_fmus(root)?
    } else {
        crate::fmu::run(root)?
    };
    let host = crate::fmu::target_dir(root)
        .join("release")
        .join("fmu-host");
    if no_build {
        anyhow::ensure!(
            host.is_file(),
            "{} is missing: build it with `cargo build --release -p fmu-host` (or drop --no-build)",
            host.display()
        );
    } else {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        run_checked(Command::new(&cargo).current_dir(root).args([
            "build",
            "--release",
            "-p",
            "fmu-host",
        ]))?;
    }
    let logs = root.join("target").join("leak-check");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;

    let plan_of = |fmu: &Path| -> &Plan {
        let stem = fmu.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
        PLANS
            .iter()
            .find(|p| p.model == stem)
            .unwrap_or(&DEFAULT_PLAN)
    };
    // The FMI 3.0 archive of a model has its stem, in target/fmu/fmi3/.
    let model = |fmu: &Path| {
        let stem = fmu
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let fmi3 = fmu
            .parent()
            .and_then(|p| p.file_name())
            .is_some_and(|n| n == "fmi3");
        if fmi3 {
            format!("{stem}.fmi3")
        } else {
            stem
        }
    };
    let mut failures = Vec::new();

    // 1. Native: many cycles, heap and RSS growth.
    eprintln!(
        "xtask: leak-check, native ({} cycles per FMU{}):",
        if quick { "few" } else { "thousands of" },
        if quick { ", --quick" } else { "" }
    );
    let jobs: Vec<Job> = fmus
        .iter()
        .map(|fmu| {
            let p = plan_of(fmu);
            let n = if quick { p.quick_native } else { p.native };
            let mut cmd = Command::new(&host);
            cmd.arg(fmu)
                .args(["--cycles", &n.to_string(), "--reloads", RELOADS])
                .env("GLIBC_TUNABLES", "glibc.malloc.tcache_count=0");
            Job {
                name: model(fmu),
                cost: n as f64 * p.native_s,
                cmd,
                log: None,
            }
        })
        .collect();
    for r in run_jobs(jobs)? {
        print_indented(&String::from_utf8_lossy(&r.output.stdout));
        print_indented(&String::from_utf8_lossy(&r.output.stderr));
        if !r.output.status.success() {
            failures.push(format!("{} (native): {}", r.name, r.output.status));
        }
    }

    // 2. valgrind memcheck.
    if native_only {
        eprintln!("xtask: leak-check: --native-only, valgrind part skipped");
    } else if !valgrind_available() {
        let msg = "valgrind not found: the valgrind part of the leak check is SKIPPED (the \
                   native part ran); install it with `apt-get install -y valgrind`";
        if require_valgrind {
            bail!("{msg} (--require-valgrind was given)");
        }
        eprintln!("xtask: leak-check: {msg}");
    } else {
        self_test(&host, &logs)?;
        eprintln!(
            "xtask: leak-check, under valgrind {}:",
            VALGRIND_ARGS.join(" ")
        );
        let jobs: Vec<Job> = fmus
            .iter()
            .map(|fmu| {
                let p = plan_of(fmu);
                let n = if quick { p.quick_valgrind } else { p.valgrind };
                let log = logs.join(format!("{}.valgrind.log", model(fmu)));
                let mut cmd = Command::new("valgrind");
                cmd.args(VALGRIND_ARGS)
                    .arg(format!("--log-file={}", log.display()))
                    .arg(&host)
                    .arg(fmu)
                    .args(["--cycles", &n.to_string(), "--steps", VALGRIND_STEPS])
                    .args(["--reloads", RELOADS, "--no-growth-check"]);
                Job {
                    name: model(fmu),
                    cost: n as f64 * p.valgrind_s,
                    cmd,
                    log: Some(log),
                }
            })
            .collect();
        for r in run_jobs(jobs)? {
            print_indented(&String::from_utf8_lossy(&r.output.stdout));
            print_indented(&String::from_utf8_lossy(&r.output.stderr));
            let log = r.log.as_deref().expect("valgrind jobs have a log");
            let text = std::fs::read_to_string(log).unwrap_or_default();
            let summary = summary_lines(&text);
            eprintln!("  {} under valgrind ({:.0} s):", r.name, r.seconds);
            for l in &summary {
                eprintln!("    {l}");
            }
            if !r.output.status.success() || summary.is_empty() {
                failures.push(format!(
                    "{} (valgrind): {}; see {}",
                    r.name,
                    r.output.status,
                    log.display()
                ));
            }
        }
    }

    if !failures.is_empty() {
        bail!(
            "leak-check FAILED after {:.0} s:\n  {}",
            started.elapsed().as_secs_f64(),
            failures.join("\n  ")
        );
    }
    eprintln!(
        "xtask: leak-check passed in {:.0} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `target/fmu/*.fmu` and `target/fmu/fmi3/*.fmu` as they are (`--no-build`).
fn packaged_fmus(root: &Path) -> Result<Vec<PathBuf>> {
    let dir = root.join("target").join("fmu");
    let mut fmus = Vec::new();
    for d in [dir.clone(), dir.join("fmi3")] {
        fmus.extend(
            std::fs::read_dir(&d)
                .with_context(|| format!("reading {} (run `cargo xtask fmu` first)", d.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "fmu")),
        );
    }
    fmus.sort();
    if fmus.is_empty() {
        bail!("no .fmu in {}: run `cargo xtask fmu` first", dir.display());
    }
    Ok(fmus)
}

/// valgrind must report the host's deliberate leak and exit non-zero: otherwise its
/// verdict on the FMUs would mean nothing.
fn self_test(host: &Path, logs: &Path) -> Result<()> {
    let log = logs.join("self-test.valgrind.log");
    let out = Command::new("valgrind")
        .args(VALGRIND_ARGS)
        .arg(format!("--log-file={}", log.display()))
        .arg(host)
        .arg("--leak-on-purpose")
        .output()
        .context("running valgrind")?;
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    let reported = text.contains("definitely lost: 1,000 bytes in 1 blocks");
    if out.status.success() || !reported {
        bail!(
            "valgrind self-test failed: a deliberate 1000-byte leak gave exit status {} and \
             {} (see {}); the leak check cannot be trusted",
            out.status,
            if reported {
                "was reported"
            } else {
                "was NOT reported as definitely lost"
            },
            log.display()
        );
    }
    eprintln!(
        "xtask: leak-check: valgrind self-test ok (a deliberate 1000-byte leak is reported and \
         fails with {})",
        out.status
    );
    Ok(())
}

fn valgrind_available() -> bool {
    Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The LEAK SUMMARY and ERROR SUMMARY lines of a valgrind log, without the `==pid==`.
fn summary_lines(log: &str) -> Vec<String> {
    log.lines()
        .map(|l| match l.find("== ") {
            Some(i) if l.starts_with("==") => l[i + 3..].trim(),
            _ => l.trim(),
        })
        .filter(|l| {
            [
                "definitely lost:",
                "indirectly lost:",
                "possibly lost:",
                "still reachable:",
                "All heap blocks were freed",
                "ERROR SUMMARY:",
            ]
            .iter()
            .any(|k| l.starts_with(k))
        })
        .map(str::to_owned)
        .collect()
}

fn print_indented(text: &str) {
    for l in text.lines() {
        eprintln!("  {l}");
    }
}

/// A command to run, with its estimated cost (for scheduling the longest first).
struct Job {
    name: String,
    cost: f64,
    cmd: Command,
    log: Option<PathBuf>,
}

struct Done {
    name: String,
    output: Output,
    seconds: f64,
    log: Option<PathBuf>,
}

/// Runs the jobs on up to two threads (the machine's parallelism, at most 2: the hosts are
/// single-threaded and CI has two cores), longest first; returns them in the given order.
fn run_jobs(jobs: Vec<Job>) -> Result<Vec<Done>> {
    let n = jobs.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| jobs[b].cost.total_cmp(&jobs[a].cost));
    let slots: Vec<Mutex<Option<Job>>> = jobs.into_iter().map(|j| Mutex::new(Some(j))).collect();
    let queue = Mutex::new(VecDeque::from(order));
    let results: Vec<Mutex<Option<Result<Done>>>> = (0..n).map(|_| Mutex::new(None)).collect();
    let workers = std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .clamp(1, 2);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let Some(i) = queue.lock().unwrap().pop_front() else {
                    return;
                };
                let mut job = slots[i].lock().unwrap().take().expect("each job runs once");
                let t = Instant::now();
                let shown = format!("{:?}", job.cmd);
                let r = job
                    .cmd
                    .output()
                    .with_context(|| format!("could not start {shown}"))
                    .map(|output| Done {
                        name: job.name,
                        output,
                        seconds: t.elapsed().as_secs_f64(),
                        log: job.log,
                    });
                *results[i].lock().unwrap() = Some(r);
            });
        }
    });
    results
        .into_iter()
        .map(|r| r.into_inner().unwrap().expect("every job ran"))
        .collect()
}

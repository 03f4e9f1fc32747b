//! `cargo xtask test`: the whole test suite, as CI runs it.
//!
//! -. the system packages the tiers use (valgrind, Slurm and munge), installed with
//!    apt-get when missing on a root Debian shell (see [`crate::setup`]);
//! 0. `cargo fmt --check` and `cargo clippy -- -D warnings` over the workspace (skip with
//!    `--no-lint`);
//! 1. one release build of the whole workspace: libraries, binaries, tests, examples
//!    ([`build`]);
//! 2. the FMUs packaged from it into `target/fmu/` (the composer's tests run the example
//!    systems through them);
//! 3. `cargo test --workspace --release` (release: the statistical and time-integration
//!    tests are heavy);
//! 4. `cargo xtask leak-check --quick --no-build` (with the Rust part; skip with
//!    `--no-leak-check`): every FMU cycled natively and under valgrind, under a minute on
//!    two cores (the valgrind half skipped with a message where valgrind could not be
//!    installed);
//! 5. the project's pinned Python environment in `.venv` (created from
//!    `tests/requirements.txt` when missing or when the requirements changed);
//! 6. the cross-tool tests in `tests/python` (QuTiP, fmpy, scipy/numpy) under pytest, one
//!    worker per core (pytest-xdist; files that share a costly fixture on one worker).
//!
//! Every process of a tier shares one table store (`target/table-cache`, see
//! `cavity_qed::store`; xtask's `main` names it): a coefficient table is built once per
//! suite, not once per process that needs it.
//!
//! `cargo xtask test --fast` is the tier for the edit loop: 1, 2, then 3 with the tests
//! in [`SLOW`] skipped (and `--no-fail-fast`, so one run shows every failing binary); no
//! lint, no leak check, no Python. Release, not debug: warm, the debug build runs the
//! same selection in 5 min 18 s (the RK4 friction test alone takes 202 s unoptimised),
//! release in about half a minute, and the FMUs need the release build anyway.
//!
//! Every tier ends with one line of the wall time of each stage and the total.

use crate::fmu::Form;
use crate::run_checked;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

#[derive(Debug, Default, clap::Args)]
#[command(after_help = "Every tier ends with the wall time of each stage and the total.")]
pub struct Args {
    /// The edit-loop tier (about 20 s warm on 2 cores): the FMUs, then `cargo test
    /// --workspace --release` without the slow and statistical tests (SLOW in
    /// xtask/src/test.rs); no lint, no leak check, no Python
    #[arg(long, conflicts_with_all = ["python_only", "pytest_args"])]
    pub fast: bool,
    /// The Rust tiers only: lint, FMUs, Rust tests, leak check (no Python)
    #[arg(long, conflicts_with = "python_only")]
    pub rust_only: bool,
    /// The FMUs and the cross-tool Python tests only
    #[arg(long)]
    pub python_only: bool,
    /// Skip `cargo fmt --check` and `cargo clippy`
    #[arg(long)]
    pub no_lint: bool,
    /// Skip the leak check
    #[arg(long)]
    pub no_leak_check: bool,
    /// Arguments for pytest, after `--` (e.g. `-- -k fmpy -x`)
    #[arg(last = true, value_name = "PYTEST ARGS")]
    pub pytest_args: Vec<String>,
}

pub fn run(root: &Path, args: &Args) -> Result<()> {
    let mut stages = Stages::default();
    let result = if args.fast {
        fast(root, &mut stages)
    } else {
        full(root, args, &mut stages)
    };
    eprintln!("xtask: {}", stages.summary());
    result
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// The one build of every tier: each library (the FMUs' cdylibs among them), binary, test
/// and example of the workspace in release, with the features `cargo test --workspace`
/// resolves. The FMUs are packaged from it, the tests, the leak check's host and the
/// binaries the Python tests run are its own, so nothing compiles twice (building the
/// FMU crates alone, as `cargo xtask fmu` does, resolves fewer features and would
/// rebuild their whole dependency tree).
fn build(root: &Path) -> Result<()> {
    run_checked(Command::new(cargo()).current_dir(root).args([
        "build",
        "--workspace",
        "--release",
        "--lib",
        "--bins",
        "--tests",
        "--examples",
    ]))
}

/// The tiers `cargo xtask test` runs without `--fast` (see the module docs).
fn full(root: &Path, args: &Args, stages: &mut Stages) -> Result<()> {
    let (rust, python) = (!args.python_only, !args.rust_only);
    let leak_check = rust && !args.no_leak_check;
    // The system packages and the Python environment come from the network and keep a
    // core only part of the time, so they are prepared beside the lint, the build and
    // the Rust tests; the tier waits for them before the first stage that needs them,
    // and always before it returns (an apt-get cut off would leave dpkg half done).
    let prepare = {
        let root = root.to_path_buf();
        std::thread::spawn(move || -> Result<(Option<PathBuf>, Duration)> {
            let started = Instant::now();
            crate::setup::system_packages(leak_check, python)?;
            let venv = if python {
                Some(ensure_venv(&root)?)
            } else {
                None
            };
            Ok((venv, started.elapsed()))
        })
    };
    let compiled = compile_and_test(root, args, stages);
    let prepared = stages.run("setup (wait)", || {
        let (venv, took) = prepare
            .join()
            .map_err(|_| anyhow::anyhow!("the setup thread panicked"))??;
        eprintln!(
            "xtask: setup (system packages, .venv) took {} beside the other stages",
            readable(took)
        );
        Ok(venv)
    });
    compiled?;
    let venv = prepared?;
    if leak_check {
        stages.run("leak check", || {
            crate::leak::run(
                root,
                &crate::leak::Args {
                    quick: true,
                    no_build: true,
                    ..Default::default()
                },
            )
        })?;
    }
    // The cross-tool tests last, so the run ends on pytest's summary line.
    if let Some(py) = venv {
        stages.run("python", || {
            // One worker per core, at most four (each cross-tool test is single-threaded
            // Python, or a composer process of its own); a later `-n` among the user's
            // arguments wins.
            let workers = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
            let mut pytest = Command::new(&py);
            pytest
                .current_dir(root)
                .args(["-m", "pytest", "tests/python", "-q", "-rs"])
                .args(["-n", &workers.to_string(), "--dist", "loadgroup"])
                .args(&args.pytest_args)
                .env("PROJECT_ROOT", root);
            // One BLAS/OpenMP thread per worker: with a worker per core, numpy's and
            // QuTiP's own threads only oversubscribe the cores (the QuTiP files took
            // 102 s with them, 84 s without, on two workers and two cores). A value the
            // user set is kept.
            for var in ["OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"] {
                if std::env::var_os(var).is_none() {
                    pytest.env(var, "1");
                }
            }
            run_checked(&mut pytest)
        })?;
    }
    Ok(())
}

/// The full tier's lint, build, FMUs and Rust tests.
fn compile_and_test(root: &Path, args: &Args, stages: &mut Stages) -> Result<()> {
    let rust = !args.python_only;
    let cargo = cargo();
    if rust && !args.no_lint {
        stages.run("lint", || {
            // The style the project holds itself to: rustfmt, and clippy with warnings
            // denied.
            run_checked(
                Command::new(&cargo)
                    .current_dir(root)
                    .args(["fmt", "--all", "--", "--check"]),
            )?;
            run_checked(Command::new(&cargo).current_dir(root).args([
                "clippy",
                "--workspace",
                "--all-targets",
                "--release",
                "--quiet",
                "--",
                "-D",
                "warnings",
            ]))
        })?;
    }
    stages.run("build", || build(root))?;
    // The FMUs, once, for the composer's FMI tests, the leak check and the cross-tool
    // tests (the Integer form for libcosim and Ecos).
    stages.run("fmu", || {
        crate::fmu::package_built(root, &[Form::Enumerations, Form::IntegerEnums, Form::Fmi3])
            .map(drop)
    })?;
    if rust {
        stages.run("rust tests", || {
            run_checked(Command::new(&cargo).current_dir(root).args([
                "test",
                "--workspace",
                "--release",
            ]))
        })?;
    }
    Ok(())
}

/// A test left out of `--fast`: `test` is its full name within its test binary (passed
/// as `--skip NAME --exact`, so it matches that name only, in any binary); `target` is
/// the file that defines it (`--fast` warns when it no longer does).
struct Slow {
    target: &'static str,
    test: &'static str,
}

/// The tests `--fast` leaves out, in one place: those that take seconds (whole ensembles,
/// shards and example systems run through the composer binary, direct solves at
/// thousands of drives) and the statistical ones over many samples. Each comment gives
/// its wall time in `cargo test --release` (two test threads on two cores, warm, the
/// table store warm unless it says otherwise) and what it spends it on.
const SLOW: &[Slow] = &[
    // -- composer: the paper's drops through the composer binary --
    // 7 s: 24 drops of the 3D closed loop against the in-process loop, and their report.
    Slow {
        target: "composer-cli/tests/ensemble.rs",
        test: "the_papers_drops_equal_the_in_process_loop_and_get_its_report",
    },
    // 9 s: 8 drops run whole and as two shards, merged into the paper's report.
    Slow {
        target: "composer-cli/tests/shards.rs",
        test: "the_papers_drops_merge_into_its_report",
    },
    // -- composer: example systems run through the FMUs --
    // 37 s: an SSP export of the closed loop run against its .mo file.
    Slow {
        target: "composer-cli/tests/ssp_import.rs",
        test: "an_exported_system_runs_bit_for_bit_as_its_mo_file",
    },
    // 35 s: every 3D example through the FMI master against the in-process loop.
    Slow {
        target: "paper-study/tests/fmi_master.rs",
        test: "closed_loop_3d_examples_match_the_in_process_loop",
    },
    // 17 s: the same for the 2D examples.
    Slow {
        target: "paper-study/tests/fmi_master.rs",
        test: "two_d_examples_match_the_in_process_loop",
    },
    // 15 s each: the golden runs, and one of them twice.
    Slow {
        target: "paper-study/tests/golden_runs.rs",
        test: "golden_runs_have_not_moved",
    },
    Slow {
        target: "paper-study/tests/golden_runs.rs",
        test: "the_same_run_twice_is_the_same_csv",
    },
    // -- cavity-qed: direct steady-state solves --
    // 17 s: 47 drives × 31 couplings solved directly against the surface (the drives in
    // parallel).
    Slow {
        target: "cavity-qed/tests/drive_surface.rs",
        test: "coefficients_at_random_drives_and_couplings_match_direct_solves",
    },
    // 0.1 s with the table store warm; with it cold, the surface's 48 node tables are
    // built here (about 90 s of CPU, once per suite).
    Slow {
        target: "cavity-qed/tests/drive_surface.rs",
        test: "ten_thousand_distinct_drives_do_not_grow_the_caches",
    },
    // 8 s: whole tables at each of the paper's levels.
    Slow {
        target: "cavity-qed/tests/drive_surface.rs",
        test: "the_paper_levels_are_nodes_with_their_own_tables",
    },
    // 8.6 s: the heating of a radial oscillation, term by term.
    Slow {
        target: "cavity-qed/tests/heating.rs",
        test: "heating_per_radial_oscillation_at_the_paper_levels",
    },
    // 4.2 s: `cavity-qed trap` builds its tables at the probe frequency's drives.
    Slow {
        target: "cavity-qed/tests/cli.rs",
        test: "trap_reads_the_levels_at_the_probe_frequency_when_asked",
    },
    // -- fmu-controller: tables at other drives --
    // 6.6 s and 5.9 s: tables built for the probe reading's converted drives.
    Slow {
        target: "fmu-controller/tests/fmu.rs",
        test: "a_level_beyond_the_converged_range_and_a_plant_on_another_reading_are_refused",
    },
    Slow {
        target: "fmu-controller/tests/fmu.rs",
        test: "the_probe_reading_builds_its_tables_at_the_converted_drives",
    },
    // -- statistical: many samples, checked against their standard errors --
    // 4.2 s, 4.1 s, 1.5 s, 1.6 s: the particle filter's error and coverage on 600
    // synthetic trajectories, the Kalman filter's error on 300 (each alone, with cargo's
    // start-up).
    Slow {
        target: "feedback/tests/model_based.rs",
        test: "particle_filter_tracks_through_drive_switches_calibrated",
    },
    Slow {
        target: "feedback/tests/model_based.rs",
        test: "particle_filter_is_nearly_unbiased_and_calibrated_on_synthetic_trajectories",
    },
    Slow {
        target: "feedback/tests/model_based.rs",
        test: "estimator_rho_dot_is_unbiased_on_synthetic_trajectories",
    },
    Slow {
        target: "feedback/tests/model_based.rs",
        test: "estimator_tracks_through_drive_switches",
    },
    // 1.6 s: escape fraction, dwell and energy at three communication steps.
    Slow {
        target: "cavity-qed/tests/plant.rs",
        test: "the_physics_does_not_depend_on_the_communication_step",
    },
    // 0.8 s: the mean dwell time at two substeps.
    Slow {
        target: "cavity-qed/tests/plant.rs",
        test: "halving_the_substep_leaves_the_mean_dwell_time_unchanged",
    },
    // 0.4 s: the momentum variance of 2000 heavy atoms.
    Slow {
        target: "cavity-qed/tests/plant.rs",
        test: "momentum_diffusion_grows_the_momentum_variance_at_2_d_t",
    },
    // 0.5 s: the trigger rate of many drops, within 4 standard errors.
    Slow {
        target: "paper-study/tests/closed_loop.rs",
        test: "at_the_defaults_drops_trigger_on_atoms_not_on_noise_at_the_papers_rate",
    },
];

/// `--fast`: the one build, the FMUs packaged from it (several composer tests run the
/// example systems through them), then `cargo test --workspace --release` with the
/// [`SLOW`] tests skipped.
fn fast(root: &Path, stages: &mut Stages) -> Result<()> {
    stages.run("build", || build(root))?;
    stages.run("fmu", || {
        crate::fmu::package_built(root, &[Form::Enumerations, Form::Fmi3]).map(drop)
    })?;
    stages.run("rust tests", || {
        let mut cmd = Command::new(cargo());
        cmd.current_dir(root).args([
            "test",
            "--workspace",
            "--release",
            "--no-fail-fast",
            "--",
            "--exact",
        ]);
        for slow in SLOW {
            cmd.args(["--skip", slow.test]);
        }
        for stale in stale_slow(root) {
            eprintln!(
                "xtask: warning: SLOW in xtask/src/test.rs lists `{}` in {}, which has no such \
                 test: update the list",
                stale.test, stale.target
            );
        }
        // Not run_checked: its message would repeat the whole list of skips.
        let status = cmd.status().context("could not start cargo test")?;
        if !status.success() {
            bail!(
                "cargo test --workspace --release (the fast tier) failed with {status}: see above"
            );
        }
        Ok(())
    })?;
    eprintln!(
        "xtask: test --fast left out the {} slow tests listed in xtask/src/test.rs; \
         `cargo xtask test` runs everything",
        SLOW.len()
    );
    Ok(())
}

/// The entries of [`SLOW`] whose file does not define their test (renamed or removed).
fn stale_slow(root: &Path) -> Vec<&'static Slow> {
    SLOW.iter()
        .filter(|s| {
            let text = std::fs::read_to_string(root.join(s.target)).unwrap_or_default();
            !text.contains(&format!("fn {}(", s.test))
        })
        .collect()
}

/// The wall time of each stage run so far.
#[derive(Debug, Default)]
struct Stages {
    done: Vec<(&'static str, Duration, bool)>,
}

impl Stages {
    /// Runs one stage and records its wall time (also when it fails).
    fn run<T>(&mut self, name: &'static str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let started = Instant::now();
        let r = f();
        self.done.push((name, started.elapsed(), r.is_err()));
        r
    }

    /// `lint 42 s, fmu 3.1 s, rust tests 6 min 2 s (failed); total 6 min 47 s`.
    fn summary(&self) -> String {
        let stages: Vec<String> = self
            .done
            .iter()
            .map(|(name, t, failed)| {
                format!(
                    "{name} {}{}",
                    readable(*t),
                    if *failed { " (failed)" } else { "" }
                )
            })
            .collect();
        let total = self.done.iter().map(|(_, t, _)| *t).sum();
        format!("{}; total {}", stages.join(", "), readable(total))
    }
}

/// A wall time for people: `0.4 s`, `42 s`, `6 min 2 s`, `1 h 3 min`.
fn readable(t: Duration) -> String {
    let s = t.as_secs_f64();
    if s < 9.95 {
        return format!("{s:.1} s");
    }
    let s = s.round() as u64;
    match s {
        0..=59 => format!("{s} s"),
        60..=3599 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, s % 3600 / 60),
    }
}

/// Makes sure `.venv` exists and holds exactly `tests/requirements.txt`; returns its python.
fn ensure_venv(root: &Path) -> Result<PathBuf> {
    let venv = root.join(".venv");
    let python = venv.join("bin").join("python");
    let requirements = root.join("tests").join("requirements.txt");
    let wanted = std::fs::read_to_string(&requirements)
        .with_context(|| format!("reading {}", requirements.display()))?;
    let stamp = venv.join(".requirements-installed");
    let installed = std::fs::read_to_string(&stamp).unwrap_or_default();
    if python.exists() && installed == wanted {
        return Ok(python);
    }
    let base = ["python3", "python"].into_iter().find(|p| {
        Command::new(p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    });
    let Some(base) = base else {
        bail!(
            "no python3 found: install Python 3.10+ (e.g. `apt-get install python3 python3-venv`)"
        );
    };
    if !python.exists() {
        eprintln!("xtask: creating the Python test environment in .venv");
        run_checked(Command::new(base).args(["-m", "venv"]).arg(&venv))?;
    }
    eprintln!("xtask: installing tests/requirements.txt into .venv");
    run_checked(
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(&requirements),
    )?;
    std::fs::write(&stamp, wanted)?;
    Ok(python)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_times_read_in_a_readable_unit() {
        assert_eq!(readable(Duration::from_millis(420)), "0.4 s");
        assert_eq!(readable(Duration::from_millis(9_940)), "9.9 s");
        assert_eq!(readable(Duration::from_millis(42_400)), "42 s");
        assert_eq!(readable(Duration::from_secs(362)), "6 min 2 s");
        assert_eq!(readable(Duration::from_secs(3600 + 180 + 5)), "1 h 3 min");
        let stages = Stages {
            done: vec![
                ("lint", Duration::from_secs(42), false),
                ("rust tests", Duration::from_secs(362), true),
            ],
        };
        assert_eq!(
            stages.summary(),
            "lint 42 s, rust tests 6 min 2 s (failed); total 6 min 44 s"
        );
    }

    #[test]
    fn the_slow_list_names_each_test_once_in_the_file_that_defines_it() {
        let mut names: Vec<&str> = SLOW.iter().map(|s| s.test).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "a test is listed twice in SLOW");
        let stale: Vec<&str> = stale_slow(&crate::workspace_root())
            .iter()
            .map(|s| s.test)
            .collect();
        assert!(
            stale.is_empty(),
            "SLOW lists tests their files do not define: {stale:?}"
        );
    }
}

//! `cargo xtask test`: the whole test suite, as CI runs it.
//!
//! 0. `cargo fmt --check` and `cargo clippy -- -D warnings` over the workspace (skip with
//!    `--no-lint`);
//! 1. the FMUs, packaged by `cargo xtask fmu` (the composer's tests run the example
//!    systems through them);
//! 2. `cargo test --workspace --release` (release: the statistical and time-integration
//!    tests are heavy, and the FMUs are built in the same profile, so nothing compiles twice);
//! 3. `cargo xtask leak-check --quick` (with the Rust part; skip with `--no-leak-check`):
//!    every FMU cycled natively and under valgrind, under a minute on two cores (skipped
//!    with a message where valgrind is not installed: `apt-get install -y valgrind`);
//! 4. the project's pinned Python environment in `.venv` (created from
//!    `tests/requirements.txt` when missing or when the requirements changed);
//! 5. the cross-tool tests in `tests/python` (QuTiP, fmpy, scipy/numpy) under pytest.
//!
//! `cargo xtask test --fast` is the tier for the edit loop: 1, then 2 with the tests in
//! [`SLOW`] skipped (and `--no-fail-fast`, so one run shows every failing binary); no
//! lint, no leak check, no Python. Release, not debug: warm, the debug build runs the
//! same selection in 5 min 18 s (the RK4 friction test alone takes 202 s unoptimised),
//! release in about half a minute, and the FMUs need the release build anyway.
//!
//! Every tier ends with one line of the wall time of each stage and the total.

use crate::run_checked;
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

#[derive(Debug, Default, clap::Args)]
#[command(after_help = "Every tier ends with the wall time of each stage and the total.")]
pub struct Args {
    /// The edit-loop tier (about 25 s warm): the FMUs, then `cargo test --workspace
    /// --release` without the slow and statistical tests (SLOW in xtask/src/test.rs); no
    /// lint, no leak check, no Python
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

/// The tiers `cargo xtask test` runs without `--fast` (see the module docs).
fn full(root: &Path, args: &Args, stages: &mut Stages) -> Result<()> {
    let (rust, python) = (!args.python_only, !args.rust_only);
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
    // The FMUs, once, for the composer's FMI tests, the leak check and the cross-tool
    // tests.
    stages.run("fmu", || crate::fmu::run(root).map(drop))?;
    if rust {
        stages.run("rust tests", || {
            run_checked(Command::new(&cargo).current_dir(root).args([
                "test",
                "--workspace",
                "--release",
            ]))
        })?;
    }
    if rust && !args.no_leak_check {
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
    if python {
        stages.run("python", || {
            run_checked(Command::new(&cargo).current_dir(root).args([
                "build",
                "--release",
                "-p",
                "cavity-qed",
                "-p",
                "composer",
                "--bins",
            ]))?;
            let py = ensure_venv(root)?;
            let mut pytest = Command::new(&py);
            pytest
                .current_dir(root)
                .args(["-m", "pytest", "tests/python", "-q", "-rs"])
                .args(&args.pytest_args)
                .env("PROJECT_ROOT", root);
            run_checked(&mut pytest)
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
/// its wall time in `cargo test --release` (two test threads on two cores, warm) and
/// what it spends it on.
const SLOW: &[Slow] = &[
    // -- composer: ensembles and shards of real drops through the composer binary --
    // 135 s: shards of 30-drop ensembles run before each refusal of `composer merge`.
    Slow {
        target: "composer/tests/shards.rs",
        test: "merge_refuses_what_it_cannot_join",
    },
    // 127 s: a sweep of ensembles, sharded and merged point by point.
    Slow {
        target: "composer/tests/shards.rs",
        test: "a_sweep_merges_point_by_point",
    },
    // 41 s: an ensemble run whole and as shards, compared byte for byte.
    Slow {
        target: "composer/tests/shards.rs",
        test: "merged_shards_are_one_run_byte_for_byte",
    },
    // 16 s: Slurm scripts for a sharded ensemble, and a resubmission of unfinished shards.
    Slow {
        target: "composer/tests/shards.rs",
        test: "slurm_scripts_and_resubmitting_only_unfinished_shards",
    },
    // 86 s: a sweep, each point a whole ensemble.
    Slow {
        target: "composer/tests/ensemble.rs",
        test: "a_sweep_runs_each_point_as_its_own_ensemble",
    },
    // 77 s: the same ensemble on one and two jobs, and interrupted and resumed.
    Slow {
        target: "composer/tests/ensemble.rs",
        test: "the_same_files_for_one_and_two_jobs_and_after_an_interrupted_run",
    },
    // 37 s: an ensemble with trajectories, each rerun as a single drop.
    Slow {
        target: "composer/tests/ensemble.rs",
        test: "trajectories_are_the_drops_of_the_rows",
    },
    // 26 s: an ensemble's rows against the same drops run in process.
    Slow {
        target: "composer/tests/ensemble.rs",
        test: "rows_equal_the_in_process_drops",
    },
    // 13 s: runs two whole ensembles between the refusals.
    Slow {
        target: "composer/tests/ensemble.rs",
        test: "mistakes_are_refused_before_any_drop_runs",
    },
    // -- composer: example systems run through the FMUs --
    // 37 s: an SSP export of the closed loop run against its .mo file.
    Slow {
        target: "composer/tests/ssp_import.rs",
        test: "an_exported_system_runs_bit_for_bit_as_its_mo_file",
    },
    // 35 s: every 3D example through the FMI master against the in-process loop.
    Slow {
        target: "composer/tests/fmi_master.rs",
        test: "closed_loop_3d_examples_match_the_in_process_loop",
    },
    // 17 s: the same for the 2D examples.
    Slow {
        target: "composer/tests/fmi_master.rs",
        test: "two_d_examples_match_the_in_process_loop",
    },
    // 15 s each: the golden runs, and one of them twice.
    Slow {
        target: "composer/tests/golden_runs.rs",
        test: "golden_runs_have_not_moved",
    },
    Slow {
        target: "composer/tests/golden_runs.rs",
        test: "the_same_run_twice_is_the_same_csv",
    },
    // -- cavity-qed: direct steady-state solves --
    // 78 s: 46 drives × 31 couplings solved directly against the surface.
    Slow {
        target: "cavity-qed/tests/drive_surface.rs",
        test: "coefficients_at_random_drives_and_couplings_match_direct_solves",
    },
    // 41 s: tables at 10⁴ distinct drives.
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
    // 5.6 s, 5.5 s, 2.3 s, 2.0 s: the estimators' error and NEES on 300 synthetic
    // trajectories.
    Slow {
        target: "feedback/tests/model_based.rs",
        test: "particle_filter_tracks_through_drive_switches_consistently",
    },
    Slow {
        target: "feedback/tests/model_based.rs",
        test: "particle_filter_is_unbiased_and_consistent_on_synthetic_trajectories",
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
        target: "composer/tests/closed_loop.rs",
        test: "at_the_defaults_drops_trigger_on_atoms_not_on_noise_at_the_papers_rate",
    },
];

/// `--fast`: package the FMUs (about 4 s when nothing changed; several composer tests run
/// the example systems through them), then `cargo test --workspace --release` with the
/// [`SLOW`] tests skipped.
fn fast(root: &Path, stages: &mut Stages) -> Result<()> {
    stages.run("fmu", || crate::fmu::run(root).map(drop))?;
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
fn ensure_venv(root: &Path) -> Result<std::path::PathBuf> {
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

//! The `composer` command line: output, and bad inputs found by trying it as a new user.

use cavity_qed::cli::Outcome;

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Outcome::of(env!("CARGO_BIN_EXE_composer"), args);
    (o.code, o.stdout, o.stderr)
}

#[test]
fn bad_inputs_get_one_line_naming_the_flag_and_exit_2_before_any_drop_runs() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let too_many = (4 * cores + 1).to_string();
    for (args, needle) in [
        // Formerly a run with NaN statistics and status 0.
        (vec!["--drops", "0"], "--drops"),
        (vec!["--max-time-ms", "0"], "--max-time-ms"),
        (vec!["--max-time-ms", "-1"], "--max-time-ms"),
        (vec!["--max-time-ms", "NaN"], "--max-time-ms"),
        // Formerly "0 threads", or a hundred thousand of them.
        (vec!["--threads", "0"], "--threads"),
        (vec!["--threads", "100000"], "--threads"),
        (vec!["--threads", too_many.as_str()], "--threads"),
        // Formerly reported after the whole run.
        (vec!["--records", "/nonexistent-dir/r.csv"], "--records"),
        // Formerly accepted and ignored.
        (vec!["--open-loop-period-us", "35"], "--open-loop-period-us"),
        (
            vec!["--strategy", "wait_cycle", "--open-loop-period-us", "35"],
            "--open-loop-period-us",
        ),
        (vec!["--constant-level", "exhi"], "--constant-level"),
        (
            vec!["--strategy", "constant", "--constant-level", "exlo"],
            "--constant-level",
        ),
        // Repeated flags.
        (vec!["--drops", "5", "--drops", "6"], "--drops"),
        (vec!["--seed", "1", "--seed", "2"], "--seed"),
        // Values in the flag's own units.
        (vec!["--mot-height-mm", "0.01"], "--mot-height-mm: 0.01"),
        (vec!["--temperature-uk", "-1"], "--temperature-uk: -1"),
        (vec!["--aperture-um", "-5"], "--aperture-um: -5"),
        (
            vec!["--trigger-cutoff-khz", "-3"],
            "--trigger-cutoff-khz: -3",
        ),
        (
            vec!["--detection-efficiency", "2"],
            "--detection-efficiency: 2",
        ),
        (vec!["--max-substep-ns", "0"], "--max-substep-ns: 0"),
        (
            vec!["--strategy", "open_loop", "--open-loop-period-us", "0.5"],
            "--open-loop-period-us: 0.5",
        ),
        (vec!["--strategy", "bogus"], "--strategy"),
        (vec!["--motion", "four_d"], "--motion"),
        (vec!["--substeps", "30"], "--substeps"),
    ] {
        let mut argv = vec!["ensemble"];
        argv.extend(&args);
        eprintln!("{argv:?}");
        Outcome::of(env!("CARGO_BIN_EXE_composer"), &argv).assert_usage_error(needle);
    }
}

#[test]
fn an_ensemble_prints_its_statistics_and_writes_one_record_per_drop() {
    let file = std::env::temp_dir().join(format!("composer-records-{}.csv", std::process::id()));
    let (code, out, err) = run(&[
        "ensemble",
        "--drops",
        "6",
        "--seed",
        "3",
        "--threads",
        "1",
        "--records",
        file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("6 drops (seeds 3..8), 1 threads"), "{out}");
    assert!(out.contains("triggered:"), "{out}");
    let csv = std::fs::read_to_string(&file).unwrap();
    std::fs::remove_file(&file).ok();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with("seed,trigger_time_s"));
    assert!(lines[1].starts_with("3,") && lines[6].starts_with("8,"));
}

#[test]
fn help_with_defaults_and_version() {
    let (code, out, _) = run(&["ensemble", "--help"]);
    assert_eq!(code, 0);
    for needle in [
        "--drops",
        "[default: 200]",
        "[default: wait_cycle]",
        "[default: three_d]",
        "--max-substep-ns",
        "--records",
    ] {
        assert!(out.contains(needle), "lacks {needle}:\n{out}");
    }
    let (code, out, _) = run(&["--version"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("composer "), "{out}");
    let (code, _, err) = run(&[]);
    assert_eq!(code, 2);
    assert!(err.contains("ensemble"), "{err}");
}

/// The example system files and the checkout's packaged FMUs (`cargo xtask fmu`).
fn example(name: &str) -> String {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let fmu = format!("{root}/target/fmu/AtomCavity.fmu");
    assert!(
        std::path::Path::new(&fmu).exists(),
        "{fmu} is missing: run `cargo xtask fmu` first (`cargo xtask test` does)"
    );
    format!("{root}/examples/{name}.mo")
}

#[test]
fn check_and_list_describe_a_system() {
    let (code, out, err) = run(&["check", &example("WaitCycle3D")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.trim(),
        "WaitCycle3D: ok: 2 components, 4 connections, 5000 steps of 1e-6 s from 0 s to 0.005 s"
    );
    let (code, out, err) = run(&["list", &example("WaitCycle3D"), "--set", "seed=7"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("plant : AtomCavity ("), "{out}");
    let seed = out
        .lines()
        .find(|l| l.trim_start().starts_with("seed "))
        .unwrap();
    assert!(
        seed.contains("parameter") && seed.ends_with("7 (set)"),
        "{seed}"
    );
    let strategy = out
        .lines()
        .find(|l| l.trim_start().starts_with("strategy "))
        .unwrap();
    assert!(
        strategy.contains("Strategy") && strategy.ends_with("wait_cycle (set)"),
        "{strategy}"
    );
}

#[test]
fn run_writes_the_csv_and_one_summary_line() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("drop8.csv");
    let (code, out, err) = run(&[
        "run",
        &example("WaitCycle3D"),
        "--set",
        "seed=8",
        "--record",
        "plant.rho,controller.drive,controller.triggered",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("`plant` ended the run at t = 3.9646999999999995e-4 s (397 steps); triggered at 178.0 us, dwell 218.5 us, 6 switches after the trigger"),
        "{out}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time,plant.rho,controller.drive,controller.triggered")
    );
    assert_eq!(lines.next().unwrap().split(',').next(), Some("0"));
    // One row per communication point, the last at the escape.
    assert_eq!(text.lines().count(), 1 + 397 + 1);
    assert!(text
        .lines()
        .last()
        .unwrap()
        .starts_with("0.00039646999999999995,"));
    assert!(!dir.path().join("drop8.csv.part").exists());
}

#[test]
fn run_errors_name_the_mistake_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("x.csv");
    let out = csv.to_str().unwrap();
    for (args, needle) in [
        (vec!["--record", "plant.rhoo"], "did you mean `rho`?"),
        (vec!["--record", "pump.rho"], "no component `pump`"),
        (vec!["--record", "rho"], "component.variable"),
        (vec!["--set", "plant.seed=-1"], "outside its range"),
        (
            vec!["--set", "controller.strategy=Strategy.smart"],
            "Strategy",
        ),
        (vec!["--stop-time", "0"], "--stop-time"),
    ] {
        let mut full = vec!["run", "", "--out", out];
        let system = example("WaitCycle3D");
        full[1] = &system;
        full.extend(args.iter().copied());
        let (code, _, err) = run(&full);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(
            !csv.exists() && !dir.path().join("x.csv.part").exists(),
            "{args:?}"
        );
    }
    let (code, _, err) = run(&["check", "/nonexistent/System.mo"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read the system file"), "{err}");
}

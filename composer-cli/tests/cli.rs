//! The `composer` command line: output, and bad inputs found by trying it as a new user.

use cli_support::Outcome;

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Outcome::of(env!("CARGO_BIN_EXE_composer"), args);
    (o.code, o.stdout, o.stderr)
}

#[test]
fn help_with_defaults_and_version() {
    let (code, out, _) = run(&["ensemble", "--help"]);
    assert_eq!(code, 0);
    for needle in [
        "--drops",
        "--seed",
        "[default: 1]",
        "--jobs",
        "--resume",
        "--set",
        "--fmu-path",
    ] {
        assert!(out.contains(needle), "lacks {needle}:\n{out}");
    }
    let (code, out, _) = run(&["run", "--help"]);
    assert_eq!(code, 0);
    for needle in ["--record", "--stop-time", "--jacobi", "--out"] {
        assert!(out.contains(needle), "lacks {needle}:\n{out}");
    }
    let (code, out, _) = run(&["--version"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("composer "), "{out}");
    let (code, _, err) = run(&[]);
    assert_eq!(code, 2);
    assert!(err.contains("ensemble") && err.contains("run"), "{err}");
}

/// The example system files, with the checkout's packaged FMUs (built if missing).
fn example(name: &str) -> String {
    test_fmus::dir();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    format!("{root}/examples/{name}.mo")
}

#[test]
fn check_and_list_describe_a_system() {
    let (code, out, err) = run(&["check", &example("WaitCycle3D")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.trim(),
        "WaitCycle3D: ok: 2 components, 5 connections, 5000 steps of 1e-6 s from 0 s to 0.005 s"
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
fn a_system_without_the_papers_controller_gets_no_word_on_triggers() {
    test_fmus::dir();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("noise.csv");
    let system = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/systems/Noise.mo");
    let (code, out, err) = run(&["run", system, "--out", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("Noise: reached the stop time 2 ms (200 steps); wrote "),
        "{out}"
    );
    assert!(!out.contains("trigger"), "{out}");
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().next(),
        Some("time,ou.x,ou.steps,ou.below_half")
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
        out.contains("`plant` ended the run at t = 273.415 µs (274 steps); triggered at 206 µs, dwell 67.415 µs, 1 switch after the trigger"),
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
    assert_eq!(text.lines().count(), 1 + 274 + 1);
    assert!(text
        .lines()
        .last()
        .unwrap()
        .starts_with("0.00027341499999999994,"));
    assert!(!dir.path().join("drop8.csv.part").exists());
    let svg = dir.path().join("drop8.svg");
    let (code, out, err) = run(&["plot", csv.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("275 rows"), "{out}");
    assert!(out.contains("panels: rho, drive"), "{out}");
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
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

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

//! `composer ensemble` on a system file through the FMI master: the results do not depend
//! on the number of jobs, an interrupted run completed with `--resume` ends with the same
//! bytes, trajectories are the runs of the rows, sweeps run point by point and mistakes are
//! refused up front, on `tests/systems/Noise.mo` (a seeded Ornstein-Uhlenbeck FMU,
//! milliseconds a run, observed by its final values); and the paper's drops, once, equal
//! the in-process loop's and get the paper's report.
//!
//! Runs the packaged FMUs in `target/fmu/` (built by `test_fmus` if missing).

use cli_support::Outcome;
use paper_study::drops::{read_rows, HEADER};
use paper_study::reproduce::plan::Reading;
use paper_study::{run_drop, Setting};
use std::path::Path;

fn composer(args: &[&str]) -> Outcome {
    Outcome::of(env!("CARGO_BIN_EXE_composer"), args)
}

/// The checkout, with its packaged FMUs (built if missing).
fn root() -> &'static str {
    test_fmus::dir();
    concat!(env!("CARGO_MANIFEST_DIR"), "/..")
}

fn example(name: &str) -> String {
    format!("{}/examples/{name}.mo", root())
}

fn noise() -> String {
    format!("{}/composer-cli/tests/systems/Noise.mo", root())
}

const NOISE_HEADER: &str = "drop,seed,ended_by,time,ou.x,ou.steps,ou.below_half";

fn ensemble(out: &Path, jobs: &str, extra: &[&str]) -> Outcome {
    ensemble_of(&noise(), out, jobs, extra)
}

fn ensemble_of(system: &str, out: &Path, jobs: &str, extra: &[&str]) -> Outcome {
    let mut args = vec![
        "ensemble",
        system,
        "--drops",
        "24",
        "--seed",
        "3",
        "--jobs",
        jobs,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    composer(&args)
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap()
}

#[test]
fn the_same_files_for_one_and_two_jobs_and_after_an_interrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two, resumed) = (
        tmp.path().join("j1"),
        tmp.path().join("j2"),
        tmp.path().join("r"),
    );
    for (dir, jobs) in [(&one, "1"), (&two, "2")] {
        let o = ensemble(dir, jobs, &[]);
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(o.stdout.contains("24 drops (seeds 3..26)"), "{}", o.stdout);
    }
    for f in ["drops.csv", "summary.json", "ensemble.json"] {
        assert_eq!(read(&one, f), read(&two, f), "{f}");
    }
    let csv = read(&one, "drops.csv");
    assert_eq!(csv.lines().next(), Some(NOISE_HEADER));
    assert_eq!(csv.lines().count(), 25);
    // Each seed its own noise: no two final values alike.
    let mut x: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    x.sort_unstable();
    x.dedup();
    assert_eq!(x.len(), 24, "{csv}");

    // An interrupted run: 9 rows finished out of order, one half-written, no summary.
    let o = ensemble(&resumed, "2", &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    let mut cut = format!("{NOISE_HEADER}\n");
    for i in [5, 0, 17, 3, 4, 11, 23, 8, 1] {
        cut.push_str(rows[i]);
        cut.push('\n');
    }
    cut.push_str(&rows[2][..7]);
    std::fs::write(resumed.join("drops.csv"), cut).unwrap();
    std::fs::remove_file(resumed.join("summary.json")).unwrap();
    let o = ensemble(&resumed, "2", &["--resume"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    for f in ["drops.csv", "summary.json", "ensemble.json"] {
        assert_eq!(read(&one, f), read(&resumed, f), "{f} after --resume");
    }
}

#[test]
fn the_papers_drops_equal_the_in_process_loop_and_get_its_report() {
    let tmp = tempfile::tempdir().unwrap();
    let o = ensemble_of(&example("WaitCycle3D"), tmp.path(), "2", &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("mean M:"), "{}", o.stdout);
    assert_eq!(read(tmp.path(), "drops.csv").lines().next(), Some(HEADER));
    for f in ["m.svg", "m_prime.svg", "dwell.svg", "survival.svg"] {
        assert!(read(tmp.path(), f).starts_with("<svg"), "{f}");
    }
    // The example reads the levels at the probe frequency, with that reading's calibration.
    let cfg = Setting::three_d().read(Reading::Probe).build().unwrap();
    let rows = read_rows(&tmp.path().join("drops.csv")).unwrap();
    let mut triggered = 0;
    for r in &rows {
        assert_eq!(r.seed, 3 + r.drop);
        let want = run_drop(&cfg, r.seed).unwrap();
        let what = format!("{r:?} against {want:?}");
        assert_eq!(r.trigger_time, want.trigger_time, "{what}");
        assert_eq!(r.dwell_time, want.dwell, "{what}");
        assert_eq!(r.m, want.figure_of_merit, "{what}");
        assert_eq!(r.rho_at_trigger, want.rho_at_trigger, "{what}");
        if r.trigger_time.is_some() {
            triggered += 1;
            assert_eq!(r.switches, Some(want.switches), "{what}");
        }
        assert_eq!(
            r.escape_reason == "escaped",
            want.escape_time.is_some(),
            "{what}"
        );
    }
    assert!(triggered >= 3, "only {triggered} of 24 drops triggered");
}

#[test]
fn mistakes_are_refused_before_any_drop_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("e");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let too_many = (4 * cores + 1).to_string();
    for (extra, jobs, needle) in [
        (vec!["--resume"], "1", "holds no ensemble.json"),
        (vec![], "0", "--jobs"),
        (vec![], too_many.as_str(), "--jobs"),
    ] {
        let o = ensemble(&dir, jobs, &extra);
        assert_eq!(o.code, 2, "{extra:?}: {}", o.stderr);
        assert!(o.stderr.contains(needle), "{extra:?}: {}", o.stderr);
    }
    let o = composer(&[
        "ensemble",
        &noise(),
        "--drops",
        "0",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("--drops: 0 is invalid"), "{}", o.stderr);
    assert!(!dir.exists(), "nothing written for a refused command line");

    // A finished ensemble is not overwritten, nor resumed as another one.
    let o = ensemble(&dir, "2", &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = ensemble(&dir, "2", &[]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("add --resume"), "{}", o.stderr);
    let o = ensemble(&dir, "2", &["--resume", "--set", "sigma=3"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("holds another ensemble"), "{}", o.stderr);

    // A system without a `seed` parameter cannot vary its drops.
    let seedless = tmp.path().join("Seedless.mo");
    std::fs::write(
        &seedless,
        std::fs::read_to_string(noise())
            .unwrap()
            .replace("model Noise", "model Seedless")
            .replace("end Noise", "end Seedless")
            .replace("  parameter Integer seed = 1 \"the noise stream\";\n", "")
            .replace("seed = seed, ", ""),
    )
    .unwrap();
    let o = composer(&[
        "ensemble",
        seedless.to_str().unwrap(),
        "--fmu-path",
        &format!("{}/target/fmu", root()),
        "--drops",
        "2",
        "--out",
        tmp.path().join("f").to_str().unwrap(),
    ]);
    assert_ne!(o.code, 0);
    assert!(o.stderr.contains("no parameter `seed`"), "{}", o.stderr);
}

#[test]
fn trajectories_are_the_drops_of_the_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("t");
    let o = ensemble(&dir, "2", &["--trajectories", "3"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let names: Vec<String> = {
        let mut v: Vec<String> = std::fs::read_dir(dir.join("trajectories"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names,
        ["drop-000000.csv", "drop-000001.csv", "drop-000002.csv"]
    );
    // Drop 2 has seed 3 + 2: `composer run` of that seed writes the same bytes.
    let single = tmp.path().join("seed5.csv");
    let o = composer(&[
        "run",
        &noise(),
        "--set",
        "seed=5",
        "--out",
        single.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        std::fs::read(dir.join("trajectories/drop-000002.csv")).unwrap()
            == std::fs::read(&single).unwrap(),
        "the trajectory of drop 2 differs from `composer run --set seed=5`"
    );
    // Its last row is the row's final values.
    let trajectory = std::fs::read_to_string(&single).unwrap();
    let rows = read(&dir, "drops.csv");
    let row = rows.lines().nth(3).unwrap();
    let (_, values) = row.split_once(",,").unwrap();
    assert_eq!(trajectory.lines().last().unwrap(), values, "{row}");
    // A resumed ensemble keeps them, and asks for no others than the missing ones.
    std::fs::remove_file(dir.join("trajectories/drop-000001.csv")).unwrap();
    let before = std::fs::metadata(dir.join("trajectories/drop-000000.csv"))
        .unwrap()
        .modified()
        .unwrap();
    let o = ensemble(&dir, "2", &["--resume", "--trajectories", "3"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(dir.join("trajectories/drop-000001.csv").exists());
    let after = std::fs::metadata(dir.join("trajectories/drop-000000.csv"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after, "an existing trajectory is not rewritten");
}

#[test]
fn a_sweep_runs_each_point_as_its_own_ensemble() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let o = ensemble(
        &dir,
        "2",
        &["--set", "sigma=1,3", "--set", "ou.k=500:500:1000"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let folders = [
        "0_sigma=1_ou.k=500",
        "1_sigma=1_ou.k=1000",
        "2_sigma=3_ou.k=500",
        "3_sigma=3_ou.k=1000",
    ];
    for f in folders {
        assert!(dir.join(f).join("summary.json").exists(), "{f} missing");
    }
    // A point equals the ensemble run alone with its values.
    let alone = tmp.path().join("alone");
    let o = ensemble(&alone, "1", &["--set", "sigma=3", "--set", "ou.k=500"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(
        read(&alone, "drops.csv"),
        read(&dir.join(folders[2]), "drops.csv")
    );
    let table = read(&dir, "sweep.csv");
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 5, "{table}");
    assert!(
        lines[0].starts_with("point,folder,sigma,ou.k,runs,ended_early,mean_time,"),
        "{}",
        lines[0]
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.join(folders[2]), "summary.json")).unwrap();
    let row: Vec<&str> = lines[3].split(',').collect();
    assert_eq!(&row[..6], ["2", folders[2], "3", "500", "24", "0"]);
    let mean_x: f64 = row[8].parse().unwrap();
    assert_eq!(mean_x, summary["columns"][1]["mean"].as_f64().unwrap());
    // The swept values differ from one point to the next.
    assert_ne!(
        read(&dir.join(folders[0]), "drops.csv"),
        read(&dir.join(folders[3]), "drops.csv")
    );
    // A bad value at the last point is refused before any drop runs.
    let bad = tmp.path().join("bad");
    let o = ensemble(&bad, "2", &["--set", "sigma=1,nonsense"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(!bad.exists(), "nothing is written for a refused sweep");
    let o = ensemble(&bad, "2", &["--set", "sigma=1:0:2"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("does not lead"), "{}", o.stderr);
}

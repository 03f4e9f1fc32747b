//! Sharded ensembles without Slurm: the shards merged equal one run byte for byte, a
//! sweep's shards merge into its points, `composer merge` refuses what it cannot join, and
//! `composer slurm` writes scripts that resubmit only unfinished shards. The machinery on
//! `tests/systems/Noise.mo` (a seeded Ornstein-Uhlenbeck FMU, milliseconds a run); the
//! paper's drops and their report once, merged from two shards.
//!
//! Runs the packaged FMUs in `target/fmu/` (built by `test_fmus` if missing).

use cli_support::Outcome;
use std::path::Path;

fn composer(args: &[&str]) -> Outcome {
    Outcome::of(env!("CARGO_BIN_EXE_composer"), args)
}

/// The checkout, with its packaged FMUs (built if missing).
fn root() -> &'static str {
    test_fmus::dir();
    concat!(env!("CARGO_MANIFEST_DIR"), "/..")
}

fn system() -> String {
    format!("{}/composer-cli/tests/systems/Noise.mo", root())
}

/// `composer ensemble` of 30 drops from seed 11 into `out`, with `extra` arguments.
fn ensemble(out: &Path, extra: &[&str]) -> Outcome {
    ensemble_of(&system(), "30", out, extra)
}

fn ensemble_of(s: &str, drops: &str, out: &Path, extra: &[&str]) -> Outcome {
    let mut args = vec![
        "ensemble",
        s,
        "--drops",
        drops,
        "--seed",
        "11",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    composer(&args)
}

fn ok(o: &Outcome) {
    assert_eq!(o.code, 0, "stdout: {}\nstderr: {}", o.stdout, o.stderr);
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const FILES: [&str; 3] = ["ensemble.json", "drops.csv", "summary.json"];

/// The paper's report: the rows, its statistics and figures.
const PAPER_FILES: [&str; 7] = [
    "ensemble.json",
    "drops.csv",
    "summary.json",
    "m.svg",
    "m_prime.svg",
    "dwell.svg",
    "survival.svg",
];

fn shards(out: &Path, n: u64, extra: &[&str]) {
    for k in 0..n {
        let shard = format!("{k}/{n}");
        let mut args = vec!["--shard", shard.as_str()];
        args.extend_from_slice(extra);
        ok(&ensemble(out, &args));
    }
}

#[test]
fn merged_shards_are_one_run_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, split) = (tmp.path().join("one"), tmp.path().join("split"));
    ok(&ensemble(&one, &[]));
    shards(&split, 4, &[]);
    assert!(
        !split.join("drops.csv").exists(),
        "shards write only their own folders"
    );
    let o = composer(&["merge", split.to_str().unwrap()]);
    ok(&o);
    assert!(
        o.stdout.contains("merged 30 drops (seeds 11..40)"),
        "{}",
        o.stdout
    );
    for f in FILES {
        assert!(read(&one.join(f)) == read(&split.join(f)), "{f} differs");
    }
    // Shard 1 of 4 holds drops 7..15 (⌊30/4⌋ = 7, ⌊60/4⌋ = 15), seeds 18..25.
    let csv = String::from_utf8(read(&split.join("shard-1/drops.csv"))).unwrap();
    let drops: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(drops, ["7", "8", "9", "10", "11", "12", "13", "14"]);
}

#[test]
fn the_papers_drops_merge_into_its_report() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, split) = (tmp.path().join("one"), tmp.path().join("split"));
    let wait_cycle = format!("{}/examples/WaitCycle3D.mo", root());
    ok(&ensemble_of(&wait_cycle, "8", &one, &[]));
    for shard in ["0/2", "1/2"] {
        let o = ensemble_of(&wait_cycle, "8", &split, &["--shard", shard]);
        ok(&o);
        assert!(o.stdout.contains(" triggered\n"), "{}", o.stdout);
    }
    let o = composer(&["merge", split.to_str().unwrap()]);
    ok(&o);
    assert!(o.stdout.contains("mean M:"), "{}", o.stdout);
    for f in PAPER_FILES {
        assert!(read(&one.join(f)) == read(&split.join(f)), "{f} differs");
    }
}

#[test]
fn merge_refuses_what_it_cannot_join() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("e");
    let merge = |d: &Path| composer(&["merge", d.to_str().unwrap()]);
    let refused = |o: &Outcome, what: &str| {
        assert_ne!(o.code, 0, "{}", o.stdout);
        assert!(o.stderr.contains(what), "wanted `{what}` in: {}", o.stderr);
    };
    refused(&merge(&tmp.path().join("none")), "No such file");
    std::fs::create_dir_all(&dir).unwrap();
    refused(&merge(&dir), "holds no shard-K folders");
    // Shards 0 and 2 of 3: shard 1 is missing.
    ok(&ensemble(&dir, &["--shard", "0/3"]));
    ok(&ensemble(&dir, &["--shard", "2/3"]));
    refused(&merge(&dir), "shards 1 of 3 are missing");
    // Shard 1 of another ensemble (another --set): refused, naming both.
    ok(&ensemble(&dir, &["--shard", "1/3", "--set", "sigma=3"]));
    refused(&merge(&dir), "shards of different ensembles");
    std::fs::remove_dir_all(dir.join("shard-1")).unwrap();
    ok(&ensemble(&dir, &["--shard", "1/3"]));
    ok(&merge(&dir));
    // An interrupted shard (rows lost) and a duplicated row.
    let csv = dir.join("shard-1/drops.csv");
    let text = String::from_utf8(read(&csv)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&csv, lines[..lines.len() - 2].join("\n") + "\n").unwrap();
    refused(&merge(&dir), "shard 1");
    refused(
        &merge(&dir),
        "is incomplete: 2 of its 10 drops are missing (18..=19)",
    );
    let mut dup = lines.clone();
    dup.push(lines[1]);
    std::fs::write(&csv, dup.join("\n") + "\n").unwrap();
    refused(&merge(&dir), "appears twice");
    // --resume completes the interrupted shard; the merge then equals one run.
    std::fs::write(&csv, lines[..lines.len() - 2].join("\n") + "\n").unwrap();
    ok(&ensemble(&dir, &["--shard", "1/3", "--resume"]));
    ok(&merge(&dir));
    let one = tmp.path().join("one");
    ok(&ensemble(&one, &[]));
    assert!(read(&one.join("drops.csv")) == read(&dir.join("drops.csv")));
    // A shard of more shards than the others.
    ok(&ensemble(&dir, &["--shard", "3/4"]));
    refused(&merge(&dir), "shards of different ensembles");
    // Bad --shard values are refused before any drop runs.
    for bad in ["3/3", "x/2", "1"] {
        let o = ensemble(&tmp.path().join("bad"), &["--shard", bad]);
        assert_eq!(o.code, 2, "{bad}: {}", o.stderr);
        assert!(o.stderr.contains("--shard"), "{}", o.stderr);
    }
}

#[test]
fn a_sweep_merges_point_by_point() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let set = ["--set", "sigma=1,3"];
    for point in ["0", "1"] {
        for shard in ["0/2", "1/2"] {
            let mut args = vec!["--point", point, "--shard", shard];
            args.extend_from_slice(&set);
            ok(&ensemble(&dir, &args));
        }
    }
    ok(&composer(&["merge", dir.to_str().unwrap()]));
    let whole = tmp.path().join("whole");
    ok(&ensemble(&whole, &set));
    for f in ["0_sigma=1", "1_sigma=3"] {
        for file in FILES {
            assert!(
                read(&whole.join(f).join(file)) == read(&dir.join(f).join(file)),
                "{f}/{file} differs"
            );
        }
    }
    assert!(read(&whole.join("sweep.csv")) == read(&dir.join("sweep.csv")));
    let o = ensemble(&dir, &["--point", "2", "--set", "sigma=1,3"]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("--point"), "{}", o.stderr);
}

#[test]
fn slurm_scripts_and_resubmitting_only_unfinished_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("c");
    let s = system();
    let slurm = |extra: &[&str]| {
        let mut args = vec![
            "slurm",
            s.as_str(),
            "--drops",
            "30",
            "--seed",
            "11",
            "--shards",
            "3",
            "--out",
            dir.to_str().unwrap(),
            "--partition",
            "short",
        ];
        args.extend_from_slice(extra);
        composer(&args)
    };
    let o = slurm(&[]);
    ok(&o);
    assert!(o.stdout.contains("3 array task(s) of 3"), "{}", o.stdout);
    let script = String::from_utf8(read(&dir.join("slurm/array.sh"))).unwrap();
    assert!(script.contains("#SBATCH --array=0-2\n"), "{script}");
    assert!(script.contains("#SBATCH --partition=short\n"));
    assert!(script.contains("--shard \"$shard/3\" --resume"));
    let merge = String::from_utf8(read(&dir.join("slurm/merge.sh"))).unwrap();
    assert!(merge.contains(" merge '"), "{merge}");
    // Shard 1 done by hand: --resume asks for tasks 0 and 2 only.
    ok(&ensemble(&dir, &["--shard", "1/3"]));
    let o = slurm(&["--resume"]);
    ok(&o);
    assert!(o.stdout.contains("2 array task(s) of 3"), "{}", o.stdout);
    let script = String::from_utf8(read(&dir.join("slurm/array.sh"))).unwrap();
    assert!(script.contains("#SBATCH --array=0,2\n"), "{script}");
    for bad in [
        vec!["--shards", "0"],
        vec!["--shards", "31"],
        vec!["--jobs", "0"],
    ] {
        let o = slurm(&bad);
        assert_eq!(o.code, 2, "{bad:?}: {}", o.stderr);
    }
}

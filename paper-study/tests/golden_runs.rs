//! The golden runs of `paper_study::golden::CASES` through the packaged FMUs
//! (`cargo xtask fmu`): each CSV must hash as its file in `paper-study/tests/golden/` says.
//! A run that moved fails naming the first variable that deviates, the time, the two
//! values and their relative difference. With `COMPOSER_GOLDEN_UPDATE=1` (which
//! `cargo xtask golden --update` sets) the files are rewritten instead.

use paper_study::golden::{Golden, CASES, UPDATE};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn golden_runs_have_not_moved() {
    let update = std::env::var_os("COMPOSER_GOLDEN_UPDATE").is_some_and(|v| v == "1");
    test_fmus::dir();
    let mut failures = Vec::new();
    for case in CASES {
        let csv = case.run(&root()).unwrap_or_else(|e| {
            panic!(
                "{}: {e}\n(build the FMUs with `cargo xtask fmu`)",
                case.name
            )
        });
        let now = Golden::of_csv(&case.command(), &csv);
        let path = root()
            .join("paper-study/tests/golden")
            .join(format!("{}.csv", case.name));
        if update {
            std::fs::write(&path, now.to_text()).unwrap();
            println!("wrote {}", path.display());
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; write the golden files with `{UPDATE}`",
                path.display()
            )
        });
        let golden = Golden::parse(&text)
            .unwrap_or_else(|e| panic!("{}: {e}; rewrite it with `{UPDATE}`", path.display()));
        if let Err(d) = golden.compare(&now) {
            failures.push(format!("paper-study/tests/golden/{}.csv: {d}", case.name));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_same_run_twice_is_the_same_csv() {
    test_fmus::dir();
    let case = &CASES[0];
    assert_eq!(case.run(&root()).unwrap(), case.run(&root()).unwrap());
}

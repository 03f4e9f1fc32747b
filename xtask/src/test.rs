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

use crate::run_checked;
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

pub fn run(root: &Path, args: &[String]) -> Result<()> {
    // Options before a literal `--` are ours; everything after it goes to pytest.
    let (ours, pytest_args) = match args.iter().position(|a| a == "--") {
        Some(i) => (&args[..i], &args[i + 1..]),
        None => (args, &[][..]),
    };
    let known = [
        "--rust-only",
        "--python-only",
        "--no-lint",
        "--no-leak-check",
    ];
    if let Some(bad) = ours.iter().find(|a| !known.contains(&a.as_str())) {
        bail!(
            "xtask test: unknown option {bad}; options: {}, then `-- PYTEST ARGS`",
            known.join(", ")
        );
    }
    let has = |flag: &str| ours.iter().any(|a| a == flag);
    let (rust, python) = (!has("--python-only"), !has("--rust-only"));

    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    if rust && !has("--no-lint") {
        // The style the project holds itself to: rustfmt, and clippy with warnings denied.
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
        ]))?;
    }
    // The FMUs, once, for the composer's FMI tests, the leak check and the cross-tool
    // tests.
    crate::fmu::run(root, &[])?;
    if rust {
        run_checked(Command::new(&cargo).current_dir(root).args([
            "test",
            "--workspace",
            "--release",
        ]))?;
    }
    if rust && !has("--no-leak-check") {
        crate::leak::run(root, &["--quick".to_string(), "--no-build".to_string()])?;
    }
    // The cross-tool tests last, so the run ends on pytest's summary line.
    if python {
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
            .args(pytest_args)
            .env("PROJECT_ROOT", root);
        run_checked(&mut pytest)?;
    }
    Ok(())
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

//! Project tasks: `cargo xtask test` runs every test (Rust and the cross-tool Python
//! suite; `--fast` the quick tier for the edit loop); `cargo xtask fmu` builds and
//! packages the FMUs into `target/fmu/`; `cargo xtask leak-check` cycles every FMU
//! natively and under valgrind (see `leak.rs`). The command line is one [`Cli`] with a
//! subcommand per task; each task's flags are its module's `Args`.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::Command;

mod drop;
mod fmu;
mod golden;
mod leak;
mod readme;
mod reproduce;
mod setup;
mod test;

/// The project's tasks (run from anywhere in the workspace).
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask")]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Debug, Subcommand)]
enum Task {
    /// Run the test suite: lint, FMUs, Rust tests, leak check, Python (or one tier of it)
    Test(test::Args),
    /// One atom drop of the closed loop through the FMI master: drop.csv and drop.svg
    Drop(drop::Args),
    /// Build and package the FMUs into target/fmu/*.fmu
    Fmu(fmu::Args),
    /// Rewrite modelDescription/golden/ from the declarations (--update: the golden runs too)
    Golden(golden::Args),
    /// Rewrite docs/fmus.md's variable tables from the declarations
    Readme,
    /// The reproduction report: docs/reproduction/ (extra arguments go to `composer reproduce`)
    Reproduce(reproduce::Args),
    /// Cycle every FMU natively and under valgrind: nothing may leak
    LeakCheck(leak::Args),
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let root = workspace_root();
    // One table store for every process a task starts (the test tiers run hundreds that
    // build the same coefficient tables), unless the caller named one. Set before any
    // thread starts.
    if std::env::var_os(cavity_qed::store::ENV).is_none() {
        std::env::set_var(
            cavity_qed::store::ENV,
            crate::fmu::target_dir(&root).join("table-cache"),
        );
    }
    match cli.task {
        Task::Test(args) => test::run(&root, &args),
        Task::Drop(args) => drop::run(&root, &args),
        Task::Fmu(args) => fmu::task(&root, &args),
        Task::Golden(args) => golden::run(&root, &args),
        Task::Readme => readme::run(&root),
        Task::Reproduce(args) => reproduce::run(&root, &args),
        Task::LeakCheck(args) => leak::run(&root, &args),
    }
}

/// The workspace root: the parent of this crate's manifest directory.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// Runs a command, failing with its command line if it cannot start or exits non-zero.
pub fn run_checked(cmd: &mut Command) -> Result<()> {
    let shown = format!("{cmd:?}");
    let status = cmd
        .status()
        .with_context(|| format!("could not start {shown}"))?;
    if !status.success() {
        bail!("{shown} failed with {status}");
    }
    Ok(())
}

#[cfg(test)]
mod cli_tests {
    use super::{Cli, Task};
    use clap::{CommandFactory, Parser};

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("cargo xtask").chain(args.iter().copied()))
    }

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn test_flags_and_pytest_arguments() {
        let Task::Test(a) = parse(&["test", "--no-lint", "--", "-k", "fmpy", "-x"])
            .unwrap()
            .task
        else {
            panic!("not test")
        };
        assert!(a.no_lint && !a.fast && !a.rust_only);
        assert_eq!(a.pytest_args, ["-k", "fmpy", "-x"]);
        assert!(parse(&["test", "--fast"]).is_ok());
        assert!(parse(&["test", "--rust-only", "--python-only"]).is_err());
        assert!(parse(&["test", "--fast", "--python-only"]).is_err());
        assert!(parse(&["test", "--fast", "--", "-k", "x"]).is_err());
        assert!(parse(&["test", "--bogus"]).is_err());
    }

    #[test]
    fn drop_checks_its_seed() {
        let Task::Drop(a) = parse(&["drop", "--seed", "12", "--system", "x.mo"])
            .unwrap()
            .task
        else {
            panic!("not drop")
        };
        assert_eq!(a.seed, 12);
        assert_eq!(a.system.as_deref(), Some(std::path::Path::new("x.mo")));
        assert!(parse(&["drop", "--seed", "-1"]).is_err());
        assert!(parse(&["drop", "--seed"]).is_err());
    }

    #[test]
    fn reproduce_passes_its_arguments_through() {
        let Task::Reproduce(a) = parse(&["reproduce", "--fraction", "0.1", "--reading", "probe"])
            .unwrap()
            .task
        else {
            panic!("not reproduce")
        };
        assert_eq!(a.args, ["--fraction", "0.1", "--reading", "probe"]);
    }

    #[test]
    fn leak_check_flags() {
        let Task::LeakCheck(a) = parse(&["leak-check", "--quick", "--no-build"])
            .unwrap()
            .task
        else {
            panic!("not leak-check")
        };
        assert!(a.quick && a.no_build && !a.native_only && !a.require_valgrind);
        assert!(parse(&["golden", "--update"]).is_ok());
        assert!(parse(&["golden", "--bogus"]).is_err());
        assert!(parse(&["fmu", "--bogus"]).is_err());
    }
}

//! Project tasks: `cargo xtask test` runs every test (Rust and the cross-tool Python
//! suite); `cargo xtask fmu` builds and packages the FMUs into `target/fmu/`;
//! `cargo xtask leak-check` cycles every FMU natively and under valgrind (see `leak.rs`).

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

mod drop;
mod fmu;
mod golden;
mod leak;
mod readme;
mod reproduce;
mod test;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = workspace_root();
    match args.first().map(String::as_str) {
        Some("test") => test::run(&root, &args[1..]),
        Some("fmu") => fmu::run(&root, &args[1..]).map(|_| ()),
        Some("leak-check") => leak::run(&root, &args[1..]),
        Some("golden") => golden::run(&root, &args[1..]),
        Some("drop") => drop::run(&root, &args[1..]),
        Some("readme") => readme::run(&root),
        Some("reproduce") => reproduce::run(&root, &args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask <task>\n\n\
                 tasks:\n  \
                 test [--rust-only|--python-only|--no-lint|--no-leak-check] [-- PYTEST ARGS]\n\
                 \x20                                                  run the whole test suite\n  \
                 drop [--seed N] [--system FILE.mo]              one atom drop of the closed loop: drop.csv, drop.svg\n  \
                 fmu                                              build target/fmu/*.fmu\n  \
                 golden [--update]                                rewrite modelDescription/golden/ from the declarations;\n\
                 \x20                                                  --update also the golden runs (composer/tests/golden/)\n  \
                 readme                                           rewrite docs/fmus.md's variable tables from the declarations\n  \
                 reproduce [ARGS]                                 the reproduction report: docs/reproduction/ (ARGS to composer reproduce)\n  \
                 leak-check [--quick] [--native-only] [--require-valgrind] [--no-build]\n\
                 \x20                                                  cycle every FMU natively and under valgrind: no leak"
            );
            std::process::exit(2);
        }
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

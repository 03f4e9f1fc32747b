//! `cargo xtask reproduce [ARGS]`: the reproduction report. Packages the FMUs, builds the
//! composer and runs `composer reproduce` from the workspace root with the source
//! revision (`git describe --always --dirty`), writing `docs/reproduction/` (the
//! committed report) and the data sets into `target/reproduction/`. Extra arguments go
//! to `composer reproduce` (e.g. `--fraction 0.1` for a quick look, which the report
//! marks as partial).

use crate::run_checked;
use anyhow::Result;
use std::path::Path;
use std::process::Command;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Arguments for `composer reproduce` (e.g. `--fraction 0.1`; see `composer reproduce --help`)
    #[arg(
        value_name = "ARGS",
        trailing_var_arg = true,
        allow_hyphen_values = true
    )]
    pub args: Vec<String>,
}

pub fn run(root: &Path, args: &Args) -> Result<()> {
    let composer = crate::fmu::composer(root)?;
    let revision = Command::new("git")
        .current_dir(root)
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    run_checked(
        Command::new(&composer)
            .current_dir(root)
            .args(["reproduce", "--revision", &revision])
            .args(&args.args),
    )
}

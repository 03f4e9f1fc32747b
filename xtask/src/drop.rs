//! `cargo xtask drop [--seed N] [--system FILE.mo]`: the README's main command. Packages
//! the FMUs, builds the composer, runs one atom drop of the closed-loop example through
//! the FMI master and draws it: `drop.csv` and `drop.svg` in the current folder.

use crate::run_checked;
use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The drop's random seed (the system's `seed` parameter)
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub seed: u32,
    /// The system file to run [default: examples/WaitCycle3D.mo]
    #[arg(long, value_name = "FILE.mo")]
    pub system: Option<PathBuf>,
}

pub fn run(root: &Path, args: &Args) -> Result<()> {
    let system = args
        .system
        .clone()
        .unwrap_or_else(|| root.join("examples/WaitCycle3D.mo"));
    let seed = args.seed;
    let composer = crate::fmu::composer(root)?;
    run_checked(Command::new(&composer).arg("run").arg(&system).args([
        "--set",
        &format!("seed={seed}"),
        "--out",
        "drop.csv",
    ]))?;
    run_checked(Command::new(&composer).args(["plot", "drop.csv", "-o", "drop.svg"]))?;
    Ok(())
}

//! `cargo xtask drop [--seed N] [--system FILE.mo]`: the README's main command. Packages
//! the FMUs, builds the composer, runs one atom drop of the closed-loop example through
//! the FMI master and draws it: `drop.csv` and `drop.svg` in the current folder.

use crate::run_checked;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let mut seed = "8".to_string();
    let mut system = root.join("examples/WaitCycle3D.mo");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seed" => {
                seed = it.next().context("--seed needs a value")?.clone();
                if seed.parse::<u32>().is_err() {
                    bail!("--seed {seed}: a whole number >= 0");
                }
            }
            "--system" => system = PathBuf::from(it.next().context("--system needs a file")?),
            other => {
                bail!("xtask drop: unknown option {other}; options: --seed N, --system FILE.mo")
            }
        }
    }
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

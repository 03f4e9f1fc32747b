//! The golden files.
//!
//! * modelDescription: every FMU's generated `modelDescription.xml` is kept in
//!   `modelDescription/golden/<ModelName>.xml`, so any change to a declaration (a name,
//!   a unit, a start value, a description) shows up in review. A test fails when they are
//!   stale; `cargo xtask golden` rewrites them.
//! * Runs: the CSVs of `composer::golden::CASES` (hash, row count, every 50th row) in
//!   `paper-study/tests/golden/`, checked by `paper-study/tests/golden_runs.rs`. `cargo xtask
//!   golden --update` rewrites both kinds: the modelDescription files, then the FMUs
//!   packaged afresh, then the runs.

use crate::fmu::FMUS;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The golden file of a model.
fn golden_path(root: &Path, model_name: &str) -> PathBuf {
    root.join("modelDescription/golden")
        .join(format!("{model_name}.xml"))
}

/// The FMUs whose golden file differs from the generated XML (or is missing).
#[cfg(test)]
fn stale(root: &Path) -> Vec<String> {
    FMUS.iter()
        .map(|spec| (spec.table)())
        .filter(|md| {
            std::fs::read_to_string(golden_path(root, &md.model_name)).ok() != Some(md.to_xml())
        })
        .map(|md| md.model_name)
        .collect()
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Also package the FMUs afresh and rewrite the golden runs (paper-study/tests/golden/)
    #[arg(long)]
    pub update: bool,
}

/// `cargo xtask golden [--update]`.
pub fn run(root: &Path, args: &Args) -> Result<()> {
    model_descriptions(root)?;
    if !args.update {
        println!(
            "xtask: golden: the golden runs in paper-study/tests/golden/ are rewritten by \
             `cargo xtask golden --update`"
        );
        return Ok(());
    }
    crate::fmu::run(root)?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    crate::run_checked(
        std::process::Command::new(cargo)
            .current_dir(root)
            .args([
                "test",
                "--release",
                "-p",
                "paper-study",
                "--test",
                "golden_runs",
                "--",
                "--nocapture",
                "golden_runs_have_not_moved",
            ])
            .env("COMPOSER_GOLDEN_UPDATE", "1"),
    )?;
    println!("xtask: golden: rewrote paper-study/tests/golden/; review the diff");
    Ok(())
}

/// Rewrites every golden modelDescription from the declarations.
fn model_descriptions(root: &Path) -> Result<()> {
    for spec in FMUS {
        let md = (spec.table)();
        let path = golden_path(root, &md.model_name);
        std::fs::write(&path, md.to_xml())
            .with_context(|| format!("writing {}", path.display()))?;
        println!("xtask: golden: wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn generated_model_descriptions_match_the_golden_files() {
        let stale = super::stale(&crate::workspace_root());
        assert!(
            stale.is_empty(),
            "the generated modelDescription of {} differs from modelDescription/golden/; if the \
             change is intended, run `cargo xtask golden` and review the diff",
            stale.join(", ")
        );
    }
}

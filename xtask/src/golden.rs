//! The golden modelDescription files: every FMU's generated `modelDescription.xml` is
//! kept in `modelDescription/golden/<ModelName>.xml`, so any change to a declaration
//! (a name, a unit, a start value, a description) shows up in review. A test fails when
//! they are stale; `cargo xtask golden` rewrites them.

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

/// `cargo xtask golden`: rewrites every golden file from the declarations.
pub fn run(root: &Path) -> Result<()> {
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

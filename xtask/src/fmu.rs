//! `cargo xtask fmu`: builds and packages the FMUs (filled in with the export layer).

use anyhow::Result;
use std::path::{Path, PathBuf};

pub fn run(_root: &Path, _args: &[String]) -> Result<Vec<PathBuf>> {
    Ok(Vec::new())
}

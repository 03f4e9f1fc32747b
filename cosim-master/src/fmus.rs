//! The FMUs of a process, each extracted and loaded once and shared by every instance.

use fmi2_import::Fmu;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// An FMU that could not be opened or loaded, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("cannot load the FMU {}: {message}", path.display())]
pub struct LoadError {
    pub path: PathBuf,
    pub message: String,
}

/// The loaded FMUs by path; clones share the loaded libraries.
#[derive(Clone, Debug, Default)]
pub struct FmuCache {
    fmus: HashMap<PathBuf, Fmu>,
}

impl FmuCache {
    /// The loaded FMU at `path` (opened on first use).
    pub fn get(&mut self, path: &Path) -> Result<Fmu, LoadError> {
        if let Some(f) = self.fmus.get(path) {
            return Ok(f.clone());
        }
        let load = |message: String| LoadError {
            path: path.to_owned(),
            message,
        };
        let fmu = match Fmu::open(path) {
            // A binary that uses libpython without linking it (pythonfmu's): load the
            // interpreter's library globally and try once more.
            Err(fmi2_import::Error::NeedsLibpython { message, .. }) => {
                let needs =
                    format!("its binary needs libpython, which it does not link ({message})");
                let lib = crate::python_fmu::preload_libpython().map_err(|why| {
                    load(format!("{needs}; {why}; fix: {}", crate::python_fmu::FIX))
                })?;
                Fmu::open(path).map_err(|e| {
                    load(format!(
                        "{e} (with {} loaded globally); fix: {}",
                        lib.display(),
                        crate::python_fmu::FIX
                    ))
                })?
            }
            Err(fmi2_import::Error::MissingFile {
                looked_for,
                contents,
                ..
            }) if looked_for.starts_with("binaries/") => {
                return Err(load(format!(
                    "it has no binary for this platform: no {looked_for} (the archive \
                     contains: {}); fix: build or export the FMU for {} (this project's \
                     FMUs: `cargo xtask fmu`), or get one that ships binaries/{}/",
                    contents.join(", "),
                    fmi2_import::PLATFORM,
                    fmi2_import::PLATFORM
                )))
            }
            r => r.map_err(|e| load(e.to_string()))?,
        };
        self.fmus.insert(path.to_owned(), fmu.clone());
        Ok(fmu)
    }
}

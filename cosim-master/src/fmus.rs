//! The FMUs of a process, each extracted and loaded once and shared by every instance:
//! FMI 2.0 through `fmi2-import`, FMI 3.0 through `fmi3-import`, told apart by the
//! archive's `fmiVersion`.

use crate::fmi3_slave::Fmi3Slave;
use crate::fmi_slave::FmiSlave;
use crate::Slave;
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

/// A loaded FMU of either standard.
#[derive(Clone, Debug)]
pub enum LoadedFmu {
    Fmi2(Fmu),
    Fmi3(fmi3_import::Fmu),
}

impl LoadedFmu {
    /// What instantiation checks: the GUID (FMI 2.0) or the instantiationToken (3.0).
    pub fn token(&self) -> &str {
        match self {
            LoadedFmu::Fmi2(f) => f.guid(),
            LoadedFmu::Fmi3(f) => f.instantiation_token(),
        }
    }

    /// A new instance named `name` as a slave of the master.
    pub fn slave(&self, name: &str) -> Result<Box<dyn Slave>, String> {
        Ok(match self {
            LoadedFmu::Fmi2(f) => Box::new(FmiSlave::new(
                f.instantiate(name).map_err(|e| e.to_string())?,
            )),
            LoadedFmu::Fmi3(f) => Box::new(Fmi3Slave::new(
                f.instantiate(name).map_err(|e| e.to_string())?,
            )),
        })
    }

    /// The FMI 2.0 FMU, if it is one.
    pub fn fmi2(&self) -> Option<&Fmu> {
        match self {
            LoadedFmu::Fmi2(f) => Some(f),
            LoadedFmu::Fmi3(_) => None,
        }
    }
}

/// The loaded FMUs by path; clones share the loaded libraries.
#[derive(Clone, Debug, Default)]
pub struct FmuCache {
    fmus: HashMap<PathBuf, LoadedFmu>,
}

impl FmuCache {
    /// The loaded FMU at `path` (opened on first use).
    pub fn get(&mut self, path: &Path) -> Result<LoadedFmu, LoadError> {
        if let Some(f) = self.fmus.get(path) {
            return Ok(f.clone());
        }
        let load = |message: String| LoadError {
            path: path.to_owned(),
            message,
        };
        // The standard decides the importer before anything is extracted.
        let version = fmu_archive::fmi_version(path, &fmu_archive::Limits::DEFAULT);
        if version.as_deref().is_some_and(|v| v.starts_with("3.")) {
            let fmu = open3(path).map_err(load)?;
            self.fmus.insert(path.to_owned(), fmu.clone());
            return Ok(fmu);
        }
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
        let fmu = LoadedFmu::Fmi2(fmu);
        self.fmus.insert(path.to_owned(), fmu.clone());
        Ok(fmu)
    }
}

/// An FMI 3.0 archive, with the fix for one without a binary of this platform.
fn open3(path: &Path) -> Result<LoadedFmu, String> {
    match fmi3_import::Fmu::open(path) {
        Ok(f) => Ok(LoadedFmu::Fmi3(f)),
        Err(fmi3_import::Error::MissingFile {
            looked_for,
            contents,
            ..
        }) if looked_for.starts_with("binaries/") => Err(format!(
            "it has no binary for this platform: no {looked_for} (the archive contains: {}); \
             fix: build or export the FMU for {p} (this project's FMUs: `cargo xtask fmu`), \
             or get one that ships binaries/{p}/",
            contents.join(", "),
            p = fmi3_import::PLATFORM
        )),
        Err(e) => Err(e.to_string()),
    }
}

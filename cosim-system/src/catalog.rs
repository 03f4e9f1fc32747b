//! How a component's type finds its FMU: a [`Catalog`] maps a type name to the FMU's
//! path and its model description.
//!
//! [`SearchPath`] is the one the command line uses, a MODELICAPATH for FMUs: the type
//! `AtomCavity` is the file `AtomCavity.fmu` (or an unpacked folder `AtomCavity/` with a
//! `modelDescription.xml`) in the first folder that has it, searched in this order:
//!
//! 1. the folders given on the command line (`--fmu-path`), in order;
//! 2. the folders in the environment variable `COMPOSER_FMU_PATH` (separated like
//!    `PATH`);
//! 3. the system file's own folder;
//! 4. `target/fmu/` in the system file's folder and in each folder above it, nearest
//!    first, which finds a checkout's freshly built FMUs (`cargo xtask fmu`).
//!
//! A component can also name its file: `AtomCavity plant annotation(__Composer(fmu =
//! "lib/AtomCavity.fmu"));`, relative to the system file's folder.
//!
//! [`MemoryCatalog`] holds descriptions already read (e.g. golden
//! `modelDescription.xml` files), for tests and for re-validating a loaded system.

use model_description::ModelDescription;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The environment variable with extra FMU folders.
pub const FMU_PATH_VAR: &str = "COMPOSER_FMU_PATH";

/// An FMU a type resolved to.
#[derive(Clone, Debug)]
pub struct FmuEntry {
    /// Where the FMU is (the `.fmu` file, the unpacked folder or the XML file read).
    pub path: PathBuf,
    /// Its model description.
    pub model: Arc<ModelDescription>,
    /// Its GUID (FMI 2.0) or instantiationToken (FMI 3.0), which instantiation checks.
    pub guid: String,
    /// Its `fmiVersion` (`2.0`, `3.0`).
    pub fmi_version: String,
    /// The rules of FMI 2.0 its description breaks although it reads (each with its
    /// line): the system warns of them and runs the FMU as it is.
    pub rule_breaks: Vec<String>,
}

/// Why a catalog has no FMU for a type.
#[derive(Clone, Debug, PartialEq)]
pub enum CatalogError {
    /// No folder has it; these were searched.
    NotFound { searched: Vec<PathBuf> },
    /// The file is there but is not a usable FMI 2.0 FMU.
    Invalid { path: PathBuf, reason: String },
}

impl fmt::Display for CatalogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CatalogError::NotFound { searched } => {
                let dirs: Vec<String> = searched.iter().map(|p| p.display().to_string()).collect();
                write!(f, "not found in {}", dirs.join(", "))
            }
            CatalogError::Invalid { path, reason } => write!(f, "{}: {reason}", path.display()),
        }
    }
}

/// Maps component type names to FMUs.
pub trait Catalog {
    /// The FMU of the type `type_name`.
    fn find(&self, type_name: &str) -> Result<FmuEntry, CatalogError>;

    /// The FMU at `path` (a component's `__Composer(fmu = ...)` annotation).
    fn open(&self, path: &Path) -> Result<FmuEntry, CatalogError> {
        read_fmu(path)
    }

    /// The type names this catalog can find, for a did-you-mean.
    fn type_names(&self) -> Vec<String>;
}

/// Descriptions held in memory, by type name.
#[derive(Clone, Debug, Default)]
pub struct MemoryCatalog {
    entries: BTreeMap<String, FmuEntry>,
}

impl MemoryCatalog {
    /// An empty catalog.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds (or replaces) the FMU of `type_name`.
    pub fn insert(&mut self, type_name: &str, entry: FmuEntry) {
        self.entries.insert(type_name.to_string(), entry);
    }

    /// A catalog of `modelDescription.xml` files, each under its modelIdentifier and its
    /// modelName.
    pub fn from_xml_files<P: AsRef<Path>>(paths: &[P]) -> Result<Self, CatalogError> {
        let mut catalog = Self::new();
        for path in paths {
            let entry = read_fmu(path.as_ref())?;
            catalog.insert(&entry.model.model_name.clone(), entry.clone());
            catalog.insert(&entry.model.model_identifier.clone(), entry);
        }
        Ok(catalog)
    }
}

impl Catalog for MemoryCatalog {
    fn find(&self, type_name: &str) -> Result<FmuEntry, CatalogError> {
        self.entries
            .get(type_name)
            .cloned()
            .ok_or(CatalogError::NotFound {
                searched: Vec::new(),
            })
    }

    fn open(&self, path: &Path) -> Result<FmuEntry, CatalogError> {
        match self.entries.values().find(|e| e.path == path) {
            Some(e) => Ok(e.clone()),
            None => read_fmu(path),
        }
    }

    fn type_names(&self) -> Vec<String> {
        self.entries.keys().cloned().collect()
    }
}

/// FMUs found by file name in a list of folders (see the module documentation).
#[derive(Debug, Default)]
pub struct SearchPath {
    dirs: Vec<PathBuf>,
    read: Mutex<HashMap<PathBuf, FmuEntry>>,
}

impl SearchPath {
    /// Searches exactly `dirs`, in order.
    pub fn new(dirs: Vec<PathBuf>) -> Self {
        Self {
            dirs,
            read: Mutex::default(),
        }
    }

    /// The standard order for a system file: `fmu_path` (the command line's), then
    /// `COMPOSER_FMU_PATH`, then the system's folder and the `target/fmu/` folders.
    pub fn standard(system_file: &Path, fmu_path: &[PathBuf]) -> Self {
        let env = std::env::var_os(FMU_PATH_VAR);
        Self::new(standard_dirs(system_file, fmu_path, env.as_deref()))
    }

    /// The folders searched, in order.
    pub fn dirs(&self) -> &[PathBuf] {
        &self.dirs
    }

    fn read_cached(&self, path: &Path) -> Result<FmuEntry, CatalogError> {
        let mut read = self.read.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(e) = read.get(path) {
            return Ok(e.clone());
        }
        let e = read_fmu(path)?;
        read.insert(path.to_path_buf(), e.clone());
        Ok(e)
    }
}

/// [`SearchPath::standard`]'s folders, with the environment variable's value given.
pub fn standard_dirs(
    system_file: &Path,
    fmu_path: &[PathBuf],
    env: Option<&std::ffi::OsStr>,
) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = fmu_path.to_vec();
    dirs.extend(
        env.map(|v| std::env::split_paths(v).collect::<Vec<_>>())
            .unwrap_or_default(),
    );
    let folder = match system_file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let folder = folder.canonicalize().unwrap_or(folder);
    dirs.push(folder.clone());
    dirs.extend(folder.ancestors().map(|a| a.join("target").join("fmu")));
    dirs
}

impl Catalog for SearchPath {
    /// The file `<type>.fmu` (or folder `<type>/`) in the first folder that has it; else
    /// the first FMU in the folders, in order, whose modelIdentifier or modelName is the
    /// type (a file named otherwise, or a modelName such as `'Van der Pol
    /// oscillator'`).
    fn find(&self, type_name: &str) -> Result<FmuEntry, CatalogError> {
        for dir in &self.dirs {
            for candidate in [dir.join(format!("{type_name}.fmu")), dir.join(type_name)] {
                if candidate.exists() {
                    return self.read_cached(&candidate);
                }
            }
        }
        for dir in &self.dirs {
            for path in fmu_files(dir) {
                if let Ok(e) = self.read_cached(&path) {
                    if e.model.model_identifier == type_name || e.model.model_name == type_name {
                        return Ok(e);
                    }
                }
            }
        }
        Err(CatalogError::NotFound {
            searched: self.dirs.clone(),
        })
    }

    fn open(&self, path: &Path) -> Result<FmuEntry, CatalogError> {
        self.read_cached(path)
    }

    fn type_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .dirs
            .iter()
            .flat_map(|d| fmu_files(d))
            .filter_map(|path| path.file_stem()?.to_str().map(String::from))
            .collect();
        names.sort();
        names.dedup();
        names
    }
}

/// The FMUs of `dir`, `.fmu` files and unpacked folders (with a `modelDescription.xml`),
/// sorted by name (none if it cannot be read).
fn fmu_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| {
            (p.extension().is_some_and(|x| x == "fmu") && p.is_file())
                || p.join("modelDescription.xml").is_file()
        })
        .collect();
    files.sort();
    files
}

/// Reads the model description of an FMU: a `.fmu` archive, an unpacked FMU folder, or
/// a `modelDescription.xml` file itself.
pub fn read_fmu(path: &Path) -> Result<FmuEntry, CatalogError> {
    let invalid = |reason: String| CatalogError::Invalid {
        path: path.to_path_buf(),
        reason,
    };
    let limit = fmu_archive::Limits::DEFAULT.max_xml_bytes;
    let too_large = || {
        invalid(format!(
            "modelDescription.xml is larger than the limit of {limit} bytes"
        ))
    };
    // The XML file of an unpacked folder, or the file given.
    let plain_file = |file: &Path, what: &str| -> Result<Vec<u8>, CatalogError> {
        let f = std::fs::File::open(file).map_err(|e| invalid(format!("{what} ({e})")))?;
        let mut bytes = Vec::new();
        match fmu_archive::copy_limited(&mut &f, &mut bytes, limit) {
            Ok(Some(_)) => Ok(bytes),
            Ok(None) => Err(too_large()),
            Err(fmu_archive::CopyError::Read(e) | fmu_archive::CopyError::Write(e)) => {
                Err(invalid(format!("{what} ({e})")))
            }
        }
    };
    let bytes = if path.is_dir() {
        plain_file(
            &path.join("modelDescription.xml"),
            "no readable modelDescription.xml in the folder",
        )?
    } else if path.extension().is_some_and(|e| e == "xml") {
        plain_file(path, "cannot read it")?
    } else {
        let file = std::fs::File::open(path).map_err(|e| invalid(e.to_string()))?;
        let mut zip = zip::ZipArchive::new(file)
            .map_err(|e| invalid(format!("not an FMU (not a zip archive: {e})")))?;
        let mut entry = zip.by_name("modelDescription.xml").map_err(|_| {
            invalid("not an FMU: no modelDescription.xml at the archive's root".into())
        })?;
        if entry.size() > limit {
            return Err(too_large());
        }
        let mut bytes = Vec::new();
        match fmu_archive::copy_limited(&mut entry, &mut bytes, limit) {
            Ok(Some(_)) => bytes,
            Ok(None) => return Err(too_large()),
            Err(fmu_archive::CopyError::Read(e) | fmu_archive::CopyError::Write(e)) => {
                return Err(invalid(format!("modelDescription.xml: {e}")))
            }
        }
    };
    let xml = model_description::xml_text(&bytes).map_err(|e| invalid(e.to_string()))?;
    let parsed = ModelDescription::from_xml(xml).map_err(|e| invalid(e.to_string()))?;
    if parsed.description.model_identifier.is_empty() {
        return Err(invalid(format!(
            "`{}` has no <CoSimulation> element: it is a Model Exchange FMU, and the \
             composer runs Co-Simulation FMUs (export it for Co-Simulation, with its \
             solver inside)",
            parsed.description.model_name
        )));
    }
    Ok(FmuEntry {
        path: path.to_path_buf(),
        rule_breaks: parsed.rule_breaks().iter().map(|e| e.to_string()).collect(),
        model: Arc::new(parsed.description),
        guid: parsed.guid,
        fmi_version: parsed.fmi_version,
    })
}

//! [`Fmu`]: one loaded FMU binary with its model description, shared by its instances.

use crate::archive::Archive;
use crate::error::{Error, Result};
use crate::foreign_str::{self, ForeignStr};
use crate::instance::{Instance, InstanceOptions};
use crate::library::{load, Loaded};
use fmi2_sys::Fmi2Functions;
use libloading::os::unix::Library;
use model_description::ModelDescription;
use std::collections::HashMap;
use std::mem::ManuallyDrop;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, Weak};
use std::time::SystemTime;

/// A loaded FMU. Cloning is cheap (an `Arc`); every clone and every [`Instance`] keeps
/// the library loaded, so many instances on many threads share one binary. The library
/// is closed, and the extraction folder removed, when the last of them drops (unless
/// [`Fmu::keep_loaded_until_exit`] was called).
#[derive(Clone)]
pub struct Fmu {
    inner: Arc<Inner>,
}

struct Inner {
    functions: Fmi2Functions,
    library: ManuallyDrop<Library>,
    keep_loaded: AtomicBool,
    library_path: PathBuf,
    description: ModelDescription,
    guid: String,
    resource_uri: Option<String>,
    /// Dropped after the library is closed (fields drop after `Drop::drop`).
    archive: Option<Arc<Archive>>,
}

impl Drop for Inner {
    fn drop(&mut self) {
        // SAFETY: taken exactly once, here; no function pointer of the table is used
        // afterwards (the table dies with `self`, and every Instance holds an Arc).
        let library = unsafe { ManuallyDrop::take(&mut self.library) };
        if self.keep_loaded.load(Ordering::Relaxed) {
            let _handle = library.into_raw();
        } else {
            drop(library);
        }
    }
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model", &self.inner.description.model_name)
            .field("guid", &self.inner.guid)
            .field("library", &self.inner.library_path)
            .finish_non_exhaustive()
    }
}

/// The FMUs opened with [`Fmu::open`] and still alive, by canonical path, size and
/// modification time: opening one again shares its extraction and library.
type Cache = Mutex<HashMap<(PathBuf, u64, Option<SystemTime>), Weak<Inner>>>;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(Default::default)
}

impl Fmu {
    /// Opens an `.fmu`: extracted once into a private temporary folder, its
    /// modelDescription.xml read (FMI 2.0, Co-Simulation), its
    /// `binaries/linux64/<modelIdentifier>.so` loaded with all 34 functions resolved.
    /// While the returned `Fmu` (or a clone, or an instance) lives, opening the same
    /// unchanged file again returns the same one.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu> {
        let path = path.as_ref();
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        let canonical = path.canonicalize().map_err(io)?;
        let meta = std::fs::metadata(&canonical).map_err(io)?;
        let key = (canonical, meta.len(), meta.modified().ok());
        let mut cache = cache().lock().unwrap_or_else(|e| e.into_inner());
        if let Some(inner) = cache.get(&key).and_then(Weak::upgrade) {
            return Ok(Fmu { inner });
        }
        let fmu = Fmu::from_archive(Arc::new(Archive::extract(path)?))?;
        cache.retain(|_, weak| weak.strong_count() > 0);
        cache.insert(key, Arc::downgrade(&fmu.inner));
        Ok(fmu)
    }

    /// Loads the binary of an extracted archive. Several `Fmu`s of one archive share the
    /// library (`dlopen` of one path returns one handle).
    pub fn from_archive(archive: Arc<Archive>) -> Result<Fmu> {
        let Loaded { library, functions } = load(archive.binary())?;
        Ok(Fmu {
            inner: Arc::new(Inner {
                functions,
                library: ManuallyDrop::new(library),
                keep_loaded: AtomicBool::new(false),
                library_path: archive.binary().to_path_buf(),
                description: archive.model_description().clone(),
                guid: archive.guid().to_owned(),
                resource_uri: Some(archive.resource_uri()),
                archive: Some(archive),
            }),
        })
    }

    /// An FMU from its parts, without an archive: a binary (e.g. a crate's freshly built
    /// cdylib, see [`crate::find_cdylib`]) and the description it was built from, whose
    /// [`ModelDescription::guid`] is the GUID passed to `fmi2Instantiate`. Instances get
    /// no resource location unless [`InstanceOptions::resource_location`] gives one.
    pub fn from_parts(library: impl AsRef<Path>, description: ModelDescription) -> Result<Fmu> {
        let path = library.as_ref();
        if description.model_identifier.is_empty() {
            return Err(Error::NoCoSimulation {
                path: path.to_path_buf(),
            });
        }
        let Loaded { library, functions } = load(path)?;
        Ok(Fmu {
            inner: Arc::new(Inner {
                functions,
                library: ManuallyDrop::new(library),
                keep_loaded: AtomicBool::new(false),
                library_path: path.to_path_buf(),
                guid: description.guid(),
                description,
                resource_uri: None,
                archive: None,
            }),
        })
    }

    /// Creates an instance named `name` with the default options (logging off, the
    /// archive's resources).
    pub fn instantiate(&self, name: &str) -> Result<Instance> {
        self.instantiate_with(&InstanceOptions {
            name: name.into(),
            ..InstanceOptions::default()
        })
    }

    /// Creates an instance.
    pub fn instantiate_with(&self, options: &InstanceOptions) -> Result<Instance> {
        Instance::new(self.clone(), options)
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.inner.description
    }
    pub fn guid(&self) -> &str {
        &self.inner.guid
    }
    /// The loaded binary.
    pub fn library_path(&self) -> &Path {
        &self.inner.library_path
    }
    /// The archive this FMU was extracted from, if it came from one.
    pub fn archive(&self) -> Option<&Arc<Archive>> {
        self.inner.archive.as_ref()
    }
    /// The `file:` URI of the extracted `resources/` folder, if any.
    pub fn resource_uri(&self) -> Option<&str> {
        self.inner.resource_uri.as_deref()
    }

    /// The raw table of the 34 functions: the escape hatch for calls the safe API does
    /// not make (deliberately illegal ones in tests, say). The pointers are valid while
    /// this `Fmu` (or a clone, or an instance) lives; calling them is `unsafe` and must
    /// follow the FMI 2.0 calling convention. A raw call does not mark its instance as
    /// the one in a call, so lines the FMU logs in it with a foreign
    /// `componentEnvironment` go to [`crate::unclaimed_log`].
    pub fn functions(&self) -> &Fmi2Functions {
        &self.inner.functions
    }

    /// `fmi2GetVersion()` (`"2.0"` for an FMI 2.0 FMU).
    pub fn version(&self) -> String {
        // SAFETY: takes no argument; the string it returns is not trusted.
        let s = unsafe { (self.inner.functions.get_version)() };
        static_string(s, "fmi2GetVersion")
    }
    /// `fmi2GetTypesPlatform()` (`"default"` for the standard headers).
    pub fn types_platform(&self) -> String {
        // SAFETY: as for `version`.
        let s = unsafe { (self.inner.functions.get_types_platform)() };
        static_string(s, "fmi2GetTypesPlatform")
    }

    /// Never closes the library, not even when the last handle drops: its code and its
    /// process-wide data stay mapped until the process exits, as for an importer that
    /// keeps the FMU (valgrind then reports a binary's process-wide caches as
    /// reachable, not lost).
    pub fn keep_loaded_until_exit(&self) {
        self.inner.keep_loaded.store(true, Ordering::Relaxed);
    }
}

/// The string a function of `call` returned, read without trusting the pointer: `""`
/// for NULL, `<unreadable fmi2GetVersion pointer 0x..>` for garbage.
fn static_string(s: fmi2_sys::fmi2String, call: &str) -> String {
    match foreign_str::read(s, 4096) {
        ForeignStr::Null => String::new(),
        other => other.render(call),
    }
}

/// The cdylib `lib<name>.so` that cargo built next to the running test, benchmark or
/// binary (in its directory or the one above, i.e. `target/<profile>/deps/` or
/// `target/<profile>/`). For tests of an FMU crate through its real C ABI:
/// `Fmu::from_parts(find_cdylib("fmu_controller")?, table)`.
pub fn find_cdylib(name: &str) -> Result<PathBuf> {
    let file = format!("lib{name}.so");
    let exe = std::env::current_exe().map_err(|source| Error::Io {
        path: PathBuf::from("/proc/self/exe"),
        source,
    })?;
    let dirs: Vec<PathBuf> = exe
        .ancestors()
        .skip(1)
        .take(2)
        .map(Path::to_path_buf)
        .collect();
    match dirs.iter().map(|d| d.join(&file)).find(|p| p.is_file()) {
        Some(path) => Ok(path),
        None => Err(Error::NotBuilt {
            name: file,
            looked_in: dirs,
        }),
    }
}

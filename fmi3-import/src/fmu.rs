//! [`Fmu`]: one extracted FMI 3.0 archive with its loaded binary, shared by its
//! instances.

use crate::error::{Error, Result};
use crate::instance::Instance;
use fmi2_import::core::{archive_summary, open_exporting, OpenError};
use fmi3_sys::{Fmi3Functions, FUNCTION_NAMES};
use libloading::os::unix::Library;
use model_description::ModelDescription;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The binaries folder of this platform (FMI 3.0 §2.5.1.1).
pub const PLATFORM: &str = "x86_64-linux";

/// A loaded FMI 3.0 FMU. Cloning is cheap (an `Arc`); every clone and every [`Instance`]
/// keeps the library loaded; the library is closed, and the extraction folder removed,
/// when the last of them drops.
#[derive(Clone)]
pub struct Fmu {
    inner: Arc<Inner>,
}

struct Inner {
    functions: Fmi3Functions,
    /// Closed before the folder it was loaded from is removed (fields drop in order).
    _library: Library,
    description: ModelDescription,
    token: String,
    /// The `resourcePath` passed to instances: the extracted `resources/`, with the
    /// trailing separator FMI 3.0 asks for (none for a bare binary).
    resource_path: Option<String>,
    source: PathBuf,
    _dir: Option<tempfile::TempDir>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model", &self.inner.description.model_name)
            .field("token", &self.inner.token)
            .field("source", &self.inner.source)
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Opens an FMI 3.0 `.fmu`: extracted, its modelDescription.xml read (FMI 3.0,
    /// Co-Simulation), its `binaries/x86_64-linux/<modelIdentifier>.so` loaded with all 75
    /// functions resolved.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu> {
        let path = path.as_ref();
        let (dir, contents) = fmu_archive::unpack(path, &fmu_archive::Limits::DEFAULT)?;
        let xml_path = dir.path().join("modelDescription.xml");
        let bytes = std::fs::read(&xml_path).map_err(|_| Error::MissingFile {
            archive: path.to_path_buf(),
            looked_for: "modelDescription.xml at the root".into(),
            contents: archive_summary(&contents),
        })?;
        let md_error = |message: String| Error::ModelDescription {
            path: path.to_path_buf(),
            message,
        };
        let xml = model_description::xml_text(&bytes).map_err(|e| md_error(e.to_string()))?;
        let parsed = ModelDescription::from_xml(xml).map_err(|e| md_error(e.to_string()))?;
        if !parsed.fmi_version.starts_with("3.") {
            return Err(Error::FmiVersion {
                path: path.to_path_buf(),
                found: parsed.fmi_version,
            });
        }
        let description = parsed.description;
        if description.model_identifier.is_empty() {
            return Err(Error::NoCoSimulation {
                path: path.to_path_buf(),
            });
        }
        let looked_for = format!("binaries/{PLATFORM}/{}.so", description.model_identifier);
        let binary = dir.path().join(&looked_for);
        if !binary.is_file() {
            return Err(Error::MissingFile {
                archive: path.to_path_buf(),
                looked_for,
                contents: archive_summary(&contents),
            });
        }
        let resources = dir.path().join("resources");
        std::fs::create_dir_all(&resources).map_err(|source| Error::Io {
            path: resources.clone(),
            source,
        })?;
        let (library, functions) = load(&binary)?;
        Ok(Fmu {
            inner: Arc::new(Inner {
                functions,
                _library: library,
                description,
                token: parsed.guid,
                resource_path: Some(format!("{}/", resources.display())),
                source: path.to_path_buf(),
                _dir: Some(dir),
            }),
        })
    }

    /// An FMU from its parts, without an archive: a binary (a crate's freshly built cdylib,
    /// say) and the description it was built from, whose
    /// [`ModelDescription::instantiation_token`] is passed at instantiation. Instances get
    /// no resource path.
    pub fn from_parts(library: impl AsRef<Path>, description: ModelDescription) -> Result<Fmu> {
        let path = library.as_ref();
        if description.model_identifier.is_empty() {
            return Err(Error::NoCoSimulation {
                path: path.to_path_buf(),
            });
        }
        let (library, functions) = load(path)?;
        Ok(Fmu {
            inner: Arc::new(Inner {
                functions,
                _library: library,
                token: description.instantiation_token(),
                description,
                resource_path: None,
                source: path.to_path_buf(),
                _dir: None,
            }),
        })
    }

    /// Creates an instance named `name` (logging off).
    pub fn instantiate(&self, name: &str) -> Result<Instance> {
        Instance::new(self.clone(), name, false, None)
    }

    /// Creates an instance with debug logging on or off, passing `token` instead of the
    /// modelDescription's instantiationToken if given (a test of the FMU's check).
    pub fn instantiate_with(
        &self,
        name: &str,
        logging_on: bool,
        token: Option<&str>,
    ) -> Result<Instance> {
        Instance::new(self.clone(), name, logging_on, token)
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.inner.description
    }
    /// The `instantiationToken` of the modelDescription.
    pub fn instantiation_token(&self) -> &str {
        &self.inner.token
    }
    pub(crate) fn resource_path(&self) -> Option<&str> {
        self.inner.resource_path.as_deref()
    }

    /// The raw table of the 75 functions (for deliberately illegal calls in tests); the
    /// pointers are valid while this `Fmu` lives.
    pub fn functions(&self) -> &Fmi3Functions {
        &self.inner.functions
    }
}

/// The binary opened and checked by [`open_exporting`], every one of the 75 functions
/// resolved.
fn load(path: &Path) -> Result<(Library, Fmi3Functions)> {
    let library = open_exporting(path, &FUNCTION_NAMES).map_err(|e| match e {
        OpenError::Load(message) => Error::Load {
            path: path.to_path_buf(),
            message,
        },
        OpenError::Missing(missing) => Error::MissingSymbols {
            path: path.to_path_buf(),
            missing,
        },
    })?;
    macro_rules! resolve {
        ([$lib:ident] $($field:ident $name:ident $ty:ident ($($arg:ident: $t:ty),*) $(-> $ret:ty)?;)*) => {
            Fmi3Functions {
                $(
                    $field: {
                        let symbol = concat!(stringify!($name), "\0").as_bytes();
                        // SAFETY: the symbol exists (checked above) and an FMI 3.0 binary
                        // defines it with the signature of fmi3FunctionTypes.h, which the
                        // type spells out. The pointer is used only while `library` is
                        // loaded: both live in the same `Fmu`.
                        *unsafe { $lib.get::<fmi3_sys::$ty>(symbol) }.map_err(|_| {
                            Error::MissingSymbols {
                                path: path.to_path_buf(),
                                missing: vec![stringify!($name)],
                            }
                        })?
                    },
                )*
            }
        };
    }
    let functions = fmi3_sys::fmi3_functions!([resolve] library);
    Ok((library, functions))
}

//! Loading an FMU binary: `dlopen` as fmpy does (`RTLD_NOW | RTLD_LOCAL`), every one of
//! the 34 functions resolved at once into an [`Fmi2Functions`] table.

use crate::error::{Error, Result};
use fmi2_sys::{Fmi2Functions, FUNCTION_NAMES};
use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_LOCAL, RTLD_NOW};
use std::ffi::c_void;
use std::path::Path;

/// A loaded binary and its resolved functions.
pub(crate) struct Loaded {
    pub(crate) library: Library,
    pub(crate) functions: Fmi2Functions,
}

/// Why [`open_exporting`] failed.
#[derive(Debug)]
pub enum OpenError {
    /// `dlopen` failed, with its message.
    Load(String),
    /// The library loaded but does not export these functions.
    Missing(Vec<&'static str>),
}

/// `dlopen` as fmpy does (`RTLD_NOW | RTLD_LOCAL`), then a check that the library exports
/// every function of `names` (all the missing ones named): the first half of loading an
/// FMU binary of either standard.
pub fn open_exporting(
    path: &Path,
    names: &[&'static str],
) -> std::result::Result<Library, OpenError> {
    // SAFETY: loading runs the library's initialisers; an FMU binary is trusted code the
    // user asked to run (as with any importer).
    let library = unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }
        .map_err(|e| OpenError::Load(e.to_string()))?;
    let missing: Vec<&'static str> = names
        .iter()
        .copied()
        .filter(|name| {
            let symbol = format!("{name}\0");
            // SAFETY: only the address is looked up, nothing is called or read.
            unsafe { library.get::<*mut c_void>(symbol.as_bytes()) }.is_err()
        })
        .collect();
    if missing.is_empty() {
        Ok(library)
    } else {
        Err(OpenError::Missing(missing))
    }
}

/// Loads `path` and resolves all 34 functions; a missing one is an error naming it.
pub(crate) fn load(path: &Path) -> Result<Loaded> {
    let library = open_exporting(path, &FUNCTION_NAMES).map_err(|e| match e {
        OpenError::Load(message) => load_error(path, message),
        OpenError::Missing(missing) => Error::MissingSymbols {
            path: path.to_path_buf(),
            missing,
        },
    })?;
    macro_rules! resolve {
        ([$lib:ident] $($field:ident $name:ident $ty:ident ($($arg:ident: $t:ty),*) $(-> $ret:ty)?;)*) => {
            Fmi2Functions {
                $(
                    $field: {
                        let symbol = concat!(stringify!($name), "\0").as_bytes();
                        // SAFETY: the symbol exists (checked above) and an FMI 2.0 binary
                        // defines it with the signature of fmi2FunctionTypes.h, which the
                        // type spells out. The pointer is used only while `library` is
                        // loaded: both live in the same `Fmu`.
                        *unsafe { $lib.get::<fmi2_sys::$ty>(symbol) }.map_err(|_| {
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
    let functions = fmi2_sys::fmi2_functions!([resolve] library);
    Ok(Loaded { library, functions })
}

/// A `dlopen` failure, recognising the missing-libpython case of pythonfmu binaries.
fn load_error(path: &Path, message: String) -> Error {
    if needs_libpython(&message) {
        Error::NeedsLibpython {
            path: path.to_path_buf(),
            message,
        }
    } else {
        Error::Load {
            path: path.to_path_buf(),
            message,
        }
    }
}

/// Whether a `dlopen` error says the binary lacks libpython (its symbols are undefined,
/// or the library itself was not found).
fn needs_libpython(message: &str) -> bool {
    message.contains("libpython")
        || message.contains("undefined symbol: Py")
        || message.contains("undefined symbol: _Py")
}

/// Loads a shared library into the global symbol namespace for the rest of the process
/// (`RTLD_NOW | RTLD_GLOBAL`, never closed), so binaries loaded later resolve their
/// undefined symbols against it: the fix for FMUs that use libpython without linking it.
pub fn preload_global(path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    // SAFETY: as in `load`: the user asks for this library's initialisers to run.
    let library =
        unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }.map_err(|e| Error::Load {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    // Kept loaded on purpose: its symbols must stay available.
    let _handle = library.into_raw();
    Ok(())
}

/// Whether the library at `path` is loaded in this process (`dlopen` with `RTLD_NOLOAD`,
/// which never loads anything).
pub fn is_loaded(path: impl AsRef<Path>) -> bool {
    // SAFETY: RTLD_NOLOAD only looks the library up; a success is a new reference that is
    // released when `library` drops, right here.
    let library = unsafe { Library::open(Some(path.as_ref()), RTLD_NOW | libc::RTLD_NOLOAD) };
    library.is_ok()
}

#[cfg(test)]
mod tests {
    use super::needs_libpython;

    #[test]
    fn missing_libpython_is_recognised() {
        assert!(needs_libpython(
            "/tmp/x/binaries/linux64/Model.so: undefined symbol: PyExc_RuntimeError"
        ));
        assert!(needs_libpython(
            "libpython3.11.so.1.0: cannot open shared object file: No such file or directory"
        ));
        assert!(!needs_libpython("/tmp/x.so: invalid ELF header"));
        assert!(!needs_libpython("/tmp/x.so: undefined symbol: cblas_dgemm"));
    }
}

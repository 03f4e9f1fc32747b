//! FMUs whose binary uses libpython without linking it, as pythonfmu builds them.
//!
//! In a Python host the interpreter's symbols are already there; in `composer` loading
//! such a binary fails (`undefined symbol: _Py_NoneStruct`), which `fmi2-import`
//! reports as [`fmi2_import::Error::NeedsLibpython`]. The fix is to load libpython into
//! the global symbol namespace first ([`fmi2_import::preload_global`]) and to load the
//! FMU again. The library is, in this order:
//!
//! 1. the file named by the environment variable `COMPOSER_LIBPYTHON`, if it is set;
//! 2. the shared library of the `python3` on `PATH`, as its `sysconfig` names it
//!    (`LIBDIR`/`INSTSONAME`, then `LIBDIR`/`LDLIBRARY`, then `INSTSONAME` through the
//!    loader's own search).
//!
//! The embedded interpreter then imports the FMU's Python code from its resources.
//! Modules the slave imports from elsewhere must be on that interpreter's path: set
//! `PYTHONPATH` to the site-packages that has them (a venv's
//! `lib/python3.X/site-packages`), and `PYTHONHOME` if the library was moved from the
//! prefix it was built for.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// The environment variable naming the libpython to load.
pub const LIBPYTHON_VAR: &str = "COMPOSER_LIBPYTHON";

/// How to make such an FMU load, for error messages.
pub const FIX: &str = "set COMPOSER_LIBPYTHON to the Python shared library (`python3 -c \
                       'import sysconfig as s; print(s.get_config_var(\"LIBDIR\"), \
                       s.get_config_var(\"INSTSONAME\"))'` prints its folder and name), or \
                       put on PATH a python3 with a shared libpython (on Debian: `apt-get \
                       install libpython3.<minor>`); modules the FMU's Python code imports \
                       must be on that interpreter's path \
                       (PYTHONPATH=<venv>/lib/python3.<minor>/site-packages)";

/// No libpython could be loaded, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct LibpythonError(pub String);

/// Loads libpython into the global symbol namespace, once per process; returns the
/// library loaded, or why none could be (without the fix, see [`FIX`]).
pub fn preload_libpython() -> Result<PathBuf, LibpythonError> {
    loaded_libpython().map_err(LibpythonError)
}

fn loaded_libpython() -> Result<PathBuf, String> {
    static LOADED: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    LOADED.get_or_init(load).clone()
}

fn load() -> Result<PathBuf, String> {
    if let Some(path) = std::env::var_os(LIBPYTHON_VAR).filter(|v| !v.is_empty()) {
        let path = PathBuf::from(path);
        return fmi2_import::preload_global(&path)
            .map(|()| path)
            .map_err(|e| format!("{LIBPYTHON_VAR}: {e}"));
    }
    let mut tried = Vec::new();
    for candidate in candidates()? {
        match fmi2_import::preload_global(&candidate) {
            Ok(()) => return Ok(candidate),
            Err(e) => tried.push(e.to_string()),
        }
    }
    Err(format!(
        "python3's shared library could not be loaded ({})",
        tried.join("; ")
    ))
}

/// The libraries `python3` on `PATH` names, best first.
fn candidates() -> Result<Vec<PathBuf>, String> {
    const QUERY: &str = "import sysconfig as s\n\
                         for k in ('LIBDIR', 'INSTSONAME', 'LDLIBRARY'):\n    \
                         print(s.get_config_var(k) or '')";
    let out = Command::new("python3")
        .args(["-c", QUERY])
        .output()
        .map_err(|e| format!("{LIBPYTHON_VAR} is not set and python3 could not run ({e})"))?;
    if !out.status.success() {
        return Err(format!(
            "{LIBPYTHON_VAR} is not set and python3's sysconfig failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut lines = text.lines().map(str::trim);
    let (libdir, soname, ldlibrary) = (
        lines.next().unwrap_or(""),
        lines.next().unwrap_or(""),
        lines.next().unwrap_or(""),
    );
    let shared = |name: &str| name.contains(".so");
    let mut found: Vec<PathBuf> = [soname, ldlibrary]
        .into_iter()
        .filter(|name| shared(name) && !libdir.is_empty())
        .map(|name| PathBuf::from(libdir).join(name))
        .filter(|p| p.is_file())
        .collect();
    if shared(soname) {
        // A bare name: the loader searches its cache and standard folders.
        found.push(PathBuf::from(soname));
    }
    if found.is_empty() {
        return Err(format!(
            "{LIBPYTHON_VAR} is not set and python3 has no shared libpython (sysconfig: \
             LIBDIR {libdir:?}, INSTSONAME {soname:?}, LDLIBRARY {ldlibrary:?})"
        ));
    }
    Ok(found)
}

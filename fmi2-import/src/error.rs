//! The importer's errors, and the non-error statuses of a call.

use crate::logger::LogRecord;
use fmi2_sys::*;
use std::fmt;
use std::path::PathBuf;

/// A status that is not an error: what a successful call returns.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Status {
    Ok,
    Warning,
    /// For fmi2DoStep: the FMU could not complete the step (for ours: the model ended
    /// the run; see [`crate::Instance::terminated`]).
    Discard,
    /// fmi2DoStep runs asynchronously (never for FMUs of this project).
    Pending,
}

impl Status {
    /// Splits a raw status into success (`Ok`) and error (`Err`, with the raw value).
    #[allow(non_upper_case_globals)] // the C enumerators, as patterns
    #[inline]
    pub fn from_raw(s: fmi2Status) -> Result<Status, fmi2Status> {
        match s {
            fmi2OK => Ok(Status::Ok),
            fmi2Warning => Ok(Status::Warning),
            fmi2Discard => Ok(Status::Discard),
            fmi2Pending => Ok(Status::Pending),
            other => Err(other),
        }
    }
}

/// The C name of a raw status (`"fmi2Error"`), or `"status N"` for values outside the
/// enumeration.
#[allow(non_upper_case_globals)] // the C enumerators, as patterns
pub fn status_name(s: fmi2Status) -> String {
    match s {
        fmi2OK => "fmi2OK".into(),
        fmi2Warning => "fmi2Warning".into(),
        fmi2Discard => "fmi2Discard".into(),
        fmi2Error => "fmi2Error".into(),
        fmi2Fatal => "fmi2Fatal".into(),
        fmi2Pending => "fmi2Pending".into(),
        other => format!("status {other} (not an fmi2Status)"),
    }
}

/// `; the FMU logged: "..."` for a message, or nothing.
struct Quoted<'a>(&'a Option<String>);

impl fmt::Display for Quoted<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(m) => write!(f, "; the FMU logged: {m:?}"),
            None => f.write_str(" (the FMU logged nothing during the call)"),
        }
    }
}

fn quote(m: &Option<String>) -> Quoted<'_> {
    Quoted(m)
}

fn last(lines: &[LogRecord]) -> Option<String> {
    lines.last().map(|r| r.message.clone())
}

/// Everything that can go wrong opening, loading or calling an FMU.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The archive could not be unpacked: not a zip, an unsafe entry, beyond the limits.
    #[error(transparent)]
    Archive(#[from] fmu_archive::ArchiveError),
    #[error("{}: {message}", path.display())]
    ModelDescription { path: PathBuf, message: String },
    #[error(
        "{}: fmiVersion is {found:?}; this importer loads FMI 2.0 FMUs only",
        path.display()
    )]
    FmiVersion { path: PathBuf, found: String },
    #[error(
        "{}: the FMU does not support Co-Simulation (its modelDescription.xml has no \
         <CoSimulation> element); this importer runs Co-Simulation FMUs only",
        path.display()
    )]
    NoCoSimulation { path: PathBuf },
    #[error(
        "{}: no {looked_for}; the archive contains: {}",
        archive.display(),
        contents.join(", ")
    )]
    MissingFile {
        archive: PathBuf,
        looked_for: String,
        contents: Vec<String>,
    },
    #[error("cannot load {}: {message}", path.display())]
    Load { path: PathBuf, message: String },
    #[error(
        "cannot load {}: {message}\n  The binary needs libpython's symbols but does not link \
         libpython (pythonfmu builds its binaries so). Load libpython into the global symbol \
         namespace first: fmi2_import::preload_global(\"/usr/lib/x86_64-linux-gnu/\
         libpython3.<minor>.so.1.0\") (RTLD_GLOBAL), or start the host with \
         LD_PRELOAD=<that library>",
        path.display()
    )]
    NeedsLibpython { path: PathBuf, message: String },
    #[error(
        "{} does not export {} (an FMI 2.0 Co-Simulation FMU exports all 34 functions; \
         importers such as fmpy refuse to load it)",
        path.display(),
        missing.join(", ")
    )]
    MissingSymbols {
        path: PathBuf,
        missing: Vec<&'static str>,
    },
    #[error(
        "no {name} was found in {}; build the crate first (cargo builds a cdylib next to \
         the tests that depend on its package)",
        looked_in.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    NotBuilt {
        name: String,
        looked_in: Vec<PathBuf>,
    },
    #[error(
        "fmi2Instantiate of {model} returned NULL{}",
        quote(&last(log))
    )]
    Instantiate {
        model: String,
        /// Every line the FMU logged during the call.
        log: Vec<LogRecord>,
    },
    #[error("{call} returned {}{}", status_name(*status), quote(last_log))]
    Call {
        call: &'static str,
        status: fmi2Status,
        /// The last line the FMU logged during the call.
        last_log: Option<String>,
    },
    #[error("{call}: {what}")]
    Argument { call: &'static str, what: String },
    #[error("{call}: the FMU broke the FMI 2.0 contract: {what}")]
    Protocol { call: &'static str, what: String },
}

impl Error {
    /// The raw status of a failed call (`Call` errors only).
    pub fn status(&self) -> Option<fmi2Status> {
        match self {
            Error::Call { status, .. } => Some(*status),
            _ => None,
        }
    }
    /// The last line the FMU logged during the failed call, if any.
    pub fn last_log(&self) -> Option<&str> {
        match self {
            Error::Call { last_log, .. } => last_log.as_deref(),
            Error::Instantiate { log, .. } => log.last().map(|r| r.message.as_str()),
            _ => None,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Status {
    /// The C value.
    pub fn raw(self) -> fmi2Status {
        match self {
            Status::Ok => fmi2OK,
            Status::Warning => fmi2Warning,
            Status::Discard => fmi2Discard,
            Status::Pending => fmi2Pending,
        }
    }
}

/// The raw status behind a call's result, for comparisons with the C values (tests of an
/// FMU's error handling): `None` for errors that are not a status the FMU returned (bad
/// arguments, a broken contract).
pub trait RawStatus {
    fn raw_status(&self) -> Option<fmi2Status>;
}

impl RawStatus for Result<Status> {
    fn raw_status(&self) -> Option<fmi2Status> {
        match self {
            Ok(s) => Some(s.raw()),
            Err(e) => e.status(),
        }
    }
}

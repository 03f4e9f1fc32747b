//! The importer's errors, and the non-error statuses of a call.

use fmi2_import::LogRecord;
use fmi3_sys::*;
use std::path::PathBuf;

/// A status that is not an error.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
}

impl Status {
    /// The status, or the raw one if it is an error (or not an fmi3Status at all).
    #[allow(non_upper_case_globals)] // the C enumerators, as patterns
    #[inline]
    pub fn from_raw(s: fmi3Status) -> std::result::Result<Status, fmi3Status> {
        match s {
            fmi3OK => Ok(Status::Ok),
            fmi3Warning => Ok(Status::Warning),
            fmi3Discard => Ok(Status::Discard),
            other => Err(other),
        }
    }
}

/// The name of a raw status.
#[allow(non_upper_case_globals)] // the C enumerators, as patterns
pub fn status_name(s: fmi3Status) -> String {
    match s {
        fmi3OK => "fmi3OK".into(),
        fmi3Warning => "fmi3Warning".into(),
        fmi3Discard => "fmi3Discard".into(),
        fmi3Error => "fmi3Error".into(),
        fmi3Fatal => "fmi3Fatal".into(),
        other => format!("status {other} (not an fmi3Status)"),
    }
}

fn logged(m: &Option<String>) -> String {
    match m {
        Some(m) => format!("; the FMU logged: {m:?}"),
        None => " (the FMU logged nothing during the call)".into(),
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// What went wrong, with what is needed to fix it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Archive(#[from] fmu_archive::ArchiveError),
    #[error("{}: {message}", path.display())]
    ModelDescription { path: PathBuf, message: String },
    #[error("{}: fmiVersion is {found:?}; this importer loads FMI 3.0 FMUs", path.display())]
    FmiVersion { path: PathBuf, found: String },
    #[error(
        "{}: the FMU does not support Co-Simulation (its modelDescription.xml has no \
         <CoSimulation> element); this importer runs Co-Simulation FMUs only",
        path.display()
    )]
    NoCoSimulation { path: PathBuf },
    #[error("{}: no {looked_for}; the archive contains: {}", archive.display(), contents.join(", "))]
    MissingFile {
        archive: PathBuf,
        looked_for: String,
        contents: Vec<String>,
    },
    #[error("cannot load {}: {message}", path.display())]
    Load { path: PathBuf, message: String },
    #[error(
        "{} does not export {} (an FMI 3.0 FMU exports all 75 functions; importers such as \
         fmpy refuse to load it)",
        path.display(),
        missing.join(", ")
    )]
    MissingSymbols {
        path: PathBuf,
        missing: Vec<&'static str>,
    },
    #[error("fmi3InstantiateCoSimulation of {model} returned NULL{}", logged(&log.last().map(|r| r.message.clone())))]
    Instantiate { model: String, log: Vec<LogRecord> },
    #[error("{call} returned {}{}", status_name(*status), logged(last_log))]
    Call {
        call: &'static str,
        status: fmi3Status,
        last_log: Option<String>,
    },
    #[error("{call}: {what}")]
    Argument { call: &'static str, what: String },
    #[error("{call}: the FMU broke the FMI 3.0 contract: {what}")]
    Protocol { call: &'static str, what: String },
}

impl Error {
    /// The last line the FMU logged during the failed call, if any.
    pub fn last_log(&self) -> Option<&str> {
        match self {
            Error::Call { last_log, .. } => last_log.as_deref(),
            Error::Instantiate { log, .. } => log.last().map(|r| r.message.as_str()),
            _ => None,
        }
    }
}

//! FMI 2.0 Co-Simulation import: the project's one importer, used by the leak check and
//! the FFI tests (and by the composer's FMI slaves).
//!
//! * [`Fmu::open`] takes a `.fmu`: extracted once into a private temporary folder
//!   ([`Archive`]; entries that would escape it are refused), `modelDescription.xml` read
//!   with `model_description`'s reader (FMI 2.0 and Co-Simulation checked),
//!   `binaries/linux64/<modelIdentifier>.so` loaded once with all 34 functions resolved.
//! * [`Fmu::from_parts`] takes a bare binary and its [`ModelDescription`] instead: a
//!   crate's freshly built cdylib ([`find_cdylib`]), without packaging.
//! * An [`Fmu`] is an `Arc`: its clones and [`Instance`]s, on any threads, share the one
//!   library.
//! * [`Instance`] is the safe API: every call returns a non-error [`Status`] or an
//!   [`Error`] naming the call, the status and the last line the FMU logged during it;
//!   the log is kept per instance; drop frees the instance.
//! * Nothing an FMU hands back is trusted: the logger never dereferences its
//!   `componentEnvironment` (a line with a foreign one is logged under the instance in
//!   the call, or in [`unclaimed_log`], noted in [`LogRecord::foreign_environment`]), and
//!   strings from the FMU (log lines, fmi2GetString values) are read without faulting
//!   on NULL or garbage pointers.
//! * Extraction folders are named `fmi2-import-<pid>-<pid namespace>-XXXXXX`; unpacking
//!   removes those of dead processes (an FMU that crashes its host leaves its folder).
//! * [`Fmu::functions`] is the raw table of the 34 functions ([`fmi2_sys::Fmi2Functions`]),
//!   for deliberately illegal calls in tests.
//!
//! `unsafe` lives here and in `fmi2-export` only.
//!
//! ## Known trap: binaries that use libpython without linking it
//!
//! pythonfmu's binaries call into libpython but do not link it: in a Python host the
//! symbols are already there, in a Rust host `dlopen` fails with `undefined symbol:
//! Py...`. Loading such an FMU returns [`Error::NeedsLibpython`], which names the fix:
//! load libpython into the global namespace first with [`preload_global`] (or
//! `LD_PRELOAD`).

mod archive;
mod error;
mod fmu;
mod foreign_str;
mod instance;
mod library;
mod logger;

pub use archive::{copy_limited, unpack, Archive, CopyError, Limits, PLATFORM};
pub use error::{status_name, Error, RawStatus, Result, Status};
pub use fmi2_sys as sys;
pub use fmu::{find_cdylib, Fmu};
pub use fmu_archive::ArchiveError;
pub use instance::{FmuState, Instance, InstanceOptions, MAX_STRING_VALUE};
pub use library::{is_loaded, preload_global};
pub use logger::{clear_unclaimed_log, unclaimed_log, LogRecord, UNCLAIMED_LOG_CAPACITY};
pub use model_description::ModelDescription;

/// What the FMI 3.0 importer (`fmi3-import`) shares with this one: the logger's
/// registry of sinks (the environment a token, never dereferenced), strings read from
/// an FMU without faulting.
#[doc(hidden)]
pub mod core {
    pub use crate::archive::summary as archive_summary;
    pub use crate::foreign_str::{read as read_foreign, ForeignStr};
    pub use crate::library::{open_exporting, OpenError};
    pub use crate::logger::{log, InCall, LogBuffer, LogSink, Registration};
}

//! FMI 3.0 Co-Simulation import, beside `fmi2-import` and under its rules:
//!
//! * [`Fmu::open`] takes a `.fmu`: extracted into a private temporary folder (entries
//!   that would escape it are refused, as `fmu-archive` does for FMI 2.0),
//!   `modelDescription.xml` read with `model_description`'s reader (FMI 3.0 and
//!   Co-Simulation checked), `binaries/x86_64-linux/<modelIdentifier>.so` loaded once
//!   with all 75 functions resolved (fmpy, too, refuses a binary that lacks one).
//! * [`Instance`] is the safe API: every call returns a non-error [`Status`] or an
//!   [`Error`] naming the call, the status and the last line the FMU logged during it.
//! * Nothing the FMU hands back is trusted: the log callback's `instanceEnvironment` is a
//!   token into `fmi2-import`'s registry of sinks, never dereferenced (a foreign one logs
//!   under the instance in the call); strings are read without faulting.
//! * Event Mode, early return, intermediate updates and clocks are not used: the
//!   instance is made with `eventModeUsed` and `earlyReturnAllowed` false, as a fixed-step
//!   master of Co-Simulation FMUs needs.

mod error;
mod fmu;
mod instance;

pub use error::{status_name, Error, Result, Status};
pub use fmi3_sys as sys;
pub use fmu::{Fmu, PLATFORM};
pub use instance::{FmuState, Instance, Stepped};
pub use model_description::ModelDescription;

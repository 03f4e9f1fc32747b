//! FMI 2.0 Co-Simulation export layer: the one crate of the project with `extern "C"`.
//!
//! A model implements the safe [`Model`] trait; one line in a `cdylib` crate,
//! [`export_fmu!`]`(MyModel);`, emits all 34 FMI 2.0 functions (common + CS) with C ABI.
//! Everything between the C ABI and the trait lives here, written and tested once:
//!
//! * the CS state machine with an allowed-states mask per function ([`State`]);
//! * value-reference lookup, set rules by causality/variability, range and finiteness
//!   checks against the model's [`ModelDescription`] table;
//! * the GUID check at instantiation (same table → same GUID as the packager); the
//!   model description, GUID and value-reference index are a function of the model type
//!   alone, built by the first instance and shared by the process's later ones (released
//!   when the library is unloaded with no instance alive), so an instance costs what its
//!   model's `new` costs;
//! * logging through the importer's printf-style callback: the message is passed as
//!   the format with `%` doubled, so no directive is ever interpreted and importers that
//!   read the argument literally (fmpy) see the text too;
//! * panics caught at every entry point (→ `fmi2Fatal`, the host never aborts);
//! * communication-point bookkeeping with integer step counts ([`time::SimClock`]);
//! * FMU state get/set/serialise with a versioned, checksummed format ([`state`]).
//!
//! ## Logging policy
//!
//! Following the standard (§2.1.5) and Reference-FMUs: messages of calls that return
//! `fmi2Warning`, `fmi2Discard`, `fmi2Error` or `fmi2Fatal` are always passed to the
//! logger callback (if the importer gave one), whatever `loggingOn` says — the importer
//! filters them — because an error without its reason is useless. Messages in the
//! categories `logEvents` and `logCalls` are only sent when debug logging is on and the
//! category is enabled (`fmi2SetDebugLogging` with no categories enables all).
//!
//! ## Errors and state
//!
//! A call rejected for its arguments or the state it came in (unknown value reference,
//! out-of-range value, wrong state, …) returns `fmi2Error` and has *no effect*: the
//! instance stays in its state, so an importer may correct the call. An error raised
//! by the model itself while initialising or stepping moves the instance to the Error
//! state (only reset, free, or restoring an FMU state are allowed then), as FMI 2.0
//! prescribes. A panic moves it to Fatal (only free is allowed).

#![deny(unsafe_op_in_unsafe_fn)]

mod model;
pub mod state;
pub mod time;
pub mod variables;

#[doc(hidden)]
pub mod ffi;
mod instance;

/// The layer below the C ABI, for the FMI 3.0 export layer (`fmi3-export`), which
/// serves the same models through the same instances and checks: the instance and its
/// state machine, the value and FMU-state calls generic over the standard's types and
/// names ([`core::Api`]), the argument and panic guards.
#[doc(hidden)]
pub mod core {
    pub use crate::ffi::args::{null_args, resource_path, slice_arg, slice_mut_arg, str_arg};
    pub use crate::ffi::fmu_state;
    pub use crate::ffi::guard::{guarded, instance, panic_message};
    pub use crate::ffi::values::{get, set, FmiType};
    pub use crate::instance::{
        c_string, kind, mask, Api, CallResult, Failure, Instance, LogTarget, Sink, State, Status,
        Stepped, Value,
    };
}

/// The FMI 2.0 C ABI the exported functions are declared with.
pub use fmi2_sys as sys;
#[doc(hidden)]
pub use instance::mask as __mask;
pub use instance::{Instance, State, Status};
pub use model::{
    model_description, model_description_in, Declared, InstanceContext, Logger, Model, ModelError,
    StepOutcome,
};
pub use model_description::{self, ModelDescription};
pub use variables::{FmiEnum, ModelInfo, Rows, SlotValue, Variable};

/// Emits the 34 FMI 2.0 Co-Simulation functions for a type implementing [`Model`].
///
/// Use it exactly once, in the root of a `cdylib` crate: the symbols are unmangled, so a
/// second expansion in any crate linked into the same binary would collide.
///
/// ```ignore
/// fmi2_export::export_fmu!(my_crate::MyModel);
/// ```
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::__export_fmu_impl!($model);
    };
}

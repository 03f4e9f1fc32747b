//! FMI 3.0 Co-Simulation export: the same models, the same instances and the same
//! checks as `fmi2-export`, through the FMI 3.0 C interface.
//!
//! A model implements `fmi2_export::Model` once; one line in its `cdylib` crate,
//! [`export_fmu!`]`(MyModel);`, emits all 75 FMI 3.0 functions beside the 34 of FMI 2.0,
//! so one binary serves both archives (`cargo xtask fmu` writes the FMI 3.0 one with the
//! same table in FMI 3.0's elements, `ModelDescription::to_fmi3_xml`). What this crate
//! adds is only the FMI 3.0 side of the ABI:
//!
//! * the calls and their names: fmi3InstantiateCoSimulation (the instantiationToken
//!   checked like the GUID), fmi3EnterInitializationMode with the experiment's times,
//!   fmi3DoStep's out-arguments, the value types of FMI 3.0 (Float64, Int32, Boolean,
//!   String, and Int64 for enumerations; every other type has no variable here and says
//!   which call serves the variable asked for), the log callback without format string;
//! * the escape of the model (`StepOutcome::Terminated`) as fmi3DoStep's
//!   `terminateSimulation = true` with `fmi3OK` and `lastSuccessfulTime` at the escape,
//!   as FMI 3.0 asks (fmi3Discard would mean the step was not taken);
//! * declined capabilities, honestly: no Event Mode (`hasEventMode="false"`; an importer
//!   that asks for it steps without events, none is ever signalled), no early return, no
//!   intermediate update, no Model Exchange or Scheduled Execution: those calls log why
//!   and answer fmi3Error (instantiation: NULL).
//!
//! The states are fmi2-export's (Step Mode is its StepComplete; after a termination it is
//! its StepFailed, where only reading, terminating, resetting and FMU states are allowed)
//! and the allowed-state masks are the same table: FMI 3.0 Co-Simulation without Event
//! Mode has the same transitions.

#![deny(unsafe_op_in_unsafe_fn)]

#[doc(hidden)]
pub mod entry;
#[doc(hidden)]
pub mod values;

/// The FMI 3.0 C ABI the exported functions are declared with.
pub use fmi3_sys as sys;

/// Emits the 75 FMI 3.0 functions for a type implementing `fmi2_export::Model`.
///
/// Use it exactly once, in the root of a `cdylib` crate (beside
/// `fmi2_export::export_fmu!` for the same model, if the binary serves both standards).
///
/// ```ignore
/// fmi3_export::export_fmu!(my_crate::MyModel);
/// ```
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::sys::fmi3_functions!([$crate::__export_fmu3_thunks] $model);
    };
}

/// One `#[no_mangle] extern "C"` function per entry of the signature table, calling the
/// entry point of the same field name in [`entry`].
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu3_thunks {
    ([$model:ty] $($field:ident $name:ident $ty:ident ($($arg:ident: $t:ty),*) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("`", stringify!($name), "`, exported by `fmi3_export::export_fmu!`.")]
            ///
            /// # Safety
            /// The FMI 3.0 calling convention of this function.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $t),*) $(-> $ret)? {
                // SAFETY: the importer upholds the FMI 3.0 calling convention, which is
                // the entry point's contract.
                unsafe { $crate::entry::$field::<$model>($($arg),*) }
            }
        )*
    };
}

//! The C side, split along its seams:
//!
//! * `args`: C strings, arrays and resource URIs turned into Rust values;
//! * `guard`: the component-pointer check, the allowed-state check and the panic guard
//!   around every instance function;
//! * `values`: `fmi2Get*`/`fmi2Set*`, one generic function each over the value types;
//! * `fmu_state`: the per-instance registry of FMU states and the six state functions;
//! * [`entry`]: the 34 entry points, named and typed after `fmi2_sys`'s signature table;
//! * `thunks`: [`export_fmu!`](crate::export_fmu)'s expansion, the 34 `extern "C"`
//!   functions generated from that table, each calling its entry point.

pub mod args;
pub mod entry;
pub mod fmu_state;
pub mod guard;
mod thunks;
pub mod values;

pub use args::resource_path;
pub(crate) use fmu_state::FmuStates;

//! Runs the atom-cavity plant and the feedback controller together, one 1 µs information
//! sample at a time, for single atom drops and for ensembles of thousands of drops, and
//! reduces them to the paper's statistics (trigger fraction, dwell times, the figure of
//! merit M).
//!
//! This first version couples the two models in process (`cavity_qed::Plant` and
//! `feedback::Controller`, the code inside the two FMUs); the system language and the FMU
//! importer will drive the same loop through the FMI interface.
#![forbid(unsafe_code)]

pub mod closed_loop;
pub mod drops;
pub mod ensemble;
pub mod fmi_slave;
pub mod master;
pub mod observe;
pub mod plot;
pub mod python_fmu;
pub mod report;
pub mod run;
pub mod stats;
pub mod system;

pub use closed_loop::{run_drop, DropRecord, LoopConfig, Setting};
pub use ensemble::{run_ensemble, EnsembleSummary};

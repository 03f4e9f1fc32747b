//! The paper's study on the composer (Lynn, Birnbaum, Kimble 2005): atom drops observed
//! per run ([`drops`], [`observe`]) and reduced to the paper's statistics ([`report`],
//! [`stats`]), the word on the trigger in a run's summary ([`trigger`]), the
//! reproduction report of every data set ([`reproduce`]), plots of runs like the paper's
//! figures ([`plot`]) and the golden regression runs ([`golden`]).
//!
//! [`closed_loop`] couples the plant and the controller in process (the code inside the
//! two FMUs, without FMI): the reference the FMI path is tested against, bit for bit.
#![forbid(unsafe_code)]

pub mod closed_loop;
pub mod drops;
pub mod golden;
pub mod observe;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod stats;
pub mod trigger;

pub use closed_loop::{run_drop, DropRecord, LoopConfig, Setting};

//! The co-simulation composer: system files in a Modelica subset ([`system`]), a
//! fixed-step master over abstract slaves ([`master`]) with FMI 2.0 CS FMUs as slaves
//! ([`fmi_slave`], [`run`]), ensembles of atom drops reduced to the paper's statistics
//! ([`drops`], [`observe`], [`report`]), swept over parameters ([`sweep`]), sharded and
//! merged ([`merge`]) and run on Slurm ([`slurm`]), the reproduction report
//! ([`reproduce`]), plots of runs ([`plot`]), SSP export ([`ssp`]) and the golden
//! regression runs ([`golden`]).
//!
//! [`closed_loop`] couples the plant and the controller in process (the code inside the
//! two FMUs, without FMI): the reference the FMI path is tested against, bit for bit.
#![forbid(unsafe_code)]

pub mod closed_loop;
pub mod drops;
pub mod fmi_slave;
pub mod golden;
pub mod human;
pub mod master;
pub mod merge;
pub mod observe;
pub mod plot;
pub mod python_fmu;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod slurm;
pub mod ssp;
pub mod ssp_import;
pub mod stats;
pub mod sweep;
pub mod system;

pub use closed_loop::{run_drop, DropRecord, LoopConfig, Setting};

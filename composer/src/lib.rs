//! The composer: runs co-simulation systems of FMUs ([`cosim_system::System`] on the
//! master of [`cosim_master`]).
//!
//! * [`run`]: one run, recorded as CSV ([`record`], [`csv`]) and summed up in one
//!   line, to which a study adds what it reads at the end ([`run::EndReport`]);
//! * [`ensemble`]: many runs, one per seed, each reduced to a row by an
//!   [`ensemble::Observer`] (what a study computes per run); [`final_values`] is the
//!   observer for any system (every output's last value);
//! * [`sweep`]: ensembles over the product of swept parameter values;
//! * [`merge`] and [`slurm`]: ensembles split into shards, run as a Slurm job array, and
//!   joined again byte for byte.
//!
//! Nothing here knows a model: the paper's study (its drops, statistics and report) plugs
//! in through these traits from its own crate.
#![forbid(unsafe_code)]

pub mod arrow_ipc;
pub mod build;
pub mod csv;
pub mod ensemble;
pub mod final_values;
pub mod merge;
pub mod record;
pub mod run;
pub mod sink;
pub mod slurm;
pub mod sweep;

//! Ensembles of drops on all cores, with results independent of the thread count.

use crate::closed_loop::{run_drop, DropRecord, LoopConfig};
use crate::stats::{estimate, exponential_lifetime, fraction, Estimate};
use rayon::prelude::*;

/// The statistics of an ensemble, as the paper reports them.
#[derive(Clone, Debug)]
pub struct EnsembleSummary {
    /// Every drop, in seed order.
    pub records: Vec<DropRecord>,
    /// Fraction of drops that triggered the trap.
    pub trigger_fraction: Estimate,
    /// Of the triggered atoms, the fraction that dwelt ≥ the end of the late window (the
    /// ones with a figure of merit M).
    pub long_dwell_fraction: Estimate,
    /// Mean dwell time of the triggered atoms \[s\] (censored ones at their cut-off).
    pub mean_dwell: Estimate,
    /// Exponential lifetime (maximum likelihood with censoring) \[s\].
    pub lifetime: Estimate,
    /// The figure of merit M = σ²(early)/σ²(late) of ρ̇_est.
    pub figure_of_merit: Estimate,
    /// Energy change E_late − E_early of the atoms with an M \[J\] (window means of kinetic +
    /// dipole + gravitational energy). Absolute, because the total energy of a trapped
    /// atom can be near zero, which makes relative changes meaningless.
    pub energy_change: Estimate,
    /// The early-window energy E_early of the same atoms \[J\], for scale.
    pub early_energy: Estimate,
}

/// Runs drops with seeds `first_seed .. first_seed + drops` on a rayon pool of `threads`
/// threads (at least one). Every drop is independent and the records are collected in
/// seed order, so the result does not depend on the thread count; an error is that of
/// the lowest failing seed.
pub fn run_ensemble(
    cfg: &LoopConfig,
    first_seed: u64,
    drops: u64,
    threads: usize,
) -> Result<EnsembleSummary, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))?;
    let results: Vec<Result<DropRecord, String>> = pool.install(|| {
        (0..drops)
            .into_par_iter()
            .map(|i| {
                let seed = first_seed + i;
                run_drop(cfg, seed).map_err(|e| format!("drop with seed {seed}: {e}"))
            })
            .collect()
    });
    let records = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(records))
}

/// The statistics of a set of drop records.
pub fn summarise(records: Vec<DropRecord>) -> EnsembleSummary {
    let triggered: Vec<&DropRecord> = records
        .iter()
        .filter(|r| r.trigger_time.is_some())
        .collect();
    let with_m: Vec<&DropRecord> = triggered
        .iter()
        .copied()
        .filter(|r| r.figure_of_merit.is_some())
        .collect();
    let dwell: Vec<f64> = triggered.iter().filter_map(|r| r.dwell).collect();
    let m: Vec<f64> = with_m.iter().filter_map(|r| r.figure_of_merit).collect();
    let e0: Vec<f64> = with_m
        .iter()
        .filter_map(|r| r.energy_windows)
        .map(|(a, _)| a)
        .collect();
    let de: Vec<f64> = with_m
        .iter()
        .filter_map(|r| r.energy_windows)
        .map(|(a, b)| b - a)
        .collect();
    EnsembleSummary {
        trigger_fraction: fraction(triggered.len(), records.len()),
        long_dwell_fraction: fraction(with_m.len(), triggered.len()),
        mean_dwell: estimate(&dwell),
        lifetime: exponential_lifetime(&records),
        figure_of_merit: estimate(&m),
        energy_change: estimate(&de),
        early_energy: estimate(&e0),
        records,
    }
}

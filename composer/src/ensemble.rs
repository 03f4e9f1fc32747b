//! Ensembles of drops on all cores, with results independent of the thread count.

use crate::closed_loop::{run_drop, DropRecord, LoopConfig};
use crate::stats::{estimate, exponential_lifetime, fraction, Estimate};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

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

/// Runs drops with seeds `first_seed .. first_seed + drops` on `threads` threads.
pub fn run_ensemble(
    cfg: &LoopConfig,
    first_seed: u64,
    drops: u64,
    threads: usize,
) -> Result<EnsembleSummary, String> {
    let next = AtomicU64::new(0);
    let results = Mutex::new(Vec::with_capacity(drops as usize));
    let failure = Mutex::new(None::<String>);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= drops || failure.lock().unwrap_or_else(|e| e.into_inner()).is_some() {
                    break;
                }
                match run_drop(cfg, first_seed + i) {
                    Ok(r) => results.lock().unwrap_or_else(|e| e.into_inner()).push(r),
                    Err(e) => {
                        *failure.lock().unwrap_or_else(|e| e.into_inner()) =
                            Some(format!("drop with seed {}: {e}", first_seed + i))
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    let mut records = results.into_inner().unwrap_or_else(|e| e.into_inner());
    records.sort_by_key(|r| r.seed);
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

//! Process-wide caches of coefficient tables and of coefficient surfaces.
//!
//! A table is a pure function of (parameters, drive, resolution) and costs tens of
//! milliseconds to build, while a simulation of one atom drop takes about as long; an
//! ensemble of thousands of drops (each FMU instance needing tables for every drive
//! level it meets) would spend most of its time rebuilding identical tables. Tables are
//! immutable and shared through `Arc`, so instances on many threads read them without
//! coupling: an instance gets bit-identical results whether its table came from the cache
//! or was built for it.

use crate::params::{ParameterError, Parameters};
use crate::store;
use crate::surface::CoefficientSurface;
use crate::table::CoefficientTable;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The most tables kept; the cache is cleared when full (it is a memo, not a store).
pub const CAPACITY: usize = 64;
/// The most surfaces kept (one per cavity parameter set and g-resolution); the cache is
/// cleared when full. Each holds at most [`crate::surface::NODES`] tables and an
/// interleaved copy of their hot quantities
/// ([`crate::CoefficientSurface::max_bytes`]), so the caches together hold at most
/// `CAPACITY` tables + `SURFACES` surfaces: 64 × 97 kB + 4 × 5.4 MB = 28 MB at the
/// default 300 intervals (a table is (intervals + 2) × 320 bytes), whatever the sequence
/// of drives. Tables still used by a live plant outlive the cache.
pub const SURFACES: usize = 4;

/// What a table is a function of (the mass does not enter it).
pub(crate) type Key = [u64; 10];

pub(crate) fn key(p: &Parameters, drive: f64, intervals: usize) -> Key {
    [
        p.g0.to_bits(),
        p.kappa.to_bits(),
        p.gamma.to_bits(),
        p.detuning_cavity.to_bits(),
        p.detuning_probe.to_bits(),
        p.wavelength.to_bits(),
        p.waist.to_bits(),
        p.fock_states.map_or(u64::MAX, |n| n as u64),
        drive.to_bits(),
        intervals as u64,
    ]
}

/// One slot per key: the first caller builds, concurrent callers for the same key wait
/// for it instead of building the same table twice (see [`fill`] for the exception).
type Slot = Arc<OnceLock<Result<Arc<CoefficientTable>, ParameterError>>>;

fn cache() -> &'static Mutex<HashMap<Key, Slot>> {
    static CACHE: OnceLock<Mutex<HashMap<Key, Slot>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The table for `drive` with `intervals` grid intervals, built once per process (or read
/// from the table store, [`crate::store`], when one is named).
///
/// The mass does not enter a table, so it is not part of the key.
pub fn shared_table(
    p: &Parameters,
    drive: f64,
    intervals: usize,
) -> Result<Arc<CoefficientTable>, ParameterError> {
    let slot = {
        let mut map = cache().lock().unwrap_or_else(|e| e.into_inner());
        if map.len() >= CAPACITY {
            map.clear();
        }
        map.entry(key(p, drive, intervals)).or_default().clone()
    };
    fill(&slot, || {
        if let Some(stored) = store::load(p, drive, intervals) {
            return Ok(Arc::new(stored));
        }
        let built = CoefficientTable::with_intervals(p, drive, intervals)?;
        store::save(p, &built);
        Ok(Arc::new(built))
    })
    .clone()
}

/// `slot`'s value, built by `build` when the slot is empty.
///
/// Off rayon's pool `build` runs before the slot is taken, and the first value stored is
/// kept. A table built off the pool is solved in parallel on it, and a worker that
/// waited on the slot meanwhile could hold, suspended on its own stack, tasks that build
/// waits for (a worker steals other work while it waits for its own joins): both would
/// wait forever. That happened with two threads meeting the same drive nodes. On a
/// worker builds are serial (see `table::nodes`), so waiting for one there is safe, and
/// concurrent callers on the pool still build a table once. Builds are deterministic, so
/// which of two racing values is kept does not matter.
pub fn fill<T>(slot: &OnceLock<T>, build: impl FnOnce() -> T) -> &T {
    if let Some(v) = slot.get() {
        return v;
    }
    if rayon::current_thread_index().is_none() {
        let v = build();
        return slot.get_or_init(|| v);
    }
    slot.get_or_init(build)
}

type SurfaceKey = [u64; 9];

fn surfaces() -> &'static Mutex<HashMap<SurfaceKey, Arc<CoefficientSurface>>> {
    static CACHE: OnceLock<Mutex<HashMap<SurfaceKey, Arc<CoefficientSurface>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The coefficient surface (every drive in \[0, 5\]) of `p` with `intervals` g-intervals,
/// one per process; its node tables are built as drives need them
/// ([`CoefficientSurface::at_drive`]).
pub fn shared_surface(
    p: &Parameters,
    intervals: usize,
) -> Result<Arc<CoefficientSurface>, ParameterError> {
    let k = key(p, 0.0, intervals);
    let k: SurfaceKey = [k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[9]];
    let mut map = surfaces().lock().unwrap_or_else(|e| e.into_inner());
    if let Some(s) = map.get(&k) {
        return Ok(Arc::clone(s));
    }
    let s = Arc::new(CoefficientSurface::new(p, intervals)?);
    if map.len() >= SURFACES {
        map.clear();
    }
    map.insert(k, Arc::clone(&s));
    Ok(s)
}

/// Empties both caches and frees their storage; tables and surfaces still held elsewhere
/// (by a live plant) live on. For a library about to be unloaded (an FMU binary at
/// `dlclose`), whose statics would otherwise take the only pointers to that memory with
/// them.
pub fn release() {
    *cache().lock().unwrap_or_else(|e| e.into_inner()) = HashMap::new();
    *surfaces().lock().unwrap_or_else(|e| e.into_inner()) = HashMap::new();
    crate::store::forget_shipped();
}

/// Tables held by the cache of [`shared_table`] now (at most [`CAPACITY`]).
pub fn cached_tables() -> usize {
    cache().lock().unwrap_or_else(|e| e.into_inner()).len()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The tests below that release the caches or compare entries by pointer run one at
    /// a time (with `store`'s test of the shipped folders, which a release forgets).
    pub(crate) static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

    #[test]
    fn the_same_key_gives_the_same_table_and_errors_are_kept() {
        let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let p = Parameters::default();
        let a = shared_table(&p, 0.05, 64).unwrap();
        let b = shared_table(&p, 0.05, 64).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let c = shared_table(&p, 0.05, 65).unwrap();
        assert!(!Arc::ptr_eq(&a, &c));
        assert_eq!(shared_table(&p, -1.0, 64).unwrap_err().name, "drive");
    }

    #[test]
    fn release_empties_the_caches_and_a_held_table_lives_on() {
        let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let p = Parameters {
            kappa: Parameters::default().kappa * 1.5,
            ..Parameters::default()
        };
        let held = shared_table(&p, 0.05, 16).unwrap();
        let before = held.at(0.5 * p.g0);
        release();
        assert_eq!(held.at(0.5 * p.g0), before);
        let again = shared_table(&p, 0.05, 16).unwrap();
        assert!(
            !Arc::ptr_eq(&held, &again),
            "the released entry was rebuilt"
        );
        assert_eq!(again.at(0.5 * p.g0), before);
    }
}

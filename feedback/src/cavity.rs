//! The controller's lookup tables from the physics core: T(ρ) at an antinode for each
//! drive level the strategy can reach, computed by `cavity-qed` with the controller's own
//! copy of the cavity parameters (so a mismatch between the controller's model and the
//! plant can be studied).

use crate::lookup::with_level;
use crate::{Error, LevelTables, Params, TransmissionMap};
use cavity_qed::{antinode_map, shared_table, Mode, Parameters, DEFAULT_INTERVALS};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The tabulated range of ρ in waists: far enough out that T has fallen to its empty-
/// cavity value (the Gaussian mode is e⁻⁹ there).
pub const TABLE_RHO_MAX_WAISTS: f64 = 3.0;

/// Samples of T(ρ) per level: 21 nm spacing at w0 = 14 µm; the linear-interpolation
/// error of the inverse is < 0.1 nm outside the peak's immediate neighbourhood.
pub const TABLE_SAMPLES: usize = 2001;

/// The T(ρ) samples (ρ \[m\], T \[photons\]) for `drive` \[photons\]: [`TABLE_SAMPLES`] on
/// [0, [`TABLE_RHO_MAX_WAISTS`] w0]. Tables come from the process-wide cache of
/// `cavity_qed::shared_table`, so many controllers do not rebuild them.
pub fn transmission_samples(cavity: &Parameters, drive: f64) -> Result<Vec<(f64, f64)>, Error> {
    let table =
        shared_table(cavity, drive, DEFAULT_INTERVALS).map_err(|e| Error::InvalidTable {
            level: None,
            reason: format!("cannot compute T(rho) for drive {drive} photons: {e}"),
        })?;
    let rho_max = TABLE_RHO_MAX_WAISTS * cavity.waist;
    Ok(
        antinode_map(&Mode::new(cavity), &table, rho_max, TABLE_SAMPLES)
            .iter()
            .map(|s| (s.rho, s.transmission))
            .collect(),
    )
}

/// The lookup tables of every level `params` can put in force. Each level's map is a pure
/// function of the cavity parameters and its drive, so it is built once per process and
/// shared ([`shared_map`]): a new controller with the same parameters costs no table.
pub fn level_tables(params: &Params, cavity: &Parameters) -> Result<LevelTables, Error> {
    let mut tables = LevelTables::new();
    for level in params.reachable_levels() {
        let map = shared_map(cavity, params.drive(level)).map_err(|e| with_level(e, level))?;
        tables.insert_shared(level, map);
    }
    Ok(tables)
}

/// The most maps kept; the cache is cleared when full (it is a memo, not a store).
const CAPACITY: usize = 64;

/// Every cavity parameter's bits (−0 and 0 apart) and the drive's. The exhaustive
/// destructuring in [`key`] stops the build when `Parameters` gains a field, so the key
/// cannot silently leave one out.
type Key = [u64; 10];

fn key(p: &Parameters, drive: f64) -> Key {
    let Parameters {
        g0,
        kappa,
        gamma,
        detuning_cavity,
        detuning_probe,
        wavelength,
        waist,
        mass,
        fock_states,
    } = *p;
    [
        g0.to_bits(),
        kappa.to_bits(),
        gamma.to_bits(),
        detuning_cavity.to_bits(),
        detuning_probe.to_bits(),
        wavelength.to_bits(),
        waist.to_bits(),
        mass.to_bits(),
        fock_states.map_or(u64::MAX, |n| n as u64),
        drive.to_bits(),
    ]
}

/// One slot per key: the first caller builds, concurrent callers for the same key wait
/// for it instead of building the same map twice.
type Slot = Arc<OnceLock<Result<Arc<TransmissionMap>, Error>>>;

/// The map of T(ρ) for `drive` \[photons\] with the cavity `cavity` ([`TABLE_SAMPLES`] on
/// [0, [`TABLE_RHO_MAX_WAISTS`] w0], inverted on its outer branch), built once per
/// process and shared; an error (no level named) is kept as well.
pub fn shared_map(cavity: &Parameters, drive: f64) -> Result<Arc<TransmissionMap>, Error> {
    static CACHE: OnceLock<Mutex<HashMap<Key, Slot>>> = OnceLock::new();
    let slot = {
        let mut map = CACHE
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if map.len() >= CAPACITY {
            map.clear();
        }
        map.entry(key(cavity, drive)).or_default().clone()
    };
    slot.get_or_init(|| {
        let samples = transmission_samples(cavity, drive)?;
        TransmissionMap::from_samples(&samples).map(Arc::new)
    })
    .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shared_map_is_built_once_and_equals_a_fresh_one() {
        let cavity = Parameters::default();
        let a = shared_map(&cavity, 0.05).unwrap();
        let b = shared_map(&cavity, 0.05).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let fresh = TransmissionMap::from_samples(&transmission_samples(&cavity, 0.05).unwrap());
        assert_eq!(*a, fresh.unwrap());
        // Another drive, or a cavity that differs in one field, is another map.
        assert!(!Arc::ptr_eq(&a, &shared_map(&cavity, 0.15).unwrap()));
        let wider = Parameters {
            waist: cavity.waist * 1.01,
            ..cavity
        };
        assert!(!Arc::ptr_eq(&a, &shared_map(&wider, 0.05).unwrap()));
        // Errors are kept, without a level (level_tables names it).
        let bad = shared_map(&cavity, -1.0).unwrap_err();
        assert!(
            matches!(bad, Error::InvalidTable { level: None, .. }),
            "{bad:?}"
        );
    }
}

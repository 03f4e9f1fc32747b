//! The controller's lookup tables from the physics core: T(ρ) at an antinode for each
//! drive level the strategy can reach, computed by `cavity-qed` with the controller's own
//! copy of the cavity parameters (so a mismatch between the controller's model and the
//! plant can be studied).

use crate::estimator::{LevelModel, RadialModel};
use crate::lookup::with_level;
use crate::{Controller, Error, LevelTables, Params, Strategy, TransmissionMap};
use cavity_qed::params::HBAR;
use cavity_qed::{antinode_map, shared_table, Mode, Parameters, DEFAULT_INTERVALS};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The tabulated range of ρ in waists: far enough out that T has fallen to its empty-
/// cavity value (the Gaussian mode is e⁻⁹ there).
pub const TABLE_RHO_MAX_WAISTS: f64 = 3.0;

/// Samples of T(ρ) per level: 21 nm spacing at w0 = 14 µm; the linear-interpolation
/// error of the inverse is < 0.1 nm outside the peak's immediate neighbourhood.
pub const TABLE_SAMPLES: usize = 2001;

/// The T(ρ) samples (ρ \[m\], T \[photons\]) for `drive` \[photons in the empty cavity on
/// resonance\]: [`TABLE_SAMPLES`] on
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

/// The drive on resonance of `level`, whose value in `params` counts under the cavity's
/// drive reference; a level beyond the converged range is an error naming it.
fn resonant(cavity: &Parameters, params: &Params, level: crate::Level) -> Result<f64, Error> {
    cavity
        .checked_resonant_drive(params.drive(level))
        .map_err(|e| Error::InvalidTable {
            level: Some(level),
            reason: format!(
                "n_{level} = {} (drive_reference = {}) is out of range: allowed {}",
                e.value,
                cavity.drive_reference.name(),
                e.allowed
            ),
        })
}

/// The lookup tables of every level `params` can put in force. Each level's map is a pure
/// function of the cavity parameters and its drive, so it is built once per process and
/// shared ([`shared_map`]): a new controller with the same parameters costs no table.
pub fn level_tables(params: &Params, cavity: &Parameters) -> Result<LevelTables, Error> {
    let mut tables = LevelTables::new();
    for level in params.reachable_levels() {
        let drive = resonant(cavity, params, level)?;
        let map = shared_map(cavity, drive).map_err(|e| with_level(e, level))?;
        tables.insert_shared(level, map);
    }
    Ok(tables)
}

/// Samples of the estimator's radial model per level on [0, [`TABLE_RHO_MAX_WAISTS`] w0].
/// 1001 samples: 42 nm spacing, against a filter whose ρ uncertainty is ≳ 0.1 µm.
pub const MODEL_SAMPLES: usize = 1001;

/// The radial model of one drive level at an antinode, from the coefficient tables of
/// `cavity-qed` (the controller's copy of the cavity parameters): T(ρ) = |⟨a⟩|²,
/// a(ρ) = −U′(ρ)/m = ħ⟨X⟩(g)·2ρg/(w0² m) (U(g) = ħ∫⟨X⟩dg, g = g0 exp(−ρ²/w0²)), and the
/// velocity-diffusion rates 2D/m² along ρ (dipole ħ²(∂ρg)²D̃ plus recoil) and across it
/// (recoil ħ²k²γ⟨σ†σ⟩·3/10 only).
pub fn level_model(cavity: &Parameters, drive: f64) -> Result<LevelModel, Error> {
    let table =
        shared_table(cavity, drive, DEFAULT_INTERVALS).map_err(|e| Error::InvalidTable {
            level: None,
            reason: format!("cannot compute the radial model for drive {drive} photons: {e}"),
        })?;
    let mode = Mode::new(cavity);
    let w0 = cavity.waist;
    let m = cavity.mass;
    let k = cavity.wavenumber();
    let step = TABLE_RHO_MAX_WAISTS * w0 / (MODEL_SAMPLES - 1) as f64;
    let (mut t, mut a, mut dr, mut dt) = (vec![], vec![], vec![], vec![]);
    for i in 0..MODEL_SAMPLES {
        let rho = step * i as f64;
        let g = mode.coupling_at_rho(rho);
        let c = table.at(g);
        let dg = -2.0 * rho * g / (w0 * w0);
        let recoil = HBAR * HBAR * k * k * cavity.gamma * c.excited * 0.3;
        t.push(c.abs_a_sq);
        a.push(-HBAR * c.x_mean * dg / m);
        dr.push(2.0 * (HBAR * HBAR * dg * dg * c.diffusion + recoil) / (m * m));
        dt.push(2.0 * recoil / (m * m));
    }
    LevelModel::from_si(step, t, a, dr, dt)
}

/// The estimator's model for every level `params` can put in force.
pub fn radial_model(params: &Params, cavity: &Parameters) -> Result<RadialModel, Error> {
    let mut model = RadialModel::new(cavity.kappa);
    for level in params.reachable_levels() {
        let lm = level_model(cavity, resonant(cavity, params, level)?).map_err(|e| match e {
            Error::InvalidTable { reason, .. } => Error::InvalidTable {
                level: Some(level),
                reason,
            },
            other => other,
        })?;
        model.insert(level, lm);
    }
    Ok(model)
}

/// A controller for `params` with its tables (and, for model_based, the estimator's
/// model) from `cavity`.
pub fn controller(params: &Params, cavity: &Parameters) -> Result<Controller, Error> {
    let tables = level_tables(params, cavity)?;
    if params.strategy == Strategy::ModelBased {
        Controller::with_model(*params, tables, radial_model(params, cavity)?)
    } else {
        Controller::new(*params, tables)
    }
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
        // Maps are keyed by the drive on resonance (callers convert a level with
        // `Parameters::resonant_drive` first), so the reference does not select one.
        drive_reference: _,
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

fn maps() -> &'static Mutex<HashMap<Key, Slot>> {
    static CACHE: OnceLock<Mutex<HashMap<Key, Slot>>> = OnceLock::new();
    CACHE.get_or_init(Default::default)
}

/// Empties the map cache of [`shared_map`] and the physics' table caches under it,
/// freeing their storage (maps still held by a controller live on): for a library about
/// to be unloaded, see `cavity_qed::cache::release`.
pub fn release_caches() {
    *maps().lock().unwrap_or_else(|e| e.into_inner()) = HashMap::new();
    cavity_qed::cache::release();
}

/// The map of T(ρ) for `drive` \[photons in the empty cavity on resonance\] with the cavity `cavity` ([`TABLE_SAMPLES`] on
/// [0, [`TABLE_RHO_MAX_WAISTS`] w0], inverted on its outer branch), built once per
/// process and shared; an error (no level named) is kept as well.
pub fn shared_map(cavity: &Parameters, drive: f64) -> Result<Arc<TransmissionMap>, Error> {
    let slot = {
        let mut map = maps().lock().unwrap_or_else(|e| e.into_inner());
        if map.len() >= CAPACITY {
            map.clear();
        }
        map.entry(key(cavity, drive)).or_default().clone()
    };
    // The map's build may solve a table in parallel: see `cavity_qed::cache::fill`.
    cavity_qed::cache::fill(&slot, || {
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

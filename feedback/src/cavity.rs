//! The controller's lookup tables from the physics core: T(ρ) at an antinode for each
//! drive level the strategy can reach, computed by `cavity-qed` with the controller's own
//! copy of the cavity parameters (so a mismatch between the controller's model and the
//! plant can be studied).

use crate::{Error, LevelTables, Params};
use cavity_qed::{antinode_map, shared_table, Mode, Parameters, DEFAULT_INTERVALS};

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

/// The lookup tables of every level `params` can put in force.
pub fn level_tables(params: &Params, cavity: &Parameters) -> Result<LevelTables, Error> {
    let mut tables = LevelTables::new();
    for level in params.reachable_levels() {
        let samples = transmission_samples(cavity, params.drive(level)).map_err(|e| match e {
            Error::InvalidTable { reason, .. } => Error::InvalidTable {
                level: Some(level),
                reason,
            },
            other => other,
        })?;
        tables.insert_samples(level, &samples)?;
    }
    Ok(tables)
}

//! The motion models the filters predict with: the radial force at a drive level
//! ([`LevelModel`], tabulated) and the radial motion in it ([`RadialModel`]).

use crate::error::Error;
use crate::params::Level;
use serde::{Deserialize, Serialize};

/// One drive level's radial model on a uniform grid ρ_i = i·step (µm, µs units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelModel {
    /// Grid spacing \[µm\].
    pub step: f64,
    /// T(ρ_i) at an antinode \[photons\].
    pub transmission: Vec<f64>,
    /// a(ρ_i) = −U′(ρ_i)/m \[µm/µs²\].
    pub accel: Vec<f64>,
    /// Rate of radial velocity variance 2 D_ρρ/m² \[µm²/µs³\].
    pub radial_diffusion: Vec<f64>,
    /// Rate of tangential velocity variance 2 D_tt/m² \[µm²/µs³\].
    pub tangential_diffusion: Vec<f64>,
}

/// Value and slope of a piecewise-linear table at `u` = ρ/step (clamped to the grid).
#[inline]
pub(crate) fn interp(y: &[f64], u: f64) -> (f64, f64) {
    let last = y.len() - 2;
    let u = u.max(0.0);
    let i = (u as usize).min(last);
    let f = (u - i as f64).min(1.0);
    let d = y[i + 1] - y[i];
    (y[i] + f * d, d)
}

impl LevelModel {
    /// A model from samples at ρ_i = i·step, SI units: ρ step \[m\], T \[photons\],
    /// a \[m/s²\], the two velocity-diffusion rates \[m²/s³\].
    pub fn from_si(
        step: f64,
        transmission: Vec<f64>,
        accel: Vec<f64>,
        radial_diffusion: Vec<f64>,
        tangential_diffusion: Vec<f64>,
    ) -> Result<Self, Error> {
        let m = LevelModel {
            step: step * 1e6,
            transmission,
            accel: accel.into_iter().map(|a| a * 1e-6).collect(),
            radial_diffusion: radial_diffusion.into_iter().map(|d| d * 1e-6).collect(),
            tangential_diffusion: tangential_diffusion.into_iter().map(|d| d * 1e-6).collect(),
        };
        m.check()?;
        Ok(m)
    }

    fn check(&self) -> Result<(), Error> {
        let bad = |reason: String| {
            Err(Error::InvalidTable {
                level: None,
                reason: format!("radial model: {reason}"),
            })
        };
        let n = self.transmission.len();
        if !(self.step.is_finite() && self.step > 0.0) {
            return bad(format!("grid step {} um must be finite and > 0", self.step));
        }
        if n < 2
            || self.accel.len() != n
            || self.radial_diffusion.len() != n
            || self.tangential_diffusion.len() != n
        {
            return bad(format!(
                "need >= 2 samples of each quantity, all of one length (T has {n})"
            ));
        }
        for i in 0..n {
            let (t, a, dr, dt) = (
                self.transmission[i],
                self.accel[i],
                self.radial_diffusion[i],
                self.tangential_diffusion[i],
            );
            if !(t.is_finite() && a.is_finite() && dr.is_finite() && dt.is_finite())
                || t < 0.0
                || dr < 0.0
                || dt < 0.0
            {
                return bad(format!(
                    "sample {i}: T = {t:e}, a = {a:e}, diffusion = ({dr:e}, {dt:e}) must be \
                     finite, T and diffusion >= 0"
                ));
            }
        }
        Ok(())
    }

    /// The outer edge of the grid \[µm\].
    pub fn rho_max(&self) -> f64 {
        self.step * (self.transmission.len() - 1) as f64
    }
}

/// The estimator's model: the per-level radial models and the detector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadialModel {
    /// Per level, in [`Level::ALL`] order.
    pub levels: [Option<LevelModel>; 4],
    /// Cavity field decay rate κ \[rad/s\].
    pub kappa: f64,
}

impl RadialModel {
    /// An empty model for cavity decay rate `kappa` \[rad/s\].
    pub fn new(kappa: f64) -> Self {
        RadialModel {
            levels: [None, None, None, None],
            kappa,
        }
    }

    /// Sets `level`'s model.
    pub fn insert(&mut self, level: Level, model: LevelModel) {
        self.levels[level.index()] = Some(model);
    }

    /// `level`'s model.
    pub fn get(&self, level: Level) -> Option<&LevelModel> {
        self.levels[level.index()].as_ref()
    }

    /// Checks every table and κ.
    pub fn check(&self) -> Result<(), Error> {
        if !(self.kappa.is_finite() && self.kappa > 0.0) {
            return Err(Error::InvalidParameter {
                name: "kappa",
                value: self.kappa,
                allowed: "a finite value > 0",
            });
        }
        for (level, m) in Level::ALL.iter().zip(&self.levels) {
            if let Some(m) = m {
                m.check().map_err(|e| match e {
                    Error::InvalidTable { reason, .. } => Error::InvalidTable {
                        level: Some(*level),
                        reason,
                    },
                    other => other,
                })?;
            }
        }
        Ok(())
    }
}

//! What defines a plant run: the cavity, the motion mode, the dynamical step bound, the
//! seed, detection, escape and the start (a drop or a given state), with their defaults
//! and validation.

use crate::drop::DropDistribution;
use crate::params::{ParameterError, Parameters};
use crate::table::DEFAULT_INTERVALS;
use serde::{Deserialize, Serialize};

/// Which degrees of freedom move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[cfg_attr(feature = "clap", value(rename_all = "snake_case"))]
pub enum MotionMode {
    /// The atom is held at its start position; forces, transmission and noise are live.
    #[cfg_attr(
        feature = "clap",
        value(help = "the atom held at its start; forces, transmission and noise live")
    )]
    Frozen,
    /// The paper's section IV.E: x held at an antinode (x = 0, vₓ = 0); y and z move.
    #[cfg_attr(
        feature = "clap",
        value(help = "x held at an antinode, y and z move (the paper's IV.E)")
    )]
    TwoD,
    /// The full model.
    #[cfg_attr(feature = "clap", value(help = "the full model"))]
    ThreeD,
}

/// Everything that defines a plant run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantParameters {
    /// The atom-cavity parameters.
    pub cavity: Parameters,
    /// Degrees of freedom that move.
    pub motion: MotionMode,
    /// Longest dynamical substep h \[s\]: a communication step of length Δt is split into
    /// the smallest whole number of equal substeps no longer than this
    /// ([`substeps_per_step`]), so the integration does not depend on how the importer
    /// chooses its steps.
    pub max_substep: f64,
    /// Seed of the plant's one random stream (drop, motion noise, shot noise).
    pub seed: u64,
    /// Whether the detected transmission carries heterodyne shot noise.
    pub shot_noise: bool,
    /// Overall detection efficiency η (escape through the output mirror × propagation ×
    /// quantum efficiency × mode matching).
    pub detection_efficiency: f64,
    /// Gravitational acceleration, along −ŷ \[m/s²\].
    pub gravity: f64,
    /// Mirror separation L \[m\]: the atom is lost at |x| ≥ L/2.
    pub cavity_length: f64,
    /// Distance from the axis beyond which an outward-moving atom is lost \[m\].
    pub escape_radius: f64,
    /// Sample the start from this drop distribution, or use `position`/`velocity`.
    pub drop: Option<DropDistribution>,
    /// Start position (x0, y0, z0) when `drop` is `None` \[m\].
    pub position: [f64; 3],
    /// Start velocity (vx0, vy0, vz0) when `drop` is `None` \[m/s\].
    pub velocity: [f64; 3],
    /// Grid intervals of the coefficient tables.
    pub table_intervals: usize,
    /// Friction and momentum diffusion on (`false`: conservative motion in the mean
    /// force and gravity only — for verification and for exploring the potential).
    pub dissipation: bool,
}

impl Default for PlantParameters {
    fn default() -> Self {
        let cavity = Parameters::default();
        Self {
            cavity,
            motion: MotionMode::ThreeD,
            max_substep: DEFAULT_MAX_SUBSTEP,
            seed: 1,
            shot_noise: true,
            detection_efficiency: DEFAULT_DETECTION_EFFICIENCY,
            gravity: 9.81,
            cavity_length: 10.1e-6,
            escape_radius: 2.2 * cavity.waist,
            drop: Some(DropDistribution::default()),
            position: [0.0; 3],
            velocity: [0.0; 3],
            table_intervals: DEFAULT_INTERVALS,
            dissipation: true,
        }
    }
}

impl PlantParameters {
    /// The paper's 2D setting (section IV.E) on top of `self`: x held at an antinode and
    /// the paper's 2D dynamical step of 1/30 µs (the conservative radial motion is slow).
    pub fn two_d(self) -> Self {
        Self {
            motion: MotionMode::TwoD,
            max_substep: TWO_D_MAX_SUBSTEP,
            ..self
        }
    }
}

/// Default longest dynamical substep \[s\]: 5 ns, i.e. 200 substeps per 1 µs information
/// sample (see the module docs of [`crate::plant`] and the README's evidence).
pub const DEFAULT_MAX_SUBSTEP: f64 = 5e-9;

/// The longest dynamical substep of the 2D setting \[s\]: 1/30 µs, the paper's 2D step.
pub const TWO_D_MAX_SUBSTEP: f64 = 1e-6 / 30.0;

/// The largest accepted [`PlantParameters::max_substep`] \[s\]: 1 µs, one substep per
/// 1 µs sample (the coarsest the former `substeps` count allowed). The axial period at hi
/// is 3.7 µs, so coarser steps would not integrate this motion at all.
pub const MAX_MAX_SUBSTEP: f64 = 1e-6;

/// The smallest accepted [`PlantParameters::max_substep`] \[s\] (1 ps: a million
/// substeps per µs).
pub const MIN_MAX_SUBSTEP: f64 = 1e-12;

/// Relative tolerance of [`substeps_per_step`]: a step that is a whole number of
/// `max_substep` within rounding (1e-6 / 5e-9 = 200.00000000000003) takes that number.
const SUBSTEP_TOLERANCE: f64 = 1e-9;

/// The number of dynamical substeps in a communication step of `dt` \[s\]: the smallest
/// whole n with dt/n ≤ `max_substep` (within a relative 1e-9), at least one. `None` when
/// that number does not fit in a `u32` (a step of more than ~20 s at 5 ns).
pub fn substeps_per_step(dt: f64, max_substep: f64) -> Option<u32> {
    let n = (dt / max_substep / (1.0 + SUBSTEP_TOLERANCE))
        .ceil()
        .max(1.0);
    (n <= u32::MAX as f64).then_some(n as u32)
}

/// Default overall detection efficiency η. The paper's ≈ 20 nm/√Hz position sensitivity
/// on the side of the mode would give η ≈ 0.0154 here ([`crate::detection`]), but then a
/// drop at the exlo drive delivers about one detected photon per 10 µs and no trigger can
/// tell an atom from shot noise; η = 0.3 (a realistic overall heterodyne efficiency) is
/// the value at which the exlo trigger becomes reliable, and with it the simulated
/// trigger fraction matches the paper's (see the README's calibration section).
pub const DEFAULT_DETECTION_EFFICIENCY: f64 = 0.3;

pub(crate) fn bad(name: &'static str, value: f64, allowed: &str) -> ParameterError {
    ParameterError {
        name,
        value,
        allowed: allowed.to_string(),
    }
}

impl PlantParameters {
    /// Checks every parameter and their combinations.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.cavity.validate()?;
        let h = self.max_substep;
        if !(MIN_MAX_SUBSTEP..=MAX_MAX_SUBSTEP).contains(&h) {
            return Err(bad(
                "max_substep",
                h,
                &format!("{MIN_MAX_SUBSTEP:e} <= max_substep <= {MAX_MAX_SUBSTEP:e} s"),
            ));
        }
        let eta = self.detection_efficiency;
        if !(eta.is_finite() && eta > 0.0 && eta <= 1.0) {
            return Err(bad(
                "detection_efficiency",
                eta,
                "0 < detection_efficiency <= 1",
            ));
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return Err(bad("gravity", self.gravity, "a finite value >= 0"));
        }
        if !(self.cavity_length.is_finite() && self.cavity_length > 0.0) {
            return Err(bad(
                "cavity_length",
                self.cavity_length,
                "a finite value > 0",
            ));
        }
        if !(self.escape_radius.is_finite() && self.escape_radius > 0.0) {
            return Err(bad(
                "escape_radius",
                self.escape_radius,
                "a finite value > 0",
            ));
        }
        if !(8..=100_000).contains(&self.table_intervals) {
            return Err(bad(
                "table_intervals",
                self.table_intervals as f64,
                "8..=100000",
            ));
        }
        match &self.drop {
            Some(d) => d.validate()?,
            None => {
                let names = ["x0", "y0", "z0"];
                for (i, &x) in self.position.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(bad(names[i], x, "a finite value"));
                    }
                }
                let half = 0.5 * self.cavity_length;
                if self.position[0].abs() >= half {
                    return Err(bad(
                        "x0",
                        self.position[0],
                        &format!("|x0| < cavity_length/2 = {half}"),
                    ));
                }
                let names = ["vx0", "vy0", "vz0"];
                for (i, &v) in self.velocity.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(bad(names[i], v, "a finite value"));
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_takes_the_fewest_substeps_no_longer_than_the_bound() {
        // 1 µs at the default takes exactly the former 200 substeps (not 201 from
        // 1e-6 / 5e-9 = 200.00000000000003), the 2D preset exactly 30.
        assert_eq!(substeps_per_step(1e-6, DEFAULT_MAX_SUBSTEP), Some(200));
        assert_eq!(substeps_per_step(1e-6, TWO_D_MAX_SUBSTEP), Some(30));
        assert_eq!(substeps_per_step(10e-6, DEFAULT_MAX_SUBSTEP), Some(2000));
        assert_eq!(substeps_per_step(1e-3, DEFAULT_MAX_SUBSTEP), Some(200_000));
        // Every former `substeps` k maps back to itself through max_substep = 1 µs / k.
        for k in (1..=1_000_000u32)
            .step_by(997)
            .chain([7, 30, 200, 1_000_000])
        {
            assert_eq!(substeps_per_step(1e-6, 1e-6 / k as f64), Some(k), "k = {k}");
        }
        // Not a whole number: rounded up, so h ≤ max_substep.
        assert_eq!(substeps_per_step(1.001e-6, DEFAULT_MAX_SUBSTEP), Some(201));
        assert_eq!(substeps_per_step(1e-9, DEFAULT_MAX_SUBSTEP), Some(1));
        assert_eq!(substeps_per_step(100.0, DEFAULT_MAX_SUBSTEP), None);
    }

    #[test]
    fn the_substep_bound_is_validated() {
        for h in [0.0, -1e-9, f64::NAN, f64::INFINITY, 2e-6, 1e-13] {
            let p = PlantParameters {
                max_substep: h,
                ..PlantParameters::default()
            };
            assert_eq!(p.validate().unwrap_err().name, "max_substep", "{h}");
        }
        PlantParameters::default().two_d().validate().unwrap();
    }
}

//! The atom-cavity parameters of the paper (section II), as one validated value.
//!
//! Every rate is an angular frequency in rad/s (the paper quotes them as `/2π` in MHz).
//! The drive is not part of this value: it is the control input, passed to every
//! evaluation, and is validated on its own by [`validate_drive`].
//!
//! ## What a drive level counts
//! The physics core counts every drive as n = (ε/κ)², the photons the drive would hold in
//! the empty cavity *on resonance*. The paper gives its levels as "photons in the empty
//! cavity" (0.05 / 0.15 / 0.3 / 0.6), and Fig. 2's caption adds "on resonance"; but the
//! probe is detuned from the cavity by Δcp, so the same drive holds
//! n_probe = n · κ²/(κ² + Δcp²) photons in the empty cavity at the probe frequency
//! (0.0321 n at the paper's parameters). [`DriveReference`] says which of the two a level
//! a user gives counts; [`Parameters::resonant_drive`] converts it, once, where a level
//! enters (the plant's drive, the controller's levels, the CLI), and everything that
//! depends on the drive follows from the converted value.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;

/// Reduced Planck constant ħ \[J s\] (CODATA 2018, exact).
pub const HBAR: f64 = 1.054_571_817e-34;
/// Boltzmann constant k_B \[J/K\] (exact).
pub const K_B: f64 = 1.380_649e-23;
/// Atomic mass unit \[kg\] (CODATA 2018).
pub const AMU: f64 = 1.660_539_066_60e-27;
/// 2π × 1 MHz \[rad/s\]: the paper's unit for rates.
pub const TWO_PI_MHZ: f64 = 2.0 * PI * 1e6;

/// The largest Fock truncation accepted: the Liouvillian grows as N⁴.
pub const MAX_FOCK_STATES: usize = 24;
/// The smallest Fock truncation accepted (vacuum, one and two photons).
pub const MIN_FOCK_STATES: usize = 3;

/// What a drive level given by a user counts (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[cfg_attr(feature = "clap", value(rename_all = "snake_case"))]
pub enum DriveReference {
    /// Photons in the empty cavity driven on resonance, n = (ε/κ)².
    #[default]
    #[cfg_attr(
        feature = "clap",
        value(help = "photons in the empty cavity on resonance, n = (eps/kappa)^2")
    )]
    Resonance,
    /// Photons in the empty cavity driven at the probe frequency,
    /// n_probe = (ε/κ)² κ²/(κ² + Δcp²).
    #[cfg_attr(
        feature = "clap",
        value(
            help = "photons in the empty cavity at the probe frequency, (eps/kappa)^2 kappa^2/(kappa^2 + dcp^2)"
        )
    )]
    Probe,
}

impl DriveReference {
    /// The reference's name as the FMUs and the CLI spell it.
    pub fn name(self) -> &'static str {
        match self {
            DriveReference::Resonance => "resonance",
            DriveReference::Probe => "probe",
        }
    }
}

/// The physical parameters of the atom-cavity system.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    /// Peak atom-field coupling g0 (half the single-photon Rabi frequency) \[rad/s\].
    pub g0: f64,
    /// Cavity field decay rate κ (the energy decays at 2κ) \[rad/s\].
    pub kappa: f64,
    /// Atomic dipole decay rate γ (the population decays at 2γ) \[rad/s\].
    pub gamma: f64,
    /// Cavity detuning from the atom, ωc − ωa \[rad/s\].
    pub detuning_cavity: f64,
    /// Probe detuning from the atom, ωp − ωa \[rad/s\].
    pub detuning_probe: f64,
    /// Wavelength λ of the Cs D2 line (sets k = 2π/λ) \[m\].
    pub wavelength: f64,
    /// Cavity mode waist w0 \[m\].
    pub waist: f64,
    /// Atomic mass m \[kg\].
    pub mass: f64,
    /// Number of Fock states N (photon numbers 0..N−1), or `None` to choose N by a
    /// convergence check for each drive level (see [`crate::FockChoice`]).
    pub fock_states: Option<usize>,
    /// What the drive levels given to this system count ([`DriveReference`]). It
    /// changes no physics, only how a level is read: tables and maps are keyed by the
    /// converted drive ([`Parameters::resonant_drive`]).
    pub drive_reference: DriveReference,
}

impl Default for Parameters {
    /// The paper's values: (g0, κ, γ)/2π = (110, 14.2, 2.6) MHz, (ωc − ωa)/2π = −47 MHz,
    /// (ωp − ωa)/2π = −125 MHz, λ = 852.35 nm, w0 = 14 µm, m = 132.905 u.
    fn default() -> Self {
        Self {
            g0: 110.0 * TWO_PI_MHZ,
            kappa: 14.2 * TWO_PI_MHZ,
            gamma: 2.6 * TWO_PI_MHZ,
            detuning_cavity: -47.0 * TWO_PI_MHZ,
            detuning_probe: -125.0 * TWO_PI_MHZ,
            wavelength: 852.35e-9,
            waist: 14e-6,
            mass: 132.905 * AMU,
            fock_states: None,
            drive_reference: DriveReference::Resonance,
        }
    }
}

/// A parameter outside its allowed range: names the parameter, the value and the range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterError {
    /// The parameter's name, as in [`Parameters`] (and the FMUs' variables).
    pub name: &'static str,
    /// The offending value, as the user gave it.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: String,
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "parameter `{}` = {} is invalid: allowed {}",
            self.name, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParameterError {}

fn check(
    name: &'static str,
    value: f64,
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<(), ParameterError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(ParameterError {
            name,
            value,
            allowed: allowed.to_string(),
        })
    }
}

impl Parameters {
    /// Checks every parameter; the first one out of range is reported.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let positive = "a finite value > 0";
        check("g0", self.g0, |v| v > 0.0, positive)?;
        check("kappa", self.kappa, |v| v > 0.0, positive)?;
        check("gamma", self.gamma, |v| v > 0.0, positive)?;
        check(
            "detuning_cavity",
            self.detuning_cavity,
            |_| true,
            "any finite value",
        )?;
        check(
            "detuning_probe",
            self.detuning_probe,
            |_| true,
            "any finite value",
        )?;
        check("wavelength", self.wavelength, |v| v > 0.0, positive)?;
        check("waist", self.waist, |v| v > 0.0, positive)?;
        check("mass", self.mass, |v| v > 0.0, positive)?;
        if let Some(n) = self.fock_states {
            let allowed = format!("{MIN_FOCK_STATES}..={MAX_FOCK_STATES} (or automatic)");
            check(
                "fock_states",
                n as f64,
                |_| (MIN_FOCK_STATES..=MAX_FOCK_STATES).contains(&n),
                &allowed,
            )?;
        }
        Ok(())
    }

    /// Cavity-probe detuning Δcp = ωc − ωp \[rad/s\].
    pub fn delta_cp(&self) -> f64 {
        self.detuning_cavity - self.detuning_probe
    }

    /// Atom-probe detuning Δap = ωa − ωp \[rad/s\].
    pub fn delta_ap(&self) -> f64 {
        -self.detuning_probe
    }

    /// Wavenumber k = 2π/λ \[1/m\].
    pub fn wavenumber(&self) -> f64 {
        2.0 * PI / self.wavelength
    }

    /// Drive amplitude ε = κ √n for a drive of n photons in the empty cavity on resonance
    /// \[rad/s\].
    pub fn epsilon(&self, drive: f64) -> f64 {
        self.kappa * drive.sqrt()
    }

    /// Photons in the empty cavity at the probe frequency per photon on resonance:
    /// |⟨a⟩|² = ε²/(κ² + Δcp²) against (ε/κ)², so κ²/(κ² + Δcp²) (0.0321 at the paper's
    /// parameters).
    pub fn probe_fraction(&self) -> f64 {
        let (k, d) = (self.kappa, self.delta_cp());
        k * k / (k * k + d * d)
    }

    /// The drive n = (ε/κ)² \[photons in the empty cavity on resonance\] of a level
    /// `level` counted under [`Parameters::drive_reference`].
    pub fn resonant_drive(&self, level: f64) -> f64 {
        match self.drive_reference {
            DriveReference::Resonance => level,
            DriveReference::Probe => level / self.probe_fraction(),
        }
    }

    /// The level, counted under [`Parameters::drive_reference`], of a drive n = (ε/κ)²
    /// (the inverse of [`Parameters::resonant_drive`]).
    pub fn level_of(&self, resonant: f64) -> f64 {
        match self.drive_reference {
            DriveReference::Resonance => resonant,
            DriveReference::Probe => resonant * self.probe_fraction(),
        }
    }

    /// Checks a level counted under [`Parameters::drive_reference`] and returns its
    /// drive on resonance: the error names the level as given, and the range in the
    /// reference's own count.
    pub fn checked_resonant_drive(&self, level: f64) -> Result<f64, ParameterError> {
        let n = self.resonant_drive(level);
        if level.is_finite() && (0.0..=MAX_DRIVE).contains(&n) {
            return Ok(n);
        }
        let allowed = match self.drive_reference {
            DriveReference::Resonance => format!("0 <= drive <= {MAX_DRIVE} photons"),
            DriveReference::Probe => format!(
                "0 <= drive <= {:.6} photons at the probe frequency ({} photons on resonance, \
                 the converged range; drive_reference = probe counts n = (eps/kappa)^2 x {:.6})",
                self.level_of(MAX_DRIVE),
                MAX_DRIVE,
                self.probe_fraction()
            ),
        };
        Err(ParameterError {
            name: "drive",
            value: level,
            allowed,
        })
    }
}

/// Checks a drive level n (photons in the empty cavity on resonance).
pub fn validate_drive(drive: f64) -> Result<(), ParameterError> {
    check(
        "drive",
        drive,
        |v| (0.0..=MAX_DRIVE).contains(&v),
        &format!("0 <= drive <= {MAX_DRIVE} photons"),
    )
}

/// The largest drive accepted \[photons in the empty cavity on resonance\]: the paper's
/// exhi read at the probe frequency is 18.7 ([`DriveReference::Probe`]); beyond this the
/// truncated Fock space the steady state needs makes table builds slow.
pub const MAX_DRIVE: f64 = 20.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_paper() {
        let p = Parameters::default();
        p.validate().unwrap();
        assert!((p.delta_cp() / TWO_PI_MHZ - 78.0).abs() < 1e-12);
        assert!((p.delta_ap() / TWO_PI_MHZ - 125.0).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_the_parameter() {
        let p = Parameters {
            kappa: -1.0,
            ..Parameters::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "kappa");
        assert!(e.to_string().contains("kappa") && e.to_string().contains("-1"));
        let p = Parameters {
            waist: 0.0,
            ..Parameters::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "waist");
        let p = Parameters {
            g0: f64::NAN,
            ..Parameters::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "g0");
        let p = Parameters {
            fock_states: Some(2),
            ..Parameters::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "fock_states");
        assert_eq!(validate_drive(-0.1).unwrap_err().name, "drive");
        assert_eq!(validate_drive(f64::INFINITY).unwrap_err().name, "drive");
        validate_drive(0.0).unwrap();
    }
}

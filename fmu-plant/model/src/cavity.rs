//! The cavity-QED parameters both FMUs declare, with the same names, units, ranges and
//! start values: the plant uses them for its physics, the controller for its own copy of
//! the T → ρ lookup tables. Declared here once for any model that holds a
//! [`cavity_qed::Parameters`]: the seven physical ones and `drive_reference`, what the
//! model's drive levels count (so plant and controller read a level the same way when
//! both are given the same value).

use cavity_qed::params::DriveReference;
use cavity_qed::Parameters;
use fmi2_export::variables::{Bind, FmiEnum, Rows, Variable};

/// The `DriveReference` enumeration of the modelDescription.
pub const DRIVE_REFERENCE: FmiEnum<DriveReference> = FmiEnum {
    name: "DriveReference",
    description: "What a drive level counts: photons in the empty cavity on resonance, or at the probe frequency",
    items: &[
        (
            DriveReference::Resonance,
            "resonance",
            1,
            "Photons in the empty cavity driven on resonance, n = (epsilon/kappa)^2",
        ),
        (
            DriveReference::Probe,
            "probe",
            2,
            "Photons in the empty cavity driven at the probe frequency, n (kappa^2/(kappa^2 + dcp^2)) with dcp = wc - wp (0.0321 n at the paper's parameters)",
        ),
    ],
};

/// The value reference of `drive_reference`, the same in both FMUs.
pub const DRIVE_REFERENCE_VR: u32 = 59;

/// A model that holds the cavity parameters.
pub trait HasCavity {
    fn cavity(&self) -> &Parameters;
    fn cavity_mut(&mut self) -> &mut Parameters;
}

/// Binds a row to one field of the model's [`Parameters`].
macro_rules! cavity_field {
    ($f:ident) => {
        Bind {
            get: |m: &M| Ok(m.cavity().$f),
            set: |m: &mut M, x| m.cavity_mut().$f = x,
        }
    };
}

/// The seven physical rows, with value references `first`, `first + 1`, … in this order:
/// g0, kappa, gamma, detuning_cavity, detuning_probe, wavelength, waist; then
/// `drive_reference` at [`DRIVE_REFERENCE_VR`].
#[rustfmt::skip]
pub fn rows<M: HasCavity>(v: &Rows<M>, first: u32) -> Vec<Variable<M>> {
    vec![
        v.real(first, "g0", cavity_field!(g0)).parameter().unit("rad/s").min(0.0)
            .describe("Peak atom-field coupling g0 (half the single-photon Rabi frequency); paper: 2pi x 110 MHz"),
        v.real(first + 1, "kappa", cavity_field!(kappa)).parameter().unit("rad/s").min(0.0)
            .describe("Cavity field decay rate kappa (energy decays at 2 kappa); paper: 2pi x 14.2 MHz"),
        v.real(first + 2, "gamma", cavity_field!(gamma)).parameter().unit("rad/s").min(0.0)
            .describe("Atomic dipole decay rate gamma (population decays at 2 gamma); paper: 2pi x 2.6 MHz"),
        v.real(first + 3, "detuning_cavity", cavity_field!(detuning_cavity)).parameter().unit("rad/s")
            .describe("Cavity detuning from the atom, wc - wa; paper: 2pi x (-47) MHz"),
        v.real(first + 4, "detuning_probe", cavity_field!(detuning_probe)).parameter().unit("rad/s")
            .describe("Probe detuning from the atom, wp - wa; paper: 2pi x (-125) MHz"),
        v.real(first + 5, "wavelength", cavity_field!(wavelength)).parameter().unit("m").min(0.0)
            .describe("Wavelength lambda of the Cs D2 line (k = 2pi/lambda)"),
        v.real(first + 6, "waist", cavity_field!(waist)).parameter().unit("m").min(0.0)
            .describe("Cavity mode waist w0"),
        v.enumeration(DRIVE_REFERENCE_VR, "drive_reference", &DRIVE_REFERENCE, Bind {
            get: |m: &M| Ok(DRIVE_REFERENCE.to_fmi(m.cavity().drive_reference)),
            set: |m: &mut M, x| m.cavity_mut().drive_reference = DRIVE_REFERENCE.from_fmi(x),
        }).parameter()
            .describe("What every drive level of this model counts: resonance, photons in the empty cavity on resonance (n = (epsilon/kappa)^2); probe, photons in the empty cavity at the probe frequency (n_probe = 0.0321 n at the paper's parameters). Give plant and controller the same value"),
    ]
}

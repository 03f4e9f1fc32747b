//! The seven cavity-QED parameters both FMUs declare, with the same names, units, ranges
//! and start values: the plant uses them for its physics, the controller for its own copy
//! of the T → ρ lookup tables. Declared here once for any model that holds a
//! [`cavity_qed::Parameters`].

use cavity_qed::Parameters;
use fmi2_export::variables::{Bind, Rows, Variable};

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

/// The seven rows, with value references `first`, `first + 1`, … in this order: g0,
/// kappa, gamma, detuning_cavity, detuning_probe, wavelength, waist.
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
    ]
}

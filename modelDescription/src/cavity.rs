//! The cavity-QED parameters both FMUs declare, with the same names, units, ranges and
//! start values (the paper's, from `cavity_qed::Parameters::default()`): the plant uses
//! them for its physics, the controller for its own copy of the T → ρ lookup tables.

use crate::types::*;
use crate::VarEnum;
use cavity_qed::Parameters;

/// The `Var` variants an FMU uses for the shared cavity parameters.
#[derive(Clone, Copy, Debug)]
pub struct CavityVars<V> {
    pub g0: V,
    pub kappa: V,
    pub gamma: V,
    pub detuning_cavity: V,
    pub detuning_probe: V,
    pub wavelength: V,
    pub waist: V,
}

/// Units the cavity parameters use (add them to the table's `units`).
pub fn cavity_units() -> Vec<UnitDefinition> {
    vec![
        UnitDefinition::si(
            "rad/s",
            BaseUnit {
                s: -1,
                rad: 1,
                ..BaseUnit::one()
            },
        ),
        UnitDefinition::si(
            "m",
            BaseUnit {
                m: 1,
                ..BaseUnit::one()
            },
        ),
    ]
}

/// The seven shared cavity parameters as fixed parameters with the paper's start values.
pub fn cavity_parameters<V: VarEnum>(v: &CavityVars<V>) -> Vec<ScalarVariable> {
    let p = Parameters::default();
    let rate = |var: V, name: &str, start: f64, what: &str| {
        real(var, name)
            .parameter()
            .unit("rad/s")
            .range(Some(0.0), None)
            .start(start)
            .describe(what)
    };
    let detuning = |var: V, name: &str, start: f64, what: &str| {
        real(var, name)
            .parameter()
            .unit("rad/s")
            .start(start)
            .describe(what)
    };
    vec![
        rate(v.g0, "g0", p.g0, "Peak atom-field coupling g0 (half the single-photon Rabi frequency); paper: 2pi x 110 MHz"),
        rate(v.kappa, "kappa", p.kappa, "Cavity field decay rate kappa (energy decays at 2 kappa); paper: 2pi x 14.2 MHz"),
        rate(v.gamma, "gamma", p.gamma, "Atomic dipole decay rate gamma (population decays at 2 gamma); paper: 2pi x 2.6 MHz"),
        detuning(v.detuning_cavity, "detuning_cavity", p.detuning_cavity, "Cavity detuning from the atom, wc - wa; paper: 2pi x (-47) MHz"),
        detuning(v.detuning_probe, "detuning_probe", p.detuning_probe, "Probe detuning from the atom, wp - wa; paper: 2pi x (-125) MHz"),
        real(v.wavelength, "wavelength").parameter().unit("m").range(Some(0.0), None).start(p.wavelength)
            .describe("Wavelength lambda of the Cs D2 line (k = 2pi/lambda)"),
        real(v.waist, "waist").parameter().unit("m").range(Some(0.0), None).start(p.waist)
            .describe("Cavity mode waist w0"),
    ]
}

/// Reads the shared cavity parameters back from a model's values (`get` by variant).
pub fn cavity_from<V: Copy>(v: &CavityVars<V>, get: impl Fn(V) -> f64) -> Parameters {
    Parameters {
        g0: get(v.g0),
        kappa: get(v.kappa),
        gamma: get(v.gamma),
        detuning_cavity: get(v.detuning_cavity),
        detuning_probe: get(v.detuning_probe),
        wavelength: get(v.wavelength),
        waist: get(v.waist),
        ..Parameters::default()
    }
}

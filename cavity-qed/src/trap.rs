//! The trap an atom sees at an antinode for one drive level: the well depth, the
//! small-amplitude axial and radial trap frequencies, and where the transmission T(ρ)
//! peaks (the branch point of the controller's lookup, see the README).
//!
//! Near an antinode on the axis g ≈ g0 (1 − k²x²/2 − ρ²/w0²), and U(g) = ħ∫₀^g ⟨X⟩dg′ has
//! the slope U′(g0) = ħ⟨X⟩(g0) there, so the potential is harmonic with
//!
//! ```text
//! ω_axial² = −U′(g0) g0 k² / m,    ω_radial² = −2 U′(g0) g0 / (m w0²).
//! ```
//!
//! ⟨X⟩(g0) < 0 for the paper's red-detuned probe, so both are real: the atom is pulled
//! to high g.

use crate::geometry::Mode;
use crate::maps::antinode_map;
use crate::params::{Parameters, HBAR};
use crate::table::CoefficientTable;
use std::f64::consts::PI;

/// Samples of T(ρ) on \[0, 3 w0\] searched for the transmission peak (1.4 nm apart at
/// w0 = 14 µm).
const PEAK_SAMPLES: usize = 30001;

/// The trap at an antinode for one drive level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trap {
    /// The drive \[photons in the empty cavity on resonance\].
    pub drive: f64,
    /// The Fock truncation of the table.
    pub fock_states: usize,
    /// Well depth −U(g0) \[J\] (positive for a trap).
    pub depth: f64,
    /// Small-amplitude axial frequency ω_axial/2π at the antinode \[Hz\]; `None` where
    /// U′(g0) ≥ 0 (no trap at the antinode).
    pub axial_frequency: Option<f64>,
    /// Small-amplitude radial frequency ω_radial/2π on the axis \[Hz\]; `None` as above.
    pub radial_frequency: Option<f64>,
    /// Distance from the axis where T(ρ) at the antinode peaks \[m\].
    pub rho_peak: f64,
    /// The peak transmission |⟨a⟩|² \[photons\].
    pub transmission_peak: f64,
}

impl Trap {
    /// The trap of `table`'s drive level for the cavity `p` (the same parameters the table
    /// was built from) and the atomic mass `p.mass`.
    pub fn at_antinode(p: &Parameters, table: &CoefficientTable) -> Self {
        let mode = Mode::new(p);
        let c = table.at(p.g0);
        let slope = HBAR * c.x_mean; // U′(g0) [J s/rad]
        let frequency = |omega_sq: f64| (omega_sq >= 0.0).then(|| omega_sq.sqrt() / (2.0 * PI));
        let map = antinode_map(&mode, table, 3.0 * p.waist, PEAK_SAMPLES);
        let peak = map
            .iter()
            .max_by(|a, b| a.transmission.total_cmp(&b.transmission))
            .expect("an antinode map has samples");
        Trap {
            drive: table.drive(),
            fock_states: table.fock().fock_states,
            depth: -c.potential,
            axial_frequency: frequency(-slope * p.g0 * mode.k * mode.k / p.mass),
            radial_frequency: frequency(-2.0 * slope * p.g0 * mode.inv_waist_sq / p.mass),
            rho_peak: peak.rho,
            transmission_peak: peak.transmission,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::K_B;

    /// ω/2π from the curvature of U along a line through the antinode on the axis:
    /// U(s) ≈ U(0) + m ω² s²/2, by a central second difference.
    fn curvature_frequency(p: &Parameters, u: impl Fn(f64) -> f64, step: f64) -> f64 {
        let second = (u(step) - 2.0 * u(0.0) + u(-step)) / (step * step);
        (second / p.mass).sqrt() / (2.0 * PI)
    }

    #[test]
    fn the_harmonic_frequencies_are_the_curvature_of_the_tabulated_potential() {
        let p = Parameters::default();
        let table = CoefficientTable::new(&p, 0.3).unwrap();
        let trap = Trap::at_antinode(&p, &table);
        let mode = Mode::new(&p);
        let u_at = |r: [f64; 3]| table.potential_at(mode.coupling(r).0);
        // Steps small against λ/2π and w0, large against rounding of U.
        let axial = curvature_frequency(&p, |x| u_at([x, 0.0, 0.0]), 2e-9);
        let radial = curvature_frequency(&p, |y| u_at([0.0, y, 0.0]), 50e-9);
        let (fa, fr) = (
            trap.axial_frequency.unwrap(),
            trap.radial_frequency.unwrap(),
        );
        assert!((axial / fa - 1.0).abs() < 1e-3, "axial {axial} vs {fa}");
        assert!((radial / fr - 1.0).abs() < 1e-3, "radial {radial} vs {fr}");
        assert_eq!(trap.depth, -table.potential_at(p.g0));
        // The README's numbers at hi: 312 µK, 0.270 MHz, 3.70 kHz, peak at 0.37 w0.
        assert!(
            (trap.depth / K_B * 1e6 - 312.1).abs() < 0.1,
            "{}",
            trap.depth
        );
        assert!((fa / 1e6 - 0.270).abs() < 1e-3 && (fr / 1e3 - 3.70).abs() < 1e-2);
        assert!((trap.rho_peak / p.waist - 0.3727).abs() < 1e-3);
    }

    #[test]
    fn a_stronger_drive_gives_a_deeper_stiffer_trap() {
        let p = Parameters::default();
        let trap = |n| Trap::at_antinode(&p, &CoefficientTable::new(&p, n).unwrap());
        let (weak, strong) = (trap(0.05), trap(0.6));
        assert!(strong.depth > weak.depth && weak.depth > 0.0);
        assert!(strong.axial_frequency > weak.axial_frequency);
        assert!(strong.radial_frequency > weak.radial_frequency);
        assert!(strong.transmission_peak > weak.transmission_peak);
    }

    #[test]
    fn a_blue_detuned_probe_has_no_trap_at_the_antinode() {
        // The probe above both dressed states: ⟨X⟩ > 0, the atom is pushed to low g.
        let p = Parameters {
            detuning_probe: 300.0 * crate::TWO_PI_MHZ,
            detuning_cavity: 0.0,
            ..Parameters::default()
        };
        let trap = Trap::at_antinode(&p, &CoefficientTable::new(&p, 0.3).unwrap());
        assert!(trap.depth < 0.0, "depth {}", trap.depth);
        assert_eq!(trap.axial_frequency, None);
        assert_eq!(trap.radial_frequency, None);
    }
}

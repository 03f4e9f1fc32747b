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
//!
//! [`Trap::heating`] follows one radial oscillation at the antinode term by term, for the
//! comparison with the paper's "momentum diffusion gives a typical energy increase per
//! radial oscillation time of ΔE ~ 0.02 U0" (section VI). The oscillation runs along a
//! line through the axis (y, with z = 0 and zero angular momentum) between the turning
//! points ±A in the conservative potential U(y) = U(g(y)), g(y) = g0 exp(−y²/w0²), at the
//! speed v(y) = √(2 (U(A) − U(y))/m). Along it the mean powers \[J/s\] are
//!
//! ```text
//! dipole-force fluctuations   P_dip  = ħ² (∂y g)² D̃(g) / m
//! recoil (transverse plane)   P_rec  = ħ² k² γ ⟨σ†σ⟩(g) (Q_yy + Q_zz) / m,  Q_yy + Q_zz = 0.6
//! friction                    P_fric = −ħ (∂y g)² β̃(g) v²
//! ```
//!
//! (d⟨p²⟩/dt = 2D gives dE/dt = D/m), and each term's energy gain per full oscillation is
//! ΔE = ∮ P dt = 2 ∫₋A^A P dy/v. The substitution y = A sin θ makes dt = A cos θ dθ / v
//! finite at the turning points, and the integrand in θ is periodic and smooth but for
//! the table's cubic joints (continuous to the first derivative), so the midpoint rule in
//! θ converges fast (the tests double the nodes). The kinetic energy U(A) − U(y) is the
//! integral of the interpolated ⟨X⟩ over \[g(A), g(y)\], never a difference of two
//! potentials, which near a turning point would cancel to rounding.

use crate::geometry::Mode;
use crate::maps::antinode_map;
use crate::params::{Parameters, HBAR};
use crate::table::CoefficientTable;
use std::f64::consts::{FRAC_PI_2, PI};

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

/// Midpoint nodes on θ ∈ (0, π/2) for [`Trap::heating`] (y = A sin θ). The tests show
/// that doubling them changes every term by far less than 1e-9 relative.
const HEATING_NODES: usize = 2048;

/// Q_yy + Q_zz of the emission pattern Q = (3𝟙 + x̂x̂)/10 (x̂ the cavity axis): the share of
/// the recoil diffusion that heats the radial plane.
const TRANSVERSE_RECOIL_SHARE: f64 = 0.6;

/// The heating of one radial oscillation at the antinode, term by term (see the module
/// docs): the energy the mean powers deliver along the conservative orbit in one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heating {
    /// Turning point A of the oscillation \[m\].
    pub amplitude: f64,
    /// Period of the full oscillation P \[s\] (the ρ period is P/2).
    pub period: f64,
    /// Energy gained per period from the dipole-force fluctuations \[J\].
    pub dipole: f64,
    /// Energy gained per period from spontaneous-emission recoil \[J\].
    pub recoil: f64,
    /// Energy gained per period from friction \[J\] (negative where the friction damps).
    pub friction: f64,
}

impl Heating {
    /// The sum of the three terms \[J\].
    pub fn total(&self) -> f64 {
        self.dipole + self.recoil + self.friction
    }
}

impl Trap {
    /// The heating of a radial oscillation of turning point `amplitude` \[m\] at the
    /// antinode, for `table`'s drive level and the cavity `p` (the parameters the table
    /// was built from).
    ///
    /// # Panics
    /// If `amplitude` is not finite and > 0, or if the potential does not bind the
    /// oscillation: U(y) ≥ U(A) somewhere inside, as for a blue-detuned probe, or the
    /// mode has vanished to rounding near the turning point (A ≳ 19 w0).
    pub fn heating(p: &Parameters, table: &CoefficientTable, amplitude: f64) -> Heating {
        heating_with_nodes(p, table, amplitude, HEATING_NODES)
    }
}

/// [`Trap::heating`] with `nodes` midpoint nodes on θ ∈ (0, π/2).
fn heating_with_nodes(
    p: &Parameters,
    table: &CoefficientTable,
    amplitude: f64,
    nodes: usize,
) -> Heating {
    assert!(
        amplitude.is_finite() && amplitude > 0.0,
        "a radial oscillation needs a finite amplitude > 0 m, not {amplitude}"
    );
    let mode = Mode::new(p);
    let k = p.wavenumber();
    // ħ²k²γ (Q_yy + Q_zz) [kg² m²/s³]: times ⟨σ†σ⟩/m, the recoil power.
    let recoil_rate = HBAR * HBAR * k * k * p.gamma * TRANSVERSE_RECOIL_SHARE;
    let g_turn = mode.coupling_at_rho(amplitude);
    let step = FRAC_PI_2 / nodes as f64;
    let mut heating = Heating {
        amplitude,
        period: 0.0,
        dipole: 0.0,
        recoil: 0.0,
        friction: 0.0,
    };
    for j in 0..nodes {
        let (sin, cos) = ((j as f64 + 0.5) * step).sin_cos();
        let y = amplitude * sin;
        let g = mode.coupling_at_rho(y);
        // g(y) − g(A) = g(y) (1 − exp(−(A² − y²)/w0²)), A² − y² = A² cos²θ: without the
        // cancellation of the difference, which near the turning points would cost the
        // speed its accuracy (and more of it the more nodes there are).
        let rise = -g * (-(amplitude * cos).powi(2) * mode.inv_waist_sq).exp_m1();
        let kinetic = potential_drop(p, table, g_turn, rise); // m v²/2 [J]
        assert!(
            kinetic > 0.0,
            "no bound radial oscillation of amplitude {amplitude} m: U(y) >= U(A) at y = {y} m"
        );
        let v_sq = 2.0 * kinetic / p.mass;
        // dt = dy/v = A cos θ dθ / v, finite at the turning point where both vanish. The
        // potential is even in y and the orbit retraces itself, so one period crosses
        // (0, A) four times.
        let dt = 4.0 * amplitude * cos * step / v_sq.sqrt();
        let c = table.at(g);
        let dg_dy = -2.0 * y * g * mode.inv_waist_sq;
        let grad_sq = dg_dy * dg_dy;
        heating.period += dt;
        // Clamped as the integrator clamps them (interpolation can undershoot 0 near g = 0).
        heating.dipole += HBAR * HBAR * grad_sq * c.diffusion.max(0.0) / p.mass * dt;
        heating.recoil += recoil_rate * c.excited.max(0.0) / p.mass * dt;
        heating.friction -= HBAR * grad_sq * c.friction * v_sq * dt;
    }
    heating
}

/// U(g) − U(g + width) = −ħ ∫ ⟨X⟩ dg′ over \[g, g + width\] \[J\] (g, width ≥ 0 \[rad/s\]).
///
/// The integral of the interpolated ⟨X⟩, the force the integrator uses, so this is the
/// potential energy its conservative motion trades: split at the table's grid nodes,
/// 2-point Gauss–Legendre is exact on each cell's cubic. Summing widths rather than
/// differencing potentials keeps small drops (near a turning point) accurate.
fn potential_drop(p: &Parameters, table: &CoefficientTable, g: f64, width: f64) -> f64 {
    let cell = p.g0 / table.intervals() as f64;
    let first = (g / cell) as usize;
    let last = ((g + width) / cell) as usize;
    // Gauss points at the piece's centre ± half its width / √3.
    let offset = 0.5 / 3f64.sqrt();
    let (mut lo, mut left, mut sum) = (g, width, 0.0);
    for k in first..=last {
        let piece = if k == last {
            left
        } else {
            ((k + 1) as f64 * cell - lo).clamp(0.0, left)
        };
        let centre = lo + 0.5 * piece;
        let (a, b) = (centre - offset * piece, centre + offset * piece);
        sum += 0.5 * piece * (table.at(a).x_mean + table.at(b).x_mean);
        lo += piece;
        left -= piece;
    }
    -HBAR * sum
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

    /// The radial frequency ω_radial \[rad/s\] of `trap`.
    fn omega_radial(trap: &Trap) -> f64 {
        2.0 * PI * trap.radial_frequency.unwrap()
    }

    #[test]
    fn a_small_oscillation_is_the_harmonic_one() {
        // At A = 10⁻³ w0 the anharmonic corrections are O(A²/w0²) = 10⁻⁶ times factors
        // of up to ~10 (friction's, from the orbit's and β̃'s curvature together).
        let p = Parameters::default();
        let table = CoefficientTable::new(&p, 0.3).unwrap();
        let trap = Trap::at_antinode(&p, &table);
        let omega = omega_radial(&trap);
        let amplitude = 1e-3 * p.waist;
        let h = Trap::heating(&p, &table, amplitude);
        let harmonic = 2.0 * PI / omega;
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 5e-5;
        assert!(close(h.period, harmonic), "{} vs {harmonic}", h.period);
        // The approach is the anharmonic one, ∝ A²: ten times the amplitude, a hundred
        // times the deviation.
        let wider = Trap::heating(&p, &table, 10.0 * amplitude);
        let ratio = (wider.period / harmonic - 1.0) / (h.period / harmonic - 1.0);
        assert!((ratio - 100.0).abs() < 1.0, "ratio {ratio}");

        // Along y = A sin ωt: ⟨y²⟩ = A²/2, ⟨y² v²⟩ = A⁴ω²/8, (∂y g)² ≈ 4 g0² y²/w0⁴; each
        // term is its mean power times the period.
        let c = table.at(p.g0);
        let k = p.wavenumber();
        let recoil = HBAR * HBAR * k * k * p.gamma * c.excited * 0.6 / p.mass * h.period;
        let scale = 4.0 * p.g0 * p.g0 / p.waist.powi(4) * h.period;
        let dipole = HBAR * HBAR * scale * c.diffusion / p.mass * amplitude.powi(2) / 2.0;
        let friction = -HBAR * scale * c.friction * amplitude.powi(4) * omega * omega / 8.0;
        assert!(close(h.recoil, recoil), "{} vs {recoil}", h.recoil);
        assert!(close(h.dipole, dipole), "{} vs {dipole}", h.dipole);
        assert!(close(h.friction, friction), "{} vs {friction}", h.friction);
        assert_eq!(h.total(), h.dipole + h.recoil + h.friction);
        assert_eq!(h.amplitude, amplitude);
    }

    #[test]
    fn doubling_the_quadrature_nodes_changes_no_term() {
        let p = Parameters::default();
        let table = CoefficientTable::new(&p, 0.6).unwrap();
        for a in [1e-3, 0.25, 0.35, 1.0, 2.0] {
            let amplitude = a * p.waist;
            let h = heating_with_nodes(&p, &table, amplitude, HEATING_NODES);
            let twice = heating_with_nodes(&p, &table, amplitude, 2 * HEATING_NODES);
            assert_eq!(h, Trap::heating(&p, &table, amplitude));
            for (x, y) in [
                (h.period, twice.period),
                (h.dipole, twice.dipole),
                (h.recoil, twice.recoil),
                (h.friction, twice.friction),
            ] {
                assert!((x / y - 1.0).abs() < 1e-9, "A = {a} w0: {x} vs {y}");
            }
        }
    }

    #[test]
    fn friction_damps_where_beta_is_positive_at_the_axis() {
        // At the paper's probe β̃ changes sign between 0.85 and 0.9 g0, near where the
        // probe meets the lower dressed state, and β̃(g0) < 0: a small oscillation about
        // the axis is heated. A probe 15 MHz further to the red moves the sign change past
        // g0, and β̃(g0) > 0.
        let small = |p: &Parameters| {
            let table = CoefficientTable::new(p, 0.3).unwrap();
            let h = Trap::heating(p, &table, 0.05 * p.waist);
            (table.at(p.g0).friction, h)
        };
        let paper = Parameters::default();
        let redder = Parameters {
            detuning_probe: -140.0 * crate::TWO_PI_MHZ,
            ..paper
        };
        let (beta, h) = small(&paper);
        assert!(beta < 0.0 && h.friction > 0.0, "{beta} {h:?}");
        let (beta, h) = small(&redder);
        assert!(beta > 0.0 && h.friction < 0.0, "{beta} {h:?}");
        assert!(h.dipole > 0.0 && h.recoil > 0.0);
    }

    #[test]
    #[should_panic(expected = "finite amplitude > 0")]
    fn a_zero_amplitude_is_refused() {
        let p = Parameters::default();
        Trap::heating(&p, &CoefficientTable::new(&p, 0.3).unwrap(), 0.0);
    }

    #[test]
    #[should_panic(expected = "finite amplitude > 0")]
    fn a_nan_amplitude_is_refused() {
        let p = Parameters::default();
        Trap::heating(&p, &CoefficientTable::new(&p, 0.3).unwrap(), f64::NAN);
    }

    #[test]
    #[should_panic(expected = "no bound radial oscillation")]
    fn a_blue_detuned_probe_binds_no_oscillation() {
        let p = Parameters {
            detuning_probe: 300.0 * crate::TWO_PI_MHZ,
            detuning_cavity: 0.0,
            ..Parameters::default()
        };
        Trap::heating(&p, &CoefficientTable::new(&p, 0.3).unwrap(), 0.3 * p.waist);
    }
}

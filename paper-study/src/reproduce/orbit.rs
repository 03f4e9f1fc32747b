//! Radial orbits: the cycles of ρ(t) in a simulated trajectory, and the period the
//! potential predicts for a cycle (the paper's Fig. 3b, "calculated for motion in the
//! known anharmonic potential, with no free parameters").
//!
//! In the transverse plane at an antinode the atom moves in U(ρ) = U(g0 exp(−ρ²/w0²)).
//! A conservative orbit with turning points ρ1 < ρ2 has energy E and angular momentum L
//! fixed by them, E − U(ρi) = L²/(2mρi²), and the ρ period
//!
//! ```text
//! P = 2 ∫ρ1..ρ2 dρ / √(2(E − U(ρ))/m − L²/(m²ρ²)).
//! ```
//!
//! For L = 0 the orbit passes through the axis, ρ = |y|, and ρ repeats twice per y
//! oscillation: P = 2 ∫0..A dy / √(2(U(A) − U(y))/m) for the amplitude A = ρ2.

use cavity_qed::{CoefficientTable, Mode, Parameters};

/// U(ρ) at an antinode for one drive level.
#[derive(Debug)]
pub struct RadialPotential<'a> {
    table: &'a CoefficientTable,
    mode: Mode,
    mass: f64,
}

/// Points of the midpoint rule over the angle of the turning-point substitution.
const QUADRATURE_POINTS: usize = 4000;

impl<'a> RadialPotential<'a> {
    pub fn new(p: &Parameters, table: &'a CoefficientTable) -> Self {
        RadialPotential {
            table,
            mode: Mode::new(p),
            mass: p.mass,
        }
    }

    /// U(ρ) \[J\].
    pub fn at(&self, rho: f64) -> f64 {
        self.table.potential_at(self.mode.coupling_at_rho(rho))
    }

    /// The ρ period of the orbit with turning points `rho1` < `rho2` \[m\] → \[s\]
    /// (`None` when the turning points are not those of a bound orbit in U).
    pub fn period(&self, rho1: f64, rho2: f64) -> Option<f64> {
        if !(rho1 >= 0.0 && rho2 > rho1) {
            return None;
        }
        let m = self.mass;
        let (u1, u2) = (self.at(rho1), self.at(rho2));
        // L²/(2m) from the two turning-point conditions; 0 for an orbit through the axis.
        let l2_2m = if rho1 > 0.0 {
            (u2 - u1) / (1.0 / (rho1 * rho1) - 1.0 / (rho2 * rho2))
        } else {
            0.0
        };
        if l2_2m < 0.0 {
            return None;
        }
        let energy = u2 + l2_2m / (rho2 * rho2);
        // ρ = c − a cos φ: the integrand a sin φ / √f stays finite at both ends.
        let (c, a) = ((rho1 + rho2) / 2.0, (rho2 - rho1) / 2.0);
        let h = std::f64::consts::PI / QUADRATURE_POINTS as f64;
        let mut sum = 0.0;
        for i in 0..QUADRATURE_POINTS {
            let phi = (i as f64 + 0.5) * h;
            let rho = c - a * phi.cos();
            let centrifugal = if l2_2m > 0.0 {
                l2_2m / (rho * rho)
            } else {
                0.0
            };
            let f = 2.0 / m * (energy - self.at(rho) - centrifugal);
            if f <= 0.0 {
                return None;
            }
            sum += a * phi.sin() / f.sqrt();
        }
        // Through the axis (ρ1 = 0): ρ's period is the time from ρ2 to the axis and
        // back; otherwise from ρ1 to ρ2 and back.
        Some(2.0 * sum * h)
    }
}

/// One cycle of ρ(t): from a maximum of ρ to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// When it starts (the first maximum), from the trigger \[s\].
    pub start: f64,
    /// Maximum to maximum \[s\].
    pub period: f64,
    /// The larger of its two maxima \[m\].
    pub rho_max: f64,
    /// Its minimum \[m\].
    pub rho_min: f64,
}

impl Cycle {
    /// Peak to trough \[m\].
    pub fn amplitude(&self) -> f64 {
        self.rho_max - self.rho_min
    }
}

/// The cycles of `rho`, sampled every `dt` from the trigger: maxima and minima are
/// turning points of ρ by a hysteresis of `band` (a maximum counts once ρ has fallen
/// `band` below it), so diffusion's small wiggles do not split a cycle.
pub fn cycles(rho: &[f64], dt: f64, band: f64) -> Vec<Cycle> {
    let mut out = Vec::new();
    if rho.is_empty() {
        return out;
    }
    // Alternate: looking for a maximum (rising) or a minimum (falling).
    let mut rising = true;
    let (mut extreme, mut at) = (rho[0], 0usize);
    let mut last_max: Option<(usize, f64)> = None;
    let mut min_since = f64::INFINITY;
    for (i, &r) in rho.iter().enumerate() {
        if rising {
            if r > extreme {
                (extreme, at) = (r, i);
            } else if r < extreme - band {
                // A maximum at `at`.
                if let Some((i0, r0)) = last_max {
                    out.push(Cycle {
                        start: i0 as f64 * dt,
                        period: (at - i0) as f64 * dt,
                        rho_max: r0.max(extreme),
                        rho_min: min_since,
                    });
                }
                last_max = Some((at, extreme));
                rising = false;
                (extreme, at) = (r, i);
            }
        } else if r < extreme {
            (extreme, at) = (r, i);
        } else if r > extreme + band {
            min_since = extreme;
            rising = true;
            (extreme, at) = (r, i);
        }
    }
    // The first cycle's minimum is only known once a minimum has been passed after the
    // first maximum: `min_since` is set before any cycle is pushed, since a cycle needs
    // a minimum between its maxima.
    out.retain(|c| c.rho_min.is_finite());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycles_of_a_noisy_oscillation() {
        let dt = 1e-6;
        let period = 117e-6;
        let rho: Vec<f64> = (0..2000)
            .map(|i| {
                let t = i as f64 * dt;
                // A 2 µm oscillation about 5 µm with a 20 nm wiggle at 300 kHz.
                5e-6 + 2e-6 * (2.0 * std::f64::consts::PI * t / period).cos()
                    + 20e-9 * (2.0 * std::f64::consts::PI * 3e5 * t).sin()
            })
            .collect();
        let c = cycles(&rho, dt, 100e-9);
        // 2000 µs / 117 µs = 17.1 maxima: 16 whole cycles after the first maximum (t = 0
        // is a maximum but the scan needs to see ρ fall below it).
        assert!((15..=17).contains(&c.len()), "{}", c.len());
        for x in &c {
            assert!((x.period - period).abs() <= 3e-6, "{x:?}");
            assert!((x.amplitude() - 4e-6).abs() < 0.1e-6, "{x:?}");
        }
    }

    #[test]
    fn small_orbits_have_the_harmonic_period() {
        let p = Parameters::default();
        let table = CoefficientTable::new(&p, 0.3).unwrap();
        let u = RadialPotential::new(&p, &table);
        let trap = cavity_qed::Trap::at_antinode(&p, &table);
        let f = trap.radial_frequency.unwrap();
        // Through the axis, small A: ρ's period is half the harmonic y period.
        let p_axis = u.period(0.0, 0.2e-6).unwrap();
        assert!(
            (p_axis * f * 2.0 - 1.0).abs() < 2e-3,
            "{p_axis} vs {}",
            0.5 / f
        );
        // A near-circular orbit: the epicyclic period, shorter than the harmonic one in
        // a potential that softens outwards... and the period grows with amplitude
        // through the axis (the well is anharmonic, softer at large ρ).
        let p_big = u.period(0.0, 10e-6).unwrap();
        assert!(p_big > 1.2 * p_axis, "{p_big} vs {p_axis}");
        assert!(u.period(5e-6, 4e-6).is_none());
        let ring = u.period(5e-6, 5.05e-6).unwrap();
        assert!(ring > 0.0 && ring.is_finite());
    }
}

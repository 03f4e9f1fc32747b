//! The antinode maps the controller and the figures use: transmission T(ρ) = |⟨a⟩|² and
//! effective potential U(ρ) at x = 0 as functions of the distance ρ from the cavity axis
//! (the paper's Fig. 2b).

use crate::geometry::Mode;
use crate::table::CoefficientTable;

/// One sample of the antinode maps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AntinodeSample {
    /// Distance from the cavity axis ρ \[m\].
    pub rho: f64,
    /// Mean-field transmission |⟨a⟩|² \[photons\].
    pub transmission: f64,
    /// Effective potential U \[J\] (zero far from the mode).
    pub potential: f64,
}

/// T(ρ) and U(ρ) at `count` evenly spaced ρ in \[0, rho_max\] \[m\].
pub fn antinode_map(
    mode: &Mode,
    table: &CoefficientTable,
    rho_max: f64,
    count: usize,
) -> Vec<AntinodeSample> {
    assert!(count >= 2, "an antinode map needs at least two samples");
    (0..count)
        .map(|i| {
            let rho = rho_max * i as f64 / (count - 1) as f64;
            let g = mode.coupling_at_rho(rho);
            AntinodeSample {
                rho,
                transmission: table.transmission_at(g),
                potential: table.potential_at(g),
            }
        })
        .collect()
}

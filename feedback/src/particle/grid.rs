//! The model's tables resampled for the particle filter: half a cache line per cell on a
//! grid uniform in s = ρ², so the hot loop needs no square root and one memory access per
//! particle for everything it looks up. The cells are `f32`, as the cloud is (the error
//! budget in [`super`]'s documentation).

use crate::estimator::{interp, LevelModel, RadialEkf, RadialModel};
use crate::params::Level;
use std::sync::{Arc, Mutex};

/// Grid points in s = ρ² per table.
pub(super) const GRID: usize = 4096;

/// The last cell's index as a float: s beyond the grid is clamped to it.
const LAST: f32 = (GRID - 1) as f32;

/// One grid cell: a(ρ)/ρ \[1/µs²\] (a′(0) on the axis), √T \[√photons\], and the square
/// roots of the radial and tangential velocity-diffusion rates \[µm/µs^{3/2}\] (what a
/// kick multiplies, so the kick takes no square root per particle), each value followed
/// by its increment to the next cell: 32 bytes hold all a particle needs.
pub(super) type Cell = [f32; 8];

/// One level's tables on a grid uniform in s = ρ² ∈ [0, ρ_max²] (µm and µs units); s
/// beyond the grid is clamped to its last cell.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelGrid {
    /// 1 / (grid step in s) \[1/µm²\].
    inv_ds: f32,
    /// The largest √T on the grid.
    pub(super) sqrt_t_max: f32,
    cells: Box<[Cell; GRID]>,
}

impl LevelGrid {
    /// The tables of `m` resampled on a grid uniform in ρ².
    pub fn new(m: &LevelModel) -> Self {
        let s_max = m.rho_max() * m.rho_max();
        let ds = s_max / (GRID - 1) as f64;
        // The EKF's interpolation of the same tables, a(ρ)/ρ with its rule on the axis.
        let value = |j: usize| {
            let rho = (j.min(GRID - 1) as f64 * ds).sqrt();
            let on_rho = |y: &[f64]| interp(y, rho / m.step).0;
            [
                RadialEkf::accel(m, rho).1,
                on_rho(&m.transmission).max(0.0).sqrt(),
                on_rho(&m.radial_diffusion).max(0.0).sqrt(),
                on_rho(&m.tangential_diffusion).max(0.0).sqrt(),
            ]
        };
        // Each node once (a cell holds its node and the increment to the next).
        let nodes: Vec<[f64; 4]> = (0..=GRID).map(value).collect();
        let cells: Vec<Cell> = (0..GRID)
            .map(|j| {
                let (v, next) = (nodes[j], nodes[j + 1]);
                // Each value and increment computed in f64, then rounded once.
                std::array::from_fn(|q| {
                    (if q % 2 == 0 {
                        v[q / 2]
                    } else {
                        next[q / 2] - v[q / 2]
                    }) as f32
                })
            })
            .collect();
        LevelGrid {
            inv_ds: (1.0 / ds) as f32,
            sqrt_t_max: cells.iter().fold(0.0, |a, c| a.max(c[2])),
            cells: cells.try_into().expect("GRID cells"),
        }
    }

    /// The largest T on the grid \[photons\].
    pub fn transmission_max(&self) -> f64 {
        f64::from(self.sqrt_t_max) * f64::from(self.sqrt_t_max)
    }

    /// The cell of s = ρ² \[µm²\] and the fraction of the way to the next. Without a
    /// branch, so that loops over particles vectorise: s beyond the grid is clamped to
    /// the last cell with fraction 0 (its increments are 0 anyway).
    #[inline(always)]
    pub(super) fn at(&self, s: f32) -> (&Cell, f32) {
        let (i, f) = self.locate(s);
        (self.cell(i), f)
    }

    /// The index of the cell of s = ρ² \[µm²\] and the fraction, as [`LevelGrid::at`]:
    /// the arithmetic half of a lookup, which vectorises apart from the memory half.
    #[inline(always)]
    pub(super) fn locate(&self, s: f32) -> (u32, f32) {
        split((s * self.inv_ds).clamp(0.0, LAST))
    }

    /// Every cell, in order.
    pub(super) fn cells(&self) -> &[Cell] {
        &self.cells[..]
    }

    /// Cell `i` (taken modulo the grid, which [`LevelGrid::locate`]'s indices are
    /// inside: a mask, not a bounds check).
    #[inline(always)]
    pub(super) fn cell(&self, i: u32) -> &Cell {
        const { assert!(GRID.is_power_of_two()) };
        &self.cells[i as usize & (GRID - 1)]
    }
}

/// ⌊u⌋ as an index and u − ⌊u⌋, for 0 ≤ u < 2²³ (not NaN): exactly `u as u32`, but by
/// bit operations on u + 2²³ (which rounds u to the nearest integer) and one select, all
/// of which vectorise; the saturating float-to-integer conversion is done lane by lane.
#[inline(always)]
pub(super) fn split(u: f32) -> (u32, f32) {
    const SHIFT: f32 = 8_388_608.0; // 2²³
    let shifted = u + SHIFT;
    let nearest = shifted - SHIFT;
    let (floor, bits) = if nearest > u {
        (nearest - 1.0, shifted.to_bits() - 1)
    } else {
        (nearest, shifted.to_bits())
    };
    (bits.wrapping_sub(SHIFT.to_bits()), u - floor)
}

/// Models whose grids [`Grids::shared`] keeps (≈ 0.5 MB each).
const SHARED: usize = 4;

/// The grids of every level of a [`RadialModel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grids {
    levels: [Option<LevelGrid>; 4],
}

impl Grids {
    /// The grids of `model`'s levels.
    pub fn new(model: &RadialModel) -> Self {
        Grids {
            levels: std::array::from_fn(|i| model.levels[i].as_ref().map(LevelGrid::new)),
        }
    }

    /// The grids of `model`, built once per model in a process and shared: an ensemble
    /// builds a controller per drop, and the grids take ≈ 1.5 ms to build against the
    /// model's ≈ 0.1 ms. The last four models are kept.
    pub fn shared(model: &RadialModel) -> Arc<Grids> {
        static CACHE: Mutex<Vec<(RadialModel, Arc<Grids>)>> = Mutex::new(Vec::new());
        // A panic while building leaves the cache as it was: usable.
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, g)) = cache.iter().find(|(m, _)| m == model) {
            return Arc::clone(g);
        }
        let g = Arc::new(Grids::new(model));
        if cache.len() == SHARED {
            cache.remove(0);
        }
        cache.push((model.clone(), Arc::clone(&g)));
        g
    }

    /// `level`'s grid.
    pub fn get(&self, level: Level) -> Option<&LevelGrid> {
        self.levels[level.index()].as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn split_is_the_truncating_conversion() {
        let mut u = 0.0f32;
        while u < 9000.0 {
            for v in [u, u.next_up(), (u + 1.0).next_down()] {
                let (i, f) = split(v);
                assert_eq!((i, f), (v as u32, v - (v as u32) as f32), "{v:e}");
            }
            u += 0.371;
        }
        for v in [
            0.0,
            0.5,
            1.0,
            4095.0,
            4_095.999_5,
            8192.5,
            8_388_607.0,
            8_388_607.5,
        ] {
            assert_eq!(split(v), (v as u32, v - (v as u32) as f32), "{v}");
        }
    }
}

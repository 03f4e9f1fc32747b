//! The lookup table T → ρ_est (paper section IV: "put through a lookup table with linear
//! interpolation to obtain ρ_est(t)"), one per drive level, built from the steady-state
//! transmission map T(ρ) at an antinode that the physics crate supplies.
//!
//! # Which branch is inverted
//!
//! T(ρ) is not monotonic: going out from the axis, g = g0 exp(−ρ²/w0²) falls, and the probe
//! (red of both atom and cavity) comes into resonance with the lower dressed state at
//! g ≈ 0.9 g0, i.e. at ρ_peak = w0 √ln(1/0.9) ≈ 0.32 w0, where T peaks; beyond, T falls to
//! the empty-cavity level. Every T below the peak has two preimages. The table inverts the
//! **outer branch ρ ≥ ρ_peak**, where T decreases monotonically, because:
//! - it covers nearly the whole mode cross-section (π ρ_peak² is ≈ 10 % of the area out to
//!   w0), hence nearly all the time a trapped atom spends, and all the oscillation the
//!   feedback acts on;
//! - what the feedback needs is the side of the mode, where T is steep in ρ (the paper's
//!   ≈ 20 nm/√Hz sensitivity is "on the side of the mode") — near the peak dT/dρ → 0 and
//!   the inverse is ill-conditioned on either branch anyway.
//!
//! Inside ρ_peak the estimate therefore saturates at ρ_peak: an atom crossing the axis
//! reads as touching ρ_peak and turning back, which keeps ρ_est continuous (no jump between
//! branches that the slope filter would turn into a huge spurious ρ̇).
//!
//! # Clamping
//!
//! A filtered transmission above the peak value T(ρ_peak) (noise, or an atom brighter than
//! the map) returns ρ_peak; one below the table's smallest value T(ρ_max) — including a
//! negative one, which heterodyne shot noise makes perfectly legal at low signal — returns
//! ρ_max. Either is reported as a [`Clamp`], counted in the controller's outputs.

use crate::error::Error;
use std::sync::Arc;

/// Whether a lookup had to clamp the transmission to the table's range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Clamp {
    /// T was within [T(ρ_max), T(ρ_peak)]: interpolated.
    None,
    /// T > T(ρ_peak): ρ_est = ρ_peak.
    AbovePeak,
    /// T < T(ρ_max) (possibly negative): ρ_est = ρ_max.
    BelowRange,
}

/// A sampled transmission map T(ρ) of one drive level and its inverse on the outer branch.
#[derive(Debug, Clone, PartialEq)]
pub struct TransmissionMap {
    /// Radial positions ρ_i \[m\], strictly increasing from 0.
    rho: Vec<f64>,
    /// Transmissions T_i = T(ρ_i) \[photons\].
    t: Vec<f64>,
    /// Index of the (first) maximum of T: the outer branch is `peak..`.
    peak: usize,
    /// Search accelerator (derived, not part of the table's identity): for a uniform grid
    /// of B + 1 transmissions T_b = T(ρ_max) + b h across the branch, `edges[b]` is the
    /// number of branch samples with T ≥ T_b. A lookup bins T in O(1) and binary-searches
    /// only the few samples between two edges, so its cost does not grow with the table.
    edges: Vec<u32>,
    /// Bin width h \[photons\].
    bin: f64,
}

impl TransmissionMap {
    /// Builds the table from samples (ρ \[m\], T \[photons\]) sorted by ρ, starting at ρ = 0.
    ///
    /// Requirements, each reported as [`Error::InvalidTable`] naming the sample: at least 2
    /// samples, all finite, T ≥ 0, ρ strictly increasing from exactly 0, and T strictly
    /// decreasing from its maximum to the last sample (the inverted branch; at least 2
    /// samples on it).
    pub fn from_samples(samples: &[(f64, f64)]) -> Result<Self, Error> {
        let bad = |reason: String| Error::InvalidTable {
            level: None,
            reason,
        };
        if samples.len() < 2 {
            return Err(bad(format!("{} samples, need at least 2", samples.len())));
        }
        for (i, &(rho, t)) in samples.iter().enumerate() {
            if !rho.is_finite() || !t.is_finite() || t < 0.0 {
                return Err(bad(format!(
                    "sample {i} (rho = {rho:e} m, T = {t:e}) must be finite with T >= 0"
                )));
            }
        }
        if samples[0].0 != 0.0 {
            return Err(bad(format!(
                "first sample at rho = {:e} m, must start at 0",
                samples[0].0
            )));
        }
        for i in 1..samples.len() {
            if samples[i].0 <= samples[i - 1].0 {
                return Err(bad(format!(
                    "rho not strictly increasing at sample {i} ({:e} m after {:e} m)",
                    samples[i].0,
                    samples[i - 1].0
                )));
            }
        }
        let mut peak = 0;
        for (i, s) in samples.iter().enumerate() {
            if s.1 > samples[peak].1 {
                peak = i;
            }
        }
        if samples.len() - peak < 2 {
            return Err(bad(format!(
                "T peaks at the last sample (rho = {:e} m): no outer branch to invert",
                samples[peak].0
            )));
        }
        for i in peak + 1..samples.len() {
            if samples[i].1 >= samples[i - 1].1 {
                return Err(bad(format!(
                    "T not strictly decreasing beyond the peak at sample {i} \
                     (rho = {:e} m: T = {:e} after {:e})",
                    samples[i].0,
                    samples[i].1,
                    samples[i - 1].1
                )));
            }
        }
        let t: Vec<f64> = samples.iter().map(|s| s.1).collect();
        let branch = &t[peak..];
        let buckets = branch.len();
        let (t_min, t_peak) = (branch[buckets - 1], branch[0]);
        let bin = (t_peak - t_min) / buckets as f64;
        let edges = (0..=buckets)
            .map(|b| branch.partition_point(|&x| x >= t_min + b as f64 * bin) as u32)
            .collect();
        Ok(TransmissionMap {
            rho: samples.iter().map(|s| s.0).collect(),
            t,
            peak,
            edges,
            bin,
        })
    }

    /// Builds the table by sampling `t_of_rho` at `n` ≥ 2 equally spaced ρ in [0, rho_max]
    /// (for tests and quick models, e.g. a Gaussian model map).
    pub fn from_fn(t_of_rho: impl Fn(f64) -> f64, rho_max: f64, n: usize) -> Result<Self, Error> {
        if !(rho_max.is_finite() && rho_max > 0.0) || n < 2 {
            return Err(Error::InvalidTable {
                level: None,
                reason: format!("need rho_max > 0 and n >= 2, got rho_max = {rho_max:e}, n = {n}"),
            });
        }
        let samples: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let rho = rho_max * i as f64 / (n - 1) as f64;
                (rho, t_of_rho(rho))
            })
            .collect();
        TransmissionMap::from_samples(&samples)
    }

    /// The samples (ρ \[m\], T \[photons\]) the table was built from.
    pub fn samples(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.rho.iter().copied().zip(self.t.iter().copied())
    }

    /// ρ_peak \[m\]: where T is largest, the inner end of the inverted branch.
    pub fn rho_peak(&self) -> f64 {
        self.rho[self.peak]
    }

    /// ρ_max \[m\]: the last sample, the outer end of the inverted branch.
    pub fn rho_max(&self) -> f64 {
        self.rho[self.rho.len() - 1]
    }

    /// T(ρ_peak) \[photons\], the largest transmission the table inverts.
    pub fn t_peak(&self) -> f64 {
        self.t[self.peak]
    }

    /// T(ρ_max) \[photons\], the smallest transmission the table inverts.
    pub fn t_min(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// The forward map on the outer branch, linearly interpolated in ρ: the exact inverse
    /// of [`TransmissionMap::rho_of`] (up to rounding), for tests and synthetic plants.
    /// ρ is clamped to [ρ_peak, ρ_max].
    pub fn t_of(&self, rho: f64) -> f64 {
        let r = &self.rho[self.peak..];
        let t = &self.t[self.peak..];
        if rho <= r[0] {
            return t[0];
        }
        if rho >= r[r.len() - 1] {
            return t[t.len() - 1];
        }
        // First index with r[i] > rho, so r[i-1] <= rho < r[i].
        let i = r.partition_point(|&x| x <= rho);
        t[i - 1] + (rho - r[i - 1]) * (t[i] - t[i - 1]) / (r[i] - r[i - 1])
    }

    /// ρ_est \[m\] for a (filtered) transmission `t` \[photons\], by linear interpolation on the
    /// outer branch, clamped to [ρ_peak, ρ_max] as described in the module docs.
    #[inline]
    pub fn rho_of(&self, t: f64) -> (f64, Clamp) {
        let r = &self.rho[self.peak..];
        let tt = &self.t[self.peak..];
        let last = tt.len() - 1;
        if t > tt[0] {
            return (r[0], Clamp::AbovePeak);
        }
        if t < tt[last] {
            return (r[last], Clamp::BelowRange);
        }
        // T decreases along the branch: the first index with tt[i] < t, so that
        // tt[i-1] >= t > tt[i]; t == tt[last] gives i = last + 1, handled as the end point.
        // The bin of t, widened by one on each side against rounding in the binning, brackets
        // the answer: all samples before edges[b+2] are ≥ t, all from edges[b-1] on are < t.
        let buckets = self.edges.len() - 1;
        let b = (((t - tt[last]) / self.bin) as usize).min(buckets - 1);
        let from = self.edges[(b + 2).min(buckets)] as usize;
        let to = self.edges[b.saturating_sub(1)] as usize;
        let i = from + tt[from..to].partition_point(|&x| x >= t);
        if i > last {
            return (r[last], Clamp::None);
        }
        let rho = r[i - 1] + (t - tt[i - 1]) * (r[i] - r[i - 1]) / (tt[i] - tt[i - 1]);
        (rho, Clamp::None)
    }
}

/// The per-level tables: one [`TransmissionMap`] for each drive level that can be in force.
/// The maps are immutable and held through `Arc`, so controllers (and their clones) can
/// share one map: see [`crate::cavity::level_tables`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LevelTables {
    maps: [Option<Arc<TransmissionMap>>; 4],
}

impl LevelTables {
    /// No tables yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the table of `level` from samples (ρ \[m\], T \[photons\]) sorted by ρ from 0.
    pub fn insert_samples(
        &mut self,
        level: crate::Level,
        samples: &[(f64, f64)],
    ) -> Result<&mut Self, Error> {
        let map = TransmissionMap::from_samples(samples).map_err(|e| with_level(e, level))?;
        self.insert(level, map);
        Ok(self)
    }

    /// Sets the table of `level` by sampling `t_of_rho` at `n` points in [0, rho_max].
    pub fn insert_fn(
        &mut self,
        level: crate::Level,
        t_of_rho: impl Fn(f64) -> f64,
        rho_max: f64,
        n: usize,
    ) -> Result<&mut Self, Error> {
        let map =
            TransmissionMap::from_fn(t_of_rho, rho_max, n).map_err(|e| with_level(e, level))?;
        self.insert(level, map);
        Ok(self)
    }

    /// Sets the table of `level`.
    pub fn insert(&mut self, level: crate::Level, map: TransmissionMap) -> &mut Self {
        self.insert_shared(level, Arc::new(map))
    }

    /// Sets the table of `level` to a map shared with other tables.
    pub fn insert_shared(&mut self, level: crate::Level, map: Arc<TransmissionMap>) -> &mut Self {
        self.maps[level.index()] = Some(map);
        self
    }

    /// The table of `level`, if given.
    pub fn get(&self, level: crate::Level) -> Option<&TransmissionMap> {
        self.maps[level.index()].as_deref()
    }
}

pub(crate) fn with_level(e: Error, level: crate::Level) -> Error {
    match e {
        Error::InvalidTable { reason, .. } => Error::InvalidTable {
            level: Some(level),
            reason,
        },
        other => other,
    }
}

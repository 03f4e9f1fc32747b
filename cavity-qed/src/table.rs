//! Coefficient tables over the coupling g ∈ \[0, g0\] for one drive level, interpolated by
//! piecewise cubic Hermite polynomials on a uniform grid (O(1) lookup).
//!
//! The nodal derivatives of ⟨X⟩, |⟨a⟩|², ⟨a†a⟩ and ⟨σ†σ⟩ are exact (from ∂gρ_ss), so their
//! interpolation error is O(h⁴) with a small constant. D̃ and β̃ have no cheap exact
//! derivative; theirs come from fourth-order central differences of the nodal values,
//! which keeps the error O(h⁴). U(g) = ħ∫⟨X⟩dg is integrated exactly from ⟨X⟩'s cubic, and
//! interpolated with its exact derivative ħ⟨X⟩. Parity extends every table to g < 0: ⟨X⟩
//! is odd in g, everything else even. The grid runs two intervals past g0 so that the
//! central differences need no one-sided stencil where it matters.

use crate::fock::{choose_fock, FockChoice};
use crate::liouvillian::Rates;
use crate::params::{validate_drive, ParameterError, Parameters, HBAR};
use crate::steady::{Solver, SteadyState};
use num_complex::Complex64 as C64;
use rayon::prelude::*;

/// Default number of grid intervals on \[0, g0\]; see the README for the measured
/// interpolation error at this resolution.
pub const DEFAULT_INTERVALS: usize = 300;

/// Number of tabulated quantities.
pub(crate) const NQ: usize = 9;
/// Lanes per power of t in the coefficient layout (NQ padded to whole SIMD vectors, so
/// the cubics run on vectors of quantities at once).
pub(crate) const LANES: usize = 10;
/// The coefficients of one interval: four powers of t, [`LANES`] quantities each.
pub(crate) type Interval = [f64; 4 * LANES];
/// Extra intervals beyond g0.
const PAST_END: usize = 2;

/// The coefficients at one coupling, as interpolated from a table.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coefficients {
    /// ⟨X⟩ (odd in g).
    pub x_mean: f64,
    /// Diffusion coefficient D̃ \[s\].
    pub diffusion: f64,
    /// Friction coefficient β̃ \[s²\].
    pub friction: f64,
    /// Excited-state population ⟨σ†σ⟩.
    pub excited: f64,
    /// Field amplitude ⟨a⟩ (even in g) \[√photons\].
    pub a: C64,
    /// Mean-field transmission |⟨a⟩|² \[photons\].
    pub abs_a_sq: f64,
    /// Intracavity photon number ⟨a†a⟩.
    pub photons: f64,
    /// Effective potential U(g) = ħ∫₀^g ⟨X⟩ dg′ \[J\].
    pub potential: f64,
}

impl Coefficients {
    /// The coefficients from the tabulated quantities in table order (⟨X⟩, D̃, β̃, ⟨σ†σ⟩,
    /// Re⟨a⟩, Im⟨a⟩, |⟨a⟩|², ⟨a†a⟩, U) at |g|; ⟨X⟩ is odd in g, so it takes g's sign.
    #[inline]
    pub(crate) fn from_values(v: &[f64; NQ], g: f64) -> Coefficients {
        let sign = if g < 0.0 { -1.0 } else { 1.0 };
        Coefficients {
            x_mean: sign * v[0],
            diffusion: v[1],
            friction: v[2],
            excited: v[3],
            a: C64::new(v[4], v[5]),
            abs_a_sq: v[6],
            photons: v[7],
            potential: v[8],
        }
    }
}

/// Tables of every coefficient over g for one drive level.
#[derive(Clone, Debug)]
pub struct CoefficientTable {
    drive: f64,
    intervals: usize,
    /// Grid intervals per unit of g \[s/rad\].
    per_g: f64,
    fock: FockChoice,
    /// Per interval: the four polynomial coefficients (in t ∈ \[0, 1\]) of each quantity,
    /// power-major: `\[power * LANES + quantity\]`, quantities in the order x_mean,
    /// diffusion, friction, excited, Re⟨a⟩, Im⟨a⟩, abs_a_sq, photons, potential.
    coef: Vec<Interval>,
}

fn hermite(f0: f64, d0: f64, f1: f64, d1: f64, h: f64) -> [f64; 4] {
    [
        f0,
        h * d0,
        3.0 * (f1 - f0) - h * (2.0 * d0 + d1),
        2.0 * (f0 - f1) + h * (d0 + d1),
    ]
}

/// Steady states at g = k·h, k = 0..count, solved on rayon's pool (one solver per worker
/// task). Each node is an independent solve, so the result does not depend on the number
/// of threads or on how the nodes are split among them.
///
/// Called from inside a rayon worker (an ensemble whose drops meet a drive level first),
/// the nodes are solved on that thread alone: the table is built under the cache's
/// per-key lock, and a worker waiting for its own parallel loop may steal a task that
/// asks the cache for the same table, which would wait for itself.
fn nodes(p: &Parameters, drive: f64, fock: usize, h: f64, count: usize) -> Vec<SteadyState> {
    let solve = |solver: &mut Solver, k: usize| {
        solver
            .solve(&Rates::new(p, k as f64 * h, drive))
            .expect("the bordered Liouvillian is nonsingular")
    };
    if rayon::current_thread_index().is_some() {
        let mut solver = Solver::new(fock);
        return (0..count).map(|k| solve(&mut solver, k)).collect();
    }
    (0..count)
        .into_par_iter()
        .map_init(|| Solver::new(fock), solve)
        .collect()
}

impl CoefficientTable {
    /// Builds the table for `drive` with [`DEFAULT_INTERVALS`] intervals.
    pub fn new(p: &Parameters, drive: f64) -> Result<Self, ParameterError> {
        Self::with_intervals(p, drive, DEFAULT_INTERVALS)
    }

    /// Builds the table for `drive` with `intervals` grid intervals on \[0, g0\].
    pub fn with_intervals(
        p: &Parameters,
        drive: f64,
        intervals: usize,
    ) -> Result<Self, ParameterError> {
        p.validate()?;
        validate_drive(drive)?;
        if !(8..=100_000).contains(&intervals) {
            return Err(ParameterError {
                name: "table_intervals",
                value: intervals as f64,
                allowed: "8..=100000".into(),
            });
        }
        let fock = choose_fock(p, drive)?;
        let h = p.g0 / intervals as f64;
        let count = intervals + PAST_END + 1;
        let ss = nodes(p, drive, fock.fock_states, h, count);

        // Nodal values and derivatives, quantity-major.
        let mut val = vec![[0.0; NQ]; count];
        let mut der = vec![[0.0; NQ]; count];
        for (k, s) in ss.iter().enumerate() {
            val[k] = [
                s.x_mean,
                s.diffusion,
                s.friction,
                s.excited,
                s.a.re,
                s.a.im,
                s.abs_a_sq,
                s.photons,
                0.0,
            ];
            der[k] = [
                s.dx_mean,
                0.0,
                0.0,
                s.dexcited,
                s.da.re,
                s.da.im,
                s.dabs_a_sq,
                s.dphotons,
                HBAR * s.x_mean,
            ];
        }
        // Fourth-order central differences for D̃ and β̃, even in g (mirror below 0).
        let at = |k: isize, q: usize| val[k.unsigned_abs()][q];
        for q in [1, 2] {
            for k in 0..count as isize {
                der[k as usize][q] = if (k as usize) + 2 < count {
                    (at(k - 2, q) - 8.0 * at(k - 1, q) + 8.0 * at(k + 1, q) - at(k + 2, q))
                        / (12.0 * h)
                } else if (k as usize) + 1 < count {
                    (at(k + 1, q) - at(k - 1, q)) / (2.0 * h)
                } else {
                    (3.0 * at(k, q) - 4.0 * at(k - 1, q) + at(k - 2, q)) / (2.0 * h)
                };
            }
        }
        // U at the nodes: the exact integral of ⟨X⟩'s Hermite cubic on each interval.
        for k in 1..count {
            let (x0, x1) = (val[k - 1][0], val[k][0]);
            let (d0, d1) = (der[k - 1][0], der[k][0]);
            val[k][8] = val[k - 1][8] + HBAR * (h * 0.5 * (x0 + x1) + h * h / 12.0 * (d0 - d1));
        }
        let coef = (0..count - 1)
            .map(|k| {
                let mut c = [0.0; 4 * LANES];
                for q in 0..NQ {
                    let poly = hermite(val[k][q], der[k][q], val[k + 1][q], der[k + 1][q], h);
                    for (power, v) in poly.into_iter().enumerate() {
                        c[power * LANES + q] = v;
                    }
                }
                c
            })
            .collect();
        Ok(Self {
            drive,
            intervals,
            per_g: intervals as f64 / p.g0,
            fock,
            coef,
        })
    }

    /// The drive level this table is for \[photons in the empty cavity on resonance\].
    pub fn drive(&self) -> f64 {
        self.drive
    }

    /// Number of grid intervals on \[0, g0\].
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// The Fock truncation used, with its convergence evidence.
    pub fn fock(&self) -> FockChoice {
        self.fock
    }

    /// Grid intervals per unit of g \[s/rad\].
    #[inline]
    pub(crate) fn per_g(&self) -> f64 {
        self.per_g
    }

    /// Number of stored intervals (the grid's, plus those past g0).
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.coef.len()
    }

    /// A table from its stored parts (the table store's reader), if they are consistent:
    /// `intervals` + 2 intervals, a positive finite scale.
    pub(crate) fn from_parts(
        drive: f64,
        intervals: usize,
        per_g: f64,
        fock: FockChoice,
        coef: Vec<Interval>,
    ) -> Option<Self> {
        (coef.len() == intervals + PAST_END && per_g.is_finite() && per_g > 0.0).then_some(Self {
            drive,
            intervals,
            per_g,
            fock,
            coef,
        })
    }

    /// Every interval's coefficients, in grid order (the table store's writer).
    pub(crate) fn coefficients(&self) -> &[Interval] {
        &self.coef
    }

    /// The polynomial coefficients of interval `k` (see the layout of `coef`).
    #[inline]
    pub(crate) fn interval(&self, k: usize) -> &Interval {
        &self.coef[k]
    }

    #[inline]
    fn locate(&self, g: f64) -> (&[f64; 4 * LANES], f64) {
        let u = g.abs() * self.per_g;
        let last = self.coef.len() - 1;
        // `as usize` saturates: NaN and negatives go to 0, huge values to the last interval.
        let k = (u as usize).min(last);
        (&self.coef[k], u - k as f64)
    }

    /// The cubic of the first `M` quantities at once.
    #[inline(always)]
    pub(crate) fn eval<const M: usize>(c: &[f64; 4 * LANES], t: f64) -> [f64; M] {
        // Estrin's scheme, (c0 + c1 t) + (c2 + c3 t) t²: two independent halves and one
        // multiply-add to join them, a shorter dependency chain than Horner's rule.
        let t2 = t * t;
        let mut v = [0.0; M];
        for q in 0..M {
            let low = c[q] + c[LANES + q] * t;
            let high = c[2 * LANES + q] + c[3 * LANES + q] * t;
            v[q] = low + high * t2;
        }
        v
    }

    /// One quantity, evaluated exactly as [`Self::eval`] does.
    #[inline]
    pub(crate) fn poly(c: &[f64; 4 * LANES], q: usize, t: f64) -> f64 {
        let t2 = t * t;
        (c[q] + c[LANES + q] * t) + (c[2 * LANES + q] + c[3 * LANES + q] * t) * t2
    }

    /// Every coefficient at coupling `g` \[rad/s\] (signed; |g| ≤ g0 in the cavity).
    #[inline]
    pub fn at(&self, g: f64) -> Coefficients {
        let (c, t) = self.locate(g);
        Coefficients::from_values(&Self::eval::<NQ>(c, t), g)
    }

    /// What the motion and the detection need at every substep:
    /// (⟨X⟩, D̃, β̃, ⟨σ†σ⟩, Re⟨a⟩, Im⟨a⟩) at `g`.
    #[inline]
    pub fn dynamics_at(&self, g: f64) -> [f64; 6] {
        let (c, t) = self.locate(g);
        let mut v = Self::eval::<6>(c, t);
        if g < 0.0 {
            v[0] = -v[0];
        }
        v
    }

    /// [`Self::dynamics_at`] for the integrator, bit for bit, with the interval guessed.
    ///
    /// `interval` is the index of the interval used last (any value is allowed). The
    /// atom moves by a small fraction of an interval per substep, so the guess is almost
    /// always right, and then the coefficient loads and t = u − k need neither the
    /// float-to-integer conversion of u nor a load whose address depends on it: they are
    /// off the substep's serial dependency chain (r → g → coefficients → force → v → r),
    /// which is what bounds the integrator's speed. The check of the guess is a branch
    /// that the processor predicts; a wrong guess (the atom crossed a grid node) goes
    /// through the cold path. The result is computed from the same interval and t as
    /// [`Self::dynamics_at`], so it is identical.
    #[inline(always)]
    pub(crate) fn dynamics_near(&self, g: f64, interval: &mut usize) -> [f64; 6] {
        let u = g.abs() * self.per_g;
        let k = (u as usize).min(self.coef.len() - 1);
        if k != *interval {
            *interval = Self::relocate(k);
        }
        let c = &self.coef[*interval];
        let mut v = Self::eval::<6>(c, u - *interval as f64);
        if g < 0.0 {
            v[0] = -v[0];
        }
        v
    }

    /// The new interval of [`Self::dynamics_near`]: a call the optimiser cannot see
    /// through, so that it keeps the guessed index (known early) in the fast path instead
    /// of substituting the freshly converted one (known late).
    #[cold]
    #[inline(never)]
    pub(crate) fn relocate(k: usize) -> usize {
        std::hint::black_box(k)
    }

    /// Mean-field transmission |⟨a⟩|² at `g` \[photons\].
    #[inline]
    pub fn transmission_at(&self, g: f64) -> f64 {
        let (c, t) = self.locate(g);
        Self::poly(c, 6, t)
    }

    /// Effective potential U(g) \[J\].
    #[inline]
    pub fn potential_at(&self, g: f64) -> f64 {
        let (c, t) = self.locate(g);
        Self::poly(c, 8, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guessed_interval_lookup_is_bit_identical() {
        let p = Parameters::default();
        let table = CoefficientTable::with_intervals(&p, 0.3, 32).unwrap();
        let mut interval = 0;
        for i in -400..=400 {
            for g in [p.g0 * i as f64 / 333.0, f64::NAN, 1e300, -0.0] {
                let exact = table.dynamics_at(g);
                let near = table.dynamics_near(g, &mut interval);
                assert_eq!(exact.map(f64::to_bits), near.map(f64::to_bits), "g = {g}");
            }
        }
    }
}

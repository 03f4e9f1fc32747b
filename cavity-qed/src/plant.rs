//! The atom-cavity plant: classical centre-of-mass motion in the mean dipole force with
//! friction, momentum diffusion and gravity, atom drops, heterodyne detection and escape
//! (the paper, sections II and IV). One [`Plant::step`] is one information sample (1 µs in the paper);
//! inside it the motion takes `substeps` dynamical steps.
//!
//! ## The integrator
//! A stochastic velocity-Verlet splitting (kick–drift–kick with the noise in the closing
//! kick): per substep of length h,
//!
//! ```text
//! v ← v + (h/2m)(F(r) − β(r)v) − (h/2) g ŷ
//! r ← r + h v
//! v ← v + (h/2m)(F(r) − β(r)v) − (h/2) g ŷ + (1/m) √(2h) (√(ħ²D̃) ∇g ξ₀ + √(ħ²k²γ⟨σ†σ⟩) Q^½ ξ)
//! ```
//!
//! with ξ standard normal and Q^½ = diag(√0.4, √0.3, √0.3) the root of the emission
//! pattern's second moment (3𝟙 + x̂x̂)/10. The conservative part is symplectic and second
//! order, so the fast axial oscillation (1–2 MHz) is integrated accurately with far fewer
//! substeps than the paper's 3000 per µs; the noise amplitude depends on position only,
//! so Itô and Stratonovich readings coincide. The README gives the measured evidence
//! that the statistics do not change when the substep is halved.
//!
//! ## Escape
//! The atom is lost when it hits a mirror (|x| ≥ L/2) or leaves the mode: ρ ≥ the escape
//! radius while moving outward (ρ̇ > 0), so an atom that starts above the mode and falls
//! in is not lost at the start.

use crate::cache::shared_table;
use crate::detection::heterodyne_sample;
use crate::drop::DropDistribution;
use crate::geometry::{local_coefficients, Local, Mode};
use crate::params::{validate_drive, ParameterError, Parameters, HBAR};
use crate::table::{CoefficientTable, DEFAULT_INTERVALS};
use num_complex::Complex64 as C64;
use rand::RngCore;
use rand_distr::{Distribution, StandardNormal};
use std::sync::Arc;

/// The plant's one random stream: xoshiro256++ (Blackman & Vigna, "Scrambled linear
/// pseudorandom number generators", ACM TOMS 2021), seeded from the `u64` seed by
/// SplitMix64. The stream is bit-identical to `rand_xoshiro` 0.6's
/// `Xoshiro256PlusPlus::seed_from_u64` (the unit tests pin reference outputs), so it is
/// stable and documented independently of this crate; the generator is written out here
/// only so that its 256-bit state can be saved and restored verbatim.
///
/// Why not ChaCha8: the integrator draws four normal deviates per substep, and ChaCha8's
/// block function plus the Ziggurat cost ≈ 4 ns per deviate — as much as the rest of the
/// substep. xoshiro256++ passes BigCrush and PractRand (to the tested 32 TB) and costs
/// ~1 ns per 64-bit word; the simulation needs statistical quality, not unpredictability.
/// (ChaCha with fewer rounds would be faster but is not a quality-vetted stream.)
#[derive(Clone, Debug, PartialEq, Eq)]
struct Xoshiro256PlusPlus {
    s: [u64; 4],
}

impl Xoshiro256PlusPlus {
    /// The state after seeding with `seed`: four outputs of SplitMix64 started at `seed`.
    fn seed_from_u64(seed: u64) -> Self {
        let mut x = seed;
        let s = std::array::from_fn(|_| {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        });
        Self { s }
    }

    /// The state as 32 little-endian bytes (the four words in order).
    fn to_bytes(&self) -> [u8; 32] {
        let mut out = [0u8; 32];
        for (chunk, w) in out.chunks_exact_mut(8).zip(self.s) {
            chunk.copy_from_slice(&w.to_le_bytes());
        }
        out
    }

    /// The generator whose state is `bytes` (as written by [`Self::to_bytes`]); `None` for
    /// the all-zero state, which xoshiro never reaches and cannot leave.
    fn from_bytes(bytes: &[u8; 32]) -> Option<Self> {
        let s: [u64; 4] = std::array::from_fn(|i| {
            u64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().unwrap())
        });
        (s != [0; 4]).then_some(Self { s })
    }
}

impl RngCore for Xoshiro256PlusPlus {
    /// The upper half of a 64-bit output (as `rand_xoshiro`: the low bits are the weaker).
    #[inline]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Little-endian 64-bit outputs, the last one truncated (as `rand_core`'s
    /// `fill_bytes_via_next`).
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        let mut chunks = dest.chunks_exact_mut(8);
        for chunk in &mut chunks {
            chunk.copy_from_slice(&self.next_u64().to_le_bytes());
        }
        let rest = chunks.into_remainder();
        if !rest.is_empty() {
            let w = self.next_u64().to_le_bytes();
            rest.copy_from_slice(&w[..rest.len()]);
        }
    }

    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), rand::Error> {
        self.fill_bytes(dest);
        Ok(())
    }
}

/// Which degrees of freedom move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum MotionMode {
    /// The atom is held at its start position; forces, transmission and noise are live.
    Frozen,
    /// The paper's section IV.E: x held at an antinode (x = 0, vₓ = 0); y and z move.
    TwoD,
    /// The full model.
    ThreeD,
}

/// Everything that defines a plant run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlantParameters {
    /// The atom-cavity parameters.
    pub cavity: Parameters,
    /// Degrees of freedom that move.
    pub motion: MotionMode,
    /// Dynamical substeps per information sample.
    pub substeps: u32,
    /// Seed of the plant's one random stream (drop, motion noise, shot noise).
    pub seed: u64,
    /// Whether the detected transmission carries heterodyne shot noise.
    pub shot_noise: bool,
    /// Overall detection efficiency η (escape through the output mirror × propagation ×
    /// quantum efficiency × mode matching).
    pub detection_efficiency: f64,
    /// Gravitational acceleration, along −ŷ \[m/s²\].
    pub gravity: f64,
    /// Mirror separation L \[m\]: the atom is lost at |x| ≥ L/2.
    pub cavity_length: f64,
    /// Distance from the axis beyond which an outward-moving atom is lost \[m\].
    pub escape_radius: f64,
    /// Sample the start from this drop distribution, or use `position`/`velocity`.
    pub drop: Option<DropDistribution>,
    /// Start position (x0, y0, z0) when `drop` is `None` \[m\].
    pub position: [f64; 3],
    /// Start velocity (vx0, vy0, vz0) when `drop` is `None` \[m/s\].
    pub velocity: [f64; 3],
    /// Grid intervals of the coefficient tables.
    pub table_intervals: usize,
    /// Friction and momentum diffusion on (`false`: conservative motion in the mean
    /// force and gravity only — for verification and for exploring the potential).
    pub dissipation: bool,
}

impl Default for PlantParameters {
    fn default() -> Self {
        let cavity = Parameters::default();
        Self {
            cavity,
            motion: MotionMode::ThreeD,
            substeps: DEFAULT_SUBSTEPS,
            seed: 1,
            shot_noise: true,
            detection_efficiency: DEFAULT_DETECTION_EFFICIENCY,
            gravity: 9.81,
            cavity_length: 10.1e-6,
            escape_radius: 2.2 * cavity.waist,
            drop: Some(DropDistribution::default()),
            position: [0.0; 3],
            velocity: [0.0; 3],
            table_intervals: DEFAULT_INTERVALS,
            dissipation: true,
        }
    }
}

/// Default dynamical substeps per 1 µs sample (see the module docs and the README).
pub const DEFAULT_SUBSTEPS: u32 = 200;

/// Default overall detection efficiency η. The paper's ≈ 20 nm/√Hz position sensitivity
/// on the side of the mode would give η ≈ 0.0154 here ([`crate::detection`]), but then a
/// drop at the exlo drive delivers about one detected photon per 10 µs and no trigger can
/// tell an atom from shot noise; η = 0.3 (a realistic overall heterodyne efficiency) is
/// the value at which the exlo trigger becomes reliable, and with it the simulated
/// trigger fraction matches the paper's (see the README's calibration section).
pub const DEFAULT_DETECTION_EFFICIENCY: f64 = 0.3;

fn bad(name: &'static str, value: f64, allowed: &str) -> ParameterError {
    ParameterError {
        name,
        value,
        allowed: allowed.to_string(),
    }
}

impl PlantParameters {
    /// Checks every parameter and their combinations.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.cavity.validate()?;
        if !(1..=1_000_000).contains(&self.substeps) {
            return Err(bad("substeps", self.substeps as f64, "1..=1000000"));
        }
        let eta = self.detection_efficiency;
        if !(eta.is_finite() && eta > 0.0 && eta <= 1.0) {
            return Err(bad(
                "detection_efficiency",
                eta,
                "0 < detection_efficiency <= 1",
            ));
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return Err(bad("gravity", self.gravity, "a finite value >= 0"));
        }
        if !(self.cavity_length.is_finite() && self.cavity_length > 0.0) {
            return Err(bad(
                "cavity_length",
                self.cavity_length,
                "a finite value > 0",
            ));
        }
        if !(self.escape_radius.is_finite() && self.escape_radius > 0.0) {
            return Err(bad(
                "escape_radius",
                self.escape_radius,
                "a finite value > 0",
            ));
        }
        if !(8..=100_000).contains(&self.table_intervals) {
            return Err(bad(
                "table_intervals",
                self.table_intervals as f64,
                "8..=100000",
            ));
        }
        match &self.drop {
            Some(d) => d.validate()?,
            None => {
                let names = ["x0", "y0", "z0"];
                for (i, &x) in self.position.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(bad(names[i], x, "a finite value"));
                    }
                }
                let half = 0.5 * self.cavity_length;
                if self.position[0].abs() >= half {
                    return Err(bad(
                        "x0",
                        self.position[0],
                        &format!("|x0| < cavity_length/2 = {half}"),
                    ));
                }
                let names = ["vx0", "vy0", "vz0"];
                for (i, &v) in self.velocity.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(bad(names[i], v, "a finite value"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The mode's position-dependent factors sin(kx), cos(kx) and exp(−ρ²/w0²).
///
/// Within one sample the atom moves by a tiny fraction of a wavelength per substep, so
/// the integrator advances the factors by the rotation and the Gaussian ratio of the step
/// ([`small_rotation`], [`small_exp_neg`]: short, exact-to-rounding series in the small
/// increments) instead of calling sin_cos and exp anew; this takes the transcendental
/// functions off the substep's critical path. They are recomputed exactly at the start of
/// every sample, so rounding cannot accumulate over more than one sample's substeps;
/// increments too large for the series fall back to the exact functions.
#[derive(Clone, Copy, Debug)]
struct ModePhase {
    sin: f64,
    cos: f64,
    gauss: f64,
}

/// Largest |k Δx| for the rotation series (error < 3e-15 relative at the bound).
const MAX_PHASE_STEP: f64 = 0.1;
/// Largest |Δ(ρ²)/w0²| for the exponential series (error < 3e-17 relative at the bound;
/// a typical substep has |Δ(ρ²)/w0²| ~ 1e-5, a fast atom at the escape radius ~ 1e-3).
const MAX_GAUSS_STEP: f64 = 5e-3;

impl ModePhase {
    fn exact(mode: &Mode, r: [f64; 3]) -> Self {
        let (sin, cos) = (mode.k * r[0]).sin_cos();
        let gauss = (-(r[1] * r[1] + r[2] * r[2]) * mode.inv_waist_sq).exp();
        Self { sin, cos, gauss }
    }
}

/// (sin d, cos d) for |d| ≤ [`MAX_PHASE_STEP`]: Taylor series to d⁷ and d⁸, in Estrin's
/// form (powers d², d⁴ in parallel) rather than Horner's, because the substep is bound by
/// the latency of its dependency chain and Estrin halves the depth (multiplications only:
/// a division costs as much as the rest of the substep).
#[inline(always)]
fn small_rotation(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let d4 = d2 * d2;
    let sd = d * ((1.0 - d2 * (1.0 / 6.0)) + d4 * ((1.0 / 120.0) - d2 * (1.0 / 5040.0)));
    let cd = (1.0 - d2 * 0.5) + d4 * (((1.0 / 24.0) - d2 * (1.0 / 720.0)) + d4 * (1.0 / 40320.0));
    (sd, cd)
}

/// exp(−u) for |u| ≤ [`MAX_GAUSS_STEP`]: Taylor series to u⁵ in Estrin's form (depth
/// five operations instead of ten for the former degree-8 Horner).
#[inline(always)]
fn small_exp_neg(u: f64) -> f64 {
    let u2 = u * u;
    let u4 = u2 * u2;
    ((1.0 - u) + u2 * (0.5 - u * (1.0 / 6.0))) + u4 * ((1.0 / 24.0) - u * (1.0 / 120.0))
}

/// sin_cos for the integrator's rare large steps, out of line: a call in the loop body
/// clobbers every vector register, and keeping it out of line keeps the spills it forces
/// out of the hot path.
#[cold]
#[inline(never)]
fn exact_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// exp for the integrator's rare large steps, out of line (see [`exact_sin_cos`]).
#[cold]
#[inline(never)]
fn exact_exp(x: f64) -> f64 {
    x.exp()
}

#[inline(always)]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// How a sample ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleOutcome {
    /// The atom is still in the cavity.
    Continue,
    /// The atom escaped after this fraction of the sample (in (0, 1]).
    Escaped {
        /// Fraction of the sample simulated before the loss.
        fraction: f64,
    },
}

/// What one information sample produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Detected transmission T \[photons\] (shot noise included when enabled).
    pub transmission: f64,
    /// |⟨a⟩|² at the position at the end of the sample \[photons\].
    pub transmission_ideal: f64,
}

/// The plant: parameters, motion state, random stream, current coefficients.
#[derive(Clone, Debug)]
pub struct Plant {
    p: PlantParameters,
    mode: Mode,
    /// ħ²k²γ \[kg² m²/s³\].
    recoil_rate: f64,
    /// Tables met so far, by drive (a handful of levels).
    tables: Vec<Arc<CoefficientTable>>,
    /// Index into `tables` of the drive in force.
    current: usize,
    r: [f64; 3],
    v: [f64; 3],
    local: Local,
    escaped: bool,
    last: Sample,
    rng: Xoshiro256PlusPlus,
}

impl Plant {
    /// A plant at the start of a run with `drive` in force: validates, builds (or takes
    /// from the cache) the table, and draws the drop.
    pub fn new(p: PlantParameters, drive: f64) -> Result<Self, ParameterError> {
        p.validate()?;
        validate_drive(drive)?;
        let table = shared_table(&p.cavity, drive, p.table_intervals)?;
        let k = p.cavity.wavenumber();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(p.seed);
        let (mut r, mut v) = match &p.drop {
            Some(d) => d.sample(&mut rng, p.cavity.wavelength, p.cavity.mass, p.gravity),
            None => (p.position, p.velocity),
        };
        if p.motion == MotionMode::TwoD {
            r[0] = 0.0;
            v[0] = 0.0;
        }
        if p.motion == MotionMode::Frozen {
            v = [0.0; 3];
        }
        let mut plant = Self {
            p,
            mode: Mode::new(&p.cavity),
            recoil_rate: HBAR * HBAR * k * k * p.cavity.gamma,
            tables: vec![table],
            current: 0,
            r,
            v,
            local: Local::default(),
            escaped: false,
            last: Sample::default(),
            rng,
        };
        plant.local = plant.mechanics(r);
        plant.last.transmission_ideal = plant.transmission_ideal();
        plant.last.transmission = plant.last.transmission_ideal;
        Ok(plant)
    }

    /// The parameters of this run.
    pub fn parameters(&self) -> &PlantParameters {
        &self.p
    }

    /// The table of the drive in force.
    pub fn table(&self) -> &CoefficientTable {
        &self.tables[self.current]
    }

    /// Makes `drive` the drive in force (a cached table, or a new one).
    pub fn set_drive(&mut self, drive: f64) -> Result<(), ParameterError> {
        if self.tables[self.current].drive().to_bits() == drive.to_bits() {
            return Ok(());
        }
        validate_drive(drive)?;
        self.current = match self
            .tables
            .iter()
            .position(|t| t.drive().to_bits() == drive.to_bits())
        {
            Some(i) => i,
            None => {
                self.tables
                    .push(shared_table(&self.p.cavity, drive, self.p.table_intervals)?);
                self.tables.len() - 1
            }
        };
        self.local = self.mechanics(self.r);
        Ok(())
    }

    #[inline]
    fn mechanics(&self, r: [f64; 3]) -> Local {
        self.mechanics_from(r, &ModePhase::exact(&self.mode, r))
    }

    /// The mechanics at `r` given the mode's phase factors there.
    #[inline]
    fn mechanics_from(&self, r: [f64; 3], ph: &ModePhase) -> Local {
        let (g, grad_g) = self.mode.coupling_from(r, ph.sin, ph.cos, ph.gauss);
        let mut local = local_coefficients(&self.tables[self.current], self.recoil_rate, g, grad_g);
        if !self.p.dissipation {
            local.friction_scale = 0.0;
            local.dipole_diffusion_scale = 0.0;
            local.recoil_diffusion = 0.0;
        }
        local
    }

    /// Simulates one information sample of length `dt` \[s\] with `drive` in force.
    pub fn step(&mut self, drive: f64, dt: f64) -> Result<SampleOutcome, ParameterError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad("communication step", dt, "a finite value > 0"));
        }
        self.set_drive(drive)?;
        if self.escaped {
            return Ok(SampleOutcome::Escaped { fraction: 0.0 });
        }
        let (a_sum, taken, escaped) = match self.p.motion {
            MotionMode::Frozen => (C64::new(self.local.a[0], self.local.a[1]), 1, false),
            MotionMode::TwoD => self.integrate::<true>(dt),
            MotionMode::ThreeD => self.integrate::<false>(dt),
        };
        let substeps = if self.p.motion == MotionMode::Frozen {
            1
        } else {
            self.p.substeps
        };
        let a_mean = a_sum / taken as f64;
        let sample_time = dt * taken as f64 / substeps as f64;
        self.last.transmission = if self.p.shot_noise {
            heterodyne_sample(
                a_mean,
                self.p.cavity.kappa,
                self.p.detection_efficiency,
                sample_time,
                &mut self.rng,
            )
        } else {
            a_mean.norm_sqr()
        };
        self.last.transmission_ideal = self.transmission_ideal();
        if escaped {
            self.escaped = true;
            return Ok(SampleOutcome::Escaped {
                fraction: taken as f64 / substeps as f64,
            });
        }
        Ok(SampleOutcome::Continue)
    }

    /// Runs the substeps of one sample; returns (Σ⟨a⟩ over substeps, substeps taken, lost).
    /// `PLANAR`: the 2D mode (x and vₓ stay 0).
    ///
    /// This is the kick–drift–kick of the module docs, rearranged for speed without
    /// changing it (only rounding differs). The substep is a serial dependency chain
    /// (v → r → mode factors → g → table → force → v), so its time is the chain's
    /// latency, not its operation count; everything here shortens that chain:
    /// - Force, friction and dipole noise are all along ∇g, so each kick is a scalar S
    ///   times ∇g: F − βv = ħ(−⟨X⟩ − β̃ ∇g·v) ∇g.
    /// - The closing kick of one substep and the opening kick of the next act at the
    ///   same position and are fused: with s = ∇g·v, the opening kick's friction needs
    ///   ∇g·v after the closing kick, which is s + |∇g|²·(closing scalar) + ∇g·(recoil
    ///   noise) − (h/2)g ∂_y g, known without first forming that velocity. The velocity
    ///   at the full step (for the escape test and the sample's end) is formed aside.
    /// - The square roots of the diffusion coefficients (the slowest operations left)
    ///   enter last: their factors are multiplied out beforehand.
    /// - The mode factors advance by short Estrin-form series (see [`ModePhase`]), and the
    ///   table lookup guesses its interval ([`CoefficientTable::dynamics_near`]).
    /// - The four normal deviates of a substep come from xoshiro256++ (see
    ///   [`Xoshiro256PlusPlus`]) and do not depend on the chain, so the processor draws
    ///   them while the chain waits on latencies. (Drawing a sample's deviates up front
    ///   into a buffer measured slower: that loop cannot overlap with the chain.)
    fn integrate<const PLANAR: bool>(&mut self, dt: f64) -> (C64, u32, bool) {
        let n = self.p.substeps;
        let h = dt / n as f64;
        let m = self.p.cavity.mass;
        let half_kick = 0.5 * h / m;
        let half_fall = 0.5 * h * self.p.gravity;
        // Dissipation off: friction and noise amplitudes are zero (the deviates are still
        // drawn, so the stream advances the same way in both cases).
        let on = if self.p.dissipation { 1.0 } else { 0.0 };
        // Velocity change along ∇g per half kick: k_force ⟨X⟩ − k_fric β̃ (∇g·v).
        let k_force = -HBAR * half_kick;
        let k_fric = on * HBAR * half_kick;
        // Noise: (1/m)√(2h) (√(ħ²D̃) ∇g ξ₀ + √(ħ²k²γ⟨σ†σ⟩) Q^½ ξ).
        let noise_scale = on * (2.0 * h).sqrt() / m;
        let k_dipole = noise_scale * HBAR;
        let k_recoil = noise_scale * self.recoil_rate.sqrt();
        const Q_ROOT: [f64; 3] = [
            0.632_455_532_033_675_9,
            0.547_722_557_505_166_1,
            0.547_722_557_505_166_1,
        ];
        let q_scale = [
            if PLANAR { 0.0 } else { k_recoil * Q_ROOT[0] },
            k_recoil * Q_ROOT[1],
            k_recoil * Q_ROOT[2],
        ];
        let (half_length, radius_sq) = (0.5 * self.p.cavity_length, self.p.escape_radius.powi(2));
        let mode = self.mode;
        let (k, inv_w2, g0) = (mode.k, mode.inv_waist_sq, mode.g0);

        // The generator runs on a local copy, so its state stays in registers (through
        // `&mut self.rng` it is stored back after every deviate).
        let mut rng = self.rng.clone();
        let table = &*self.tables[self.current];

        let mut r = self.r;
        // Exact at the start of every sample; advanced incrementally within it.
        let phase = ModePhase::exact(&mode, r);
        let (mut sin, mut cos, mut radial) = (phase.sin, phase.cos, g0 * phase.gauss);
        let mut interval = 0;
        // The opening half kick, with the mechanics at the start (exact: see the end).
        let l = &self.local;
        let mut vh = self.v;
        let fr = l.friction_scale * dot(l.grad_g, vh);
        for i in 0..3 {
            vh[i] += half_kick * (l.force[i] - fr * l.grad_g[i]);
        }
        vh[1] -= half_fall;
        let mut v_full = self.v;
        let (mut re_sum, mut im_sum) = (0.0, 0.0);
        let (mut taken, mut lost) = (n, false);
        for s in 0..n {
            let xi: [f64; 4] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
            // Drift, and the mode factors at the new position.
            let dr = [if PLANAR { 0.0 } else { h * vh[0] }, h * vh[1], h * vh[2]];
            if !PLANAR {
                let d = k * dr[0];
                if d.abs() <= MAX_PHASE_STEP {
                    let (sd, cd) = small_rotation(d);
                    (sin, cos) = (sin * cd + cos * sd, cos * cd - sin * sd);
                } else {
                    (sin, cos) = exact_sin_cos(k * (r[0] + dr[0]));
                }
            }
            // Δ(ρ²)/w0² without cancellation: ((2y + Δy)Δy + (2z + Δz)Δz)/w0².
            let u = ((2.0 * r[1] + dr[1]) * dr[1] + (2.0 * r[2] + dr[2]) * dr[2]) * inv_w2;
            for i in 0..3 {
                r[i] += dr[i];
            }
            if u.abs() <= MAX_GAUSS_STEP {
                radial *= small_exp_neg(u);
            } else {
                radial = g0 * exact_exp(-(r[1] * r[1] + r[2] * r[2]) * inv_w2);
            }
            // g = g0 cos(kx) exp(−ρ²/w0²) and ∇g (as Mode::coupling_from).
            let g = radial * cos;
            let transverse = -2.0 * inv_w2 * g;
            let grad = [-k * radial * sin, transverse * r[1], transverse * r[2]];
            let [x_mean, diffusion, friction, excited, re_a, im_a] =
                table.dynamics_near(g, &mut interval);
            re_sum += re_a;
            im_sum += im_a;

            // The fused kicks. Closing: v₁ = v + S₀∇g + n − (h/2)g ŷ with
            // S₀ = A − C s + dipole, A = k_force⟨X⟩, C = k_fric β̃, s = ∇g·v,
            // n = √⟨σ†σ⟩ q (recoil). Opening: v′ = v₁ + (A − C s₁)∇g − (h/2)g ŷ,
            // s₁ = ∇g·v₁ = s − (h/2)g ∂_y g + |∇g|² S₀ + √⟨σ†σ⟩ ∇g·q. Collected:
            // v′ = v + n − h g ŷ + ∇g [(A − C s)(1 − C|∇g|²) + A − C s_g
            //                          + dipole (1 − C|∇g|²) − C (∇g·q) √⟨σ†σ⟩]
            // (s_g = s − (h/2)g ∂_y g). (Moving the square roots further down the
            // expression tree measured no faster.)
            let a = k_force * x_mean;
            let c = k_fric * friction;
            let sv = dot(grad, vh);
            let s_g = sv - half_fall * grad[1];
            let one_minus = 1.0 - c * dot(grad, grad);
            let q = [q_scale[0] * xi[1], q_scale[1] * xi[2], q_scale[2] * xi[3]];
            let closing = a - c * sv;
            let deterministic = closing * one_minus + (a - c * s_g);
            let root_d = diffusion.max(0.0).sqrt();
            let root_e = excited.max(0.0).sqrt();
            let dipole_factor = k_dipole * xi[0];
            let noise = root_d * (dipole_factor * one_minus) - (c * dot(grad, q)) * root_e;
            let total = deterministic + noise;
            let closing_total = closing + root_d * dipole_factor;
            for i in 0..3 {
                let base = vh[i] + root_e * q[i];
                v_full[i] = base + grad[i] * closing_total;
                vh[i] = base + grad[i] * total;
            }
            v_full[1] -= half_fall;
            vh[1] -= 2.0 * half_fall;
            if PLANAR {
                (v_full[0], vh[0]) = (0.0, 0.0);
            }

            let rho_sq = r[1] * r[1] + r[2] * r[2];
            if r[0].abs() >= half_length
                || (rho_sq >= radius_sq && r[1] * v_full[1] + r[2] * v_full[2] > 0.0)
            {
                (taken, lost) = (s + 1, true);
                break;
            }
        }
        self.rng = rng;
        self.r = r;
        self.v = v_full;
        // Exact mechanics at the sample's end (not the incrementally advanced factors):
        // the next sample's opening kick then depends only on (r, v, drive), which is what
        // save_state/load_state carry, so a restored plant continues bit for bit.
        self.local = self.mechanics(r);
        (C64::new(re_sum, im_sum), taken, lost)
    }

    /// The tabulated |⟨a⟩|² at the current position.
    fn transmission_ideal(&self) -> f64 {
        self.table().transmission_at(self.local.g)
    }

    /// The last sample's transmissions.
    pub fn sample(&self) -> Sample {
        self.last
    }

    /// Position (x, y, z) \[m\].
    pub fn position(&self) -> [f64; 3] {
        self.r
    }

    /// Velocity (vx, vy, vz) \[m/s\].
    pub fn velocity(&self) -> [f64; 3] {
        self.v
    }

    /// Distance from the cavity axis ρ \[m\].
    pub fn rho(&self) -> f64 {
        self.r[1].hypot(self.r[2])
    }

    /// Radial velocity ρ̇ = (y vy + z vz)/ρ \[m/s\] (0 on the axis).
    pub fn rho_dot(&self) -> f64 {
        let rho = self.rho();
        if rho == 0.0 {
            0.0
        } else {
            (self.r[1] * self.v[1] + self.r[2] * self.v[2]) / rho
        }
    }

    /// The mechanics at the current position for the drive in force.
    pub fn local(&self) -> &Local {
        &self.local
    }

    /// Excited-state population ⟨σ†σ⟩ at the current position.
    pub fn excited(&self) -> f64 {
        self.table().dynamics_at(self.local.g)[3]
    }

    /// Kinetic energy ½ m |v|² \[J\].
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.p.cavity.mass * self.v.iter().map(|v| v * v).sum::<f64>()
    }

    /// Effective dipole potential U(g(r)) for the drive in force \[J\] (gravity excluded).
    pub fn potential_energy(&self) -> f64 {
        self.table().potential_at(self.local.g)
    }

    /// Total energy: kinetic + dipole potential + gravitational m g y \[J\] (conserved by
    /// the motion without dissipation, at a constant drive).
    pub fn total_energy(&self) -> f64 {
        self.kinetic_energy()
            + self.potential_energy()
            + self.p.cavity.mass * self.p.gravity * self.r[1]
    }

    /// Whether the atom has been lost.
    pub fn escaped(&self) -> bool {
        self.escaped
    }

    /// Appends the dynamic state (motion, random stream, last sample, drive in force) to
    /// `out`; with the same parameters, [`Plant::load_state`] continues bit for bit.
    pub fn save_state(&self, out: &mut Vec<u8>) {
        let mut put = |x: f64| out.extend_from_slice(&x.to_bits().to_le_bytes());
        for x in self.r.iter().chain(&self.v) {
            put(*x);
        }
        put(self.last.transmission);
        put(self.last.transmission_ideal);
        put(self.table().drive());
        out.push(self.escaped as u8);
        out.extend_from_slice(&self.rng.to_bytes());
    }

    /// Size in bytes of what [`Plant::save_state`] writes: nine `f64`, the escaped flag
    /// and the 256-bit generator state.
    pub const STATE_BYTES: usize = 8 * 9 + 1 + 32;

    /// Restores a state written by [`Plant::save_state`] into a plant with the same
    /// parameters.
    pub fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        if bytes.len() != Self::STATE_BYTES {
            return Err(format!(
                "plant state has {} bytes, expected {}",
                bytes.len(),
                Self::STATE_BYTES
            ));
        }
        let f = |i: usize| {
            f64::from_bits(u64::from_le_bytes(
                bytes[8 * i..8 * i + 8].try_into().unwrap(),
            ))
        };
        let r = [f(0), f(1), f(2)];
        let v = [f(3), f(4), f(5)];
        let last = Sample {
            transmission: f(6),
            transmission_ideal: f(7),
        };
        let drive = f(8);
        let escaped = match bytes[72] {
            0 => false,
            1 => true,
            b => return Err(format!("plant state: escaped flag is {b}, expected 0 or 1")),
        };
        let rng = Xoshiro256PlusPlus::from_bytes(bytes[73..105].try_into().unwrap())
            .ok_or("plant state: the random generator state is all zero")?;
        if r.iter().chain(&v).any(|x| !x.is_finite()) {
            return Err("plant state: a position or velocity is not finite".into());
        }
        self.set_drive(drive)
            .map_err(|e| format!("plant state: {e}"))?;
        (self.r, self.v, self.last, self.escaped, self.rng) = (r, v, last, escaped, rng);
        self.local = self.mechanics(r);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_rand_xoshiro_s_xoshiro256_plus_plus() {
        // Outputs of `rand_xoshiro` 0.6 `Xoshiro256PlusPlus::seed_from_u64(seed)`.
        let reference: [(u64, [u64; 5], u32); 4] = [
            (
                0,
                [
                    5987356902031041503,
                    7051070477665621255,
                    6633766593972829180,
                    211316841551650330,
                    9136120204379184874,
                ],
                88327031,
            ),
            (
                1,
                [
                    14971601782005023387,
                    13781649495232077965,
                    1847458086238483744,
                    13765271635752736470,
                    3406718355780431780,
                ],
                2536087498,
            ),
            (
                7,
                [
                    1021219803524665661,
                    3174977118032272916,
                    13236943193235544178,
                    7880630202246103356,
                    17776380574336353142,
                ],
                2000182114,
            ),
            (
                u64::MAX,
                [
                    6254647548650071986,
                    16610832622747802512,
                    16422857234328439435,
                    5048281510058307187,
                    12093889312535503841,
                ],
                1727134506,
            ),
        ];
        for (seed, words, word32) in reference {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            assert_eq!(words.map(|_| rng.next_u64()), words, "seed {seed}");
            assert_eq!(rng.next_u32(), word32, "seed {seed}");
            let back = Xoshiro256PlusPlus::from_bytes(&rng.to_bytes()).unwrap();
            assert_eq!(back, rng);
        }
        assert!(Xoshiro256PlusPlus::from_bytes(&[0; 32]).is_none());
        let mut bytes = [0u8; 13];
        Xoshiro256PlusPlus::seed_from_u64(1).fill_bytes(&mut bytes);
        assert_eq!(bytes[..8], 14971601782005023387u64.to_le_bytes());
        assert_eq!(bytes[8..], 13781649495232077965u64.to_le_bytes()[..5]);
    }

    #[test]
    fn a_restored_state_continues_bit_for_bit_at_a_constant_drive() {
        let p = PlantParameters {
            seed: 4,
            drop: None,
            position: [20e-9, 2e-6, -1e-6],
            velocity: [0.05, 0.02, 0.0],
            ..PlantParameters::default()
        };
        let mut original = Plant::new(p, 0.3).unwrap();
        for _ in 0..30 {
            original.step(0.3, 1e-6).unwrap();
        }
        let mut saved = Vec::new();
        original.save_state(&mut saved);
        assert_eq!(saved.len(), Plant::STATE_BYTES);
        let mut restored = Plant::new(p, 0.3).unwrap();
        restored.load_state(&saved).unwrap();
        for _ in 0..30 {
            original.step(0.3, 1e-6).unwrap();
            restored.step(0.3, 1e-6).unwrap();
            assert_eq!(original.position(), restored.position());
            assert_eq!(original.velocity(), restored.velocity());
            assert_eq!(original.sample(), restored.sample());
        }
    }
}

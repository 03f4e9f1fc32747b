//! The atom-cavity plant: classical centre-of-mass motion in the mean dipole force with
//! friction, momentum diffusion and gravity, atom drops, heterodyne detection and escape
//! (physics.md §2–§5). One [`Plant::step`] is one information sample (1 µs in the paper);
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
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::sync::Arc;

/// Which degrees of freedom move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionMode {
    /// The atom is held at its start position; forces, transmission and noise are live.
    Frozen,
    /// The paper's section IV.E: x held at an antinode (x = 0, vₓ = 0); y and z move.
    TwoD,
    /// The full model.
    ThreeD,
}

/// Everything that defines a plant run.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// Gravitational acceleration, along −ŷ [m/s²].
    pub gravity: f64,
    /// Mirror separation L [m]: the atom is lost at |x| ≥ L/2.
    pub cavity_length: f64,
    /// Distance from the axis beyond which an outward-moving atom is lost [m].
    pub escape_radius: f64,
    /// Sample the start from this drop distribution, or use `position`/`velocity`.
    pub drop: Option<DropDistribution>,
    /// Start position (x0, y0, z0) when `drop` is `None` [m].
    pub position: [f64; 3],
    /// Start velocity (vx0, vy0, vz0) when `drop` is `None` [m/s].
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

/// Default overall detection efficiency η, calibrated to the paper's ≈ 20 nm/√Hz position
/// sensitivity on the side of the mode (see the README and [`crate::detection`]).
pub const DEFAULT_DETECTION_EFFICIENCY: f64 = 0.0154;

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
/// the factors are advanced by the rotation and the Gaussian ratio of the step (short,
/// exact-to-rounding series in the small increments) instead of calling sin_cos and exp
/// anew; this takes the transcendental functions off the substep's critical path. They
/// are recomputed exactly at the start of every sample, so rounding cannot accumulate
/// over more than one sample's substeps; increments too large for the series fall back
/// to the exact functions.
#[derive(Clone, Copy, Debug)]
struct ModePhase {
    sin: f64,
    cos: f64,
    gauss: f64,
}

/// Largest |k Δx| for the rotation series (error < 3e-15 relative at the bound).
const MAX_PHASE_STEP: f64 = 0.1;
/// Largest |Δ(ρ²)/w0²| for the exponential series (error < 1e-17 relative at the bound).
const MAX_GAUSS_STEP: f64 = 0.05;

impl ModePhase {
    fn exact(mode: &Mode, r: [f64; 3]) -> Self {
        let (sin, cos) = (mode.k * r[0]).sin_cos();
        let gauss = (-(r[1] * r[1] + r[2] * r[2]) * mode.inv_waist_sq).exp();
        Self { sin, cos, gauss }
    }

    /// Moves the factors from `r` to `r + dr`.
    #[inline]
    fn advance(&mut self, mode: &Mode, r: [f64; 3], dr: [f64; 3]) {
        let d = mode.k * dr[0];
        if d.abs() <= MAX_PHASE_STEP {
            // Taylor series of sin and cos to d⁷ and d⁸ (multiplications only: a division
            // costs as much as the rest of the substep).
            let d2 = d * d;
            let sd = d
                * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
            let cd = 1.0
                - d2 * 0.5
                    * (1.0
                        - d2 * (1.0 / 12.0)
                            * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
            (self.sin, self.cos) = (self.sin * cd + self.cos * sd, self.cos * cd - self.sin * sd);
        } else {
            (self.sin, self.cos) = (mode.k * (r[0] + dr[0])).sin_cos();
        }
        // Δ(ρ²) without cancellation: (2y + Δy)Δy + (2z + Δz)Δz.
        let u = ((2.0 * r[1] + dr[1]) * dr[1] + (2.0 * r[2] + dr[2]) * dr[2]) * mode.inv_waist_sq;
        if u.abs() <= MAX_GAUSS_STEP {
            // exp(−u) by its Taylor series to u⁸, in Horner form on 1/n! coefficients.
            const C: [f64; 9] = [
                1.0,
                1.0,
                1.0 / 2.0,
                1.0 / 6.0,
                1.0 / 24.0,
                1.0 / 120.0,
                1.0 / 720.0,
                1.0 / 5040.0,
                1.0 / 40320.0,
            ];
            let mu = -u;
            let mut e = C[8];
            for c in C[..8].iter().rev() {
                e = e * mu + c;
            }
            self.gauss *= e;
        } else {
            let (y, z) = (r[1] + dr[1], r[2] + dr[2]);
            self.gauss = (-(y * y + z * z) * mode.inv_waist_sq).exp();
        }
    }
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
    /// Detected transmission T [photons] (shot noise included when enabled).
    pub transmission: f64,
    /// |⟨a⟩|² at the position at the end of the sample [photons].
    pub transmission_ideal: f64,
}

/// The plant: parameters, motion state, random stream, current coefficients.
#[derive(Clone, Debug)]
pub struct Plant {
    p: PlantParameters,
    mode: Mode,
    /// ħ²k²γ [kg² m²/s³].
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
    rng: ChaCha8Rng,
}

impl Plant {
    /// A plant at the start of a run with `drive` in force: validates, builds (or takes
    /// from the cache) the table, and draws the drop.
    pub fn new(p: PlantParameters, drive: f64) -> Result<Self, ParameterError> {
        p.validate()?;
        validate_drive(drive)?;
        let table = shared_table(&p.cavity, drive, p.table_intervals)?;
        let k = p.cavity.wavenumber();
        let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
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

    /// Simulates one information sample of length `dt` [s] with `drive` in force.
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
    fn integrate<const PLANAR: bool>(&mut self, dt: f64) -> (C64, u32, bool) {
        let n = self.p.substeps;
        let h = dt / n as f64;
        let m = self.p.cavity.mass;
        let half_kick = 0.5 * h / m;
        let half_fall = 0.5 * h * self.p.gravity;
        let noise_scale = (2.0 * h).sqrt() / m;
        let (half_length, radius_sq) = (0.5 * self.p.cavity_length, self.p.escape_radius.powi(2));
        const Q_ROOT: [f64; 3] = [
            0.632_455_532_033_675_9,
            0.547_722_557_505_166_1,
            0.547_722_557_505_166_1,
        ];
        let (mut r, mut v, mut local) = (self.r, self.v, self.local);
        // Exact at the start of every sample; updated incrementally within it.
        let mut phase = ModePhase::exact(&self.mode, r);
        let mut a_sum = C64::new(0.0, 0.0);
        let kick = |v: &mut [f64; 3], l: &Local| {
            let gv = l.grad_g[0] * v[0] + l.grad_g[1] * v[1] + l.grad_g[2] * v[2];
            let fr = l.friction_scale * gv;
            for i in 0..3 {
                v[i] += half_kick * (l.force[i] - fr * l.grad_g[i]);
            }
            v[1] -= half_fall;
        };
        for s in 0..n {
            kick(&mut v, &local);
            let dr = [if PLANAR { 0.0 } else { h * v[0] }, h * v[1], h * v[2]];
            phase.advance(&self.mode, r, dr);
            for i in 0..3 {
                r[i] += dr[i];
            }
            local = self.mechanics_from(r, &phase);
            kick(&mut v, &local);
            let xi: [f64; 4] = std::array::from_fn(|_| StandardNormal.sample(&mut self.rng));
            let dipole = noise_scale * local.dipole_diffusion_scale.sqrt() * xi[0];
            let recoil = noise_scale * local.recoil_diffusion.sqrt();
            for i in 0..3 {
                v[i] += dipole * local.grad_g[i] + recoil * Q_ROOT[i] * xi[i + 1];
            }
            if PLANAR {
                v[0] = 0.0;
            }
            a_sum += C64::new(local.a[0], local.a[1]);
            let rho_sq = r[1] * r[1] + r[2] * r[2];
            let outward = r[1] * v[1] + r[2] * v[2] > 0.0;
            if r[0].abs() >= half_length || (rho_sq >= radius_sq && outward) {
                (self.r, self.v, self.local) = (r, v, local);
                return (a_sum, s + 1, true);
            }
        }
        (self.r, self.v, self.local) = (r, v, local);
        (a_sum, n, false)
    }

    /// The tabulated |⟨a⟩|² at the current position.
    fn transmission_ideal(&self) -> f64 {
        self.table().transmission_at(self.local.g)
    }

    /// The last sample's transmissions.
    pub fn sample(&self) -> Sample {
        self.last
    }

    /// Position (x, y, z) [m].
    pub fn position(&self) -> [f64; 3] {
        self.r
    }

    /// Velocity (vx, vy, vz) [m/s].
    pub fn velocity(&self) -> [f64; 3] {
        self.v
    }

    /// Distance from the cavity axis ρ [m].
    pub fn rho(&self) -> f64 {
        self.r[1].hypot(self.r[2])
    }

    /// Radial velocity ρ̇ = (y vy + z vz)/ρ [m/s] (0 on the axis).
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

    /// Kinetic energy ½ m |v|² [J].
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.p.cavity.mass * self.v.iter().map(|v| v * v).sum::<f64>()
    }

    /// Effective dipole potential U(g(r)) for the drive in force [J] (gravity excluded).
    pub fn potential_energy(&self) -> f64 {
        self.table().potential_at(self.local.g)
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
        out.extend_from_slice(&self.rng.get_seed());
        out.extend_from_slice(&self.rng.get_stream().to_le_bytes());
        out.extend_from_slice(&self.rng.get_word_pos().to_le_bytes());
    }

    /// Size in bytes of what [`Plant::save_state`] writes.
    pub const STATE_BYTES: usize = 8 * 9 + 1 + 32 + 8 + 16;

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
        let seed: [u8; 32] = bytes[73..105].try_into().unwrap();
        let stream = u64::from_le_bytes(bytes[105..113].try_into().unwrap());
        let word_pos = u128::from_le_bytes(bytes[113..129].try_into().unwrap());
        if r.iter().chain(&v).any(|x| !x.is_finite()) {
            return Err("plant state: a position or velocity is not finite".into());
        }
        self.set_drive(drive)
            .map_err(|e| format!("plant state: {e}"))?;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(stream);
        rng.set_word_pos(word_pos);
        (self.r, self.v, self.last, self.escaped, self.rng) = (r, v, last, escaped, rng);
        self.local = self.mechanics(r);
        Ok(())
    }
}

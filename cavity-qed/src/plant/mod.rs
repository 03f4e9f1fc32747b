//! The atom-cavity plant: classical centre-of-mass motion in the mean dipole force with
//! friction, momentum diffusion and gravity, atom drops, heterodyne detection and escape
//! (the paper, sections II and IV). One [`Plant::step`] is one information sample (1 µs in
//! the paper); inside it the motion takes the fewest equal dynamical substeps no longer
//! than [`PlantParameters::max_substep`] (default 5 ns: 200 per µs), whatever the step.
//!
//! The module is split along its seams: [`parameters`] (what defines a run), [`generator`]
//! (the random stream), `integrator` (the substep loop) and [`state`] (the serialisable
//! dynamic state).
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
//! order, so the fast axial oscillation (ω ≈ 1.7 × 10⁶ s⁻¹ at hi) is integrated
//! accurately with far fewer substeps than the paper's 3000 per µs; the noise amplitude
//! depends on position only, so Itô and Stratonovich readings coincide. The README gives
//! the measured evidence that the statistics do not change when the substep is halved,
//! nor when the communication step changes from 1 µs to 1 ms.
//!
//! ## Escape
//! The atom is lost when it hits a mirror (|x| ≥ L/2) or leaves the mode: ρ ≥ the escape
//! radius while moving outward (ρ̇ > 0), so an atom that starts above the mode and falls
//! in is not lost at the start.

pub mod generator;
mod integrator;
pub mod parameters;
pub mod state;

pub use generator::PlantRng;
pub use parameters::{
    substeps_per_step, MotionMode, PlantParameters, DEFAULT_DETECTION_EFFICIENCY,
    DEFAULT_MAX_SUBSTEP, TWO_D_MAX_SUBSTEP,
};
pub use state::{PlantState, StateError};

use crate::cache::shared_surface;
use crate::detection::heterodyne_sample;
use crate::geometry::{local_from, Local, Mode};
use crate::params::{ParameterError, HBAR};
use crate::surface::{CoefficientSurface, DriveTable};
use integrator::ModePhase;
use num_complex::Complex64 as C64;
use parameters::bad;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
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
    /// The coefficients over every drive (shared, process-wide).
    surface: Arc<CoefficientSurface>,
    /// The coefficients at the drive in force.
    coefficients: DriveTable,
    /// The drive in force as given, counted under the cavity's
    /// [`crate::params::DriveReference`] (the coefficients' drive is its resonant value).
    level: f64,
    r: [f64; 3],
    v: [f64; 3],
    local: Local,
    escaped: bool,
    last: Sample,
    rng: PlantRng,
}

impl Plant {
    /// A plant at the start of a run with `drive` in force: validates, takes the
    /// coefficient surface from the process-wide cache (building the tables this drive
    /// needs), and draws the drop.
    pub fn new(p: PlantParameters, drive: f64) -> Result<Self, ParameterError> {
        p.validate()?;
        let resonant = p.cavity.checked_resonant_drive(drive)?;
        let surface = shared_surface(&p.cavity, p.table_intervals)?;
        let coefficients = surface.at_drive(resonant)?;
        let k = p.cavity.wavenumber();
        let mut rng = generator::seeded(p.seed);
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
            surface,
            coefficients,
            level: drive,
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

    /// The coefficients at the drive in force.
    pub fn coefficients(&self) -> &DriveTable {
        &self.coefficients
    }

    /// Makes `drive` the drive in force: any level whose resonant value is in
    /// \[0, [`crate::params::MAX_DRIVE`]\] (counted under the cavity's drive reference),
    /// interpolated on the shared coefficient surface (see [`crate::surface`]); the
    /// plant's memory does not grow with the number of distinct drives.
    pub fn set_drive(&mut self, drive: f64) -> Result<(), ParameterError> {
        if self.level.to_bits() == drive.to_bits() {
            return Ok(());
        }
        let resonant = self.p.cavity.checked_resonant_drive(drive)?;
        self.coefficients.retarget(&self.surface, resonant)?;
        self.level = drive;
        self.local = self.mechanics(self.r);
        Ok(())
    }

    /// The drive in force as given, counted under the cavity's drive reference
    /// (`coefficients().drive()` is the same drive on resonance) \[photons\].
    pub fn drive(&self) -> f64 {
        self.level
    }

    #[inline]
    fn mechanics(&self, r: [f64; 3]) -> Local {
        self.mechanics_from(r, &ModePhase::exact(&self.mode, r))
    }

    /// The mechanics at `r` given the mode's phase factors there.
    #[inline]
    fn mechanics_from(&self, r: [f64; 3], ph: &ModePhase) -> Local {
        let (g, grad_g) = self.mode.coupling_from(r, ph.sin, ph.cos, ph.gauss);
        let mut local = local_from(
            self.coefficients.dynamics_at(g),
            self.recoil_rate,
            g,
            grad_g,
        );
        if !self.p.dissipation {
            local.friction_scale = 0.0;
            local.dipole_diffusion_scale = 0.0;
            local.recoil_diffusion = 0.0;
        }
        local
    }

    /// Simulates one information sample of length `dt` \[s\] with `drive` in force, in
    /// [`substeps_per_step`]`(dt, max_substep)` dynamical substeps. The drive is held
    /// over the sample: a drive that changes within it is the caller's to split into
    /// shorter steps.
    pub fn step(&mut self, drive: f64, dt: f64) -> Result<SampleOutcome, ParameterError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad("communication step", dt, "a finite value > 0"));
        }
        let substeps = match self.p.motion {
            MotionMode::Frozen => 1,
            _ => substeps_per_step(dt, self.p.max_substep).ok_or_else(|| {
                bad(
                    "communication step",
                    dt,
                    &format!(
                        "at most {} s at max_substep = {:e} s",
                        u32::MAX as f64 * self.p.max_substep,
                        self.p.max_substep
                    ),
                )
            })?,
        };
        if self.escaped {
            // The atom is gone: the drive is checked but not taken, so everything the
            // plant reports stays as it was at the escape.
            self.p.cavity.checked_resonant_drive(drive)?;
            return Ok(SampleOutcome::Escaped { fraction: 0.0 });
        }
        self.set_drive(drive)?;
        let (a_sum, taken, escaped) = match self.p.motion {
            MotionMode::Frozen => (C64::new(self.local.a[0], self.local.a[1]), 1, false),
            MotionMode::TwoD => self.integrate::<true>(dt, substeps),
            MotionMode::ThreeD => self.integrate::<false>(dt, substeps),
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

    /// The tabulated |⟨a⟩|² at the current position.
    fn transmission_ideal(&self) -> f64 {
        self.coefficients.transmission_at(self.local.g)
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
        self.coefficients.dynamics_at(self.local.g)[3]
    }

    /// Kinetic energy ½ m |v|² \[J\].
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.p.cavity.mass * self.v.iter().map(|v| v * v).sum::<f64>()
    }

    /// Effective dipole potential U(g(r)) for the drive in force \[J\] (gravity excluded).
    pub fn potential_energy(&self) -> f64 {
        self.coefficients.potential_at(self.local.g)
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
}

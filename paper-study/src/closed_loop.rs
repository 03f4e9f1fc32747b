//! One atom drop with the controller in the loop.
//!
//! The master algorithm of a 1 µs information step k:
//!
//! 1. the plant simulates \[t_k, t_k+1\] with the drive the controller chose at t_k, and
//!    reports the detected transmission T_k of that interval;
//! 2. the controller takes T_k (and the plant's true ρ, ρ̇ for perfect sensing) as its
//!    sample at t_k+1 and chooses the drive for the next interval.
//!
//! So every decision uses only information from before it acts, as in the experiment.

use crate::observe::{DropObserver, Sample};
use cavity_qed::{shared_surface, MotionMode, Plant, PlantParameters, SampleOutcome};
use feedback::{Controller, Inputs, Level, LevelTables, Params};

/// What a drop needs besides its seed.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    /// The plant's parameters (its seed is replaced per drop).
    pub plant: PlantParameters,
    /// The controller's parameters.
    pub controller: Params,
    /// The controller's lookup tables (built once, shared by all drops).
    pub tables: LevelTables,
    /// Longest simulated time per drop \[s\]; a drop still trapped then is cut off
    /// (recorded as censored).
    pub max_time: f64,
    /// Windows (from the trigger) over which the variance of ρ̇_est is compared: the
    /// paper's M uses 15–215 µs against 415–615 µs, M′ 1015–1215 µs \[s\].
    pub early_window: (f64, f64),
    /// See `early_window`.
    pub late_window: (f64, f64),
}

impl LoopConfig {
    /// The paper's 3D windows (Table I) for `plant` and `controller`, with the
    /// controller's lookup tables from its own copy of the cavity parameters (the
    /// plant's here). The plant's coefficient tables of every level the controller can
    /// put in force are built here, once, into the shared cache, so the drops of an
    /// ensemble find them there.
    pub fn new(plant: PlantParameters, controller: Params) -> Result<Self, LoopError> {
        Self::checked(plant, controller).map_err(LoopError)
    }
    pub(crate) fn checked(plant: PlantParameters, controller: Params) -> Result<Self, String> {
        let tables = feedback::cavity::level_tables(&controller, &plant.cavity)
            .map_err(|e| e.to_string())?;
        let surface = shared_surface(&plant.cavity, plant.table_intervals)
            .map_err(|e| format!("the plant's coefficient surface: {e}"))?;
        for level in controller.reachable_levels() {
            surface
                .at_drive(plant.cavity.resonant_drive(controller.drive(level)))
                .map_err(|e| format!("the plant's table for level {level}: {e}"))?;
        }
        Ok(Self {
            plant,
            controller,
            tables,
            max_time: THREE_D_MAX_TIME,
            early_window: EARLY_WINDOW,
            late_window: THREE_D_LATE_WINDOW,
        })
    }
}

/// The early window of M and M′ (15–215 µs from the trigger) \[s\].
pub const EARLY_WINDOW: (f64, f64) = (15e-6, 215e-6);
/// The late window of the 3D figure of merit M (415–615 µs) \[s\].
pub const THREE_D_LATE_WINDOW: (f64, f64) = (415e-6, 615e-6);
/// The late window of the 2D figure of merit M′ (1015–1215 µs) \[s\].
pub const TWO_D_LATE_WINDOW: (f64, f64) = (1015e-6, 1215e-6);
/// Longest simulated time per drop in 3D \[s\] (lifetimes are ~100 µs).
pub const THREE_D_MAX_TIME: f64 = 5e-3;
/// Longest simulated time per drop in 2D \[s\] (lifetimes are ms).
pub const TWO_D_MAX_TIME: f64 = 30e-3;

/// One of the paper's simulation settings, before its tables are built: change any
/// field, then [`Setting::build`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// The plant's parameters (the seed is replaced per drop).
    pub plant: PlantParameters,
    /// The controller's parameters.
    pub controller: Params,
    /// See [`LoopConfig::max_time`] \[s\].
    pub max_time: f64,
    /// See [`LoopConfig::late_window`] \[s\].
    pub late_window: (f64, f64),
}

impl Setting {
    /// The 3D simulations of Table I: default plant and controller (levels hi/lo),
    /// M over 415–615 µs, drops cut off at 5 ms.
    pub fn three_d() -> Self {
        Self {
            plant: PlantParameters::default(),
            controller: Params::default(),
            max_time: THREE_D_MAX_TIME,
            late_window: THREE_D_LATE_WINDOW,
        }
    }

    /// The 2D simulations of section IV.E: x held at an antinode with the paper's 2D
    /// step ([`PlantParameters::two_d`]), the levels exhi/hi (constant: exhi), M′ over
    /// 1015–1215 µs, drops cut off at 30 ms.
    pub fn two_d() -> Self {
        let three_d = Self::three_d();
        Self {
            plant: three_d.plant.two_d(),
            controller: Params {
                level_high: Level::ExHi,
                level_low: Level::Hi,
                constant_level: Level::ExHi,
                ..three_d.controller
            },
            max_time: TWO_D_MAX_TIME,
            late_window: TWO_D_LATE_WINDOW,
        }
    }

    /// The setting of a motion mode: [`Setting::three_d`], [`Setting::two_d`], or the 3D
    /// setting with the atom frozen at its start (for checks of the loop).
    pub fn for_motion(motion: MotionMode) -> Self {
        match motion {
            MotionMode::ThreeD => Self::three_d(),
            MotionMode::TwoD => Self::two_d(),
            MotionMode::Frozen => {
                let mut s = Self::three_d();
                s.plant.motion = MotionMode::Frozen;
                s
            }
        }
    }

    /// This setting with the paper's levels read as `reading` says, and that reading's
    /// calibration (`reproduce::plan::Reading::calibration`), on plant and controller:
    /// what the example systems and the reproduction's sets of that reading run.
    pub fn read(self, reading: crate::reproduce::plan::Reading) -> Self {
        let c = reading.calibration();
        let mut s = self;
        s.plant.cavity.drive_reference = reading.reference();
        s.plant.detection_efficiency = c.detection_efficiency;
        if let Some(d) = s.plant.drop.as_mut() {
            d.aperture = c.drop_aperture;
            d.mot_height = c.mot_height;
            d.temperature = c.temperature;
        }
        s.controller.trigger_threshold = c.trigger_threshold;
        s.controller.detection_efficiency = c.detection_efficiency;
        s
    }

    /// The loop configuration: validates and builds the tables ([`LoopConfig::new`]).
    pub fn build(self) -> Result<LoopConfig, LoopError> {
        self.built().map_err(LoopError)
    }
    fn built(self) -> Result<LoopConfig, String> {
        let mut cfg = LoopConfig::checked(self.plant, self.controller)?;
        cfg.max_time = self.max_time;
        cfg.late_window = self.late_window;
        Ok(cfg)
    }
}

/// What one drop did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DropRecord {
    /// The plant's seed.
    pub seed: u64,
    /// Time of the trigger \[s\] (None: the atom never triggered the trap).
    pub trigger_time: Option<f64>,
    /// Time of the loss \[s\] (None: still in the cavity at `max_time`).
    pub escape_time: Option<f64>,
    /// Dwell time from the trigger to the loss \[s\] (or to `max_time` if censored).
    pub dwell: Option<f64>,
    /// Whether the dwell was cut off at `max_time`.
    pub censored: bool,
    /// σ²(ρ̇_est) over the early window / over the late window, when the atom stayed
    /// through the late window.
    pub figure_of_merit: Option<f64>,
    /// Level switches after the trigger.
    pub switches: u64,
    /// Distance of the atom from the axis at the trigger \[m\] (a false trigger on noise
    /// happens far out).
    pub rho_at_trigger: Option<f64>,
    /// Total energy (kinetic + dipole + gravity) averaged over the early and the late
    /// window \[J\], when the atom stayed through the late window.
    pub energy_windows: Option<(f64, f64)>,
}

/// The in-process loop could not be set up or run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct LoopError(pub String);

/// Simulates one drop with plant seed `seed`.
pub fn run_drop(cfg: &LoopConfig, seed: u64) -> Result<DropRecord, LoopError> {
    drop_of(cfg, seed).map_err(LoopError)
}

fn drop_of(cfg: &LoopConfig, seed: u64) -> Result<DropRecord, String> {
    let dt = cfg.controller.dt;
    let mut controller =
        Controller::new(cfg.controller, cfg.tables.clone()).map_err(|e| e.to_string())?;
    let mut plant = Plant::new(PlantParameters { seed, ..cfg.plant }, cfg.controller.n_exlo)
        .map_err(|e| e.to_string())?;
    let mut drive = cfg.controller.n_exlo;
    let mut observer = DropObserver::new(dt, cfg.early_window, &[cfg.late_window]);
    let mut escape_time = None;
    let steps = (cfg.max_time / dt).round() as u64;
    for k in 0..steps {
        let t = k as f64 * dt;
        let outcome = plant.step(drive, dt).map_err(|e| e.to_string())?;
        if let SampleOutcome::Escaped { fraction } = outcome {
            escape_time = Some(t + fraction * dt);
            break;
        }
        let out = controller
            .step(&Inputs {
                time: t + dt,
                transmission: plant.sample().transmission,
                rho_true: plant.rho(),
                rho_dot_true: plant.rho_dot(),
            })
            .map_err(|e| e.to_string())?;
        let sample = Sample {
            triggered: out.triggered,
            trigger_time: out.trigger_time,
            switch_count: out.switch_count,
            rho_dot_est: out.rho_dot_est,
        };
        // The energy only where it is averaged: this loop runs once per 1 µs sample.
        observer.sample(t + dt, &sample, plant.rho(), || plant.total_energy());
        drive = out.drive;
    }
    Ok(DropRecord::from_observer(
        seed,
        &observer,
        escape_time,
        cfg.max_time,
    ))
}

impl DropRecord {
    /// The record of a drop from its observer (late window 0 gives M), its escape time
    /// (None: still trapped at `max_time`) and the cut-off `max_time` \[s\].
    pub fn from_observer(
        seed: u64,
        o: &DropObserver,
        escape_time: Option<f64>,
        max_time: f64,
    ) -> DropRecord {
        let merit = o.merit(0);
        let dwell = o
            .trigger_time()
            .map(|t0| escape_time.unwrap_or(max_time) - t0);
        DropRecord {
            seed,
            trigger_time: o.trigger_time(),
            escape_time,
            dwell,
            censored: o.trigger_time().is_some() && escape_time.is_none(),
            figure_of_merit: merit.map(|m| m.ratio),
            switches: o.switches(),
            rho_at_trigger: o.rho_at_trigger(),
            energy_windows: merit.map(|m| (m.energy_early, m.energy_late)),
        }
    }
}

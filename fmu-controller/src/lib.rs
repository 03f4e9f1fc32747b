//! `FeedbackController.fmu`: the feedback controller of Lynn, Birnbaum & Kimble (2005),
//! sections III–IV (the pure logic is the `feedback` crate), exported as an FMI 2.0
//! Co-Simulation slave through `fmi2-export`, with the variable table
//! [`model_description::feedback_controller`].
//!
//! # Sampling and the communication step
//!
//! The controller takes one sample per `dt` (1 µs): a step from `t` to `t + h` processes
//! the inputs held at `t` as the sample of time `t` (the plant's transmission of the
//! interval ending at `t`), and `drive` read at `t + h` is the level for the interval that
//! starts there. A step of `h = m·dt` (m a whole number ≥ 1, within 1e-9 relative) takes m
//! samples of the same held inputs at times `t, t + dt, …, t + (m−1)·dt` (zero-order hold;
//! the outputs are the last sample's), so a master may run the controller at a coarser
//! step where it only wants to observe it. Any other `h` is an error naming `h` and `dt`
//! (the instance then enters the FMI Error state: `fmi2Reset` or restoring an FMU state
//! recovers it). With the plant in the loop use `h = dt`: the drive must change every
//! sample.
//!
//! # Lookup tables
//!
//! In fmi2ExitInitializationMode the controller builds, for every level its strategy can
//! put in force (exlo always), the steady-state antinode map T(ρ) from `cavity-qed` with
//! its own copy of the cavity parameters (the plant's names and defaults), sampled at
//! [`TABLE_SAMPLES`] evenly spaced ρ on [0, [`TABLE_RHO_MAX_WAISTS`]·w0], and inverts its
//! outer branch ρ ≥ ρ_peak (see `feedback::lookup` for the branch choice and clamping).
//! The coefficient tables come from `cavity_qed::shared_table`, a process-wide cache, so
//! many instances and `fmi2Reset` do not rebuild them.
//!
//! Why 3 w0 and 2001 samples: beyond 3 w0 the coupling is g0·e⁻⁹ ≈ 1.2e-4 g0 and T is
//! within 1e-8 relative of the empty-cavity level, far below any detection noise, so an
//! estimate clamped at 3 w0 loses nothing; the spacing 3 w0/2000 = 21 nm makes the linear
//! interpolation error of the inverse negligible. Measured against the exact inverse of
//! the same T(ρ) (test `lookup_error_is_negligible` in `tests/fmu.rs`, 20 000 off-grid
//! probes per level at the default parameters): |ρ_est − ρ| ≤ 0.06 nm on every level for
//! ρ ≥ ρ_peak + 0.05 w0, against the paper's position sensitivity of ≈ 20 nm/√Hz (µm-scale
//! noise per sample at the 100 kHz bandwidth). Next to the peak (ρ_peak ≈ 0.34–0.39 w0),
//! where dT/dρ → 0 and the inverse is ill-conditioned on any table, the error is at most
//! 19 nm, below one sample spacing.
//!
//! # Outputs before there is a value
//!
//! FMI outputs must be finite for many importers, so: `trigger_time` and `cycle_length`
//! read [`NOT_YET`] = −1 s until there is one (`triggered` is the authoritative flag);
//! before the first step `transmission_filtered` = `transmission_trigger` = 0 (both filters
//! at rest), `rho_est` = the
//! exlo table's ρ_max (what T_f = 0 reads), `rho_dot_est` = 0, `drive` = `n_exlo`.
//! `switch_count` and `clamp_count` saturate at `i32::MAX`.
//!
//! # FMU state
//!
//! [`Model::save_state`] writes the parameters, the held inputs, the whole controller
//! (`feedback::Controller::save`: parameters, tables and estimator state, bit-exact) and
//! the last outputs, so restoring reproduces the outputs and every later step exactly.

#![forbid(unsafe_code)]

use cavity_qed::Parameters;
use feedback::{Clamp, Controller, Inputs, Level, LevelTables, Outputs, Params, Strategy};
use fmi2_export::state::{StateReader, StateWriter};
use fmi2_export::{InstanceContext, Logger, Model, ModelError, StepOutcome};
use model_description::feedback_controller::{self, Var};
use model_description::ModelDescription;

pub use model_description::feedback_controller::NOT_YET;

pub use feedback::cavity::{TABLE_RHO_MAX_WAISTS, TABLE_SAMPLES};

/// Version of this model's part of the FMU state.
/// 2: `trigger_cutoff` and `transmission_trigger` (the trigger's own low-pass).
const STATE_VERSION: u8 = 2;

/// The FeedbackController model: parameters as set, held inputs, and after
/// initialisation the controller and its last outputs.
#[derive(Debug)]
pub struct FeedbackController {
    params: Params,
    cavity: Parameters,
    /// Held inputs: transmission \[photons\], rho_true \[m\], rho_dot_true \[m/s\].
    transmission: f64,
    rho_true: f64,
    rho_dot_true: f64,
    run: Option<Run>,
}

/// What exists after fmi2ExitInitializationMode.
#[derive(Debug, Clone, PartialEq)]
struct Run {
    controller: Controller,
    /// The outputs of the last sample (the initial ones before the first step).
    last: Outputs,
}

/// The lookup tables of every level `params` can put in force, from the cavity
/// parameters; logs (category events) the branch inverted and its range.
pub fn build_tables(
    params: &Params,
    cavity: &Parameters,
    log: &Logger,
) -> Result<LevelTables, ModelError> {
    let tables = feedback::cavity::level_tables(params, cavity).map_err(|e| {
        ModelError::new(format!(
            "{e}. The controller inverts the outer branch of T(rho), which must fall strictly \
             from its peak to rho_max = {TABLE_RHO_MAX_WAISTS} w0; check the cavity parameters \
             and the n_* drive levels"
        ))
    })?;
    for level in params.reachable_levels() {
        let n = params.drive(level);
        let map = tables
            .get(level)
            .expect("level_tables covers every reachable level");
        log.event(&format!(
            "level {level} (n_{level} = {n} photons): T(rho) at an antinode from cavity-qed, \
             {TABLE_SAMPLES} samples on [0, {:e}] m; inverting the outer branch rho in \
             [{:e}, {:e}] m (rho_peak = {:.4} w0), T in [{:e}, {:e}] photons; T_f above the \
             peak reads rho_peak, below T(rho_max) (or negative) reads rho_max",
            map.rho_max(),
            map.rho_peak(),
            map.rho_max(),
            map.rho_peak() / cavity.waist,
            map.t_min(),
            map.t_peak(),
        ));
    }
    Ok(tables)
}

/// The number of samples a step of `h` \[s\] takes at `dt` \[s\], if `h` is a whole multiple
/// ≥ 1 (within 1e-9 relative, the rule of [`feedback::params::samples_in`]).
pub fn samples_per_step(h: f64, dt: f64) -> Option<u64> {
    feedback::params::samples_in(h, dt).filter(|&m| m >= 1)
}

fn param_error(e: feedback::Error) -> ModelError {
    let hint = match &e {
        feedback::Error::InvalidParameter { name, .. }
            if matches!(*name, "constant_level" | "level_high" | "level_low") =>
        {
            " (Level enumeration: exlo = 0, lo = 1, hi = 2, exhi = 3)"
        }
        _ => "",
    };
    ModelError::new(format!(
        "{e}{hint}; set it before fmi2ExitInitializationMode"
    ))
}

fn level_value(level: Level) -> i32 {
    level.index() as i32
}

fn level_from(var: Var, value: i32) -> Result<Level, ModelError> {
    usize::try_from(value)
        .ok()
        .and_then(Level::from_index)
        .ok_or_else(|| {
            ModelError::new(format!(
                "{var:?} = {value} is not a Level (exlo = 0, lo = 1, hi = 2, exhi = 3)"
            ))
        })
}

fn saturating_i32(n: u64) -> i32 {
    i32::try_from(n).unwrap_or(i32::MAX)
}

impl FeedbackController {
    /// The outputs before the first sample (filter at rest, exlo, not triggered).
    fn initial_outputs(&self, tables: Option<&LevelTables>) -> Outputs {
        let rho_est = tables
            .and_then(|t| t.get(Level::ExLo))
            .map_or(TABLE_RHO_MAX_WAISTS * self.cavity.waist, |m| {
                m.rho_of(0.0).0
            });
        Outputs {
            drive: self.params.n_exlo,
            level: Level::ExLo,
            transmission_filtered: 0.0,
            transmission_trigger: 0.0,
            rho_est,
            rho_dot_est: 0.0,
            rho_dot_true_filtered: 0.0,
            triggered: false,
            trigger_time: f64::NAN,
            switch_count: 0,
            clamp: Clamp::None,
            clamp_count: 0,
            window_ready: false,
            cycle_length: None,
        }
    }

    /// The outputs to report now.
    fn outputs(&self) -> Outputs {
        match &self.run {
            Some(run) => run.last,
            None => self.initial_outputs(None),
        }
    }

    fn param_real(&self, var: Var) -> Option<f64> {
        let p = &self.params;
        let c = &self.cavity;
        Some(match var {
            Var::Dt => p.dt,
            Var::LowpassCutoff => p.lowpass_cutoff,
            Var::SlopeWindow => p.slope_window,
            Var::TriggerThreshold => p.trigger_threshold,
            Var::TriggerCutoff => p.trigger_cutoff,
            Var::NExlo => p.n_exlo,
            Var::NLo => p.n_lo,
            Var::NHi => p.n_hi,
            Var::NExhi => p.n_exhi,
            Var::OpenLoopPeriod => p.open_loop_period,
            Var::Lim => p.lim,
            Var::Delta => p.delta,
            Var::BoxFilter => p.box_filter,
            Var::InitialSwitchDelay => p.initial_switch_delay,
            Var::WaitOffset => p.wait_offset,
            Var::G0 => c.g0,
            Var::Kappa => c.kappa,
            Var::Gamma => c.gamma,
            Var::DetuningCavity => c.detuning_cavity,
            Var::DetuningProbe => c.detuning_probe,
            Var::Wavelength => c.wavelength,
            Var::Waist => c.waist,
            _ => return None,
        })
    }

    fn param_real_mut(&mut self, var: Var) -> Option<&mut f64> {
        let p = &mut self.params;
        let c = &mut self.cavity;
        Some(match var {
            Var::Dt => &mut p.dt,
            Var::LowpassCutoff => &mut p.lowpass_cutoff,
            Var::SlopeWindow => &mut p.slope_window,
            Var::TriggerThreshold => &mut p.trigger_threshold,
            Var::TriggerCutoff => &mut p.trigger_cutoff,
            Var::NExlo => &mut p.n_exlo,
            Var::NLo => &mut p.n_lo,
            Var::NHi => &mut p.n_hi,
            Var::NExhi => &mut p.n_exhi,
            Var::OpenLoopPeriod => &mut p.open_loop_period,
            Var::Lim => &mut p.lim,
            Var::Delta => &mut p.delta,
            Var::BoxFilter => &mut p.box_filter,
            Var::InitialSwitchDelay => &mut p.initial_switch_delay,
            Var::WaitOffset => &mut p.wait_offset,
            Var::G0 => &mut c.g0,
            Var::Kappa => &mut c.kappa,
            Var::Gamma => &mut c.gamma,
            Var::DetuningCavity => &mut c.detuning_cavity,
            Var::DetuningProbe => &mut c.detuning_probe,
            Var::Wavelength => &mut c.wavelength,
            Var::Waist => &mut c.waist,
            _ => return None,
        })
    }
}

impl Model for FeedbackController {
    type Var = Var;

    fn model_description() -> ModelDescription {
        feedback_controller::model_description()
    }

    fn new(_ctx: &InstanceContext) -> Self {
        // The layer applies the table's start values right after this.
        FeedbackController {
            params: Params::default(),
            cavity: Parameters::default(),
            transmission: 0.0,
            rho_true: 0.0,
            rho_dot_true: 0.0,
            run: None,
        }
    }

    fn get_real(&self, var: Var) -> Result<f64, ModelError> {
        if let Some(v) = self.param_real(var) {
            return Ok(v);
        }
        let o = self.outputs();
        Ok(match var {
            Var::Transmission => self.transmission,
            Var::RhoTrue => self.rho_true,
            Var::RhoDotTrue => self.rho_dot_true,
            Var::Drive => o.drive,
            Var::TransmissionFiltered => o.transmission_filtered,
            Var::TransmissionTrigger => o.transmission_trigger,
            Var::RhoEst => o.rho_est,
            Var::RhoDotEst => o.rho_dot_est,
            Var::TriggerTime => {
                if o.triggered {
                    o.trigger_time
                } else {
                    NOT_YET
                }
            }
            Var::CycleLength => o.cycle_length.unwrap_or(NOT_YET),
            Var::RhoDotTrueFiltered => o.rho_dot_true_filtered,
            _ => return Err(ModelError::wrong_type(var, "Real")),
        })
    }

    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        match var {
            Var::Transmission => self.transmission = value,
            Var::RhoTrue => self.rho_true = value,
            Var::RhoDotTrue => self.rho_dot_true = value,
            _ => match self.param_real_mut(var) {
                Some(slot) => *slot = value,
                None => return Err(ModelError::wrong_type(var, "settable Real")),
            },
        }
        Ok(())
    }

    fn get_integer(&self, var: Var) -> Result<i32, ModelError> {
        let p = &self.params;
        Ok(match var {
            Var::Strategy => p.strategy.index() as i32,
            Var::ConstantLevel => level_value(p.constant_level),
            Var::LevelHigh => level_value(p.level_high),
            Var::LevelLow => level_value(p.level_low),
            Var::Level => level_value(self.outputs().level),
            Var::SwitchCount => saturating_i32(self.outputs().switch_count),
            Var::ClampCount => saturating_i32(self.outputs().clamp_count),
            _ => return Err(ModelError::wrong_type(var, "Integer or Enumeration")),
        })
    }

    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        match var {
            Var::Strategy => {
                self.params.strategy = usize::try_from(value)
                    .ok()
                    .and_then(Strategy::from_index)
                    .ok_or_else(|| {
                        ModelError::new(format!(
                            "strategy = {value} is not a Strategy (constant = 0, open_loop = 1, \
                             naive = 2, perfect_sensing = 3, wait_cycle = 4)"
                        ))
                    })?
            }
            Var::ConstantLevel => self.params.constant_level = level_from(var, value)?,
            Var::LevelHigh => self.params.level_high = level_from(var, value)?,
            Var::LevelLow => self.params.level_low = level_from(var, value)?,
            _ => {
                return Err(ModelError::wrong_type(
                    var,
                    "settable Integer or Enumeration",
                ))
            }
        }
        Ok(())
    }

    fn get_boolean(&self, var: Var) -> Result<bool, ModelError> {
        let o = self.outputs();
        Ok(match var {
            Var::Triggered => o.triggered,
            Var::Clamped => o.clamp != Clamp::None,
            Var::WindowReady => o.window_ready,
            _ => return Err(ModelError::wrong_type(var, "Boolean")),
        })
    }

    fn setup(
        &mut self,
        _start_time: f64,
        _stop_time: Option<f64>,
        log: &Logger,
    ) -> Result<(), ModelError> {
        self.params.validate().map_err(param_error)?;
        self.cavity.validate().map_err(|e| {
            ModelError::new(format!("{e}; set it before fmi2ExitInitializationMode"))
        })?;
        let tables = build_tables(&self.params, &self.cavity, log)?;
        let last = self.initial_outputs(Some(&tables));
        let controller = Controller::new(self.params, tables).map_err(param_error)?;
        log.event(&format!(
            "strategy {:?}: {} samples per slope window, low-pass alpha = {:e}, trigger at \
             T_trig > {} photons (trigger low-pass at {} Hz, alpha = {:e})",
            self.params.strategy,
            controller.samples().slope_window,
            controller.lowpass_alpha(),
            self.params.trigger_threshold,
            self.params.trigger_cutoff,
            controller.trigger_lowpass_alpha()
        ));
        self.run = Some(Run { controller, last });
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> Result<StepOutcome, ModelError> {
        let dt = self.params.dt;
        let m = samples_per_step(h, dt).ok_or_else(|| {
            ModelError::new(format!(
                "communicationStepSize h = {h:e} s is not a whole multiple of the controller's \
                 sampling interval dt = {dt:e} s (one sample per dt); step with h = dt, or \
                 with m*dt to take m samples of the held inputs"
            ))
        })?;
        let run = self
            .run
            .as_mut()
            .ok_or_else(|| ModelError::new("do_step before initialisation"))?;
        for j in 0..m {
            let inputs = Inputs {
                time: t + j as f64 * dt,
                transmission: self.transmission,
                rho_true: self.rho_true,
                rho_dot_true: self.rho_dot_true,
            };
            let was_triggered = run.last.triggered;
            run.last = run
                .controller
                .step(&inputs)
                .map_err(|e| ModelError::new(format!("{e}; pass a finite value")))?;
            if !was_triggered && run.last.triggered {
                log.event(&format!(
                    "trigger at t = {:e} s: T_trig = {:e} photons > trigger_threshold = {} \
                     photons; level {} (drive {} photons) in force",
                    inputs.time,
                    run.last.transmission_trigger,
                    self.params.trigger_threshold,
                    run.last.level,
                    run.last.drive
                ));
            }
        }
        Ok(StepOutcome::Continue)
    }

    fn save_state(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.u8(STATE_VERSION);
        let p = &self.params;
        w.u8(p.strategy.index() as u8)
            .u8(p.constant_level.index() as u8)
            .u8(p.level_high.index() as u8)
            .u8(p.level_low.index() as u8);
        for var in REAL_PARAMETERS {
            w.f64(self.param_real(var).expect("a Real parameter"));
        }
        w.f64(self.transmission)
            .f64(self.rho_true)
            .f64(self.rho_dot_true);
        match &self.run {
            None => {
                w.bool(false);
            }
            Some(run) => {
                let mut bytes = Vec::new();
                run.controller.save(&mut bytes);
                w.bool(true).bytes(&bytes);
                let o = &run.last;
                w.f64(o.drive)
                    .u8(o.level.index() as u8)
                    .f64(o.transmission_filtered)
                    .f64(o.transmission_trigger)
                    .f64(o.rho_est)
                    .f64(o.rho_dot_est)
                    .f64(o.rho_dot_true_filtered)
                    .bool(o.triggered)
                    .f64(o.trigger_time)
                    .u64(o.switch_count)
                    .u8(match o.clamp {
                        Clamp::None => 0,
                        Clamp::AbovePeak => 1,
                        Clamp::BelowRange => 2,
                    })
                    .u64(o.clamp_count)
                    .bool(o.window_ready)
                    .bool(o.cycle_length.is_some())
                    .f64(o.cycle_length.unwrap_or(0.0));
            }
        }
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let mut r = StateReader::new(bytes);
        let version = r.u8("controller state version")?;
        if version != STATE_VERSION {
            return Err(ModelError::new(format!(
                "FMU state: controller state version {version}, this FMU reads {STATE_VERSION}"
            )));
        }
        let level = |r: &mut StateReader, what: &str| -> Result<Level, ModelError> {
            let i = r.u8(what)?;
            Level::from_index(i as usize)
                .ok_or_else(|| ModelError::new(format!("FMU state: {what} = {i} is not a level")))
        };
        let s = r.u8("strategy")?;
        self.params.strategy = Strategy::from_index(s as usize)
            .ok_or_else(|| ModelError::new(format!("FMU state: strategy {s} unknown")))?;
        self.params.constant_level = level(&mut r, "constant_level")?;
        self.params.level_high = level(&mut r, "level_high")?;
        self.params.level_low = level(&mut r, "level_low")?;
        for var in REAL_PARAMETERS {
            let v = r.f64("a Real parameter")?;
            *self.param_real_mut(var).expect("a Real parameter") = v;
        }
        self.transmission = r.f64("transmission")?;
        self.rho_true = r.f64("rho_true")?;
        self.rho_dot_true = r.f64("rho_dot_true")?;
        self.run = if r.bool("initialised flag")? {
            let controller = Controller::load(r.bytes("controller")?)
                .map_err(|e| ModelError::new(format!("FMU state: controller: {e}")))?;
            if *controller.params() != self.params {
                return Err(ModelError::new(
                    "FMU state: the controller's parameters differ from the FMU's",
                ));
            }
            let drive = r.f64("drive")?;
            let last = Outputs {
                drive,
                level: level(&mut r, "level")?,
                transmission_filtered: r.f64("transmission_filtered")?,
                transmission_trigger: r.f64("transmission_trigger")?,
                rho_est: r.f64("rho_est")?,
                rho_dot_est: r.f64("rho_dot_est")?,
                rho_dot_true_filtered: r.f64("rho_dot_true_filtered")?,
                triggered: r.bool("triggered")?,
                trigger_time: r.f64("trigger_time")?,
                switch_count: r.u64("switch_count")?,
                clamp: match r.u8("clamp")? {
                    0 => Clamp::None,
                    1 => Clamp::AbovePeak,
                    2 => Clamp::BelowRange,
                    c => return Err(ModelError::new(format!("FMU state: clamp {c} unknown"))),
                },
                clamp_count: r.u64("clamp_count")?,
                window_ready: r.bool("window_ready")?,
                cycle_length: {
                    let some = r.bool("cycle_length flag")?;
                    let v = r.f64("cycle_length")?;
                    some.then_some(v)
                },
            };
            Some(Run { controller, last })
        } else {
            None
        };
        r.finish()
    }
}

/// Every Real parameter, in the order of the FMU state.
const REAL_PARAMETERS: [Var; 22] = [
    Var::Dt,
    Var::LowpassCutoff,
    Var::SlopeWindow,
    Var::TriggerThreshold,
    Var::TriggerCutoff,
    Var::NExlo,
    Var::NLo,
    Var::NHi,
    Var::NExhi,
    Var::OpenLoopPeriod,
    Var::Lim,
    Var::Delta,
    Var::BoxFilter,
    Var::InitialSwitchDelay,
    Var::WaitOffset,
    Var::G0,
    Var::Kappa,
    Var::Gamma,
    Var::DetuningCavity,
    Var::DetuningProbe,
    Var::Wavelength,
    Var::Waist,
];

fmi2_export::export_fmu!(FeedbackController);

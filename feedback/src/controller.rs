//! The controller: one [`Controller::step`] per sample, chaining the trigger, the
//! estimators and the strategy.
//!
//! Per sample k (input time t_k):
//! 1. check the inputs are finite;
//! 2. the level that was in force while the sample was taken (the previous step's output)
//!    selects the lookup table — the transmission was measured under that drive;
//! 3. T_f = low-pass(T); ρ_est = table(T_f); box filter of ρ̇_true; T_trig = the trigger's
//!    own, slower low-pass of T (`trigger_cutoff`; it runs on every sample);
//! 4. before the trigger: if T_trig > trigger_threshold, trigger at this sample (k₀ = k,
//!    trigger_time = t_k) and put the first trapping level in force. T_f is not used here:
//!    at 100 kHz its shot noise (≈ 0.2 photons rms at the plant's default detection
//!    efficiency) dwarfs the ≈ 0.03 photon rise an atom causes at exlo;
//! 5. from the trigger sample on (k ≥ k₀, the trigger sample included), ρ_est enters the
//!    slope window. The window fills from the trigger and is never reset at later switches:
//!    resetting it at every switch (every ≈ 25–45 µs) would blind the 40 µs estimator almost
//!    permanently, and the pre-trigger samples (exlo, an atom still arriving) are not part
//!    of the trapped motion. While fewer than N samples are held, ρ̇_est is the least-squares
//!    slope of the samples held (0 with fewer than 2) and `window_ready` is false; the
//!    strategies act on ρ̇_est only once it is true;
//! 6. model_based only: from the trigger sample on, the filter of [`crate::estimator`]
//!    (the Kalman filter, or the particle filter of [`crate::particle`] with
//!    `estimator_particles` > 0, its random stream seeded from the trigger sample's index
//!    and value) steps on the raw T under the level in force during the sample (started
//!    from its prior at the trigger sample, whose T it uses as its first observation); its
//!    ρ̇ (+ ρ̈·`estimator_lead`) is the strategy's signal, ready once the filter's reported
//!    standard deviation of ρ̇ is below `lim`;
//! 7. the strategy decides the level for the next interval; the output `drive` is that
//!    level's photon number.

use crate::boxcar::BoxFilter;
use crate::error::Error;
use crate::estimator::{Estimate, Estimator, RadialModel};
use crate::lookup::{Clamp, LevelTables};
use crate::lowpass::RcLowPass;
use crate::params::{Level, Params, Samples, Strategy};
use crate::slope::LsqSlope;
use crate::strategy::Switcher;

/// Inputs of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Time of the sample \[s\] (used for `trigger_time`; all schedules count samples).
    pub time: f64,
    /// Detected transmission \[photons\]; noisy, and legally negative at low signal.
    pub transmission: f64,
    /// True radial position ρ from the plant \[m\] (checked, for diagnostics only).
    pub rho_true: f64,
    /// True radial velocity ρ̇ from the plant \[m/s\] (perfect-sensing strategy).
    pub rho_dot_true: f64,
}

/// Outputs of one sample.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outputs {
    /// Drive in force for the next interval \[photons in the empty cavity on resonance\].
    pub drive: f64,
    /// The level in force for the next interval.
    pub level: Level,
    /// Low-pass filtered transmission T_f \[photons\].
    pub transmission_filtered: f64,
    /// The trigger filter's output T_trig \[photons\] (RC low-pass at `trigger_cutoff`),
    /// the value compared with `trigger_threshold`.
    pub transmission_trigger: f64,
    /// ρ_est \[m\] from T_f through the table of the level in force during the sample.
    pub rho_est: f64,
    /// ρ̇_est \[m/s\]: least-squares slope of ρ_est over the window (0 before the trigger and
    /// with fewer than 2 samples since it).
    pub rho_dot_est: f64,
    /// Box-filtered true ρ̇ \[m/s\] (the perfect-sensing signal; mean of the samples held
    /// while the box is filling).
    pub rho_dot_true_filtered: f64,
    /// The trigger has fired (at this sample or before).
    pub triggered: bool,
    /// Time of the trigger sample \[s\]; NaN before the trigger.
    pub trigger_time: f64,
    /// Number of drive-level changes so far, the trigger's exlo→high included.
    pub switch_count: u64,
    /// Whether this sample's lookup clamped T_f to the table's range.
    pub clamp: Clamp,
    /// Number of clamped lookups so far.
    pub clamp_count: u64,
    /// The slope window holds N samples since the trigger.
    pub window_ready: bool,
    /// The most recent measured cycle length of wait-cycle \[s\], if any.
    pub cycle_length: Option<f64>,
    /// The model-based filter's estimate (model_based, from the trigger on).
    pub filter: Option<Estimate>,
}

/// The feedback controller of the paper, stepped once per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    pub(crate) params: Params,
    pub(crate) samples: Samples,
    pub(crate) tables: LevelTables,
    pub(crate) lowpass: RcLowPass,
    pub(crate) trigger_lowpass: RcLowPass,
    pub(crate) slope: LsqSlope,
    pub(crate) boxcar: BoxFilter,
    pub(crate) switcher: Switcher,
    /// Index of the next sample.
    pub(crate) k: u64,
    pub(crate) level: Level,
    pub(crate) trigger: Option<(u64, f64)>,
    pub(crate) switch_count: u64,
    pub(crate) clamp_count: u64,
    /// The model-based estimator (model_based only).
    pub(crate) estimator: Option<Estimator>,
}

impl Controller {
    /// A controller at exlo, before the trigger, with both filters at rest.
    ///
    /// `tables` must hold a T(ρ) map for every level the configuration can put in force
    /// (exlo, and the strategy's trapping levels), else [`Error::MissingTable`].
    ///
    /// The model_based strategy needs the estimator's model too: build it with
    /// [`Controller::with_model`]; here it is an [`Error::InvalidParameter`].
    pub fn new(params: Params, tables: LevelTables) -> Result<Self, Error> {
        if params.strategy == Strategy::ModelBased {
            return Err(Error::InvalidParameter {
                name: "strategy",
                value: Strategy::ModelBased.index() as f64,
                allowed: "a strategy other than model_based without a radial model \
                          (Controller::with_model, feedback::cavity::radial_model)",
            });
        }
        Self::build(params, tables, None)
    }

    /// A controller whose strategy may be model_based, with the estimator's `model`
    /// (`feedback::cavity::radial_model`), which must cover every level the strategy
    /// can put in force.
    pub fn with_model(
        params: Params,
        tables: LevelTables,
        model: RadialModel,
    ) -> Result<Self, Error> {
        for level in params.reachable_levels() {
            if model.get(level).is_none() {
                return Err(Error::MissingTable { level });
            }
        }
        let estimator = Estimator::new(
            model,
            params.dt,
            params.detection_efficiency,
            params.process_noise,
            params.estimator_particles as usize,
        )?;
        Self::build(params, tables, Some(estimator))
    }

    fn build(
        params: Params,
        tables: LevelTables,
        estimator: Option<Estimator>,
    ) -> Result<Self, Error> {
        let samples = params.validate()?;
        for level in params.reachable_levels() {
            if tables.get(level).is_none() {
                return Err(Error::MissingTable { level });
            }
        }
        Ok(Controller {
            lowpass: RcLowPass::new(params.lowpass_cutoff, params.dt),
            trigger_lowpass: RcLowPass::new(params.trigger_cutoff, params.dt),
            slope: LsqSlope::new(samples.slope_window as usize, params.dt),
            boxcar: BoxFilter::new(samples.box_filter as usize),
            switcher: Switcher::new(&params),
            params,
            samples,
            tables,
            k: 0,
            level: Level::ExLo,
            trigger: None,
            switch_count: 0,
            clamp_count: 0,
            estimator,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The durations in samples.
    pub fn samples(&self) -> &Samples {
        &self.samples
    }

    /// The per-level tables.
    pub fn tables(&self) -> &LevelTables {
        &self.tables
    }

    /// The low-pass gain α = 1 − exp(−2π f_c Δt).
    pub fn lowpass_alpha(&self) -> f64 {
        self.lowpass.alpha()
    }

    /// The trigger filter's gain α = 1 − exp(−2π f_c Δt), f_c = `trigger_cutoff`.
    pub fn trigger_lowpass_alpha(&self) -> f64 {
        self.trigger_lowpass.alpha()
    }

    /// The model-based estimator, if the controller has one.
    pub fn estimator(&self) -> Option<&Estimator> {
        self.estimator.as_ref()
    }

    /// The level in force.
    pub fn level(&self) -> Level {
        self.level
    }

    /// Index of the next sample (samples stepped so far).
    pub fn sample_index(&self) -> u64 {
        self.k
    }

    /// Index of the trigger sample, if triggered.
    pub fn trigger_index(&self) -> Option<u64> {
        self.trigger.map(|t| t.0)
    }

    /// Processes one sample and returns the outputs; a non-finite input is an
    /// [`Error::NonFiniteInput`] naming it, and leaves the state untouched.
    pub fn step(&mut self, inputs: &Inputs) -> Result<Outputs, Error> {
        for (name, value) in [
            ("time", inputs.time),
            ("transmission", inputs.transmission),
            ("rho_true", inputs.rho_true),
            ("rho_dot_true", inputs.rho_dot_true),
        ] {
            if !value.is_finite() {
                return Err(Error::NonFiniteInput { name, value });
            }
        }
        let k = self.k;
        let measured_under = self.level;
        // model_based: the filter's step first (its checks before any change), so that an
        // error leaves the controller untouched. It runs from the trigger sample on (the
        // trigger low-pass peeked), seeded from that sample's index and value.
        let mut filter = None;
        if let Some(est) = &mut self.estimator {
            let triggers = self.trigger.is_some() || {
                let mut peek = self.trigger_lowpass.clone();
                peek.push(inputs.transmission) > self.params.trigger_threshold
            };
            if triggers {
                let seed = k ^ inputs.transmission.to_bits().rotate_left(32);
                filter = Some(est.step(measured_under, inputs.transmission, seed)?);
            }
        }
        let t_f = self.lowpass.push(inputs.transmission);
        let t_trig = self.trigger_lowpass.push(inputs.transmission);
        let (rho_est, clamp) = self
            .tables
            .get(measured_under)
            .expect("tables checked at construction")
            .rho_of(t_f);
        if clamp != Clamp::None {
            self.clamp_count += 1;
        }
        let rho_dot_box = self.boxcar.push(inputs.rho_dot_true);

        let mut level = self.level;
        if self.trigger.is_none() && t_trig > self.params.trigger_threshold {
            self.trigger = Some((k, inputs.time));
            level = self.params.first_trapping_level();
            self.switcher.on_trigger(&self.params, &self.samples, k);
        }

        let mut rho_dot_est = 0.0;
        if let Some((k0, _)) = self.trigger {
            self.slope.push(rho_est);
            rho_dot_est = self.slope.slope().unwrap_or(0.0);
            let signal = match self.params.strategy {
                Strategy::PerfectSensing => self.boxcar.is_full().then_some(rho_dot_box),
                Strategy::ModelBased => filter
                    .filter(|f| f.rho_dot_sd < self.params.lim)
                    .map(|f| f.rho_dot + f.rho_ddot * self.params.estimator_lead),
                _ => self.slope.is_full().then_some(rho_dot_est),
            };
            level = self
                .switcher
                .step(&self.params, &self.samples, k, k0, level, signal);
        }
        if level != self.level {
            self.switch_count += 1;
            self.level = level;
        }
        self.k += 1;

        Ok(Outputs {
            drive: self.params.drive(self.level),
            level: self.level,
            transmission_filtered: t_f,
            transmission_trigger: t_trig,
            rho_est,
            rho_dot_est,
            rho_dot_true_filtered: rho_dot_box,
            triggered: self.trigger.is_some(),
            trigger_time: self.trigger.map_or(f64::NAN, |t| t.1),
            switch_count: self.switch_count,
            clamp,
            clamp_count: self.clamp_count,
            window_ready: self.trigger.is_some() && self.slope.is_full(),
            cycle_length: self.switcher.cycle.map(|c| c as f64 * self.params.dt),
            filter,
        })
    }
}

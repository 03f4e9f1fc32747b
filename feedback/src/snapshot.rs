//! A whole [`Controller`] (parameters, tables and state) as a plain serde value, for
//! fmi2GetFMUstate and fmi2SerializeFMUstate: the FMU encodes it with the project's one
//! codec (`fmi2_export::state`, serde + postcard). f64 values travel as their bits, so a
//! restored controller is bit-identical and continues exactly as the original would have.
//!
//! [`Controller::restore`] trusts nothing it is given: it re-validates the parameters and
//! the tables (through [`Controller::new`]), and checks every piece of state for
//! consistency with them ([`Error::Corrupt`] naming what is wrong), so a snapshot read
//! from an altered buffer is an error, never a panic or a wrong simulation.

use crate::boxcar::BoxFilter;
use crate::controller::Controller;
use crate::dd::Dd;
use crate::error::Error;
use crate::estimator::{Estimator, Filter};
use crate::lookup::{LevelTables, TransmissionMap};
use crate::params::{Level, Params};
use crate::slope::LsqSlope;
use crate::strategy::Switcher;
use serde::{Deserialize, Serialize};

/// Everything a [`Controller`] is, as data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub params: Params,
    /// The (ρ, T) samples of each level's map, in [`Level::ALL`] order.
    pub tables: [Option<Vec<(f64, f64)>>; 4],
    /// Outputs of the estimator and trigger low-passes.
    pub lowpass: f64,
    pub trigger_lowpass: f64,
    /// Ring buffer, head, length and the two double-double sums of the slope window.
    pub(crate) slope: (Vec<f64>, usize, usize, Dd, Dd),
    /// Ring buffer, head, length and sum of the box filter.
    pub(crate) boxcar: (Vec<f64>, usize, usize, Dd),
    /// The switching logic: the hysteresis (its Schmitt state) and wait-cycle's schedule.
    pub switcher: Switcher,
    pub k: u64,
    pub level: Level,
    pub trigger: Option<(u64, f64)>,
    pub switch_count: u64,
    pub clamp_count: u64,
    /// The model-based estimator: its model and filter (model_based only).
    pub estimator: Option<Estimator>,
}

fn corrupt(reason: impl Into<String>) -> Error {
    Error::Corrupt {
        reason: reason.into(),
    }
}

impl Controller {
    /// The whole controller as data.
    pub fn snapshot(&self) -> Snapshot {
        let (buf, head, len, s0, s1) = self.slope.raw();
        let (bbuf, bhead, blen, bsum) = self.boxcar.raw();
        Snapshot {
            params: self.params,
            tables: Level::ALL.map(|l| self.tables.get(l).map(|m| m.samples().collect())),
            lowpass: self.lowpass.output(),
            trigger_lowpass: self.trigger_lowpass.output(),
            slope: (buf.to_vec(), head, len, s0, s1),
            boxcar: (bbuf.to_vec(), bhead, blen, bsum),
            switcher: self.switcher.clone(),
            k: self.k,
            level: self.level,
            trigger: self.trigger,
            switch_count: self.switch_count,
            clamp_count: self.clamp_count,
            estimator: self.estimator.clone(),
        }
    }

    /// Rebuilds a controller from a [`Controller::snapshot`], checking it throughout.
    pub fn restore(s: Snapshot) -> Result<Controller, Error> {
        let mut tables = LevelTables::new();
        for (level, samples) in Level::ALL.into_iter().zip(s.tables) {
            if let Some(samples) = samples {
                tables.insert(level, TransmissionMap::from_samples(&samples)?);
            }
        }
        // Validates the parameters and the tables, and derives α, limits, sizes.
        let mut c = match &s.estimator {
            None => Controller::new(s.params, tables)?,
            Some(e) => Controller::with_model(s.params, tables, e.model.clone())?,
        };
        if let Some(e) = s.estimator {
            let built = c
                .estimator
                .as_mut()
                .expect("with_model builds the estimator");
            if (e.dt, e.eta, e.process_noise, e.particles)
                != (built.dt, built.eta, built.process_noise, built.particles)
            {
                return Err(corrupt(
                    "estimator settings differ from dt, detection_efficiency, process_noise, \
                     estimator_particles",
                ));
            }
            match &e.filter {
                None => {}
                Some(f) if !f.is_valid() => {
                    return Err(corrupt(match f {
                        Filter::Kalman(k) => format!("estimator state {:?} is not valid", k.x),
                        Filter::Particles(_) => "particle cloud is not valid (a non-finite \
                                                 value, sizes or log-weights inconsistent)"
                            .to_string(),
                    }));
                }
                Some(Filter::Kalman(_)) if e.particles > 0 => {
                    return Err(corrupt(
                        "a Kalman filter state with estimator_particles > 0",
                    ));
                }
                Some(Filter::Particles(c)) if c.len() != e.particles => {
                    return Err(corrupt(format!(
                        "{} particles, estimator_particles = {}",
                        c.len(),
                        e.particles
                    )));
                }
                Some(_) => {}
            }
            built.filter = e.filter;
        }
        // The filter states (Controller::new built both filters at their cutoffs): finite,
        // as stepping only ever feeds them finite inputs.
        for (filter, y, name) in [
            (&mut c.lowpass, s.lowpass, "low-pass"),
            (
                &mut c.trigger_lowpass,
                s.trigger_lowpass,
                "trigger low-pass",
            ),
        ] {
            if !y.is_finite() {
                return Err(corrupt(format!("{name} state {y} is not finite")));
            }
            filter.set_output(y);
        }
        let (buf, head, len, s0, s1) = s.slope;
        c.slope = LsqSlope::from_raw(c.slope.window(), s.params.dt, buf, head, len, s0, s1)
            .ok_or_else(|| corrupt("inconsistent slope window"))?;
        let (buf, head, len, sum) = s.boxcar;
        if buf.len() != c.samples.box_filter as usize {
            return Err(corrupt("box filter length does not match box_filter"));
        }
        c.boxcar = BoxFilter::from_raw(buf, head, len, sum)
            .ok_or_else(|| corrupt("inconsistent box filter"))?;
        let h = &s.switcher.hysteresis;
        if h.side.is_some() && !h.started {
            return Err(corrupt("hysteresis side set before any sample"));
        }
        let limits = Switcher::new(&s.params).hysteresis;
        if (h.upper, h.lower) != (limits.upper, limits.lower) {
            return Err(corrupt(format!(
                "hysteresis limits ({}, {}) m/s are not those of lim and delta ({}, {})",
                h.lower, h.upper, limits.lower, limits.upper
            )));
        }
        c.switcher = s.switcher;
        c.k = s.k;
        c.level = s.level;
        c.trigger = s.trigger;
        c.switch_count = s.switch_count;
        c.clamp_count = s.clamp_count;
        if c.tables.get(c.level).is_none() {
            return Err(corrupt(format!("level {} in force has no table", c.level)));
        }
        Ok(c)
    }
}

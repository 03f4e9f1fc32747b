//! `Fmi2Example.fmu`: the stochastic Dahlquist (Ornstein-Uhlenbeck) model
//! dx = (-k·x + u) dt + σ dW of [`model_description::example`], exported through
//! `fmi2-export`. It exists to test the export layer end to end: every variable kind,
//! a seeded ChaCha8 noise stream (so FMU-state restore must restore the RNG too), an
//! early end (`end_early`, `t_end`) and a panic hook (`panic_at_step`).

#![forbid(unsafe_code)]

use fmi2_export::state::{StateReader, StateWriter};
use fmi2_export::{InstanceContext, Logger, Model, ModelError, StepOutcome};
use model_description::example::{self, Var, METHOD_EULER, METHOD_EXACT};
use model_description::ModelDescription;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The example model's state. Values are set by the layer from the table's start values.
#[derive(Debug)]
pub struct Example {
    /// decay rate k [1/s]
    k: f64,
    x0: f64,
    /// noise amplitude σ [1/√s]
    sigma: f64,
    seed: i32,
    method: i32,
    end_early: bool,
    /// time of the early end \[s\]
    t_end: f64,
    panic_at_step: i32,
    /// drive u [1/s]
    u: f64,
    x: f64,
    steps: i32,
    rng: ChaCha8Rng,
}

impl Example {
    /// A standard normal deviate (Box–Muller; one draw of two uniforms per call keeps
    /// the stream position a simple function of the step count).
    fn normal(&mut self) -> f64 {
        let u1: f64 = 1.0 - self.rng.gen::<f64>(); // (0, 1]: ln is finite
        let u2: f64 = self.rng.gen();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    fn advance(&mut self, h: f64) {
        let z = if self.sigma > 0.0 { self.normal() } else { 0.0 };
        self.x = match self.method {
            METHOD_EULER => self.x + h * (-self.k * self.x + self.u) + self.sigma * h.sqrt() * z,
            _ => {
                let a = (-self.k * h).exp();
                self.x * a
                    + self.u / self.k * (1.0 - a)
                    + self.sigma * ((1.0 - a * a) / (2.0 * self.k)).sqrt() * z
            }
        };
        self.steps += 1;
    }
}

impl Model for Example {
    type Var = Var;

    fn model_description() -> ModelDescription {
        example::model_description()
    }

    fn new(_ctx: &InstanceContext) -> Self {
        Example {
            k: 0.0,
            x0: 0.0,
            sigma: 0.0,
            seed: 0,
            method: METHOD_EXACT,
            end_early: false,
            t_end: 0.0,
            panic_at_step: 0,
            u: 0.0,
            x: 0.0,
            steps: 0,
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }

    fn get_real(&self, var: Var) -> Result<f64, ModelError> {
        Ok(match var {
            Var::K => self.k,
            Var::X0 => self.x0,
            Var::Sigma => self.sigma,
            Var::TEnd => self.t_end,
            Var::U => self.u,
            Var::X => self.x,
            Var::Tau => 1.0 / self.k,
            _ => return Err(ModelError::wrong_type(var, "Real")),
        })
    }

    fn set_real(&mut self, var: Var, value: f64) -> Result<(), ModelError> {
        match var {
            Var::K => self.k = value,
            Var::X0 => self.x0 = value,
            Var::Sigma => self.sigma = value,
            Var::TEnd => self.t_end = value,
            Var::U => self.u = value,
            _ => return Err(ModelError::wrong_type(var, "settable Real")),
        }
        Ok(())
    }

    fn get_integer(&self, var: Var) -> Result<i32, ModelError> {
        Ok(match var {
            Var::Seed => self.seed,
            Var::Method => self.method,
            Var::Steps => self.steps,
            Var::PanicAtStep => self.panic_at_step,
            _ => return Err(ModelError::wrong_type(var, "Integer")),
        })
    }

    fn set_integer(&mut self, var: Var, value: i32) -> Result<(), ModelError> {
        match var {
            Var::Seed => self.seed = value,
            Var::Method => self.method = value,
            Var::PanicAtStep => self.panic_at_step = value,
            _ => return Err(ModelError::wrong_type(var, "settable Integer")),
        }
        Ok(())
    }

    fn get_boolean(&self, var: Var) -> Result<bool, ModelError> {
        match var {
            Var::EndEarly => Ok(self.end_early),
            Var::BelowHalf => Ok(self.x < 0.5 * self.x0),
            _ => Err(ModelError::wrong_type(var, "Boolean")),
        }
    }

    fn set_boolean(&mut self, var: Var, value: bool) -> Result<(), ModelError> {
        match var {
            Var::EndEarly => self.end_early = value,
            _ => return Err(ModelError::wrong_type(var, "settable Boolean")),
        }
        Ok(())
    }

    fn setup(
        &mut self,
        start_time: f64,
        _stop: Option<f64>,
        log: &Logger,
    ) -> Result<(), ModelError> {
        if self.end_early && self.t_end < start_time {
            return Err(ModelError::new(format!(
                "t_end = {} s lies before the start time {start_time} s; set t_end >= start \
                 time or end_early = false",
                self.t_end
            )));
        }
        self.x = self.x0;
        self.steps = 0;
        self.rng = ChaCha8Rng::seed_from_u64(self.seed as u64);
        log.event(&format!(
            "initialised: k = {} 1/s, x0 = {}, sigma = {}, seed = {}",
            self.k, self.x0, self.sigma, self.seed
        ));
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> Result<StepOutcome, ModelError> {
        if self.panic_at_step > 0 && self.steps + 1 == self.panic_at_step {
            panic!("panic_at_step = {} reached (test hook)", self.panic_at_step);
        }
        if self.end_early && t + h >= self.t_end {
            let rest = self.t_end - t;
            if rest > 0.0 {
                self.advance(rest);
            }
            log.event(&format!(
                "t_end = {} s reached: ending the simulation",
                self.t_end
            ));
            return Ok(StepOutcome::Terminated {
                at_time: self.t_end,
            });
        }
        self.advance(h);
        if !self.x.is_finite() {
            return Err(ModelError::new(format!(
                "x became {} at t = {} s: with method=explicitEuler, h = {h} s must be < 2/k = \
                 {} s",
                self.x,
                t + h,
                2.0 / self.k
            )));
        }
        Ok(StepOutcome::Continue)
    }

    fn save_state(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.f64(self.k)
            .f64(self.x0)
            .f64(self.sigma)
            .i32(self.seed)
            .i32(self.method)
            .bool(self.end_early)
            .f64(self.t_end)
            .i32(self.panic_at_step)
            .f64(self.u)
            .f64(self.x)
            .i32(self.steps)
            .bytes(&self.rng.get_seed())
            .u64(self.rng.get_stream())
            .u128(self.rng.get_word_pos());
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let mut r = StateReader::new(bytes);
        self.k = r.f64("k")?;
        self.x0 = r.f64("x0")?;
        self.sigma = r.f64("sigma")?;
        self.seed = r.i32("seed")?;
        self.method = r.i32("method")?;
        self.end_early = r.bool("end_early")?;
        self.t_end = r.f64("t_end")?;
        self.panic_at_step = r.i32("panic_at_step")?;
        self.u = r.f64("u")?;
        self.x = r.f64("x")?;
        self.steps = r.i32("steps")?;
        let seed: [u8; 32] = r
            .bytes("rng seed")?
            .try_into()
            .map_err(|_| ModelError::new("FMU state: the RNG seed is not 32 bytes"))?;
        self.rng = ChaCha8Rng::from_seed(seed);
        self.rng.set_stream(r.u64("rng stream")?);
        self.rng.set_word_pos(r.u128("rng position")?);
        r.finish()
    }
}

fmi2_export::export_fmu!(Example);

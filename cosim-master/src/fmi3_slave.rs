//! An FMI 3.0 Co-Simulation FMU as a [`Slave`] of the master, through `fmi3-import`: the
//! same master steps FMI 2.0 and FMI 3.0 components side by side.
//!
//! FMI 3.0's types map onto the master's: Float64 is Real, Int32 is Integer, and an
//! enumeration, which FMI 3.0 carries as Int64, is the master's Integer (its items are
//! 32-bit, as the model-description reader checks). The escape of a model is FMI 3.0's
//! `terminateSimulation` (the run ends at `lastSuccessfulTime`); a step that is not
//! completed (fmi3Discard without it) or that asks for Event Mode (never, for an
//! instance made without it) is an error: a fixed-step master cannot retry.

use crate::{Kind, Slave, SlaveError, Stepped, Value};
use fmi3_import::{Instance, Status};
use model_description::VarKind;
use std::collections::HashSet;

/// One FMI 3.0 instance driven by the master.
pub struct Fmi3Slave {
    inst: Instance,
    /// The value references of the enumerations (read and set as Int64).
    enumerations: HashSet<u32>,
}

impl std::fmt::Debug for Fmi3Slave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmi3Slave")
            .field("instance", &self.inst.name())
            .finish()
    }
}

fn slave_error(e: fmi3_import::Error, call: &str) -> SlaveError {
    SlaveError {
        call: call.into(),
        last_log: e.last_log().map(str::to_owned),
        message: e.to_string(),
    }
}

impl Fmi3Slave {
    pub fn new(inst: Instance) -> Self {
        let enumerations = inst
            .fmu()
            .model_description()
            .variables
            .iter()
            .filter(|v| matches!(v.kind, VarKind::Enumeration { .. }))
            .map(|v| v.value_reference)
            .collect();
        Fmi3Slave { inst, enumerations }
    }
    pub fn instance(&self) -> &Instance {
        &self.inst
    }

    fn integer(&self, vr: u32) -> Result<i32, SlaveError> {
        if self.enumerations.contains(&vr) {
            let mut v = [0i64];
            self.inst
                .get_int64(&[vr], &mut v)
                .map_err(|e| slave_error(e, "fmi3GetInt64"))?;
            i32::try_from(v[0]).map_err(|_| {
                SlaveError::new(
                    "fmi3GetInt64",
                    format!(
                        "the enumeration of value reference {vr} is {}, outside the 32-bit \
                         items its modelDescription declares",
                        v[0]
                    ),
                )
            })
        } else {
            let mut v = [0i32];
            self.inst
                .get_int32(&[vr], &mut v)
                .map_err(|e| slave_error(e, "fmi3GetInt32"))?;
            Ok(v[0])
        }
    }

    fn set_integer(&self, vr: u32, x: i32) -> Result<(), SlaveError> {
        if self.enumerations.contains(&vr) {
            self.inst
                .set_int64(&[vr], &[i64::from(x)])
                .map_err(|e| slave_error(e, "fmi3SetInt64"))?;
        } else {
            self.inst
                .set_int32(&[vr], &[x])
                .map_err(|e| slave_error(e, "fmi3SetInt32"))?;
        }
        Ok(())
    }
}

impl Slave for Fmi3Slave {
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), SlaveError> {
        match value {
            Value::Real(x) => self
                .inst
                .set_float64(&[vr], &[*x])
                .map(drop)
                .map_err(|e| slave_error(e, "fmi3SetFloat64")),
            Value::Integer(x) | Value::Enumeration { value: x, .. } => self.set_integer(vr, *x),
            Value::Boolean(b) => self
                .inst
                .set_boolean(&[vr], &[*b])
                .map(drop)
                .map_err(|e| slave_error(e, "fmi3SetBoolean")),
            Value::String(s) => self
                .inst
                .set_string(&[vr], &[s.as_str()])
                .map(drop)
                .map_err(|e| slave_error(e, "fmi3SetString")),
        }
    }

    fn get(&mut self, vr: u32, kind: Kind) -> Result<Value, SlaveError> {
        match kind {
            Kind::Real => {
                let mut v = [0.0];
                self.get_reals(&[vr], &mut v)?;
                Ok(Value::Real(v[0]))
            }
            Kind::Integer => self.integer(vr).map(Value::Integer),
            Kind::Boolean => {
                let mut v = [false];
                self.get_booleans(&[vr], &mut v)?;
                Ok(Value::Boolean(v[0]))
            }
            Kind::String => self
                .inst
                .get_string(&[vr])
                .map(|mut v| Value::String(v.remove(0)))
                .map_err(|e| slave_error(e, "fmi3GetString")),
        }
    }

    fn save_state(&mut self) -> Result<Vec<u8>, SlaveError> {
        let state = self
            .inst
            .get_fmu_state()
            .map_err(|e| slave_error(e, "fmi3GetFMUState"))?;
        let bytes = self.inst.serialize_fmu_state(&state);
        let freed = self.inst.free_fmu_state(state);
        let bytes = bytes.map_err(|e| slave_error(e, "fmi3SerializeFMUState"))?;
        freed.map_err(|e| slave_error(e, "fmi3FreeFMUState"))?;
        Ok(bytes)
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), SlaveError> {
        let state = self
            .inst
            .deserialize_fmu_state(bytes)
            .map_err(|e| slave_error(e, "fmi3DeserializeFMUState"))?;
        let set = self.inst.set_fmu_state(&state);
        let freed = self.inst.free_fmu_state(state);
        set.map_err(|e| slave_error(e, "fmi3SetFMUState"))?;
        freed.map_err(|e| slave_error(e, "fmi3FreeFMUState"))?;
        Ok(())
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), SlaveError> {
        self.inst
            .get_float64(vrs, out)
            .map(drop)
            .map_err(|e| slave_error(e, "fmi3GetFloat64"))
    }
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        self.inst
            .set_float64(vrs, values)
            .map(drop)
            .map_err(|e| slave_error(e, "fmi3SetFloat64"))
    }
    fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), SlaveError> {
        if vrs.iter().any(|vr| self.enumerations.contains(vr)) {
            for (&vr, o) in vrs.iter().zip(out) {
                *o = self.integer(vr)?;
            }
            return Ok(());
        }
        self.inst
            .get_int32(vrs, out)
            .map(drop)
            .map_err(|e| slave_error(e, "fmi3GetInt32"))
    }
    fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), SlaveError> {
        if vrs.iter().any(|vr| self.enumerations.contains(vr)) {
            for (&vr, &x) in vrs.iter().zip(values) {
                self.set_integer(vr, x)?;
            }
            return Ok(());
        }
        self.inst
            .set_int32(vrs, values)
            .map(drop)
            .map_err(|e| slave_error(e, "fmi3SetInt32"))
    }
    fn get_booleans(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), SlaveError> {
        self.inst
            .get_boolean(vrs, out)
            .map(drop)
            .map_err(|e| slave_error(e, "fmi3GetBoolean"))
    }
    fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), SlaveError> {
        self.inst
            .set_boolean(vrs, values)
            .map(drop)
            .map_err(|e| slave_error(e, "fmi3SetBoolean"))
    }

    fn initialize(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), SlaveError> {
        let i = &self.inst;
        let own = i.fmu().model_description().default_experiment.as_ref();
        let tolerance = tolerance.or(own.and_then(|d| d.tolerance));
        i.enter_initialization_mode(tolerance, start, stop)
            .map_err(|e| slave_error(e, "fmi3EnterInitializationMode"))?;
        i.exit_initialization_mode()
            .map_err(|e| slave_error(e, "fmi3ExitInitializationMode"))?;
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64) -> Result<Stepped, SlaveError> {
        let s = self
            .inst
            .do_step(t, h)
            .map_err(|e| slave_error(e, "fmi3DoStep"))?;
        let refuse = |why: &str| {
            Err(SlaveError {
                last_log: Some(self.inst.last_message()).filter(|m| !m.is_empty()),
                ..SlaveError::new("fmi3DoStep", why)
            })
        };
        if s.terminate_simulation {
            let at = if s.last_successful_time.is_finite() {
                s.last_successful_time.clamp(t, t + h)
            } else {
                t + h
            };
            return Ok(Stepped::Terminated { at });
        }
        if s.status == Status::Discard {
            return refuse(
                "returned fmi3Discard without terminateSimulation (the FMU could not \
                 complete the step); a fixed-step master cannot retry with a smaller step",
            );
        }
        if s.event_handling_needed {
            return refuse(
                "asked for Event Mode (eventHandlingNeeded), which this master does not use \
                 (the instance was made with eventModeUsed = false)",
            );
        }
        if s.early_return {
            return refuse("returned early, which the instance was made without allowing");
        }
        Ok(Stepped::Continue)
    }
}

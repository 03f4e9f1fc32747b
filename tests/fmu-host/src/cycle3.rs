//! The FMI 3.0 cycle, through `fmi3-import`: the same life and error paths as
//! [`crate::cycle`] in FMI 3.0's calls. Each cycle: fmi3InstantiateCoSimulation →
//! fmi3SetDebugLogging → every parameter set to its start → fmi3EnterInitializationMode
//! (with the times) → fmi3ExitInitializationMode → S × (fmi3SetFloat64 inputs,
//! fmi3DoStep, fmi3Get* outputs) with an FMU state round trip in the middle (the step
//! after the restore must repeat the original one bit for bit) → fmi3Reset → initialise
//! again → one step → fmi3Terminate → fmi3FreeInstance; then a wrong instantiationToken,
//! fmi3SetFloat64 after fmi3Terminate, fmi3GetFloat64 of an unknown value reference, a
//! state passed to fmi3FreeFMUState instead of its address, states left for
//! fmi3FreeInstance, and an instance freed without fmi3Terminate.

use crate::cycle::{dump, Tally};
use crate::info::{FmuInfo, Value};
use anyhow::{bail, ensure, Context, Result};
use fmi3_import::sys::{fmi3Error, fmi3FMUState};
use fmi3_import::{Error, Fmu, FmuState, Instance, Status};

/// The host side of one FMI 3.0 FMU.
#[derive(Debug)]
pub struct Host3<'a> {
    fmu: Fmu,
    info: &'a FmuInfo,
    enumerations: Vec<u32>,
    outputs: Vec<f64>,
    int_outputs: Vec<i32>,
    bool_outputs: Vec<bool>,
}

fn ok(inst: &Instance, what: &str, result: fmi3_import::Result<Status>) -> Result<()> {
    match result {
        Ok(Status::Ok | Status::Warning) => Ok(()),
        Ok(s) => bail!(
            "{what} returned {s:?}, expected fmi3OK:\n{}",
            dump(&inst.log())
        ),
        Err(e) => bail!("{what}: {e}; the FMU logged:\n{}", dump(&inst.log())),
    }
}

fn rejected(
    inst: &Instance,
    what: &str,
    result: fmi3_import::Result<Status>,
    needle: &str,
) -> Result<()> {
    match result {
        Err(Error::Call {
            status, last_log, ..
        }) if status == fmi3Error => {
            ensure!(
                last_log.as_deref().is_some_and(|m| m.contains(needle)),
                "{what} failed without a log line naming {needle:?}:\n{}",
                dump(&inst.log())
            );
            Ok(())
        }
        other => bail!(
            "{what} returned {other:?}, expected fmi3Error:\n{}",
            dump(&inst.log())
        ),
    }
}

impl<'a> Host3<'a> {
    pub fn new(fmu: Fmu, info: &'a FmuInfo) -> Host3<'a> {
        let enumerations = fmu
            .model_description()
            .variables
            .iter()
            .filter(|v| matches!(v.kind, model_description::VarKind::Enumeration { .. }))
            .map(|v| v.value_reference)
            .collect();
        Host3 {
            fmu,
            info,
            enumerations,
            outputs: vec![0.0; info.real_outputs.len()],
            int_outputs: vec![0; info.integer_outputs.len()],
            bool_outputs: vec![false; info.boolean_outputs.len()],
        }
    }

    fn instantiate(&self, token: Option<&str>) -> fmi3_import::Result<Instance> {
        self.fmu.instantiate_with("leak-check", true, token)
    }

    fn set_parameters(&self, inst: &Instance) -> Result<()> {
        for (vr, value) in &self.info.parameters {
            let r = match value {
                Value::Real(x) => inst.set_float64(&[*vr], &[*x]),
                Value::Integer(x) if self.enumerations.contains(vr) => {
                    inst.set_int64(&[*vr], &[i64::from(*x)])
                }
                Value::Integer(x) => inst.set_int32(&[*vr], &[*x]),
                Value::Boolean(x) => inst.set_boolean(&[*vr], &[*x]),
            };
            ok(
                inst,
                &format!("fmi3Set* of parameter vr {vr} to {value:?}"),
                r,
            )?;
        }
        Ok(())
    }

    fn initialise(&self, inst: &Instance) -> Result<()> {
        ok(
            inst,
            "fmi3EnterInitializationMode",
            inst.enter_initialization_mode(None, 0.0, None),
        )?;
        ok(
            inst,
            "fmi3ExitInitializationMode",
            inst.exit_initialization_mode(),
        )
    }

    fn read_outputs(&mut self, inst: &Instance) -> Result<()> {
        let i = self.info;
        ok(
            inst,
            "fmi3GetFloat64(outputs)",
            inst.get_float64(&i.real_outputs, &mut self.outputs),
        )?;
        for (k, &vr) in i.integer_outputs.iter().enumerate() {
            if self.enumerations.contains(&vr) {
                let mut v = [0i64];
                ok(inst, "fmi3GetInt64(output)", inst.get_int64(&[vr], &mut v))?;
                self.int_outputs[k] = v[0] as i32;
            } else {
                let mut v = [0i32];
                ok(inst, "fmi3GetInt32(output)", inst.get_int32(&[vr], &mut v))?;
                self.int_outputs[k] = v[0];
            }
        }
        ok(
            inst,
            "fmi3GetBoolean(outputs)",
            inst.get_boolean(&i.boolean_outputs, &mut self.bool_outputs),
        )?;
        if let Some(k) = self.outputs.iter().position(|x| !x.is_finite()) {
            bail!(
                "output vr {} is {} (not finite)",
                i.real_outputs[k],
                self.outputs[k]
            );
        }
        Ok(())
    }

    /// One step at sample `k`; false once the FMU asked to terminate.
    fn step(&mut self, inst: &Instance, k: u64, tally: &mut Tally) -> Result<bool> {
        for &(vr, start, bounded) in &self.info.real_inputs {
            let x = if bounded {
                start
            } else {
                start + 0.1 * (k % 7) as f64
            };
            ok(inst, "fmi3SetFloat64(input)", inst.set_float64(&[vr], &[x]))?;
        }
        let h = self.info.step;
        let s = inst
            .do_step(k as f64 * h, h)
            .map_err(|e| anyhow::anyhow!("fmi3DoStep: {e}\n{}", dump(&inst.log())))?;
        tally.steps += 1;
        if s.terminate_simulation {
            tally.discards += 1;
            return Ok(false);
        }
        ensure!(
            s.status == Status::Ok && !s.event_handling_needed && !s.early_return,
            "fmi3DoStep returned {s:?}"
        );
        self.read_outputs(inst)?;
        Ok(true)
    }

    fn state_round_trip(&mut self, inst: &Instance, k: u64, tally: &mut Tally) -> Result<bool> {
        let fmi = |what: &str, e: Error| anyhow::anyhow!("{what}: {e}\n{}", dump(&inst.log()));
        let mut saved = inst
            .get_fmu_state()
            .map_err(|e| fmi("fmi3GetFMUState", e))?;
        let result = (|| {
            ok(
                inst,
                "fmi3GetFMUState (into the same state)",
                inst.update_fmu_state(&mut saved),
            )?;
            let bytes = inst
                .serialize_fmu_state(&saved)
                .map_err(|e| fmi("fmi3SerializeFMUState", e))?;
            let copy = inst
                .deserialize_fmu_state(&bytes)
                .map_err(|e| fmi("fmi3DeserializeFMUState", e))?;
            let stepped = (|| {
                if !self.step(inst, k, tally)? {
                    return Ok(false);
                }
                let first = self.outputs.clone();
                ok(inst, "fmi3SetFMUState", inst.set_fmu_state(&copy))?;
                tally.states_restored += 1;
                ensure!(
                    self.step(inst, k, tally)?,
                    "the step from the restored state terminated, the original did not"
                );
                ensure!(
                    first
                        .iter()
                        .zip(&self.outputs)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "after fmi3SetFMUState the step at k = {k} gives other outputs"
                );
                Ok(true)
            })();
            ok(inst, "fmi3FreeFMUState(copy)", inst.free_fmu_state(copy))?;
            stepped
        })();
        ok(inst, "fmi3FreeFMUState(saved)", inst.free_fmu_state(saved))?;
        result
    }

    pub fn cycle(&mut self, steps: u64, tally: &mut Tally) -> Result<()> {
        let inst = self
            .instantiate(None)
            .context("fmi3InstantiateCoSimulation")?;
        tally.instances += 1;
        ok(
            &inst,
            "fmi3SetDebugLogging",
            inst.set_debug_logging(true, &[]),
        )?;
        self.set_parameters(&inst)?;
        self.initialise(&inst)?;
        let mut k = 0;
        let mut running = true;
        while running && k < steps {
            running = if k == steps / 2 && self.info.can_get_set_state {
                self.state_round_trip(&inst, k, tally)?
            } else {
                self.step(&inst, k, tally)?
            };
            k += 1;
        }
        ok(&inst, "fmi3Reset", inst.reset())?;
        self.set_parameters(&inst)?;
        self.initialise(&inst)?;
        self.step(&inst, 0, tally)?;
        ok(&inst, "fmi3Terminate", inst.terminate())
    }

    pub fn error_paths(&mut self, tally: &mut Tally) -> Result<()> {
        let wrong = "{00000000-0000-0000-0000-000000000000}";
        match self.instantiate(Some(wrong)) {
            Ok(_) => bail!("fmi3InstantiateCoSimulation accepted the token {wrong:?}"),
            Err(Error::Instantiate { log, .. }) => ensure!(
                log.iter().any(|r| r.message.contains("instantiationToken")),
                "a wrong token was refused without a log line naming it:\n{}",
                dump(&log)
            ),
            Err(e) => bail!("fmi3InstantiateCoSimulation with a wrong token: {e}"),
        }
        tally.errors_provoked += 1;

        let inst = self
            .instantiate(None)
            .context("fmi3InstantiateCoSimulation")?;
        tally.instances += 1;
        self.initialise(&inst)?;
        ok(&inst, "fmi3Terminate", inst.terminate())?;
        let (vr, x) = match (self.info.real_inputs.first(), self.info.parameters.first()) {
            (Some(&(vr, x, _)), _) => (vr, x),
            (None, Some((vr, Value::Real(x)))) => (*vr, *x),
            _ => (self.info.real_outputs[0], 0.0),
        };
        rejected(
            &inst,
            "fmi3SetFloat64 after fmi3Terminate",
            inst.set_float64(&[vr], &[x]),
            "fmi3SetFloat64",
        )?;
        tally.errors_provoked += 1;
        drop(inst);

        let inst = self
            .instantiate(None)
            .context("fmi3InstantiateCoSimulation")?;
        tally.instances += 1;
        self.initialise(&inst)?;
        let unknown = self.info.unknown_vr;
        rejected(
            &inst,
            &format!("fmi3GetFloat64(unknown vr {unknown})"),
            inst.get_float64(&[unknown], &mut [0.0]),
            &unknown.to_string(),
        )?;
        tally.errors_provoked += 1;
        ok(&inst, "fmi3Reset after an error", inst.reset())?;
        self.initialise(&inst)?;
        self.step(&inst, 0, tally)?;
        if self.info.can_get_set_state {
            self.misplaced_states(&inst)?;
            tally.errors_provoked += 1;
        }
        drop(inst);
        Ok(())
    }

    /// A state passed to fmi3FreeFMUState instead of its address: fmi3Error and a log
    /// line; then two states left for fmi3FreeInstance.
    fn misplaced_states(&self, inst: &Instance) -> Result<()> {
        let fmi = |what: &str, e: Error| anyhow::anyhow!("{what}: {e}\n{}", dump(&inst.log()));
        let s: FmuState = inst
            .get_fmu_state()
            .map_err(|e| fmi("fmi3GetFMUState", e))?;
        let _kept = inst
            .get_fmu_state()
            .map_err(|e| fmi("fmi3GetFMUState", e))?;
        let free = inst.fmu().functions().free_fmu_state;
        // SAFETY: deliberately the wrong argument (the state, not the address of a
        // variable holding one); the FMUs of this project look it up, never dereference it.
        let status = unsafe { free(inst.raw(), s.as_raw() as *mut fmi3FMUState) };
        let log = inst.log();
        ensure!(
            status == fmi3Error
                && log
                    .last()
                    .is_some_and(|r| r.message.contains("is an FMU state itself")),
            "fmi3FreeFMUState given the state itself returned status {status}:\n{}",
            dump(&log)
        );
        // Both states stay with the instance: fmi3FreeInstance releases them.
        Ok(())
    }
}

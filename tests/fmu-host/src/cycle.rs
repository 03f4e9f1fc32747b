//! One cycle of an importer's life with an FMU instance, plus the error paths, each step
//! checked: a status other than the expected one fails the run with the instance's log.

use crate::info::{FmuInfo, Value};
use anyhow::{bail, ensure, Context, Result};
use fmi2_import::sys::{fmi2Error, fmi2FMUstate};
use fmi2_import::{Error, Fmu, FmuState, Instance, InstanceOptions, LogRecord, Status};

/// The host side of one FMU: the loaded binary, the variables, the output buffers.
#[derive(Debug)]
pub struct Host<'a> {
    fmu: Fmu,
    info: &'a FmuInfo,
    outputs: Vec<f64>,
    int_outputs: Vec<i32>,
    bool_outputs: Vec<bool>,
}

/// Counters of what the cycles did (reported, and checked to be non-zero).
#[derive(Debug, Default, Clone, Copy)]
pub struct Tally {
    pub instances: u64,
    pub steps: u64,
    pub discards: u64,
    pub states_restored: u64,
    pub errors_provoked: u64,
}

pub(crate) fn dump(log: &[LogRecord]) -> String {
    if log.is_empty() {
        return "  (the FMU logged nothing)".into();
    }
    log.iter()
        .map(|r| format!("  [status {}, {}] {}", r.status, r.category, r.message))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Messages that were not legal printf formats (an unescaped `%`): the export layer must
/// escape them, or a C importer's vsnprintf reads garbage.
fn check_formats(log: &[LogRecord]) -> Result<()> {
    let bad: Vec<&str> = log
        .iter()
        .filter(|r| r.has_printf_directive)
        .map(|r| r.message.as_str())
        .collect();
    ensure!(
        bad.is_empty(),
        "the FMU logged messages that are not printf-safe:\n{}",
        bad.join("\n")
    );
    Ok(())
}

/// `result` must be fmi2OK (or fmi2Warning), else the run fails with `what` and the log.
fn ok(inst: &Instance, what: &str, result: fmi2_import::Result<Status>) -> Result<()> {
    match result {
        Ok(Status::Ok | Status::Warning) => Ok(()),
        Ok(s) => bail!(
            "{what} returned {s:?}, expected fmi2OK; the FMU logged:\n{}",
            dump(&inst.log())
        ),
        Err(e) => bail!("{what}: {e}; the FMU logged:\n{}", dump(&inst.log())),
    }
}

/// `result` must be an fmi2Error with a log line containing `needle`.
fn rejected(
    inst: &Instance,
    what: &str,
    result: fmi2_import::Result<Status>,
    needle: &str,
) -> Result<()> {
    match result {
        Err(e) if e.status() == Some(fmi2Error) => {
            ensure!(
                e.last_log().is_some_and(|m| m.contains(needle)),
                "{what} failed without a log line naming {needle:?}:\n{}",
                dump(&inst.log())
            );
            Ok(())
        }
        other => bail!(
            "{what} returned {other:?}, expected fmi2Error; the FMU logged:\n{}",
            dump(&inst.log())
        ),
    }
}

impl<'a> Host<'a> {
    pub fn new(fmu: Fmu, info: &'a FmuInfo) -> Host<'a> {
        Host {
            fmu,
            info,
            outputs: vec![0.0; info.real_outputs.len()],
            int_outputs: vec![0; info.integer_outputs.len()],
            bool_outputs: vec![false; info.boolean_outputs.len()],
        }
    }

    /// An instance with logging on (to exercise the logging paths as well).
    fn instantiate(&self, guid: Option<&str>) -> fmi2_import::Result<Instance> {
        self.fmu.instantiate_with(&InstanceOptions {
            name: "leak-check".into(),
            logging_on: true,
            guid: guid.map(str::to_owned),
            ..InstanceOptions::default()
        })
    }

    fn set_parameters(&self, inst: &Instance) -> Result<()> {
        for (vr, value) in &self.info.parameters {
            let r = match value {
                Value::Real(x) => inst.set_real(&[*vr], &[*x]),
                Value::Integer(x) => inst.set_integer(&[*vr], &[*x]),
                Value::Boolean(x) => inst.set_boolean(&[*vr], &[*x]),
            };
            ok(
                inst,
                &format!("fmi2Set* of parameter vr {vr} to its start {value:?}"),
                r,
            )?;
        }
        Ok(())
    }

    fn initialise(&self, inst: &Instance) -> Result<()> {
        ok(
            inst,
            "fmi2SetupExperiment",
            inst.setup_experiment(None, 0.0, None),
        )?;
        ok(
            inst,
            "fmi2EnterInitializationMode",
            inst.enter_initialization_mode(),
        )?;
        ok(
            inst,
            "fmi2ExitInitializationMode",
            inst.exit_initialization_mode(),
        )
    }

    fn set_inputs(&self, inst: &Instance, k: u64) -> Result<()> {
        for &(vr, start, bounded) in &self.info.real_inputs {
            let x = if bounded {
                start
            } else {
                start + 0.1 * (k % 7) as f64
            };
            ok(
                inst,
                &format!("fmi2SetReal(input vr {vr} = {x})"),
                inst.set_real(&[vr], &[x]),
            )?;
        }
        Ok(())
    }

    /// Reads every output into the host's buffers (one call per type, as fmpy does).
    fn read_outputs(&mut self, inst: &Instance) -> Result<()> {
        let i = self.info;
        ok(
            inst,
            "fmi2GetReal(outputs)",
            inst.get_real(&i.real_outputs, &mut self.outputs),
        )?;
        ok(
            inst,
            "fmi2GetInteger(outputs)",
            inst.get_integer(&i.integer_outputs, &mut self.int_outputs),
        )?;
        ok(
            inst,
            "fmi2GetBoolean(outputs)",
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

    /// One step at sample `k`: inputs, fmi2DoStep, outputs. Returns false once the FMU
    /// discarded (the plant's atom escaped: the run has ended).
    fn step(&mut self, inst: &Instance, k: u64, tally: &mut Tally) -> Result<bool> {
        self.set_inputs(inst, k)?;
        let h = self.info.step;
        let r = inst.do_step(k as f64 * h, h, true);
        tally.steps += 1;
        if let Ok(Status::Discard) = r {
            tally.discards += 1;
            return Ok(false);
        }
        ok(inst, &format!("fmi2DoStep(t = {k}·{h:e}, h = {h:e})"), r)?;
        self.read_outputs(inst)?;
        Ok(true)
    }

    /// Step `k` with an FMU state round trip: save (twice into one state) → serialize →
    /// deserialize, step, restore the deserialized copy and step `k` again, which must
    /// repeat the first outputs bit for bit; frees both states (the FMU must set them to
    /// NULL). Returns false once the FMU discarded.
    fn state_round_trip(&mut self, inst: &Instance, k: u64, tally: &mut Tally) -> Result<bool> {
        let mut states: Vec<(&str, FmuState)> = Vec::new();
        let result = self.round_trip(inst, k, tally, &mut states);
        for (name, s) in states {
            ok(
                inst,
                &format!("fmi2FreeFMUstate({name})"),
                inst.free_fmu_state(s),
            )?;
        }
        result
    }

    fn round_trip(
        &mut self,
        inst: &Instance,
        k: u64,
        tally: &mut Tally,
        states: &mut Vec<(&'static str, FmuState)>,
    ) -> Result<bool> {
        let fmi = |what: &str, e: Error| anyhow::anyhow!("{what}: {e}\n{}", dump(&inst.log()));
        let saved = inst
            .get_fmu_state()
            .map_err(|e| fmi("fmi2GetFMUstate", e))?;
        states.push(("saved", saved));
        // Again into the same state: the FMU must reuse (not leak) the object.
        ok(
            inst,
            "fmi2GetFMUstate (into the same state)",
            inst.update_fmu_state(&mut states[0].1),
        )?;
        if !self.info.can_serialize_state {
            return self.step(inst, k, tally);
        }
        let size = inst
            .serialized_fmu_state_size(&states[0].1)
            .map_err(|e| fmi("fmi2SerializedFMUstateSize", e))?;
        ensure!(size > 0, "fmi2SerializedFMUstateSize reported 0 bytes");
        let bytes = inst
            .serialize_fmu_state(&states[0].1)
            .map_err(|e| fmi("fmi2SerializeFMUstate", e))?;
        let copy = inst
            .deserialize_fmu_state(&bytes)
            .map_err(|e| fmi("fmi2DeSerializeFMUstate", e))?;
        states.push(("deserialized", copy));
        drop(bytes);
        if !self.step(inst, k, tally)? {
            return Ok(false);
        }
        let first = self.outputs.clone();
        ok(inst, "fmi2SetFMUstate", inst.set_fmu_state(&states[1].1))?;
        tally.states_restored += 1;
        if !self.step(inst, k, tally)? {
            bail!("the step from the restored state discarded, the original did not");
        }
        if let Some(j) = (0..first.len()).find(|&j| first[j].to_bits() != self.outputs[j].to_bits())
        {
            bail!(
                "after fmi2SetFMUstate the step at k = {k} gives output vr {} = {:e}, the \
                 step from the original point gave {:e}",
                self.info.real_outputs[j],
                self.outputs[j],
                first[j]
            );
        }
        Ok(true)
    }

    /// One full cycle: instantiate → parameters → initialise → `steps` steps (with an FMU
    /// state round trip in the middle) → reset → initialise → one step → terminate → free.
    pub fn cycle(&mut self, steps: u64, tally: &mut Tally) -> Result<()> {
        let inst = self.instantiate(None).context("fmi2Instantiate")?;
        tally.instances += 1;
        ok(
            &inst,
            "fmi2SetDebugLogging",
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
        ok(&inst, "fmi2Reset", inst.reset())?;
        self.set_parameters(&inst)?;
        self.initialise(&inst)?;
        self.step(&inst, 0, tally)?;
        ok(&inst, "fmi2Terminate", inst.terminate())?;
        check_formats(&inst.log())
    }

    /// The error paths, each of which must fail cleanly with a log line and leave nothing
    /// behind: a wrong GUID, a set in the wrong state, an unknown value reference, an FMU
    /// state handed to fmi2FreeFMUstate instead of its address, FMU states left to
    /// fmi2FreeInstance, and an instance freed without fmi2Terminate.
    pub fn error_paths(&mut self, tally: &mut Tally) -> Result<()> {
        let wrong = "{00000000-0000-0000-0000-000000000000}";
        match self.instantiate(Some(wrong)) {
            Ok(_) => bail!("fmi2Instantiate accepted the wrong GUID {wrong:?}"),
            Err(Error::Instantiate { log, .. }) => {
                ensure!(
                    log.iter().any(|r| r.message.contains("GUID")),
                    "fmi2Instantiate rejected a wrong GUID without a log line naming it:\n{}",
                    dump(&log)
                );
                check_formats(&log)?;
            }
            Err(e) => bail!("fmi2Instantiate with a wrong GUID: {e}"),
        }
        tally.errors_provoked += 1;

        // A set after fmi2Terminate (state Terminated: no fmi2Set* allowed).
        let inst = self.instantiate(None).context("fmi2Instantiate")?;
        tally.instances += 1;
        self.initialise(&inst)?;
        ok(&inst, "fmi2Terminate", inst.terminate())?;
        let (vr, x) = match (self.info.real_inputs.first(), self.info.parameters.first()) {
            (Some(&(vr, x, _)), _) => (vr, x),
            (None, Some((vr, Value::Real(x)))) => (*vr, *x),
            _ => (self.info.real_outputs[0], 0.0),
        };
        rejected(
            &inst,
            "fmi2SetReal after fmi2Terminate",
            inst.set_real(&[vr], &[x]),
            "fmi2SetReal",
        )?;
        tally.errors_provoked += 1;
        check_formats(&inst.log())?;
        drop(inst);

        // An unknown value reference, then fmi2Reset out of the Error state and a free
        // without fmi2Terminate (an importer aborting a run).
        let inst = self.instantiate(None).context("fmi2Instantiate")?;
        tally.instances += 1;
        self.initialise(&inst)?;
        let unknown = self.info.unknown_vr;
        let mut out = [0.0];
        rejected(
            &inst,
            &format!("fmi2GetReal(unknown vr {unknown})"),
            inst.get_real(&[unknown], &mut out),
            &unknown.to_string(),
        )?;
        tally.errors_provoked += 1;
        ok(&inst, "fmi2Reset after an error", inst.reset())?;
        self.initialise(&inst)?;
        self.step(&inst, 0, tally)?;
        if self.info.can_get_set_state {
            self.misplaced_states(&inst)?;
            tally.errors_provoked += 1;
        }
        check_formats(&inst.log())?;
        drop(inst);
        Ok(())
    }

    /// An FMU state passed to fmi2FreeFMUstate itself instead of its address (a mistake
    /// some importers make): fmi2Error and a log line, not a crash; then two states are
    /// left for fmi2FreeInstance to release (valgrind judges that they are).
    fn misplaced_states(&self, inst: &Instance) -> Result<()> {
        let fmi = |what: &str, e: Error| anyhow::anyhow!("{what}: {e}\n{}", dump(&inst.log()));
        let s = inst
            .get_fmu_state()
            .map_err(|e| fmi("fmi2GetFMUstate", e))?;
        let _kept = inst
            .get_fmu_state()
            .map_err(|e| fmi("fmi2GetFMUstate", e))?;
        let free = inst.fmu().functions().free_fmu_state;
        // SAFETY: deliberately the wrong argument: the FMU state instead of the address of
        // a variable holding one. The FMUs of this project look it up in their registry of
        // states and never dereference it; that is what this call checks.
        let status = unsafe { free(inst.raw(), s.as_raw() as *mut fmi2FMUstate) };
        let log = inst.log();
        ensure!(
            status == fmi2Error
                && log
                    .last()
                    .is_some_and(|r| r.message.contains("is an FMU state itself")),
            "fmi2FreeFMUstate given the state itself returned status {status}, expected \
             fmi2Error with a log line:\n{}",
            dump(&log)
        );
        Ok(())
    }
}

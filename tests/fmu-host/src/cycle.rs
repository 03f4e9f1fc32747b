//! One cycle of an importer's life with an FMU instance, plus the error paths, each step
//! checked: a status other than the expected one fails the run with the instance's log.

use crate::dl::{Api, CallbackFunctions, Component, FmuState, DISCARD, ERROR, OK, WARNING};
use crate::unpack::{FmuInfo, Value};
use anyhow::{bail, ensure, Context, Result};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::ptr::null_mut;
use std::sync::Mutex;

/// What the logger recorded for one instance: (status, category, message).
#[derive(Debug, Default)]
pub struct Log {
    entries: Mutex<Vec<(c_int, String, String)>>,
}

impl Log {
    fn clear(&self) {
        self.lock().clear();
    }
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<(c_int, String, String)>> {
        self.entries.lock().unwrap_or_else(|e| e.into_inner())
    }
    fn any(&self, pred: impl Fn(&str) -> bool) -> bool {
        self.lock().iter().any(|(_, _, m)| pred(m))
    }
    fn dump(&self) -> String {
        let entries = self.lock();
        if entries.is_empty() {
            return "  (the FMU logged nothing)".into();
        }
        entries
            .iter()
            .map(|(s, c, m)| format!("  [status {s}, {c}] {m}"))
            .collect::<Vec<_>>()
            .join("\n")
    }
    /// Messages that were not legal printf formats (an unescaped `%`): the export layer
    /// must escape them, or a C importer's vsnprintf reads garbage.
    fn bad_formats(&self) -> Vec<String> {
        self.lock()
            .iter()
            .filter(|(_, _, m)| m.starts_with(BAD_FORMAT))
            .map(|(_, _, m)| m.clone())
            .collect()
    }
}

const BAD_FORMAT: &str = "BAD FORMAT (printf directive): ";

/// The logger, non-variadic as fmpy declares it (see [`crate::dl::LoggerFn`]). It must not
/// panic (it cannot unwind into the FMU): a bad format is recorded and checked later.
unsafe extern "C" fn record(
    env: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
) {
    if env.is_null() || format.is_null() {
        return;
    }
    // SAFETY: env is the `&Log` the host put into the callbacks, alive until after
    // fmi2FreeInstance; the strings are NUL-terminated (FMI calling convention).
    unsafe {
        let log = &*(env as *const Log);
        let category = if category.is_null() {
            String::new()
        } else {
            CStr::from_ptr(category).to_string_lossy().into_owned()
        };
        let format = CStr::from_ptr(format).to_string_lossy();
        let message = if format.replace("%%", "").contains('%') {
            format!("{BAD_FORMAT}{format}")
        } else {
            format.replace("%%", "%")
        };
        log.lock().push((status, category, message));
    }
}

/// The host side of one FMU: the API, the variables, and the logger's callbacks.
#[derive(Debug)]
pub struct Host<'a> {
    api: Api,
    info: &'a FmuInfo,
    guid: CString,
    resource_uri: CString,
    /// Boxed so the callbacks' environment pointer stays valid while `Host` moves.
    log: Box<Log>,
    callbacks: Box<CallbackFunctions>,
    outputs: Vec<f64>,
    int_outputs: Vec<c_int>,
    bool_outputs: Vec<c_int>,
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

unsafe extern "C" fn host_calloc(n: usize, size: usize) -> *mut c_void {
    // SAFETY: plain libc calloc (fmpy passes calloc/free too).
    unsafe { libc::calloc(n, size) }
}

unsafe extern "C" fn host_free(p: *mut c_void) {
    // SAFETY: p is null or from host_calloc.
    unsafe { libc::free(p) }
}

/// A live instance; freed on drop so an early `?` cannot leak it (that would be the
/// host's leak, not the FMU's).
struct Instance {
    c: Component,
    free: unsafe extern "C" fn(Component),
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: c came from fmi2Instantiate of the library `free` belongs to (loaded
        // while the Host lives) and is freed once.
        unsafe { (self.free)(self.c) }
    }
}

impl<'a> Host<'a> {
    pub fn new(api: Api, info: &'a FmuInfo) -> Result<Host<'a>> {
        let log: Box<Log> = Box::default();
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(record),
            allocate_memory: Some(host_calloc),
            free_memory: Some(host_free),
            step_finished: None,
            component_environment: &*log as *const Log as *mut c_void,
        });
        Ok(Host {
            api,
            info,
            guid: CString::new(info.guid.as_str())?,
            resource_uri: CString::new(info.resource_uri.as_str())?,
            log,
            callbacks,
            outputs: vec![0.0; info.real_outputs.len()],
            int_outputs: vec![0; info.integer_outputs.len()],
            bool_outputs: vec![0; info.boolean_outputs.len()],
        })
    }

    /// The returned instance must be dropped before `self` (the logger's environment
    /// points into `self.log`): every caller drops it within the same method.
    fn instantiate(&self, guid: &CStr) -> Option<Instance> {
        // SAFETY: NUL-terminated strings and a callbacks struct laid out as
        // fmi2CallbackFunctions, all alive for the call; the FMU copies what it keeps,
        // except the environment pointer, which points into `self.log` (alive as long
        // as the returned Instance, see above).
        let c = unsafe {
            (self.api.instantiate)(
                c"leak-check".as_ptr(),
                1, // fmi2CoSimulation
                guid.as_ptr(),
                self.resource_uri.as_ptr(),
                &*self.callbacks,
                0,
                1, // loggingOn: exercise the logging paths as well
            )
        };
        (!c.is_null()).then_some(Instance {
            c,
            free: self.api.free_instance,
        })
    }

    /// `call` must return `want`, else the run fails with `what` and the log.
    fn expect(&self, what: &str, got: c_int, want: c_int) -> Result<()> {
        if got != want {
            bail!(
                "{what} returned status {got}, expected {want}; the FMU logged:\n{}",
                self.log.dump()
            );
        }
        Ok(())
    }

    fn expect_ok(&self, what: &str, got: c_int) -> Result<()> {
        if got == WARNING {
            return Ok(());
        }
        self.expect(what, got, OK)
    }

    fn set_parameters(&self, inst: &Instance) -> Result<()> {
        for (vr, value) in &self.info.parameters {
            // SAFETY: one value reference and one value of the matching type.
            let status = unsafe {
                match value {
                    Value::Real(x) => (self.api.set_real)(inst.c, vr, 1, x),
                    Value::Integer(x) => (self.api.set_integer)(inst.c, vr, 1, x),
                    Value::Boolean(x) => (self.api.set_boolean)(inst.c, vr, 1, &c_int::from(*x)),
                }
            };
            self.expect_ok(
                &format!("fmi2Set* of parameter vr {vr} to its start {value:?}"),
                status,
            )?;
        }
        Ok(())
    }

    fn initialise(&self, inst: &Instance) -> Result<()> {
        // SAFETY: a live instance.
        unsafe {
            self.expect_ok(
                "fmi2SetupExperiment",
                (self.api.setup_experiment)(inst.c, 0, 0.0, 0.0, 0, 0.0),
            )?;
            self.expect_ok(
                "fmi2EnterInitializationMode",
                (self.api.enter_initialization_mode)(inst.c),
            )?;
            self.expect_ok(
                "fmi2ExitInitializationMode",
                (self.api.exit_initialization_mode)(inst.c),
            )
        }
    }

    fn set_inputs(&self, inst: &Instance, k: u64) -> Result<()> {
        for &(vr, start, bounded) in &self.info.real_inputs {
            let x = if bounded {
                start
            } else {
                start + 0.1 * (k % 7) as f64
            };
            // SAFETY: one value reference and one value.
            let status = unsafe { (self.api.set_real)(inst.c, &vr, 1, &x) };
            self.expect_ok(&format!("fmi2SetReal(input vr {vr} = {x})"), status)?;
        }
        Ok(())
    }

    /// Reads every output into the host's buffers (one call per type, as fmpy does).
    fn read_outputs(&mut self, c: Component) -> Result<()> {
        let i = self.info;
        // SAFETY: vrs and buffers have the same length n.
        let (r, n, b) = unsafe {
            (
                (self.api.get_real)(
                    c,
                    i.real_outputs.as_ptr(),
                    i.real_outputs.len(),
                    self.outputs.as_mut_ptr(),
                ),
                (self.api.get_integer)(
                    c,
                    i.integer_outputs.as_ptr(),
                    i.integer_outputs.len(),
                    self.int_outputs.as_mut_ptr(),
                ),
                (self.api.get_boolean)(
                    c,
                    i.boolean_outputs.as_ptr(),
                    i.boolean_outputs.len(),
                    self.bool_outputs.as_mut_ptr(),
                ),
            )
        };
        self.expect_ok("fmi2GetReal(outputs)", r)?;
        self.expect_ok("fmi2GetInteger(outputs)", n)?;
        self.expect_ok("fmi2GetBoolean(outputs)", b)?;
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
        // SAFETY: a live instance.
        let status = unsafe { (self.api.do_step)(inst.c, k as f64 * h, h, 1) };
        tally.steps += 1;
        if status == DISCARD {
            tally.discards += 1;
            return Ok(false);
        }
        self.expect_ok(&format!("fmi2DoStep(t = {k}·{h:e}, h = {h:e})"), status)?;
        self.read_outputs(inst.c)?;
        Ok(true)
    }

    /// Step `k` with an FMU state round trip: save → serialize → deserialize, step, restore
    /// the deserialized copy and step `k` again, which must repeat the first outputs bit
    /// for bit; frees both states. Returns false once the FMU discarded.
    fn state_round_trip(&mut self, inst: &Instance, k: u64, tally: &mut Tally) -> Result<bool> {
        let api = self.api;
        let mut saved: FmuState = null_mut();
        let mut copy: FmuState = null_mut();
        // SAFETY (whole block): a live instance; state pointers are null or states this
        // FMU returned, each freed exactly once below; `bytes` has the size the FMU
        // reported.
        let result = unsafe {
            (|| -> Result<bool> {
                self.expect_ok("fmi2GetFMUstate", (api.get_fmu_state)(inst.c, &mut saved))?;
                // Again into the same slot: the FMU must reuse (not leak) the object.
                self.expect_ok(
                    "fmi2GetFMUstate (into the same state)",
                    (api.get_fmu_state)(inst.c, &mut saved),
                )?;
                if !self.info.can_serialize_state {
                    return self.step(inst, k, tally);
                }
                let mut size = 0usize;
                self.expect_ok(
                    "fmi2SerializedFMUstateSize",
                    (api.serialized_fmu_state_size)(inst.c, saved, &mut size),
                )?;
                ensure!(size > 0, "fmi2SerializedFMUstateSize reported 0 bytes");
                let mut bytes = vec![0u8; size];
                self.expect_ok(
                    "fmi2SerializeFMUstate",
                    (api.serialize_fmu_state)(inst.c, saved, bytes.as_mut_ptr(), size),
                )?;
                self.expect_ok(
                    "fmi2DeSerializeFMUstate",
                    (api.deserialize_fmu_state)(inst.c, bytes.as_ptr(), size, &mut copy),
                )?;
                drop(bytes);
                if !self.step(inst, k, tally)? {
                    return Ok(false);
                }
                let first = self.outputs.clone();
                self.expect_ok("fmi2SetFMUstate", (api.set_fmu_state)(inst.c, copy))?;
                tally.states_restored += 1;
                if !self.step(inst, k, tally)? {
                    bail!("the step from the restored state discarded, the original did not");
                }
                if let Some(j) =
                    (0..first.len()).find(|&j| first[j].to_bits() != self.outputs[j].to_bits())
                {
                    bail!(
                        "after fmi2SetFMUstate the step at k = {k} gives output vr {} = {:e}, \
                         the step from the original point gave {:e}",
                        self.info.real_outputs[j],
                        self.outputs[j],
                        first[j]
                    );
                }
                Ok(true)
            })()
        };
        for (name, s) in [("saved", &mut saved), ("deserialized", &mut copy)] {
            if !s.is_null() {
                // SAFETY: a state of this FMU, freed once (the FMU nulls the slot).
                let status = unsafe { (api.free_fmu_state)(inst.c, s) };
                self.expect_ok(&format!("fmi2FreeFMUstate({name})"), status)?;
                ensure!(
                    s.is_null(),
                    "fmi2FreeFMUstate did not set the {name} state to NULL"
                );
            }
        }
        result
    }

    /// One full cycle: instantiate → parameters → initialise → `steps` steps (with an FMU
    /// state round trip in the middle) → reset → initialise → one step → terminate → free.
    pub fn cycle(&mut self, steps: u64, tally: &mut Tally) -> Result<()> {
        self.log.clear();
        let guid = self.guid.clone();
        let inst = self.instantiate(&guid).with_context(|| {
            format!(
                "fmi2Instantiate returned NULL; the FMU logged:\n{}",
                self.log.dump()
            )
        })?;
        tally.instances += 1;
        // SAFETY: a live instance; n = 0 categories means all.
        let status = unsafe { (self.api.set_debug_logging)(inst.c, 1, 0, std::ptr::null()) };
        self.expect_ok("fmi2SetDebugLogging", status)?;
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
        // SAFETY: a live instance.
        let status = unsafe { (self.api.reset)(inst.c) };
        self.expect_ok("fmi2Reset", status)?;
        self.set_parameters(&inst)?;
        self.initialise(&inst)?;
        self.step(&inst, 0, tally)?;
        // SAFETY: a live instance.
        let status = unsafe { (self.api.terminate)(inst.c) };
        self.expect_ok("fmi2Terminate", status)?;
        drop(inst);
        self.check_formats()
    }

    /// The error paths, each of which must fail cleanly with a log line and leave nothing
    /// behind: a wrong GUID, a set in the wrong state, an unknown value reference, and an
    /// instance freed without fmi2Terminate.
    pub fn error_paths(&mut self, tally: &mut Tally) -> Result<()> {
        self.log.clear();
        let wrong = c"{00000000-0000-0000-0000-000000000000}";
        if let Some(inst) = self.instantiate(wrong) {
            drop(inst);
            bail!("fmi2Instantiate accepted the wrong GUID {wrong:?}");
        }
        ensure!(
            self.log.any(|m| m.contains("GUID")),
            "fmi2Instantiate rejected a wrong GUID without a log line naming it:\n{}",
            self.log.dump()
        );
        tally.errors_provoked += 1;

        // A set after fmi2Terminate (state Terminated: no fmi2Set* allowed).
        self.log.clear();
        let guid = self.guid.clone();
        let inst = self
            .instantiate(&guid)
            .with_context(|| format!("fmi2Instantiate returned NULL:\n{}", self.log.dump()))?;
        tally.instances += 1;
        self.initialise(&inst)?;
        // SAFETY: a live instance.
        let status = unsafe { (self.api.terminate)(inst.c) };
        self.expect_ok("fmi2Terminate", status)?;
        let (vr, x) = match (self.info.real_inputs.first(), self.info.parameters.first()) {
            (Some(&(vr, x, _)), _) => (vr, x),
            (None, Some((vr, Value::Real(x)))) => (*vr, *x),
            _ => (self.info.real_outputs[0], 0.0),
        };
        // SAFETY: one value reference and one value.
        let status = unsafe { (self.api.set_real)(inst.c, &vr, 1, &x) };
        self.expect("fmi2SetReal after fmi2Terminate", status, ERROR)?;
        ensure!(
            self.log.any(|m| m.contains("fmi2SetReal")),
            "fmi2SetReal in the wrong state failed without a log line naming it:\n{}",
            self.log.dump()
        );
        tally.errors_provoked += 1;
        drop(inst);

        // An unknown value reference, then fmi2Reset out of the Error state and a free
        // without fmi2Terminate (an importer aborting a run).
        self.log.clear();
        let inst = self
            .instantiate(&guid)
            .with_context(|| format!("fmi2Instantiate returned NULL:\n{}", self.log.dump()))?;
        tally.instances += 1;
        self.initialise(&inst)?;
        let unknown = self.info.unknown_vr;
        let mut out = 0.0;
        // SAFETY: one value reference and one slot.
        let status = unsafe { (self.api.get_real)(inst.c, &unknown, 1, &mut out) };
        self.expect(&format!("fmi2GetReal(unknown vr {unknown})"), status, ERROR)?;
        ensure!(
            self.log.any(|m| m.contains(&unknown.to_string())),
            "fmi2GetReal of unknown vr {unknown} failed without a log line naming it:\n{}",
            self.log.dump()
        );
        tally.errors_provoked += 1;
        // SAFETY: a live instance.
        let status = unsafe { (self.api.reset)(inst.c) };
        self.expect_ok("fmi2Reset after an error", status)?;
        self.initialise(&inst)?;
        self.step(&inst, 0, tally)?;
        drop(inst);
        self.check_formats()
    }

    fn check_formats(&self) -> Result<()> {
        let bad = self.log.bad_formats();
        ensure!(
            bad.is_empty(),
            "the FMU logged messages that are not printf-safe:\n{}",
            bad.join("\n")
        );
        Ok(())
    }
}

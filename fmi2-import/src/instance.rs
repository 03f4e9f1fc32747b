//! [`Instance`]: one FMU instance behind a safe API, with its log.

use crate::error::{Error, Result, Status};
use crate::fmu::Fmu;
use crate::foreign_str::{self, ForeignStr};
use crate::logger::{logger_fn, LogRecord, Registration};
use fmi2_sys::*;
use std::ffi::{c_int, CString};
use std::ptr::null_mut;

/// How to instantiate. The defaults are an importer's usual call; the overrides of the
/// GUID and the FMU type exist to test an FMU's checks.
#[derive(Clone, Debug)]
pub struct InstanceOptions {
    pub name: String,
    pub visible: bool,
    /// `loggingOn` (debug logging; errors are logged anyway by FMUs of this project).
    pub logging_on: bool,
    /// `fmuResourceLocation`; `None` is the archive's `resources/` URI (or NULL for an
    /// FMU made with [`Fmu::from_parts`]).
    pub resource_location: Option<String>,
    /// `fmuGUID`; `None` is the model description's.
    pub guid: Option<String>,
    pub fmu_type: fmi2Type,
    /// How many of the latest log lines the instance keeps.
    pub log_capacity: usize,
}

impl Default for InstanceOptions {
    fn default() -> Self {
        InstanceOptions {
            name: "instance".into(),
            visible: false,
            logging_on: false,
            resource_location: None,
            guid: None,
            fmu_type: fmi2CoSimulation,
            log_capacity: 1000,
        }
    }
}

/// A saved FMU state of one instance. Free it with [`Instance::free_fmu_state`]; a
/// state not freed is released by the FMU with its instance (`fmi2FreeInstance`).
#[derive(Debug)]
pub struct FmuState {
    state: fmi2FMUstate,
    owner: fmi2Component,
}

impl FmuState {
    /// The raw `fmi2FMUstate`.
    pub fn as_raw(&self) -> fmi2FMUstate {
        self.state
    }
}

/// One FMU instance; `fmi2FreeInstance` on drop. It may move to another thread, but is
/// used by one thread at a time (it is not `Sync`), as FMI 2.0 requires.
#[derive(Debug)]
pub struct Instance {
    c: fmi2Component,
    name: String,
    /// The log, registered with the logger (its token is the `componentEnvironment`)
    /// until after fmi2FreeInstance: fields drop after `Drop::drop`.
    log: Registration,
    /// The FMU may keep the pointer until fmi2FreeInstance.
    _callbacks: Box<fmi2CallbackFunctions>,
    fmu: Fmu,
}

// SAFETY: the component is owned by this value alone and never used concurrently (no
// `Sync`); the FMU keeps no thread affinity (FMUs of this project keep no thread-local
// state, and FMI 2.0 allows calling an instance from the thread the importer chooses).
// The log is a Mutex and an atomic, shared with the logger's registry.
unsafe impl Send for Instance {}

impl Drop for Instance {
    fn drop(&mut self) {
        // Lines logged during the free with a foreign environment are this instance's.
        let _in_call = self.log.enter_call();
        // SAFETY: a live component of this library (kept loaded by `self.fmu`), freed
        // exactly once; the log's registration and the callbacks outlive the call.
        unsafe { (self.fmu.functions().free_instance)(self.c) }
    }
}

/// The longest string value [`Instance::get_string`] reads (16 MiB): a longer one, or
/// one without a NUL in readable memory of that length, is an error.
pub const MAX_STRING_VALUE: usize = 16 << 20;

/// How a string the FMU returned is broken, for an error message.
/// A string an FMU returned, copied (invalid UTF-8 replaced), or what is wrong with it:
/// a NULL pointer, one into unreadable memory, or no NUL in its first
/// [`MAX_STRING_VALUE`] bytes.
fn returned_string(p: fmi2String) -> std::result::Result<String, String> {
    match foreign_str::read(p, MAX_STRING_VALUE) {
        ForeignStr::Text {
            bytes,
            truncated: false,
        } => Ok(String::from_utf8_lossy(&bytes).into_owned()),
        ForeignStr::Null => Err("a NULL string".into()),
        ForeignStr::Unreadable(address) => Err(format!(
            "a string pointer into unreadable memory ({address:#x})"
        )),
        ForeignStr::Text { .. } => Err(format!(
            "a string without a NUL in its first {MAX_STRING_VALUE} bytes"
        )),
    }
}

fn c_string(call: &'static str, what: &str, s: &str) -> Result<CString> {
    CString::new(s).map_err(|_| Error::Argument {
        call,
        what: format!("{what} {s:?} contains a NUL byte"),
    })
}

/// A successful fmi2GetFMUstate or fmi2DeSerializeFMUstate must have set the state.
fn handed_out(call: &'static str, state: &FmuState) -> Result<()> {
    if state.state.is_null() {
        return Err(Error::Protocol {
            call,
            what: "returned success but no state (NULL)".into(),
        });
    }
    Ok(())
}

#[inline]
fn same_len(call: &'static str, vrs: usize, values: usize) -> Result<()> {
    if vrs == values {
        Ok(())
    } else {
        Err(lengths_differ(call, vrs, values))
    }
}

#[cold]
#[inline(never)]
fn lengths_differ(call: &'static str, vrs: usize, values: usize) -> Error {
    Error::Argument {
        call,
        what: format!("{vrs} value references but {values} values"),
    }
}

/// The calls that take the instance alone; the method is named after the table's field.
macro_rules! no_argument_calls {
    ($($field:ident $name:literal;)*) => {
        $(
            #[doc = concat!("`", $name, "`.")]
            pub fn $field(&self) -> Result<Status> {
                self.call($name, |f, c| {
                    // SAFETY: a live instance of this library.
                    unsafe { (f.$field)(c) }
                })
            }
        )*
    };
}

impl Instance {
    pub(crate) fn new(fmu: Fmu, o: &InstanceOptions) -> Result<Instance> {
        const CALL: &str = "fmi2Instantiate";
        let name = c_string(CALL, "instanceName", &o.name)?;
        let guid = c_string(CALL, "fmuGUID", o.guid.as_deref().unwrap_or(fmu.guid()))?;
        let resources = o
            .resource_location
            .as_deref()
            .or(fmu.resource_uri())
            .map(|r| c_string(CALL, "fmuResourceLocation", r))
            .transpose()?;
        let log = Registration::new(&o.name, o.log_capacity);
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(logger_fn()),
            allocateMemory: Some(libc::calloc),
            freeMemory: Some(libc::free),
            stepFinished: None,
            // A token, not an address: the logger never dereferences it.
            componentEnvironment: log.environment(),
        });
        let in_call = log.enter_call();
        // SAFETY: NUL-terminated strings alive for the call (the FMU copies them); the
        // callbacks are boxed and, like the log's registration, live as long as the
        // returned Instance, i.e. until after fmi2FreeInstance.
        let c = unsafe {
            (fmu.functions().instantiate)(
                name.as_ptr(),
                o.fmu_type,
                guid.as_ptr(),
                resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &*callbacks,
                c_int::from(o.visible),
                c_int::from(o.logging_on),
            )
        };
        drop(in_call);
        if c.is_null() {
            return Err(Error::Instantiate {
                model: fmu.model_description().model_name.clone(),
                log: log.sink().since(0),
            });
        }
        Ok(Instance {
            c,
            name: o.name.clone(),
            log,
            _callbacks: callbacks,
            fmu,
        })
    }

    /// Runs one raw call and splits its status: an error names the call, the status and
    /// the last line the FMU logged during it. During the call this instance is the one
    /// "in a call" on this thread, so lines logged with a foreign environment are its
    /// own (a thread-local store and restore: no lock, no allocation).
    #[inline]
    fn call(
        &self,
        name: &'static str,
        f: impl FnOnce(&Fmi2Functions, fmi2Component) -> fmi2Status,
    ) -> Result<Status> {
        let mark = self.log.sink().mark();
        let raw = {
            let _in_call = self.log.enter_call();
            f(self.fmu.functions(), self.c)
        };
        Status::from_raw(raw).map_err(|status| self.call_error(name, status, mark))
    }

    /// The error of a call that returned `status`, with the last line logged since `mark`.
    #[cold]
    #[inline(never)]
    fn call_error(&self, call: &'static str, status: fmi2Status, mark: u64) -> Error {
        Error::Call {
            call,
            status,
            last_log: self.log.sink().last_since(mark),
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }
    /// The raw component, for calls through [`Fmu::functions`].
    pub fn raw(&self) -> fmi2Component {
        self.c
    }

    /// The lines kept (the latest [`InstanceOptions::log_capacity`]).
    pub fn log(&self) -> Vec<LogRecord> {
        self.log.sink().lock().lines.iter().cloned().collect()
    }
    /// The messages kept, oldest first.
    pub fn messages(&self) -> Vec<String> {
        self.log
            .sink()
            .lock()
            .lines
            .iter()
            .map(|r| r.message.clone())
            .collect()
    }
    /// The latest message, or `""`.
    pub fn last_message(&self) -> String {
        self.log
            .sink()
            .lock()
            .lines
            .back()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }
    pub fn clear_log(&self) {
        self.log.sink().lock().lines.clear();
    }

    /// fmi2SetDebugLogging; no categories means all.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Result<Status> {
        const CALL: &str = "fmi2SetDebugLogging";
        let owned = categories
            .iter()
            .map(|c| c_string(CALL, "category", c))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        self.call(CALL, |f, c| {
            // SAFETY: a live instance; `ptrs` holds `len` NUL-terminated strings.
            unsafe { (f.set_debug_logging)(c, c_int::from(on), ptrs.len(), ptrs.as_ptr()) }
        })
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<Status> {
        self.call("fmi2SetupExperiment", |f, c| {
            // SAFETY: a live instance, plain values.
            unsafe {
                (f.setup_experiment)(
                    c,
                    c_int::from(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    start,
                    c_int::from(stop.is_some()),
                    stop.unwrap_or(0.0),
                )
            }
        })
    }

    no_argument_calls! {
        enter_initialization_mode "fmi2EnterInitializationMode";
        exit_initialization_mode "fmi2ExitInitializationMode";
        terminate "fmi2Terminate";
        reset "fmi2Reset";
        cancel_step "fmi2CancelStep";
    }
    /// fmi2DoStep; `Ok(Status::Discard)` when the FMU could not complete the step.
    #[inline]
    pub fn do_step(&self, t: f64, h: f64, no_set_fmu_state_prior: bool) -> Result<Status> {
        self.call("fmi2DoStep", |f, c| {
            // SAFETY: a live instance, plain values.
            unsafe { (f.do_step)(c, t, h, c_int::from(no_set_fmu_state_prior)) }
        })
    }

    /// fmi2GetReal.
    #[inline]
    pub fn get_real(&self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> Result<Status> {
        same_len("fmi2GetReal", vrs.len(), values.len())?;
        self.call("fmi2GetReal", |f, c| {
            // SAFETY: a live instance; both arrays have `vrs.len()` elements.
            unsafe { (f.get_real)(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
        })
    }
    /// fmi2GetInteger (Integer and Enumeration variables).
    #[inline]
    pub fn get_integer(&self, vrs: &[fmi2ValueReference], values: &mut [i32]) -> Result<Status> {
        same_len("fmi2GetInteger", vrs.len(), values.len())?;
        self.call("fmi2GetInteger", |f, c| {
            // SAFETY: as for get_real.
            unsafe { (f.get_integer)(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
        })
    }
    /// fmi2GetBoolean.
    pub fn get_boolean(&self, vrs: &[fmi2ValueReference], values: &mut [bool]) -> Result<Status> {
        same_len("fmi2GetBoolean", vrs.len(), values.len())?;
        let mut raw = vec![fmi2False; vrs.len()];
        let status = self.call("fmi2GetBoolean", |f, c| {
            // SAFETY: as for get_real.
            unsafe { (f.get_boolean)(c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) }
        })?;
        for (v, r) in values.iter_mut().zip(raw) {
            *v = r != fmi2False;
        }
        Ok(status)
    }
    /// fmi2GetString: the strings, copied (invalid UTF-8 replaced). The pointers the FMU
    /// returns are not trusted: a NULL one, one into unreadable memory, or a string
    /// without a NUL in its first [`MAX_STRING_VALUE`] bytes is an [`Error::Protocol`]
    /// naming the variable, never a fault.
    pub fn get_string(&self, vrs: &[fmi2ValueReference]) -> Result<Vec<String>> {
        const CALL: &str = "fmi2GetString";
        let mut raw: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        self.call(CALL, |f, c| {
            // SAFETY: as for get_real.
            unsafe { (f.get_string)(c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) }
        })?;
        vrs.iter()
            .zip(&raw)
            .map(|(&vr, &p)| {
                returned_string(p).map_err(|bad| Error::Protocol {
                    call: CALL,
                    what: format!("returned success but {bad} for {}", self.variable_label(vr)),
                })
            })
            .collect()
    }

    /// `variable "name" (value reference 3)`, or the value reference alone if the model
    /// description does not declare it.
    fn variable_label(&self, vr: fmi2ValueReference) -> String {
        match self.fmu.model_description().variable(vr) {
            Some(v) => format!("variable {:?} (value reference {vr})", v.name),
            None => format!("value reference {vr} (not in the model description)"),
        }
    }

    /// One Real.
    pub fn real(&self, vr: fmi2ValueReference) -> Result<f64> {
        let mut v = [0.0];
        self.get_real(&[vr], &mut v)?;
        Ok(v[0])
    }
    /// One Integer or Enumeration.
    pub fn integer(&self, vr: fmi2ValueReference) -> Result<i32> {
        let mut v = [0];
        self.get_integer(&[vr], &mut v)?;
        Ok(v[0])
    }
    /// One Boolean.
    pub fn boolean(&self, vr: fmi2ValueReference) -> Result<bool> {
        let mut v = [false];
        self.get_boolean(&[vr], &mut v)?;
        Ok(v[0])
    }
    /// One String.
    pub fn string(&self, vr: fmi2ValueReference) -> Result<String> {
        Ok(self.get_string(&[vr])?.remove(0))
    }

    /// fmi2SetReal.
    #[inline]
    pub fn set_real(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<Status> {
        same_len("fmi2SetReal", vrs.len(), values.len())?;
        self.call("fmi2SetReal", |f, c| {
            // SAFETY: a live instance; both arrays have `vrs.len()` elements.
            unsafe { (f.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        })
    }
    /// fmi2SetInteger (Integer and Enumeration variables).
    #[inline]
    pub fn set_integer(&self, vrs: &[fmi2ValueReference], values: &[i32]) -> Result<Status> {
        same_len("fmi2SetInteger", vrs.len(), values.len())?;
        self.call("fmi2SetInteger", |f, c| {
            // SAFETY: as for set_real.
            unsafe { (f.set_integer)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        })
    }
    /// fmi2SetBoolean.
    pub fn set_boolean(&self, vrs: &[fmi2ValueReference], values: &[bool]) -> Result<Status> {
        same_len("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| c_int::from(b)).collect();
        self.call("fmi2SetBoolean", |f, c| {
            // SAFETY: as for set_real.
            unsafe { (f.set_boolean)(c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) }
        })
    }
    /// fmi2SetString.
    pub fn set_string(&self, vrs: &[fmi2ValueReference], values: &[&str]) -> Result<Status> {
        const CALL: &str = "fmi2SetString";
        same_len(CALL, vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|s| c_string(CALL, "value", s))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        self.call(CALL, |f, c| {
            // SAFETY: as for set_real; the strings are NUL-terminated.
            unsafe { (f.set_string)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
        })
    }

    fn owned(&self, call: &'static str, state: &FmuState) -> Result<()> {
        if state.owner == self.c {
            Ok(())
        } else {
            Err(Error::Argument {
                call,
                what: "the FMU state belongs to another instance".into(),
            })
        }
    }

    /// fmi2GetFMUstate into a new state.
    pub fn get_fmu_state(&self) -> Result<FmuState> {
        let mut state = FmuState {
            state: null_mut(),
            owner: self.c,
        };
        self.update_fmu_state(&mut state)?;
        Ok(state)
    }
    /// fmi2GetFMUstate into an existing state (the FMU reuses it).
    pub fn update_fmu_state(&self, state: &mut FmuState) -> Result<Status> {
        const CALL: &str = "fmi2GetFMUstate";
        self.owned(CALL, state)?;
        let status = self.call(CALL, |f, c| {
            // SAFETY: a live instance; the slot holds null or a state of this instance.
            unsafe { (f.get_fmu_state)(c, &mut state.state) }
        })?;
        handed_out(CALL, state)?;
        Ok(status)
    }
    /// fmi2SetFMUstate.
    pub fn set_fmu_state(&self, state: &FmuState) -> Result<Status> {
        const CALL: &str = "fmi2SetFMUstate";
        self.owned(CALL, state)?;
        self.call(CALL, |f, c| {
            // SAFETY: a live instance and one of its states.
            unsafe { (f.set_fmu_state)(c, state.state) }
        })
    }
    /// fmi2FreeFMUstate; the FMU must set the state to NULL.
    pub fn free_fmu_state(&self, mut state: FmuState) -> Result<Status> {
        const CALL: &str = "fmi2FreeFMUstate";
        self.owned(CALL, &state)?;
        let status = self.call(CALL, |f, c| {
            // SAFETY: a live instance and the slot of one of its states.
            unsafe { (f.free_fmu_state)(c, &mut state.state) }
        })?;
        if !state.state.is_null() {
            return Err(Error::Protocol {
                call: CALL,
                what: "did not set the freed state to NULL".into(),
            });
        }
        Ok(status)
    }
    /// fmi2SerializedFMUstateSize.
    pub fn serialized_fmu_state_size(&self, state: &FmuState) -> Result<usize> {
        const CALL: &str = "fmi2SerializedFMUstateSize";
        self.owned(CALL, state)?;
        let mut size = 0usize;
        self.call(CALL, |f, c| {
            // SAFETY: a live instance, one of its states and a writable size.
            unsafe { (f.serialized_fmu_state_size)(c, state.state, &mut size) }
        })?;
        Ok(size)
    }
    /// fmi2SerializedFMUstateSize then fmi2SerializeFMUstate: the bytes.
    pub fn serialize_fmu_state(&self, state: &FmuState) -> Result<Vec<u8>> {
        const CALL: &str = "fmi2SerializeFMUstate";
        let size = self.serialized_fmu_state_size(state)?;
        let mut bytes = vec![0u8; size];
        self.call(CALL, |f, c| {
            // SAFETY: a live instance, one of its states, a buffer of `size` bytes.
            unsafe { (f.serialize_fmu_state)(c, state.state, bytes.as_mut_ptr().cast(), size) }
        })?;
        Ok(bytes)
    }
    /// fmi2DeSerializeFMUstate into a new state.
    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> Result<FmuState> {
        const CALL: &str = "fmi2DeSerializeFMUstate";
        let mut state = FmuState {
            state: null_mut(),
            owner: self.c,
        };
        self.call(CALL, |f, c| {
            // SAFETY: a live instance, `len` readable bytes, a NULL slot.
            unsafe {
                (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut state.state)
            }
        })?;
        handed_out(CALL, &state)?;
        Ok(state)
    }

    /// One fmi2Get*Status call: `None` when the FMU answers fmi2Discard (not available).
    fn status_of<T: Copy>(
        &self,
        call: &'static str,
        init: T,
        f: impl FnOnce(&Fmi2Functions, fmi2Component, *mut T) -> fmi2Status,
    ) -> Result<Option<T>> {
        let mut v = init;
        let status = self.call(call, |fns, c| f(fns, c, &mut v))?;
        Ok((status != Status::Discard).then_some(v))
    }
    /// fmi2GetStatus.
    pub fn get_status(&self, kind: fmi2StatusKind) -> Result<Option<fmi2Status>> {
        self.status_of("fmi2GetStatus", fmi2OK, |f, c, v| {
            // SAFETY: a live instance and a writable value.
            unsafe { (f.get_status)(c, kind, v) }
        })
    }
    /// fmi2GetRealStatus.
    pub fn get_real_status(&self, kind: fmi2StatusKind) -> Result<Option<f64>> {
        self.status_of("fmi2GetRealStatus", 0.0, |f, c, v| {
            // SAFETY: as for get_status.
            unsafe { (f.get_real_status)(c, kind, v) }
        })
    }
    /// fmi2GetIntegerStatus.
    pub fn get_integer_status(&self, kind: fmi2StatusKind) -> Result<Option<i32>> {
        self.status_of("fmi2GetIntegerStatus", 0, |f, c, v| {
            // SAFETY: as for get_status.
            unsafe { (f.get_integer_status)(c, kind, v) }
        })
    }
    /// fmi2GetBooleanStatus.
    pub fn get_boolean_status(&self, kind: fmi2StatusKind) -> Result<Option<bool>> {
        let v = self.status_of("fmi2GetBooleanStatus", fmi2False, |f, c, v| {
            // SAFETY: as for get_status.
            unsafe { (f.get_boolean_status)(c, kind, v) }
        })?;
        Ok(v.map(|b| b != fmi2False))
    }
    /// fmi2GetStringStatus (the string copied; NULL reads as `""`). As for
    /// [`Instance::get_string`], an unreadable string is an [`Error::Protocol`].
    pub fn get_string_status(&self, kind: fmi2StatusKind) -> Result<Option<String>> {
        const CALL: &str = "fmi2GetStringStatus";
        let v = self.status_of(CALL, std::ptr::null(), |f, c, v| {
            // SAFETY: as for get_status.
            unsafe { (f.get_string_status)(c, kind, v) }
        })?;
        v.map(|p| {
            if p.is_null() {
                return Ok(String::new());
            }
            returned_string(p).map_err(|bad| Error::Protocol {
                call: CALL,
                what: format!("returned success but {bad}"),
            })
        })
        .transpose()
    }
    /// fmi2GetStatus(fmi2DoStepStatus).
    pub fn do_step_status(&self) -> Result<Option<fmi2Status>> {
        self.get_status(fmi2DoStepStatus)
    }
    /// fmi2GetStringStatus(fmi2PendingStatus).
    pub fn pending_status(&self) -> Result<Option<String>> {
        self.get_string_status(fmi2PendingStatus)
    }
    /// fmi2GetRealStatus(fmi2LastSuccessfulTime).
    pub fn last_successful_time(&self) -> Result<Option<f64>> {
        self.get_real_status(fmi2LastSuccessfulTime)
    }
    /// fmi2GetBooleanStatus(fmi2Terminated): the FMU ended the simulation.
    pub fn terminated(&self) -> Result<Option<bool>> {
        self.get_boolean_status(fmi2Terminated)
    }
}

//! [`Instance`]: one FMI 3.0 Co-Simulation instance, every call checked.

use crate::error::{Error, Result, Status};
use crate::fmu::Fmu;
use fmi2_import::core::{read_foreign, ForeignStr, Registration};
use fmi2_import::LogRecord;
use fmi3_sys::*;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// How many log lines an instance keeps.
const LOG_CAPACITY: usize = 1000;
/// The longest string value read back (16 MiB).
const MAX_STRING_VALUE: usize = 16 << 20;

/// The log callback handed to FMUs: `env` is a token of `fmi2-import`'s registry (never
/// dereferenced), the strings are read without faulting, nothing unwinds into the FMU.
unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        fmi2_import::core::log(env as usize, None, status, category, message, false)
    }));
}

/// One instance; dropping it frees it (`fmi3FreeInstance`).
pub struct Instance {
    c: fmi3Instance,
    name: String,
    log: Registration,
    fmu: Fmu,
}

// SAFETY: an FMI instance may be used from any thread, one call at a time; `&mut`-free
// calls here are serialised by the caller (the master owns each slave).
unsafe impl Send for Instance {}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let _in_call = self.log.enter_call();
        // SAFETY: a live instance of this library (kept loaded by `self.fmu`), freed
        // exactly once; the log's registration outlives the call.
        unsafe { (self.fmu.functions().free_instance)(self.c) }
    }
}

/// A saved FMU state of one instance, freed with [`Instance::free_fmu_state`] (or with
/// the instance).
#[derive(Debug)]
pub struct FmuState {
    state: fmi3FMUState,
}

impl FmuState {
    /// The raw pointer (for deliberately illegal calls in tests).
    pub fn as_raw(&self) -> fmi3FMUState {
        self.state
    }
}

/// How an fmi3DoStep that did not fail ended.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Stepped {
    pub status: Status,
    /// The FMU asks to end the simulation.
    pub terminate_simulation: bool,
    /// The FMU asks for Event Mode (never, for an instance made without it).
    pub event_handling_needed: bool,
    pub early_return: bool,
    /// The FMU's time at the return.
    pub last_successful_time: f64,
}

fn c_string(call: &'static str, what: &str, s: &str) -> Result<CString> {
    CString::new(s).map_err(|_| Error::Argument {
        call,
        what: format!("{what} {s:?} contains a NUL byte"),
    })
}

fn same_len(call: &'static str, vrs: usize, values: usize) -> Result<()> {
    if vrs == values {
        Ok(())
    } else {
        Err(Error::Argument {
            call,
            what: format!("{vrs} value references but {values} values"),
        })
    }
}

/// The get and set calls of the numeric types, by their table fields.
macro_rules! numeric_calls {
    ($($get:ident $set:ident $t:ty, $gname:literal, $sname:literal;)*) => {
        $(
            #[doc = concat!("`", $gname, "` of scalars.")]
            pub fn $get(&self, vrs: &[fmi3ValueReference], values: &mut [$t]) -> Result<Status> {
                same_len($gname, vrs.len(), values.len())?;
                self.call($gname, |f, c| {
                    // SAFETY: a live instance; both arrays have the lengths passed.
                    unsafe { (f.$get)(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len()) }
                })
            }
            #[doc = concat!("`", $sname, "` of scalars.")]
            pub fn $set(&self, vrs: &[fmi3ValueReference], values: &[$t]) -> Result<Status> {
                same_len($sname, vrs.len(), values.len())?;
                self.call($sname, |f, c| {
                    // SAFETY: as above.
                    unsafe { (f.$set)(c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
                })
            }
        )*
    };
}

impl Instance {
    pub(crate) fn new(
        fmu: Fmu,
        name: &str,
        logging_on: bool,
        token: Option<&str>,
    ) -> Result<Instance> {
        const CALL: &str = "fmi3InstantiateCoSimulation";
        let c_name = c_string(CALL, "instanceName", name)?;
        let token = c_string(
            CALL,
            "instantiationToken",
            token.unwrap_or(fmu.instantiation_token()),
        )?;
        let resources = fmu
            .resource_path()
            .map(|r| c_string(CALL, "resourcePath", r))
            .transpose()?;
        let log = Registration::new(name, LOG_CAPACITY);
        let in_call = log.enter_call();
        // SAFETY: NUL-terminated strings alive for the call (the FMU copies them); the
        // environment is a token and the callback a function of this library, valid
        // while the instance lives.
        let c = unsafe {
            (fmu.functions().instantiate_co_simulation)(
                c_name.as_ptr(),
                token.as_ptr(),
                resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                fmi3False,
                fmi3Boolean::from(logging_on),
                fmi3False,
                fmi3False,
                std::ptr::null(),
                0,
                log.environment(),
                Some(log_message),
                None,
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
            name: name.to_owned(),
            log,
            fmu,
        })
    }

    /// One raw call: an error names the call, the status and the last line the FMU
    /// logged during it (a line logged with a foreign environment during the call is this
    /// instance's).
    #[inline]
    fn call(
        &self,
        name: &'static str,
        f: impl FnOnce(&Fmi3Functions, fmi3Instance) -> fmi3Status,
    ) -> Result<Status> {
        let mark = self.log.sink().mark();
        let raw = {
            let _in_call = self.log.enter_call();
            f(self.fmu.functions(), self.c)
        };
        Status::from_raw(raw).map_err(|status| Error::Call {
            call: name,
            status,
            last_log: self.log.sink().last_since(mark),
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    /// The raw instance (for deliberately illegal calls in tests).
    pub fn raw(&self) -> fmi3Instance {
        self.c
    }
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }
    /// The lines the FMU logged for this instance (the latest 1000).
    pub fn log(&self) -> Vec<LogRecord> {
        self.log.sink().since(0)
    }
    /// The last line the FMU logged ('' if none).
    pub fn last_message(&self) -> String {
        self.log
            .sink()
            .lock()
            .lines
            .back()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }

    /// `fmi3SetDebugLogging`.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Result<Status> {
        const CALL: &str = "fmi3SetDebugLogging";
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| c_string(CALL, "category", c))
            .collect::<Result<_>>()?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        self.call(CALL, |f, c| {
            // SAFETY: a live instance; `ptrs` holds `len` strings alive for the call.
            unsafe { (f.set_debug_logging)(c, fmi3Boolean::from(on), ptrs.len(), ptrs.as_ptr()) }
        })
    }

    /// `fmi3EnterInitializationMode` with the experiment's tolerance and times.
    pub fn enter_initialization_mode(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<Status> {
        self.call("fmi3EnterInitializationMode", |f, c| {
            // SAFETY: a live instance.
            unsafe {
                (f.enter_initialization_mode)(
                    c,
                    fmi3Boolean::from(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    start,
                    fmi3Boolean::from(stop.is_some()),
                    stop.unwrap_or(0.0),
                )
            }
        })
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Result<Status> {
        // SAFETY: a live instance.
        self.call("fmi3ExitInitializationMode", |f, c| unsafe {
            (f.exit_initialization_mode)(c)
        })
    }

    /// `fmi3Terminate`.
    pub fn terminate(&self) -> Result<Status> {
        // SAFETY: a live instance.
        self.call("fmi3Terminate", |f, c| unsafe { (f.terminate)(c) })
    }

    /// `fmi3Reset`.
    pub fn reset(&self) -> Result<Status> {
        // SAFETY: a live instance.
        self.call("fmi3Reset", |f, c| unsafe { (f.reset)(c) })
    }

    numeric_calls! {
        get_float64 set_float64 f64, "fmi3GetFloat64", "fmi3SetFloat64";
        get_int32 set_int32 i32, "fmi3GetInt32", "fmi3SetInt32";
        get_int64 set_int64 i64, "fmi3GetInt64", "fmi3SetInt64";
    }

    /// `fmi3GetBoolean` (C `bool`, read as a byte: non-zero is true).
    pub fn get_boolean(&self, vrs: &[fmi3ValueReference], values: &mut [bool]) -> Result<Status> {
        const CALL: &str = "fmi3GetBoolean";
        same_len(CALL, vrs.len(), values.len())?;
        let mut raw = vec![0u8; values.len()];
        let s = self.call(CALL, |f, c| {
            // SAFETY: a live instance; both arrays have the lengths passed.
            unsafe { (f.get_boolean)(c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr(), raw.len()) }
        })?;
        for (v, r) in values.iter_mut().zip(raw) {
            *v = r != 0;
        }
        Ok(s)
    }

    /// `fmi3SetBoolean`.
    pub fn set_boolean(&self, vrs: &[fmi3ValueReference], values: &[bool]) -> Result<Status> {
        const CALL: &str = "fmi3SetBoolean";
        same_len(CALL, vrs.len(), values.len())?;
        let raw: Vec<u8> = values.iter().map(|b| u8::from(*b)).collect();
        self.call(CALL, |f, c| {
            // SAFETY: as above.
            unsafe { (f.set_boolean)(c, vrs.as_ptr(), vrs.len(), raw.as_ptr(), raw.len()) }
        })
    }

    /// `fmi3GetString`: the strings copied (not trusted: NULL or unreadable pointers are
    /// a protocol error naming the variable's position).
    pub fn get_string(&self, vrs: &[fmi3ValueReference]) -> Result<Vec<String>> {
        const CALL: &str = "fmi3GetString";
        let mut raw: Vec<fmi3String> = vec![std::ptr::null(); vrs.len()];
        self.call(CALL, |f, c| {
            // SAFETY: a live instance; both arrays have the lengths passed.
            unsafe { (f.get_string)(c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr(), raw.len()) }
        })?;
        raw.iter()
            .enumerate()
            .map(|(i, p)| match read_foreign(*p, MAX_STRING_VALUE) {
                ForeignStr::Text {
                    bytes,
                    truncated: false,
                } => Ok(String::from_utf8_lossy(&bytes).into_owned()),
                other => Err(Error::Protocol {
                    call: CALL,
                    what: format!(
                        "value {i} (value reference {}) is {}",
                        vrs[i],
                        other.render("string")
                    ),
                }),
            })
            .collect()
    }

    /// `fmi3SetString`.
    pub fn set_string(&self, vrs: &[fmi3ValueReference], values: &[&str]) -> Result<Status> {
        const CALL: &str = "fmi3SetString";
        same_len(CALL, vrs.len(), values.len())?;
        let owned: Vec<CString> = values
            .iter()
            .map(|s| c_string(CALL, "value", s))
            .collect::<Result<_>>()?;
        let ptrs: Vec<fmi3String> = owned.iter().map(|s| s.as_ptr()).collect();
        self.call(CALL, |f, c| {
            // SAFETY: a live instance; the strings live for the call.
            unsafe { (f.set_string)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), ptrs.len()) }
        })
    }

    /// `fmi3DoStep` from `t` by `h`.
    pub fn do_step(&self, t: f64, h: f64) -> Result<Stepped> {
        let (mut event, mut terminate, mut early) = (fmi3False, fmi3False, fmi3False);
        let mut last = f64::NAN;
        let status = self.call("fmi3DoStep", |f, c| {
            // SAFETY: a live instance; the out-arguments are locals.
            unsafe {
                (f.do_step)(
                    c,
                    t,
                    h,
                    fmi3True,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                )
            }
        })?;
        Ok(Stepped {
            status,
            terminate_simulation: terminate != 0,
            event_handling_needed: event != 0,
            early_return: early != 0,
            last_successful_time: last,
        })
    }

    /// `fmi3GetFMUState` into a new state.
    pub fn get_fmu_state(&self) -> Result<FmuState> {
        let mut state: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance; `state` is a NULL slot for a new state.
        self.call("fmi3GetFMUState", |f, c| unsafe {
            (f.get_fmu_state)(c, &mut state)
        })?;
        if state.is_null() {
            return Err(Error::Protocol {
                call: "fmi3GetFMUState",
                what: "returned success but no state (NULL)".into(),
            });
        }
        Ok(FmuState { state })
    }

    /// `fmi3GetFMUState` into a state this instance handed out (the FMU reuses it).
    pub fn update_fmu_state(&self, state: &mut FmuState) -> Result<Status> {
        // SAFETY: a live instance; the slot holds a state it handed out.
        self.call("fmi3GetFMUState", |f, c| unsafe {
            (f.get_fmu_state)(c, &mut state.state)
        })
    }

    /// `fmi3SetFMUState`.
    pub fn set_fmu_state(&self, state: &FmuState) -> Result<Status> {
        // SAFETY: a live instance; a state it handed out.
        self.call("fmi3SetFMUState", |f, c| unsafe {
            (f.set_fmu_state)(c, state.state)
        })
    }

    /// `fmi3FreeFMUState`.
    pub fn free_fmu_state(&self, mut state: FmuState) -> Result<Status> {
        // SAFETY: a live instance; a state it handed out, freed once.
        self.call("fmi3FreeFMUState", |f, c| unsafe {
            (f.free_fmu_state)(c, &mut state.state)
        })
    }

    /// `fmi3SerializedFMUStateSize` and `fmi3SerializeFMUState`.
    pub fn serialize_fmu_state(&self, state: &FmuState) -> Result<Vec<u8>> {
        let mut size = 0usize;
        // SAFETY: a live instance; a state it handed out.
        self.call("fmi3SerializedFMUStateSize", |f, c| unsafe {
            (f.serialized_fmu_state_size)(c, state.state, &mut size)
        })?;
        let mut bytes = vec![0u8; size];
        // SAFETY: as above; the buffer has `size` bytes.
        self.call("fmi3SerializeFMUState", |f, c| unsafe {
            (f.serialize_fmu_state)(c, state.state, bytes.as_mut_ptr(), size)
        })?;
        Ok(bytes)
    }

    /// `fmi3DeserializeFMUState` into a new state.
    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> Result<FmuState> {
        let mut state: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a live instance; `bytes` is readable for its length.
        self.call("fmi3DeserializeFMUState", |f, c| unsafe {
            (f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut state)
        })?;
        if state.is_null() {
            return Err(Error::Protocol {
                call: "fmi3DeserializeFMUState",
                what: "returned success but no state (NULL)".into(),
            });
        }
        Ok(FmuState { state })
    }
}

//! The C side: argument conversion, pointer checks, the allowed-state check and the
//! panic guard around every entry point. [`export_fmu!`](crate::export_fmu) expands to
//! thin `extern "C"` functions that call the generic functions here.

use crate::instance::{
    mask, Failure, Instance, LogTarget, LoggerFn, State, Status, Value, INSTANCE_MAGIC,
};
use crate::model::{InstanceContext, Model};
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub type Component = *mut c_void;
pub type FmuState = *mut c_void;
pub type Fmi2Boolean = c_int;

/// fmi2CallbackFunctions.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

const FMI2_CO_SIMULATION: c_int = 1;
const STATUS_KIND_DO_STEP: c_int = 0;
const STATUS_KIND_LAST_SUCCESSFUL_TIME: c_int = 2;
const STATUS_KIND_TERMINATED: c_int = 3;

/// An FMU state object handed to the importer.
struct SavedState {
    magic: u64,
    bytes: Vec<u8>,
}
const STATE_MAGIC: u64 = 0x464d_4932_5253_5354; // "FMI2RSST"

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(non-string panic payload)".into())
}

/// # Safety
/// `s` is null or a NUL-terminated C string valid for the call.
unsafe fn str_arg<'a>(s: *const c_char) -> Option<std::borrow::Cow<'a, str>> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-null, and the caller guarantees a NUL-terminated string.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy())
    }
}

/// # Safety
/// `p` is null or points to `n` valid `T`s for the duration of the call.
unsafe fn slice_arg<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null and, per the FMI calling convention, `n` elements long.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` is null or points to `n` writable `T`s for the duration of the call.
unsafe fn slice_mut_arg<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-null and, per the FMI calling convention, `n` writable elements.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// Decodes a `file:` URI (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`, with or
/// without a trailing slash, percent-encoded) to a path; `None` for other schemes.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = r.find('/')?;
        let host = &r[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &r[slash..]
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            if i + 2 >= bytes.len() {
                return None; // a '%' without two hex digits: malformed URI
            }
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).ok()?;
    let trimmed = if s.len() > 1 {
        s.trim_end_matches('/')
    } else {
        &s
    };
    Some(PathBuf::from(if trimmed.is_empty() {
        "/"
    } else {
        trimmed
    }))
}

/// Resolves the component pointer, checks the state mask and runs `f` under a panic
/// guard; logs failures. This is the single path of every instance function.
///
/// # Safety
/// `c` is null or a pointer returned by [`instantiate`] for the same `M` and not freed.
pub unsafe fn guarded<M: Model>(
    c: Component,
    fname: &str,
    allowed: u8,
    f: impl FnOnce(&mut Instance<M>) -> Result<Status, Failure>,
) -> c_int {
    if c.is_null() {
        return Status::Error as c_int;
    }
    // SAFETY: non-null; the importer passes back the pointer fmi2Instantiate returned.
    // The magic check (offset 0, `repr(C)`) catches stale or foreign pointers in the
    // common case of freed or unrelated memory that is still mapped.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.magic != INSTANCE_MAGIC {
        return Status::Error as c_int;
    }
    let state = inst.state();
    if allowed & state as u8 == 0 {
        inst.log.error(&format!(
            "{fname} is not allowed in state {state:?} (allowed in: {})",
            State::names(allowed)
        ));
        return Status::Error as c_int;
    }
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(s)) => s as c_int,
        Ok(Err(failure)) => {
            inst.log.error(&format!("{fname}: {}", failure.message));
            if failure.enter_error_state {
                inst.set_state(State::Error);
            }
            Status::Error as c_int
        }
        Err(p) => {
            inst.set_state(State::Fatal);
            inst.log.log(
                Status::Fatal,
                "logStatusFatal",
                &format!(
                    "{fname}: the model panicked: {}; this instance is unusable now, free it \
                     with fmi2FreeInstance",
                    panic_message(&*p)
                ),
            );
            Status::Fatal as c_int
        }
    }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate.
///
/// # Safety
/// String arguments are null or NUL-terminated; `callbacks` is null or valid.
pub unsafe fn instantiate<M: Model>(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    callbacks: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Component {
    // SAFETY: the importer passes null or a valid fmi2CallbackFunctions; we copy the
    // two fields we keep, so its lifetime does not matter afterwards.
    let (logger, env) = match unsafe { callbacks.as_ref() } {
        Some(cb) => (cb.logger, cb.component_environment),
        None => (None, std::ptr::null_mut()),
    };
    // SAFETY: null or NUL-terminated strings, per the FMI calling convention.
    let name = unsafe { str_arg(instance_name) }
        .map(|s| s.into_owned())
        .unwrap_or_default();
    // SAFETY: as above.
    let guid = unsafe { str_arg(guid) }.map(|s| s.into_owned());
    // SAFETY: as above.
    let resources_uri = unsafe { str_arg(resource_location) }.map(|s| s.into_owned());
    let log = LogTarget {
        logger,
        env,
        instance_name: crate::instance::c_string(&name),
        logging_on: logging_on != 0,
        categories: Vec::new(),
    };
    let result = catch_unwind(AssertUnwindSafe(move || {
        if fmu_type != FMI2_CO_SIMULATION {
            log.error(&format!(
                "fmi2Instantiate: fmuType = {fmu_type} is not supported: this FMU only \
                 implements Co-Simulation (fmi2CoSimulation = 1)"
            ));
            return std::ptr::null_mut();
        }
        let Some(guid) = guid else {
            log.error("fmi2Instantiate: fmuGUID is NULL; pass the guid of modelDescription.xml");
            return std::ptr::null_mut();
        };
        let resources = resources_uri.as_deref().and_then(resource_path);
        if resources.is_none() {
            if let Some(uri) = &resources_uri {
                log.log(
                    Status::Ok,
                    "logEvents",
                    &format!("fmuResourceLocation {uri:?} is not a file: URI; no resources"),
                );
            }
        }
        let ctx = InstanceContext {
            instance_name: name,
            resources,
        };
        match Instance::<M>::new(&guid, ctx, log) {
            Ok(inst) => Box::into_raw(inst) as Component,
            Err((log, message)) => {
                log.error(&format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    match result {
        Ok(c) => c,
        Err(p) => {
            let log = LogTarget {
                logger,
                env,
                instance_name: CString::default(),
                logging_on: false,
                categories: Vec::new(),
            };
            log.log(
                Status::Fatal,
                "logStatusFatal",
                &format!(
                    "fmi2Instantiate: the model panicked: {}",
                    panic_message(&*p)
                ),
            );
            std::ptr::null_mut()
        }
    }
}

/// fmi2FreeInstance: allowed in every state (even Fatal), so no instance leaks.
///
/// # Safety
/// As for [`guarded`]; `c` must not be used afterwards.
pub unsafe fn free_instance<M: Model>(c: Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: see `guarded`; checked by the magic below before taking ownership.
    if unsafe { (*(c as *mut Instance<M>)).magic } != INSTANCE_MAGIC {
        return;
    }
    // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed exactly once
    // (the magic is cleared before the memory is released).
    let mut inst = unsafe { Box::from_raw(c as *mut Instance<M>) };
    inst.magic = 0;
    // The model's Drop could panic; never let that unwind into the host.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(inst)));
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// As for [`guarded`]; `categories` points to `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const *const c_char,
) -> c_int {
    // SAFETY: `n` category pointers, per the FMI calling convention.
    let cats = unsafe { slice_arg(categories, n) };
    let cats: Option<Vec<String>> = cats.map(|cs| {
        cs.iter()
            // SAFETY: each entry is a NUL-terminated string (or null, skipped).
            .filter_map(|p| unsafe { str_arg(*p) }.map(|s| s.into_owned()))
            .collect()
    });
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetDebugLogging",
            mask::SET_DEBUG_LOGGING,
            |inst| match &cats {
                None => Err(Failure::rejected("categories is NULL but nCategories > 0")),
                Some(cats) => inst.set_debug_logging(logging_on != 0, cats),
            },
        )
    }
}

/// fmi2SetupExperiment.
///
/// # Safety
/// As for [`guarded`].
pub unsafe fn setup_experiment<M: Model>(
    c: Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            inst.log_call(|| {
                format!(
                    "fmi2SetupExperiment(startTime={start_time}, stopTime={})",
                    if stop_time_defined != 0 {
                        stop_time.to_string()
                    } else {
                        "undefined".into()
                    }
                )
            });
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
        })
    }
}

macro_rules! simple_call {
    ($(#[$doc:meta])* $fn:ident, $name:literal, $mask:expr, $method:ident) => {
        $(#[$doc])*
        /// # Safety
        /// As for [`guarded`].
        pub unsafe fn $fn<M: Model>(c: Component) -> c_int {
            // SAFETY: forwarded contract.
            unsafe {
                guarded::<M>(c, $name, $mask, |inst| {
                    inst.log_call(|| format!("{}()", $name));
                    inst.$method()
                })
            }
        }
    };
}
simple_call!(
    enter_initialization_mode,
    "fmi2EnterInitializationMode",
    mask::ENTER_INITIALIZATION_MODE,
    enter_initialization_mode
);
simple_call!(
    exit_initialization_mode,
    "fmi2ExitInitializationMode",
    mask::EXIT_INITIALIZATION_MODE,
    exit_initialization_mode
);
simple_call!(terminate, "fmi2Terminate", mask::TERMINATE, terminate);
simple_call!(reset, "fmi2Reset", mask::RESET, reset);

fn null_args(fname: &str) -> Failure {
    Failure::rejected(format!("{fname}: vr or value is NULL but nvr > 0"))
}

/// fmi2GetReal.
///
/// # Safety
/// As for [`guarded`]; `vr` and `value` point to `n` elements.
pub unsafe fn get_real<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *mut f64,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2GetReal", mask::GET, |inst| {
            let (Some(vr), Some(out)) = (slice_arg(vr, n), slice_mut_arg(value, n)) else {
                return Err(null_args("fmi2GetReal"));
            };
            inst.get(vr, out, &["Real"], "fmi2GetReal", Instance::read_real)
        })
    }
}

/// fmi2GetInteger (Integer and Enumeration variables).
///
/// # Safety
/// As for [`get_real`].
pub unsafe fn get_integer<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2GetInteger", mask::GET, |inst| {
            let (Some(vr), Some(out)) = (slice_arg(vr, n), slice_mut_arg(value, n)) else {
                return Err(null_args("fmi2GetInteger"));
            };
            inst.get(
                vr,
                out,
                &["Integer", "Enumeration"],
                "fmi2GetInteger",
                Instance::read_integer,
            )
        })
    }
}

/// fmi2GetBoolean.
///
/// # Safety
/// As for [`get_real`].
pub unsafe fn get_boolean<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2GetBoolean", mask::GET, |inst| {
            let (Some(vr), Some(out)) = (slice_arg(vr, n), slice_mut_arg(value, n)) else {
                return Err(null_args("fmi2GetBoolean"));
            };
            inst.get(vr, out, &["Boolean"], "fmi2GetBoolean", |i, row| {
                i.read_boolean(row).map(c_int::from)
            })
        })
    }
}

/// fmi2GetString: the returned pointers stay valid until the next fmi2GetString.
///
/// # Safety
/// As for [`get_real`].
pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *mut *const c_char,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2GetString", mask::GET, |inst| {
            let (Some(vr), Some(out)) = (slice_arg(vr, n), slice_mut_arg(value, n)) else {
                return Err(null_args("fmi2GetString"));
            };
            let mut strings = vec![String::new(); n];
            inst.get(
                vr,
                &mut strings,
                &["String"],
                "fmi2GetString",
                Instance::read_string,
            )?;
            inst.string_buffer = strings
                .iter()
                .map(|s| crate::instance::c_string(s))
                .collect();
            for (slot, s) in out.iter_mut().zip(&inst.string_buffer) {
                *slot = s.as_ptr();
            }
            Ok(Status::Ok)
        })
    }
}

/// fmi2SetReal.
///
/// # Safety
/// As for [`get_real`] (read-only `value`).
pub unsafe fn set_real<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *const f64,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2SetReal", mask::SET, |inst| {
            let (Some(vr), Some(v)) = (slice_arg(vr, n), slice_arg(value, n)) else {
                return Err(null_args("fmi2SetReal"));
            };
            inst.set(vr, v, "fmi2SetReal", |x| Value::Real(*x))
        })
    }
}

/// fmi2SetInteger.
///
/// # Safety
/// As for [`set_real`].
pub unsafe fn set_integer<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2SetInteger", mask::SET, |inst| {
            let (Some(vr), Some(v)) = (slice_arg(vr, n), slice_arg(value, n)) else {
                return Err(null_args("fmi2SetInteger"));
            };
            inst.set(vr, v, "fmi2SetInteger", |x| Value::Integer(*x))
        })
    }
}

/// fmi2SetBoolean.
///
/// # Safety
/// As for [`set_real`].
pub unsafe fn set_boolean<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2SetBoolean", mask::SET, |inst| {
            let (Some(vr), Some(v)) = (slice_arg(vr, n), slice_arg(value, n)) else {
                return Err(null_args("fmi2SetBoolean"));
            };
            inst.set(vr, v, "fmi2SetBoolean", |x| Value::Boolean(*x != 0))
        })
    }
}

/// fmi2SetString.
///
/// # Safety
/// As for [`set_real`]; each string is NUL-terminated.
pub unsafe fn set_string<M: Model>(
    c: Component,
    vr: *const c_uint,
    n: usize,
    value: *const *const c_char,
) -> c_int {
    // SAFETY: forwarded contract; slices per the FMI calling convention.
    unsafe {
        guarded::<M>(c, "fmi2SetString", mask::SET, |inst| {
            let (Some(vr), Some(v)) = (slice_arg(vr, n), slice_arg(value, n)) else {
                return Err(null_args("fmi2SetString"));
            };
            let owned: Vec<String> = v
                .iter()
                // SAFETY: NUL-terminated strings per the calling convention.
                .map(|p| str_arg(*p).map(|s| s.into_owned()).unwrap_or_default())
                .collect();
            inst.set(vr, &owned, "fmi2SetString", |s| Value::String(s))
        })
    }
}

/// # Safety
/// `s` is null or a pointer returned by this FMU's get/deserialize state functions.
unsafe fn saved<'a>(s: FmuState) -> Option<&'a mut SavedState> {
    if s.is_null() {
        return None;
    }
    // SAFETY: non-null pointer handed out by `fmu_state_object` (a Box<SavedState>);
    // the magic rejects foreign pointers in the common case.
    let st = unsafe { &mut *(s as *mut SavedState) };
    (st.magic == STATE_MAGIC).then_some(st)
}

/// Stores `bytes` into `*slot`: reuses the object already there, else allocates one.
///
/// # Safety
/// `slot` is a valid pointer to an fmi2FMUstate (null or one of ours).
unsafe fn fmu_state_object(slot: *mut FmuState, bytes: Vec<u8>) -> Result<(), Failure> {
    if slot.is_null() {
        return Err(Failure::rejected("the FMUstate pointer is NULL"));
    }
    // SAFETY: `slot` is valid for reads and writes per the contract.
    let current = unsafe { *slot };
    if current.is_null() {
        let b = Box::new(SavedState {
            magic: STATE_MAGIC,
            bytes,
        });
        // SAFETY: as above.
        unsafe { *slot = Box::into_raw(b) as FmuState };
        return Ok(());
    }
    // SAFETY: non-null *slot must be a state this FMU returned (checked by magic).
    match unsafe { saved(current) } {
        Some(st) => {
            st.bytes = bytes;
            Ok(())
        }
        None => Err(Failure::rejected(
            "*FMUstate is neither NULL nor an FMU state of this FMU",
        )),
    }
}

/// fmi2GetFMUstate.
///
/// # Safety
/// As for [`guarded`]; `state` points to an fmi2FMUstate.
pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2GetFMUstate", mask::FMU_STATE, |inst| {
            fmu_state_object(state, inst.save())?;
            Ok(Status::Ok)
        })
    }
}

/// fmi2SetFMUstate.
///
/// # Safety
/// As for [`guarded`]; `state` is an FMU state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(c: Component, state: FmuState) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2SetFMUstate", mask::FMU_STATE, |inst| {
            let st = saved(state).ok_or_else(|| {
                Failure::rejected("FMUstate is NULL or not an FMU state of this FMU")
            })?;
            inst.restore(&st.bytes)
        })
    }
}

/// fmi2FreeFMUstate.
///
/// # Safety
/// As for [`guarded`]; `state` points to an fmi2FMUstate.
pub unsafe fn free_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2FreeFMUstate", mask::FMU_STATE, |_| {
            if state.is_null() || (*state).is_null() {
                return Ok(Status::Ok);
            }
            if saved(*state).is_none() {
                return Err(Failure::rejected(
                    "*FMUstate is not an FMU state of this FMU",
                ));
            }
            // SAFETY: one of our Box<SavedState>; cleared magic and nulled slot make a
            // double free of the same slot harmless.
            let mut b = Box::from_raw(*state as *mut SavedState);
            b.magic = 0;
            drop(b);
            *state = std::ptr::null_mut();
            Ok(Status::Ok)
        })
    }
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// As for [`guarded`]; `size` is writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, |_| {
            let st = saved(state).ok_or_else(|| {
                Failure::rejected("FMUstate is NULL or not an FMU state of this FMU")
            })?;
            if size.is_null() {
                return Err(Failure::rejected("size is NULL"));
            }
            *size = st.bytes.len();
            Ok(Status::Ok)
        })
    }
}

/// fmi2SerializeFMUstate.
///
/// # Safety
/// As for [`guarded`]; `buf` has `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    state: FmuState,
    buf: *mut u8,
    size: usize,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2SerializeFMUstate", mask::FMU_STATE, |_| {
            let st = saved(state).ok_or_else(|| {
                Failure::rejected("FMUstate is NULL or not an FMU state of this FMU")
            })?;
            if size < st.bytes.len() {
                return Err(Failure::rejected(format!(
                    "the buffer has {size} bytes but the state needs {} (ask \
                     fmi2SerializedFMUstateSize)",
                    st.bytes.len()
                )));
            }
            let out = slice_mut_arg(buf, st.bytes.len())
                .ok_or_else(|| Failure::rejected("serializedState is NULL"))?;
            out.copy_from_slice(&st.bytes);
            Ok(Status::Ok)
        })
    }
}

/// fmi2DeSerializeFMUstate: checks the buffer completely (header, checksum, GUID, model
/// part) before handing out a state.
///
/// # Safety
/// As for [`guarded`]; `buf` has `size` readable bytes; `state` points to an fmi2FMUstate.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Component,
    buf: *const u8,
    size: usize,
    state: *mut FmuState,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, |inst| {
            let bytes =
                slice_arg(buf, size).ok_or_else(|| Failure::rejected("serializedState is NULL"))?;
            inst.check_state(bytes)?;
            fmu_state_object(state, bytes.to_vec())?;
            Ok(Status::Ok)
        })
    }
}

/// Functions this FMU declares unsupported (capability flags false): fmi2Error.
///
/// # Safety
/// As for [`guarded`].
pub unsafe fn unsupported<M: Model>(c: Component, fname: &str, allowed: u8, why: &str) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, fname, allowed, |_| {
            Err(Failure::rejected(format!("not supported: {why}")))
        })
    }
}

/// fmi2DoStep.
///
/// # Safety
/// As for [`guarded`].
pub unsafe fn do_step<M: Model>(c: Component, t: f64, h: f64, _no_set_prior: Fmi2Boolean) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2DoStep", mask::DO_STEP, |inst| {
            inst.log_call(|| {
                format!("fmi2DoStep(currentCommunicationPoint={t:e}, communicationStepSize={h:e})")
            });
            inst.do_step(t, h)
        })
    }
}

/// fmi2GetStatus / fmi2GetRealStatus / fmi2GetIntegerStatus / fmi2GetBooleanStatus /
/// fmi2GetStringStatus: what is available is answered, the rest is fmi2Discard.
///
/// # Safety
/// As for [`guarded`]; `value` is writable.
pub unsafe fn get_status<M: Model, T>(
    c: Component,
    fname: &str,
    kind: c_int,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, c_int) -> Option<T>,
) -> c_int {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, fname, mask::GET_STATUS, |inst| {
            if value.is_null() {
                return Err(Failure::rejected("value is NULL"));
            }
            match answer(inst, kind) {
                Some(v) => {
                    *value = v;
                    Ok(Status::Ok)
                }
                None => {
                    inst.log.log(
                        Status::Discard,
                        "logStatusDiscard",
                        &format!("{fname}: status kind {kind} is not available from this FMU"),
                    );
                    Ok(Status::Discard)
                }
            }
        })
    }
}

pub fn status_answer<M: Model>(inst: &Instance<M>, kind: c_int) -> Option<c_int> {
    (kind == STATUS_KIND_DO_STEP).then(|| if inst.terminated() { Status::Discard } else { Status::Ok } as c_int)
}
pub fn real_status_answer<M: Model>(inst: &Instance<M>, kind: c_int) -> Option<f64> {
    (kind == STATUS_KIND_LAST_SUCCESSFUL_TIME).then(|| inst.last_successful_time())
}
pub fn boolean_status_answer<M: Model>(inst: &Instance<M>, kind: c_int) -> Option<c_int> {
    (kind == STATUS_KIND_TERMINATED).then(|| c_int::from(inst.terminated()))
}
/// fmi2Pending (kind 1) never applies: fmi2DoStep is synchronous.
pub fn no_answer<M: Model, T>(_: &Instance<M>, _kind: c_int) -> Option<T> {
    None
}

/// The expansion of [`export_fmu!`](crate::export_fmu): the 34 FMI 2.0 CS functions.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmu_impl {
    ($model:ty) => {
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::ffi::get_types_platform()
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi::get_version()
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: *mut ::std::ffi::c_void,
            on: ::std::ffi::c_int,
            n: usize,
            cats: *const *const ::std::ffi::c_char,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::set_debug_logging::<$model>(c, on, n, cats) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            name: *const ::std::ffi::c_char,
            ty: ::std::ffi::c_int,
            guid: *const ::std::ffi::c_char,
            res: *const ::std::ffi::c_char,
            cb: *const $crate::ffi::CallbackFunctions,
            visible: ::std::ffi::c_int,
            logging_on: ::std::ffi::c_int,
        ) -> *mut ::std::ffi::c_void {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::instantiate::<$model>(name, ty, guid, res, cb, visible, logging_on)
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: *mut ::std::ffi::c_void) {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::free_instance::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: *mut ::std::ffi::c_void,
            tol_def: ::std::ffi::c_int,
            tol: f64,
            start: f64,
            stop_def: ::std::ffi::c_int,
            stop: f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::setup_experiment::<$model>(c, tol_def, tol, start, stop_def, stop)
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: *mut ::std::ffi::c_void,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::enter_initialization_mode::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: *mut ::std::ffi::c_void,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::exit_initialization_mode::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Terminate(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::terminate::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Reset(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::reset::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetReal(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *mut f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::get_real::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *mut ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::get_integer::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *mut ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::get_boolean::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetString(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *mut *const ::std::ffi::c_char,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::get_string::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetReal(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *const f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::set_real::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *const ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::set_integer::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *const ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::set_boolean::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetString(
            c: *mut ::std::ffi::c_void,
            vr: *const ::std::ffi::c_uint,
            n: usize,
            v: *const *const ::std::ffi::c_char,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::set_string::<$model>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: *mut ::std::ffi::c_void,
            s: *mut *mut ::std::ffi::c_void,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::get_fmu_state::<$model>(c, s) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: *mut ::std::ffi::c_void,
            s: *mut ::std::ffi::c_void,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::set_fmu_state::<$model>(c, s) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: *mut ::std::ffi::c_void,
            s: *mut *mut ::std::ffi::c_void,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::free_fmu_state::<$model>(c, s) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: *mut ::std::ffi::c_void,
            s: *mut ::std::ffi::c_void,
            size: *mut usize,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::serialized_fmu_state_size::<$model>(c, s, size) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: *mut ::std::ffi::c_void,
            s: *mut ::std::ffi::c_void,
            buf: *mut u8,
            size: usize,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::serialize_fmu_state::<$model>(c, s, buf, size) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: *mut ::std::ffi::c_void,
            buf: *const u8,
            size: usize,
            s: *mut *mut ::std::ffi::c_void,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::deserialize_fmu_state::<$model>(c, buf, size, s) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: *mut ::std::ffi::c_void,
            _u: *const ::std::ffi::c_uint,
            _nu: usize,
            _z: *const ::std::ffi::c_uint,
            _nz: usize,
            _dv: *const f64,
            _dz: *mut f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::unsupported::<$model>(
                    c,
                    "fmi2GetDirectionalDerivative",
                    $crate::__mask::GET_DIRECTIONAL_DERIVATIVE,
                    "providesDirectionalDerivative is false",
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: *mut ::std::ffi::c_void,
            _vr: *const ::std::ffi::c_uint,
            _n: usize,
            _order: *const ::std::ffi::c_int,
            _v: *const f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::unsupported::<$model>(
                    c,
                    "fmi2SetRealInputDerivatives",
                    $crate::__mask::SET_REAL_INPUT_DERIVATIVES,
                    "canInterpolateInputs is false",
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: *mut ::std::ffi::c_void,
            _vr: *const ::std::ffi::c_uint,
            _n: usize,
            _order: *const ::std::ffi::c_int,
            _v: *mut f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::unsupported::<$model>(
                    c,
                    "fmi2GetRealOutputDerivatives",
                    $crate::__mask::GET_REAL_OUTPUT_DERIVATIVES,
                    "maxOutputDerivativeOrder is 0",
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: *mut ::std::ffi::c_void,
            t: f64,
            h: f64,
            no_set_prior: ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe { $crate::ffi::do_step::<$model>(c, t, h, no_set_prior) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CancelStep(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::unsupported::<$model>(
                    c,
                    "fmi2CancelStep",
                    $crate::__mask::CANCEL_STEP,
                    "fmi2DoStep is synchronous, no step is ever in progress",
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: *mut ::std::ffi::c_void,
            kind: ::std::ffi::c_int,
            v: *mut ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::get_status::<$model, ::std::ffi::c_int>(
                    c,
                    "fmi2GetStatus",
                    kind,
                    v,
                    $crate::ffi::status_answer::<$model>,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: *mut ::std::ffi::c_void,
            kind: ::std::ffi::c_int,
            v: *mut f64,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::get_status::<$model, f64>(
                    c,
                    "fmi2GetRealStatus",
                    kind,
                    v,
                    $crate::ffi::real_status_answer::<$model>,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: *mut ::std::ffi::c_void,
            kind: ::std::ffi::c_int,
            v: *mut ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::get_status::<$model, ::std::ffi::c_int>(
                    c,
                    "fmi2GetIntegerStatus",
                    kind,
                    v,
                    $crate::ffi::no_answer::<$model, ::std::ffi::c_int>,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: *mut ::std::ffi::c_void,
            kind: ::std::ffi::c_int,
            v: *mut ::std::ffi::c_int,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::get_status::<$model, ::std::ffi::c_int>(
                    c,
                    "fmi2GetBooleanStatus",
                    kind,
                    v,
                    $crate::ffi::boolean_status_answer::<$model>,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: *mut ::std::ffi::c_void,
            kind: ::std::ffi::c_int,
            v: *mut *const ::std::ffi::c_char,
        ) -> ::std::ffi::c_int {
            // SAFETY: the importer upholds the FMI 2.0 calling convention.
            unsafe {
                $crate::ffi::get_status::<$model, *const ::std::ffi::c_char>(
                    c,
                    "fmi2GetStringStatus",
                    kind,
                    v,
                    $crate::ffi::no_answer::<$model, *const ::std::ffi::c_char>,
                )
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::resource_path;
    use std::path::PathBuf;

    #[test]
    fn resource_uris() {
        let p = |s: &str| resource_path(s);
        let want = Some(PathBuf::from("/tmp/my fmu/resources"));
        assert_eq!(p("file:///tmp/my%20fmu/resources"), want);
        assert_eq!(p("file:///tmp/my%20fmu/resources/"), want);
        assert_eq!(p("file:/tmp/my%20fmu/resources/"), want);
        assert_eq!(p("file://localhost/tmp/my%20fmu/resources"), want);
        assert_eq!(p("file://otherhost/tmp"), None);
        assert_eq!(p("http://x/y"), None);
        assert_eq!(p("file:///tmp/bad%zz"), None);
        assert_eq!(p("file:///"), Some(PathBuf::from("/")));
        assert_eq!(p("file:///%C3%A9t%C3%A9"), Some(PathBuf::from("/été")));
    }
}

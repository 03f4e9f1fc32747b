//! Loading an FMU binary the way an importer does: `dlopen` the shared library, look up
//! every FMI 2.0 function with `dlsym` (fmpy fails on any missing one, so do we) and keep
//! typed pointers to the ones the cycles call.

use anyhow::{bail, Result};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::Path;

pub type Component = *mut c_void;
pub type FmuState = *mut c_void;
pub type Vr = u32;

/// The FMI 2.0 status codes.
pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;

/// `fmi2CallbackLogger` with its fixed arguments only, declared non-variadic as fmpy
/// does (Rust cannot define C-variadic functions): the export layer passes the message
/// through a `"%s"`-free, `%`-escaped format and no variadic argument, and on x86_64 SysV
/// such a call is ABI-compatible with this definition.
pub type LoggerFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

/// All 34 FMI 2.0 functions a Co-Simulation FMU exports (Model Exchange-only ones are not
/// looked up by CS importers).
pub const ALL_FUNCTIONS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

type Fn0 = unsafe extern "C" fn(Component) -> c_int;

/// The functions the cycles call, typed as in `fmi2FunctionTypes.h`.
#[derive(Debug, Clone, Copy)]
pub struct Api {
    pub get_version: unsafe extern "C" fn() -> *const c_char,
    pub get_types_platform: unsafe extern "C" fn() -> *const c_char,
    pub instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const CallbackFunctions,
        c_int,
        c_int,
    ) -> Component,
    pub free_instance: unsafe extern "C" fn(Component),
    pub set_debug_logging:
        unsafe extern "C" fn(Component, c_int, usize, *const *const c_char) -> c_int,
    pub setup_experiment: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int,
    pub enter_initialization_mode: Fn0,
    pub exit_initialization_mode: Fn0,
    pub terminate: Fn0,
    pub reset: Fn0,
    pub get_real: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> c_int,
    pub get_integer: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> c_int,
    pub get_boolean: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> c_int,
    pub set_real: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> c_int,
    pub set_integer: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> c_int,
    pub set_boolean: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> c_int,
    pub get_fmu_state: unsafe extern "C" fn(Component, *mut FmuState) -> c_int,
    pub set_fmu_state: unsafe extern "C" fn(Component, FmuState) -> c_int,
    pub free_fmu_state: unsafe extern "C" fn(Component, *mut FmuState) -> c_int,
    pub serialized_fmu_state_size: unsafe extern "C" fn(Component, FmuState, *mut usize) -> c_int,
    pub serialize_fmu_state: unsafe extern "C" fn(Component, FmuState, *mut u8, usize) -> c_int,
    pub deserialize_fmu_state:
        unsafe extern "C" fn(Component, *const u8, usize, *mut FmuState) -> c_int,
    pub do_step: unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int,
}

/// A `dlopen`ed FMU binary.
#[derive(Debug)]
pub struct Library {
    handle: *mut c_void,
    pub api: Api,
}

fn dl_error() -> String {
    // SAFETY: dlerror returns null or a NUL-terminated string owned by libc, valid until
    // the next dl* call on this thread; we copy it at once.
    unsafe {
        let e = libc::dlerror();
        if e.is_null() {
            "(no dlerror message)".into()
        } else {
            CStr::from_ptr(e).to_string_lossy().into_owned()
        }
    }
}

impl Library {
    /// `dlopen(path, RTLD_NOW | RTLD_LOCAL)` (as fmpy's ctypes.CDLL does) and resolve all
    /// FMI 2.0 functions.
    pub fn open(path: &Path) -> Result<Library> {
        let c_path = CString::new(path.as_os_str().as_encoded_bytes())?;
        // SAFETY: a NUL-terminated path; loading runs the library's initialisers, which
        // is what we are testing.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if handle.is_null() {
            bail!("dlopen({}) failed: {}", path.display(), dl_error());
        }
        let mut missing = Vec::new();
        for name in ALL_FUNCTIONS {
            if sym(handle, name).is_null() {
                missing.push(name);
            }
        }
        if !missing.is_empty() {
            // SAFETY: the handle from dlopen above, closed once.
            unsafe { libc::dlclose(handle) };
            bail!(
                "{} does not export {} (an importer such as fmpy refuses to load it)",
                path.display(),
                missing.join(", ")
            );
        }
        macro_rules! f {
            ($name:literal) => {{
                let p = sym(handle, $name);
                // SAFETY: non-null (checked above for every name of ALL_FUNCTIONS) and
                // the export layer defines it with exactly the C signature of
                // fmi2FunctionTypes.h that the field's type spells out.
                unsafe { fn_ptr(p) }
            }};
        }
        let api = Api {
            get_version: f!("fmi2GetVersion"),
            get_types_platform: f!("fmi2GetTypesPlatform"),
            instantiate: f!("fmi2Instantiate"),
            free_instance: f!("fmi2FreeInstance"),
            set_debug_logging: f!("fmi2SetDebugLogging"),
            setup_experiment: f!("fmi2SetupExperiment"),
            enter_initialization_mode: f!("fmi2EnterInitializationMode"),
            exit_initialization_mode: f!("fmi2ExitInitializationMode"),
            terminate: f!("fmi2Terminate"),
            reset: f!("fmi2Reset"),
            get_real: f!("fmi2GetReal"),
            get_integer: f!("fmi2GetInteger"),
            get_boolean: f!("fmi2GetBoolean"),
            set_real: f!("fmi2SetReal"),
            set_integer: f!("fmi2SetInteger"),
            set_boolean: f!("fmi2SetBoolean"),
            get_fmu_state: f!("fmi2GetFMUstate"),
            set_fmu_state: f!("fmi2SetFMUstate"),
            free_fmu_state: f!("fmi2FreeFMUstate"),
            serialized_fmu_state_size: f!("fmi2SerializedFMUstateSize"),
            serialize_fmu_state: f!("fmi2SerializeFMUstate"),
            deserialize_fmu_state: f!("fmi2DeSerializeFMUstate"),
            do_step: f!("fmi2DoStep"),
        };
        Ok(Library { handle, api })
    }

    /// `dlclose`. Kept explicit (no `Drop`): the normal runs keep the library loaded until
    /// the process exits, as fmpy does for an FMU it keeps, so that process-wide caches
    /// are "still reachable" for valgrind; the reload runs close it on purpose.
    pub fn close(self) -> Result<()> {
        // SAFETY: the handle from dlopen, closed once (self is consumed); no pointer into
        // the library is used afterwards (the Api copy dies with self).
        if unsafe { libc::dlclose(self.handle) } != 0 {
            bail!("dlclose failed: {}", dl_error());
        }
        Ok(())
    }

    /// Whether the library at `path` is still mapped (`dlopen` with `RTLD_NOLOAD`).
    pub fn is_loaded(path: &Path) -> bool {
        let Ok(c_path) = CString::new(path.as_os_str().as_encoded_bytes()) else {
            return false;
        };
        // SAFETY: RTLD_NOLOAD never loads; a non-null result is a new reference that we
        // release at once.
        unsafe {
            let h = libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD);
            if h.is_null() {
                false
            } else {
                libc::dlclose(h);
                true
            }
        }
    }

    /// `fmi2GetVersion()` and `fmi2GetTypesPlatform()`.
    pub fn version_and_platform(&self) -> (String, String) {
        // SAFETY: both return static NUL-terminated strings (export layer contract).
        unsafe {
            (
                CStr::from_ptr((self.api.get_version)())
                    .to_string_lossy()
                    .into_owned(),
                CStr::from_ptr((self.api.get_types_platform)())
                    .to_string_lossy()
                    .into_owned(),
            )
        }
    }
}

/// Reinterprets a symbol address as the function pointer type `F`.
///
/// # Safety
/// `p` is the non-null address of a function whose C signature is `F`.
unsafe fn fn_ptr<F: Copy>(p: *mut c_void) -> F {
    assert_eq!(std::mem::size_of::<F>(), std::mem::size_of::<*mut c_void>());
    // SAFETY: same size (asserted); a function pointer is a code address, and the caller
    // guarantees the signature.
    unsafe { std::mem::transmute_copy::<*mut c_void, F>(&p) }
}

fn sym(handle: *mut c_void, name: &str) -> *mut c_void {
    let c = CString::new(name).expect("function names have no NUL");
    // SAFETY: a live handle from dlopen and a NUL-terminated name.
    unsafe { libc::dlsym(handle, c.as_ptr()) }
}

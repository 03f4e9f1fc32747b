//! A minimal importer over the C functions `export_fmu!` generated for the controller,
//! called exactly as a host would (shared by the tests and the FMI step bench).

#![allow(dead_code)]

use fmu_controller as fmu;
use model_description::feedback_controller::{self, Var};
use model_description::VarEnum;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::Mutex;

pub const OK: c_int = 0;
pub const ERROR: c_int = 3;

/// The log of one instance: (status, category, message).
type Log = Mutex<Vec<(c_int, String, String)>>;

/// fmi2CallbackLogger with the fixed arguments only: the layer passes the message as the
/// format (with `%` doubled) and no variadic arguments, which on x86_64 SysV is
/// ABI-compatible with this non-variadic definition. Must not panic.
unsafe extern "C" fn logger(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: env is the boxed Log of the instance; the strings are NUL-terminated.
    unsafe {
        let log = &*(env as *const Log);
        let category = CStr::from_ptr(category).to_string_lossy().into_owned();
        let message = CStr::from_ptr(message).to_string_lossy().replace("%%", "%");
        if let Ok(mut l) = log.lock() {
            l.push((status, category, message));
        }
    }
}

#[repr(C)]
struct Callbacks {
    logger: *const c_void,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

/// One FMU instance.
pub struct Fmu {
    pub c: *mut c_void,
    log: Box<Log>,
    _cb: Box<Callbacks>,
}

// SAFETY: an instance is used by one thread at a time (moved, never shared); the layer
// keeps no thread-local state.
unsafe impl Send for Fmu {}

impl Fmu {
    pub fn new() -> Fmu {
        let guid = CString::new(feedback_controller::model_description().guid()).unwrap();
        let log: Box<Log> = Box::default();
        let cb = Box::new(Callbacks {
            logger: logger as *const c_void,
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env: &*log as *const Log as *mut c_void,
        });
        // SAFETY: valid strings and a struct laid out as fmi2CallbackFunctions.
        let c = unsafe {
            fmu::fmi2Instantiate(
                c"ctrl".as_ptr(),
                1,
                guid.as_ptr(),
                std::ptr::null(),
                &*cb as *const Callbacks as *const _,
                0,
                0, // loggingOn: errors are logged anyway; `log_all` enables the rest
            )
        };
        assert!(!c.is_null(), "{:?}", log.lock().unwrap());
        Fmu { c, log, _cb: cb }
    }

    /// Enables every log category (events included).
    pub fn log_all(&self) {
        // SAFETY: valid instance, no categories = all.
        assert_eq!(
            unsafe { fmu::fmi2SetDebugLogging(self.c, 1, 0, std::ptr::null()) },
            OK
        );
    }

    pub fn messages(&self) -> Vec<String> {
        self.log
            .lock()
            .unwrap()
            .iter()
            .map(|m| m.2.clone())
            .collect()
    }

    pub fn last(&self) -> String {
        self.messages().last().cloned().unwrap_or_default()
    }

    pub fn set_real(&self, v: Var, x: f64) -> c_int {
        // SAFETY: one VR, one value.
        unsafe { fmu::fmi2SetReal(self.c, &v.value_reference(), 1, &x) }
    }

    pub fn set_int(&self, v: Var, x: c_int) -> c_int {
        // SAFETY: one VR, one value.
        unsafe { fmu::fmi2SetInteger(self.c, &v.value_reference(), 1, &x) }
    }

    pub fn real(&self, v: Var) -> f64 {
        let mut x = f64::NAN;
        // SAFETY: one VR, one slot.
        let s = unsafe { fmu::fmi2GetReal(self.c, &v.value_reference(), 1, &mut x) };
        assert_eq!(s, OK, "get {v:?}: {}", self.last());
        x
    }

    pub fn int(&self, v: Var) -> c_int {
        let mut x = -7;
        // SAFETY: one VR, one slot.
        let s = unsafe { fmu::fmi2GetInteger(self.c, &v.value_reference(), 1, &mut x) };
        assert_eq!(s, OK, "get {v:?}: {}", self.last());
        x
    }

    pub fn boolean(&self, v: Var) -> bool {
        let mut x = -7;
        // SAFETY: one VR, one slot.
        let s = unsafe { fmu::fmi2GetBoolean(self.c, &v.value_reference(), 1, &mut x) };
        assert_eq!(s, OK, "get {v:?}: {}", self.last());
        x != 0
    }

    /// Setup, enter and exit initialisation at t0; returns ExitInitializationMode's status.
    pub fn try_init(&self, t0: f64) -> c_int {
        // SAFETY: valid instance.
        unsafe {
            assert_eq!(fmu::fmi2SetupExperiment(self.c, 0, 0.0, t0, 0, 0.0), OK);
            assert_eq!(fmu::fmi2EnterInitializationMode(self.c), OK);
            fmu::fmi2ExitInitializationMode(self.c)
        }
    }

    pub fn init(&self, t0: f64) {
        assert_eq!(self.try_init(t0), OK, "{:?}", self.messages());
    }

    pub fn step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: valid instance.
        unsafe { fmu::fmi2DoStep(self.c, t, h, 1) }
    }

    pub fn reset(&self) -> c_int {
        // SAFETY: valid instance.
        unsafe { fmu::fmi2Reset(self.c) }
    }

    /// fmi2GetFMUstate; free it with [`Fmu::free_state`].
    pub fn get_state(&self) -> *mut c_void {
        let mut s = std::ptr::null_mut();
        // SAFETY: valid instance and out pointer.
        assert_eq!(unsafe { fmu::fmi2GetFMUstate(self.c, &mut s) }, OK);
        s
    }

    pub fn set_state(&self, s: *mut c_void) -> c_int {
        // SAFETY: a state from this FMU.
        unsafe { fmu::fmi2SetFMUstate(self.c, s) }
    }

    pub fn free_state(&self, mut s: *mut c_void) {
        // SAFETY: a state from this FMU, freed once.
        assert_eq!(unsafe { fmu::fmi2FreeFMUstate(self.c, &mut s) }, OK);
    }

    /// Serialises an FMU state to bytes.
    pub fn serialize(&self, s: *mut c_void) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: valid instance and state; the buffer has the size asked for.
        unsafe {
            assert_eq!(fmu::fmi2SerializedFMUstateSize(self.c, s, &mut n), OK);
            let mut buf = vec![0u8; n];
            assert_eq!(
                fmu::fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr(), n),
                OK
            );
            buf
        }
    }

    /// Deserialises bytes into a new FMU state of this instance.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<*mut c_void, String> {
        let mut s = std::ptr::null_mut();
        // SAFETY: valid instance, buffer and out pointer.
        let status =
            unsafe { fmu::fmi2DeSerializeFMUstate(self.c, bytes.as_ptr(), bytes.len(), &mut s) };
        if status == OK {
            Ok(s)
        } else {
            Err(self.last())
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: an instance from fmi2Instantiate, freed once.
        unsafe { fmu::fmi2FreeInstance(self.c) }
    }
}

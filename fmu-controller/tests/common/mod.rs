//! The controller's freshly built cdylib loaded through `fmi2-import` and called exactly
//! as a host would (shared by the tests and the FMI step bench).

#![allow(dead_code)]

use feedback_controller::FeedbackController;
use fmi2_import::sys::{fmi2Component, fmi2Status, Fmi2Functions};
use fmi2_import::{find_cdylib, FmuState, Instance, RawStatus};
use model_description::ModelDescription;
use std::ffi::c_int;
use std::sync::OnceLock;

pub const OK: fmi2Status = fmi2_import::sys::fmi2OK;
pub const ERROR: fmi2Status = fmi2_import::sys::fmi2Error;

/// FeedbackController's binary, loaded once per test process.
pub fn fmu() -> &'static fmi2_import::Fmu {
    static FMU: OnceLock<fmi2_import::Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        let lib = find_cdylib("fmu_controller").unwrap();
        fmi2_import::Fmu::from_parts(lib, model_description()).unwrap()
    })
}

/// The controller's modelDescription, from its declarations.
pub fn model_description() -> ModelDescription {
    fmi2_export::model_description::<FeedbackController>()
}

/// The value reference of a variable, by name.
pub fn vr(name: &str) -> u32 {
    fmu()
        .model_description()
        .variable_named(name)
        .unwrap_or_else(|| panic!("FeedbackController has no variable {name:?}"))
        .value_reference
}

/// The raw function table, for calls the safe API does not make.
pub fn raw() -> &'static Fmi2Functions {
    fmu().functions()
}

fn status(r: fmi2_import::Result<fmi2_import::Status>) -> fmi2Status {
    r.raw_status().expect("a status returned by the FMU")
}

/// One FMU instance (logging off: errors are logged anyway; `log_all` enables the rest).
pub struct Fmu(pub Instance);

impl Fmu {
    pub fn new() -> Fmu {
        Fmu(fmu().instantiate("ctrl").unwrap())
    }

    pub fn c(&self) -> fmi2Component {
        self.0.raw()
    }

    /// Enables every log category (events included).
    pub fn log_all(&self) {
        assert_eq!(status(self.0.set_debug_logging(true, &[])), OK);
    }

    pub fn messages(&self) -> Vec<String> {
        self.0.messages()
    }

    pub fn last(&self) -> String {
        self.0.last_message()
    }

    pub fn set_real(&self, v: &str, x: f64) -> c_int {
        status(self.0.set_real(&[vr(v)], &[x]))
    }

    pub fn set_int(&self, v: &str, x: c_int) -> c_int {
        status(self.0.set_integer(&[vr(v)], &[x]))
    }

    pub fn real(&self, v: &str) -> f64 {
        let r = self.0.real(vr(v));
        r.unwrap_or_else(|e| panic!("get {v:?}: {e}"))
    }

    pub fn int(&self, v: &str) -> c_int {
        let r = self.0.integer(vr(v));
        r.unwrap_or_else(|e| panic!("get {v:?}: {e}"))
    }

    pub fn boolean(&self, v: &str) -> bool {
        let r = self.0.boolean(vr(v));
        r.unwrap_or_else(|e| panic!("get {v:?}: {e}"))
    }

    /// Setup, enter and exit initialisation at t0; returns ExitInitializationMode's status.
    pub fn try_init(&self, t0: f64) -> c_int {
        assert_eq!(status(self.0.setup_experiment(None, t0, None)), OK);
        assert_eq!(status(self.0.enter_initialization_mode()), OK);
        status(self.0.exit_initialization_mode())
    }

    pub fn init(&self, t0: f64) {
        assert_eq!(self.try_init(t0), OK, "{:?}", self.messages());
    }

    pub fn step(&self, t: f64, h: f64) -> c_int {
        status(self.0.do_step(t, h, true))
    }

    pub fn reset(&self) -> c_int {
        status(self.0.reset())
    }

    /// fmi2GetFMUstate; free it with [`Fmu::free_state`].
    pub fn get_state(&self) -> FmuState {
        self.0.get_fmu_state().unwrap()
    }

    pub fn set_state(&self, s: &FmuState) -> c_int {
        status(self.0.set_fmu_state(s))
    }

    pub fn free_state(&self, s: FmuState) {
        assert_eq!(status(self.0.free_fmu_state(s)), OK);
    }

    /// Serialises an FMU state to bytes.
    pub fn serialize(&self, s: &FmuState) -> Vec<u8> {
        self.0.serialize_fmu_state(s).unwrap()
    }

    /// Deserialises bytes into a new FMU state of this instance.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuState, String> {
        self.0.deserialize_fmu_state(bytes).map_err(|_| self.last())
    }
}

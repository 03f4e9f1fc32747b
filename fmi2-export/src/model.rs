//! The safe side: what a model implements and what it is handed.

use model_description::{ModelDescription, VarEnum};
use std::fmt;
use std::path::PathBuf;

/// An error raised by a model. The message is logged (category `logStatusError`) and the
/// call returns `fmi2Error`; say what is wrong and how to fix it, with the numbers.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct ModelError {
    message: String,
}

impl ModelError {
    pub fn new(message: impl Into<String>) -> Self {
        ModelError {
            message: message.into(),
        }
    }
    /// The error for a getter/setter called with a variable of another type (a table and
    /// model that disagree).
    pub fn wrong_type(var: impl fmt::Debug, wanted: &str) -> Self {
        ModelError::new(format!("{var:?} is not a {wanted} variable of this model"))
    }
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ModelError {}

impl From<String> for ModelError {
    fn from(message: String) -> Self {
        ModelError { message }
    }
}

impl From<&str> for ModelError {
    fn from(message: &str) -> Self {
        ModelError::new(message)
    }
}

/// How a step ended.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum StepOutcome {
    /// The step reached `t + h`.
    Continue,
    /// The model ended the simulation (e.g. the atom left the cavity) at `at_time`, in
    /// `[t, t + h]`. fmi2DoStep returns fmi2Discard, `fmi2Terminated` reads true and
    /// `fmi2LastSuccessfulTime` reads `at_time`: importers such as fmpy stop cleanly.
    Terminated { at_time: f64 },
}

/// What an instance knows about itself when it is created.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct InstanceContext {
    pub instance_name: String,
    /// The FMU's `resources/` directory, decoded from the `file:` URI given to
    /// fmi2Instantiate (`None` if the importer gave none or a non-file URI).
    pub resources: Option<PathBuf>,
}

/// The model's handle on the importer's logger: its lines go to category `logEvents`,
/// sent only when debug logging enables it. A failure is reported by returning a
/// [`ModelError`], which the layer logs as `logStatusError`.
pub struct Logger<'a> {
    sink: &'a dyn Fn(&str),
}

impl fmt::Debug for Logger<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Logger")
    }
}

impl<'a> Logger<'a> {
    /// A logger over any sink (tests of a model can collect the lines).
    pub fn new(sink: &'a dyn Fn(&str)) -> Self {
        Logger { sink }
    }
    /// A logger that drops everything.
    pub fn silent() -> Logger<'static> {
        Logger { sink: &|_| {} }
    }
    pub fn event(&self, message: &str) {
        (self.sink)(message)
    }
}

/// A Co-Simulation model. The export layer owns the FMI protocol (states, checks,
/// value references, time, FMU states); the model only sees typed variables.
///
/// Contract:
/// * the layer resolves value references and checks type, causality/variability
///   set rules, finiteness and `[min, max]` against [`Model::model_description`] before
///   calling a setter, so setters only see legal values (they may still reject
///   combinations, e.g. in [`Model::setup`]);
/// * the layer answers the `independent` variable (time) itself;
/// * right after [`Model::new`] (and after fmi2Reset) the layer sets every parameter and
///   input to its table start value, so the table is the one source of start values;
/// * [`Model::save_state`]/[`Model::load_state`] must capture *everything* that
///   influences later outputs (parameters, state, RNG position), so that restoring and
///   stepping on reproduces the original run bit for bit;
/// * errors are returned, never panicked: a panic is caught but makes the instance
///   unusable (fmi2Fatal).
pub trait Model: Sized + Send + 'static {
    /// The table's `Var` enum.
    type Var: VarEnum;

    /// The variable table (from `model_description::<module>::model_description`).
    fn model_description() -> ModelDescription;

    /// A new instance (start values are applied by the layer afterwards).
    fn new(ctx: &InstanceContext) -> Self;

    fn get_real(&self, var: Self::Var) -> Result<f64, ModelError>;
    fn set_real(&mut self, var: Self::Var, value: f64) -> Result<(), ModelError>;

    /// Integer and Enumeration variables.
    fn get_integer(&self, var: Self::Var) -> Result<i32, ModelError> {
        Err(ModelError::wrong_type(var, "Integer"))
    }
    fn set_integer(&mut self, var: Self::Var, _value: i32) -> Result<(), ModelError> {
        Err(ModelError::wrong_type(var, "Integer"))
    }
    fn get_boolean(&self, var: Self::Var) -> Result<bool, ModelError> {
        Err(ModelError::wrong_type(var, "Boolean"))
    }
    fn set_boolean(&mut self, var: Self::Var, _value: bool) -> Result<(), ModelError> {
        Err(ModelError::wrong_type(var, "Boolean"))
    }
    fn get_string(&self, var: Self::Var) -> Result<String, ModelError> {
        Err(ModelError::wrong_type(var, "String"))
    }
    fn set_string(&mut self, var: Self::Var, _value: &str) -> Result<(), ModelError> {
        Err(ModelError::wrong_type(var, "String"))
    }

    /// Called by fmi2ExitInitializationMode: validate parameters together, build
    /// tables, sample initial conditions. `stop_time` as given to fmi2SetupExperiment.
    fn setup(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        log: &Logger,
    ) -> Result<(), ModelError>;

    /// Advances from `t` to `t + h` (h > 0, finite; `t` is the layer's exact clock).
    fn do_step(&mut self, t: f64, h: f64, log: &Logger) -> Result<StepOutcome, ModelError>;

    /// Appends the complete model state to `out` (see [`crate::state::StateWriter`]).
    fn save_state(&self, out: &mut Vec<u8>);

    /// Restores a state written by [`Model::save_state`]; `self` is a fresh instance.
    /// Malformed bytes must give an error (see [`crate::state::StateReader`]).
    fn load_state(&mut self, bytes: &[u8]) -> Result<(), ModelError>;
}

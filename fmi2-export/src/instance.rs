//! One FMU instance: the FMI 2.0 CS state machine and every check, in safe Rust. The
//! `ffi` module only converts C arguments and calls these methods.

use crate::model::{InstanceContext, Logger, Model, ModelError, StepOutcome};
use crate::state::{fnv1a_64, StateReader, StateWriter, FORMAT_VERSION, MAGIC};
use crate::time::SimClock;
use model_description::{Causality, ModelDescription, VarEnum, VarKind, Variability};
use std::collections::HashMap;
use std::ffi::{c_int, c_void, CString};

/// fmi2Status.
#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
#[repr(C)]
pub enum Status {
    Ok = fmi2_sys::fmi2OK as isize,
    Warning = fmi2_sys::fmi2Warning as isize,
    Discard = fmi2_sys::fmi2Discard as isize,
    Error = fmi2_sys::fmi2Error as isize,
    Fatal = fmi2_sys::fmi2Fatal as isize,
}

/// A failed call: `fmi2Error` plus the message to log (panics, the only `fmi2Fatal`,
/// are caught in `ffi::guarded`).
#[derive(Clone, PartialEq, Debug)]
pub struct Failure {
    pub message: String,
    /// Whether the instance moves to the Error state (model errors), or the call is
    /// merely rejected without effect (argument and state errors).
    pub enter_error_state: bool,
}

impl Failure {
    /// A rejected call: no effect, state unchanged.
    pub fn rejected(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            enter_error_state: false,
        }
    }
    /// The model failed: the instance is in the Error state afterwards.
    pub fn model(e: ModelError) -> Self {
        Failure {
            message: e.message().to_owned(),
            enter_error_state: true,
        }
    }
}

/// The result of a call: a non-error status, or a failure.
pub type CallResult = Result<Status, Failure>;

/// The FMI 2.0 Co-Simulation states (spec §4.2.4). `StepInProgress` and `StepCanceled`
/// never occur: fmi2DoStep is synchronous.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepFailed = 8,
    Terminated = 16,
    Error = 32,
    Fatal = 64,
}

impl State {
    const ALL: [State; 7] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
    fn from_u8(b: u8) -> Option<State> {
        State::ALL.into_iter().find(|s| *s as u8 == b)
    }
    /// The states of a mask, for messages.
    pub fn names(mask: u8) -> String {
        let v: Vec<String> = State::ALL
            .iter()
            .filter(|s| mask & **s as u8 != 0)
            .map(|s| format!("{s:?}"))
            .collect();
        if v.is_empty() {
            "none (never allowed in this FMU)".into()
        } else {
            v.join(", ")
        }
    }
}

/// Allowed-state masks per function (FMI 2.0 §4.2.4 state table).
pub mod mask {
    use super::State::*;
    const S: u8 = 0;
    pub const NOT_FATAL: u8 = S
        | Instantiated as u8
        | InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | Terminated as u8
        | Error as u8;
    pub const ANY: u8 = NOT_FATAL | Fatal as u8;
    pub const SET_DEBUG_LOGGING: u8 = NOT_FATAL;
    pub const SETUP_EXPERIMENT: u8 = Instantiated as u8;
    pub const ENTER_INITIALIZATION_MODE: u8 = Instantiated as u8;
    pub const EXIT_INITIALIZATION_MODE: u8 = InitializationMode as u8;
    pub const TERMINATE: u8 = StepComplete as u8 | StepFailed as u8;
    pub const RESET: u8 = NOT_FATAL;
    pub const GET: u8 = InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | Terminated as u8
        | Error as u8;
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepComplete as u8;
    pub const FMU_STATE: u8 = NOT_FATAL;
    pub const GET_DIRECTIONAL_DERIVATIVE: u8 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u8 = SET;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u8 =
        StepComplete as u8 | StepFailed as u8 | Terminated as u8 | Error as u8;
    pub const DO_STEP: u8 = StepComplete as u8;
    /// fmi2CancelStep is only legal in StepInProgress, which never occurs.
    pub const CANCEL_STEP: u8 = 0;
    pub const GET_STATUS: u8 = StepComplete as u8 | StepFailed as u8 | Terminated as u8;
}

/// The importer's logger: `void logger(env, instanceName, status, category, message, ...)`.
pub type LoggerFn = fmi2_sys::fmi2CallbackLogger;

/// Where log lines go: the importer's callback (if any) and the enabled categories.
pub(crate) struct LogTarget {
    pub(crate) logger: Option<LoggerFn>,
    pub(crate) env: *mut c_void,
    pub(crate) instance_name: CString,
    pub(crate) logging_on: bool,
    /// Enabled category names; empty with logging on means all.
    pub(crate) categories: Vec<String>,
}

/// Replaces NUL bytes, which would truncate a C string, by U+FFFD.
pub(crate) fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("NUL bytes were replaced")
}

impl LogTarget {
    /// Sends one line to the importer. Lines of status Warning and worse always go out;
    /// other categories only when debug logging enables them (see the crate docs).
    pub(crate) fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        if status == Status::Ok && !self.enabled(category) {
            return;
        }
        let category = c_string(category);
        // The message is the format string with every '%' doubled: it then contains no
        // conversion specifier, so a printf-style logger reads no variadic argument and
        // prints the text exactly, while loggers that take the 5th argument literally
        // (fmpy declares the callback non-variadic) also get the text. Passing it as the
        // argument of "%s" would be printf-safe too, but fmpy would only ever show "%s".
        let format = c_string(&message.replace('%', "%%"));
        // SAFETY: `logger` is the importer's fmi2CallbackLogger. The format has no
        // conversion specifiers (see above), so no variadic argument is read; all strings
        // are NUL-terminated CStrings that outlive the call; `env` is the importer's own
        // pointer, passed back untouched as the standard requires.
        unsafe {
            logger(
                self.env,
                self.instance_name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                format.as_ptr(),
            )
        }
    }
    pub(crate) fn enabled(&self, category: &str) -> bool {
        self.logger.is_some()
            && self.logging_on
            && (self.categories.is_empty() || self.categories.iter().any(|c| c == category))
    }
    pub(crate) fn error(&self, message: &str) {
        self.log(Status::Error, "logStatusError", message)
    }
}

/// The layer's view of one variable.
struct VarInfo<V> {
    index: usize,
    var: V,
}

/// The layer's part of an FMU state.
#[derive(Clone, Copy, PartialEq, Debug)]
struct LayerState {
    state: State,
    clock: SimClock,
    start_time: f64,
    stop_time: Option<f64>,
    terminated: bool,
}

impl LayerState {
    fn initial() -> Self {
        LayerState {
            state: State::Instantiated,
            clock: SimClock::new(0.0),
            start_time: 0.0,
            stop_time: None,
            terminated: false,
        }
    }
}

/// Identifies our instances behind the opaque fmi2Component pointer.
pub(crate) const INSTANCE_MAGIC: u64 = 0x464d_4932_5253_494e; // "FMI2RSIN"

/// One instance. `#[repr(C)]` keeps `magic` at offset 0 for the pointer check.
#[repr(C)]
pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub(crate) log: LogTarget,
    md: ModelDescription,
    guid: String,
    vars: HashMap<u32, VarInfo<M::Var>>,
    ctx: InstanceContext,
    layer: LayerState,
    model: M,
    /// Keeps the strings returned by fmi2GetString alive until the next call.
    pub(crate) string_buffer: Vec<CString>,
    /// The FMU states handed out and not freed yet; freed with the instance.
    pub(crate) fmu_states: crate::ffi::FmuStates,
}

impl<M: Model> std::fmt::Debug for Instance<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("model", &self.md.model_name)
            .field("instance_name", &self.ctx.instance_name)
            .field("state", &self.layer.state)
            .field("time", &self.layer.clock.now())
            .finish_non_exhaustive()
    }
}

/// The typed value an importer sets.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Value<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

impl<M: Model> Instance<M> {
    /// Builds an instance after fmi2Instantiate's checks; `Err` is the message to log.
    pub(crate) fn new(
        guid: &str,
        ctx: InstanceContext,
        log: LogTarget,
    ) -> Result<Box<Self>, (LogTarget, String)> {
        let md = M::model_description();
        let mut problems: Vec<String> = md.validate().iter().map(|e| e.to_string()).collect();
        problems.extend(
            model_description::check_var_enum::<M::Var>(&md)
                .iter()
                .map(|e| e.to_string()),
        );
        if !problems.is_empty() {
            return Err((
                log,
                format!(
                    "the variable table of {} is invalid (a build of inconsistent sources): {}",
                    md.model_name,
                    problems.join("; ")
                ),
            ));
        }
        let expected = md.guid();
        if guid != expected {
            return Err((
                log,
                format!(
                    "GUID mismatch: the importer passed {guid:?} but this binary of {} has \
                     {expected:?}; the modelDescription.xml does not belong to this binary \
                     (rebuild the FMU with `cargo xtask fmu`)",
                    md.model_name
                ),
            ));
        }
        let vars = md
            .variables
            .iter()
            .enumerate()
            .filter_map(|(index, sv)| {
                M::Var::from_value_reference(sv.value_reference)
                    .map(|var| (sv.value_reference, VarInfo { index, var }))
            })
            .collect();
        let model = M::new(&ctx);
        let mut inst = Box::new(Instance {
            magic: INSTANCE_MAGIC,
            log,
            md,
            guid: expected,
            vars,
            ctx,
            layer: LayerState::initial(),
            model,
            string_buffer: Vec::new(),
            fmu_states: Default::default(),
        });
        if let Err(e) = inst.apply_start_values() {
            return Err((inst.log, e));
        }
        Ok(inst)
    }

    pub(crate) fn state(&self) -> State {
        self.layer.state
    }
    pub(crate) fn set_state(&mut self, s: State) {
        self.layer.state = s;
    }

    /// Sets every parameter and input to its table start value.
    fn apply_start_values(&mut self) -> Result<(), String> {
        for i in 0..self.md.variables.len() {
            let sv = &self.md.variables[i];
            if !matches!(sv.causality, Causality::Parameter | Causality::Input) {
                continue;
            }
            let Some(var) = M::Var::from_value_reference(sv.value_reference) else {
                continue;
            };
            let r = match &sv.kind {
                VarKind::Real { start: Some(s), .. } => self.model.set_real(var, *s),
                VarKind::Integer { start: Some(s), .. }
                | VarKind::Enumeration { start: Some(s), .. } => self.model.set_integer(var, *s),
                VarKind::Boolean { start: Some(s) } => self.model.set_boolean(var, *s),
                VarKind::String { start: Some(s) } => self.model.set_string(var, s),
                _ => Ok(()),
            };
            r.map_err(|e| format!("the model rejected the start value of \"{}\": {e}", sv.name))?;
        }
        Ok(())
    }

    fn lookup(
        &self,
        vr: u32,
    ) -> Result<(&VarInfo<M::Var>, &model_description::ScalarVariable), Failure> {
        let info = self.vars.get(&vr).ok_or_else(|| {
            Failure::rejected(format!(
                "unknown value reference {vr}: {} has no such variable (see its \
                 modelDescription.xml)",
                self.md.model_name
            ))
        })?;
        Ok((info, &self.md.variables[info.index]))
    }

    pub(crate) fn log_call(&self, f: impl FnOnce() -> String) {
        if self.log.enabled("logCalls") {
            self.log.log(Status::Ok, "logCalls", &f());
        }
    }

    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> CallResult {
        for c in categories {
            if !self.md.log_categories.iter().any(|l| &l.name == c) {
                let known: Vec<&str> = self
                    .md
                    .log_categories
                    .iter()
                    .map(|l| l.name.as_str())
                    .collect();
                return Err(Failure::rejected(format!(
                    "unknown log category {c:?}; this FMU has: {}",
                    known.join(", ")
                )));
            }
        }
        self.log.logging_on = on;
        self.log.categories = categories.to_vec();
        Ok(Status::Ok)
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> CallResult {
        if !start.is_finite() {
            return Err(Failure::rejected(format!(
                "startTime = {start} must be finite"
            )));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(Failure::rejected(format!(
                    "stopTime = {stop} must be finite and >= startTime = {start}"
                )));
            }
        }
        self.layer.start_time = start;
        self.layer.stop_time = stop;
        self.layer.clock = SimClock::new(start);
        Ok(Status::Ok)
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> CallResult {
        self.layer.state = State::InitializationMode;
        Ok(Status::Ok)
    }

    /// Runs `f` on the model with a [`Logger`] that sends its lines to the importer.
    fn with_model<R>(&mut self, f: impl FnOnce(&mut M, &Logger) -> R) -> R {
        // Disjoint borrows: the logger reads `self.log`, the model is `self.model`.
        let Instance { model, log, .. } = self;
        let sink = |m: &str| log.log(Status::Ok, "logEvents", m);
        f(model, &Logger::new(&sink))
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> CallResult {
        let (start, stop) = (self.layer.start_time, self.layer.stop_time);
        self.with_model(|model, log| model.setup(start, stop, log))
            .map_err(Failure::model)?;
        self.layer.state = State::StepComplete;
        self.layer.clock = SimClock::new(start);
        Ok(Status::Ok)
    }

    pub(crate) fn terminate(&mut self) -> CallResult {
        self.layer.state = State::Terminated;
        Ok(Status::Ok)
    }

    pub(crate) fn reset(&mut self) -> CallResult {
        self.model = M::new(&self.ctx);
        self.layer = LayerState::initial();
        self.apply_start_values()
            .map_err(|m| Failure::model(m.into()))?;
        Ok(Status::Ok)
    }

    /// Reads values through `get` after checking each VR's type (`types` are the
    /// accepted kinds' names, e.g. `["Integer", "Enumeration"]`).
    pub(crate) fn get<T>(
        &self,
        vrs: &[u32],
        out: &mut [T],
        types: &[&str],
        fname: &str,
        get: impl Fn(&Self, M::Var, &model_description::ScalarVariable) -> Result<T, ModelError>,
    ) -> CallResult {
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let (info, sv) = self.lookup(*vr)?;
            if !types.contains(&sv.kind.type_name()) {
                return Err(Failure::rejected(format!(
                    "variable \"{}\" (value reference {vr}) is of type {}; read it with \
                     fmi2Get{} instead of {fname}",
                    sv.name,
                    sv.kind.type_name(),
                    getter_suffix(sv.kind.type_name())
                )));
            }
            *slot = get(self, info.var, sv).map_err(|e| {
                Failure::rejected(format!(
                    "reading \"{}\" (value reference {vr}): {e}",
                    sv.name
                ))
            })?;
        }
        Ok(Status::Ok)
    }

    pub(crate) fn get_real_value(
        &self,
        var: M::Var,
        sv: &model_description::ScalarVariable,
    ) -> Result<f64, ModelError> {
        if sv.causality == Causality::Independent {
            return Ok(self.layer.clock.now());
        }
        self.model.get_real(var)
    }
    pub(crate) fn model(&self) -> &M {
        &self.model
    }

    /// Checks every value, then sets them all (so a bad value sets none). `value` turns
    /// the importer's C values into [`Value`]s in place: fmi2SetReal is on every step of
    /// a master, so no per-call buffer is built.
    pub(crate) fn set<'a, T>(
        &mut self,
        vrs: &[u32],
        values: &'a [T],
        fname: &str,
        value: impl Fn(&'a T) -> Value<'a>,
    ) -> CallResult {
        for (vr, x) in vrs.iter().zip(values) {
            self.check_set(*vr, value(x), fname)?;
        }
        for (vr, x) in vrs.iter().zip(values) {
            let var = self.lookup(*vr)?.0.var;
            let r = match value(x) {
                Value::Real(x) => self.model.set_real(var, x),
                Value::Integer(x) => self.model.set_integer(var, x),
                Value::Boolean(x) => self.model.set_boolean(var, x),
                Value::String(x) => self.model.set_string(var, x),
            };
            if let Err(e) = r {
                let name = &self.lookup(*vr)?.1.name;
                return Err(Failure::rejected(format!(
                    "setting \"{name}\" (value reference {vr}): {e}"
                )));
            }
        }
        Ok(Status::Ok)
    }

    fn check_set(&self, vr: u32, value: Value, fname: &str) -> Result<(), Failure> {
        let (_, sv) = self.lookup(vr)?;
        let state = self.layer.state;
        // Built only on the error paths: a set is on every communication step of a master.
        let who = || format!("variable \"{}\" (value reference {vr})", sv.name);
        match (sv.causality, sv.variability) {
            (_, Variability::Constant) => {
                return Err(Failure::rejected(format!(
                    "{} is a constant and cannot be set",
                    who()
                )))
            }
            (Causality::Parameter, Variability::Fixed) => {
                if !matches!(state, State::Instantiated | State::InitializationMode) {
                    return Err(Failure::rejected(format!(
                        "{} is a fixed parameter: set it before \
                         fmi2ExitInitializationMode (the instance is in state {state:?}), or \
                         fmi2Reset the instance first",
                        who()
                    )));
                }
            }
            (Causality::Parameter, _) | (Causality::Input, _) => {}
            (c, _) => {
                return Err(Failure::rejected(format!(
                    "{} has causality \"{c}\" and cannot be set; only parameters and \
                     inputs can",
                    who()
                )))
            }
        }
        let bad_type = || {
            Failure::rejected(format!(
                "{} is of type {}; set it with fmi2Set{} instead of {fname}",
                who(),
                sv.kind.type_name(),
                getter_suffix(sv.kind.type_name())
            ))
        };
        match (&sv.kind, value) {
            (VarKind::Real { min, max, .. }, Value::Real(x)) => {
                if !x.is_finite() {
                    return Err(Failure::rejected(format!(
                        "{}: the value {x} is not finite; pass a finite number",
                        who()
                    )));
                }
                if let Some(range) = model_description::outside_range(x, *min, *max) {
                    return Err(Failure::rejected(format!(
                        "{}: the value {x} is outside its range {range}",
                        who()
                    )));
                }
            }
            (VarKind::Integer { min, max, .. }, Value::Integer(x)) => {
                if let Some(range) = model_description::outside_range(x, *min, *max) {
                    return Err(Failure::rejected(format!(
                        "{}: the value {x} is outside its range {range}",
                        who()
                    )));
                }
            }
            (VarKind::Enumeration { type_name, .. }, Value::Integer(x)) => {
                let e = self
                    .md
                    .enumeration(type_name)
                    .expect("validated at instantiation");
                if !e.contains(x) {
                    let items: Vec<String> = e
                        .items
                        .iter()
                        .map(|i| format!("{}={}", i.name, i.value))
                        .collect();
                    return Err(Failure::rejected(format!(
                        "{}: {x} is not an item of enumeration {type_name} ({})",
                        who(),
                        items.join(", ")
                    )));
                }
            }
            (VarKind::Boolean { .. }, Value::Boolean(_))
            | (VarKind::String { .. }, Value::String(_)) => {}
            _ => return Err(bad_type()),
        }
        Ok(())
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        if !(h.is_finite() && h > 0.0) {
            return Err(Failure::rejected(format!(
                "communicationStepSize = {h} must be finite and > 0"
            )));
        }
        let now = self.layer.clock.now();
        if !self.layer.clock.matches(t) {
            return Err(Failure::rejected(format!(
                "currentCommunicationPoint = {t:e} s does not match the FMU's time {now:e} s \
                 (difference {:e} s); call fmi2DoStep from the end of the previous step \
                 (or restore an FMU state to go back)",
                t - now
            )));
        }
        let outcome = self
            .with_model(|model, log| model.do_step(now, h, log))
            .map_err(|e| Failure {
                message: format!("step from t = {now:e} s with h = {h:e} s failed: {e}"),
                ..Failure::model(e)
            })?;
        let layer = &mut self.layer;
        match outcome {
            StepOutcome::Continue => {
                layer.clock.advance(h);
                Ok(Status::Ok)
            }
            StepOutcome::Terminated { at_time } => {
                let end = now + h;
                let at = if at_time.is_finite() {
                    at_time.clamp(now, end)
                } else {
                    end
                };
                if crate::time::close(at, end) {
                    layer.clock.advance(h);
                } else {
                    layer.clock.jump_to(at);
                }
                layer.terminated = true;
                layer.state = State::StepFailed;
                self.log.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!(
                        "the model ended the simulation at t = {t:e} s (fmi2Terminated is true, \
                         fmi2LastSuccessfulTime = {t:e} s)",
                        t = layer.clock.now()
                    ),
                );
                Ok(Status::Discard)
            }
        }
    }

    pub(crate) fn terminated(&self) -> bool {
        self.layer.terminated
    }
    /// The FMU's time: steps that fail leave the clock where it was.
    pub(crate) fn last_successful_time(&self) -> f64 {
        self.layer.clock.now()
    }

    /// The complete serialised FMU state (see [`crate::state`]).
    pub(crate) fn save(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        let mut w = StateWriter::new(&mut out);
        w.u32(FORMAT_VERSION).bytes(self.guid.as_bytes());
        let l = &self.layer;
        let (anchor, h, n) = l.clock.to_parts();
        w.u8(l.state as u8)
            .f64(anchor)
            .f64(h)
            .u64(n)
            .f64(l.start_time)
            .bool(l.stop_time.is_some())
            .f64(l.stop_time.unwrap_or(0.0))
            .bool(l.terminated);
        let mut model = Vec::new();
        self.model.save_state(&mut model);
        StateWriter::new(&mut out).bytes(&model);
        let sum = fnv1a_64(&out);
        StateWriter::new(&mut out).u64(sum);
        out
    }

    /// Parses and checks a serialised FMU state; returns the layer state and a model
    /// loaded from it (a fresh instance, so a failure leaves `self` untouched).
    fn parse(&self, bytes: &[u8]) -> Result<(LayerState, M), ModelError> {
        if bytes.len() < MAGIC.len() + 8 || &bytes[..MAGIC.len()] != MAGIC {
            return Err(ModelError::new(format!(
                "not an FMU state of this FMU ({} bytes without the \"FMI2RSST\" header)",
                bytes.len()
            )));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        let stored = u64::from_le_bytes(sum.try_into().expect("8 bytes"));
        if fnv1a_64(body) != stored {
            return Err(ModelError::new(
                "the FMU state is corrupted (checksum mismatch): it was truncated or altered",
            ));
        }
        let mut r = StateReader::new(&body[MAGIC.len()..]);
        let version = r.u32("format version")?;
        if version != FORMAT_VERSION {
            return Err(ModelError::new(format!(
                "FMU state format version {version} is not supported (this binary reads \
                 version {FORMAT_VERSION})"
            )));
        }
        let guid = r.bytes("GUID")?;
        if guid != self.guid.as_bytes() {
            return Err(ModelError::new(format!(
                "the FMU state belongs to GUID {:?}, not to this FMU ({:?})",
                String::from_utf8_lossy(guid),
                self.guid
            )));
        }
        let s = r.u8("machine state")?;
        let state = State::from_u8(s)
            .filter(|s| *s != State::Fatal)
            .ok_or_else(|| ModelError::new(format!("FMU state: invalid machine state {s}")))?;
        let clock = SimClock::from_parts(r.f64("clock")?, r.f64("clock")?, r.u64("clock")?);
        let start_time = r.f64("start time")?;
        let has_stop = r.bool("stop time flag")?;
        let stop = r.f64("stop time")?;
        let terminated = r.bool("terminated flag")?;
        let model_bytes = r.bytes("model state")?;
        r.finish()?;
        let mut model = M::new(&self.ctx);
        model.load_state(model_bytes)?;
        Ok((
            LayerState {
                state,
                clock,
                start_time,
                stop_time: has_stop.then_some(stop),
                terminated,
            },
            model,
        ))
    }

    /// Checks a serialised state without applying it (fmi2DeSerializeFMUstate).
    pub(crate) fn check_state(&self, bytes: &[u8]) -> CallResult {
        self.parse(bytes)
            .map_err(|e| Failure::rejected(e.message()))?;
        Ok(Status::Ok)
    }

    /// Restores a serialised state (fmi2SetFMUstate).
    pub(crate) fn restore(&mut self, bytes: &[u8]) -> CallResult {
        let (layer, model) = self
            .parse(bytes)
            .map_err(|e| Failure::rejected(e.message()))?;
        self.layer = layer;
        self.model = model;
        Ok(Status::Ok)
    }
}

fn getter_suffix(type_name: &str) -> &'static str {
    match type_name {
        "Real" => "Real",
        "Integer" | "Enumeration" => "Integer",
        "Boolean" => "Boolean",
        _ => "String",
    }
}

//! One FMU instance: the FMI 2.0 CS state machine and every check, in safe Rust. The
//! `ffi` module only converts C arguments and calls these methods.

use crate::model::{InstanceContext, Logger, Model, ModelError, StepOutcome};
use crate::state::{Frame, FORMAT_VERSION};
use crate::time::SimClock;
use crate::variables::{Access, Variable};
use model_description::{Causality, ModelDescription, VarKind, Variability};
use std::collections::HashMap;
use std::ffi::{c_int, c_void, CString};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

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
/// are caught in `ffi::guarded`). Boxed, so that a [`CallResult`] is two words, returned
/// in registers on the path every call takes.
#[derive(Clone, PartialEq, Debug)]
pub struct Failure(Box<FailureData>);

/// What a [`Failure`] says.
#[derive(Clone, PartialEq, Debug)]
pub struct FailureData {
    pub message: String,
    /// Whether the instance moves to the Error state (model errors), or the call is
    /// merely rejected without effect (argument and state errors).
    pub enter_error_state: bool,
}

impl std::ops::Deref for Failure {
    type Target = FailureData;
    fn deref(&self) -> &FailureData {
        &self.0
    }
}

impl Failure {
    /// A rejected call: no effect, state unchanged.
    #[cold]
    pub fn rejected(message: impl Into<String>) -> Self {
        Failure(Box::new(FailureData {
            message: message.into(),
            enter_error_state: false,
        }))
    }
    /// The model failed: the instance is in the Error state afterwards.
    #[cold]
    pub fn model(e: ModelError) -> Self {
        Self::model_message(e.message().to_owned())
    }
    /// The model failed, with the message to log: the instance is in the Error state
    /// afterwards.
    #[cold]
    pub fn model_message(message: String) -> Self {
        Failure(Box::new(FailureData {
            message,
            enter_error_state: true,
        }))
    }
}

/// The result of a call: a non-error status, or a failure.
pub type CallResult = Result<Status, Failure>;

/// The FMI 2.0 Co-Simulation states (spec §4.2.4). `StepInProgress` and `StepCanceled`
/// never occur: fmi2DoStep is synchronous.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize, serde::Deserialize)]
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
    /// Asked on every step (for `logCalls` and `logEvents`): inline, and the category
    /// list only looked at with debug logging on.
    #[inline]
    pub(crate) fn enabled(&self, category: &str) -> bool {
        self.logger.is_some()
            && self.logging_on
            && (self.categories.is_empty() || self.categories.iter().any(|c| c == category))
    }
    pub(crate) fn error(&self, message: &str) {
        self.log(Status::Error, "logStatusError", message)
    }
}

/// The layer's part of an FMU state.
#[derive(Clone, Copy, PartialEq, Debug, serde::Serialize, serde::Deserialize)]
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

/// The error for a row whose binding cannot serve the call: a declaration that binds a
/// parameter or input to a computed value, or a type that disagrees with its binding.
fn wrong_access<M>(row: &Variable<M>, access: &Access<M>) -> ModelError {
    ModelError::new(format!(
        "variable \"{}\" is declared {} but bound as {access:?} (a declaration error of \
         this FMU)",
        row.sv.name,
        row.sv.kind.type_name()
    ))
}

/// Value reference → row, looked up on every fmi2Get/fmi2Set: a table indexed by the
/// value reference itself when they are small (the FMUs of this project number theirs
/// below 100), a map otherwise.
#[derive(Debug)]
enum VrIndex {
    Dense(Vec<Option<u32>>),
    Sparse(HashMap<u32, usize>),
}

impl VrIndex {
    /// The largest value reference kept in a dense table.
    const DENSE_LIMIT: u32 = 4096;

    fn new(vrs: impl Iterator<Item = u32> + Clone) -> Self {
        let max = vrs.clone().max().unwrap_or(0);
        if max < Self::DENSE_LIMIT {
            let mut table = vec![None; max as usize + 1];
            for (i, vr) in vrs.enumerate() {
                table[vr as usize] = Some(i as u32);
            }
            VrIndex::Dense(table)
        } else {
            VrIndex::Sparse(vrs.enumerate().map(|(i, vr)| (vr, i)).collect())
        }
    }

    #[inline]
    fn get(&self, vr: u32) -> Option<usize> {
        match self {
            VrIndex::Dense(t) => t.get(vr as usize).copied().flatten().map(|i| i as usize),
            VrIndex::Sparse(m) => m.get(&vr).copied(),
        }
    }
}

/// The kinds of variables as bits, so that a get's type check is one mask test.
pub(crate) mod kind {
    use model_description::VarKind;
    pub const REAL: u8 = 1;
    pub const INTEGER: u8 = 2;
    pub const ENUMERATION: u8 = 4;
    pub const BOOLEAN: u8 = 8;
    pub const STRING: u8 = 16;
    pub fn of(k: &VarKind) -> u8 {
        match k {
            VarKind::Real { .. } => REAL,
            VarKind::Integer { .. } => INTEGER,
            VarKind::Enumeration { .. } => ENUMERATION,
            VarKind::Boolean { .. } => BOOLEAN,
            VarKind::String { .. } => STRING,
        }
    }
}

/// What a set of one variable needs to know on its common path, derived from its row:
/// a value that passes these tests passes [`Instance::check_set`]'s rules too; one that
/// does not goes through those rules, which give the error (or, for enumerations, the
/// answer).
#[derive(Clone, Copy, Debug)]
struct Quick {
    /// [`kind`] bit of the variable.
    kind: u8,
    /// The states (mask of [`State`]s) in which causality and variability allow a set;
    /// 0 for variables that are never set, or only through the full rules.
    settable_in: u8,
    /// Real and Integer variables: `[lo, hi]`, an absent bound infinite.
    lo: f64,
    hi: f64,
}

impl Quick {
    fn new(sv: &model_description::ScalarVariable) -> Self {
        let settable_in = match (sv.causality, sv.variability) {
            (_, Variability::Constant) => 0,
            (Causality::Parameter, Variability::Fixed) => {
                State::Instantiated as u8 | State::InitializationMode as u8
            }
            (Causality::Parameter | Causality::Input, _) => u8::MAX,
            _ => 0,
        };
        let bound = |b: Option<f64>, absent: f64| b.unwrap_or(absent);
        let (lo, hi) = match &sv.kind {
            VarKind::Real { min, max, .. } => {
                (bound(*min, f64::NEG_INFINITY), bound(*max, f64::INFINITY))
            }
            VarKind::Integer { min, max, .. } => (
                bound(min.map(f64::from), f64::NEG_INFINITY),
                bound(max.map(f64::from), f64::INFINITY),
            ),
            _ => (f64::NAN, f64::NAN),
        };
        Quick {
            kind: kind::of(&sv.kind),
            settable_in,
            lo,
            hi,
        }
    }

    /// Whether setting `value` in `state` certainly passes every rule.
    #[inline]
    fn allows(&self, value: Value, state: State) -> bool {
        if self.settable_in & state as u8 == 0 {
            return false;
        }
        match value {
            Value::Real(x) => {
                self.kind == kind::REAL && x.is_finite() && x >= self.lo && x <= self.hi
            }
            Value::Integer(x) => {
                self.kind == kind::INTEGER && f64::from(x) >= self.lo && f64::from(x) <= self.hi
            }
            Value::Boolean(_) => self.kind == kind::BOOLEAN,
            Value::String(_) => self.kind == kind::STRING,
        }
    }
}

/// What every instance of `M` in the process shares: the model description (built from
/// the declarations and the start values of a fresh model, validated), its GUID, the
/// rows and the value-reference index. They are a function of `M` alone, so they are
/// built once per process ([`shared`]) and a new instance only makes its model.
pub(crate) struct Shared<M> {
    md: ModelDescription,
    guid: String,
    /// The model's declared variables, in the order of `md.variables`.
    rows: Vec<Variable<M>>,
    /// Value reference → index into `rows`, `md.variables` and `quick`.
    index: VrIndex,
    quick: Vec<Quick>,
}

impl<M: Model> Shared<M> {
    /// Builds and validates the table; `Err` is the message fmi2Instantiate logs.
    fn build() -> Result<Self, String> {
        let rows = M::variables();
        let fresh = M::new(&InstanceContext::default());
        let md = crate::variables::model_description(M::INFO, &rows, &fresh)
            .map_err(|e| format!("the variable table of {}: {e}", M::INFO.name))?;
        let problems: Vec<String> = md.validate().iter().map(|e| e.to_string()).collect();
        if !problems.is_empty() {
            return Err(format!(
                "the variable table of {} is invalid (a build of inconsistent sources): {}",
                md.model_name,
                problems.join("; ")
            ));
        }
        let guid = md.guid();
        let index = VrIndex::new(md.variables.iter().map(|sv| sv.value_reference));
        let quick = md.variables.iter().map(Quick::new).collect();
        Ok(Shared {
            md,
            guid,
            rows,
            index,
            quick,
        })
    }
}

/// The process's [`Shared`] tables, one per model type (one in an FMU binary): a map
/// by type, as a static cannot be generic. An entry is built by the first instance of its
/// type and kept for the later ones; it is released only when the library is unloaded
/// with no instance alive, see [`release_shared`].
type Entry = (std::any::TypeId, Box<dyn std::any::Any + Send + Sync>);
static SHARED: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

/// The instances alive, of every model type: the tables may be released only at zero.
static LIVE: AtomicUsize = AtomicUsize::new(0);

/// One live instance, counted in [`LIVE`] while it exists.
pub(crate) struct Live(());

impl Drop for Live {
    fn drop(&mut self) {
        LIVE.fetch_sub(1, Ordering::Release);
    }
}

/// The [`Shared`] part of `M` and the count of one more live instance, which keeps it.
fn shared<M: Model>() -> (&'static Result<Shared<M>, String>, Live) {
    watch_exit();
    let id = std::any::TypeId::of::<M>();
    let mut all = SHARED.lock().unwrap_or_else(|e| e.into_inner());
    let i = match all.iter().position(|(t, _)| *t == id) {
        Some(i) => i,
        None => {
            all.push((id, Box::new(Shared::<M>::build())));
            all.len() - 1
        }
    };
    let entry: &Result<Shared<M>, String> = all[i]
        .1
        .downcast_ref()
        .expect("the entry of a type holds that type's table");
    // Counted under the lock, so `release_shared` (which takes it) never sees an instance
    // being made as none.
    LIVE.fetch_add(1, Ordering::AcqRel);
    let live = Live(());
    // SAFETY: the entry is boxed, so it stays where it is while the vector grows, and it
    // is dropped only by `release_shared`, when no instance is alive; the reference lives
    // in the instance that `live` counts, and goes with it.
    let entry = unsafe { &*(entry as *const Result<Shared<M>, String>) };
    (entry, live)
}

/// Releases the shared tables when the library is unloaded (`dlclose`), so that loading
/// and unloading an FMU binary leaves no memory behind. Tables in use by instances still
/// alive are kept. At process exit nothing is freed: it would gain nothing, and other
/// libraries' exit handlers may have left the heap unfit for it (pythonfmu's binaries
/// touch freed memory when they finalise their interpreter, and a free after that can
/// abort the host).
extern "C" fn release_shared() {
    if EXITING.load(Ordering::Acquire) {
        return;
    }
    let _ = std::panic::catch_unwind(|| {
        let mut all = SHARED.lock().unwrap_or_else(|e| e.into_inner());
        if LIVE.load(Ordering::Acquire) == 0 {
            // The vector's own buffer too.
            *all = Vec::new();
        }
    });
}

/// The loader runs the functions of `.fini_array` when it unloads the library, and at
/// process exit.
#[cfg(target_os = "linux")]
#[used]
#[link_section = ".fini_array"]
static RELEASE_SHARED: extern "C" fn() = release_shared;

/// Set by an `atexit` handler of this library. At process exit, glibc runs the `atexit`
/// handlers before any library's `.fini_array`, so [`release_shared`] sees it set; at
/// `dlclose` the library's `.fini_array` runs first (the handler comes last, from the C
/// runtime's own `.fini_array` entry), so it sees it clear.
static EXITING: AtomicBool = AtomicBool::new(false);

extern "C" fn mark_exiting() {
    EXITING.store(true, Ordering::Release);
}

/// Registers [`mark_exiting`], once per load of the library.
fn watch_exit() {
    static REGISTERED: std::sync::Once = std::sync::Once::new();
    #[cfg(target_os = "linux")]
    REGISTERED.call_once(|| {
        extern "C" {
            fn atexit(f: extern "C" fn()) -> c_int;
        }
        // SAFETY: `atexit` is the C library's, given a function without arguments that
        // only stores to an atomic; it runs at exit or when this library is unloaded.
        unsafe { atexit(mark_exiting) };
    });
    #[cfg(not(target_os = "linux"))]
    REGISTERED.call_once(|| {});
}

/// Identifies our instances behind the opaque fmi2Component pointer.
pub(crate) const INSTANCE_MAGIC: u64 = 0x464d_4932_5253_494e; // "FMI2RSIN"

/// One instance. `#[repr(C)]` keeps `magic` at offset 0 for the pointer check.
#[repr(C)]
pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub(crate) log: LogTarget,
    /// The model description, rows and index, shared by the process's instances of `M`.
    shared: &'static Shared<M>,
    /// Counts this instance among the live ones while `shared` is in use.
    _live: Live,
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
            .field("model", &self.shared.md.model_name)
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
        let (shared, live) = shared::<M>();
        let shared = match shared {
            Ok(shared) => shared,
            Err(message) => return Err((log, message.clone())),
        };
        if guid != shared.guid {
            return Err((
                log,
                format!(
                    "GUID mismatch: the importer passed {guid:?} but this binary of {} has \
                     {:?}; the modelDescription.xml does not belong to this binary \
                     (rebuild the FMU with `cargo xtask fmu`)",
                    shared.md.model_name, shared.guid
                ),
            ));
        }
        let model = M::new(&ctx);
        let inst = Box::new(Instance {
            magic: INSTANCE_MAGIC,
            log,
            shared,
            _live: live,
            ctx,
            layer: LayerState::initial(),
            model,
            string_buffer: Vec::new(),
            fmu_states: Default::default(),
        });
        Ok(inst)
    }

    pub(crate) fn state(&self) -> State {
        self.layer.state
    }
    pub(crate) fn set_state(&mut self, s: State) {
        self.layer.state = s;
    }

    /// The row index of a value reference.
    #[inline]
    fn index_of(&self, vr: u32) -> Result<usize, Failure> {
        self.shared.index.get(vr).ok_or_else(|| {
            Failure::rejected(format!(
                "unknown value reference {vr}: {} has no such variable (see its \
                 modelDescription.xml)",
                self.shared.md.model_name
            ))
        })
    }

    #[inline]
    pub(crate) fn log_call(&self, f: impl FnOnce() -> String) {
        if self.log.enabled("logCalls") {
            self.log.log(Status::Ok, "logCalls", &f());
        }
    }

    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> CallResult {
        for c in categories {
            if !self.shared.md.log_categories.iter().any(|l| &l.name == c) {
                let known: Vec<&str> = self
                    .shared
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
        f(
            model,
            &Logger::with_enabled(&sink, log.enabled("logEvents")),
        )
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
        // A fresh model holds the start values (they are read from one).
        self.model = M::new(&self.ctx);
        self.layer = LayerState::initial();
        Ok(Status::Ok)
    }

    /// Reads values through `get` after checking each VR's type (`kinds` are the
    /// accepted [`kind`] bits, e.g. `kind::INTEGER | kind::ENUMERATION`).
    #[inline(always)]
    pub(crate) fn get<T>(
        &self,
        vrs: &[u32],
        out: &mut [T],
        kinds: u8,
        fname: &str,
        get: impl Fn(&Self, &Variable<M>) -> Result<T, ModelError>,
    ) -> CallResult {
        let shared = self.shared;
        for (vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let i = self.index_of(*vr)?;
            if shared.quick[i].kind & kinds == 0 {
                let sv = &shared.md.variables[i];
                return Err(Failure::rejected(format!(
                    "variable \"{}\" (value reference {vr}) is of type {}; read it with \
                     fmi2Get{} instead of {fname}",
                    sv.name,
                    sv.kind.type_name(),
                    getter_suffix(sv.kind.type_name())
                )));
            }
            *slot = get(self, &shared.rows[i]).map_err(|e| {
                Failure::rejected(format!(
                    "reading \"{}\" (value reference {vr}): {e}",
                    shared.md.variables[i].name
                ))
            })?;
        }
        Ok(Status::Ok)
    }

    /// Reads a Real row (the independent variable is the layer's clock).
    pub(crate) fn read_real(&self, row: &Variable<M>) -> Result<f64, ModelError> {
        match &row.access {
            Access::Time => Ok(self.layer.clock.now()),
            Access::Real(get, _) => get(&self.model),
            other => Err(wrong_access(row, other)),
        }
    }
    /// Reads an Integer or Enumeration row.
    pub(crate) fn read_integer(&self, row: &Variable<M>) -> Result<i32, ModelError> {
        match &row.access {
            Access::Integer(get, _) => get(&self.model),
            other => Err(wrong_access(row, other)),
        }
    }
    /// Reads a Boolean row.
    pub(crate) fn read_boolean(&self, row: &Variable<M>) -> Result<bool, ModelError> {
        match &row.access {
            Access::Boolean(get, _) => get(&self.model),
            other => Err(wrong_access(row, other)),
        }
    }
    /// Reads a String row.
    pub(crate) fn read_string(&self, row: &Variable<M>) -> Result<String, ModelError> {
        match &row.access {
            Access::String(get, _) => get(&self.model),
            other => Err(wrong_access(row, other)),
        }
    }
    /// Checks every value, then sets them all (so a bad value sets none). `value` turns
    /// the importer's C values into [`Value`]s in place: fmi2SetReal is on every step of
    /// a master, so no per-call buffer is built.
    #[inline(always)]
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
        let shared = self.shared;
        for (vr, x) in vrs.iter().zip(values) {
            let i = shared.index.get(*vr).expect("checked by check_set");
            let model = &mut self.model;
            match (&shared.rows[i].access, value(x)) {
                (Access::Real(_, Some(set)), Value::Real(x)) => set(model, x),
                (Access::Integer(_, Some(set)), Value::Integer(x)) => set(model, x),
                (Access::Boolean(_, Some(set)), Value::Boolean(x)) => set(model, x),
                (Access::String(_, Some(set)), Value::String(x)) => set(model, x.to_owned()),
                (other, _) => {
                    return Err(Failure::rejected(format!(
                        "setting \"{}\" (value reference {vr}): {}",
                        shared.md.variables[i].name,
                        wrong_access(&shared.rows[i], other)
                    )))
                }
            }
        }
        Ok(Status::Ok)
    }

    #[inline(always)]
    fn check_set(&self, vr: u32, value: Value, fname: &str) -> Result<(), Failure> {
        let i = self.index_of(vr)?;
        let state = self.layer.state;
        if self.shared.quick[i].allows(value, state) {
            return Ok(());
        }
        self.check_set_rules(i, vr, value, state, fname)
    }

    /// Every rule of a set, with the message of the one that fails.
    #[cold]
    fn check_set_rules(
        &self,
        i: usize,
        vr: u32,
        value: Value,
        state: State,
        fname: &str,
    ) -> Result<(), Failure> {
        let sv = &self.shared.md.variables[i];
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
                    .shared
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
        // The same answer whatever the host (see `crate::time`).
        let h = crate::time::snap_step(now, h);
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
            .map_err(|e| {
                Failure::model_message(format!(
                    "step from t = {now:e} s with h = {h:e} s failed: {e}"
                ))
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
        let mut model = Vec::new();
        self.model.save_state(&mut model);
        crate::state::seal(&Frame {
            version: FORMAT_VERSION,
            guid: self.shared.guid.clone(),
            layer: self.layer,
            model,
        })
    }

    /// Parses and checks a serialised FMU state; returns the layer state and a model
    /// loaded from it (a fresh instance, so a failure leaves `self` untouched).
    fn parse(&self, bytes: &[u8]) -> Result<(LayerState, M), ModelError> {
        let frame: Frame<LayerState> = crate::state::open(bytes)?;
        if frame.guid != self.shared.guid {
            return Err(ModelError::new(format!(
                "the FMU state belongs to GUID {:?}, not to this FMU ({:?})",
                frame.guid, self.shared.guid
            )));
        }
        if frame.layer.state == State::Fatal {
            return Err(ModelError::new(
                "FMU state: saved in the Fatal state, which cannot be restored",
            ));
        }
        let mut model = M::new(&self.ctx);
        model.load_state(&frame.model)?;
        Ok((frame.layer, model))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Logger;
    use crate::variables::{FmiEnum, ModelInfo, Rows};
    use crate::{enum_field, field};

    #[derive(Clone, Copy, PartialEq, Debug)]
    enum Mode {
        A,
        B,
    }

    const MODE: FmiEnum<Mode> = FmiEnum {
        name: "Mode",
        description: "A test enumeration",
        items: &[(Mode::A, "a", 1, "First"), (Mode::B, "b", 3, "Second")],
    };

    /// A model with a row of every kind the set rules tell apart.
    #[derive(Debug)]
    struct Probe {
        p: f64,
        q: f64,
        u: f64,
        n: i32,
        k: i32,
        mode: Mode,
        flag: bool,
        text: String,
    }

    impl Model for Probe {
        const INFO: ModelInfo = ModelInfo {
            name: "Probe",
            description: "The set rules' test model",
        };
        fn variables() -> Vec<Variable<Self>> {
            let v = Rows::<Self>::new();
            vec![
                v.time(0),
                v.real(1, "p", field!(p)).parameter().range(-1.0, 2.0),
                v.real(2, "q", field!(q)).tunable_parameter().min(0.0),
                v.real(3, "u", field!(u)).input(),
                v.integer(4, "n", field!(n)).parameter().range(-3.0, 5.0),
                v.integer(5, "k", field!(k)).input(),
                v.enumeration(6, "mode", &MODE, enum_field!(MODE, mode))
                    .parameter(),
                v.boolean(7, "flag", field!(flag)).input(),
                v.string(8, "text", field!(text)).parameter(),
                v.real_fn(9, "y", |m| Ok(m.u)).output(),
                v.integer_fn(10, "count", |m| Ok(m.k)).output(),
            ]
        }
        fn new(_ctx: &InstanceContext) -> Self {
            Probe {
                p: 0.0,
                q: 1.0,
                u: 0.0,
                n: 0,
                k: 0,
                mode: Mode::A,
                flag: false,
                text: String::new(),
            }
        }
        fn setup(&mut self, _: f64, _: Option<f64>, _: &Logger) -> Result<(), ModelError> {
            Ok(())
        }
        fn do_step(&mut self, _: f64, _: f64, _: &Logger) -> Result<StepOutcome, ModelError> {
            Ok(StepOutcome::Continue)
        }
        fn save_state(&self, _: &mut Vec<u8>) {}
        fn load_state(&mut self, _: &[u8]) -> Result<(), ModelError> {
            Ok(())
        }
    }

    fn instance() -> Box<Instance<Probe>> {
        let (shared, _live) = shared::<Probe>();
        let guid = shared.as_ref().expect("a valid table").guid.clone();
        let log = LogTarget {
            logger: None,
            env: std::ptr::null_mut(),
            instance_name: CString::default(),
            logging_on: false,
            categories: Vec::new(),
        };
        match Instance::new(&guid, InstanceContext::default(), log) {
            Ok(inst) => inst,
            Err((_, message)) => panic!("{message}"),
        }
    }

    #[test]
    fn the_quick_set_check_admits_nothing_the_full_rules_reject() {
        let mut inst = instance();
        let reals = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN,
            -2.0,
            -1.0,
            -0.0,
            0.0,
            0.5,
            2.0,
            2.5,
            f64::MAX,
        ];
        let integers = [i32::MIN, -4, -3, 0, 1, 3, 5, 6, i32::MAX];
        let mut values: Vec<Value> = reals.iter().map(|&x| Value::Real(x)).collect();
        values.extend(integers.iter().map(|&x| Value::Integer(x)));
        values.extend([Value::Boolean(true), Value::String("x")]);
        let (mut admitted, mut rejected) = (0, 0);
        for state in State::ALL {
            inst.set_state(state);
            let shared = inst.shared;
            for (i, sv) in shared.md.variables.iter().enumerate() {
                let vr = sv.value_reference;
                for &v in &values {
                    let quick = shared.quick[i].allows(v, state);
                    let rules = inst.check_set_rules(i, vr, v, state, "fmi2Set*");
                    assert!(
                        !quick || rules.is_ok(),
                        "{} = {v:?} in {state:?}: quick admits what the rules reject: {:?}",
                        sv.name,
                        rules
                    );
                    assert_eq!(inst.check_set(vr, v, "fmi2Set*"), rules);
                    admitted += usize::from(quick);
                    rejected += usize::from(rules.is_err());
                }
            }
        }
        assert!(admitted > 100 && rejected > 100, "{admitted} {rejected}");
    }

    #[test]
    fn instances_share_one_table_and_keep_their_own_start_values() {
        let mut a = instance();
        let b = instance();
        assert!(std::ptr::eq(a.shared, b.shared));
        a.model.p = 1.5;
        assert_eq!((instance().model.p, b.model.p), (0.0, 0.0));
        assert!(LIVE.load(Ordering::Acquire) >= 2);
    }
}

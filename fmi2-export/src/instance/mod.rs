//! One FMU instance: the FMI 2.0 CS state machine and every check, in safe Rust. The
//! `ffi` module only converts C arguments and calls these methods.

use crate::model::{InstanceContext, Logger, Model, ModelError, StepOutcome};
use crate::state::{Frame, FORMAT_VERSION};
use crate::time::SimClock;
use crate::variables::{Access, SlotValue, Variable};
use model_description::{Causality, VarKind, Variability};
use std::ffi::CString;

mod api;
mod index;
mod layer;
mod log;
mod machine;
mod registry;
mod status;

pub use api::Api;
pub use index::kind;
pub(crate) use index::*;
pub(crate) use layer::*;
pub use log::*;
pub use machine::*;
pub(crate) use registry::*;
pub use status::*;

/// Identifies our instances behind the opaque fmi2Component pointer.
pub(crate) const INSTANCE_MAGIC: u64 = 0x464d_4932_5253_494e; // "FMI2RSIN"

/// One instance. `#[repr(C)]` keeps `magic` at offset 0 for the pointer check.
#[repr(C)]
pub struct Instance<M: Model> {
    pub(crate) magic: u64,
    pub log: LogTarget,
    /// The C interface the instance was made through: the names its messages use.
    pub api: Api,
    /// The model description, rows and index, shared by the process's instances of `M`.
    shared: &'static Shared<M>,
    /// Counts this instance among the live ones while `shared` is in use.
    _live: Live,
    ctx: InstanceContext,
    layer: LayerState,
    model: M,
    /// Keeps the strings returned by fmi2GetString alive until the next call.
    pub string_buffer: Vec<CString>,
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

/// How a step that did not fail ended.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Stepped {
    /// At `t + h`.
    Reached,
    /// The model ended the simulation at `at` (the FMU's time now): FMI 2.0 answers
    /// fmi2Discard, FMI 3.0 terminateSimulation.
    Terminated { at: f64 },
}

/// The typed value an importer sets.
#[derive(Clone, Copy, Debug)]
pub enum Value<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

impl<M: Model> Instance<M> {
    /// Builds an instance after the instantiate function's checks: `token` is the GUID
    /// (FMI 2.0) or the instantiationToken (FMI 3.0) the importer passed; `Err` is the
    /// message to log.
    pub fn new(
        token: &str,
        ctx: InstanceContext,
        log: LogTarget,
        api: Api,
    ) -> Result<Box<Self>, (LogTarget, String)> {
        let (shared, live) = shared::<M>(&ctx);
        let shared = match shared {
            Ok(shared) => shared,
            Err(message) => return Err((log, message.clone())),
        };
        let known = match api {
            Api::Fmi2 => token == shared.guid || token == shared.integer_guid,
            Api::Fmi3 => token == shared.token,
        };
        if !known {
            let theirs = match api {
                Api::Fmi2 => format!(
                    "GUID mismatch: the importer passed {token:?} but this binary of {} has \
                     {:?} ({:?} with its enumerations as Integer)",
                    shared.md.model_name, shared.guid, shared.integer_guid
                ),
                Api::Fmi3 => format!(
                    "instantiationToken mismatch: the importer passed {token:?} but this \
                     binary of {} has {:?}",
                    shared.md.model_name, shared.token
                ),
            };
            return Err((
                log,
                format!(
                    "{theirs}; the modelDescription.xml does not belong to this binary \
                     (rebuild the FMU with `cargo xtask fmu`)"
                ),
            ));
        }
        let model = M::new(&ctx);
        let inst = Box::new(Instance {
            magic: INSTANCE_MAGIC,
            log,
            api,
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

    pub fn state(&self) -> State {
        self.layer.state
    }
    pub fn set_state(&mut self, s: State) {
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
    pub fn log_call(&self, f: impl FnOnce() -> String) {
        if self.log.enabled("logCalls") {
            self.log.log(Status::Ok, "logCalls", &f());
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> CallResult {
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

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> CallResult {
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

    pub fn enter_initialization_mode(&mut self) -> CallResult {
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

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        let (start, stop) = (self.layer.start_time, self.layer.stop_time);
        self.with_model(|model, log| model.setup(start, stop, log))
            .map_err(Failure::model)?;
        self.layer.state = State::StepComplete;
        self.layer.clock = SimClock::new(start);
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> CallResult {
        self.layer.state = State::Terminated;
        Ok(Status::Ok)
    }

    pub fn reset(&mut self) -> CallResult {
        // A fresh model holds the start values (they are read from one).
        self.model = M::new(&self.ctx);
        self.layer = LayerState::initial();
        Ok(Status::Ok)
    }

    /// Reads values through `get` after checking each VR's type (`kinds` are the
    /// accepted [`kind`] bits, e.g. `kind::INTEGER | kind::ENUMERATION`).
    #[inline(always)]
    pub fn get<T>(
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
                     {}Get{} instead of {fname}",
                    sv.name,
                    self.api.type_name(&sv.kind),
                    self.api.prefix(),
                    self.api.accessor(&sv.kind)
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
    pub fn read_real(&self, row: &Variable<M>) -> Result<f64, ModelError> {
        match &row.access {
            Access::Time => Ok(self.layer.clock.now()),
            Access::Real(get, _) => get(&self.model),
            Access::Slot { slot, .. } => match self.model.get_slot(*slot)? {
                SlotValue::Real(x) => Ok(x),
                got => Err(wrong_slot(row, got)),
            },
            other => Err(wrong_access(row, other)),
        }
    }
    /// Reads an Integer or Enumeration row.
    pub fn read_integer(&self, row: &Variable<M>) -> Result<i32, ModelError> {
        match &row.access {
            Access::Integer(get, _) => get(&self.model),
            Access::Slot { slot, .. } => match self.model.get_slot(*slot)? {
                SlotValue::Integer(x) => Ok(x),
                got => Err(wrong_slot(row, got)),
            },
            other => Err(wrong_access(row, other)),
        }
    }
    /// Reads a Boolean row.
    pub fn read_boolean(&self, row: &Variable<M>) -> Result<bool, ModelError> {
        match &row.access {
            Access::Boolean(get, _) => get(&self.model),
            Access::Slot { slot, .. } => match self.model.get_slot(*slot)? {
                SlotValue::Boolean(x) => Ok(x),
                got => Err(wrong_slot(row, got)),
            },
            other => Err(wrong_access(row, other)),
        }
    }
    /// Reads a String row.
    pub fn read_string(&self, row: &Variable<M>) -> Result<String, ModelError> {
        match &row.access {
            Access::String(get, _) => get(&self.model),
            Access::Slot { slot, .. } => match self.model.get_slot(*slot)? {
                SlotValue::String(x) => Ok(x),
                got => Err(wrong_slot(row, got)),
            },
            other => Err(wrong_access(row, other)),
        }
    }
    /// Checks every value, then sets them all (so a bad value sets none). `value` turns
    /// the importer's C values into [`Value`]s in place: fmi2SetReal is on every step of
    /// a master, so no per-call buffer is built.
    #[inline(always)]
    pub fn set<'a, T>(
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
                (
                    Access::Slot {
                        slot,
                        settable: true,
                    },
                    v,
                ) => model.set_slot(
                    *slot,
                    match v {
                        Value::Real(x) => SlotValue::Real(x),
                        Value::Integer(x) => SlotValue::Integer(x),
                        Value::Boolean(x) => SlotValue::Boolean(x),
                        Value::String(x) => SlotValue::String(x.to_owned()),
                    },
                ),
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
                         {p}ExitInitializationMode (the instance is in state {}), or \
                         {p}Reset the instance first",
                        who(),
                        self.api.state_name(state),
                        p = self.api.prefix()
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
                "{} is of type {}; set it with {}Set{} instead of {fname}",
                who(),
                self.api.type_name(&sv.kind),
                self.api.prefix(),
                self.api.accessor(&sv.kind)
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

    /// Advances the model from `t` by `h` (the FMU's own clock must be at `t`).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<Stepped, Failure> {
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
                 (difference {:e} s); call {}DoStep from the end of the previous step \
                 (or restore an FMU state to go back)",
                t - now,
                self.api.prefix()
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
                Ok(Stepped::Reached)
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
                Ok(Stepped::Terminated {
                    at: layer.clock.now(),
                })
            }
        }
    }

    pub fn terminated(&self) -> bool {
        self.layer.terminated
    }
    /// The FMU's time: steps that fail leave the clock where it was.
    pub fn last_successful_time(&self) -> f64 {
        self.layer.clock.now()
    }

    /// Whether this FMU serves FMU states (its modelDescription's capability flags): a
    /// composite of FMUs does only if every FMU inside does.
    pub fn fmu_states_served(&self) -> Result<(), Failure> {
        if self.shared.md.co_simulation.can_get_and_set_fmu_state {
            Ok(())
        } else {
            Err(Failure::rejected(format!(
                "{} does not serve FMU states (canGetAndSetFMUstate is false in its \
                 modelDescription.xml)",
                self.shared.md.model_name
            )))
        }
    }

    /// The complete serialised FMU state (see [`crate::state`]).
    pub fn save(&self) -> Result<Vec<u8>, Failure> {
        let mut model = Vec::new();
        self.model
            .save_state(&mut model)
            .map_err(|e| Failure::rejected(format!("saving the FMU state: {e}")))?;
        Ok(crate::state::seal(&Frame {
            version: FORMAT_VERSION,
            guid: self.shared.guid.clone(),
            layer: self.layer,
            model,
        }))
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
    pub fn check_state(&self, bytes: &[u8]) -> CallResult {
        self.parse(bytes)
            .map_err(|e| Failure::rejected(e.message()))?;
        Ok(Status::Ok)
    }

    /// Restores a serialised state (fmi2SetFMUstate).
    pub fn restore(&mut self, bytes: &[u8]) -> CallResult {
        let (layer, model) = self
            .parse(bytes)
            .map_err(|e| Failure::rejected(e.message()))?;
        self.layer = layer;
        self.model = model;
        Ok(Status::Ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Logger;
    use crate::variables::{FmiEnum, ModelInfo, Rows};
    use crate::{enum_field, field};
    use model_description as md;
    use std::sync::atomic::Ordering;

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

    /// The test models' setup, step and state: nothing to do.
    macro_rules! inert {
        () => {
            fn setup(&mut self, _: f64, _: Option<f64>, _: &Logger) -> Result<(), ModelError> {
                Ok(())
            }
            fn do_step(&mut self, _: f64, _: f64, _: &Logger) -> Result<StepOutcome, ModelError> {
                Ok(StepOutcome::Continue)
            }
            fn save_state(&self, _: &mut Vec<u8>) -> Result<(), ModelError> {
                Ok(())
            }
            fn load_state(&mut self, _: &[u8]) -> Result<(), ModelError> {
                Ok(())
            }
        };
    }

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
        inert!();
    }

    fn instance() -> Box<Instance<Probe>> {
        let (shared, _live) = shared::<Probe>(&InstanceContext::default());
        let guid = shared.as_ref().expect("a valid table").guid.clone();
        let log = LogTarget::new(None, std::ptr::null_mut(), "", false);
        match Instance::new(&guid, InstanceContext::default(), log, Api::Fmi2) {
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

    /// A model whose rows are declared at instantiation: slot 0 a Real parameter in
    /// [0, 10], slot 1 an Integer output (twice the parameter, rounded down).
    #[derive(Debug)]
    struct Slots {
        k: f64,
    }

    impl Model for Slots {
        const INFO: ModelInfo = ModelInfo {
            name: "Slots",
            description: "declared at instantiation",
        };
        fn variables() -> Vec<Variable<Self>> {
            Vec::new()
        }
        fn declared_in(ctx: &InstanceContext) -> Option<Result<crate::Declared<Self>, ModelError>> {
            let v = Rows::<Self>::new();
            let name = format!("{}.k", ctx.instance_name);
            Some(Ok(crate::Declared {
                info: ModelInfo {
                    name: "Slots",
                    description: "declared at instantiation",
                },
                variables: vec![
                    v.slot(
                        md::real(0, &name).parameter().range(Some(0.0), Some(10.0)),
                        0,
                        None,
                    ),
                    v.slot(md::integer(1, "twice").output(), 1, None),
                ],
                fmu_state: false,
                variable_communication_step: false,
                default_experiment: None,
            }))
        }
        fn new(_ctx: &InstanceContext) -> Self {
            Slots { k: 1.25 }
        }
        fn get_slot(&self, slot: u32) -> Result<SlotValue, ModelError> {
            match slot {
                0 => Ok(SlotValue::Real(self.k)),
                1 => Ok(SlotValue::Integer((2.0 * self.k) as i32)),
                _ => Err(ModelError::new("no such slot")),
            }
        }
        fn set_slot(&mut self, slot: u32, value: SlotValue) {
            if let (0, SlotValue::Real(x)) = (slot, value) {
                self.k = x;
            }
        }
        inert!();
    }

    #[test]
    fn rows_declared_at_instantiation_are_served_through_their_slots() {
        let ctx = InstanceContext {
            instance_name: "first".into(),
            resources: None,
        };
        let md = crate::model_description_in::<Slots>(&ctx).unwrap();
        assert_eq!(md.variables[0].name, "first.k");
        assert!(matches!(
            md.variables[0].kind,
            VarKind::Real { start: Some(s), .. } if s == 1.25
        ));
        assert!(!md.co_simulation.can_get_and_set_fmu_state);
        assert!(!md.co_simulation.can_handle_variable_communication_step_size);
        let log = LogTarget::new(None, std::ptr::null_mut(), "", false);
        let mut inst = match Instance::<Slots>::new(&md.guid(), ctx, log, Api::Fmi2) {
            Ok(inst) => inst,
            Err((_, message)) => panic!("{message}"),
        };
        // Set through the slot, checked against the declared range first.
        assert!(inst
            .set(&[0], &[3.5], "fmi2SetReal", |x| Value::Real(*x))
            .is_ok());
        assert!(inst
            .set(&[0], &[11.0], "fmi2SetReal", |x| Value::Real(*x))
            .is_err());
        assert_eq!(inst.model.k, 3.5);
        let shared = inst.shared;
        assert_eq!(inst.read_integer(&shared.rows[1]).unwrap(), 7);
        assert_eq!(inst.read_real(&shared.rows[0]).unwrap(), 3.5);
        // A slot of the wrong type is the model's error, named.
        let e = inst.read_real(&shared.rows[1]).unwrap_err();
        assert!(e.message().contains("its slot holds Integer(7)"), "{e}");
        // No FMU states: refused with the reason.
        let e = inst.fmu_states_served().unwrap_err();
        assert!(
            format!("{e:?}").contains("does not serve FMU states"),
            "{e:?}"
        );
    }
}

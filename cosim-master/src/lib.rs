//! The fixed-step co-simulation master over abstract slaves.
//!
//! The master sees a [`Slave`] (set inputs, step, read outputs); FMI import is one
//! implementation, in-process test slaves another, so the algorithm is tested on mock
//! slaves first (as libcosim does).
//!
//! # Time
//!
//! Communication points are integer ticks: t_n = t_0 + n·h, computed from n every step,
//! never by adding h up, so a million 1 µs steps end on exactly 1 s; every step is passed
//! the same h.
//!
//! # Coupling
//!
//! * **Gauss–Seidel** (the default): the slaves step one after another in the declared
//!   order; before a slave steps from t_n, each of its inputs takes the current value of
//!   the output it is connected to, which for a slave earlier in the order is already its
//!   value at t_n+1. So a connection from an earlier slave to a later one has no delay,
//!   and one from a later slave to an earlier one the delay of one step. With the plant
//!   declared first, the plant steps [t_n, t_n+1] with the drive the controller chose at
//!   t_n, and the controller then takes the transmission of that interval as its sample:
//!   every decision uses only information from before it acts, as in the experiment.
//! * **Jacobi**: every slave's inputs take the outputs of t_n before any slave steps, so
//!   every connection has the delay of one step, and the order does not matter.
//!
//! # Ending
//!
//! A slave that ends the run ([`Stepped::Terminated`], FMI's fmi2Discard with
//! fmi2Terminated) ends it cleanly: the run stops after that step, at the time the slave
//! reports. Any other failure is a [`MasterError`] naming the component, the call, the
//! time and the slave's last log line.
//!
//! # FMUs
//!
//! [`fmi_slave::FmiSlave`] is an FMI 2.0 Co-Simulation instance as a slave, and
//! [`fmus::FmuCache`] opens each FMU of a process once ([`python_fmu`] for the binaries
//! of pythonfmu, which need libpython loaded first).
#![forbid(unsafe_code)]

pub mod fmi3_slave;
pub mod fmi_slave;
pub mod fmus;
pub mod python_fmu;

pub use model_description::Value;
use model_description::VarKind;

/// The FMI base type of a variable, for typed connections.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    /// The base type a variable of `kind` travels as (an Enumeration as its Integer).
    pub fn of(kind: &VarKind) -> Kind {
        match kind {
            VarKind::Real { .. } => Kind::Real,
            VarKind::Integer { .. } | VarKind::Enumeration { .. } => Kind::Integer,
            VarKind::Boolean { .. } => Kind::Boolean,
            VarKind::String { .. } => Kind::String,
        }
    }
}

/// How one step of a slave ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stepped {
    /// Reached the next communication point.
    Continue,
    /// The slave ended the simulation at `at` (in the step's interval).
    Terminated { at: f64 },
}

/// A failure inside a slave: the call and the slave's own words.
#[derive(Clone, Debug, PartialEq)]
pub struct SlaveError {
    /// The call that failed, e.g. `fmi2DoStep`.
    pub call: String,
    pub message: String,
    /// The slave's last log line, if it logged anything.
    pub last_log: Option<String>,
}

impl SlaveError {
    pub fn new(call: &str, message: impl Into<String>) -> Self {
        SlaveError {
            call: call.into(),
            message: message.into(),
            last_log: None,
        }
    }
}

/// What the master needs of a co-simulation slave. Value references are the slave's own;
/// an [`Value::Enumeration`] is set as its Integer value.
pub trait Slave: Send {
    /// Sets a parameter or input.
    fn set(&mut self, vr: u32, value: &Value) -> Result<(), SlaveError>;
    /// Reads a variable of the given kind.
    fn get(&mut self, vr: u32, kind: Kind) -> Result<Value, SlaveError>;
    /// Initialises for a run from `start` (parameters are set before this), with the
    /// experiment's relative tolerance if it has one.
    fn initialize(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), SlaveError>;
    /// Steps from `t` by `h`.
    fn step(&mut self, t: f64, h: f64) -> Result<Stepped, SlaveError>;

    /// The slave's complete state as bytes (an FMU's fmi2GetFMUstate and
    /// fmi2SerializeFMUstate), for a host that saves a whole system. The default has
    /// none.
    fn save_state(&mut self) -> Result<Vec<u8>, SlaveError> {
        Err(SlaveError::new(
            "fmi2SerializeFMUstate",
            "this slave cannot save its state",
        ))
    }
    /// Restores a state [`Slave::save_state`] wrote. The default has none.
    fn load_state(&mut self, _bytes: &[u8]) -> Result<(), SlaveError> {
        Err(SlaveError::new(
            "fmi2DeSerializeFMUstate",
            "this slave cannot restore a state",
        ))
    }

    /// Reads several Real variables in one call (`out[i]` for `vrs[i]`). The default reads
    /// them one by one through [`Slave::get`]; an FMU slave makes it one fmi2GetReal.
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), SlaveError> {
        for (&vr, o) in vrs.iter().zip(out) {
            *o = match self.get(vr, Kind::Real)? {
                Value::Real(x) => x,
                other => return Err(not_a("fmi2GetReal", vr, "Real", &other)),
            };
        }
        Ok(())
    }
    /// Sets several Real variables in one call; the default sets them one by one.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        for (&vr, &x) in vrs.iter().zip(values) {
            self.set(vr, &Value::Real(x))?;
        }
        Ok(())
    }
    /// Reads several Integer (or Enumeration) variables in one call.
    fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), SlaveError> {
        for (&vr, o) in vrs.iter().zip(out) {
            *o = match self.get(vr, Kind::Integer)? {
                Value::Integer(x) | Value::Enumeration { value: x, .. } => x,
                other => return Err(not_a("fmi2GetInteger", vr, "Integer", &other)),
            };
        }
        Ok(())
    }
    /// Sets several Integer (or Enumeration) variables in one call.
    fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), SlaveError> {
        for (&vr, &x) in vrs.iter().zip(values) {
            self.set(vr, &Value::Integer(x))?;
        }
        Ok(())
    }
    /// Reads several Boolean variables in one call.
    fn get_booleans(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), SlaveError> {
        for (&vr, o) in vrs.iter().zip(out) {
            *o = match self.get(vr, Kind::Boolean)? {
                Value::Boolean(b) => b,
                other => return Err(not_a("fmi2GetBoolean", vr, "Boolean", &other)),
            };
        }
        Ok(())
    }
    /// Sets several Boolean variables in one call.
    fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), SlaveError> {
        for (&vr, &b) in vrs.iter().zip(values) {
            self.set(vr, &Value::Boolean(b))?;
        }
        Ok(())
    }
}

/// A slave's answer of the wrong type.
fn not_a(call: &str, vr: u32, kind: &str, got: &Value) -> SlaveError {
    SlaveError::new(
        call,
        format!("value reference {vr} is read as {kind} but the slave returned {got:?}"),
    )
}

/// The FMI base types that travel in batches: one get per (source, type) and one set per
/// (target, type) of every pull.
trait Scalar: Copy + Default {
    fn get(s: &mut dyn Slave, vrs: &[u32], out: &mut [Self]) -> Result<(), SlaveError>;
    fn set(s: &mut dyn Slave, vrs: &[u32], values: &[Self]) -> Result<(), SlaveError>;
}

impl Scalar for f64 {
    fn get(s: &mut dyn Slave, vrs: &[u32], out: &mut [f64]) -> Result<(), SlaveError> {
        s.get_reals(vrs, out)
    }
    fn set(s: &mut dyn Slave, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        s.set_reals(vrs, values)
    }
}

impl Scalar for i32 {
    fn get(s: &mut dyn Slave, vrs: &[u32], out: &mut [i32]) -> Result<(), SlaveError> {
        s.get_integers(vrs, out)
    }
    fn set(s: &mut dyn Slave, vrs: &[u32], values: &[i32]) -> Result<(), SlaveError> {
        s.set_integers(vrs, values)
    }
}

impl Scalar for bool {
    fn get(s: &mut dyn Slave, vrs: &[u32], out: &mut [bool]) -> Result<(), SlaveError> {
        s.get_booleans(vrs, out)
    }
    fn set(s: &mut dyn Slave, vrs: &[u32], values: &[bool]) -> Result<(), SlaveError> {
        s.set_booleans(vrs, values)
    }
}

/// The inputs of one type of one target component, prepared at build time: the values
/// come from `gets` (one call per source, into consecutive slots of `values`) and go in
/// with one call for all of `vrs`.
#[derive(Debug, Default)]
struct Batch<T> {
    /// (source component, its output value references, their slots in `values`).
    gets: Vec<(usize, Vec<u32>, std::ops::Range<usize>)>,
    /// The target's input value references, slot by slot.
    vrs: Vec<u32>,
    values: Vec<T>,
}

impl<T: Scalar> Batch<T> {
    /// `(source, output vr, input vr)`, grouped by source in their first-seen order.
    fn new(links: &[(usize, u32, u32)]) -> Self {
        let mut sources: Vec<usize> = Vec::new();
        for l in links {
            if !sources.contains(&l.0) {
                sources.push(l.0);
            }
        }
        let mut b = Batch::<T>::default();
        for src in sources {
            let first = b.vrs.len();
            let mut from = Vec::new();
            for l in links.iter().filter(|l| l.0 == src) {
                from.push(l.1);
                b.vrs.push(l.2);
            }
            b.gets.push((src, from, first..b.vrs.len()));
        }
        b.values = vec![T::default(); b.vrs.len()];
        b
    }

    /// Reads the sources' outputs into `values`.
    #[inline(always)]
    fn gather(&mut self, components: &mut [Component], time: f64) -> Result<(), MasterError> {
        for (src, vrs, slots) in &self.gets {
            T::get(
                &mut *components[*src].slave,
                vrs,
                &mut self.values[slots.clone()],
            )
            .map_err(|e| failure(components, *src, time, e))?;
        }
        Ok(())
    }

    /// Sets `values` as the inputs of `target`.
    #[inline(always)]
    fn scatter(
        &self,
        components: &mut [Component],
        target: usize,
        time: f64,
    ) -> Result<(), MasterError> {
        T::set(&mut *components[target].slave, &self.vrs, &self.values)
            .map_err(|e| failure(components, target, time, e))
    }
}

/// The inputs of one target component: Real, Integer and Boolean connections in batches,
/// the rest (Strings, and every connection of a component that feeds itself, whose
/// outputs may depend on the inputs just set) one by one in `connections` order.
#[derive(Debug, Default)]
struct Inputs {
    real: Batch<f64>,
    integer: Batch<i32>,
    boolean: Batch<bool>,
    /// Indices into `connections`, and their values (for Jacobi's two phases).
    single: Vec<usize>,
    single_values: Vec<Value>,
}

impl Inputs {
    fn new(target: usize, connections: &[Connection]) -> Self {
        let mine: Vec<usize> = (0..connections.len())
            .filter(|&k| connections[k].to.0 == target)
            .collect();
        let feeds_itself = mine.iter().any(|&k| connections[k].from.0 == target);
        let links = |kind: Kind| -> Vec<(usize, u32, u32)> {
            if feeds_itself {
                return Vec::new();
            }
            mine.iter()
                .map(|&k| &connections[k])
                .filter(|c| c.kind == kind)
                .map(|c| (c.from.0, c.from.1, c.to.1))
                .collect()
        };
        Inputs {
            real: Batch::new(&links(Kind::Real)),
            integer: Batch::new(&links(Kind::Integer)),
            boolean: Batch::new(&links(Kind::Boolean)),
            single: mine
                .iter()
                .copied()
                .filter(|&k| feeds_itself || connections[k].kind == Kind::String)
                .collect(),
            single_values: Vec::new(),
        }
    }

    /// Reads every source output this target needs.
    fn gather(
        &mut self,
        components: &mut [Component],
        connections: &[Connection],
        time: f64,
    ) -> Result<(), MasterError> {
        if !self.real.vrs.is_empty() {
            self.real.gather(components, time)?;
        }
        if !self.integer.vrs.is_empty() {
            self.integer.gather(components, time)?;
        }
        if !self.boolean.vrs.is_empty() {
            self.boolean.gather(components, time)?;
        }
        self.single_values.clear();
        for &k in &self.single {
            let c = &connections[k];
            let v = components[c.from.0]
                .slave
                .get(c.from.1, c.kind)
                .map_err(|e| failure(components, c.from.0, time, e))?;
            self.single_values.push(v);
        }
        Ok(())
    }

    /// Sets what [`Inputs::gather`] read.
    fn scatter(
        &self,
        components: &mut [Component],
        connections: &[Connection],
        target: usize,
        time: f64,
    ) -> Result<(), MasterError> {
        if !self.real.vrs.is_empty() {
            self.real.scatter(components, target, time)?;
        }
        if !self.integer.vrs.is_empty() {
            self.integer.scatter(components, target, time)?;
        }
        if !self.boolean.vrs.is_empty() {
            self.boolean.scatter(components, target, time)?;
        }
        for (&k, v) in self.single.iter().zip(&self.single_values) {
            components[target]
                .slave
                .set(connections[k].to.1, v)
                .map_err(|e| failure(components, target, time, e))?;
        }
        Ok(())
    }

    /// Gauss–Seidel's pull: the batches, then the single connections each read and set in
    /// turn (so a component that feeds itself sees its inputs set in order).
    fn pull(
        &mut self,
        components: &mut [Component],
        connections: &[Connection],
        target: usize,
        time: f64,
    ) -> Result<(), MasterError> {
        if !self.real.vrs.is_empty() {
            self.real.gather(components, time)?;
            self.real.scatter(components, target, time)?;
        }
        if !self.integer.vrs.is_empty() {
            self.integer.gather(components, time)?;
            self.integer.scatter(components, target, time)?;
        }
        if !self.boolean.vrs.is_empty() {
            self.boolean.gather(components, time)?;
            self.boolean.scatter(components, target, time)?;
        }
        for &k in &self.single {
            let c = &connections[k];
            let v = components[c.from.0]
                .slave
                .get(c.from.1, c.kind)
                .map_err(|e| failure(components, c.from.0, time, e))?;
            components[target]
                .slave
                .set(c.to.1, &v)
                .map_err(|e| failure(components, target, time, e))?;
        }
        Ok(())
    }
}

/// A slave's failure as the master reports it.
fn failure(components: &[Component], component: usize, time: f64, e: SlaveError) -> MasterError {
    MasterError {
        component: components[component].name.clone(),
        call: e.call,
        time,
        message: e.message,
        last_log: e.last_log,
    }
}

/// One output → input connection.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// Index of the source slave in the master's list, and the output's value reference.
    pub from: (usize, u32),
    /// Index of the target slave and the input's value reference.
    pub to: (usize, u32),
    pub kind: Kind,
}

/// The coupling scheme (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scheme {
    #[default]
    GaussSeidel,
    Jacobi,
}

/// A failure of the run: which component, which call, when, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "component `{component}`: {call} failed at t = {}: {message}{}",
    readable::seconds(*.time),
    .last_log.as_ref().map_or(String::new(), |l| format!(" (its last log line: {l})"))
)]
pub struct MasterError {
    pub component: String,
    pub call: String,
    /// Communication point at which it happened \[s\].
    pub time: f64,
    pub message: String,
    pub last_log: Option<String>,
}

/// A named slave in the master's order.
pub struct Component {
    pub name: String,
    pub slave: Box<dyn Slave>,
}

impl std::fmt::Debug for Component {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Component")
            .field("name", &self.name)
            .finish()
    }
}

/// The experiment: start time, stop time, communication step \[s\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// The relative tolerance passed to every slave's initialisation, if any.
    pub tolerance: Option<f64>,
}

impl Experiment {
    /// The number of whole steps from start to stop (a stop time within 1e-9 of a step
    /// of a communication point counts as that point).
    pub fn steps(&self) -> u64 {
        ((self.stop - self.start) / self.step * (1.0 + 1e-12)).floor() as u64
    }
    /// Communication point n.
    pub fn time(&self, n: u64) -> f64 {
        self.start + n as f64 * self.step
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ended {
    /// The stop time was reached.
    StopTime,
    /// A component ended the run at `at`.
    Terminated { component: usize, at: f64 },
}

/// The master: components in their stepping order, connections, scheme, experiment.
#[derive(Debug)]
pub struct Master {
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub scheme: Scheme,
    pub experiment: Experiment,
    /// Each component's inputs, prepared from `connections` by [`Master::new`].
    inputs: Vec<Inputs>,
    /// Set when a component has ended the run, before the last observation: the
    /// components after it in the order did not step.
    ended: Option<Ended>,
}

impl Master {
    pub fn new(
        components: Vec<Component>,
        connections: Vec<Connection>,
        scheme: Scheme,
        experiment: Experiment,
    ) -> Self {
        let inputs = (0..components.len())
            .map(|i| Inputs::new(i, &connections))
            .collect();
        Master {
            components,
            connections,
            scheme,
            experiment,
            inputs,
            ended: None,
        }
    }

    fn fail(&self, component: usize, time: f64, e: SlaveError) -> MasterError {
        failure(&self.components, component, time, e)
    }

    /// Initialises every slave, in order.
    pub fn initialize(&mut self) -> Result<(), MasterError> {
        let Experiment {
            start,
            stop,
            tolerance,
            ..
        } = self.experiment;
        for i in 0..self.components.len() {
            self.components[i]
                .slave
                .initialize(start, Some(stop), tolerance)
                .map_err(|e| self.fail(i, start, e))?;
        }
        Ok(())
    }

    /// Runs to the stop time or to a component's end, calling `observe(n, t, master)`
    /// after every communication point n ≥ 0 (t_0 after initialisation included).
    ///
    /// Each step moves every input with one get per (source, FMI type) and one set per
    /// (target, FMI type), through the value references prepared by [`Master::new`].
    pub fn run(
        &mut self,
        mut observe: impl FnMut(u64, f64, &mut Master) -> Result<(), MasterError>,
    ) -> Result<Ended, MasterError> {
        let exp = self.experiment;
        observe(0, exp.start, self)?;
        for n in 0..exp.steps() {
            if let Some(ended @ Ended::Terminated { at, .. }) = self.step(n)? {
                observe(n + 1, at, self)?;
                return Ok(ended);
            }
            observe(n + 1, exp.time(n + 1), self)?;
        }
        Ok(Ended::StopTime)
    }

    /// One communication step, from point n to n + 1 (what [`Master::run`] does between
    /// two observations, for a host that steps the master itself, such as a composite
    /// FMU): `Some` if a component ended the run in it.
    pub fn step(&mut self, n: u64) -> Result<Option<Ended>, MasterError> {
        // The communication point from its index, the step size the constant h: a slave
        // sees the same h every step, not (n+1)·h − n·h, which varies in its last bit and
        // would move an FMU's substeps (and the physics) by round-off.
        let t = self.experiment.time(n);
        let h = self.experiment.step;
        let Master {
            components,
            connections,
            inputs,
            scheme,
            ..
        } = self;
        if *scheme == Scheme::Jacobi {
            // Every input from the outputs at t before anyone steps: gather all the
            // values first, then set them.
            for input in inputs.iter_mut() {
                input.gather(components, connections, t)?;
            }
            for (i, input) in inputs.iter().enumerate() {
                input.scatter(components, connections, i, t)?;
            }
        }
        for i in 0..components.len() {
            if *scheme == Scheme::GaussSeidel {
                inputs[i].pull(components, connections, i, t)?;
            }
            let outcome = components[i]
                .slave
                .step(t, h)
                .map_err(|e| failure(components, i, t, e))?;
            if let Stepped::Terminated { at } = outcome {
                let ended = Ended::Terminated { component: i, at };
                self.ended = Some(ended);
                return Ok(Some(ended));
            }
        }
        Ok(None)
    }

    /// Sets a variable of a component (a parameter before [`Master::initialize`], an
    /// unconnected input between steps).
    pub fn set(&mut self, component: usize, vr: u32, value: &Value) -> Result<(), MasterError> {
        let t = f64::NAN;
        self.components[component]
            .slave
            .set(vr, value)
            .map_err(|e| self.fail(component, t, e))
    }

    /// The simulated interval and the communication step.
    pub fn experiment(&self) -> Experiment {
        self.experiment
    }

    /// How the run ended, once a component has ended it (during the last observation
    /// too, so an observer can tell the end from a step that every component took).
    pub fn ended(&self) -> Option<Ended> {
        self.ended
    }

    /// Every component's state, in order (see [`Slave::save_state`]).
    pub fn save_states(&mut self) -> Result<Vec<Vec<u8>>, MasterError> {
        let mut out = Vec::with_capacity(self.components.len());
        for i in 0..self.components.len() {
            let s = self.components[i]
                .slave
                .save_state()
                .map_err(|e| self.fail(i, f64::NAN, e))?;
            out.push(s);
        }
        Ok(out)
    }

    /// Restores every component's state from what [`Master::save_states`] wrote.
    pub fn load_states(&mut self, states: &[Vec<u8>]) -> Result<(), MasterError> {
        if states.len() != self.components.len() {
            return Err(MasterError {
                component: String::new(),
                call: "fmi2DeSerializeFMUstate".into(),
                time: f64::NAN,
                message: format!(
                    "the saved state holds {} components, the system has {}",
                    states.len(),
                    self.components.len()
                ),
                last_log: None,
            });
        }
        for (i, s) in states.iter().enumerate() {
            self.components[i]
                .slave
                .load_state(s)
                .map_err(|e| self.fail(i, f64::NAN, e))?;
        }
        Ok(())
    }

    /// Reads a variable of a component.
    pub fn get(&mut self, component: usize, vr: u32, kind: Kind) -> Result<Value, MasterError> {
        let t = f64::NAN;
        self.components[component]
            .slave
            .get(vr, kind)
            .map_err(|e| self.fail(component, t, e))
    }

    /// Reads several Real variables of a component in one call.
    pub fn get_reals(
        &mut self,
        component: usize,
        vrs: &[u32],
        out: &mut [f64],
    ) -> Result<(), MasterError> {
        let t = f64::NAN;
        self.components[component]
            .slave
            .get_reals(vrs, out)
            .map_err(|e| self.fail(component, t, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// The steps the mocks took, as (name, t, u).
    type StepLog = Arc<Mutex<Vec<(&'static str, f64, f64)>>>;

    /// A slave with one input (vr 1) and one output (vr 2): y(t_n+1) = u + n_steps, logging
    /// every step as (name, t, u).
    struct Mock {
        name: &'static str,
        u: f64,
        steps: u32,
        end_after: Option<u32>,
        fail_at: Option<u32>,
        log: StepLog,
    }

    impl Slave for Mock {
        fn set(&mut self, vr: u32, value: &Value) -> Result<(), SlaveError> {
            match (vr, value) {
                (1, Value::Real(x)) => {
                    self.u = *x;
                    Ok(())
                }
                _ => Err(SlaveError::new("fmi2SetReal", format!("no input {vr}"))),
            }
        }
        fn get(&mut self, vr: u32, _kind: Kind) -> Result<Value, SlaveError> {
            match vr {
                2 => Ok(Value::Real(self.u + f64::from(self.steps))),
                _ => Err(SlaveError::new("fmi2GetReal", format!("no output {vr}"))),
            }
        }
        fn initialize(
            &mut self,
            _start: f64,
            _stop: Option<f64>,
            _tolerance: Option<f64>,
        ) -> Result<(), SlaveError> {
            Ok(())
        }
        fn step(&mut self, t: f64, h: f64) -> Result<Stepped, SlaveError> {
            if self.fail_at == Some(self.steps) {
                return Err(SlaveError {
                    last_log: Some("x became NaN".into()),
                    ..SlaveError::new("fmi2DoStep", "returned fmi2Error")
                });
            }
            self.log.lock().unwrap().push((self.name, t, self.u));
            self.steps += 1;
            if self.end_after == Some(self.steps) {
                return Ok(Stepped::Terminated { at: t + 0.5 * h });
            }
            Ok(Stepped::Continue)
        }
    }

    fn pair(scheme: Scheme, end_after: Option<u32>, fail_at: Option<u32>) -> (Master, StepLog) {
        let log = Arc::new(Mutex::new(Vec::new()));
        let mk = |name: &'static str, end_after, fail_at| Component {
            name: name.to_string(),
            slave: Box::new(Mock {
                name,
                u: 0.0,
                steps: 0,
                end_after,
                fail_at,
                log: log.clone(),
            }),
        };
        let m = Master::new(
            vec![mk("a", end_after, None), mk("b", None, fail_at)],
            vec![
                Connection {
                    from: (0, 2),
                    to: (1, 1),
                    kind: Kind::Real,
                },
                Connection {
                    from: (1, 2),
                    to: (0, 1),
                    kind: Kind::Real,
                },
            ],
            scheme,
            Experiment {
                start: 0.0,
                stop: 3e-6,
                step: 1e-6,
                tolerance: None,
            },
        );
        (m, log)
    }

    #[test]
    fn gauss_seidel_passes_forward_without_delay_and_back_with_one_step() {
        let (mut m, log) = pair(Scheme::GaussSeidel, None, None);
        m.initialize().unwrap();
        assert_eq!(m.run(|_, _, _| Ok(())).unwrap(), Ended::StopTime);
        let log = log.lock().unwrap();
        // Step 0: a sees b's y(0) = 0; b sees a's y after a's first step = 0 + 1.
        // Step 1: a sees b's y(1) = 1 + 1 = 2; b sees a's y(2) = 2 + 2 = 4.
        let us: Vec<(&str, f64)> = log.iter().map(|(n, _, u)| (*n, *u)).collect();
        assert_eq!(
            us,
            vec![
                ("a", 0.0),
                ("b", 1.0),
                ("a", 2.0),
                ("b", 4.0),
                ("a", 6.0),
                ("b", 9.0)
            ]
        );
    }

    #[test]
    fn jacobi_delays_every_connection_by_one_step() {
        let (mut m, log) = pair(Scheme::Jacobi, None, None);
        m.initialize().unwrap();
        m.run(|_, _, _| Ok(())).unwrap();
        let us: Vec<(&str, f64)> = log
            .lock()
            .unwrap()
            .iter()
            .map(|(n, _, u)| (*n, *u))
            .collect();
        // Both read the other's output of t_n: step 0: 0, 0; step 1: 1, 1; step 2: 1+2, 1+2.
        assert_eq!(
            us,
            vec![
                ("a", 0.0),
                ("b", 0.0),
                ("a", 1.0),
                ("b", 1.0),
                ("a", 3.0),
                ("b", 3.0)
            ]
        );
    }

    #[test]
    fn communication_points_are_integer_ticks() {
        let e = Experiment {
            start: 0.0,
            stop: 1.0,
            step: 1e-6,
            tolerance: None,
        };
        assert_eq!(e.steps(), 1_000_000);
        assert_eq!(e.time(e.steps()), 1.0);
        let e = Experiment {
            start: 0.0,
            stop: 2e-3,
            step: 1e-6,
            tolerance: None,
        };
        assert_eq!(e.steps(), 2000);
    }

    #[test]
    fn a_terminating_slave_ends_the_run_cleanly_at_its_time() {
        let (mut m, log) = pair(Scheme::GaussSeidel, Some(2), None);
        m.initialize().unwrap();
        let mut seen = Vec::new();
        let ended = m
            .run(|n, t, _| {
                seen.push((n, t));
                Ok(())
            })
            .unwrap();
        assert_eq!(
            ended,
            Ended::Terminated {
                component: 0,
                at: 1.5e-6
            }
        );
        // b did not step after a ended the run.
        assert_eq!(log.lock().unwrap().len(), 3);
        assert_eq!(seen, vec![(0, 0.0), (1, 1e-6), (2, 1.5e-6)]);
    }

    #[test]
    fn a_failure_names_the_component_the_call_the_time_and_the_last_log_line() {
        let (mut m, _) = pair(Scheme::GaussSeidel, None, Some(1));
        m.initialize().unwrap();
        let e = m.run(|_, _, _| Ok(())).unwrap_err();
        assert_eq!(e.component, "b");
        assert_eq!(e.call, "fmi2DoStep");
        assert_eq!(e.time, 1e-6);
        let text = e.to_string();
        assert!(
            text.contains("component `b`: fmi2DoStep failed at t = 1 µs"),
            "{text}"
        );
        assert!(text.contains("its last log line: x became NaN"), "{text}");
    }

    type Vars = std::collections::BTreeMap<u32, Value>;
    /// A [`Wide`] slave's outputs from its variables and its step count.
    type Outputs = fn(&Vars, u32) -> Vec<(u32, Value)>;

    /// A slave of named values that logs its calls; `outputs` computes (vr, value) pairs
    /// from its variables, after every set (direct feedthrough) and every step.
    struct Wide {
        vars: Vars,
        outputs: Outputs,
        steps: u32,
        calls: Arc<Mutex<Vec<String>>>,
        name: &'static str,
    }

    impl Wide {
        fn refresh(&mut self) {
            for (vr, v) in (self.outputs)(&self.vars, self.steps) {
                self.vars.insert(vr, v);
            }
        }
        fn log(&self, call: String) {
            self.calls
                .lock()
                .unwrap()
                .push(format!("{} {call}", self.name));
        }
    }

    impl Slave for Wide {
        fn set(&mut self, vr: u32, value: &Value) -> Result<(), SlaveError> {
            self.log(format!("set {vr}"));
            self.vars.insert(vr, value.clone());
            self.refresh();
            Ok(())
        }
        fn get(&mut self, vr: u32, _kind: Kind) -> Result<Value, SlaveError> {
            self.log(format!("get {vr}"));
            self.vars
                .get(&vr)
                .cloned()
                .ok_or_else(|| SlaveError::new("fmi2Get*", format!("no variable {vr}")))
        }
        fn initialize(
            &mut self,
            _start: f64,
            _stop: Option<f64>,
            _tolerance: Option<f64>,
        ) -> Result<(), SlaveError> {
            self.refresh();
            Ok(())
        }
        fn step(&mut self, _t: f64, _h: f64) -> Result<Stepped, SlaveError> {
            self.log("step".into());
            self.steps += 1;
            self.refresh();
            Ok(Stepped::Continue)
        }
        fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), SlaveError> {
            self.log(format!("get_reals {vrs:?}"));
            for (vr, o) in vrs.iter().zip(out) {
                match self.vars.get(vr) {
                    Some(Value::Real(x)) => *o = *x,
                    _ => return Err(SlaveError::new("fmi2GetReal", format!("no Real {vr}"))),
                }
            }
            Ok(())
        }
        fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
            self.log(format!("set_reals {vrs:?}"));
            for (vr, x) in vrs.iter().zip(values) {
                self.vars.insert(*vr, Value::Real(*x));
            }
            self.refresh();
            Ok(())
        }
    }

    fn wide(name: &'static str, outputs: Outputs, calls: &Arc<Mutex<Vec<String>>>) -> Component {
        Component {
            name: name.into(),
            slave: Box::new(Wide {
                vars: Default::default(),
                outputs,
                steps: 0,
                calls: calls.clone(),
                name,
            }),
        }
    }

    fn link(from: (usize, u32), to: (usize, u32), kind: Kind) -> Connection {
        Connection { from, to, kind }
    }

    /// Two sources of every type into one target: one batched get per (source, type), one
    /// set per (target, type), and every value where it belongs.
    fn batched(scheme: Scheme) -> (Vec<String>, Vec<(u32, Value)>) {
        let calls = Arc::new(Mutex::new(Vec::new()));
        let a = |_: &Vars, n: u32| {
            let n = n as i32;
            vec![
                (1, Value::Real(1.5 + f64::from(n))),
                (2, Value::Real(-2.5)),
                (3, Value::Integer(30 + n)),
                (4, Value::Boolean(n % 2 == 1)),
                (5, Value::String(format!("a{n}"))),
            ]
        };
        let b = |_: &Vars, n: u32| {
            vec![
                (1, Value::Real(100.0 * f64::from(n))),
                (3, Value::Integer(-7)),
            ]
        };
        let sink = |_: &Vars, _: u32| Vec::new();
        let mut m = Master::new(
            vec![
                wide("a", a, &calls),
                wide("b", b, &calls),
                wide("sink", sink, &calls),
            ],
            vec![
                link((0, 2), (2, 12), Kind::Real),
                link((1, 3), (2, 23), Kind::Integer),
                link((0, 5), (2, 15), Kind::String),
                link((0, 1), (2, 11), Kind::Real),
                link((1, 1), (2, 21), Kind::Real),
                link((0, 4), (2, 14), Kind::Boolean),
                link((0, 3), (2, 13), Kind::Integer),
            ],
            scheme,
            Experiment {
                start: 0.0,
                stop: 2e-6,
                step: 1e-6,
                tolerance: None,
            },
        );
        m.initialize().unwrap();
        let mut seen = Vec::new();
        m.run(|n, _, m| {
            if n == 2 {
                for vr in [11, 12, 13, 14, 15, 21, 23] {
                    seen.push((vr, m.get(2, vr, Kind::Real).unwrap()));
                }
            }
            Ok(())
        })
        .unwrap();
        let calls = calls.lock().unwrap().clone();
        (calls, seen)
    }

    #[test]
    fn gauss_seidel_moves_inputs_in_one_call_per_source_and_type() {
        let (calls, seen) = batched(Scheme::GaussSeidel);
        // Step 2 (n = 1): a and b have stepped twice by the time the sink pulls.
        assert_eq!(
            seen,
            vec![
                (11, Value::Real(3.5)),
                (12, Value::Real(-2.5)),
                (13, Value::Integer(32)),
                (14, Value::Boolean(false)),
                (15, Value::String("a2".into())),
                (21, Value::Real(200.0)),
                (23, Value::Integer(-7)),
            ]
        );
        let sink_pull: Vec<&str> = calls
            .iter()
            .skip_while(|c| *c != "b step")
            .skip(1)
            .take_while(|c| *c != "sink step")
            .map(String::as_str)
            .collect();
        assert_eq!(
            sink_pull,
            [
                // Reals: a's two (in connection order), then b's, in one set.
                "a get_reals [2, 1]",
                "b get_reals [1]",
                "sink set_reals [12, 11, 21]",
                // Integers and Booleans through the defaults (one by one), a String alone.
                "b get 3",
                "a get 3",
                "sink set 23",
                "sink set 13",
                "a get 4",
                "sink set 14",
                "a get 5",
                "sink set 15",
            ]
        );
    }

    #[test]
    fn jacobi_batches_give_the_outputs_of_the_previous_point() {
        let (calls, seen) = batched(Scheme::Jacobi);
        // Step 2 (n = 1) took a's and b's outputs after their first step.
        assert_eq!(
            seen,
            vec![
                (11, Value::Real(2.5)),
                (12, Value::Real(-2.5)),
                (13, Value::Integer(31)),
                (14, Value::Boolean(true)),
                (15, Value::String("a1".into())),
                (21, Value::Real(100.0)),
                (23, Value::Integer(-7)),
            ]
        );
        // Every get of a step before its first set.
        let step: Vec<&str> = calls
            .iter()
            .skip_while(|c| *c != "sink step")
            .skip(1)
            .take_while(|c| *c != "a step")
            .map(String::as_str)
            .collect();
        let first_set = step.iter().position(|c| c.contains(" set")).unwrap();
        assert!(
            step[..first_set].iter().all(|c| c.contains(" get")),
            "{step:?}"
        );
        assert!(
            step[first_set..].iter().all(|c| c.contains(" set")),
            "{step:?}"
        );
    }

    #[test]
    fn a_component_that_feeds_itself_reads_and_sets_connection_by_connection() {
        // y1 (vr 1) = steps; y2 (vr 2) = 2 u2 (vr 12), direct feedthrough. With
        // u2 <- y1 and u3 <- y2, u3 must see u2 as just set, as one-by-one pulls give.
        let calls = Arc::new(Mutex::new(Vec::new()));
        let f = |vars: &Vars, n: u32| {
            let u2 = match vars.get(&12) {
                Some(Value::Real(x)) => *x,
                _ => 0.0,
            };
            vec![
                (1, Value::Real(f64::from(n) + 1.0)),
                (2, Value::Real(2.0 * u2)),
            ]
        };
        let mut m = Master::new(
            vec![wide("self", f, &calls)],
            vec![
                link((0, 1), (0, 12), Kind::Real),
                link((0, 2), (0, 13), Kind::Real),
            ],
            Scheme::GaussSeidel,
            Experiment {
                start: 0.0,
                stop: 1e-6,
                step: 1e-6,
                tolerance: None,
            },
        );
        m.initialize().unwrap();
        m.run(|_, _, _| Ok(())).unwrap();
        assert_eq!(m.get(0, 13, Kind::Real).unwrap(), Value::Real(2.0));
        assert_eq!(
            calls.lock().unwrap()[..4],
            ["self get 1", "self set 12", "self get 2", "self set 13"]
        );
    }

    #[test]
    fn a_failing_batched_get_names_the_source() {
        let calls = Arc::new(Mutex::new(Vec::new()));
        let none = |_: &Vars, _: u32| Vec::new();
        let mut m = Master::new(
            vec![
                wide("plant", none, &calls),
                wide("controller", none, &calls),
            ],
            vec![link((0, 7), (1, 1), Kind::Real)],
            Scheme::GaussSeidel,
            Experiment {
                start: 0.0,
                stop: 1e-6,
                step: 1e-6,
                tolerance: None,
            },
        );
        m.initialize().unwrap();
        let e = m.run(|_, _, _| Ok(())).unwrap_err();
        assert_eq!(
            (e.component.as_str(), e.call.as_str()),
            ("plant", "fmi2GetReal")
        );
        assert_eq!(e.time, 0.0);
    }
}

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

pub use crate::system::Value;
use std::fmt;

/// The FMI base type of a variable, for typed connections.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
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
    /// Initialises for a run from `start` (parameters are set before this).
    fn initialize(&mut self, start: f64, stop: Option<f64>) -> Result<(), SlaveError>;
    /// Steps from `t` by `h`.
    fn step(&mut self, t: f64, h: f64) -> Result<Stepped, SlaveError>;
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
#[derive(Clone, Debug, PartialEq)]
pub struct MasterError {
    pub component: String,
    pub call: String,
    /// Communication point at which it happened \[s\].
    pub time: f64,
    pub message: String,
    pub last_log: Option<String>,
}

impl fmt::Display for MasterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "component `{}`: {} failed at t = {:e} s: {}",
            self.component, self.call, self.time, self.message
        )?;
        if let Some(log) = &self.last_log {
            write!(f, " (its last log line: {log})")?;
        }
        Ok(())
    }
}

impl std::error::Error for MasterError {}

/// A named slave in the master's order.
pub struct Component {
    pub name: String,
    pub slave: Box<dyn Slave>,
}

impl fmt::Debug for Component {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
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
    /// Connections by target component, in `connections` order.
    by_target: Vec<Vec<usize>>,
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
        let mut by_target = vec![Vec::new(); components.len()];
        for (i, c) in connections.iter().enumerate() {
            by_target[c.to.0].push(i);
        }
        Master {
            components,
            connections,
            scheme,
            experiment,
            by_target,
            ended: None,
        }
    }

    fn fail(&self, component: usize, time: f64, e: SlaveError) -> MasterError {
        MasterError {
            component: self.components[component].name.clone(),
            call: e.call,
            time,
            message: e.message,
            last_log: e.last_log,
        }
    }

    /// Copies the inputs of component `target` from their sources' current outputs.
    fn pull(&mut self, target: usize, time: f64) -> Result<(), MasterError> {
        for k in 0..self.by_target[target].len() {
            let c = self.connections[self.by_target[target][k]].clone();
            let v = self.components[c.from.0]
                .slave
                .get(c.from.1, c.kind)
                .map_err(|e| self.fail(c.from.0, time, e))?;
            self.components[target]
                .slave
                .set(c.to.1, &v)
                .map_err(|e| self.fail(target, time, e))?;
        }
        Ok(())
    }

    /// Initialises every slave (in order, inputs pulled first so a slave starts from its
    /// sources' initial outputs).
    pub fn initialize(&mut self) -> Result<(), MasterError> {
        let Experiment { start, stop, .. } = self.experiment;
        for i in 0..self.components.len() {
            self.components[i]
                .slave
                .initialize(start, Some(stop))
                .map_err(|e| self.fail(i, start, e))?;
        }
        Ok(())
    }

    /// Runs to the stop time or to a component's end, calling `observe(n, t, master)`
    /// after every communication point n ≥ 0 (t_0 after initialisation included).
    pub fn run(
        &mut self,
        mut observe: impl FnMut(u64, f64, &mut Master) -> Result<(), MasterError>,
    ) -> Result<Ended, MasterError> {
        let exp = self.experiment;
        observe(0, exp.start, self)?;
        for n in 0..exp.steps() {
            // The communication point from its index, the step size the constant h: a
            // slave sees the same h every step, not (n+1)·h − n·h, which varies in its last
            // bit and would move an FMU's substeps (and the physics) by round-off.
            let t = exp.time(n);
            let h = exp.step;
            if self.scheme == Scheme::Jacobi {
                // Every input from the outputs at t before anyone steps: gather all the
                // values first, then set them.
                let mut values = Vec::with_capacity(self.connections.len());
                for c in &self.connections {
                    let v = self.components[c.from.0]
                        .slave
                        .get(c.from.1, c.kind)
                        .map_err(|e| self.fail(c.from.0, t, e))?;
                    values.push(v);
                }
                for (c, v) in self.connections.clone().iter().zip(&values) {
                    self.components[c.to.0]
                        .slave
                        .set(c.to.1, v)
                        .map_err(|e| self.fail(c.to.0, t, e))?;
                }
            }
            for i in 0..self.components.len() {
                if self.scheme == Scheme::GaussSeidel {
                    self.pull(i, t)?;
                }
                let outcome = self.components[i]
                    .slave
                    .step(t, h)
                    .map_err(|e| self.fail(i, t, e))?;
                if let Stepped::Terminated { at } = outcome {
                    let ended = Ended::Terminated { component: i, at };
                    self.ended = Some(ended);
                    observe(n + 1, at, self)?;
                    return Ok(ended);
                }
            }
            observe(n + 1, exp.time(n + 1), self)?;
        }
        Ok(Ended::StopTime)
    }

    /// How the run ended, once a component has ended it (during the last observation
    /// too, so an observer can tell the end from a step that every component took).
    pub fn ended(&self) -> Option<Ended> {
        self.ended
    }

    /// Reads a variable of a component.
    pub fn get(&mut self, component: usize, vr: u32, kind: Kind) -> Result<Value, MasterError> {
        let t = f64::NAN;
        self.components[component]
            .slave
            .get(vr, kind)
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
        fn initialize(&mut self, _start: f64, _stop: Option<f64>) -> Result<(), SlaveError> {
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
        };
        assert_eq!(e.steps(), 1_000_000);
        assert_eq!(e.time(e.steps()), 1.0);
        let e = Experiment {
            start: 0.0,
            stop: 2e-3,
            step: 1e-6,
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
            text.contains("component `b`: fmi2DoStep failed at t = 1e-6 s"),
            "{text}"
        );
        assert!(text.contains("its last log line: x became NaN"), "{text}");
    }
}

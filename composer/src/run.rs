//! One run of a system: its FMUs loaded through `fmi2-import`, instantiated, given their
//! start values, coupled by the master and recorded as CSV.

use crate::fmi_slave::FmiSlave;
use crate::master::{Component, Connection, Ended, Experiment, Kind, Master, MasterError, Scheme};
use crate::system::{self, System};
use fmi2_import::Fmu;
use model_description::{Causality, ModelDescription, VarKind};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The FMI base type a variable travels as.
pub fn kind_of(kind: &VarKind) -> Kind {
    match kind {
        VarKind::Real { .. } => Kind::Real,
        VarKind::Integer { .. } | VarKind::Enumeration { .. } => Kind::Integer,
        VarKind::Boolean { .. } => Kind::Boolean,
        VarKind::String { .. } => Kind::String,
    }
}

/// The FMUs of a process, each extracted and loaded once and shared by every instance.
#[derive(Clone, Debug, Default)]
pub struct FmuCache {
    fmus: HashMap<PathBuf, Fmu>,
}

impl FmuCache {
    /// The loaded FMU at `path` (opened on first use).
    pub fn get(&mut self, path: &Path) -> Result<Fmu, RunError> {
        if let Some(f) = self.fmus.get(path) {
            return Ok(f.clone());
        }
        let load = |message: String| RunError::Load {
            path: path.to_owned(),
            message,
        };
        let fmu = match Fmu::open(path) {
            // A binary that uses libpython without linking it (pythonfmu's): load the
            // interpreter's library globally and try once more.
            Err(fmi2_import::Error::NeedsLibpython { message, .. }) => {
                let needs =
                    format!("its binary needs libpython, which it does not link ({message})");
                let lib = crate::python_fmu::preload_libpython().map_err(|why| {
                    load(format!("{needs}; {why}; fix: {}", crate::python_fmu::FIX))
                })?;
                Fmu::open(path).map_err(|e| {
                    load(format!(
                        "{e} (with {} loaded globally); fix: {}",
                        lib.display(),
                        crate::python_fmu::FIX
                    ))
                })?
            }
            Err(fmi2_import::Error::MissingFile {
                looked_for,
                contents,
                ..
            }) if looked_for.starts_with("binaries/") => {
                return Err(load(format!(
                    "it has no binary for this platform: no {looked_for} (the archive \
                     contains: {}); fix: build or export the FMU for {} (this project's \
                     FMUs: `cargo xtask fmu`), or get one that ships binaries/{}/",
                    contents.join(", "),
                    fmi2_import::PLATFORM,
                    fmi2_import::PLATFORM
                )))
            }
            r => r.map_err(|e| load(e.to_string()))?,
        };
        self.fmus.insert(path.to_owned(), fmu.clone());
        Ok(fmu)
    }
}

/// What went wrong in a run.
#[derive(Debug)]
pub enum RunError {
    /// An FMU could not be opened or loaded.
    Load { path: PathBuf, message: String },
    /// An FMU does not match what the system file was checked against.
    Mismatch { component: String, message: String },
    /// fmi2Instantiate failed.
    Instantiate { component: String, message: String },
    /// A start value was refused.
    StartValue {
        component: String,
        variable: String,
        message: String,
    },
    /// A `--record` name that is no variable.
    Record { name: String, message: String },
    /// The master failed.
    Master(MasterError),
    /// Writing the results.
    Output { path: PathBuf, message: String },
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Load { path, message } => {
                write!(f, "cannot load the FMU {}: {message}", path.display())
            }
            RunError::Mismatch { component, message } => {
                write!(f, "component `{component}`: {message}")
            }
            RunError::Instantiate { component, message } => {
                write!(f, "component `{component}`: {message}")
            }
            RunError::StartValue {
                component,
                variable,
                message,
            } => write!(
                f,
                "component `{component}`: setting the start value of `{variable}` failed: \
                 {message}"
            ),
            RunError::Record { name, message } => write!(f, "--record {name}: {message}"),
            RunError::Master(e) => write!(f, "{e}"),
            RunError::Output { path, message } => {
                write!(f, "cannot write {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for RunError {}

impl From<MasterError> for RunError {
    fn from(e: MasterError) -> Self {
        RunError::Master(e)
    }
}

/// One recorded column: `component.variable`.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    pub component: usize,
    pub value_reference: u32,
    pub kind: Kind,
    pub name: String,
}

/// The columns for `--record comp.var,...`, or every output of every component.
pub fn columns(system: &System, record: &[String]) -> Result<Vec<Column>, RunError> {
    let column = |ci: usize, v: &model_description::ScalarVariable| Column {
        component: ci,
        value_reference: v.value_reference,
        kind: kind_of(&v.kind),
        name: format!("{}.{}", system.components[ci].name, v.name),
    };
    if record.is_empty() {
        let mut out = Vec::new();
        for (ci, c) in system.components.iter().enumerate() {
            for v in c
                .model
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Output)
            {
                out.push(column(ci, v));
            }
        }
        return Ok(out);
    }
    record
        .iter()
        .map(|name| {
            let (comp, var) = name.split_once('.').ok_or_else(|| RunError::Record {
                name: name.clone(),
                message: "write it as component.variable, e.g. plant.rho".into(),
            })?;
            let ci = system
                .components
                .iter()
                .position(|c| c.name == comp)
                .ok_or_else(|| RunError::Record {
                    name: name.clone(),
                    message: format!(
                        "the system has no component `{comp}`; it has {}",
                        system
                            .components
                            .iter()
                            .map(|c| format!("`{}`", c.name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })?;
            let md: &ModelDescription = &system.components[ci].model;
            let v = md.variable_named(var).ok_or_else(|| RunError::Record {
                name: name.clone(),
                message: format!(
                    "{} has no variable `{var}`{}",
                    system.components[ci].type_name,
                    system::diagnostics::did_you_mean(
                        var,
                        md.variables.iter().map(|v| v.name.as_str())
                    )
                    .map_or(String::new(), |s| format!("; did you mean `{s}`?"))
                ),
            })?;
            Ok(column(ci, v))
        })
        .collect()
}

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    pub scheme: Scheme,
    /// Columns to record (empty: every output).
    pub record: Vec<String>,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    pub ended: Ended,
    /// Time of the last communication point \[s\].
    pub end_time: f64,
    pub steps: u64,
    /// The component that ended the run, if one did.
    pub ended_by: Option<String>,
    /// From a component with `triggered`, `trigger_time` and `switch_count` outputs (the
    /// controller): its trigger time \[s\] and level changes after the trigger.
    pub trigger_time: Option<f64>,
    pub switches_after_trigger: Option<i32>,
    /// Whether a component has those outputs at all (a system without one gets no
    /// word about triggers).
    pub has_trigger: bool,
}

impl RunSummary {
    /// Dwell from the trigger to the end of the run \[s\] (to the stop time if the run was
    /// not ended by a component: then it is a lower bound).
    pub fn dwell(&self) -> Option<f64> {
        self.trigger_time.map(|t0| self.end_time - t0)
    }
}

impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.ended_by {
            Some(c) => write!(
                f,
                "`{c}` ended the run at t = {}",
                crate::human::seconds(self.end_time)
            )?,
            None => write!(
                f,
                "reached the stop time {}",
                crate::human::seconds(self.end_time)
            )?,
        }
        write!(f, " ({} steps)", self.steps)?;
        match (self.trigger_time, self.dwell()) {
            _ if !self.has_trigger => {}
            (Some(t0), Some(d)) => {
                write!(
                    f,
                    "; triggered at {}, dwell {}",
                    crate::human::seconds(t0),
                    crate::human::seconds(d)
                )?;
                if self.ended_by.is_none() {
                    write!(f, " (still trapped at the stop time)")?;
                }
            }
            _ => write!(f, "; no trigger")?,
        }
        if let (Some(s), Some(_)) = (self.switches_after_trigger, self.trigger_time) {
            let plural = if s == 1 { "" } else { "es" };
            write!(f, ", {s} switch{plural} after the trigger")?;
        }
        Ok(())
    }
}

/// Builds the master of `system`: every component instantiated from `cache` with its start
/// values set, the connections typed, the experiment's integer ticks.
pub fn build(system: &System, cache: &mut FmuCache, scheme: Scheme) -> Result<Master, RunError> {
    let slaves = instantiate(system, cache)?;
    Ok(assemble(
        system,
        slaves
            .into_iter()
            .map(|s| Box::new(s) as Box<dyn crate::master::Slave>)
            .collect(),
        scheme,
    ))
}

/// Every component of `system` instantiated from `cache` with its start values set, in
/// the stepping order (the first half of [`build`]).
pub fn instantiate(system: &System, cache: &mut FmuCache) -> Result<Vec<FmiSlave>, RunError> {
    let mut slaves = Vec::with_capacity(system.components.len());
    for c in &system.components {
        let fmu = cache.get(&c.fmu)?;
        if fmu.guid() != c.guid {
            return Err(RunError::Mismatch {
                component: c.name.clone(),
                message: format!(
                    "{} changed since the system was checked (GUID {} now, {} then); run again",
                    c.fmu.display(),
                    fmu.guid(),
                    c.guid
                ),
            });
        }
        let inst = fmu
            .instantiate(&c.name)
            .map_err(|e| RunError::Instantiate {
                component: c.name.clone(),
                message: e.to_string(),
            })?;
        let mut slave = FmiSlave::new(inst);
        for sv in &c.start_values {
            crate::master::Slave::set(&mut slave, sv.value_reference, &sv.value).map_err(|e| {
                RunError::StartValue {
                    component: c.name.clone(),
                    variable: sv.name.clone(),
                    message: format!(
                        "{}{}",
                        e.message,
                        e.last_log.map_or(String::new(), |l| format!(" ({l})"))
                    ),
                }
            })?;
        }
        slaves.push(slave);
    }
    Ok(slaves)
}

/// The master of `system` over `slaves`, one per component in the stepping order (the
/// second half of [`build`]): the connections typed, the experiment's integer ticks.
pub fn assemble(
    system: &System,
    slaves: Vec<Box<dyn crate::master::Slave>>,
    scheme: Scheme,
) -> Master {
    assert_eq!(
        slaves.len(),
        system.components.len(),
        "one slave per component"
    );
    let components = system
        .components
        .iter()
        .zip(slaves)
        .map(|(c, slave)| Component {
            name: c.name.clone(),
            slave,
        })
        .collect();
    let connections = system
        .connections
        .iter()
        .map(|c| {
            let v = system.components[c.from.component]
                .model
                .variable(c.from.value_reference)
                .expect("a resolved connection names a variable of its FMU");
            Connection {
                from: (c.from.component, c.from.value_reference),
                to: (c.to.component, c.to.value_reference),
                kind: kind_of(&v.kind),
            }
        })
        .collect();
    let e = system.experiment;
    Master::new(
        components,
        connections,
        scheme,
        Experiment {
            start: e.start_time,
            stop: e.stop_time,
            step: e.interval,
            tolerance: e.tolerance,
        },
    )
}

/// The CSV text of one value (Reals in Rust's shortest round-trip form, so a reader gets
/// the exact bits back; Booleans as 0/1).
fn cell(v: &crate::master::Value, out: &mut String, real: &mut ryu::Buffer) {
    use crate::master::Value;
    use std::fmt::Write as _;
    let _ = match v {
        Value::Real(x) => {
            write_real(*x, out, real);
            Ok(())
        }
        Value::Integer(x) | Value::Enumeration { value: x, .. } => write!(out, "{x}"),
        Value::Boolean(b) => write!(out, "{}", u8::from(*b)),
        Value::String(s) => write!(out, "\"{}\"", s.replace('"', "\"\"")),
    };
}

/// Appends `x` exactly as `write!(out, "{x}")` does (Rust's shortest round-trip digits,
/// never an exponent: `0.000001`, `1000000000000000000000`, `-0`), in about 60 % of the
/// time.
///
/// The digits come from `ryu`, which finds the same shortest digit string as Rust's `{}`
/// in every case but one: when `x` lies exactly halfway between the two nearest candidates of that
/// length, ryu rounds the last digit to even and `{}` rounds it up (2^50 + 0.25 is
/// `1125899906842624.2` to ryu, `1125899906842624.3` to `{}`). Such a tie needs x to be
/// m·2^−(j+1) with m odd, for j the number of fractional digits: those values (x·2^(j+1)
/// an odd integer) are left to `{}`, as are NaN and the infinities.
fn write_real(x: f64, out: &mut String, buf: &mut ryu::Buffer) {
    use std::fmt::Write as _;
    if !x.is_finite() {
        let _ = write!(out, "{x}");
        return;
    }
    // ryu writes `123000.0` and `0.0` for integers, `123.456` and `0.000123` for others
    // in [1e-5, 1e16), and `1.2345e17`, `1e-7` outside: the middle form is `{}`'s own.
    let text = buf.format_finite(x);
    let Some(e) = text.rfind('e') else {
        if let Some(integer) = text.strip_suffix(".0") {
            out.push_str(integer);
        } else {
            let fraction_digits = text.len() - text.find('.').map_or(text.len(), |p| p + 1);
            if halfway(x, fraction_digits as i32) {
                let _ = write!(out, "{x}");
            } else {
                out.push_str(text);
            }
        }
        return;
    };
    // d.ddd·10^exponent: the digits `first` then `rest`.
    let exponent = decimal_exponent(&text.as_bytes()[e + 1..]);
    let (negative, mantissa) = match text[..e].strip_prefix('-') {
        Some(m) => (true, m),
        None => (false, &text[..e]),
    };
    let (first, rest) = mantissa.split_at(1);
    let rest = rest.strip_prefix('.').unwrap_or(rest);
    let n = 1 + rest.len() as i32;
    if exponent < 0 && halfway(x, n - 1 - exponent) {
        let _ = write!(out, "{x}");
        return;
    }
    if negative {
        out.push('-');
    }
    if exponent < 0 {
        out.push_str("0.");
        zeros(out, (-exponent - 1) as usize);
        out.push_str(first);
        out.push_str(rest);
    } else if exponent + 1 >= n {
        out.push_str(first);
        out.push_str(rest);
        zeros(out, (exponent + 1 - n) as usize);
    } else {
        // Not written by ryu (it uses this form only from 1e16 up), kept for safety.
        let point = exponent as usize;
        out.push_str(first);
        out.push_str(&rest[..point]);
        out.push('.');
        out.push_str(&rest[point..]);
    }
}

/// The exponent ryu writes after `e`: an optional `-`, then digits.
fn decimal_exponent(text: &[u8]) -> i32 {
    let (negative, digits) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let e = digits
        .iter()
        .fold(0i32, |e, &d| 10 * e + i32::from(d - b'0'));
    if negative {
        -e
    } else {
        e
    }
}

fn zeros(out: &mut String, mut n: usize) {
    const TEN: &str = "0000000000";
    while n >= TEN.len() {
        out.push_str(TEN);
        n -= TEN.len();
    }
    out.push_str(&TEN[..n]);
}

/// Whether finite `x` ≠ 0 is m·2^−(j+1) with m odd, i.e. exactly halfway between two
/// decimals of `j` fractional digits: whether its binary expansion has exactly j + 1
/// fractional digits.
fn halfway(x: f64, j: i32) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    // x = ±significand · 2^exponent, the significand an integer.
    let (significand, exponent) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1 << 52), biased - 1075)
    };
    significand != 0 && -(exponent + significand.trailing_zeros() as i32) == j + 1
}

/// The reads of one CSV row, prepared once: the Real columns of a component in one
/// `get_reals`, the other columns one by one.
struct Recorder {
    /// (component, value references, their values).
    groups: Vec<(usize, Vec<u32>, Vec<f64>)>,
    /// Per column: `Some((group, index))` for a Real, `None` for one read alone.
    slots: Vec<Option<(usize, usize)>>,
    real: ryu::Buffer,
}

impl Recorder {
    fn new(columns: &[Column]) -> Self {
        let mut groups: Vec<(usize, Vec<u32>, Vec<f64>)> = Vec::new();
        let slots = columns
            .iter()
            .map(|c| {
                if c.kind != Kind::Real {
                    return None;
                }
                let g = match groups.iter().position(|g| g.0 == c.component) {
                    Some(g) => g,
                    None => {
                        groups.push((c.component, Vec::new(), Vec::new()));
                        groups.len() - 1
                    }
                };
                groups[g].1.push(c.value_reference);
                groups[g].2.push(0.0);
                Some((g, groups[g].1.len() - 1))
            })
            .collect();
        Recorder {
            groups,
            slots,
            real: ryu::Buffer::new(),
        }
    }

    /// Appends the row of communication point `t` (without its line end).
    fn row(
        &mut self,
        t: f64,
        columns: &[Column],
        m: &mut Master,
        line: &mut String,
    ) -> Result<(), MasterError> {
        for (component, vrs, values) in &mut self.groups {
            m.get_reals(*component, vrs, values)?;
        }
        write_real(t, line, &mut self.real);
        for (c, slot) in columns.iter().zip(&self.slots) {
            line.push(',');
            match *slot {
                Some((g, i)) => write_real(self.groups[g].2[i], line, &mut self.real),
                None => cell(
                    &m.get(c.component, c.value_reference, c.kind)?,
                    line,
                    &mut self.real,
                ),
            }
        }
        Ok(())
    }
}

/// Runs `system`, writing the CSV to `out` (the header `time,component.variable,...`,
/// then one row per communication point). Returns the summary.
pub fn run(
    system: &System,
    cache: &mut FmuCache,
    options: &RunOptions,
    out: &mut dyn Write,
) -> Result<RunSummary, RunError> {
    let columns = columns(system, &options.record)?;
    let mut master = build(system, cache, options.scheme)?;
    master.initialize()?;
    let header: Vec<&str> = std::iter::once("time")
        .chain(columns.iter().map(|c| c.name.as_str()))
        .collect();
    let write_err = |e: std::io::Error| MasterError {
        component: "composer".into(),
        call: "writing the CSV".into(),
        time: f64::NAN,
        message: e.to_string(),
        last_log: None,
    };
    writeln!(out, "{}", header.join(",")).map_err(write_err)?;
    let mut recorder = Recorder::new(&columns);
    let mut line = String::new();
    let mut last = (0u64, system.experiment.start_time);
    let ended = master.run(|n, t, m| {
        line.clear();
        recorder.row(t, &columns, m, &mut line)?;
        line.push('\n');
        out.write_all(line.as_bytes()).map_err(write_err)?;
        last = (n, t);
        Ok(())
    })?;
    out.flush().map_err(write_err)?;
    Ok(summarize(system, &mut master, ended, last)?)
}

/// The summary: how the run ended, and the trigger of any component that has one.
fn summarize(
    system: &System,
    master: &mut Master,
    ended: Ended,
    (steps, end_time): (u64, f64),
) -> Result<RunSummary, MasterError> {
    let ended_by = match ended {
        Ended::Terminated { component, .. } => Some(system.components[component].name.clone()),
        Ended::StopTime => None,
    };
    let mut summary = RunSummary {
        ended,
        end_time,
        steps,
        ended_by,
        trigger_time: None,
        switches_after_trigger: None,
        has_trigger: false,
    };
    for (ci, c) in system.components.iter().enumerate() {
        let out = |name: &str| {
            c.model
                .variable_named(name)
                .filter(|v| v.causality == Causality::Output)
                .map(|v| (v.value_reference, kind_of(&v.kind)))
        };
        let (Some(triggered), Some(time), Some(count)) =
            (out("triggered"), out("trigger_time"), out("switch_count"))
        else {
            continue;
        };
        summary.has_trigger = true;
        use crate::master::Value;
        if master.get(ci, triggered.0, triggered.1)? == Value::Boolean(true) {
            if let Value::Real(t0) = master.get(ci, time.0, time.1)? {
                summary.trigger_time = Some(t0);
            }
            if let Value::Integer(n) = master.get(ci, count.0, count.1)? {
                // The trigger's own exlo -> high change is not a switch of the strategy.
                summary.switches_after_trigger = Some(n - 1);
            }
        }
        break;
    }
    Ok(summary)
}

/// Runs `system` into the file `path`: written to `path.part` and renamed when the run
/// completes, so a failed run leaves no file that looks complete (its rows up to the
/// failure stay in `path.part`, named in the error).
pub fn run_to_file(
    system: &System,
    cache: &mut FmuCache,
    options: &RunOptions,
    path: &Path,
) -> Result<RunSummary, RunError> {
    let part = {
        let mut p = path.as_os_str().to_owned();
        p.push(".part");
        PathBuf::from(p)
    };
    let file = std::fs::File::create(&part).map_err(|e| RunError::Output {
        path: part.clone(),
        message: e.to_string(),
    })?;
    let mut w = std::io::BufWriter::new(file);
    let summary = match run(system, cache, options, &mut w) {
        Ok(s) => s,
        Err(e) => {
            drop(w);
            return Err(match e {
                RunError::Master(mut m) => {
                    m.message = format!(
                        "{}; the rows up to the failure are in {}",
                        m.message,
                        part.display()
                    );
                    RunError::Master(m)
                }
                other => {
                    let _ = std::fs::remove_file(&part);
                    other
                }
            });
        }
    };
    drop(w);
    std::fs::rename(&part, path).map_err(|e| RunError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64: a reproducible stream of test values without a dependency.
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    fn same_as_display(x: f64, buf: &mut ryu::Buffer, line: &mut String) {
        line.clear();
        write_real(x, line, buf);
        assert_eq!(*line, format!("{x}"), "bits {:#018x}", x.to_bits());
    }

    /// 2^50, where doubles are quarters: 2^50 + 0.25 lies halfway between
    /// 1125899906842624.2 and 1125899906842624.3.
    const TWO_50: f64 = (1u64 << 50) as f64;

    /// How many of each kind of value (fewer in unoptimised builds).
    const N: u64 = if cfg!(debug_assertions) {
        100_000
    } else {
        1_000_000
    };

    #[test]
    fn reals_are_written_exactly_as_display_writes_them() {
        let (mut buf, mut line) = (ryu::Buffer::new(), String::new());
        let mut r = Stream(7);
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            1e-6,
            2e-6,
            5e-324,
            -5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            1e15,
            1e16,
            1e21,
            1e22,
            123456789012345680.0,
            9007199254740993.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            // Ties: halfway between two shortest candidates (`{}` rounds up).
            TWO_50 + 0.25,
            TWO_50 + 0.75,
            -TWO_50 - 0.25,
        ];
        for x in specials {
            same_as_display(x, &mut buf, &mut line);
        }
        for _ in 0..N {
            // Every bit pattern: all exponents, subnormals, NaNs.
            same_as_display(f64::from_bits(r.next()), &mut buf, &mut line);
            // Communication points and simulation-like values.
            let k = r.next() % 100_000_000;
            same_as_display(k as f64 * 1e-6, &mut buf, &mut line);
            same_as_display(k as f64 / 7.0, &mut buf, &mut line);
            // m·2^-q with m odd: where ties live, at every scale.
            let m = (r.next() >> (11 + r.next() % 50)) | 1;
            let q = (r.next() % 1100) as i32;
            same_as_display(m as f64 * 2f64.powi(-q), &mut buf, &mut line);
            // Short decimals, integers and powers of two.
            let digits = 10f64.powi((r.next() % 12) as i32);
            same_as_display((r.next() % 100_000) as f64 / digits, &mut buf, &mut line);
            same_as_display((r.next() >> (r.next() % 64)) as f64, &mut buf, &mut line);
            same_as_display(
                2f64.powi((r.next() % 2098) as i32 - 1074),
                &mut buf,
                &mut line,
            );
        }
    }

    #[test]
    fn ties_are_recognised() {
        // 2^50 + 0.25: the 17-digit candidates ...4.2 and ...4.3 are equally near.
        assert!(halfway(TWO_50 + 0.25, 1));
        assert!(halfway(-TWO_50 - 0.75, 1));
        assert!(!halfway(0.3, 1));
        assert!(!halfway(1.5, 1)); // 1.5·4 = 6: even, no tie at one digit
        assert!(halfway(0.25, 1)); // 0.2 and 0.3 are equally near (not shortest: 0.25 is)
        assert!(halfway(0.125, 2));
        assert!(!halfway(0.125, 1));
        assert!(halfway(5e-324, 1073)); // 2^-1074
        assert!(!halfway(3.0, 1));
    }
}

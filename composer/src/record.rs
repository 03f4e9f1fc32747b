//! What a run records: the columns (`component.variable`), and the reads of one row.

use crate::csv::{cell, write_real};
use crate::run::RunError;
use cosim_master::{Kind, Master, MasterError, Value};
use cosim_system::{self as system, System};
use model_description::{Causality, ModelDescription};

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
        kind: Kind::of(&v.kind),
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
                        + &md
                            .unserved(var)
                            .map_or(String::new(), |why| format!(": {why}"))
                ),
            })?;
            Ok(column(ci, v))
        })
        .collect()
}

/// The reads of one row, prepared once: the Real columns of a component in one
/// `get_reals`, the other columns one by one; then the row as CSV text or cell by cell.
pub struct Recorder {
    /// (component, value references, their values).
    groups: Vec<(usize, Vec<u32>, Vec<f64>)>,
    /// Per column, where its value is read into.
    slots: Vec<Slot>,
    /// The values of the columns read one by one (not Real).
    others: Vec<Value>,
    real: ryu::Buffer,
}

#[derive(Clone, Copy, Debug)]
enum Slot {
    /// `groups[group].2[index]`.
    Real { group: usize, index: usize },
    /// `others[index]`.
    Other(usize),
}

/// One recorded cell of the last row read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    Real(f64),
    Other(&'a Value),
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("groups", &self.groups)
            .field("slots", &self.slots)
            .finish_non_exhaustive()
    }
}

impl Recorder {
    pub fn new(columns: &[Column]) -> Self {
        let mut groups: Vec<(usize, Vec<u32>, Vec<f64>)> = Vec::new();
        let mut others = 0;
        let slots = columns
            .iter()
            .map(|c| {
                if c.kind != Kind::Real {
                    others += 1;
                    return Slot::Other(others - 1);
                }
                let group = match groups.iter().position(|g| g.0 == c.component) {
                    Some(g) => g,
                    None => {
                        groups.push((c.component, Vec::new(), Vec::new()));
                        groups.len() - 1
                    }
                };
                groups[group].1.push(c.value_reference);
                groups[group].2.push(0.0);
                Slot::Real {
                    group,
                    index: groups[group].1.len() - 1,
                }
            })
            .collect();
        Recorder {
            groups,
            slots,
            others: vec![Value::Real(0.0); others],
            real: ryu::Buffer::new(),
        }
    }

    /// Reads every column from the master.
    pub fn read(&mut self, columns: &[Column], m: &mut Master) -> Result<(), MasterError> {
        for (component, vrs, values) in &mut self.groups {
            m.get_reals(*component, vrs, values)?;
        }
        for (c, slot) in columns.iter().zip(&self.slots) {
            if let Slot::Other(i) = *slot {
                self.others[i] = m.get(c.component, c.value_reference, c.kind)?;
            }
        }
        Ok(())
    }

    /// The cells of the last row read, in the columns' order.
    pub fn cells(&self) -> impl Iterator<Item = Cell<'_>> + '_ {
        self.slots.iter().map(|slot| match *slot {
            Slot::Real { group, index } => Cell::Real(self.groups[group].2[index]),
            Slot::Other(i) => Cell::Other(&self.others[i]),
        })
    }

    /// Appends the last row read as CSV, with the communication point `t` first (without
    /// its line end).
    pub fn csv(&mut self, t: f64, line: &mut String) {
        write_real(t, line, &mut self.real);
        for slot in &self.slots {
            line.push(',');
            match *slot {
                Slot::Real { group, index } => {
                    write_real(self.groups[group].2[index], line, &mut self.real)
                }
                Slot::Other(i) => cell(&self.others[i], line, &mut self.real),
            }
        }
    }

    /// Reads the row of communication point `t` and appends it as CSV (without its line
    /// end).
    pub fn row(
        &mut self,
        t: f64,
        columns: &[Column],
        m: &mut Master,
        line: &mut String,
    ) -> Result<(), MasterError> {
        self.read(columns, m)?;
        self.csv(t, line);
        Ok(())
    }
}

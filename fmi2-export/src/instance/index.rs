//! From value references to the rows of variables: the checks of every get and set,
//! and the quick paths of the calls a master makes every step.

use super::*;
use crate::model::ModelError;
use crate::variables::{Access, Variable};
use model_description::{Causality, VarKind, Variability};
use std::collections::HashMap;

/// The error for a row whose binding cannot serve the call: a declaration that binds a
/// parameter or input to a computed value, or a type that disagrees with its binding.
pub(crate) fn wrong_access<M>(row: &Variable<M>, access: &Access<M>) -> ModelError {
    ModelError::new(format!(
        "variable \"{}\" is declared {} but bound as {access:?} (a declaration error of \
         this FMU)",
        row.sv.name,
        row.sv.kind.type_name()
    ))
}

/// A slot that answered with another type than its row's: the model's error.
pub(crate) fn wrong_slot<M>(row: &Variable<M>, got: crate::variables::SlotValue) -> ModelError {
    ModelError::new(format!(
        "variable \"{}\" is declared {} but its slot holds {got:?} (an error of this FMU)",
        row.sv.name,
        row.sv.kind.type_name()
    ))
}

/// Value reference → row, looked up on every fmi2Get/fmi2Set: a table indexed by the
/// value reference itself when they are small (the FMUs of this project number theirs
/// below 100), a map otherwise.
#[derive(Debug)]
pub(crate) enum VrIndex {
    Dense(Vec<Option<u32>>),
    Sparse(HashMap<u32, usize>),
}

impl VrIndex {
    /// The largest value reference kept in a dense table.
    const DENSE_LIMIT: u32 = 4096;

    pub(crate) fn new(vrs: impl Iterator<Item = u32> + Clone) -> Self {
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
    pub(crate) fn get(&self, vr: u32) -> Option<usize> {
        match self {
            VrIndex::Dense(t) => t.get(vr as usize).copied().flatten().map(|i| i as usize),
            VrIndex::Sparse(m) => m.get(&vr).copied(),
        }
    }
}

/// The kinds of variables as bits, so that a get's type check is one mask test.
pub mod kind {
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
pub(crate) struct Quick {
    /// [`kind`] bit of the variable.
    pub(crate) kind: u8,
    /// The states (mask of [`State`]s) in which causality and variability allow a set;
    /// 0 for variables that are never set, or only through the full rules.
    pub(crate) settable_in: u8,
    /// Real and Integer variables: `[lo, hi]`, an absent bound infinite.
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

impl Quick {
    pub(crate) fn new(sv: &model_description::ScalarVariable) -> Self {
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
    pub(crate) fn allows(&self, value: Value, state: State) -> bool {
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

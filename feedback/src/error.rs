//! The crate's one error type: every variant carries the name and the number involved, so
//! the FMU layer can log a line that says exactly what was wrong.

use std::fmt;

use crate::params::Level;

/// Everything that can go wrong in building, stepping or restoring a [`crate::Controller`].
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A parameter outside its allowed range.
    InvalidParameter {
        /// The parameter's field name in [`crate::Params`].
        name: &'static str,
        /// The rejected value (SI units; enums as their index).
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A transmission map T(ρ) that cannot be inverted.
    InvalidTable {
        /// The drive level the table was given for, when known.
        level: Option<Level>,
        /// What is wrong with it (names the offending sample).
        reason: String,
    },
    /// The strategy can put this level in force but no T(ρ) table was given for it.
    MissingTable {
        /// The level without a table.
        level: Level,
    },
    /// A NaN or infinite input to [`crate::Controller::step`].
    NonFiniteInput {
        /// The input's field name in [`crate::Inputs`].
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The model-based estimator refused a step (its state would not be valid).
    Estimator {
        /// What went wrong.
        reason: String,
    },
    /// A saved state that is not consistent with itself (see [`crate::Snapshot`]).
    Corrupt {
        /// What did not check out.
        reason: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter {
                name,
                value,
                allowed,
            } => write!(
                f,
                "parameter {name} = {value:e} is invalid: allowed {allowed}"
            ),
            Error::InvalidTable {
                level: Some(level),
                reason,
            } => write!(f, "transmission table for level {level}: {reason}"),
            Error::InvalidTable {
                level: None,
                reason,
            } => write!(f, "transmission table: {reason}"),
            Error::MissingTable { level } => write!(
                f,
                "no transmission table for level {level}, which the strategy can put in force"
            ),
            Error::NonFiniteInput { name, value } => {
                write!(f, "input {name} = {value} is not finite")
            }
            Error::Estimator { reason } => write!(f, "model-based estimator: {reason}"),
            Error::Corrupt { reason } => write!(f, "saved state is corrupt: {reason}"),
        }
    }
}

impl std::error::Error for Error {}

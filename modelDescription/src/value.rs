//! The value of an FMI 2.0 scalar variable, as a system file gives it and as a master
//! sets and gets it: one type for the system language and the master.

use std::fmt;

/// A start value as the master will set it (`fmi2SetReal`, `fmi2SetInteger`, ...).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
    /// An enumeration item; FMI 2.0 sets it as the Integer `value`.
    Enumeration {
        item: String,
        value: i32,
    },
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => f.write_str(&real(*x)),
            Value::Integer(n) => write!(f, "{n}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => write!(f, "{s:?}"),
            Value::Enumeration { item, .. } => f.write_str(item),
        }
    }
}

/// A Real as a person writes it: `5e-6`, `0.05`, `2e9`.
pub fn real(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

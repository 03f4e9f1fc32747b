//! Values: what expressions evaluate to, and what goes into an FMU variable.

use super::diagnostics::{did_you_mean, list, Kind};
use model_description::{outside_range, ModelDescription, ScalarVariable, VarKind};
use std::fmt;

pub use model_description::{value::real, Value};

/// What an expression evaluates to, before it meets the variable it is for.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Val {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    Str(String),
    /// `Type.item`, checked against the variable's enumeration when assigned.
    Literal {
        type_name: String,
        item: String,
    },
}

impl Val {
    /// The type's name as Modelica says it.
    pub fn type_name(&self) -> &'static str {
        match self {
            Val::Real(_) => "Real",
            Val::Integer(_) => "Integer",
            Val::Boolean(_) => "Boolean",
            Val::Str(_) => "String",
            Val::Literal { .. } => "enumeration literal",
        }
    }

    /// The number, for arithmetic.
    pub fn number(&self) -> Option<f64> {
        match self {
            Val::Real(x) => Some(*x),
            Val::Integer(n) => Some(f64::from(*n)),
            _ => None,
        }
    }
}

impl fmt::Display for Val {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Val::Real(x) => f.write_str(&real(*x)),
            Val::Integer(n) => write!(f, "{n}"),
            Val::Boolean(b) => write!(f, "{b}"),
            Val::Str(s) => write!(f, "{s:?}"),
            Val::Literal { type_name, item } => write!(f, "{type_name}.{item}"),
        }
    }
}

/// Why a value does not fit: the kind, a message and a hint.
pub(crate) type Misfit = (Kind, String, String);

/// "a" or "an" before a word.
pub(crate) fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    }
}

fn wrong_type(val: &Val, target: &str, hint: String) -> Misfit {
    let ty = val.type_name();
    (
        Kind::WrongType,
        format!("{} {ty} value ({val}) for {target}", article(ty)),
        hint,
    )
}

/// Converts a system parameter's value to its declared type (`Real`, `Integer`,
/// `Boolean`); an Integer becomes a Real where a Real is declared.
pub(crate) fn to_declared(val: Val, ty: &str, name: &str) -> Result<Val, Misfit> {
    match (ty, val) {
        ("Real", v) if v.number().is_some() => Ok(Val::Real(v.number().unwrap_or_default())),
        ("Integer", v @ Val::Integer(_)) | ("Boolean", v @ Val::Boolean(_)) => Ok(v),
        (_, v) => Err(wrong_type(
            &v,
            &format!("the {ty} parameter `{name}`"),
            format!(
                "give `{name}` {} {ty} value, or declare it with the type of its value",
                article(ty)
            ),
        )),
    }
}

/// Converts a value for the FMU variable `var` (called `qualified`, e.g.
/// `plant.drive`), checking its type, its `min`/`max` and its enumeration.
pub(crate) fn to_variable(
    val: Val,
    var: &ScalarVariable,
    md: &ModelDescription,
    qualified: &str,
) -> Result<Value, Misfit> {
    let target = format!("the {} variable `{qualified}`", var.kind.type_name());
    let range = |r: String| {
        (
            Kind::OutOfRange,
            format!("`{qualified}` = {val} is outside its range {r}"),
            format!("{} declares `{}` in {r}", md.model_name, var.name),
        )
    };
    match (&var.kind, &val) {
        (VarKind::Real { min, max, .. }, v) if v.number().is_some() => {
            let x = v.number().unwrap_or_default();
            match outside_range(x, *min, *max) {
                Some(r) => Err(range(r)),
                None => Ok(Value::Real(x)),
            }
        }
        (VarKind::Integer { min, max, .. }, Val::Integer(n)) => match outside_range(*n, *min, *max)
        {
            Some(r) => Err(range(r)),
            None => Ok(Value::Integer(*n)),
        },
        // An Integer that stands for an enumeration (an FMU's Integer form of it,
        // `with_integer_enumerations`): a literal of a type the FMU declares gives its
        // item's value.
        (VarKind::Integer { min, max, .. }, Val::Literal { type_name, .. })
            if md.enumeration(type_name).is_some() =>
        {
            let Value::Enumeration { value, .. } = enumeration(&val, type_name, md, qualified)?
            else {
                unreachable!("a literal of the declared type is one of its items or an error")
            };
            match outside_range(value, *min, *max) {
                Some(r) => Err(range(r)),
                None => Ok(Value::Integer(value)),
            }
        }
        (VarKind::Integer { .. }, Val::Real(_)) => Err(wrong_type(
            &val,
            &target,
            "write a whole number, without `.` or an exponent".into(),
        )),
        (VarKind::Boolean { .. }, Val::Boolean(b)) => Ok(Value::Boolean(*b)),
        (VarKind::String { .. }, Val::Str(s)) => Ok(Value::String(s.clone())),
        (VarKind::Enumeration { type_name, .. }, _) => enumeration(&val, type_name, md, qualified),
        (kind, _) => Err(wrong_type(
            &val,
            &target,
            format!("`{qualified}` takes a {} value", kind.type_name()),
        )),
    }
}

fn enumeration(
    val: &Val,
    type_name: &str,
    md: &ModelDescription,
    qualified: &str,
) -> Result<Value, Misfit> {
    let items: Vec<&str> = md
        .enumeration(type_name)
        .map(|e| e.items.iter().map(|i| i.name.as_str()).collect())
        .unwrap_or_default();
    let written: Vec<String> = items
        .iter()
        .map(|i| format!("{type_name}.{}", super::lexer::written(i)))
        .collect();
    let choices = list(written.iter().map(String::as_str), "or");
    match val {
        Val::Literal { type_name: t, item } if t == type_name => md
            .enumeration(type_name)
            .and_then(|e| e.items.iter().find(|i| &i.name == item))
            .map(|i| Value::Enumeration {
                item: i.name.clone(),
                value: i.value,
            })
            .ok_or_else(|| {
                let hint = match did_you_mean(item, items.iter().copied()) {
                    Some(c) => format!(
                        "did you mean `{type_name}.{}`? The items are {choices}",
                        super::lexer::written(c)
                    ),
                    None => format!("the items are {choices}"),
                };
                (
                    Kind::NotAnItem,
                    format!(
                        "`{item}` is not an item of the enumeration {type_name} of `{qualified}`"
                    ),
                    hint,
                )
            }),
        _ => Err(wrong_type(
            val,
            &format!("the {type_name} variable `{qualified}`"),
            format!("write one of {choices}"),
        )),
    }
}

/// A variable's start value as text, for messages (`none` where it has none).
pub(crate) fn start_text(kind: &VarKind, md: &ModelDescription) -> String {
    let text = match kind {
        VarKind::Real { start, .. } => start.map(real),
        VarKind::Integer { start, .. } => start.map(|n| n.to_string()),
        VarKind::Boolean { start } => start.map(|b| b.to_string()),
        VarKind::String { start } => start.as_ref().map(|s| format!("{s:?}")),
        VarKind::Enumeration {
            type_name, start, ..
        } => start.map(|n| {
            md.enumeration(type_name)
                .and_then(|e| e.items.iter().find(|i| i.value == n))
                .map_or(n.to_string(), |i| format!("{type_name}.{}", i.name))
        }),
    };
    text.unwrap_or_else(|| "none".into())
}

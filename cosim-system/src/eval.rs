//! Evaluation of expressions over the system's parameters, each parameter once, in
//! dependency order, with unknown names and cycles reported where they are written.

use super::ast::{BinOp, Expr, ExprKind, Parameter};
use super::diagnostics::{suggest, Diagnostic, Diagnostics, Kind, Source};
use super::value::{to_declared, Val};
use std::collections::HashMap;
use std::sync::Arc;

/// A system parameter and the expression in force for it: the file's, or a `--set`.
#[derive(Clone, Debug)]
pub(crate) struct Binding<'a> {
    pub decl: &'a Parameter,
    pub value: &'a Expr,
    pub source: &'a Arc<Source>,
}

#[derive(Clone, Debug)]
enum State {
    Todo,
    Busy,
    Done(Option<Val>),
}

/// The system's parameters, evaluated on demand.
#[derive(Debug)]
pub(crate) struct Env<'a> {
    bindings: Vec<Binding<'a>>,
    index: HashMap<&'a str, usize>,
    state: Vec<State>,
    stack: Vec<usize>,
    /// Component names, to explain a reference to one.
    components: Vec<&'a str>,
}

impl<'a> Env<'a> {
    pub fn new(bindings: Vec<Binding<'a>>, components: Vec<&'a str>) -> Self {
        let index = bindings
            .iter()
            .enumerate()
            .map(|(i, b)| (b.decl.name.name.as_str(), i))
            .collect();
        Self {
            state: vec![State::Todo; bindings.len()],
            bindings,
            index,
            stack: Vec::new(),
            components,
        }
    }

    /// The value of every parameter, in declaration order (`None` where it failed).
    pub fn all(&mut self, diags: &mut Diagnostics) -> Vec<(String, Option<Val>)> {
        (0..self.bindings.len())
            .map(|i| {
                (
                    self.bindings[i].decl.name.name.clone(),
                    self.parameter(i, diags),
                )
            })
            .collect()
    }

    fn parameter(&mut self, i: usize, diags: &mut Diagnostics) -> Option<Val> {
        match &self.state[i] {
            State::Done(v) => return v.clone(),
            State::Busy => return None,
            State::Todo => {}
        }
        self.state[i] = State::Busy;
        self.stack.push(i);
        let Binding {
            decl,
            value,
            source,
        } = self.bindings[i];
        let val = self.eval(value, source, diags).and_then(|v| {
            to_declared(v, &decl.ty.name, &decl.name.name)
                .map_err(|(kind, message, hint)| {
                    diags.push(
                        Diagnostic::error(kind, source, value.span.clone(), message)
                            .label(format!(
                                "this is not {} {}",
                                super::value::article(&decl.ty.name),
                                decl.ty.name
                            ))
                            .hint(hint),
                    )
                })
                .ok()
        });
        self.stack.pop();
        self.state[i] = State::Done(val.clone());
        val
    }

    /// Evaluates `expr`, written in `source`; reports failures into `diags`.
    pub fn eval(
        &mut self,
        expr: &Expr,
        source: &Arc<Source>,
        diags: &mut Diagnostics,
    ) -> Option<Val> {
        let fail = |diags: &mut Diagnostics, d: Diagnostic| {
            diags.push(d);
            None
        };
        match &expr.kind {
            ExprKind::Integer(n) => Some(Val::Integer(*n)),
            ExprKind::Real(x) => Some(Val::Real(*x)),
            ExprKind::Bool(b) => Some(Val::Boolean(*b)),
            ExprKind::Str(s) => Some(Val::Str(s.clone())),
            ExprKind::Name(parts) => self.name(parts, expr, source, diags),
            ExprKind::Neg(inner) => match self.eval(inner, source, diags)? {
                Val::Integer(n) => match n.checked_neg() {
                    Some(m) => Some(Val::Integer(m)),
                    None => fail(diags, overflow(source, expr)),
                },
                Val::Real(x) => Some(Val::Real(-x)),
                v => fail(diags, not_a_number(source, inner, &v, "-")),
            },
            ExprKind::Binary(op, l, r) => {
                let (a, b) = (self.eval(l, source, diags), self.eval(r, source, diags));
                let (a, b) = (a?, b?);
                match arithmetic(*op, &a, &b) {
                    Ok(Some(v)) => Some(v),
                    Ok(None) => fail(diags, overflow(source, expr)),
                    Err(()) => {
                        let (bad, v) = if a.number().is_none() {
                            (l, &a)
                        } else {
                            (r, &b)
                        };
                        fail(diags, not_a_number(source, bad, v, op_text(*op)))
                    }
                }
            }
        }
    }

    fn name(
        &mut self,
        parts: &[super::ast::Ident],
        expr: &Expr,
        source: &Arc<Source>,
        diags: &mut Diagnostics,
    ) -> Option<Val> {
        let first = &parts[0].name;
        if let [.., item] = parts {
            if parts.len() > 1 && !self.is_local(first) {
                let type_name: Vec<&str> = parts[..parts.len() - 1]
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect();
                return Some(Val::Literal {
                    type_name: type_name.join("."),
                    item: item.name.clone(),
                });
            }
        }
        let text = source.text()[expr.span.clone()].to_string();
        if self.components.contains(&first.as_str()) {
            diags.push(
                Diagnostic::error(Kind::UnknownParameter, source, expr.span.clone(), format!("`{text}` is not a parameter of this system"))
                    .label("a component, not a parameter")
                    .hint("expressions can use the system's parameters only; declare a `parameter` and use it in both places"),
            );
            return None;
        }
        match self.index.get(first.as_str()).copied() {
            Some(i) if parts.len() == 1 => {
                if let Some(at) = self.stack.iter().position(|&j| j == i) {
                    let mut cycle: Vec<&str> = self.stack[at..]
                        .iter()
                        .map(|&j| self.bindings[j].decl.name.name.as_str())
                        .collect();
                    cycle.push(first);
                    diags.push(
                        Diagnostic::error(Kind::CyclicParameter, source, expr.span.clone(), format!("parameter `{first}` depends on itself: {}", cycle.join(" → ")))
                            .label("this reference closes the cycle")
                            .hint("give one of these parameters a value that does not depend on the others"),
                    );
                    return None;
                }
                self.parameter(i, diags)
            }
            _ => {
                let names: Vec<&str> = self.index.keys().copied().collect();
                diags.push(
                    Diagnostic::error(
                        Kind::UnknownParameter,
                        source,
                        expr.span.clone(),
                        format!("unknown parameter `{text}`"),
                    )
                    .label("no parameter of this system has this name")
                    .hint("declare it with `parameter Real name = value;`")
                    .maybe_hint(suggest(&text, names)),
                );
                None
            }
        }
    }

    fn is_local(&self, name: &str) -> bool {
        self.index.contains_key(name) || self.components.contains(&name)
    }
}

fn op_text(op: BinOp) -> &'static str {
    match op {
        BinOp::Add => "+",
        BinOp::Sub => "-",
        BinOp::Mul => "*",
        BinOp::Div => "/",
        BinOp::Pow => "^",
    }
}

/// `Ok(None)`: an Integer overflow or a Real that is not finite; `Err`: not numbers.
fn arithmetic(op: BinOp, a: &Val, b: &Val) -> Result<Option<Val>, ()> {
    if let (Val::Integer(x), Val::Integer(y)) = (a, b) {
        let r = match op {
            BinOp::Add => Some(x.checked_add(*y)),
            BinOp::Sub => Some(x.checked_sub(*y)),
            BinOp::Mul => Some(x.checked_mul(*y)),
            // Modelica: `/` and `^` of Integers give a Real.
            BinOp::Div | BinOp::Pow => None,
        };
        if let Some(r) = r {
            return Ok(r.map(Val::Integer));
        }
    }
    let (x, y) = (a.number().ok_or(())?, b.number().ok_or(())?);
    let r = match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div => x / y,
        BinOp::Pow => x.powf(y),
    };
    Ok(r.is_finite().then_some(Val::Real(r)))
}

fn overflow(source: &Arc<Source>, expr: &Expr) -> Diagnostic {
    Diagnostic::error(
        Kind::BadValue,
        source,
        expr.span.clone(),
        "this expression has no finite value",
    )
    .label("overflows, divides by zero or has no real value")
    .hint("Integer arithmetic is 32-bit; write a Real (e.g. `2.0`) for larger values")
}

fn not_a_number(source: &Arc<Source>, expr: &Expr, v: &Val, op: &str) -> Diagnostic {
    Diagnostic::error(
        Kind::WrongType,
        source,
        expr.span.clone(),
        format!(
            "`{op}` needs numbers, not {} {} ({v})",
            super::value::article(v.type_name()),
            v.type_name()
        ),
    )
    .label(format!(
        "{} {}",
        super::value::article(v.type_name()),
        v.type_name()
    ))
    .hint("arithmetic applies to Real and Integer values only")
}

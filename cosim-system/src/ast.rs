//! The parsed system file, before any name is resolved: every node keeps its span.

use super::diagnostics::Span;

/// A name and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// `model Name "description" ... end Name;`
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: Ident,
    pub description: Option<String>,
    /// Parameters and components, in declaration order.
    pub elements: Vec<Element>,
    /// The `connect` equations, in order.
    pub connections: Vec<Connect>,
    /// The class annotation's arguments (`experiment(...)`, ...).
    pub annotation: Vec<AnnotationArg>,
    /// The name after `end`.
    pub end_name: Ident,
}

/// A declaration of the model.
#[derive(Clone, Debug, PartialEq)]
pub enum Element {
    Parameter(Parameter),
    Component(Component),
}

/// `parameter Real name = expr "description";`
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// `Real`, `Integer` or `Boolean`.
    pub ty: Ident,
    pub name: Ident,
    pub value: Expr,
    pub description: Option<String>,
}

/// `TypeName name(var = expr, ...) "description" annotation(...);`
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    pub type_name: Ident,
    pub name: Ident,
    pub modifications: Vec<Modification>,
    pub description: Option<String>,
    pub annotation: Vec<AnnotationArg>,
}

/// `var = expr` in a component's modification.
#[derive(Clone, Debug, PartialEq)]
pub struct Modification {
    pub name: Ident,
    pub value: Expr,
}

/// `connect(a.x, b.y);`
#[derive(Clone, Debug, PartialEq)]
pub struct Connect {
    pub a: VarRef,
    pub b: VarRef,
    /// The whole equation.
    pub span: Span,
}

/// `component.variable`
#[derive(Clone, Debug, PartialEq)]
pub struct VarRef {
    pub component: Ident,
    pub variable: Ident,
    pub span: Span,
}

/// One argument of an annotation: `name`, `name(args)`, `name = expr` or both.
#[derive(Clone, Debug, PartialEq)]
pub struct AnnotationArg {
    pub name: Ident,
    pub args: Vec<AnnotationArg>,
    pub value: Option<Expr>,
    pub span: Span,
}

/// An expression and its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

/// The forms of an expression.
#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Integer(i32),
    Real(f64),
    Bool(bool),
    Str(String),
    /// `name` (a parameter) or `Type.item` (an enumeration literal).
    Name(Vec<Ident>),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
}

/// The arithmetic operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

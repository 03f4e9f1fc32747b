//! The `connect` equations: each joins one output to one input of the same type and
//! a compatible unit; every input is fed at most once, and one fed by nothing keeps its
//! start value (a warning, unless the system gives it a value).

use super::ast::{Component as AstComponent, Model, VarRef};
use super::diagnostics::{suggest, Diagnostic, Diagnostics, Kind, Source, Span};
use super::resolve::unknown_component;
use super::{Component, Connection, Endpoint};
use model_description::{Causality, ModelDescription, ScalarVariable, VarKind};
use std::collections::HashMap;
use std::sync::Arc;

/// One end of a connection, found.
struct End<'a> {
    component: usize,
    var: &'a ScalarVariable,
    md: &'a ModelDescription,
    at: &'a VarRef,
}

/// Resolves the connections of `model`; `components` are those whose FMU was found.
pub(crate) fn resolve(
    model: &Model,
    declared: &[&AstComponent],
    components: &[Component],
    source: &Arc<Source>,
    all_found: bool,
    diags: &mut Diagnostics,
) -> Vec<Connection> {
    let declared_names: Vec<&str> = declared.iter().map(|c| c.name.name.as_str()).collect();
    let mut fed: HashMap<(usize, u32), Span> = HashMap::new();
    let mut connections = Vec::new();
    for eq in &model.connections {
        let a = end(&eq.a, components, &declared_names, source, diags);
        let b = end(&eq.b, components, &declared_names, source, diags);
        let (Some(a), Some(b)) = (a, b) else { continue };
        let Some((from, to)) = direct(a, b, source, diags) else {
            continue;
        };
        if let Err(d) = compatible(&from, &to, source) {
            diags.push(d);
            continue;
        }
        let key = (to.component, to.var.value_reference);
        if let Some(first) = fed.get(&key) {
            let what = format!("the input `{}`", text(source, to.at));
            diags.push(
                Diagnostic::twice(
                    Kind::InputConnectedTwice,
                    source,
                    &what,
                    "connected",
                    to.at.span.clone(),
                    first.clone(),
                )
                .hint("an input takes one signal: remove one of the two connections"),
            );
            continue;
        }
        fed.insert(key, to.at.span.clone());
        let endpoint = |e: &End| Endpoint {
            component: e.component,
            variable: e.var.name.clone(),
            value_reference: e.var.value_reference,
        };
        connections.push(Connection {
            from: endpoint(&from),
            to: endpoint(&to),
        });
    }
    // An input fed by a connection with an error would be reported twice.
    if all_found && !diags.has_errors() {
        warn_unconnected(declared, components, &fed, source, diags);
    }
    connections
}

fn text(source: &Arc<Source>, r: &VarRef) -> String {
    source.text()[r.span.clone()].to_string()
}

fn end<'a>(
    r: &'a VarRef,
    components: &'a [Component],
    declared: &[&str],
    source: &Arc<Source>,
    diags: &mut Diagnostics,
) -> Option<End<'a>> {
    let Some(component) = components.iter().position(|c| c.name == r.component.name) else {
        // A declared component whose FMU was not found is reported already.
        if !declared.contains(&r.component.name.as_str()) {
            diags.push(unknown_component(source, &r.component, declared));
        }
        return None;
    };
    let md = &*components[component].model;
    match md.variables.iter().find(|v| v.name == r.variable.name) {
        Some(var) => Some(End {
            component,
            var,
            md,
            at: r,
        }),
        None => {
            let ports = md
                .variables
                .iter()
                .filter(|v| matches!(v.causality, Causality::Input | Causality::Output))
                .map(|v| v.name.as_str());
            diags.push(
                Diagnostic::error(
                    Kind::UnknownVariable,
                    source,
                    r.variable.span.clone(),
                    format!("{} has no variable `{}`", md.model_name, r.variable.name),
                )
                .label(format!("not a variable of `{}`", r.component.name))
                .hint(format!(
                    "connect the inputs and outputs of {}",
                    md.model_name
                ))
                .maybe_hint(suggest(&r.variable.name, ports))
                .maybe_hint(md.unserved(&r.variable.name)),
            );
            None
        }
    }
}

/// Orders the two ends as (output, input), or reports why they cannot be.
fn direct<'a>(
    a: End<'a>,
    b: End<'a>,
    source: &Arc<Source>,
    diags: &mut Diagnostics,
) -> Option<(End<'a>, End<'a>)> {
    let role = |e: &End| match e.var.causality {
        Causality::Output => "an output",
        Causality::Input => "an input",
        Causality::Parameter => "a parameter",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Independent => "the independent variable",
        Causality::Local => "a local variable",
    };
    let (kind, message, hint) = match (a.var.causality, b.var.causality) {
        (Causality::Output, Causality::Input) => return Some((a, b)),
        (Causality::Input, Causality::Output) => return Some((b, a)),
        (Causality::Output, Causality::Output) => (
            Kind::OutputToOutput,
            "both ends of this connection are outputs",
            "connect an output to an input",
        ),
        (Causality::Input, Causality::Input) => (
            Kind::InputToInput,
            "both ends of this connection are inputs",
            "feed each input from an output",
        ),
        _ => {
            let bad = if matches!(a.var.causality, Causality::Output | Causality::Input) {
                &b
            } else {
                &a
            };
            diags.push(
                Diagnostic::error(
                    Kind::NotConnectable,
                    source,
                    bad.at.span.clone(),
                    format!("`{}` is {}; only inputs and outputs can be connected", text(source, bad.at), role(bad)),
                )
                .label(role(bad))
                .hint("set a parameter in the component's modification instead, as in `plant(seed = 7)`"),
            );
            return None;
        }
    };
    diags.push(
        Diagnostic::error(kind, source, b.at.span.clone(), message)
            .label(format!("{} as well", role(&b)))
            .note(a.at.span.clone(), role(&a))
            .hint(hint),
    );
    None
}

/// The type of a variable as a connection compares it (enumerations by their type).
fn type_of(v: &ScalarVariable) -> String {
    match &v.kind {
        VarKind::Enumeration { type_name, .. } => format!("enumeration {type_name}"),
        k => k.type_name().to_string(),
    }
}

fn unit_of(v: &ScalarVariable) -> Option<&str> {
    match &v.kind {
        VarKind::Real { unit, .. } => unit.as_deref(),
        _ => None,
    }
}

/// Same type, and units that are equal or defined as the same base unit. A variable
/// without a unit connects to any.
fn compatible(from: &End, to: &End, source: &Arc<Source>) -> Result<(), Diagnostic> {
    let describe = |e: &End, what: String| {
        (
            e.at.span.clone(),
            format!("`{}` is {what}", text(source, e.at)),
        )
    };
    let (tf, tt) = (type_of(from.var), type_of(to.var));
    if tf != tt {
        let (span, note) = describe(from, format!("{} {tf}", super::value::article(&tf)));
        return Err(Diagnostic::error(
            Kind::TypeMismatch,
            source,
            to.at.span.clone(),
            format!(
                "this connection joins {} {tf} output to {} {tt} input",
                super::value::article(&tf),
                super::value::article(&tt)
            ),
        )
        .label(format!("{} {tt}", super::value::article(&tt)))
        .note(span, note)
        .hint("connect variables of the same type; the master converts no values"));
    }
    let (Some(uf), Some(ut)) = (unit_of(from.var), unit_of(to.var)) else {
        return Ok(());
    };
    let base = |md: &ModelDescription, u: &str| {
        md.units
            .iter()
            .find(|d| d.name == u)
            .and_then(|d| d.base_unit.clone())
    };
    let same_base = matches!((base(from.md, uf), base(to.md, ut)), (Some(a), Some(b)) if a == b);
    if uf == ut || same_base {
        return Ok(());
    }
    let (span, note) = describe(from, format!("in {uf}"));
    Err(Diagnostic::error(
        Kind::UnitMismatch,
        source,
        to.at.span.clone(),
        format!("this connection joins an output in {uf} to an input in {ut}"),
    )
    .label(format!("in {ut}"))
    .note(span, note)
    .hint("connect variables of the same quantity; the master converts no units"))
}

fn warn_unconnected(
    declared: &[&AstComponent],
    components: &[Component],
    fed: &HashMap<(usize, u32), Span>,
    source: &Arc<Source>,
    diags: &mut Diagnostics,
) {
    /// How many inputs one line names before "and N more".
    const NAMED: usize = 8;
    for (i, (c, decl)) in components.iter().zip(declared).enumerate() {
        let open: Vec<String> = c
            .model
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .filter(|v| {
                let given = c
                    .start_values
                    .iter()
                    .any(|s| s.value_reference == v.value_reference);
                !given && !fed.contains_key(&(i, v.value_reference))
            })
            .map(|v| {
                format!(
                    "{} = {}",
                    v.name,
                    super::value::start_text(&v.kind, &c.model)
                )
            })
            .collect();
        let Some(first) = open.first() else {
            continue;
        };
        let message = if open.len() == 1 {
            format!(
                "`{}`: 1 input unconnected, its start value used: {first}",
                c.name
            )
        } else {
            let mut named = open[..open.len().min(NAMED)].join(", ");
            if open.len() > NAMED {
                named.push_str(&format!(", and {} more", open.len() - NAMED));
            }
            format!(
                "`{}`: {} inputs unconnected, start values used: {named}",
                c.name,
                open.len()
            )
        };
        diags.push(
            Diagnostic::error(
                Kind::UnconnectedInput,
                source,
                decl.name.span.clone(),
                message,
            )
            .warning()
            .compact()
            .label("has unconnected inputs")
            .hint(
                "an input that is neither connected nor given a value keeps its start \
                     value for the whole run; connect it, or give it a value in the \
                     component's modification, as in `name(input = ...)` (--quiet silences \
                     these warnings)",
            ),
        );
    }
}

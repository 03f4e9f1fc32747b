//! From the parsed file to a [`System`]: names, FMUs, modifications, then the
//! connections and the experiment; every problem is collected, not just the first.

use super::ast::{Component as AstComponent, Element, Expr, Ident, Model};
use super::catalog::{Catalog, CatalogError, FmuEntry};
use super::diagnostics::{suggest, Diagnostic, Diagnostics, Kind, Source};
use super::eval::{Binding, Env};
use super::value::{to_variable, Val, Value};
use super::{connect, experiment, Component, StartValue, System};
use model_description::{Causality, ScalarVariable, Variability};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// One `--set`: its text, the name it sets and the value.
#[derive(Clone, Debug)]
pub(crate) struct Override {
    pub source: Arc<Source>,
    pub target: Vec<Ident>,
    pub value: Expr,
}

/// A modification in force: the file's or an override's.
struct Modification<'a> {
    name: &'a Ident,
    value: &'a Expr,
    source: &'a Arc<Source>,
}

/// Resolves `model` against `catalog`; `dir` is the system file's folder.
pub(crate) fn resolve(
    model: &Model,
    source: &Arc<Source>,
    dir: &Path,
    overrides: &[Override],
    catalog: &dyn Catalog,
) -> (Option<System>, Diagnostics) {
    let mut diags = Diagnostics::default();
    check_unique_names(model, source, &mut diags);
    let parameters: Vec<_> = model
        .elements
        .iter()
        .filter_map(|e| match e {
            Element::Parameter(p) => Some(p),
            Element::Component(_) => None,
        })
        .collect();
    let declared: Vec<&AstComponent> = model
        .elements
        .iter()
        .filter_map(|e| match e {
            Element::Component(c) => Some(c),
            Element::Parameter(_) => None,
        })
        .collect();
    let component_names: Vec<&str> = declared.iter().map(|c| c.name.name.as_str()).collect();
    let parameter_names: Vec<&str> = parameters.iter().map(|p| p.name.name.as_str()).collect();
    let mut bindings: Vec<Binding> = parameters
        .iter()
        .map(|p| Binding {
            decl: p,
            value: &p.value,
            source,
        })
        .collect();
    let mut component_overrides = sort_overrides(
        overrides,
        &mut bindings,
        &component_names,
        &parameter_names,
        &mut diags,
    );
    let mut env = Env::new(bindings, component_names.clone());
    let values: Vec<(String, Value)> = env
        .all(&mut diags)
        .into_iter()
        .filter_map(|(name, v)| Some((name, declared_value(v?))))
        .collect();
    let mut components = Vec::new();
    for c in &declared {
        let extra = component_overrides
            .remove(c.name.name.as_str())
            .unwrap_or_default();
        if let Some(resolved) = component(c, &extra, source, dir, catalog, &mut env, &mut diags) {
            once_per_process(c, &resolved, &components, source, &mut diags);
            components.push(resolved);
        }
    }
    let all_found = components.len() == declared.len();
    let connections =
        connect::resolve(model, &declared, &components, source, all_found, &mut diags);
    let experiment = experiment::resolve(model, source, &mut env, &mut diags);
    diags.sort();
    if diags.has_errors() {
        return (None, diags);
    }
    let system = experiment.map(|experiment| System {
        name: model.name.name.clone(),
        description: model.description.clone(),
        components,
        connections,
        experiment,
        parameters: values,
        warnings: Diagnostics::default(),
        origin: None,
    });
    (system, diags)
}

/// An FMU with `canBeInstantiatedOnlyOncePerProcess` has one instance in a system at most
/// (its binary keeps its state in globals; a second instance would share them).
fn once_per_process(
    c: &AstComponent,
    resolved: &Component,
    before: &[Component],
    source: &Arc<Source>,
    diags: &mut Diagnostics,
) {
    if !resolved
        .model
        .co_simulation
        .can_be_instantiated_only_once_per_process
    {
        return;
    }
    if let Some(first) = before.iter().find(|b| b.fmu == resolved.fmu) {
        diags.push(
            Diagnostic::error(
                Kind::BadFmu,
                source,
                c.name.span.clone(),
                format!(
                    "`{}` would be a second instance of {}, which can be instantiated only \
                     once per process (canBeInstantiatedOnlyOncePerProcess=\"true\"); `{}` \
                     is one already",
                    c.name.name,
                    resolved.fmu.display(),
                    first.name
                ),
            )
            .label("a second instance")
            .hint("keep one component of this FMU per system, or export the FMU so that it allows several instances"),
        );
    }
}

/// Puts each override in force: a system parameter's replaces its expression in
/// `bindings`; a component variable's is returned under its component's name.
fn sort_overrides<'a>(
    overrides: &'a [Override],
    bindings: &mut [Binding<'a>],
    component_names: &[&'a str],
    parameter_names: &[&str],
    diags: &mut Diagnostics,
) -> HashMap<&'a str, Vec<&'a Override>> {
    let mut component_overrides: HashMap<&'a str, Vec<&'a Override>> = HashMap::new();
    for o in overrides {
        let span = o.target[0].span.start..o.target[o.target.len() - 1].span.end;
        match o.target.as_slice() {
            [p] => match bindings.iter_mut().find(|b| b.decl.name.name == p.name) {
                Some(b) => {
                    b.value = &o.value;
                    b.source = &o.source;
                }
                None => diags.push(
                    Diagnostic::error(
                        Kind::UnknownParameter,
                        &o.source,
                        span,
                        format!("unknown parameter `{}`", p.name),
                    )
                    .label("no parameter of this system has this name")
                    .hint(if component_names.contains(&p.name.as_str()) {
                        format!(
                            "`{}` is a component: set one of its variables, as in `{}.seed=7`",
                            p.name, p.name
                        )
                    } else {
                        format!(
                            "the system's parameters are {}",
                            super::diagnostics::list(parameter_names.iter().copied(), "and")
                        )
                    })
                    .maybe_hint(suggest(&p.name, parameter_names.iter().copied())),
                ),
            },
            [c, _] => match component_names.iter().find(|n| **n == c.name) {
                Some(&n) => component_overrides.entry(n).or_default().push(o),
                None => diags.push(unknown_component(&o.source, c, component_names)),
            },
            _ => diags.push(
                Diagnostic::error(
                    Kind::UnknownVariable,
                    &o.source,
                    span,
                    "expected `parameter` or `component.variable`",
                )
                .label("too many parts")
                .hint(
                    "set a system parameter (`seed=7`) or a component's variable (`plant.seed=7`)",
                ),
            ),
        }
    }
    component_overrides
}

fn declared_value(v: Val) -> Value {
    match v {
        Val::Real(x) => Value::Real(x),
        Val::Integer(n) => Value::Integer(n),
        Val::Boolean(b) => Value::Boolean(b),
        Val::Str(s) => Value::String(s),
        Val::Literal { type_name, item } => Value::String(format!("{type_name}.{item}")),
    }
}

fn check_unique_names(model: &Model, source: &Arc<Source>, diags: &mut Diagnostics) {
    let mut seen: HashMap<&str, &Ident> = HashMap::new();
    for e in &model.elements {
        let name = match e {
            Element::Parameter(p) => &p.name,
            Element::Component(c) => &c.name,
        };
        if let Some(first) = seen.insert(&name.name, name) {
            let what = format!("`{}`", name.name);
            diags.push(
                Diagnostic::twice(
                    Kind::Duplicate,
                    source,
                    &what,
                    "declared",
                    name.span.clone(),
                    first.span.clone(),
                )
                .hint("give each parameter and component its own name"),
            );
        }
    }
}

pub(crate) fn unknown_component(
    source: &Arc<Source>,
    name: &Ident,
    components: &[&str],
) -> Diagnostic {
    Diagnostic::error(
        Kind::UnknownComponent,
        source,
        name.span.clone(),
        format!("unknown component `{}`", name.name),
    )
    .label("no component of this system has this name")
    .hint(format!(
        "the components are {}",
        super::diagnostics::list(components.iter().copied(), "and")
    ))
    .maybe_hint(suggest(&name.name, components.iter().copied()))
}

/// The FMU of a component: its `__Composer(fmu = "...")` file, or its type's.
fn find_fmu(
    c: &AstComponent,
    source: &Arc<Source>,
    dir: &Path,
    catalog: &dyn Catalog,
) -> Result<FmuEntry, Diagnostic> {
    let named = c
        .annotation
        .iter()
        .filter(|a| a.name.name == "__Composer")
        .flat_map(|a| &a.args)
        .find(|a| a.name.name == "fmu");
    let found = match named.and_then(|a| a.value.as_ref()) {
        Some(Expr {
            kind: super::ast::ExprKind::Str(file),
            ..
        }) => catalog.open(&dir.join(file)),
        Some(other) => {
            return Err(Diagnostic::error(
                Kind::WrongType,
                source,
                other.span.clone(),
                "`fmu` takes the FMU's file name as a string",
            )
            .label("not a string")
            .hint("write `annotation(__Composer(fmu = \"AtomCavity.fmu\"))`"))
        }
        None => catalog.find(&c.type_name.name),
    };
    let ty = &c.type_name;
    let entry = found.map_err(|e| match e {
        CatalogError::NotFound { searched } => {
            let dirs: Vec<String> = searched.iter().map(|d| d.display().to_string()).collect();
            let known = catalog.type_names();
            let hint = if dirs.is_empty() {
                "the types known here are ".to_string() + &super::diagnostics::list(known.iter().map(String::as_str), "and")
            } else {
                format!(
                    "searched {}; build this project's FMUs with `cargo xtask fmu`, or add a folder with `--fmu-path` or {}",
                    dirs.join(", "),
                    super::catalog::FMU_PATH_VAR
                )
            };
            Diagnostic::error(Kind::UnknownType, source, ty.span.clone(), format!("no FMU for the type `{}`", ty.name))
                .label("unknown type")
                .hint(hint)
                .maybe_hint(suggest(&ty.name, known.iter().map(String::as_str)))
        }
        CatalogError::Invalid { path, reason } => Diagnostic::error(
            Kind::BadFmu,
            source,
            ty.span.clone(),
            format!("the FMU for `{}` cannot be used: {reason}", ty.name),
        )
        .label(format!("resolved to {}", path.display()))
        .hint("rebuild or replace the FMU"),
    })?;
    // FMI's name of a model in code is its modelIdentifier (the binary's and, as a
    // rule, the file's name); its modelName, quoted where it needs quotes, names it too.
    let md = &entry.model;
    if md.model_identifier != ty.name && md.model_name != ty.name {
        return Err(Diagnostic::error(
            Kind::BadFmu,
            source,
            ty.span.clone(),
            format!(
                "{} is the model `{}`{}, not `{}`",
                entry.path.display(),
                md.model_identifier,
                if md.model_name == md.model_identifier {
                    String::new()
                } else {
                    format!(" (modelName {:?})", md.model_name)
                },
                ty.name
            ),
        )
        .label("this type")
        .hint(if md.model_name == md.model_identifier {
            format!(
                "name the type `{}`, or point to the FMU of `{}`",
                md.model_identifier, ty.name
            )
        } else {
            format!(
                "name the type `{}` (or `{}`), or point to the FMU of `{}`",
                md.model_identifier,
                super::written(&md.model_name),
                ty.name
            )
        }));
    }
    Ok(entry)
}

/// The rules of FMI 2.0 the component's FMU breaks, as one warning line (FMPy refuses
/// such FMUs unless told not to validate; they run as they are).
fn warn_rule_breaks(c: &AstComponent, e: &FmuEntry, source: &Arc<Source>, diags: &mut Diagnostics) {
    /// How many a line names before "and N more".
    const NAMED: usize = 3;
    if e.rule_breaks.is_empty() {
        return;
    }
    let mut named = e.rule_breaks[..e.rule_breaks.len().min(NAMED)].join("; ");
    if e.rule_breaks.len() > NAMED {
        named.push_str(&format!("; and {} more", e.rule_breaks.len() - NAMED));
    }
    let n = e.rule_breaks.len();
    diags.push(
        Diagnostic::error(
            Kind::BadFmu,
            source,
            c.type_name.span.clone(),
            format!(
                "`{}`: {} breaks {n} rule{} of FMI 2.0, run as it is: {named}",
                c.name.name,
                e.path.display(),
                if n == 1 { "" } else { "s" }
            ),
        )
        .warning()
        .compact()
        .label("its description breaks FMI 2.0")
        .hint(
            "an FMU whose description breaks FMI 2.0 runs as it is when its description can \
             still be read (FMPy refuses it unless told not to validate); the exporter should \
             fix it",
        ),
    );
}

/// Resolves one component: its FMU, and its modifications in force.
fn component(
    c: &AstComponent,
    overrides: &[&Override],
    source: &Arc<Source>,
    dir: &Path,
    catalog: &dyn Catalog,
    env: &mut Env,
    diags: &mut Diagnostics,
) -> Option<Component> {
    let entry = find_fmu(c, source, dir, catalog)
        .map_err(|d| diags.push(d))
        .ok()?;
    warn_rule_breaks(c, &entry, source, diags);
    let md = Arc::clone(&entry.model);
    let mut mods: Vec<Modification> = Vec::new();
    for m in &c.modifications {
        if let Some(first) = mods.iter().find(|x| x.name.name == m.name.name) {
            let what = format!("`{}.{}`", c.name.name, m.name.name);
            diags.push(
                Diagnostic::twice(
                    Kind::Duplicate,
                    source,
                    &what,
                    "modified",
                    m.name.span.clone(),
                    first.name.span.clone(),
                )
                .hint("keep one of the two"),
            );
            continue;
        }
        mods.push(Modification {
            name: &m.name,
            value: &m.value,
            source,
        });
    }
    for o in overrides {
        let m = Modification {
            name: &o.target[1],
            value: &o.value,
            source: &o.source,
        };
        match mods.iter_mut().find(|x| x.name.name == m.name.name) {
            Some(slot) => *slot = m,
            None => mods.push(m),
        }
    }
    let mut start_values = Vec::new();
    for m in &mods {
        let qualified = format!("{}.{}", c.name.name, m.name.name);
        let Some(var) = settable(
            md.variables.iter().find(|v| v.name == m.name.name),
            m,
            &qualified,
            &md.model_name,
            &md.variables,
            diags,
        ) else {
            continue;
        };
        let Some(val) = env.eval(m.value, m.source, diags) else {
            continue;
        };
        match to_variable(val, var, &md, &qualified) {
            Ok(value) => start_values.push(StartValue {
                name: var.name.clone(),
                value_reference: var.value_reference,
                value,
            }),
            Err((kind, message, hint)) => diags.push(
                Diagnostic::error(kind, m.source, m.value.span.clone(), message)
                    .label(format!("for `{qualified}`"))
                    .hint(hint),
            ),
        }
    }
    Some(Component {
        name: c.name.name.clone(),
        type_name: c.type_name.name.clone(),
        description: c.description.clone(),
        fmu: entry.path,
        guid: entry.guid,
        fmi_version: entry.fmi_version,
        model: md,
        start_values,
        rule_breaks: entry.rule_breaks,
    })
}

/// The variable a modification sets, if it exists and may be set.
fn settable<'v>(
    var: Option<&'v ScalarVariable>,
    m: &Modification,
    qualified: &str,
    model: &str,
    all: &'v [ScalarVariable],
    diags: &mut Diagnostics,
) -> Option<&'v ScalarVariable> {
    let span = m.name.span.clone();
    let Some(var) = var else {
        let names = all
            .iter()
            .filter(|v| is_settable(v))
            .map(|v| v.name.as_str());
        diags.push(
            Diagnostic::error(
                Kind::UnknownVariable,
                m.source,
                span,
                format!("{model} has no variable `{}`", m.name.name),
            )
            .label("unknown variable")
            .hint(format!(
                "only the parameters and inputs of {model} can be set"
            ))
            .maybe_hint(suggest(&m.name.name, names)),
        );
        return None;
    };
    if is_settable(var) {
        return Some(var);
    }
    let what = match (var.causality, var.variability) {
        (_, Variability::Constant) => "a constant",
        (Causality::Output, _) => "an output",
        (Causality::CalculatedParameter, _) => "a calculated parameter (the FMU computes it)",
        (Causality::Independent, _) => "the independent variable",
        _ => "a local variable",
    };
    diags.push(
        Diagnostic::error(
            Kind::NotSettable,
            m.source,
            span,
            format!("`{qualified}` is {what} of {model}; it cannot be set"),
        )
        .label("not a parameter or an input")
        .hint(if var.causality == Causality::Output {
            "read an output through `connect(...)`; only parameters and inputs take values"
        } else {
            "only parameters and inputs take values"
        }),
    );
    None
}

fn is_settable(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Parameter | Causality::Input)
        && v.variability != Variability::Constant
}

//! FMI 2.0 rules a modelDescription must satisfy (the ones `fmpy validate` and importers
//! check, plus a few of our own such as finite bounds), returned as a list of errors.

use crate::types::*;
use std::collections::{HashMap, HashSet};
use std::fmt;

/// One problem found by [`ModelDescription::validate`].
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct ValidationError {
    /// The variable concerned, if the problem is about one.
    pub variable: Option<String>,
    pub message: String,
    /// FMI 2.0 forbids it (`false`: a rule of this project's own FMUs only, such as no
    /// aliases and finite bounds).
    pub fmi: bool,
}

impl ValidationError {
    pub(crate) fn variable(name: &str, message: String) -> Self {
        ValidationError {
            variable: Some(name.into()),
            message,
            fmi: true,
        }
    }
    pub(crate) fn model(message: String) -> Self {
        ValidationError {
            variable: None,
            message,
            fmi: true,
        }
    }
    /// The same, as a rule of this project's own.
    pub(crate) fn ours(self) -> Self {
        ValidationError { fmi: false, ..self }
    }
}

impl fmt::Display for ValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.variable {
            Some(v) => write!(f, "variable \"{v}\": {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for ValidationError {}

/// The `initial` values FMI 2.0 §2.2.7 allows for a causality/variability pair, or
/// `None` if the pair itself is illegal. `&[]` means "initial must be absent".
fn allowed_initials(c: Causality, v: Variability) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial::*;
    use Variability as V;
    const A: &[Initial] = &[Exact]; // constant output/local
    const B: &[Initial] = &[Exact]; // parameter
    const CC: &[Initial] = &[Approx, Calculated]; // calculatedParameter, fixed/tunable local
    const D: &[Initial] = &[]; // input
    const E: &[Initial] = &[Exact, Approx, Calculated]; // discrete/continuous output/local
    const F: &[Initial] = &[]; // independent
    Some(match (v, c) {
        (V::Constant, C::Output | C::Local) => A,
        (V::Fixed | V::Tunable, C::Parameter) => B,
        (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => CC,
        (V::Discrete | V::Continuous, C::Input) => D,
        (V::Discrete | V::Continuous, C::Output | C::Local) => E,
        (V::Continuous, C::Independent) => F,
        _ => return None,
    })
}

/// FMI 2.0 XML names must be non-empty and, for the flat naming convention, free of
/// CR/LF/TAB.
fn check_name(errors: &mut Vec<ValidationError>, what: &str, name: &str) {
    if name.is_empty() || name.contains(['\r', '\n', '\t']) {
        errors.push(ValidationError::model(format!(
            "{what} name {name:?} must be non-empty and free of CR, LF and TAB"
        )));
    }
}

impl ModelDescription {
    /// Checks the description against FMI 2.0; an empty list means valid.
    pub fn validate(&self) -> Vec<ValidationError> {
        let mut errors = Vec::new();
        let err = |errors: &mut Vec<ValidationError>, v: &ScalarVariable, m: String| {
            errors.push(ValidationError::variable(&v.name, m))
        };

        check_name(&mut errors, "model", &self.model_name);
        // modelIdentifier becomes a file name and a C symbol prefix.
        if self.model_identifier.is_empty()
            || !self
                .model_identifier
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
            || self
                .model_identifier
                .starts_with(|c: char| c.is_ascii_digit())
        {
            errors.push(ValidationError::model(format!(
                "modelIdentifier {:?} must be a C identifier ([A-Za-z_][A-Za-z0-9_]*)",
                self.model_identifier
            )));
        }
        if let Some(d) = &self.default_experiment {
            if !(d.start_time.is_finite()
                && d.stop_time.is_finite()
                && d.stop_time > d.start_time
                && d.step_size.is_finite()
                && d.step_size > 0.0)
            {
                errors.push(
                    ValidationError::model(format!(
                        "DefaultExperiment needs finite startTime < stopTime and stepSize > \
                         0, got {d:?}"
                    ))
                    .ours(),
                );
            }
        }

        let units: HashSet<&str> = self.units.iter().map(|u| u.name.as_str()).collect();
        if units.len() != self.units.len() {
            errors.push(ValidationError::model(
                "unit names in UnitDefinitions are not unique".into(),
            ));
        }
        let mut enum_names = HashSet::new();
        for t in &self.simple_types {
            check_name(&mut errors, "type", &t.name);
            if !enum_names.insert(t.name.as_str()) {
                errors.push(ValidationError::model(format!(
                    "type {:?} is declared twice",
                    t.name
                )));
            }
        }
        for e in &self.enumerations {
            check_name(&mut errors, "enumeration type", &e.name);
            if !enum_names.insert(e.name.as_str()) {
                errors.push(ValidationError::model(format!(
                    "enumeration type {:?} is declared twice",
                    e.name
                )));
            }
            if e.items.is_empty() {
                errors.push(ValidationError::model(format!(
                    "enumeration type {:?} has no items",
                    e.name
                )));
            }
            let mut values = HashSet::new();
            let mut names = HashSet::new();
            for it in &e.items {
                if !values.insert(it.value) || !names.insert(it.name.as_str()) {
                    errors.push(ValidationError::model(format!(
                        "enumeration type {:?}: item {:?} = {} repeats a name or value",
                        e.name, it.name, it.value
                    )));
                }
            }
        }
        let mut categories = HashSet::new();
        for c in &self.log_categories {
            if !categories.insert(c.name.as_str()) {
                errors.push(ValidationError::model(format!(
                    "log category {:?} twice",
                    c.name
                )));
            }
        }

        let mut names: HashMap<&str, usize> = HashMap::new();
        let mut vrs: HashMap<u32, &str> = HashMap::new();
        let mut independents = 0;
        for v in &self.variables {
            check_name(&mut errors, "variable", &v.name);
            if names.insert(v.name.as_str(), 1).is_some() {
                err(&mut errors, v, "name is not unique".into());
            }
            // Aliases (two variables sharing a VR) are legal FMI but a footgun for the
            // export layer, which maps one VR to one Var: forbid them.
            if let Some(other) = vrs.insert(v.value_reference, &v.name) {
                errors.push(
                    ValidationError::variable(
                        &v.name,
                        format!(
                            "value reference {} is already used by \"{other}\"",
                            v.value_reference
                        ),
                    )
                    .ours(),
                );
            }
            if v.causality == Causality::Independent {
                independents += 1;
            }

            match allowed_initials(v.causality, v.variability) {
                None => err(
                    &mut errors,
                    v,
                    format!(
                        "causality=\"{}\" with variability=\"{}\" is not allowed (FMI 2.0 \
                         §2.2.7)",
                        v.causality, v.variability
                    ),
                ),
                Some(allowed) => match v.initial {
                    Some(i) if allowed.is_empty() => err(
                        &mut errors,
                        v,
                        format!(
                            "initial=\"{i}\" must be absent for causality=\"{}\"",
                            v.causality
                        ),
                    ),
                    Some(i) if !allowed.contains(&i) => err(
                        &mut errors,
                        v,
                        format!(
                            "initial=\"{i}\" is not allowed for causality=\"{}\" \
                             variability=\"{}\"; allowed: {}",
                            v.causality,
                            v.variability,
                            allowed
                                .iter()
                                .map(|a| a.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ),
                    _ => {}
                },
            }

            if !matches!(v.kind, VarKind::Real { .. }) && v.variability == Variability::Continuous {
                err(
                    &mut errors,
                    v,
                    format!(
                        "{} variables cannot be continuous: use variability=\"discrete\"",
                        v.kind.type_name()
                    ),
                );
            }

            // Start values (FMI 2.0 §2.2.7): required for initial exact/approx and for
            // inputs; forbidden for initial calculated and the independent variable.
            let initial = v.effective_initial();
            let needs_start = matches!(initial, Some(Initial::Exact | Initial::Approx))
                || v.causality == Causality::Input;
            let forbids_start =
                initial == Some(Initial::Calculated) || v.causality == Causality::Independent;
            if needs_start && !v.kind.has_start() {
                err(
                    &mut errors,
                    v,
                    format!(
                        "needs a start value (causality=\"{}\", initial={})",
                        v.causality,
                        initial.map_or("absent", Initial::as_str)
                    ),
                );
            }
            if forbids_start && v.kind.has_start() {
                err(
                    &mut errors,
                    v,
                    format!(
                        "must not have a start value (causality=\"{}\", initial={})",
                        v.causality,
                        initial.map_or("absent", Initial::as_str)
                    ),
                );
            }

            match &v.kind {
                VarKind::Real {
                    unit,
                    min,
                    max,
                    nominal,
                    start,
                    ..
                } => {
                    if let Some(u) = unit {
                        if !units.contains(u.as_str()) {
                            err(
                                &mut errors,
                                v,
                                format!("unit \"{u}\" is not declared in UnitDefinitions"),
                            );
                        }
                    }
                    for (what, x) in [
                        ("min", min),
                        ("max", max),
                        ("nominal", nominal),
                        ("start", start),
                    ] {
                        if let Some(x) = x {
                            if !x.is_finite() {
                                errors.push(
                                    ValidationError::variable(
                                        &v.name,
                                        format!("{what}={x} must be finite"),
                                    )
                                    .ours(),
                                );
                            }
                        }
                    }
                    check_range(&mut errors, v, *min, *max, *start);
                }
                VarKind::Integer {
                    min, max, start, ..
                } => {
                    check_range(&mut errors, v, *min, *max, *start);
                }
                VarKind::Enumeration {
                    type_name,
                    start,
                    min,
                    max,
                    ..
                } => {
                    check_range(&mut errors, v, *min, *max, *start);
                    match self.enumeration(type_name) {
                        None => err(
                            &mut errors,
                            v,
                            format!("declaredType \"{type_name}\" is not in TypeDefinitions"),
                        ),
                        Some(e) => {
                            if let Some(s) = start {
                                if !e.contains(*s) {
                                    err(
                                    &mut errors,
                                    v,
                                    format!("start={s} is not an item of enumeration \"{type_name}\""),
                                );
                                }
                            }
                        }
                    }
                }
                VarKind::Boolean { .. } | VarKind::String { .. } => {}
            }
            if let Some(t) = &v.declared_type {
                match self.simple_type(t) {
                    None => err(
                        &mut errors,
                        v,
                        format!("declaredType \"{t}\" is not in TypeDefinitions"),
                    ),
                    Some(s) if s.kind.type_name() != v.kind.type_name() => err(
                        &mut errors,
                        v,
                        format!(
                            "declaredType \"{t}\" is a {} type, the variable {}",
                            s.kind.type_name(),
                            v.kind.type_name()
                        ),
                    ),
                    Some(_) => {}
                }
            }
        }
        if independents > 1 {
            errors.push(ValidationError::model(format!(
                "{independents} variables have causality=\"independent\"; at most one may"
            )));
        }
        errors
    }
}

impl crate::ParsedModelDescription {
    /// The rules of FMI 2.0 the description breaks although it was read (an Integer left
    /// continuous, a start value where the initial is calculated, an illegal
    /// causality/variability pair), each with the line of its variable if it has one.
    /// Aliases and infinite bounds, which FMI 2.0 allows, are not among them.
    pub fn rule_breaks(&self) -> Vec<crate::ParseError> {
        let md = &self.description;
        md.validate()
            .into_iter()
            .filter(|e| e.fmi)
            .map(|e| crate::ParseError {
                line: e
                    .variable
                    .as_deref()
                    .and_then(|name| md.variables.iter().position(|v| v.name == name))
                    .and_then(|i| self.variable_lines.get(i).copied()),
                message: e.to_string(),
            })
            .collect()
    }
}

/// The interval `[min, max]` as text (`-inf`/`inf` for an absent bound) if `x` lies
/// outside it, `None` if inside: the range check of both [`ModelDescription::validate`]
/// (start values) and the export layer (values an importer sets).
pub fn outside_range<T: PartialOrd + fmt::Display + Copy>(
    x: T,
    min: Option<T>,
    max: Option<T>,
) -> Option<String> {
    (min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi)).then(|| {
        format!(
            "[{}, {}]",
            min.map_or("-inf".into(), |v| v.to_string()),
            max.map_or("inf".into(), |v| v.to_string())
        )
    })
}

fn check_range<T: PartialOrd + fmt::Display + Copy>(
    errors: &mut Vec<ValidationError>,
    v: &ScalarVariable,
    min: Option<T>,
    max: Option<T>,
    start: Option<T>,
) {
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            errors.push(ValidationError::variable(
                &v.name,
                format!("min={lo} > max={hi}"),
            ));
        }
    }
    if let Some(s) = start {
        if let Some(range) = outside_range(s, min, max) {
            errors.push(ValidationError::variable(
                &v.name,
                format!("start={s} is outside {range}"),
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture as model_description;

    fn errors_of(md: &ModelDescription) -> Vec<String> {
        md.validate().iter().map(|e| e.to_string()).collect()
    }

    fn with(f: impl FnOnce(&mut ModelDescription)) -> Vec<String> {
        let mut md = model_description();
        f(&mut md);
        errors_of(&md)
    }

    fn var_mut<'a>(md: &'a mut ModelDescription, name: &str) -> &'a mut ScalarVariable {
        md.variables.iter_mut().find(|s| s.name == name).unwrap()
    }

    fn assert_one(errors: Vec<String>, needle: &str) {
        assert_eq!(
            errors.len(),
            1,
            "expected exactly one error about {needle:?}, got {errors:#?}"
        );
        assert!(
            errors[0].contains(needle),
            "{:?} does not mention {needle:?}",
            errors[0]
        );
    }

    #[test]
    fn example_is_valid() {
        assert_eq!(errors_of(&model_description()), Vec::<String>::new());
    }

    #[test]
    fn every_legal_combination_from_the_spec_table_is_accepted() {
        use Causality as C;
        use Variability as V;
        let legal = [
            (C::Parameter, V::Fixed),
            (C::Parameter, V::Tunable),
            (C::CalculatedParameter, V::Fixed),
            (C::CalculatedParameter, V::Tunable),
            (C::Input, V::Discrete),
            (C::Input, V::Continuous),
            (C::Output, V::Constant),
            (C::Output, V::Discrete),
            (C::Output, V::Continuous),
            (C::Local, V::Constant),
            (C::Local, V::Fixed),
            (C::Local, V::Tunable),
            (C::Local, V::Discrete),
            (C::Local, V::Continuous),
            (C::Independent, V::Continuous),
        ];
        let all_c = [
            C::Parameter,
            C::CalculatedParameter,
            C::Input,
            C::Output,
            C::Local,
            C::Independent,
        ];
        let all_v = [
            V::Constant,
            V::Fixed,
            V::Tunable,
            V::Discrete,
            V::Continuous,
        ];
        for c in all_c {
            for v in all_v {
                assert_eq!(
                    allowed_initials(c, v).is_some(),
                    legal.contains(&(c, v)),
                    "{c} / {v}"
                );
            }
        }
    }

    #[test]
    fn illegal_causality_variability_is_named() {
        let e = with(|md| {
            let x = var_mut(md, "u");
            x.variability = Variability::Fixed; // input + fixed
        });
        assert_one(
            e,
            "variable \"u\": causality=\"input\" with variability=\"fixed\"",
        );
    }

    #[test]
    fn illegal_initial_is_named() {
        let e = with(|md| var_mut(md, "k").initial = Some(Initial::Calculated));
        // parameter + calculated is illegal, and calculated also forbids the start value.
        assert!(
            e.iter()
                .any(|m| m.contains("\"k\": initial=\"calculated\" is not allowed")),
            "{e:?}"
        );
        let e = with(|md| var_mut(md, "u").initial = Some(Initial::Exact));
        assert_one(e, "\"u\": initial=\"exact\" must be absent");
    }

    #[test]
    fn start_required_and_forbidden() {
        let e = with(|md| {
            if let VarKind::Real { start, .. } = &mut var_mut(md, "u").kind {
                *start = None
            }
        });
        assert_one(e, "\"u\": needs a start value");
        let e = with(|md| {
            if let VarKind::Real { start, .. } = &mut var_mut(md, "x").kind {
                *start = Some(1.0)
            }
        });
        assert_one(e, "\"x\": must not have a start value");
        let e = with(|md| {
            if let VarKind::Real { start, .. } = &mut var_mut(md, "time").kind {
                *start = Some(0.0)
            }
        });
        assert_one(e, "\"time\": must not have a start value");
    }

    #[test]
    fn duplicates_are_named() {
        let e = with(|md| var_mut(md, "x").name = "k".into());
        assert_one(e, "\"k\": name is not unique");
        let e = with(|md| var_mut(md, "x").value_reference = 1);
        assert_one(e, "value reference 1 is already used by \"k\"");
    }

    #[test]
    fn undeclared_unit_and_enum() {
        let e = with(|md| md.units.retain(|u| u.name != "1/s"));
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(
            e[0].contains("\"k\": unit \"1/s\" is not declared"),
            "{e:?}"
        );
        assert!(
            e[1].contains("\"u\": unit \"1/s\" is not declared"),
            "{e:?}"
        );
        let e = with(|md| md.enumerations.clear());
        assert_one(
            e,
            "\"method\": declaredType \"Method\" is not in TypeDefinitions",
        );
        let e = with(|md| {
            var_mut(md, "method").kind = VarKind::Enumeration {
                type_name: "Method".into(),
                start: Some(7),
                quantity: None,
                min: None,
                max: None,
            }
        });
        assert_one(e, "\"method\": start=7 is not an item");
    }

    #[test]
    fn ranges_and_types() {
        let e = with(|md| {
            var_mut(md, "k").kind = crate::real(0, "k")
                .unit("1/s")
                .range(Some(2.0), None)
                .start(1.0)
                .kind
        });
        assert_one(e, "\"k\": start=1 is outside [2, inf]");
        let e = with(|md| var_mut(md, "seed").variability = Variability::Continuous);
        assert!(
            e.iter()
                .any(|m| m.contains("\"seed\": Integer variables cannot be continuous")),
            "{e:?}"
        );
        let e = with(|md| {
            var_mut(md, "seed").kind = VarKind::Integer {
                min: Some(5),
                max: Some(1),
                start: Some(3),
                quantity: None,
            }
        });
        assert!(e.iter().any(|m| m.contains("min=5 > max=1")), "{e:?}");
        let e = with(|md| {
            var_mut(md, "k").kind = crate::real(0, "k")
                .range(None, Some(f64::INFINITY))
                .start(1.0)
                .kind
        });
        assert_one(e, "\"k\": max=inf must be finite");
    }

    #[test]
    fn model_level_checks() {
        let e = with(|md| md.model_identifier = "9 bad".into());
        assert_one(e, "modelIdentifier");
        let e = with(|md| {
            let mut t = var_mut(md, "time").clone();
            t.name = "time2".into();
            t.value_reference = 999;
            md.variables.push(t);
        });
        assert_one(e, "at most one may");
    }
}

//! `annotation(experiment(StartTime = 0, StopTime = 2e-3, Interval = 1e-6))`: the
//! simulated interval and the communication step (and `Tolerance`, the relative
//! tolerance the FMUs' own solvers get).

use super::ast::{AnnotationArg, Model};
use super::diagnostics::{suggest, Diagnostic, Diagnostics, Kind, Source};
use super::eval::Env;
use super::Experiment;
use std::sync::Arc;

const KEYS: [&str; 4] = ["StartTime", "StopTime", "Interval", "Tolerance"];

const EXAMPLE: &str = "annotation(experiment(StartTime = 0, StopTime = 2e-3, Interval = 1e-6));";

/// The experiment of `model`, or `None` after reporting what is wrong with it.
pub(crate) fn resolve(
    model: &Model,
    source: &Arc<Source>,
    env: &mut Env,
    diags: &mut Diagnostics,
) -> Option<Experiment> {
    let error = |span, message: String, hint: &str| {
        Diagnostic::error(Kind::BadExperiment, source, span, message).hint(hint)
    };
    let Some(exp) = model
        .annotation
        .iter()
        .find(|a| a.name.name == "experiment")
    else {
        diags.push(
            error(
                model.name.span.clone(),
                format!(
                    "the model `{}` has no experiment annotation",
                    model.name.name
                ),
                &format!("add `{EXAMPLE}` before `end`"),
            )
            .label("needs StopTime and Interval"),
        );
        return None;
    };
    let before = diags.len();
    let mut values = [None; 4];
    for arg in &exp.args {
        let Some(k) = KEYS.iter().position(|k| *k == arg.name.name) else {
            diags.push(
                error(
                    arg.name.span.clone(),
                    format!("`{}` is not an experiment setting", arg.name.name),
                    "the settings are StartTime, StopTime, Interval and Tolerance",
                )
                .label("unknown setting")
                .maybe_hint(suggest(&arg.name.name, KEYS)),
            );
            continue;
        };
        values[k] = number(arg, source, env, diags);
    }
    let [start, stop, interval, tolerance] = values;
    let start = start.unwrap_or(0.0);
    let misspelt = diags.len() > before;
    for (value, key) in [(stop, "StopTime"), (interval, "Interval")] {
        if value.is_none() && !misspelt && !exp.args.iter().any(|a| a.name.name == key) {
            diags.push(
                error(
                    exp.name.span.clone(),
                    format!("the experiment has no {key}"),
                    &format!("write it as in `{EXAMPLE}`"),
                )
                .label(format!("{key} missing")),
            );
        }
    }
    let (Some(stop), Some(interval)) = (stop, interval) else {
        return None;
    };
    let at = |key: &str| {
        exp.args
            .iter()
            .find(|a| a.name.name == key)
            .map_or(exp.span.clone(), |a| a.span.clone())
    };
    if interval <= 0.0 {
        diags.push(
            error(
                at("Interval"),
                format!("the Interval {interval} is not positive"),
                "the communication step must be > 0",
            )
            .label("not > 0"),
        );
    } else if stop <= start {
        diags.push(
            error(
                at("StopTime"),
                format!("the StopTime {stop} is not after the StartTime {start}"),
                "StopTime must be greater than StartTime",
            )
            .label("too early"),
        );
    } else {
        let steps = (stop - start) / interval;
        if (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
            diags.push(
                error(
                    at("Interval"),
                    format!("StopTime − StartTime = {} is not a whole number of Intervals ({steps} steps)", super::value::real(stop - start)),
                    "the master takes whole communication steps: choose StopTime = StartTime + n · Interval",
                )
                .label("does not divide the interval"),
            );
        }
    }
    if let Some(t) = tolerance.filter(|t| *t <= 0.0) {
        diags.push(
            error(
                at("Tolerance"),
                format!("the Tolerance {t} is not positive"),
                "a relative tolerance > 0, such as 1e-6",
            )
            .label("not > 0"),
        );
    }
    (diags.len() == before).then_some(Experiment {
        start_time: start,
        stop_time: stop,
        interval,
        tolerance,
    })
}

fn number(
    arg: &AnnotationArg,
    source: &Arc<Source>,
    env: &mut Env,
    diags: &mut Diagnostics,
) -> Option<f64> {
    let Some(expr) = &arg.value else {
        diags.push(
            Diagnostic::error(
                Kind::BadExperiment,
                source,
                arg.span.clone(),
                format!("`{}` has no value", arg.name.name),
            )
            .label("needs `= value`")
            .hint(format!("write it as in `{EXAMPLE}`")),
        );
        return None;
    };
    let v = env.eval(expr, source, diags)?;
    match v.number() {
        Some(x) => Some(x),
        None => {
            diags.push(
                Diagnostic::error(
                    Kind::WrongType,
                    source,
                    expr.span.clone(),
                    format!(
                        "`{}` needs a number, not {} {}",
                        arg.name.name,
                        super::value::article(v.type_name()),
                        v.type_name()
                    ),
                )
                .label("not a number")
                .hint("times are in seconds, as in `StopTime = 2e-3`"),
            );
            None
        }
    }
}

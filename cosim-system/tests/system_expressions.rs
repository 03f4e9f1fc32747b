//! Expressions of the system language evaluate as in Modelica.

use cosim_system::{load_str, Kind, MemoryCatalog, Value};
use std::path::Path;

/// The value of the parameter `x` declared as `ty` with `expr`, the others given.
fn value(ty: &str, expr: &str) -> Result<Value, (Kind, String)> {
    let text = format!(
        "model E \"expressions\"\n  parameter Integer n = 3;\n  parameter Real r = 0.5;\n  \
         parameter Boolean b = true;\n  parameter {ty} x = {expr} \"the one\" + \" tested\";\n  \
         annotation(experiment(StopTime = 1, Interval = 0.5));\nend E;\n"
    );
    let s = load_str("e.mo", &text, Path::new("."), &MemoryCatalog::new())
        .map_err(|d| (d.0[0].kind, d.0[0].message.to_string()))?;
    Ok(s.parameter("x").unwrap().clone())
}

#[test]
fn arithmetic_follows_modelica() {
    let real = |e| value("Real", e).unwrap();
    assert_eq!(real("-2^2"), Value::Real(-4.0));
    assert_eq!(real("2 * (-3)"), Value::Real(-6.0));
    assert_eq!(real("(2^3)^2"), Value::Real(64.0));
    assert_eq!(real("1 + 2 * 3 - 4 / 8"), Value::Real(6.5));
    assert_eq!(real("1.e3 + 2.5E-1 + 1."), Value::Real(1001.25));
    assert_eq!(real("n / 2 + r"), Value::Real(2.0));
    assert_eq!(value("Integer", "n * 4 - 1").unwrap(), Value::Integer(11));
    assert_eq!(value("Boolean", "false").unwrap(), Value::Boolean(false));
    assert_eq!(value("Boolean", "b").unwrap(), Value::Boolean(true));
}

#[test]
fn what_modelica_rejects_is_rejected() {
    for bad in ["2 * -3", "2^3^2", "(1 +)", "(1", ".5"] {
        assert_eq!(value("Real", bad).unwrap_err().0, Kind::Syntax, "{bad}");
    }
    assert_eq!(value("Integer", "n / 1").unwrap_err().0, Kind::WrongType);
    assert_eq!(value("Real", "b + 1").unwrap_err().0, Kind::WrongType);
    assert_eq!(
        value("Integer", "2147483647 + n").unwrap_err().0,
        Kind::BadValue
    );
    assert_eq!(value("Integer", "2147483648").unwrap_err().0, Kind::Syntax);
    assert_eq!(value("Real", "(-1)^0.5").unwrap_err().0, Kind::BadValue);
}

#[test]
fn parameters_may_be_used_before_they_are_declared() {
    let text = "model E\n  parameter Real a = b * 2;\n  parameter Real b = 1.5;\n  \
                annotation(experiment(StopTime = a, Interval = b));\nend E;\n";
    let s = load_str("e.mo", text, Path::new("."), &MemoryCatalog::new()).unwrap();
    assert_eq!(s.parameter("a"), Some(&Value::Real(3.0)));
    assert_eq!(
        (
            s.experiment.stop_time,
            s.experiment.interval,
            s.experiment.steps()
        ),
        (3.0, 1.5, 2)
    );
}

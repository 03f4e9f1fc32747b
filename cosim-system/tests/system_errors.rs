//! One test per diagnostic of the system language: each checks the kind, the message,
//! the location (file:line:column), the offending text and the hint.

use cosim_system::{
    load, load_str, Catalog, Diagnostic, Diagnostics, Kind, MemoryCatalog, Severity, System, Value,
};
use std::path::Path;

const BASE: &str = r#"model T "a closed loop"
  parameter Integer seed = 1 "the plant's seed";
  parameter Real n_exlo = 0.05;
  AtomCavity plant(motion = Motion.three_d, seed = seed, drive = n_exlo);
  FeedbackController controller(strategy = Strategy.wait_cycle);
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive); connect(plant.drive_reference_code, controller.plant_drive_reference);
  annotation(experiment(StartTime = 0, StopTime = 1e-3, Interval = 1e-6));
end T;
"#;

fn golden() -> MemoryCatalog {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/golden");
    MemoryCatalog::from_xml_files(&[
        dir.join("AtomCavity.xml"),
        dir.join("FeedbackController.xml"),
    ])
    .unwrap()
}

fn try_load(text: &str) -> Result<System, Diagnostics> {
    load_str("t.mo", text, Path::new("."), &golden())
}

/// `BASE` with `from` replaced by `to` (which must occur).
fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

/// The one error of `text`, which must be of `kind`.
fn error(text: &str, kind: Kind) -> Diagnostic {
    let diags = try_load(text).expect_err("the system must not load");
    let errors: Vec<&Diagnostic> = diags
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .collect();
    assert_eq!(errors.len(), 1, "{diags}");
    assert_eq!(errors[0].kind, kind, "{diags}");
    errors[0].clone()
}

/// `file:line:column` of the `nth` occurrence (from 0) of `needle` in `text`.
fn location_of(text: &str, needle: &str, nth: usize) -> String {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("{needle}"))
        .0;
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("t.mo:{line}:{column}")
}

/// The diagnostic points at the `nth` `offending` of `text`, its message contains
/// `message`, its hint `hint`, and the rendering shows all three.
fn check(d: &Diagnostic, text: &str, offending: &str, nth: usize, message: &str, hint: &str) {
    assert_eq!(
        d.location(),
        location_of(text, offending, nth),
        "{}",
        d.render(false)
    );
    assert_eq!(d.text(), offending, "{}", d.render(false));
    assert!(d.message.contains(message), "message: {}", d.message);
    let h = d.hint.as_deref().unwrap_or("");
    assert!(h.contains(hint), "hint: {h}");
    let shown = d.render(false);
    for part in [d.location().as_str(), message, hint, offending] {
        assert!(shown.contains(part), "`{part}` not in\n{shown}");
    }
}

/// `BASE` with `from` replaced by `to` fails with one error of `kind`, checked as
/// [`check`] does; returns the edited text.
fn case(
    from: &str,
    to: &str,
    kind: Kind,
    offending: &str,
    nth: usize,
    message: &str,
    hint: &str,
) -> String {
    let text = edit(from, to);
    check(&error(&text, kind), &text, offending, nth, message, hint);
    text
}

#[test]
fn the_base_system_loads() {
    let s = try_load(BASE).unwrap();
    assert!(s.warnings.is_empty(), "{}", s.warnings);
    assert_eq!(s.start_value("plant", "seed"), Some(&Value::Integer(1)));
    assert_eq!(s.experiment.steps(), 1000);
}

#[test]
fn syntax_missing_semicolon_points_at_the_end_of_its_line() {
    case(
        r#"seed = 1 "the plant's seed";"#,
        r#"seed = 1 "the plant's seed""#,
        Kind::Syntax,
        r#""the plant's seed""#,
        0,
        "expected `;`, found keyword `parameter`",
        "end every declaration",
    );
}

#[test]
fn syntax_missing_comma_in_connect() {
    case(
        "connect(plant.rho, ",
        "connect(plant.rho ",
        Kind::Syntax,
        "controller",
        2,
        "expected `,` in a connect equation, found `controller`",
        "subset of Modelica",
    );
}

#[test]
fn syntax_unclosed_parenthesis() {
    case(
        "n_exlo = 0.05;",
        "n_exlo = (0.05 * 2;",
        Kind::Syntax,
        ";",
        1,
        "expected `)` in a parameter declaration, found `;`",
        "subset of Modelica",
    );
}

#[test]
fn syntax_unterminated_comment_and_string() {
    case(
        "equation\n",
        "/* the equations\nequation\n",
        Kind::Syntax,
        "/*",
        0,
        "this comment is never closed",
        "close it with `*/`",
    );
    case(
        "plant.drive);",
        "plant.drive) \"the drive;",
        Kind::Syntax,
        "\"",
        4,
        "this string is never closed",
        "close it with",
    );
}

#[test]
fn syntax_number_without_exponent_digits() {
    case(
        "StopTime = 1e-3",
        "StopTime = 1e-",
        Kind::Syntax,
        "1e-",
        0,
        "a number's exponent has no digits",
        "`2e-3`",
    );
}

#[test]
fn syntax_misspelt_keyword() {
    case(
        "  parameter Real n_exlo",
        "  paramter Real n_exlo",
        Kind::Syntax,
        "n_exlo",
        0,
        "expected `;`",
        "did you mean the keyword `parameter`?",
    );
}

#[test]
fn syntax_reserved_word_as_an_enumeration_item_asks_for_quotes() {
    case(
        "Strategy.wait_cycle",
        "Strategy.constant",
        Kind::Syntax,
        "constant",
        0,
        "found keyword `constant`",
        "`Strategy.'constant'`",
    );
    let quoted = edit("Strategy.wait_cycle", "Strategy.'constant'");
    let s = try_load(&quoted).unwrap();
    assert_eq!(
        s.start_value("controller", "strategy"),
        Some(&Value::Enumeration {
            item: "constant".into(),
            value: 0
        })
    );
}

#[test]
fn syntax_construct_outside_the_subset() {
    case(
        "equation\n",
        "equation\n  zz := 1;\n",
        Kind::Syntax,
        "zz",
        0,
        "expected `connect(...)`, `annotation` or `end`, found `zz`",
        "subset of Modelica",
    );
    case(
        "equation\n",
        "  zz := 1;\nequation\n",
        Kind::Syntax,
        ":=",
        0,
        "expected the component's name in a component declaration, found `:=`",
        "not part of the system language",
    );
}

#[test]
fn end_name_must_match() {
    case(
        "end T;",
        "end U;",
        Kind::EndName,
        "U",
        0,
        "`end U;` closes `model T`",
        "write `end T;`",
    );
}

#[test]
fn unknown_type_suggests_a_known_one() {
    case(
        "AtomCavity plant",
        "AtomCaviti plant",
        Kind::UnknownType,
        "AtomCaviti",
        0,
        "no FMU for the type `AtomCaviti`",
        "did you mean `AtomCavity`?",
    );
}

#[test]
fn unknown_component_in_connect() {
    case(
        "connect(plant.rho,",
        "connect(plnt.rho,",
        Kind::UnknownComponent,
        "plnt",
        0,
        "unknown component `plnt`",
        "did you mean `plant`?",
    );
}

#[test]
fn unknown_variable_in_a_modification_and_in_a_connect() {
    case(
        "drive = n_exlo)",
        "drive = n_exlo, max_substeps = 3e-9)",
        Kind::UnknownVariable,
        "max_substeps",
        0,
        "AtomCavity has no variable `max_substeps`",
        "did you mean `max_substep`?",
    );
    case(
        "connect(plant.rho_dot,",
        "connect(plant.rho_dt,",
        Kind::UnknownVariable,
        "rho_dt",
        0,
        "AtomCavity has no variable `rho_dt`",
        "did you mean `rho_dot`?",
    );
}

#[test]
fn unknown_parameter_in_an_expression() {
    case(
        "seed = seed",
        "seed = sed",
        Kind::UnknownParameter,
        "sed",
        1,
        "unknown parameter `sed`",
        "did you mean `seed`?",
    );
    case(
        "seed = seed",
        "seed = plant",
        Kind::UnknownParameter,
        "plant",
        2,
        "`plant` is not a parameter of this system",
        "declare a `parameter`",
    );
}

#[test]
fn cyclic_parameters() {
    case(
        "  parameter Real n_exlo = 0.05;",
        "  parameter Real n_exlo = 0.05 * k;\n  parameter Real k = n_exlo / 2;",
        Kind::CyclicParameter,
        "n_exlo",
        1,
        "parameter `n_exlo` depends on itself: n_exlo → k → n_exlo",
        "does not depend on the others",
    );
}

#[test]
fn output_to_output_and_input_to_input() {
    case(
        "connect(plant.rho, controller.rho_true)",
        "connect(plant.rho, controller.drive)",
        Kind::OutputToOutput,
        "controller.drive",
        0,
        "both ends of this connection are outputs",
        "connect an output to an input",
    );
    case(
        "connect(controller.drive, plant.drive)",
        "connect(controller.transmission, plant.drive)",
        Kind::InputToInput,
        "plant.drive",
        0,
        "both ends of this connection are inputs",
        "feed each input from an output",
    );
}

#[test]
fn a_parameter_is_not_connectable() {
    case(
        "connect(plant.rho, controller.rho_true)",
        "connect(plant.seed, controller.rho_true)",
        Kind::NotConnectable,
        "plant.seed",
        0,
        "`plant.seed` is a parameter; only inputs and outputs can be connected",
        "modification",
    );
}

#[test]
fn an_input_connected_twice() {
    case(
        "equation\n",
        "equation\n  connect(plant.transmission_ideal, controller.transmission);\n",
        Kind::InputConnectedTwice,
        "controller.transmission",
        1,
        "the input `controller.transmission` is connected twice",
        "remove one",
    );
}

#[test]
fn type_mismatch_across_a_connection() {
    case(
        "connect(plant.transmission,",
        "connect(plant.escaped,",
        Kind::TypeMismatch,
        "controller.transmission",
        0,
        "joins a Boolean output to a Real input",
        "same type",
    );
}

#[test]
fn unit_mismatch_across_a_connection() {
    case(
        "connect(plant.rho_dot, controller.rho_dot_true)",
        "connect(plant.rho, controller.rho_dot_true)",
        Kind::UnitMismatch,
        "controller.rho_dot_true",
        0,
        "joins an output in m to an input in m/s",
        "converts no units",
    );
}

#[test]
fn an_unconnected_input_is_a_warning() {
    let text = edit("  connect(plant.rho_dot, controller.rho_dot_true);\n", "");
    let s = try_load(&text).expect("a warning does not stop the load");
    assert_eq!(s.warnings.len(), 1, "{}", s.warnings);
    let w = &s.warnings.0[0];
    assert_eq!(
        (w.kind, w.severity),
        (Kind::UnconnectedInput, Severity::Warning)
    );
    check(
        w,
        &text,
        "controller",
        0,
        "`controller`: 1 input unconnected, its start value used: rho_dot_true = 0",
        "connect it, or give it a value",
    );
    assert!(w.render(false).starts_with("Warning"));
    // Among the others, one line, and its explanation once.
    let shown = s.warnings.render(false);
    assert_eq!(shown.lines().count(), 2, "{shown}");
    assert!(
        shown.lines().nth(1).unwrap().starts_with("  help: "),
        "{shown}"
    );
    // Given a value, the input is meant to stay unconnected.
    let text = text.replace("wait_cycle)", "wait_cycle, rho_dot_true = 0)");
    assert!(try_load(&text).unwrap().warnings.is_empty());
}

#[test]
fn unconnected_inputs_are_one_line_per_component() {
    // Every connection gone: the controller's inputs fall back to their start values (the
    // plant's one input, its drive, is given a value).
    let text: String = BASE
        .lines()
        .filter(|l| !l.trim_start().starts_with("connect("))
        .map(|l| format!("{l}\n"))
        .collect();
    let s = try_load(&text).expect("warnings do not stop the load");
    let names: Vec<&str> = s.warnings.iter().map(|w| w.text()).collect();
    assert_eq!(names, ["controller"], "{}", s.warnings);
    let controller = &s.warnings.0[0].message;
    assert!(
        controller.starts_with("`controller`: ")
            && controller.contains(" inputs unconnected, start values used: "),
        "{controller}"
    );
    assert!(controller.contains("transmission = 0"), "{controller}");
    let shown = s.warnings.render(false);
    let lines: Vec<&str> = shown.lines().collect();
    assert_eq!(lines.len(), 2, "{shown}");
    assert!(
        lines[0].contains(": warning: `controller`: 4 inputs"),
        "{shown}"
    );
    assert!(
        lines[1].starts_with("  help: ") && lines[1].contains("--quiet"),
        "{shown}"
    );
}

#[test]
fn values_outside_min_max() {
    case(
        "drive = n_exlo",
        "drive = 25",
        Kind::OutOfRange,
        "25",
        0,
        "`plant.drive` = 25 is outside its range [0, 20]",
        "AtomCavity declares `drive` in [0, 20]",
    );
    case(
        "drive = n_exlo",
        "drive = n_exlo, table_intervals = 2 * seed - 2",
        Kind::OutOfRange,
        "2 * seed - 2",
        0,
        "`plant.table_intervals` = 0 is outside its range [8, 100000]",
        "[8, 100000]",
    );
}

#[test]
fn values_not_in_the_enumeration() {
    case(
        "Motion.three_d",
        "Motion.three_D",
        Kind::NotAnItem,
        "Motion.three_D",
        0,
        "`three_D` is not an item of the enumeration Motion of `plant.motion`",
        "did you mean `Motion.three_d`?",
    );
    case(
        "Strategy.wait_cycle",
        "Strategy.wait",
        Kind::NotAnItem,
        "Strategy.wait",
        0,
        "not an item",
        "Strategy.'constant'",
    );
}

#[test]
fn setting_an_output_or_a_calculated_parameter() {
    case(
        "drive = n_exlo)",
        "drive = n_exlo, rho = 1e-6)",
        Kind::NotSettable,
        "rho",
        0,
        "`plant.rho` is an output of AtomCavity; it cannot be set",
        "connect(...)",
    );
    case(
        "drive = n_exlo)",
        "drive = n_exlo, fock_states = 8)",
        Kind::NotSettable,
        "fock_states",
        0,
        "`plant.fock_states` is a calculated parameter",
        "only parameters and inputs",
    );
}

#[test]
fn modifications_of_the_wrong_type() {
    case(
        "seed = seed",
        "seed = 1.5",
        Kind::WrongType,
        "1.5",
        0,
        "a Real value (1.5) for the Integer variable `plant.seed`",
        "whole number",
    );
    case(
        "drive = n_exlo)",
        "drive = n_exlo, shot_noise = 1)",
        Kind::WrongType,
        "1",
        1,
        "an Integer value (1) for the Boolean variable `plant.shot_noise`",
        "Boolean value",
    );
    case(
        "Motion.three_d",
        "Strategy.naive",
        Kind::WrongType,
        "Strategy.naive",
        0,
        "for the Motion variable `plant.motion`",
        "Motion.three_d",
    );
    case(
        "Integer seed = 1 ",
        "Integer seed = 10 / 2 ",
        Kind::WrongType,
        "10 / 2",
        0,
        "a Real value (5) for the Integer parameter `seed`",
        "give `seed` an Integer value",
    );
}

#[test]
fn arithmetic_without_a_finite_value() {
    case(
        "n_exlo = 0.05",
        "n_exlo = 0.05 / (seed - 1)",
        Kind::BadValue,
        "0.05 / (seed - 1)",
        0,
        "no finite value",
        "32-bit",
    );
}

#[test]
fn names_declared_or_modified_twice() {
    let text = edit("FeedbackController controller", "FeedbackController plant");
    let diags = try_load(&text).unwrap_err();
    let d = diags
        .iter()
        .find(|d| d.kind == Kind::Duplicate)
        .expect("a duplicate");
    check(
        d,
        &text,
        "plant",
        2,
        "`plant` is declared twice",
        "its own name",
    );
    case(
        "seed = seed,",
        "seed = seed, seed = 2,",
        Kind::Duplicate,
        "seed",
        4,
        "`plant.seed` is modified twice",
        "keep one",
    );
}

#[test]
fn the_experiment_annotation() {
    case(
        "  annotation(experiment(StartTime = 0, StopTime = 1e-3, Interval = 1e-6));\n",
        "",
        Kind::BadExperiment,
        "T",
        0,
        "the model `T` has no experiment annotation",
        "add `annotation(experiment(",
    );
    let text = edit("Interval = 1e-6", "Intervall = 1e-6");
    let diags = try_load(&text).unwrap_err();
    let d = diags.iter().next().unwrap();
    check(
        d,
        &text,
        "Intervall",
        0,
        "`Intervall` is not an experiment setting",
        "did you mean `Interval`?",
    );
    case(
        "Interval = 1e-6",
        "Interval = 3e-4",
        Kind::BadExperiment,
        "Interval = 3e-4",
        0,
        "is not a whole number of Intervals",
        "StopTime = StartTime + n · Interval",
    );
    case(
        "StopTime = 1e-3",
        "StopTime = -1",
        Kind::BadExperiment,
        "StopTime = -1",
        0,
        "the StopTime -1 is not after the StartTime 0",
        "greater than StartTime",
    );
}

#[test]
fn set_overrides_a_component_variable_or_a_system_parameter() {
    let mut s = try_load(BASE).unwrap();
    s.set("plant.seed=7").unwrap();
    assert_eq!(s.start_value("plant", "seed"), Some(&Value::Integer(7)));
    s.set("n_exlo = 0.1").unwrap();
    assert_eq!(s.start_value("plant", "drive"), Some(&Value::Real(0.1)));
    assert_eq!(s.parameter("n_exlo"), Some(&Value::Real(0.1)));
    // Earlier overrides stay; a later one of the same name replaces it.
    s.set("controller.strategy = Strategy.naive").unwrap();
    s.set("plant.seed = seed + 1").unwrap();
    assert_eq!(s.start_value("plant", "seed"), Some(&Value::Integer(2)));
    assert_eq!(s.start_value("plant", "drive"), Some(&Value::Real(0.1)));
}

#[test]
fn set_errors_name_the_parameter_and_leave_the_system_unchanged() {
    let mut s = try_load(BASE).unwrap();
    let before = s.start_value("plant", "seed").cloned();
    let first = |e: Diagnostics| e.0.into_iter().next().unwrap();
    let d = first(s.set("plant.seed=-1").unwrap_err());
    assert_eq!(
        (d.kind, d.location(), d.text()),
        (Kind::OutOfRange, "--set:1:12".into(), "-1")
    );
    assert!(
        d.message
            .contains("`plant.seed` = -1 is outside its range [0, inf]"),
        "{}",
        d.message
    );
    let d = first(s.set("plant.sed=3").unwrap_err());
    assert_eq!(
        (d.kind, d.location()),
        (Kind::UnknownVariable, "--set:1:7".into())
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `seed`?"));
    let d = first(s.set("sed=3").unwrap_err());
    assert_eq!(
        (d.kind, d.location()),
        (Kind::UnknownParameter, "--set:1:1".into())
    );
    assert_eq!(d.hint.as_deref(), Some("did you mean `seed`?"));
    let d = first(s.set("plnt.seed=3").unwrap_err());
    assert_eq!(
        (d.kind, d.hint.as_deref()),
        (Kind::UnknownComponent, Some("did you mean `plant`?"))
    );
    let d = first(s.set("plant.rho=3").unwrap_err());
    assert_eq!(d.kind, Kind::NotSettable);
    let d = first(s.set("plant.seed=").unwrap_err());
    assert_eq!((d.kind, d.location()), (Kind::Syntax, "--set:1:12".into()));
    // A system parameter set out of range is reported where it is used.
    let d = first(s.set("seed=-3").unwrap_err());
    assert_eq!((d.kind, d.text()), (Kind::OutOfRange, "seed"));
    assert!(d.message.contains("`plant.seed` = -3"), "{}", d.message);
    assert_eq!(s.start_value("plant", "seed").cloned(), before);
}

#[test]
fn a_missing_file_is_reported() {
    let e = load(Path::new("no/such/system.mo"), &golden()).unwrap_err();
    let d = &e.0[0];
    assert_eq!(d.kind, Kind::Unreadable);
    assert!(d.message.contains("no/such/system.mo"), "{}", d.message);
}

#[test]
fn every_error_is_reported_not_just_the_first() {
    let text = edit("seed = seed", "seed = sed").replace("connect(plant.rho,", "connect(plnt.rho,");
    let diags = try_load(&text).unwrap_err();
    let kinds: Vec<Kind> = diags.iter().map(|d| d.kind).collect();
    assert_eq!(
        kinds,
        [Kind::UnknownParameter, Kind::UnknownComponent],
        "{diags}"
    );
}

/// The golden tables with their enumerations declared as Integer (`cargo xtask fmu
/// --integer-enums`).
fn integer_golden() -> MemoryCatalog {
    let mut catalog = MemoryCatalog::new();
    for name in ["AtomCavity", "FeedbackController"] {
        let mut entry = golden().find(name).unwrap();
        let md = entry.model.with_integer_enumerations();
        entry.guid = md.guid();
        entry.model = std::sync::Arc::new(md);
        catalog.insert(name, entry);
    }
    catalog
}

#[test]
fn an_enumeration_declared_as_integer_takes_its_literals() {
    let load = |text: &str| load_str("t.mo", text, Path::new("."), &integer_golden());
    let s = load(&edit("Motion.three_d", "Motion.two_d")).unwrap();
    assert!(s.warnings.is_empty(), "{}", s.warnings);
    // two_d is item 2 of Motion; the Integer variable gets the number.
    assert_eq!(s.start_value("plant", "motion"), Some(&Value::Integer(2)));
    assert_eq!(
        s.start_value("controller", "strategy"),
        golden()
            .find("FeedbackController")
            .unwrap()
            .model
            .enumeration("Strategy")
            .and_then(|e| e.items.iter().find(|i| i.name == "wait_cycle"))
            .map(|i| Value::Integer(i.value))
            .as_ref()
    );
    let plain = load(&edit("Motion.three_d", "3")).unwrap();
    assert_eq!(
        plain.start_value("plant", "motion"),
        Some(&Value::Integer(3))
    );

    let d = load(&edit("Motion.three_d", "Motion.four_d")).unwrap_err();
    assert_eq!(d.0[0].kind, Kind::NotAnItem, "{d}");
    assert!(d.0[0].message.contains("`four_d` is not an item"), "{d}");
    let d = load(&edit("Motion.three_d", "9")).unwrap_err();
    assert_eq!(d.0[0].kind, Kind::OutOfRange, "{d}");
}

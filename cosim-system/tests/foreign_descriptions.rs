//! Systems of FMUs described as other tools describe them: declared types that carry
//! the units, units with offsets, a modelName that is not an identifier, the tolerance
//! of an experiment. Loaded from their model descriptions alone (no binaries).

use cosim_system::{load, Kind, SearchPath, Severity, System};
use std::path::PathBuf;

/// A model description: a Real `SimpleType` per unit named in `types` (`(type, unit)`),
/// `variables` as `(name, causality, declaredType or "", own unit or "")`.
fn description(
    model_name: &str,
    identifier: &str,
    types: &[(&str, &str)],
    variables: &[(&str, &str, &str, &str)],
) -> String {
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" \
         modelName=\"{model_name}\" guid=\"{{{identifier}}}\" generationTool=\"a test\">\n  \
         <CoSimulation modelIdentifier=\"{identifier}\"/>\n  <UnitDefinitions>\n    \
         <Unit name=\"K\"><BaseUnit K=\"1\"/></Unit>\n    \
         <Unit name=\"degC\"><BaseUnit K=\"1\" offset=\"273.15\"/></Unit>\n    \
         <Unit name=\"Kelvin\"><BaseUnit K=\"1\"/></Unit>\n  </UnitDefinitions>\n"
    );
    if !types.is_empty() {
        x.push_str("  <TypeDefinitions>\n");
        for (name, unit) in types {
            x.push_str(&format!(
                "    <SimpleType name=\"{name}\"><Real quantity=\"ThermodynamicTemperature\" \
                 unit=\"{unit}\"/></SimpleType>\n"
            ));
        }
        x.push_str("  </TypeDefinitions>\n");
    }
    x.push_str("  <DefaultExperiment stopTime=\"1\" tolerance=\"1e-5\"/>\n  <ModelVariables>\n");
    let mut outputs = Vec::new();
    for (i, (name, causality, declared, unit)) in variables.iter().enumerate() {
        let mut attrs = String::new();
        if !declared.is_empty() {
            attrs.push_str(&format!(" declaredType=\"{declared}\""));
        }
        if !unit.is_empty() {
            attrs.push_str(&format!(" unit=\"{unit}\""));
        }
        if *causality == "input" {
            attrs.push_str(" start=\"300\"");
        } else {
            outputs.push(i + 1);
        }
        x.push_str(&format!(
            "    <ScalarVariable name=\"{name}\" valueReference=\"{i}\" \
             causality=\"{causality}\"><Real{attrs}/></ScalarVariable>\n"
        ));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    if !outputs.is_empty() {
        x.push_str("    <Outputs>\n");
        for i in outputs {
            x.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
        }
        x.push_str("    </Outputs>\n");
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// A folder with the unpacked FMUs `(folder name, description)` and the system `text`.
struct Folder(PathBuf);

impl Folder {
    fn new(case: &str, fmus: &[(&str, String)]) -> Folder {
        let dir =
            std::env::temp_dir().join(format!("composer-foreign-{}-{case}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for (name, xml) in fmus {
            std::fs::create_dir_all(dir.join(name)).unwrap();
            std::fs::write(dir.join(name).join("modelDescription.xml"), xml).unwrap();
        }
        Folder(dir)
    }
    fn load(&self, text: &str) -> Result<System, cosim_system::Diagnostics> {
        let path = self.0.join("S.mo");
        std::fs::write(&path, text).unwrap();
        load(&path, &SearchPath::new(vec![self.0.clone()]))
    }
}

impl Drop for Folder {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn sensor() -> String {
    description(
        "Thermal.Sensor",
        "Sensor",
        &[("Modelica.SIunits.Temperature", "K")],
        &[("T", "output", "Modelica.SIunits.Temperature", "")],
    )
}

fn system(sink_type: &str, input: &str) -> String {
    format!(
        "model S\n  Sensor s;\n  {sink_type} k;\nequation\n  connect(s.T, k.{input});\n  \
         annotation(experiment(StartTime = 0, StopTime = 1, Interval = 0.1, Tolerance = \
         1e-7));\nend S;\n"
    )
}

#[test]
fn units_that_come_from_declared_types_are_compared() {
    // The sink's inputs: a declared type in Kelvin under another name (the same base
    // unit), and an own unit in degrees Celsius (an offset: not the same).
    let sink = description(
        "Thermal Sink",
        "Sink",
        &[("Temp", "Kelvin")],
        &[("T_k", "input", "Temp", ""), ("T_c", "input", "", "degC")],
    );
    let f = Folder::new("units", &[("Sensor", sensor()), ("Sink", sink)]);
    let s = f
        .load(&system("Sink", "T_k"))
        .expect("K and Kelvin are one unit");
    assert_eq!(s.connections.len(), 1);
    let d = f.load(&system("Sink", "T_c")).expect_err("K is not degC");
    let e = d.iter().find(|d| d.severity == Severity::Error).unwrap();
    assert_eq!(e.kind, Kind::UnitMismatch, "{d}");
    assert!(
        e.message.contains("an output in K to an input in degC"),
        "{}",
        e.message
    );
}

#[test]
fn a_type_is_the_model_identifier_or_the_model_name() {
    let sink = description("Thermal Sink", "Sink", &[], &[("T_in", "input", "", "K")]);
    // Found as `Sink.fmu`/`Sink/` by its identifier; as its modelName by a scan.
    let f = Folder::new("names", &[("Sensor", sensor()), ("Sink", sink)]);
    for ty in ["Sink", "'Thermal Sink'"] {
        let s = f
            .load(&system(ty, "T_in"))
            .unwrap_or_else(|d| panic!("{ty}: {d}"));
        assert_eq!(s.components[1].model.model_identifier, "Sink", "{ty}");
    }
    // The sensor's modelName is dotted, which the language does not take unquoted as
    // one name; quoted it is its modelName.
    let text = system("Sink", "T_in").replace("Sensor s;", "'Thermal.Sensor' s;");
    f.load(&text).expect("the quoted modelName");
    // Neither name: refused with both names in the hint.
    let text = system("Sink", "T_in").replace("Sink k;", "Sinks k;");
    let d = f.load(&text).expect_err("no such type");
    assert_eq!(d.iter().next().unwrap().kind, Kind::UnknownType, "{d}");
}

#[test]
fn a_file_of_another_model_names_both_of_its_names() {
    let sink = description("Thermal Sink", "Sink", &[], &[("T_in", "input", "", "K")]);
    // The folder `Drain/` holds the model `Sink`.
    let f = Folder::new("other", &[("Sensor", sensor()), ("Drain", sink)]);
    let d = f.load(&system("Drain", "T_in")).expect_err("Drain is Sink");
    let e = d.iter().next().unwrap();
    assert_eq!(e.kind, Kind::BadFmu, "{d}");
    assert!(
        e.message
            .contains("is the model `Sink` (modelName \"Thermal Sink\"), not `Drain`"),
        "{}",
        e.message
    );
    let hint = e.hint.as_deref().unwrap();
    assert!(hint.contains("`Sink` (or `'Thermal Sink'`)"), "{hint}");
}

#[test]
fn the_experiment_keeps_its_tolerance() {
    let sink = description("Thermal Sink", "Sink", &[], &[("T_in", "input", "", "K")]);
    let f = Folder::new("tolerance", &[("Sensor", sensor()), ("Sink", sink)]);
    let s = f.load(&system("Sink", "T_in")).unwrap();
    assert_eq!(s.experiment.tolerance, Some(1e-7));
    let text = system("Sink", "T_in").replace(", Tolerance = 1e-7", "");
    assert_eq!(f.load(&text).unwrap().experiment.tolerance, None);
    let text = system("Sink", "T_in").replace("Tolerance = 1e-7", "Tolerance = -1");
    let d = f.load(&text).expect_err("a negative tolerance");
    assert!(
        d.iter()
            .any(|e| e.kind == Kind::BadExperiment && e.message.contains("Tolerance -1")),
        "{d}"
    );
    // The FMU's own tolerance stays in its description for the run to fall back on.
    let own = s.components[0].model.default_experiment.as_ref().unwrap();
    assert_eq!(own.tolerance, Some(1e-5));
}

#[test]
fn a_description_forbidden_by_fmi_is_refused_with_its_line() {
    let bad = sensor().replace(
        "declaredType=\"Modelica.SIunits.Temperature\"",
        "declaredType=\"Temperature\"",
    );
    let line = 1 + bad[..bad.find("<ScalarVariable name=\"T\"").unwrap()]
        .matches('\n')
        .count();
    let f = Folder::new("bad", &[("Sensor", bad)]);
    let text = "model S\n  Sensor s;\nequation\n  annotation(experiment(StartTime = 0, \
                StopTime = 1, Interval = 0.1));\nend S;\n";
    let d = f.load(text).expect_err("an undefined declared type");
    let e = d.iter().next().unwrap();
    assert_eq!(e.kind, Kind::BadFmu, "{d}");
    let want = format!(
        "modelDescription.xml line {line}: the variable \"T\" has declaredType=\"Temperature\""
    );
    assert!(e.message.contains(&want), "{}", e.message);
}

#[test]
fn a_readable_description_that_breaks_fmi_runs_with_a_warning() {
    // An Integer output left at the default variability (continuous), as some exporters
    // write it: FMI 2.0 forbids it, and the FMU still runs.
    let xml = sensor()
        .replace(
            "</ModelVariables>",
            "  <ScalarVariable name=\"n\" valueReference=\"9\" causality=\"output\"><Integer/></ScalarVariable>\n  </ModelVariables>",
        )
        .replace("<Unknown index=\"1\"/>", "<Unknown index=\"1\"/><Unknown index=\"2\"/>");
    let line = 1 + xml[..xml.find("<ScalarVariable name=\"n\"").unwrap()]
        .matches('\n')
        .count();
    let f = Folder::new("breaks", &[("Sensor", xml)]);
    let text = "model S\n  parameter Real a = 1;\n  Sensor s;\nequation\n  \
                annotation(experiment(StartTime = 0, StopTime = 1, Interval = 0.1));\nend S;\n";
    let s = f.load(text).expect("it loads");
    assert_eq!(s.warnings.len(), 1, "{}", s.warnings);
    let w = &s.warnings.0[0];
    assert_eq!(
        (w.kind, w.severity, w.text()),
        (Kind::BadFmu, Severity::Warning, "Sensor")
    );
    let want = format!(
        "breaks 1 rule of FMI 2.0, run as it is: modelDescription.xml line {line}: variable \
         \"n\": Integer variables cannot be continuous"
    );
    assert!(w.message.contains(&want), "{}", w.message);
    // Kept through a --set, which resolves the system again.
    let mut s = s;
    s.set("a = 2").expect("a system parameter");
    assert_eq!(s.parameter("a"), Some(&cosim_system::Value::Real(2.0)));
    assert_eq!(s.warnings.len(), 1, "{}", s.warnings);
}

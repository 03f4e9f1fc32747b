//! `composer run FILE.ssp`: an exported system runs bit for bit as its `.mo` file; a
//! hand-written SSD with a nested system, system- and component-level parameter
//! bindings (inline and from an `.ssv` file, with a prefix) runs the same physics as the
//! flat system; what the master cannot do (transformations, open inputs) is refused by
//! name, and malformed archives get errors, never a panic.
//!
//! Runs the packaged FMUs in `target/fmu/` (built by `test_fmus` if missing).

use cli_support::Outcome;
use std::io::Write;
use std::path::{Path, PathBuf};

fn composer(args: &[&str]) -> Outcome {
    Outcome::of(env!("CARGO_BIN_EXE_composer"), args)
}

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn fmu(name: &str) -> PathBuf {
    test_fmus::fmu(name)
}

fn ok(o: &Outcome) {
    assert_eq!(o.code, 0, "stdout: {}\nstderr: {}", o.stdout, o.stderr);
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn an_exported_system_runs_bit_for_bit_as_its_mo_file() {
    let tmp = tempfile::tempdir().unwrap();
    for (example, extra) in [
        ("WaitCycle3D", vec!["--set", "seed=8"]),
        ("WaitCycle2D", vec!["--stop-time", "1.5e-3"]),
        ("FrozenAtom", vec![]),
        ("PlantOnly", vec![]),
    ] {
        let mo = root().join(format!("examples/{example}.mo"));
        let ssp = tmp.path().join(format!("{example}.ssp"));
        ok(&composer(&["export-ssp", path(&mo), "-o", path(&ssp)]));
        let (a, b) = (tmp.path().join("mo.csv"), tmp.path().join("ssp.csv"));
        let mut args = vec!["run", path(&mo), "--out", path(&a)];
        args.extend(&extra);
        ok(&composer(&args));
        // The system's own parameters (seed) are the components' start values in the
        // SSP: the plant's seed is set on the component.
        let extra: Vec<&str> = extra
            .iter()
            .map(|x| if *x == "seed=8" { "plant.seed=8" } else { x })
            .collect();
        let mut args = vec!["run", path(&ssp), "--out", path(&b)];
        args.extend(&extra);
        ok(&composer(&args));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{example}: the .ssp's CSV differs from the .mo's"
        );
    }
}

/// An SSP archive with `ssd` as its SystemStructure.ssd, `extra` files, and the two FMUs.
fn archive(dir: &Path, name: &str, ssd: &str, extra: &[(&str, &str)]) -> PathBuf {
    let out = dir.join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&out).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    zip.start_file("SystemStructure.ssd", opts).unwrap();
    zip.write_all(ssd.as_bytes()).unwrap();
    for (n, text) in extra {
        zip.start_file(*n, opts).unwrap();
        zip.write_all(text.as_bytes()).unwrap();
    }
    for f in ["AtomCavity", "FeedbackController"] {
        zip.start_file(format!("resources/{f}.fmu"), opts).unwrap();
        zip.write_all(&std::fs::read(fmu(f)).unwrap()).unwrap();
    }
    zip.finish().unwrap();
    out
}

const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  version="1.0" name="Nested">"#;

/// The closed loop of FrozenAtom.mo with the controller inside a nested system `sensing`
/// whose connectors relay the signals; the plant's parameters bound on the root system
/// (names component.variable), the controller's from an .ssv file with a prefix.
fn nested_ssd(connection_extra: &str) -> String {
    format!(
        r#"{HEAD}
  <ssd:System name="Nested">
    <ssd:Elements>
      <ssd:Component name="plant" source="resources/AtomCavity.fmu">
        <ssd:Connectors>
          <ssd:Connector name="drive" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="transmission" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="rho" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="rho_dot" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:System name="sensing">
        <ssd:Connectors>
          <ssd:Connector name="t_in" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="rho_in" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="rho_dot_in" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="drive_out" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="controller" source="resources/FeedbackController.fmu">
            <ssd:ParameterBindings>
              <ssd:ParameterBinding source="resources/controller.ssv" prefix="ctl."/>
            </ssd:ParameterBindings>
          </ssd:Component>
        </ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="t_in" endElement="controller" endConnector="transmission"/>
          <ssd:Connection startConnector="rho_in" endElement="controller" endConnector="rho_true"/>
          <ssd:Connection startConnector="rho_dot_in" endElement="controller" endConnector="rho_dot_true"/>
          <ssd:Connection startElement="controller" startConnector="drive" endConnector="drive_out"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="plant">
            <ssv:Parameters>
              <ssv:Parameter name="plant.motion"><ssv:Enumeration value="frozen"/></ssv:Parameter>
              <ssv:Parameter name="plant.drop"><ssv:Boolean value="false"/></ssv:Parameter>
              <ssv:Parameter name="plant.x0"><ssv:Real value="0"/></ssv:Parameter>
              <ssv:Parameter name="plant.y0"><ssv:Real value="5e-6"/></ssv:Parameter>
              <ssv:Parameter name="plant.z0"><ssv:Real value="0"/></ssv:Parameter>
              <ssv:Parameter name="plant.drive"><ssv:Real value="0.05"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Connections>
      <ssd:Connection startElement="plant" startConnector="transmission" endElement="sensing" endConnector="t_in"/>
      <ssd:Connection startElement="plant" startConnector="rho" endElement="sensing" endConnector="rho_in"/>
      <ssd:Connection startElement="plant" startConnector="rho_dot" endElement="sensing" endConnector="rho_dot_in"/>
      <ssd:Connection startElement="sensing" startConnector="drive_out" endElement="plant" endConnector="drive">{connection_extra}</ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1e-3">
    <ssd:Annotations>
      <ssc:Annotation type="composer.experiment"><Experiment stepSize="1e-6"/></ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#
    )
}

const CONTROLLER_SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  version="1.0" name="controller">
  <ssv:Parameters>
    <ssv:Parameter name="ctl.strategy"><ssv:Enumeration value="constant"/></ssv:Parameter>
    <ssv:Parameter name="ctl.constant_level"><ssv:Enumeration value="hi"/></ssv:Parameter>
    <ssv:Parameter name="ctl.n_exlo"><ssv:Real value="0.05"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"#;

/// The CSV's columns by name.
fn columns(p: &Path) -> std::collections::BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: std::collections::BTreeMap<String, Vec<String>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for line in lines {
        for (h, v) in header.iter().zip(line.split(',')) {
            cols.get_mut(h).unwrap().push(v.to_string());
        }
    }
    cols
}

#[test]
fn a_nested_hand_written_ssd_runs_as_the_flat_system() {
    let tmp = tempfile::tempdir().unwrap();
    let ssp = archive(
        tmp.path(),
        "nested.ssp",
        &nested_ssd(""),
        &[("resources/controller.ssv", CONTROLLER_SSV)],
    );
    let o = composer(&["list", path(&ssp)]);
    ok(&o);
    assert!(o.stdout.contains("sensing_controller"), "{}", o.stdout);
    let (a, b) = (tmp.path().join("mo.csv"), tmp.path().join("ssp.csv"));
    ok(&composer(&[
        "run",
        path(&root().join("examples/FrozenAtom.mo")),
        "--out",
        path(&a),
    ]));
    ok(&composer(&["run", path(&ssp), "--out", path(&b)]));
    let (flat, nested) = (columns(&a), columns(&b));
    assert_eq!(flat["time"], nested["time"]);
    let mut compared = 0;
    for (name, values) in &flat {
        let renamed = name.replacen("controller.", "sensing_controller.", 1);
        if let Some(v) = nested.get(&renamed) {
            assert_eq!(values, v, "{name}");
            compared += 1;
        }
    }
    assert!(compared > 20, "only {compared} columns in common");
}

#[test]
fn what_the_master_cannot_do_is_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, ssd: &str, extra: &[(&str, &str)]| {
        let ssp = archive(tmp.path(), name, ssd, extra);
        composer(&["run", path(&ssp), "--out", path(&tmp.path().join("x.csv"))])
    };
    let refused = |o: Outcome, what: &str| {
        assert_ne!(o.code, 0, "{}", o.stdout);
        assert!(o.stderr.contains(what), "wanted `{what}` in: {}", o.stderr);
        assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    };
    let ssv = [("resources/controller.ssv", CONTROLLER_SSV)];
    refused(
        run(
            "lt.ssp",
            &nested_ssd(r#"<ssc:LinearTransformation factor="2" offset="0"/>"#),
            &ssv,
        ),
        "has a LinearTransformation: the composer's master couples values unchanged",
    );
    refused(
        run("nossv.ssp", &nested_ssd(""), &[]),
        "resources/controller.ssv: not in the archive",
    );
    let bad_prefix = CONTROLLER_SSV.replace("ctl.strategy", "other.strategy");
    refused(
        run(
            "prefix.ssp",
            &nested_ssd(""),
            &[("resources/controller.ssv", &bad_prefix)],
        ),
        "does not start with the binding's prefix `ctl.`",
    );
    let open_input = nested_ssd("").replace(
        r#"<ssd:Connection startElement="plant" startConnector="transmission" endElement="sensing" endConnector="t_in"/>"#,
        r#"<ssd:Connection startConnector="outside" endElement="sensing" endConnector="t_in"/>"#,
    );
    refused(
        run("open.ssp", &open_input, &ssv),
        "the root system's input outside",
    );
    let doctype = nested_ssd("").replacen(
        "<ssd:SystemStructureDescription",
        "<!DOCTYPE x [<!ENTITY a \"aaaa\">]><ssd:SystemStructureDescription",
        1,
    );
    refused(run("doctype.ssp", &doctype, &ssv), "DOCTYPE");
    let signal = nested_ssd("").replacen(
        "<ssd:Elements>",
        r#"<ssd:Elements><ssd:SignalDictionaryReference name="d" dictionary="x"/>"#,
        1,
    );
    refused(
        run("signal.ssp", &signal, &ssv),
        "SignalDictionaryReference `d`",
    );
    refused(
        run(
            "bad.ssp",
            &nested_ssd("").replace("value=\"5e-6\"", "value=\"five\""),
            &ssv,
        ),
        "`five` is not a finite Real",
    );
    let truncated = nested_ssd("");
    refused(
        run("trunc.ssp", &truncated[..truncated.len() / 2], &ssv),
        "SystemStructure.ssd",
    );
    // Not an SSP: an FMU given as one, and a file that is no zip at all.
    let fake = tmp.path().join("fake.ssp");
    std::fs::copy(fmu("AtomCavity"), &fake).unwrap();
    refused(
        composer(&["run", path(&fake), "--out", path(&tmp.path().join("y.csv"))]),
        "no SystemStructure.ssd at its root",
    );
    std::fs::write(&fake, "not a zip").unwrap();
    let o = composer(&["check", path(&fake)]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("fake.ssp"), "{}", o.stderr);
}

#[test]
fn without_a_step_the_modelica_default_is_used_and_said() {
    let tmp = tempfile::tempdir().unwrap();
    let ssd = format!(
        r#"{HEAD}
  <ssd:System name="Plant">
    <ssd:Elements>
      <ssd:Component name="plant" source="resources/AtomCavity.fmu"/>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="5e-4"/>
</ssd:SystemStructureDescription>
"#
    );
    let ssp = archive(tmp.path(), "plant.ssp", &ssd, &[]);
    let out = tmp.path().join("p.csv");
    let o = composer(&["run", path(&ssp), "--out", path(&out)]);
    ok(&o);
    assert!(
        o.stderr.contains("gives no communication step"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("= 1 µs"), "{}", o.stderr);
    // The drop ends when the atom escapes; the rows are 1 µs apart.
    let text = std::fs::read_to_string(&out).unwrap();
    let times: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        times.len() > 10 && times.len() <= 501,
        "{} rows",
        times.len()
    );
    assert_eq!(times[1], 1e-6);
}

//! Every shipped system in `examples/` resolves against the golden model descriptions
//! with no error and no warning, and says what its data set needs.

use cosim_system::{load, MemoryCatalog, System, Value};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn golden() -> MemoryCatalog {
    let dir = root().join("modelDescription").join("golden");
    MemoryCatalog::from_xml_files(&[
        dir.join("AtomCavity.xml"),
        dir.join("FeedbackController.xml"),
    ])
    .expect("the golden model descriptions read")
}

fn example(name: &str) -> System {
    let path = root().join("examples").join(format!("{name}.mo"));
    load(&path, &golden()).unwrap_or_else(|d| panic!("{name}:\n{d}"))
}

fn item(s: &System, component: &str, var: &str) -> String {
    match s.start_value(component, var) {
        Some(Value::Enumeration { item, .. }) => item.clone(),
        other => panic!("{component}.{var}: {other:?}"),
    }
}

fn real(s: &System, component: &str, var: &str) -> f64 {
    match s.start_value(component, var) {
        Some(Value::Real(x)) => *x,
        other => panic!("{component}.{var}: {other:?}"),
    }
}

#[test]
fn every_example_resolves_without_error_or_warning() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mo"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 14, "{names:?}");
    for path in &names {
        let s = load(path, &golden()).unwrap_or_else(|d| panic!("{}:\n{d}", path.display()));
        assert!(s.warnings.is_empty(), "{}:\n{}", path.display(), s.warnings);
        assert_eq!(
            path.file_stem().unwrap().to_str().unwrap(),
            s.name,
            "a file is named after its model"
        );
        assert_eq!(s.experiment.interval, 1e-6);
    }
}

#[test]
fn closed_loops_step_the_plant_first_and_feed_every_controller_input() {
    for name in [
        "WaitCycle3D",
        "OpenLoop45us3D",
        "OpenLoop35us3D",
        "PerfectSensing3D",
        "Naive3D",
        "WaitCycle2D",
        "ConstantExhi2D",
        "ConstantHi2D",
        "OpenLoop40us2D",
        "ModelBased2D",
        "ModelBased3D",
        "FrozenAtom",
    ] {
        let s = example(name);
        let order: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(order, ["plant", "controller"], "{name}");
        let pairs: Vec<(String, String)> = s
            .connections
            .iter()
            .map(|c| {
                let end = |e: &cosim_system::Endpoint| {
                    format!("{}.{}", s.components[e.component].name, e.variable)
                };
                (end(&c.from), end(&c.to))
            })
            .collect();
        let expect = [
            ("plant.transmission", "controller.transmission"),
            ("plant.rho", "controller.rho_true"),
            ("plant.rho_dot", "controller.rho_dot_true"),
            ("controller.drive", "plant.drive"),
            (
                "plant.drive_reference_code",
                "controller.plant_drive_reference",
            ),
        ];
        let expect: Vec<(String, String)> = expect
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        assert_eq!(pairs, expect, "{name}");
    }
}

#[test]
fn each_data_set_sets_its_protocol() {
    // (file, motion, strategy, stop time [s])
    let sets = [
        ("WaitCycle3D", "three_d", "wait_cycle", 5e-3),
        ("OpenLoop45us3D", "three_d", "open_loop", 5e-3),
        ("OpenLoop35us3D", "three_d", "open_loop", 5e-3),
        ("PerfectSensing3D", "three_d", "perfect_sensing", 5e-3),
        ("Naive3D", "three_d", "naive", 5e-3),
        ("WaitCycle2D", "two_d", "wait_cycle", 30e-3),
        ("ConstantExhi2D", "two_d", "constant", 30e-3),
        ("ConstantHi2D", "two_d", "constant", 30e-3),
        ("OpenLoop40us2D", "two_d", "open_loop", 30e-3),
        ("ModelBased2D", "two_d", "model_based", 30e-3),
        ("ModelBased3D", "three_d", "model_based", 5e-3),
    ];
    for (name, motion, strategy, stop) in sets {
        let s = example(name);
        assert_eq!(item(&s, "plant", "motion"), motion, "{name}");
        assert_eq!(item(&s, "controller", "strategy"), strategy, "{name}");
        assert_eq!(s.experiment.stop_time, stop, "{name}");
        let (high, low) = if motion == "two_d" {
            ("exhi", "hi")
        } else {
            ("hi", "lo")
        };
        if strategy != "constant" {
            assert_eq!(
                (
                    item(&s, "controller", "level_high"),
                    item(&s, "controller", "level_low")
                ),
                (high.into(), low.into()),
                "{name}"
            );
        }
        let max_substep = s.start_value("plant", "max_substep");
        assert_eq!(
            max_substep,
            (motion == "two_d").then_some(&Value::Real(
                cavity_qed::plant::parameters::TWO_D_MAX_SUBSTEP
            )),
            "{name}"
        );
        assert_eq!(
            real(&s, "plant", "drive"),
            real(&s, "controller", "n_exlo"),
            "{name}"
        );
        // The paper's data sets read its levels at the probe frequency, with the
        // calibration the reproduction uses for that reading.
        let c = paper_study::reproduce::plan::Reading::Probe.calibration();
        for who in ["plant", "controller"] {
            assert_eq!(item(&s, who, "drive_reference"), "probe", "{name} {who}");
        }
        assert_eq!(
            real(&s, "controller", "trigger_threshold"),
            c.trigger_threshold,
            "{name}"
        );
        assert_eq!(
            real(&s, "plant", "drop_aperture"),
            c.drop_aperture,
            "{name}"
        );
    }
    let period = |name| real(&example(name), "controller", "open_loop_period");
    assert_eq!(
        [
            period("OpenLoop45us3D"),
            period("OpenLoop35us3D"),
            period("OpenLoop40us2D")
        ],
        [45e-6, 35e-6, 40e-6]
    );
    assert_eq!(
        item(&example("ConstantExhi2D"), "controller", "constant_level"),
        "exhi"
    );
    assert_eq!(
        item(&example("ConstantHi2D"), "controller", "constant_level"),
        "hi"
    );
    let plant = example("PlantOnly");
    assert_eq!(plant.components.len(), 1);
    assert!(plant.connections.is_empty());
    let frozen = example("FrozenAtom");
    assert_eq!(item(&frozen, "plant", "motion"), "frozen");
    assert_eq!(
        frozen.start_value("plant", "drop"),
        Some(&Value::Boolean(false))
    );
    assert_eq!(real(&frozen, "plant", "y0"), 5e-6);
}

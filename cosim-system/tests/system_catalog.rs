//! How types find their FMUs on disk: the search path's order, a checkout's
//! `target/fmu/`, unpacked FMUs, a component's own `__Composer(fmu = ...)`, and FMUs
//! that cannot be used.

use cosim_system::catalog::standard_dirs;
use cosim_system::{load, Kind, SearchPath};
use std::ffi::OsStr;
use std::io::Write;
use std::path::{Path, PathBuf};

fn golden(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../modelDescription/golden/{name}.xml"));
    std::fs::read_to_string(path).unwrap()
}

/// A fresh folder for one test, removed when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(test: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("composer-catalog-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir.canonicalize().unwrap())
}

/// Writes a zip archive at `path` with the given entries.
fn write_zip(path: &Path, entries: &[(&str, &str)]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, text) in entries {
        zip.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(text.as_bytes()).unwrap();
    }
    zip.finish().unwrap();
}

fn fmu(path: &Path, model: &str) {
    write_zip(path, &[("modelDescription.xml", &golden(model))]);
}

const SYSTEM: &str = r#"model S "plant and controller"
  AtomCavity plant(seed = 3);
  FeedbackController controller;
equation
  connect(plant.transmission, controller.transmission);
  connect(plant.rho, controller.rho_true);
  connect(plant.rho_dot, controller.rho_dot_true);
  connect(controller.drive, plant.drive);
  annotation(experiment(StopTime = 1e-4, Interval = 1e-6));
end S;
"#;

/// A checkout with its FMUs in `target/fmu/` and the system in `examples/`.
fn checkout(test: &str) -> (Scratch, PathBuf) {
    let dir = scratch(test);
    let root = dir.0.clone();
    fmu(&root.join("target/fmu/AtomCavity.fmu"), "AtomCavity");
    fmu(
        &root.join("target/fmu/FeedbackController.fmu"),
        "FeedbackController",
    );
    let system = root.join("examples/S.mo");
    std::fs::create_dir_all(system.parent().unwrap()).unwrap();
    std::fs::write(&system, SYSTEM).unwrap();
    (dir, system)
}

#[test]
fn the_search_order() {
    let system = Path::new("/a/b/s.mo");
    let dirs = standard_dirs(
        system,
        &[PathBuf::from("/cli")],
        Some(OsStr::new("/env1:/env2")),
    );
    let expect: Vec<PathBuf> = [
        "/cli",
        "/env1",
        "/env2",
        "/a/b",
        "/a/b/target/fmu",
        "/a/target/fmu",
        "/target/fmu",
    ]
    .iter()
    .map(PathBuf::from)
    .collect();
    assert_eq!(dirs, expect);
}

#[test]
fn a_checkouts_target_fmu_is_found() {
    let (dir, system) = checkout("target");
    let root = &dir.0;
    let catalog = SearchPath::new(standard_dirs(&system, &[], None));
    let s = load(&system, &catalog).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(s.components[0].fmu, root.join("target/fmu/AtomCavity.fmu"));
    assert_eq!(
        s.components[1].fmu,
        root.join("target/fmu/FeedbackController.fmu")
    );
    assert!(s.components[0].guid.starts_with('{'));
    assert_eq!(s.experiment.start_time, 0.0);
}

#[test]
fn an_earlier_folder_wins_and_unpacked_fmus_count() {
    let (dir, system) = checkout("order");
    let root = &dir.0;
    let unpacked = root.join("mine/AtomCavity");
    std::fs::create_dir_all(&unpacked).unwrap();
    std::fs::write(unpacked.join("modelDescription.xml"), golden("AtomCavity")).unwrap();
    let catalog = SearchPath::new(standard_dirs(&system, &[root.join("mine")], None));
    let s = load(&system, &catalog).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(s.components[0].fmu, unpacked);
    assert_eq!(
        s.components[1].fmu,
        root.join("target/fmu/FeedbackController.fmu")
    );
}

#[test]
fn a_component_can_name_its_fmu() {
    let (dir, system) = checkout("annotation");
    let root = &dir.0;
    fmu(&root.join("examples/lib/Plant.fmu"), "AtomCavity");
    let text = SYSTEM.replace(
        "AtomCavity plant(seed = 3);",
        "AtomCavity plant(seed = 3) annotation(__Composer(fmu = \"lib/Plant.fmu\"));",
    );
    std::fs::write(&system, text).unwrap();
    let catalog = SearchPath::new(standard_dirs(&system, &[], None));
    let s = load(&system, &catalog).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(s.components[0].fmu, root.join("examples/lib/Plant.fmu"));
}

#[test]
fn a_missing_fmu_says_where_it_looked() {
    let (dir, system) = checkout("missing");
    let root = &dir.0;
    std::fs::remove_file(root.join("target/fmu/FeedbackController.fmu")).unwrap();
    let catalog = SearchPath::new(standard_dirs(&system, &[], None));
    let d = &load(&system, &catalog).unwrap_err().0[0];
    assert_eq!(
        (d.kind, d.text()),
        (Kind::UnknownType, "FeedbackController")
    );
    assert!(d.location().ends_with("S.mo:3:3"), "{}", d.location());
    let hint = d.hint.as_deref().unwrap();
    assert!(
        hint.contains("cargo xtask fmu")
            && hint.contains(&root.join("target/fmu").display().to_string()),
        "{hint}"
    );
}

/// Turns a good FMU file into a bad one.
type Spoil = fn(&Path);

#[test]
fn unusable_fmus_are_errors_at_their_type() {
    let (dir, system) = checkout("bad");
    let root = &dir.0;
    let cases: [(&str, Spoil, &str); 3] = [
        (
            "not a zip",
            |p| std::fs::write(p, "plain text").unwrap(),
            "not a zip archive",
        ),
        (
            "empty zip",
            |p| write_zip(p, &[("other.txt", "x")]),
            "no modelDescription.xml",
        ),
        (
            "another model",
            |p| fmu(p, "FeedbackController"),
            "is the model `FeedbackController`, not `AtomCavity`",
        ),
    ];
    for (case, make, message) in cases {
        let path = root.join("target/fmu/AtomCavity.fmu");
        std::fs::remove_file(&path).unwrap();
        make(&path);
        let catalog = SearchPath::new(standard_dirs(&system, &[], None));
        let d = &load(&system, &catalog).unwrap_err().0[0];
        assert_eq!((d.kind, d.text()), (Kind::BadFmu, "AtomCavity"), "{case}");
        assert!(d.message.contains(message), "{case}: {}", d.message);
        assert!(
            d.location().ends_with("S.mo:2:3"),
            "{case}: {}",
            d.location()
        );
    }
}

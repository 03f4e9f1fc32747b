//! `fmi2-import` end to end on a real archive: the example FMU packaged as `cargo xtask
//! fmu` packages it, opened, shared by instances on several threads, and cleaned up.

use fmi2_import::{find_cdylib, Fmu, Status};
use std::io::Write;
use std::path::{Path, PathBuf};

/// `dir/Fmi2Example.fmu`: modelDescription.xml and binaries/linux64/Fmi2Example.so.
fn package(dir: &Path) -> PathBuf {
    let md = fmi2_export::model_description::<fmi2_example::Example>();
    let binary = std::fs::read(find_cdylib("fmi2_example_fmu").unwrap()).unwrap();
    let path = dir.join("Fmi2Example.fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    zip.start_file("modelDescription.xml", opts).unwrap();
    zip.write_all(md.to_xml().as_bytes()).unwrap();
    zip.start_file(format!("binaries/linux64/{}.so", md.model_identifier), opts)
        .unwrap();
    zip.write_all(&binary).unwrap();
    zip.finish().unwrap();
    path
}

#[test]
fn an_archive_is_extracted_once_and_shared_by_instances_on_many_threads() {
    let dir = tempfile::tempdir().unwrap();
    let path = package(dir.path());
    let fmu = Fmu::open(&path).unwrap();
    assert_eq!(
        fmu.guid(),
        fmi2_export::model_description::<fmi2_example::Example>().guid()
    );
    assert_eq!(fmu.version(), "2.0");
    let folder = fmu.archive().unwrap().dir().to_path_buf();
    assert!(folder.join("binaries/linux64/Fmi2Example.so").is_file());
    let uri = fmu.resource_uri().unwrap();
    assert!(
        uri.starts_with("file:///") && uri.ends_with("/resources/"),
        "{uri}"
    );

    // Opened again while alive: the same extraction and library.
    let again = Fmu::open(&path).unwrap();
    assert_eq!(again.archive().unwrap().dir(), folder);
    assert_eq!(again.library_path(), fmu.library_path());

    let (u, x) = (
        vr(fmu.model_description(), "u"),
        vr(fmu.model_description(), "x"),
    );
    let threads: Vec<_> = (0..4)
        .map(|i| {
            let fmu = fmu.clone();
            std::thread::spawn(move || {
                let inst = fmu.instantiate(&format!("thread {i}")).unwrap();
                inst.set_real(&[u], &[i as f64]).unwrap();
                inst.setup_experiment(None, 0.0, None).unwrap();
                inst.enter_initialization_mode().unwrap();
                inst.exit_initialization_mode().unwrap();
                for k in 0..100 {
                    assert_eq!(
                        inst.do_step(k as f64 * 1e-6, 1e-6, true).unwrap(),
                        Status::Ok
                    );
                }
                inst.real(x).unwrap()
            })
        })
        .collect();
    let xs: Vec<f64> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    // dx/dt = -k x + u with k = 1000: a larger drive u gives a larger x.
    assert!(xs.windows(2).all(|w| w[0] < w[1]), "{xs:?}");

    // An instance keeps the FMU alive after every handle is gone; the last one removes
    // the folder.
    let inst = fmu.instantiate("last").unwrap();
    drop((fmu, again));
    assert!(folder.is_dir());
    drop(inst);
    assert!(!folder.exists());
}

#[test]
fn instances_get_the_resource_folder_and_logs_quote_the_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(package(dir.path())).unwrap();
    let inst = fmu
        .instantiate_with(&fmi2_import::InstanceOptions {
            logging_on: true,
            ..Default::default()
        })
        .unwrap();
    inst.set_debug_logging(true, &[]).unwrap();
    let e = inst.exit_initialization_mode().unwrap_err();
    assert_eq!(e.status(), Some(fmi2_import::sys::fmi2Error));
    let last = e.last_log().unwrap();
    assert!(last.contains("not allowed in state Instantiated"), "{last}");
    // No log line says the resource URI was unusable.
    assert!(
        !inst
            .messages()
            .iter()
            .any(|m| m.contains("fmuResourceLocation")),
        "{:?}",
        inst.messages()
    );
}

/// The value reference of a variable, by name.
fn vr(md: &model_description::ModelDescription, name: &str) -> u32 {
    md.variable_named(name).unwrap().value_reference
}

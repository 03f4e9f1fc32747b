//! Opening archives that are not what an FMU must be: each is an error that names what
//! is wrong, and nothing is written outside the private folder. (Loading and running a
//! real FMU is tested with the example FMU, in `fmi2-export/example-fmu/tests/import.rs`.)

use fmi2_import::ArchiveError;
use fmi2_import::{Archive, Error, Fmu};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes a zip of `(name, bytes)` entries to `dir/name.fmu`.
fn archive(dir: &Path, name: &str, entries: &[(&str, &[u8])]) -> PathBuf {
    let path = dir.join(format!("{name}.fmu"));
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for (entry, bytes) in entries {
        zip.start_file(*entry, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

fn xml() -> String {
    example_description().to_xml()
}

#[test]
fn an_entry_that_would_escape_the_folder_is_refused_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let marker = format!("fmi2-import-escape-{}", std::process::id());
    for name in [format!("../{marker}"), format!("resources/../../{marker}")] {
        let path = archive(
            dir.path(),
            "escape",
            &[("modelDescription.xml", xml().as_bytes()), (&name, b"x")],
        );
        let e = Archive::extract(&path).unwrap_err();
        assert!(
            matches!(&e, Error::Archive(ArchiveError::UnsafeEntry { entry, .. }) if *entry == name),
            "{e}"
        );
        assert!(e.to_string().contains(&name), "{e}");
        assert!(!std::env::temp_dir().join(&marker).exists());
        assert!(!dir.path().join(&marker).exists());
    }
    let path = archive(dir.path(), "absolute", &[(&format!("/tmp/{marker}"), b"x")]);
    let e = Archive::extract(&path).unwrap_err();
    assert!(e.to_string().contains("is an absolute path"), "{e}");
    assert!(!Path::new("/tmp").join(&marker).exists());
}

#[test]
fn a_missing_binary_names_what_was_looked_for_and_what_is_there() {
    let dir = tempfile::tempdir().unwrap();
    let path = archive(
        dir.path(),
        "nobinary",
        &[
            ("modelDescription.xml", xml().as_bytes()),
            ("binaries/win64/Fmi2Example.dll", b"MZ"),
        ],
    );
    let e = Fmu::open(&path).unwrap_err().to_string();
    assert!(
        e.contains("no binaries/linux64/Fmi2Example.so")
            && e.contains("modelDescription.xml, binaries/win64/Fmi2Example.dll"),
        "{e}"
    );
    let path = archive(dir.path(), "empty", &[("readme.txt", b"hi")]);
    let e = Fmu::open(&path).unwrap_err().to_string();
    assert!(
        e.contains("no modelDescription.xml") && e.contains("readme.txt"),
        "{e}"
    );
}

#[test]
fn versions_other_than_2_0_and_model_exchange_only_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let v3 = xml().replacen("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"", 1);
    let path = archive(dir.path(), "v3", &[("modelDescription.xml", v3.as_bytes())]);
    let e = Fmu::open(&path).unwrap_err();
    assert!(
        matches!(&e, Error::FmiVersion { found, .. } if found == "3.0"),
        "{e}"
    );

    let xml = xml();
    let start = xml.find("<CoSimulation").unwrap();
    let end = start + xml[start..].find("/>").unwrap() + 2;
    let me = format!(
        "{}<ModelExchange modelIdentifier=\"Fmi2Example\"/>{}",
        &xml[..start],
        &xml[end..]
    );
    let path = archive(dir.path(), "me", &[("modelDescription.xml", me.as_bytes())]);
    let e = Fmu::open(&path).unwrap_err();
    assert!(matches!(e, Error::NoCoSimulation { .. }), "{e}");
}

#[test]
fn files_that_are_not_archives_or_not_libraries_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("text.fmu");
    std::fs::write(&path, "not a zip").unwrap();
    let e = Fmu::open(&path).unwrap_err();
    assert!(matches!(e, Error::Archive(ArchiveError::Zip { .. })), "{e}");

    let path = archive(
        dir.path(),
        "notelf",
        &[
            ("modelDescription.xml", xml().as_bytes()),
            ("binaries/linux64/Fmi2Example.so", b"not a shared library"),
        ],
    );
    let e = Fmu::open(&path).unwrap_err();
    assert!(
        matches!(&e, Error::Load { path, .. } if path.ends_with("binaries/linux64/Fmi2Example.so")),
        "{e}"
    );

    let e = Fmu::open(dir.path().join("absent.fmu")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
}

#[test]
fn a_library_without_the_fmi_functions_is_refused_naming_them() {
    // libm is loadable everywhere and exports none of the 34 functions.
    let e = Fmu::from_parts("libm.so.6", example_description()).unwrap_err();
    match &e {
        Error::MissingSymbols { missing, .. } => {
            assert_eq!(missing.len(), 34);
            assert_eq!(missing[0], "fmi2GetTypesPlatform");
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("fmi2DoStep"), "{e}");
}

/// A modelDescription to build archives around: the example FMU's golden file (this
/// crate depends on no model).
fn example_description() -> model_description::ModelDescription {
    let xml = include_str!("../../modelDescription/golden/Fmi2Example.xml");
    model_description::ModelDescription::from_xml(xml)
        .unwrap()
        .description
}

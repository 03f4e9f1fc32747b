//! Golden files: the XML of every table in `ALL_TABLES` must equal
//! `golden/<ModelName>.xml`. Run with `UPDATE_GOLDEN=1` to rewrite them after an
//! intended change, and review the diff.

use model_description::ALL_TABLES;
use std::path::Path;

#[test]
fn generated_xml_matches_golden_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let update = std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1");
    let mut failures = Vec::new();
    for (name, table) in ALL_TABLES {
        let md = table();
        let errors = md.validate();
        assert!(
            errors.is_empty(),
            "{name} is not valid FMI 2.0: {errors:#?}"
        );
        let xml = md.to_xml();
        let path = dir.join(format!("{name}.xml"));
        if update {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &xml).unwrap();
            continue;
        }
        match std::fs::read_to_string(&path) {
            Ok(golden) if golden == xml => {}
            Ok(_) => failures.push(format!("{} differs from the generated XML", path.display())),
            Err(e) => failures.push(format!("{}: {e}", path.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "{}\nIf the change is intended, run `UPDATE_GOLDEN=1 cargo test -p model-description \
         --test golden` and commit the golden files.",
        failures.join("\n")
    );
}

//! The README documents every variable of every FMU: a variable added to a table without
//! a line in the README fails here.

use model_description::ALL_TABLES;

#[test]
fn readme_names_every_fmu_variable() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
        .expect("README.md at the workspace root");
    let mut missing = Vec::new();
    for (name, table) in ALL_TABLES {
        if *name == "Fmi2Example" {
            continue; // the export layer's test model, not a product
        }
        for v in table().variables.iter().filter(|v| v.name != "time") {
            if !readme.contains(&format!("`{}`", v.name)) {
                missing.push(format!("{name}.{}", v.name));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "README.md does not document: {}",
        missing.join(", ")
    );
}

//! The packaged FMUs (`target/fmu/*.fmu`) for the tests that run them. A test asks for
//! them through [`dir`] or [`fmu`]; when one is missing (a fresh clone, `cargo clean`,
//! `cargo test` without `cargo xtask fmu` first) they are built once per test process
//! with `cargo xtask fmu`, so no test stops for want of them. `cargo xtask test` packages
//! them before the Rust tests, so there nothing is rebuilt; after editing a model, run
//! `cargo xtask fmu` (or `cargo xtask test`) to refresh them.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The FMUs `cargo xtask fmu` packages.
pub const NAMES: [&str; 3] = ["AtomCavity", "FeedbackController", "Fmi2Example"];

/// The workspace's root folder.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the workspace root exists")
}

/// `target/fmu/`, with every FMU of [`NAMES`] in it (built first if one is missing).
pub fn dir() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let root = root();
        let dir = root.join("target/fmu");
        let missing = |d: &Path| NAMES.iter().any(|n| !d.join(format!("{n}.fmu")).exists());
        if missing(&dir) {
            let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
            eprintln!("test-fmus: packaging the FMUs (cargo xtask fmu)");
            let status = std::process::Command::new(cargo)
                .args(["run", "--quiet", "-p", "xtask", "--", "fmu"])
                .current_dir(&root)
                .status()
                .expect("cargo runs");
            assert!(status.success(), "cargo xtask fmu failed ({status})");
            assert!(!missing(&dir), "cargo xtask fmu did not write every FMU");
        }
        dir
    })
}

/// The packaged FMU `name` (e.g. `AtomCavity`).
pub fn fmu(name: &str) -> PathBuf {
    dir().join(format!("{name}.fmu"))
}

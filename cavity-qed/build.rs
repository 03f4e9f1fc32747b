//! The fingerprint of the code that builds coefficient tables, for the table store
//! (`src/store.rs`): a table on disk is used only by a build whose fingerprint matches
//! the one that wrote it. It covers this crate's sources and manifest, the workspace's
//! Cargo.lock (the dependencies' versions) and the compiler's version, so any change
//! that could move a bit of a table makes every stored table stale.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap());
    let mut inputs = Vec::new();
    files(&manifest.join("src"), &mut inputs);
    inputs.push(manifest.join("Cargo.toml"));
    inputs.push(manifest.join("..").join("Cargo.lock"));
    inputs.sort();

    let mut hash = crc32fast::Hasher::new();
    for path in &inputs {
        if let Ok(bytes) = std::fs::read(path) {
            let name = path.strip_prefix(&manifest).unwrap_or(path);
            hash.update(name.to_string_lossy().as_bytes());
            hash.update(&(bytes.len() as u64).to_le_bytes());
            hash.update(&bytes);
        }
    }
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    if let Ok(out) = std::process::Command::new(rustc).arg("-vV").output() {
        hash.update(&out.stdout);
    }
    hash.update(std::env::var("TARGET").unwrap_or_default().as_bytes());
    println!(
        "cargo:rustc-env=CAVITY_QED_FINGERPRINT={:08x}",
        hash.finalize()
    );
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=../Cargo.lock");
}

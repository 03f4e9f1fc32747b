//! Extraction folders a crashed process left behind are removed when the next archive is
//! unpacked; those of live processes, links and other namespaces' folders are not.

use fmi2_import::{unpack, Limits};
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// The pid namespace in the folder names, read as the importer reads it.
fn pid_namespace() -> u64 {
    std::fs::metadata("/proc/self/ns/pid").unwrap().ino()
}

/// A pid that no process has: a child that has exited and been reaped.
fn dead_pid() -> u32 {
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    pid
}

fn folder(name: String) -> PathBuf {
    let path = std::env::temp_dir().join(name);
    std::fs::create_dir(&path).unwrap();
    std::fs::write(path.join("binary.so"), b"left behind").unwrap();
    path
}

fn tiny_zip(dir: &Path) -> PathBuf {
    let path = dir.join("tiny.zip");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    zip.start_file("a.txt", zip::write::SimpleFileOptions::default())
        .unwrap();
    zip.write_all(b"a").unwrap();
    zip.finish().unwrap();
    path
}

#[test]
fn stale_folders_of_dead_processes_are_removed_and_live_ones_kept() {
    let ns = pid_namespace();
    let own = std::process::id();
    let dead = dead_pid();
    let tag = format!("{own}test");
    let stale = folder(format!("fmi2-import-{dead}-{ns}-stale{tag}"));
    let live = folder(format!("fmi2-import-{own}-{ns}-live{tag}"));
    let other_ns = folder(format!("fmi2-import-{dead}-{}-otherns{tag}", ns + 1));
    let old_naming = folder(format!("fmi2-import-old{tag}"));
    // A symbolic link of the naming, to a folder that must survive.
    let scratch = tempfile::tempdir().unwrap();
    let target = scratch.path().join("target");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    let link = std::env::temp_dir().join(format!("fmi2-import-{dead}-{ns}-link{tag}"));
    std::os::unix::fs::symlink(&target, &link).unwrap();

    let (dir, contents) = unpack(&tiny_zip(scratch.path()), &Limits::DEFAULT).unwrap();
    assert_eq!(contents, ["a.txt"]);
    let name = dir.path().file_name().unwrap().to_str().unwrap().to_owned();
    assert!(
        name.starts_with(&format!("fmi2-import-{own}-{ns}-")),
        "the folder carries the pid and namespace: {name}"
    );

    assert!(!stale.exists(), "a dead process's folder is removed");
    assert!(
        live.join("binary.so").is_file(),
        "a live process's folder stays"
    );
    assert!(other_ns.exists(), "another pid namespace's folder stays");
    assert!(old_naming.exists(), "a folder without a pid stays");
    assert!(link.symlink_metadata().is_ok(), "a link stays");
    assert!(
        target.join("keep").is_file(),
        "and its target is not followed"
    );

    for path in [&live, &other_ns, &old_naming] {
        std::fs::remove_dir_all(path).unwrap();
    }
    std::fs::remove_file(&link).unwrap();
}

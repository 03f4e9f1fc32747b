//! The extraction folders' names, and the removal of those their process left behind.
//!
//! A crash inside an FMU's own code (SIGSEGV, an abort) kills the host before any
//! destructor runs, so its extraction folder stays in the temporary directory. Each
//! folder therefore carries its process's id and pid namespace,
//! `fmi2-import-<pid>-<pidns>-XXXXXX`, and unpacking an archive first removes the
//! folders of this naming whose process is gone.
//!
//! A folder is removed only if all of these hold: its name parses; its pid namespace is
//! this process's (a pid means nothing in another namespace, e.g. another container
//! sharing `/tmp`); it is a directory (not a symbolic link) owned by this user; its pid
//! is not this process and `kill(pid, 0)` fails with `ESRCH` (no such process; `EPERM`
//! means the process lives under another user). A reused pid keeps a dead folder until
//! that process exits too, which errs on the safe side. Folders of the old naming
//! (`fmi2-import-XXXXXX`, no pid), and all folders when the namespace cannot be read
//! (no `/proc`), are never touched. The sweep is best effort: every error is ignored.

#![allow(unsafe_code)] // kill(pid, 0) and geteuid(): plain calls with no pointers.

use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::sync::OnceLock;

const PREFIX: &str = "fmi2-import-";

/// The inode of this process's pid namespace (`/proc/self/ns/pid`), or 0 if unknown.
fn pid_namespace() -> u64 {
    static NS: OnceLock<u64> = OnceLock::new();
    *NS.get_or_init(|| {
        std::fs::metadata("/proc/self/ns/pid")
            .map(|m| m.ino())
            .unwrap_or(0)
    })
}

/// The name prefix of this process's extraction folders (`tempfile` appends random
/// characters).
pub(crate) fn prefix() -> String {
    format!("{PREFIX}{}-{}-", std::process::id(), pid_namespace())
}

/// The pid and pid namespace in a folder name of this naming.
fn parse(name: &str) -> Option<(u32, u64)> {
    let mut parts = name.strip_prefix(PREFIX)?.splitn(3, '-');
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let pid = parts.next().filter(|s| digits(s))?.parse().ok()?;
    let ns = parts.next().filter(|s| digits(s))?.parse().ok()?;
    parts.next().filter(|rest| !rest.is_empty())?;
    Some((pid, ns))
}

/// Whether `pid` may be a live process: only `ESRCH` says it is not.
fn may_be_alive(pid: u32) -> bool {
    // Pid 0 and values beyond i32 would address process groups or nothing: keep them.
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return true;
    };
    if pid <= 0 {
        return true;
    }
    // SAFETY: signal 0 only checks that the process exists; nothing is sent.
    if unsafe { libc::kill(pid, 0) } == 0 {
        return true;
    }
    std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

/// Removes the folders in `parent` that dead processes of this pid namespace left (see
/// the module documentation); errors are ignored.
pub(crate) fn sweep_stale(parent: &Path) {
    let ns = pid_namespace();
    if ns == 0 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    let own = std::process::id();
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some((pid, folder_ns)) = name.to_str().and_then(parse) else {
            continue;
        };
        if folder_ns != ns || pid == own {
            continue;
        }
        // Not followed: a symbolic link of this name is left alone.
        let Ok(meta) = std::fs::symlink_metadata(entry.path()) else {
            continue;
        };
        if !meta.is_dir() || meta.uid() != uid || may_be_alive(pid) {
            continue;
        }
        let _ = std::fs::remove_dir_all(entry.path());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_only_in_the_new_form() {
        assert_eq!(
            parse("fmi2-import-123-4026531836-aB3xYz"),
            Some((123, 4026531836))
        );
        assert_eq!(parse("fmi2-import-123-45-a-b"), Some((123, 45)));
        assert_eq!(parse("fmi2-import-aB3xYz"), None, "the old naming");
        assert_eq!(parse("fmi2-import-123-45-"), None);
        assert_eq!(parse("fmi2-import-123-aB3xYz"), None);
        assert_eq!(parse("fmi2-import--45-x"), None);
        assert_eq!(parse("fmi2-import-+1-45-x"), None);
        assert_eq!(parse("other-123-45-x"), None);
        assert!(parse(&format!("{}abcdef", prefix())).is_some());
    }

    #[test]
    fn liveness() {
        assert!(may_be_alive(std::process::id()));
        assert!(may_be_alive(0));
        assert!(may_be_alive(u32::MAX));
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        assert!(!may_be_alive(pid));
    }
}

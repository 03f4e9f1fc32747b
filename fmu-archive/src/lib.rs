//! Zip archives (FMUs, SSP files) unpacked safely into a private temporary folder: limits
//! on entries and bytes counted as they inflate (a zip bomb is refused whatever its headers
//! say), no entry outside the folder (absolute, `..`, a symbolic link), and the folders of
//! crashed processes swept ([`temp_folder`]).
#![deny(unsafe_code)]

mod temp_folder;

use std::path::{Component, Path, PathBuf};

/// Why an archive was not unpacked.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{} is not a readable zip archive (an .fmu must be one): {message}", path.display())]
    Zip { path: PathBuf, message: String },
    #[error(
        "{}: the entry {entry:?} {why}; refusing to extract the archive",
        archive.display()
    )]
    UnsafeEntry {
        archive: PathBuf,
        entry: String,
        why: &'static str,
    },
    #[error(
        "{}: {}{what}; refusing to extract the archive",
        archive.display(),
        if entry.is_empty() { "the archive ".to_string() } else { format!("the entry {entry:?} ") }
    )]
    TooLarge {
        archive: PathBuf,
        /// The entry, or empty for the archive as a whole.
        entry: String,
        what: String,
    },
}

/// What an archive may unpack to. An archive beyond one of them (a zip bomb, say) is
/// refused with [`ArchiveArchiveError::TooLarge`] before or while it is written, whatever sizes its
/// headers declare: the bytes are counted as they are inflated.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Limits {
    /// Entries in the archive.
    pub max_entries: usize,
    /// Bytes of all entries together, uncompressed.
    pub max_total_bytes: u64,
    /// Bytes of `modelDescription.xml`.
    pub max_xml_bytes: u64,
}

impl Limits {
    /// 10 000 entries, 1 GiB unpacked, a 16 MiB modelDescription.xml (this project's
    /// FMUs: 6 entries, under 10 MiB, 30 kB of XML).
    pub const DEFAULT: Limits = Limits {
        max_entries: 10_000,
        max_total_bytes: 1 << 30,
        max_xml_bytes: 16 << 20,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// Which side of a [`copy_limited`] failed.
#[derive(Debug)]
pub enum CopyError {
    Read(std::io::Error),
    Write(std::io::Error),
}

/// Copies at most `limit` bytes of `from` to `to`; `Ok(None)` when `from` holds more.
pub fn copy_limited(
    from: &mut impl std::io::Read,
    to: &mut impl std::io::Write,
    limit: u64,
) -> Result<Option<u64>, CopyError> {
    let mut buf = vec![0u8; 64 << 10];
    let mut n = 0u64;
    loop {
        let got = match from.read(&mut buf) {
            Ok(0) => return Ok(Some(n)),
            Ok(got) => got,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(CopyError::Read(e)),
        };
        n += got as u64;
        if n > limit {
            return Ok(None);
        }
        to.write_all(&buf[..got]).map_err(CopyError::Write)?;
    }
}

/// The `fmiVersion` of the archive's `modelDescription.xml`, read without unpacking the
/// rest (to choose the importer before extracting): `None` if the archive or the entry
/// cannot be read, or it has no such attribute. The XML is read up to
/// `limits.max_xml_bytes`.
pub fn fmi_version(fmu: &Path, limits: &Limits) -> Option<String> {
    let file = std::fs::File::open(fmu).ok()?;
    let mut zip = zip::ZipArchive::new(file).ok()?;
    let mut entry = zip.by_name("modelDescription.xml").ok()?;
    let mut bytes = Vec::new();
    copy_limited(&mut entry, &mut bytes, limits.max_xml_bytes).ok()??;
    fmi_version_attribute(&String::from_utf8_lossy(&bytes))
}

/// The `fmiVersion` attribute of a modelDescription's text, found without parsing it.
pub fn fmi_version_attribute(xml: &str) -> Option<String> {
    let rest = &xml[xml.find("fmiVersion")? + "fmiVersion".len()..];
    let rest = rest.trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let value = &rest[1..];
    Some(value[..value.find(quote)?].to_owned())
}

/// Unpacks the zip archive `fmu` (an FMU, or an SSP) into a private temporary folder
/// (mode 0700, removed when dropped), refusing entries that would land outside it
/// (absolute, `..`, symbolic links) and archives beyond `limits`; returns the folder and
/// the entries' names.
///
/// The folder is `fmi2-import-<pid>-<pid namespace>-XXXXXX` in the temporary directory.
/// Before it is made, folders of that naming left there by processes that no longer
/// exist (killed by a crash in an FMU, say) are removed, best effort: never one of a
/// live process, another user's or another pid namespace's; errors are ignored.
pub fn unpack(
    fmu: &Path,
    limits: &Limits,
) -> Result<(tempfile::TempDir, Vec<String>), ArchiveError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ArchiveError::Io { path, source }
    };
    let parent = tempfile::env::temp_dir();
    temp_folder::sweep_stale(&parent);
    let dir = tempfile::Builder::new()
        .prefix(&temp_folder::prefix())
        .tempdir_in(&parent)
        .map_err(io(&parent))?;
    let file = std::fs::File::open(fmu).map_err(io(fmu))?;
    let zip_err = |e: zip::result::ZipError| ArchiveError::Zip {
        path: fmu.to_path_buf(),
        message: e.to_string(),
    };
    let mut zip = zip::ZipArchive::new(file).map_err(zip_err)?;
    let too_large = |entry: &str, what: String| ArchiveError::TooLarge {
        archive: fmu.to_path_buf(),
        entry: entry.to_owned(),
        what,
    };
    if zip.len() > limits.max_entries {
        return Err(too_large(
            "",
            format!(
                "has {} entries, more than the limit of {}",
                zip.len(),
                limits.max_entries
            ),
        ));
    }
    let mut contents = Vec::with_capacity(zip.len());
    let mut total = 0u64;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(zip_err)?;
        let name = entry.name().to_owned();
        let unsafe_entry = |why| ArchiveError::UnsafeEntry {
            archive: fmu.to_path_buf(),
            entry: name.clone(),
            why,
        };
        let relative = safe_relative_path(&name).map_err(unsafe_entry)?;
        if entry.is_symlink() {
            return Err(unsafe_entry("is a symbolic link"));
        }
        let target = dir.path().join(&relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target).map_err(io(&target))?;
        } else {
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent).map_err(io(parent))?;
            }
            // create_new: an entry given twice does not overwrite the first.
            let mut out = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&target)
                .map_err(io(&target))?;
            let left = limits.max_total_bytes - total;
            let limit = if relative == Path::new("modelDescription.xml") {
                left.min(limits.max_xml_bytes)
            } else {
                left
            };
            let over = |size: String| {
                too_large(
                    &name,
                    format!(
                        "unpacks to {size} bytes, beyond the limit of {} ({} bytes \
                         unpacked for the whole archive, {} for modelDescription.xml)",
                        limit, limits.max_total_bytes, limits.max_xml_bytes
                    ),
                )
            };
            // The declared size first (cheap), then the bytes as they come: a header
            // may lie.
            if entry.size() > limit {
                return Err(over(entry.size().to_string()));
            }
            match copy_limited(&mut entry, &mut out, limit) {
                Ok(Some(n)) => total += n,
                Ok(None) => return Err(over(format!("more than {limit}"))),
                Err(CopyError::Read(e)) => {
                    return Err(ArchiveError::Zip {
                        path: fmu.to_path_buf(),
                        message: format!("the entry {name:?}: {e}"),
                    })
                }
                Err(CopyError::Write(e)) => return Err(io(&target)(e)),
            }
        }
        contents.push(name);
    }
    Ok((dir, contents))
}

/// The archive entry `name` as a path relative to the extraction folder, or why not.
fn safe_relative_path(name: &str) -> Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("contains a NUL byte");
    }
    let path = Path::new(name);
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::Normal(part) => out.push(part),
            Component::CurDir => {}
            Component::ParentDir => return Err("contains `..` and could escape the folder"),
            Component::RootDir | Component::Prefix(_) => return Err("is an absolute path"),
        }
    }
    if out.as_os_str().is_empty() {
        return Err("has an empty name");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_outside_the_folder_are_rejected() {
        assert_eq!(
            safe_relative_path("binaries/linux64/a.so").unwrap(),
            Path::new("binaries/linux64/a.so")
        );
        assert_eq!(safe_relative_path("./a/./b").unwrap(), Path::new("a/b"));
        assert!(safe_relative_path("../evil").is_err());
        assert!(safe_relative_path("a/../../evil").is_err());
        assert!(safe_relative_path("a/../b").is_err(), "any `..` is refused");
        assert!(safe_relative_path("/etc/passwd").is_err());
        assert!(safe_relative_path("").is_err());
    }
}

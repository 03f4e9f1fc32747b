//! An `.fmu` archive extracted to a private temporary folder, with its
//! modelDescription.xml read and its binary found.

use crate::error::{Error, Result};
use crate::temp_folder;
use model_description::ModelDescription;
use std::path::{Component, Path, PathBuf};

/// The platform folder under `binaries/` whose binaries this importer loads.
pub const PLATFORM: &str = "linux64";

/// What an archive may unpack to. An archive beyond one of them (a zip bomb, say) is
/// refused with [`Error::TooLarge`] before or while it is written, whatever sizes its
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

/// Unpacks the zip archive `fmu` (an FMU, or an SSP) into a private temporary folder
/// (mode 0700, removed when dropped), refusing entries that would land outside it
/// (absolute, `..`, symbolic links) and archives beyond `limits`; returns the folder and
/// the entries' names.
///
/// The folder is `fmi2-import-<pid>-<pid namespace>-XXXXXX` in the temporary directory.
/// Before it is made, folders of that naming left there by processes that no longer
/// exist (killed by a crash in an FMU, say) are removed, best effort: never one of a
/// live process, another user's or another pid namespace's; errors are ignored.
pub fn unpack(fmu: &Path, limits: &Limits) -> Result<(tempfile::TempDir, Vec<String>)> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Error::Io { path, source }
    };
    let parent = tempfile::env::temp_dir();
    temp_folder::sweep_stale(&parent);
    let dir = tempfile::Builder::new()
        .prefix(&temp_folder::prefix())
        .tempdir_in(&parent)
        .map_err(io(&parent))?;
    let file = std::fs::File::open(fmu).map_err(io(fmu))?;
    let zip_err = |e: zip::result::ZipError| Error::Zip {
        path: fmu.to_path_buf(),
        message: e.to_string(),
    };
    let mut zip = zip::ZipArchive::new(file).map_err(zip_err)?;
    let too_large = |entry: &str, what: String| Error::TooLarge {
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
        let unsafe_entry = |why| Error::UnsafeEntry {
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
                    return Err(Error::Zip {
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

/// An extracted FMU. The folder (mode 0700) is removed when the last handle drops.
#[derive(Debug)]
pub struct Archive {
    source: PathBuf,
    dir: tempfile::TempDir,
    description: ModelDescription,
    guid: String,
    binary: PathBuf,
    resources: PathBuf,
}

impl Archive {
    /// Extracts `fmu` and reads it: FMI 2.0, Co-Simulation, and a
    /// `binaries/linux64/<modelIdentifier>.so`. An entry that would land outside the
    /// folder (absolute, `..`, a symbolic link) fails the whole extraction.
    /// Archives beyond [`Limits::DEFAULT`] are refused.
    pub fn extract(fmu: impl AsRef<Path>) -> Result<Archive> {
        Archive::extract_with(fmu, &Limits::DEFAULT)
    }

    /// [`Archive::extract`] with other limits.
    pub fn extract_with(fmu: impl AsRef<Path>, limits: &Limits) -> Result<Archive> {
        let fmu = fmu.as_ref();
        let (dir, contents) = unpack(fmu, limits)?;
        Archive::read(fmu, dir, contents)
    }

    fn read(fmu: &Path, dir: tempfile::TempDir, contents: Vec<String>) -> Result<Archive> {
        let xml_path = dir.path().join("modelDescription.xml");
        if !xml_path.is_file() {
            return Err(Error::MissingFile {
                archive: fmu.to_path_buf(),
                looked_for: "modelDescription.xml at the root".into(),
                contents: summary(&contents),
            });
        }
        let bytes = std::fs::read(&xml_path).map_err(|source| Error::Io {
            path: xml_path.clone(),
            source,
        })?;
        let xml = model_description::xml_text(&bytes).map_err(|e| Error::ModelDescription {
            path: fmu.to_path_buf(),
            message: e.to_string(),
        })?;
        let (description, guid) = parse(fmu, xml)?;
        let looked_for = format!("binaries/{PLATFORM}/{}.so", description.model_identifier);
        let binary = dir.path().join(&looked_for);
        if !binary.is_file() {
            return Err(Error::MissingFile {
                archive: fmu.to_path_buf(),
                looked_for,
                contents: summary(&contents),
            });
        }
        let resources = dir.path().join("resources");
        std::fs::create_dir_all(&resources).map_err(|source| Error::Io {
            path: resources.clone(),
            source,
        })?;
        Ok(Archive {
            source: fmu.to_path_buf(),
            dir,
            description,
            guid,
            binary,
            resources,
        })
    }

    /// The `.fmu` this was extracted from.
    pub fn source(&self) -> &Path {
        &self.source
    }
    /// The private folder the archive was extracted to.
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }
    pub fn model_description(&self) -> &ModelDescription {
        &self.description
    }
    /// The `guid` attribute of modelDescription.xml.
    pub fn guid(&self) -> &str {
        &self.guid
    }
    /// `binaries/linux64/<modelIdentifier>.so` in the folder.
    pub fn binary(&self) -> &Path {
        &self.binary
    }
    /// The extracted `resources/` folder (created empty if the archive has none).
    pub fn resources(&self) -> &Path {
        &self.resources
    }
    /// The `file:` URI of [`Archive::resources`], as `fmi2Instantiate` takes it.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.resources)
    }
}

/// Parses modelDescription.xml: FMI 2.0 and Co-Simulation, or an error saying which.
pub(crate) fn parse(origin: &Path, xml: &str) -> Result<(ModelDescription, String)> {
    let found = fmi_version(xml).unwrap_or_default();
    if found != "2.0" {
        return Err(Error::FmiVersion {
            path: origin.to_path_buf(),
            found,
        });
    }
    let parsed = ModelDescription::from_xml(xml).map_err(|e| Error::ModelDescription {
        path: origin.to_path_buf(),
        message: e.to_string(),
    })?;
    // The reader takes modelIdentifier from <CoSimulation> only.
    if parsed.description.model_identifier.is_empty() {
        return Err(Error::NoCoSimulation {
            path: origin.to_path_buf(),
        });
    }
    Ok((parsed.description, parsed.guid))
}

/// The `fmiVersion` attribute, found without parsing the document.
fn fmi_version(xml: &str) -> Option<String> {
    let rest = &xml[xml.find("fmiVersion")? + "fmiVersion".len()..];
    let rest = rest.trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let value = &rest[1..];
    Some(value[..value.find(quote)?].to_owned())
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

/// At most 40 entry names, then how many more.
fn summary(contents: &[String]) -> Vec<String> {
    const SHOWN: usize = 40;
    let mut v: Vec<String> = contents.iter().take(SHOWN).cloned().collect();
    if contents.is_empty() {
        v.push("(no entries)".into());
    } else if contents.len() > SHOWN {
        v.push(format!("and {} more", contents.len() - SHOWN));
    }
    v
}

/// The bytes a `file:` URI path may carry unescaped: RFC 3986 unreserved characters and
/// the path separator.
const PATH: &percent_encoding::AsciiSet = &percent_encoding::NON_ALPHANUMERIC
    .remove(b'/')
    .remove(b'-')
    .remove(b'.')
    .remove(b'_')
    .remove(b'~');

/// `file://` + the percent-encoded absolute path + `/`.
pub(crate) fn file_uri(path: &Path) -> String {
    let bytes = path.as_os_str().as_encoded_bytes();
    let mut uri = format!("file://{}", percent_encoding::percent_encode(bytes, PATH));
    if !uri.ends_with('/') {
        uri.push('/');
    }
    uri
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

    #[test]
    fn versions_and_uris() {
        assert_eq!(
            fmi_version("<fmiModelDescription fmiVersion=\"2.0\" x=\"y\">").as_deref(),
            Some("2.0")
        );
        assert_eq!(
            fmi_version("<fmiModelDescription fmiVersion = '3.0'>").as_deref(),
            Some("3.0")
        );
        assert_eq!(fmi_version("<fmiModelDescription>"), None);
        assert_eq!(
            file_uri(Path::new("/tmp/a b/résumé")),
            "file:///tmp/a%20b/r%C3%A9sum%C3%A9/"
        );
    }
}

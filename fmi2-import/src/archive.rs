//! An `.fmu` archive extracted to a private temporary folder, with its
//! modelDescription.xml read and its binary found.

use crate::error::{Error, Result};
pub use fmu_archive::{copy_limited, unpack, CopyError, Limits};
use model_description::ModelDescription;
use std::path::{Path, PathBuf};

/// The platform folder under `binaries/` whose binaries this importer loads.
pub const PLATFORM: &str = "linux64";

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
    let found = fmu_archive::fmi_version_attribute(xml).unwrap_or_default();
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

/// At most 40 entry names, then how many more.
pub fn summary(contents: &[String]) -> Vec<String> {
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
    fn versions_and_uris() {
        assert_eq!(
            fmu_archive::fmi_version_attribute("<fmiModelDescription fmiVersion=\"2.0\" x=\"y\">")
                .as_deref(),
            Some("2.0")
        );
        assert_eq!(
            fmu_archive::fmi_version_attribute("<fmiModelDescription fmiVersion = '3.0'>")
                .as_deref(),
            Some("3.0")
        );
        assert_eq!(
            fmu_archive::fmi_version_attribute("<fmiModelDescription>"),
            None
        );
        assert_eq!(
            file_uri(Path::new("/tmp/a b/résumé")),
            "file:///tmp/a%20b/r%C3%A9sum%C3%A9/"
        );
    }
}

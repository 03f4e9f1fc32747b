//! An FMU as an importer sees it: the archive extracted to a temporary directory, its
//! modelDescription.xml parsed, and the variables the cycles set and read.

use anyhow::{bail, Context, Result};
use model_description::{Causality, ModelDescription, VarKind, Variability};
use std::path::{Path, PathBuf};

use crate::dl::Vr;

/// A value the cycles write with fmi2Set*.
#[derive(Clone, Debug)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// What the cycles need from modelDescription.xml.
#[derive(Debug)]
pub struct FmuInfo {
    pub model_name: String,
    pub guid: String,
    /// `binaries/linux64/<modelIdentifier>.so` in the extracted archive.
    pub binary: PathBuf,
    /// `file:` URI of the extracted `resources/` directory.
    pub resource_uri: String,
    /// The default experiment's step size \[s\].
    pub step: f64,
    pub can_get_set_state: bool,
    pub can_serialize_state: bool,
    /// Parameters with a start value: set back to it in Instantiated (exercises the setters).
    pub parameters: Vec<(Vr, Value)>,
    /// Real inputs: (vr, start, whether min/max bound it). Unbounded ones get a varying
    /// value each step, bounded ones their start (an out-of-range input is an error).
    pub real_inputs: Vec<(Vr, f64, bool)>,
    pub real_outputs: Vec<Vr>,
    /// Integer and enumeration outputs.
    pub integer_outputs: Vec<Vr>,
    pub boolean_outputs: Vec<Vr>,
    /// A value reference no variable has.
    pub unknown_vr: Vr,
}

/// The temporary directory an FMU is extracted to; removed on drop.
#[derive(Debug)]
pub struct Extracted {
    pub dir: PathBuf,
}

impl Drop for Extracted {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Extracts `fmu` (a `.fmu` archive) to a fresh temporary directory and reads it.
pub fn open(fmu: &Path) -> Result<(Extracted, FmuInfo)> {
    let stem = fmu
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fmu".into());
    let dir = std::env::temp_dir().join(format!("fmu-host-{}-{stem}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let extracted = Extracted { dir };
    let file = std::fs::File::open(fmu).with_context(|| format!("opening {}", fmu.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .with_context(|| format!("{} is not a zip archive", fmu.display()))?;
    zip.extract(&extracted.dir)
        .with_context(|| format!("extracting {}", fmu.display()))?;
    let info = read(&extracted.dir).with_context(|| format!("reading {}", fmu.display()))?;
    Ok((extracted, info))
}

fn read(dir: &Path) -> Result<FmuInfo> {
    let xml_path = dir.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&xml_path)
        .with_context(|| format!("reading {}", xml_path.display()))?;
    let parsed = ModelDescription::from_xml(&xml)?;
    let md = &parsed.description;
    let binary = dir
        .join("binaries")
        .join("linux64")
        .join(format!("{}.so", md.model_identifier));
    if !binary.exists() {
        bail!(
            "the archive has no binaries/linux64/{}.so",
            md.model_identifier
        );
    }
    let resources = dir.join("resources");
    std::fs::create_dir_all(&resources)?;
    let mut info = FmuInfo {
        model_name: md.model_name.clone(),
        guid: parsed.guid.clone(),
        binary,
        resource_uri: format!("file://{}/", resources.display()),
        step: md.default_experiment.as_ref().map_or(1e-6, |d| d.step_size),
        can_get_set_state: md.co_simulation.can_get_and_set_fmu_state,
        can_serialize_state: md.co_simulation.can_serialize_fmu_state,
        parameters: Vec::new(),
        real_inputs: Vec::new(),
        real_outputs: Vec::new(),
        integer_outputs: Vec::new(),
        boolean_outputs: Vec::new(),
        unknown_vr: md
            .variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap_or(0)
            + 1000,
    };
    for v in &md.variables {
        let vr = v.value_reference;
        match (v.causality, &v.kind) {
            (Causality::Parameter, kind) if v.variability != Variability::Constant => {
                let value = match kind {
                    VarKind::Real { start: Some(x), .. } => Some(Value::Real(*x)),
                    VarKind::Integer { start: Some(x), .. }
                    | VarKind::Enumeration { start: Some(x), .. } => Some(Value::Integer(*x)),
                    VarKind::Boolean { start: Some(x) } => Some(Value::Boolean(*x)),
                    _ => None,
                };
                info.parameters.extend(value.map(|x| (vr, x)));
            }
            (
                Causality::Input,
                VarKind::Real {
                    start, min, max, ..
                },
            ) => {
                info.real_inputs
                    .push((vr, start.unwrap_or(0.0), min.is_some() || max.is_some()));
            }
            (Causality::Output, VarKind::Real { .. }) => info.real_outputs.push(vr),
            (Causality::Output, VarKind::Integer { .. } | VarKind::Enumeration { .. }) => {
                info.integer_outputs.push(vr)
            }
            (Causality::Output, VarKind::Boolean { .. }) => info.boolean_outputs.push(vr),
            _ => {}
        }
    }
    if info.real_outputs.is_empty() {
        bail!("{} declares no Real output to read", info.model_name);
    }
    Ok(info)
}

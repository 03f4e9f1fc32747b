//! FMI 2.0 modelDescription, generic: the data model, the XML writer and reader, the
//! checks of FMI 2.0 §2.2.7 and the GUID. It knows no model: each FMU declares its
//! variables beside its model (see `fmi2_export::variables`), and this crate turns a
//! [`ModelDescription`] into:
//!
//! * the `modelDescription.xml` ([`ModelDescription::to_xml`]), including the
//!   `<ModelStructure>` (outputs and initial unknowns are *computed*, never hand-listed);
//! * the GUID ([`ModelDescription::guid`]): a 128-bit FNV-1a hash of the XML written
//!   without the `guid` attribute, so the FMU binary (which checks it in
//!   `fmi2Instantiate`) and the packager (which writes it into the archive) agree by
//!   construction, and it changes whenever anything in the table changes;
//! * the checks of [`ModelDescription::validate`] (combinations, start values, units,
//!   uniqueness), run by the export layer at instantiation and by the packager.
//!
//! [`ModelDescription::from_xml`] reads any FMI 2.0 modelDescription back (the importer
//! and the round-trip tests use it).

#![forbid(unsafe_code)]

mod guid;
mod integer_enums;
mod read;
mod read3;
mod structure;
mod types;
mod units;
mod validate;
pub mod value;
mod write;
mod write3;

pub use guid::fnv1a_128;
pub use read::{xml_text, ParseError, ParsedModelDescription};
pub use structure::{DependencyKind, ModelStructure, Unknown};
pub use types::*;
pub use units::{known_units, si_unit};
pub use validate::{outside_range, ValidationError};
pub use value::Value;
pub use write::escape_attr;

/// The modelDescription of the export layer's test model, `Fmi2Example.fmu`, as its golden
/// file: the fixture of this crate's own tests (this crate depends on no model).
#[cfg(test)]
pub(crate) fn fixture() -> ModelDescription {
    ModelDescription::from_xml(include_str!("../golden/Fmi2Example.xml"))
        .expect("the golden Fmi2Example.xml parses")
        .description
}

//! FMI 2.0 modelDescription: one variable table per FMU as the single source of truth.
//!
//! Each FMU has a module here (e.g. [`example`]) with a `Var` enum, one variant per
//! variable, declared with [`var_enum!`], and a `model_description()` function returning
//! the [`ModelDescription`]. From that one value we derive:
//!
//! * the `modelDescription.xml` ([`ModelDescription::to_xml`]), including the
//!   `<ModelStructure>` (outputs and initial unknowns are *computed*, never hand-listed);
//! * the GUID ([`ModelDescription::guid`]): a 128-bit FNV-1a hash of the XML written
//!   without the `guid` attribute, so the FMU binary (which checks it in
//!   `fmi2Instantiate`) and the packager (which writes it into the archive) agree by
//!   construction, and it changes whenever anything in the table changes;
//! * the checks of [`ModelDescription::validate`] (FMI 2.0 §2.2.7 combinations, start
//!   values, units, uniqueness), run by the golden-file test and by the export layer.
//!
//! [`ModelDescription::from_xml`] reads the XML back (used by the round-trip tests).

#![forbid(unsafe_code)]

mod guid;
mod read;
mod types;
mod validate;
mod write;

pub mod atom_cavity;
pub mod cavity;
pub mod example;
pub mod feedback_controller;

pub use guid::fnv1a_128;
pub use read::{ParseError, ParsedModelDescription};
pub use types::*;
pub use validate::{outside_range, ValidationError};

/// A table function, as listed in [`ALL_TABLES`].
pub type TableFn = fn() -> ModelDescription;

/// The tables of every FMU in this crate, as `(model name, table function)`: the
/// golden-file test walks this list, so adding an FMU is one line here.
pub const ALL_TABLES: &[(&str, TableFn)] = &[
    ("Fmi2Example", example::model_description),
    ("FeedbackController", feedback_controller::model_description),
    ("AtomCavity", atom_cavity::model_description),
];

/// Ties a table's `Var` enum to value references. Implemented by [`var_enum!`].
pub trait VarEnum: Copy + Eq + std::hash::Hash + std::fmt::Debug + Send + Sync + 'static {
    /// Every variant, in declaration order.
    const ALL: &'static [Self];
    /// The FMI value reference of this variable.
    fn value_reference(self) -> u32;
    /// The variant with this value reference, if any.
    fn from_value_reference(vr: u32) -> Option<Self> {
        Self::ALL
            .iter()
            .copied()
            .find(|v| v.value_reference() == vr)
    }
}

/// Declares a table's `Var` enum with explicit value references and implements
/// [`VarEnum`] for it.
///
/// ```
/// model_description::var_enum! {
///     /// Variables of my model.
///     pub enum Var {
///         /// decay rate k [1/s]
///         K = 1,
///         X = 2,
///     }
/// }
/// use model_description::VarEnum;
/// assert_eq!(Var::X.value_reference(), 2);
/// assert_eq!(Var::from_value_reference(1), Some(Var::K));
/// ```
#[macro_export]
macro_rules! var_enum {
    ($(#[$meta:meta])* $vis:vis enum $name:ident { $($(#[$vmeta:meta])* $variant:ident = $vr:literal),+ $(,)? }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
        #[repr(u32)]
        $vis enum $name { $($(#[$vmeta])* $variant = $vr),+ }
        impl $crate::VarEnum for $name {
            const ALL: &'static [Self] = &[$($name::$variant),+];
            fn value_reference(self) -> u32 { self as u32 }
        }
    };
}

/// Checks that a `Var` enum and its table agree: every variant has exactly one variable
/// with its value reference, and every variable has a variant. Returns the problems.
pub fn check_var_enum<V: VarEnum>(md: &ModelDescription) -> Vec<ValidationError> {
    let mut errors = Vec::new();
    for v in V::ALL {
        let n = md
            .variables
            .iter()
            .filter(|sv| sv.value_reference == v.value_reference())
            .count();
        if n != 1 {
            errors.push(ValidationError::model(format!(
                "Var::{v:?} (value reference {}) matches {n} variables in the table of {}; \
                 it must match exactly one",
                v.value_reference(),
                md.model_name
            )));
        }
    }
    for sv in &md.variables {
        if V::from_value_reference(sv.value_reference).is_none() {
            errors.push(ValidationError::variable(
                &sv.name,
                format!(
                    "value reference {} has no variant in the Var enum: add one",
                    sv.value_reference
                ),
            ));
        }
    }
    errors
}

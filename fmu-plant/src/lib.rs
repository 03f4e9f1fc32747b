//! `AtomCavity.fmu`: the binary of the plant model [`atom_cavity`].
//! One binary serves both standards: it exports the FMI 2.0 functions and the FMI 3.0
//! ones, and `cargo xtask fmu` packages it into both archives. Only this crate expands
//! the `export_fmu!` macros, so the model library can be linked anywhere.

fmi2_export::export_fmu!(atom_cavity::AtomCavity);
fmi3_export::export_fmu!(atom_cavity::AtomCavity);

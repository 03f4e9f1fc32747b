//! `AtomCavity.fmu`: the binary of the plant model [`atom_cavity`]. Only this crate
//! expands `export_fmu!`, so the model library can be linked anywhere.

fmi2_export::export_fmu!(atom_cavity::AtomCavity);

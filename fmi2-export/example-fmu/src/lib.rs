//! `Fmi2Example.fmu`: the binary of the export layer's test model [`fmi2_example`].
//! Only this crate expands `export_fmu!`, so the model library can be linked anywhere.

fmi2_export::export_fmu!(fmi2_example::Example);

//! `FeedbackController.fmu`: the binary of the controller model [`feedback_controller`].
//! Only this crate expands `export_fmu!`, so the model library can be linked anywhere.

fmi2_export::export_fmu!(feedback_controller::FeedbackController);

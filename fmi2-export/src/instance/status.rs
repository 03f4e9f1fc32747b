//! fmi2Status and the failure of a call: its status and the message to log.

use crate::model::ModelError;

/// fmi2Status.
#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
#[repr(C)]
pub enum Status {
    Ok = fmi2_sys::fmi2OK as isize,
    Warning = fmi2_sys::fmi2Warning as isize,
    Discard = fmi2_sys::fmi2Discard as isize,
    Error = fmi2_sys::fmi2Error as isize,
    Fatal = fmi2_sys::fmi2Fatal as isize,
}

/// A failed call: `fmi2Error` plus the message to log (panics, the only `fmi2Fatal`,
/// are caught in `ffi::guarded`). Boxed, so that a [`CallResult`] is two words, returned
/// in registers on the path every call takes.
#[derive(Clone, PartialEq, Debug)]
pub struct Failure(Box<FailureData>);

/// What a [`Failure`] says.
#[derive(Clone, PartialEq, Debug)]
pub struct FailureData {
    pub message: String,
    /// Whether the instance moves to the Error state (model errors), or the call is
    /// merely rejected without effect (argument and state errors).
    pub enter_error_state: bool,
}

impl std::ops::Deref for Failure {
    type Target = FailureData;
    fn deref(&self) -> &FailureData {
        &self.0
    }
}

impl Failure {
    /// A rejected call: no effect, state unchanged.
    #[cold]
    pub fn rejected(message: impl Into<String>) -> Self {
        Failure(Box::new(FailureData {
            message: message.into(),
            enter_error_state: false,
        }))
    }
    /// The model failed: the instance is in the Error state afterwards.
    #[cold]
    pub fn model(e: ModelError) -> Self {
        Self::model_message(e.message().to_owned())
    }
    /// The model failed, with the message to log: the instance is in the Error state
    /// afterwards.
    #[cold]
    pub fn model_message(message: String) -> Self {
        Failure(Box::new(FailureData {
            message,
            enter_error_state: true,
        }))
    }
}

/// The result of a call: a non-error status, or a failure.
pub type CallResult = Result<Status, Failure>;

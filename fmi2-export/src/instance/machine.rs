//! The FMI 2.0 Co-Simulation state machine: the states and, per function, the states
//! it may be called in.

/// The FMI 2.0 Co-Simulation states (spec §4.2.4). `StepInProgress` and `StepCanceled`
/// never occur: fmi2DoStep is synchronous.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepFailed = 8,
    Terminated = 16,
    Error = 32,
    Fatal = 64,
}

impl State {
    pub(crate) const ALL: [State; 7] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
}

/// Allowed-state masks per function (FMI 2.0 §4.2.4 state table).
pub mod mask {
    use super::State::*;
    const S: u8 = 0;
    pub const NOT_FATAL: u8 = S
        | Instantiated as u8
        | InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | Terminated as u8
        | Error as u8;
    pub const ANY: u8 = NOT_FATAL | Fatal as u8;
    pub const SET_DEBUG_LOGGING: u8 = NOT_FATAL;
    pub const SETUP_EXPERIMENT: u8 = Instantiated as u8;
    pub const ENTER_INITIALIZATION_MODE: u8 = Instantiated as u8;
    pub const EXIT_INITIALIZATION_MODE: u8 = InitializationMode as u8;
    pub const TERMINATE: u8 = StepComplete as u8 | StepFailed as u8;
    pub const RESET: u8 = NOT_FATAL;
    pub const GET: u8 = InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | Terminated as u8
        | Error as u8;
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepComplete as u8;
    pub const FMU_STATE: u8 = NOT_FATAL;
    pub const GET_DIRECTIONAL_DERIVATIVE: u8 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u8 = SET;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u8 =
        StepComplete as u8 | StepFailed as u8 | Terminated as u8 | Error as u8;
    pub const DO_STEP: u8 = StepComplete as u8;
    /// fmi2CancelStep is only legal in StepInProgress, which never occurs.
    pub const CANCEL_STEP: u8 = 0;
    pub const GET_STATUS: u8 = StepComplete as u8 | StepFailed as u8 | Terminated as u8;
}

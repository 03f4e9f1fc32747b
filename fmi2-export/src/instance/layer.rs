//! The layer's part of an FMU state: the machine's state and the simulated time.

use super::*;
use crate::time::SimClock;

/// The layer's part of an FMU state.
#[derive(Clone, Copy, PartialEq, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct LayerState {
    pub(crate) state: State,
    pub(crate) clock: SimClock,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    pub(crate) terminated: bool,
}

impl LayerState {
    pub(crate) fn initial() -> Self {
        LayerState {
            state: State::Instantiated,
            clock: SimClock::new(0.0),
            start_time: 0.0,
            stop_time: None,
            terminated: false,
        }
    }
}

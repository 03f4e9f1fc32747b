//! Which FMI standard's C interface an instance was made through: one binary serves
//! FMI 2.0 and FMI 3.0 from the same model and the same checks, and this is all that
//! differs in what the checks say (the names of functions, types and states).

use super::State;
use model_description::VarKind;

/// The C interface of an instance.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Api {
    Fmi2,
    Fmi3,
}

impl Api {
    /// `"fmi2"` or `"fmi3"`: the prefix of every function name.
    pub fn prefix(self) -> &'static str {
        match self {
            Api::Fmi2 => "fmi2",
            Api::Fmi3 => "fmi3",
        }
    }

    /// The type a variable is declared with, as this standard names it.
    pub fn type_name(self, kind: &VarKind) -> &'static str {
        match self {
            Api::Fmi2 => kind.type_name(),
            Api::Fmi3 => kind.fmi3_type_name(),
        }
    }

    /// The suffix of the get/set functions that serve a variable: `Real`/`Integer` in
    /// FMI 2.0 (an enumeration travels as Integer), `Float64`/`Int32` in FMI 3.0 (an
    /// enumeration as Int64).
    pub fn accessor(self, kind: &VarKind) -> &'static str {
        match (self, kind) {
            (Api::Fmi2, VarKind::Real { .. }) => "Real",
            (Api::Fmi2, VarKind::Integer { .. } | VarKind::Enumeration { .. }) => "Integer",
            (Api::Fmi3, VarKind::Real { .. }) => "Float64",
            (Api::Fmi3, VarKind::Integer { .. }) => "Int32",
            (Api::Fmi3, VarKind::Enumeration { .. }) => "Int64",
            (_, VarKind::Boolean { .. }) => "Boolean",
            (_, VarKind::String { .. }) => "String",
        }
    }

    /// A state as this standard names it. FMI 3.0 has no StepComplete/StepFailed: both
    /// are its Step Mode, the second after fmi3DoStep asked to terminate.
    pub fn state_name(self, s: State) -> &'static str {
        match (self, s) {
            (Api::Fmi3, State::StepComplete) => "StepMode",
            (Api::Fmi3, State::StepFailed) => "StepMode (after terminateSimulation)",
            (_, State::Instantiated) => "Instantiated",
            (_, State::InitializationMode) => "InitializationMode",
            (_, State::StepComplete) => "StepComplete",
            (_, State::StepFailed) => "StepFailed",
            (_, State::Terminated) => "Terminated",
            (_, State::Error) => "Error",
            (_, State::Fatal) => "Fatal",
        }
    }

    /// The states of a mask, for messages.
    pub fn state_names(self, mask: u8) -> String {
        let v: Vec<&str> = State::ALL
            .iter()
            .filter(|s| mask & **s as u8 != 0)
            .map(|s| self.state_name(*s))
            .collect();
        if v.is_empty() {
            "none (never allowed in this FMU)".into()
        } else {
            v.join(", ")
        }
    }

    /// The C type of an FMU state: `fmi2FMUstate` or `fmi3FMUState`.
    pub fn fmu_state_type(self) -> &'static str {
        match self {
            Api::Fmi2 => "fmi2FMUstate",
            Api::Fmi3 => "fmi3FMUState",
        }
    }
}

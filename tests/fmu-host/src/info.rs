//! What the cycles need to know of an FMU, read from its modelDescription.xml: the
//! variables they set and read.

use anyhow::{bail, Result};
use model_description::{Causality, ModelDescription, VarKind, Variability};

pub type Vr = u32;

/// A value the cycles write with fmi2Set*.
#[derive(Clone, Debug)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// What the cycles need from modelDescription.xml.
#[derive(Debug)]
pub struct FmuInfo {
    pub model_name: String,
    /// The default experiment's step size \[s\].
    pub step: f64,
    pub can_get_set_state: bool,
    pub can_serialize_state: bool,
    /// Parameters with a start value: set back to it in Instantiated (exercises the setters).
    pub parameters: Vec<(Vr, Value)>,
    /// Real inputs: (vr, start, whether min/max bound it). Unbounded ones get a varying
    /// value each step, bounded ones their start (an out-of-range input is an error).
    pub real_inputs: Vec<(Vr, f64, bool)>,
    pub real_outputs: Vec<Vr>,
    /// Integer and enumeration outputs.
    pub integer_outputs: Vec<Vr>,
    pub boolean_outputs: Vec<Vr>,
    /// A value reference no variable has.
    pub unknown_vr: Vr,
}

/// Classifies the variables of `md`.
pub fn read(md: &ModelDescription) -> Result<FmuInfo> {
    let mut info = FmuInfo {
        model_name: md.model_name.clone(),
        step: md.default_experiment.as_ref().map_or(1e-6, |d| d.step_size),
        can_get_set_state: md.co_simulation.can_get_and_set_fmu_state,
        can_serialize_state: md.co_simulation.can_serialize_fmu_state,
        parameters: Vec::new(),
        real_inputs: Vec::new(),
        real_outputs: Vec::new(),
        integer_outputs: Vec::new(),
        boolean_outputs: Vec::new(),
        unknown_vr: md
            .variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap_or(0)
            + 1000,
    };
    for v in &md.variables {
        let vr = v.value_reference;
        match (v.causality, &v.kind) {
            (Causality::Parameter, kind) if v.variability != Variability::Constant => {
                let value = match kind {
                    VarKind::Real { start: Some(x), .. } => Some(Value::Real(*x)),
                    VarKind::Integer { start: Some(x), .. }
                    | VarKind::Enumeration { start: Some(x), .. } => Some(Value::Integer(*x)),
                    VarKind::Boolean { start: Some(x) } => Some(Value::Boolean(*x)),
                    _ => None,
                };
                info.parameters.extend(value.map(|x| (vr, x)));
            }
            (
                Causality::Input,
                VarKind::Real {
                    start, min, max, ..
                },
            ) => {
                info.real_inputs
                    .push((vr, start.unwrap_or(0.0), min.is_some() || max.is_some()));
            }
            (Causality::Output, VarKind::Real { .. }) => info.real_outputs.push(vr),
            (Causality::Output, VarKind::Integer { .. } | VarKind::Enumeration { .. }) => {
                info.integer_outputs.push(vr)
            }
            (Causality::Output, VarKind::Boolean { .. }) => info.boolean_outputs.push(vr),
            _ => {}
        }
    }
    if info.real_outputs.is_empty() {
        bail!("{} declares no Real output to read", info.model_name);
    }
    Ok(info)
}

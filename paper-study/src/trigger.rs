//! The run summary's word on the feedback: when the controller triggered, how long the
//! atom stayed after it and how often the drive switched, for a system whose component
//! has the controller's `triggered`, `trigger_time` and `switch_count` outputs. A system
//! without one gets no word about triggers.

use composer::run::{EndReport, RunSummary};
use cosim_master::{Kind, Master, MasterError, Value};
use cosim_system::System;
use model_description::Causality;

/// The controller's trigger as it stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// When it triggered \[s\], if it has.
    pub trigger_time: Option<f64>,
    /// The level changes after the trigger, if it has triggered.
    pub switches_after_trigger: Option<i32>,
}

/// The trigger of the first component with the controller's outputs, or `None` if no
/// component has them.
pub fn read(system: &System, master: &mut Master) -> Result<Option<Reading>, MasterError> {
    for (ci, c) in system.components.iter().enumerate() {
        let out = |name: &str| {
            c.model
                .variable_named(name)
                .filter(|v| v.causality == Causality::Output)
                .map(|v| (v.value_reference, Kind::of(&v.kind)))
        };
        let (Some(triggered), Some(time), Some(count)) =
            (out("triggered"), out("trigger_time"), out("switch_count"))
        else {
            continue;
        };
        let mut reading = Reading {
            trigger_time: None,
            switches_after_trigger: None,
        };
        if master.get(ci, triggered.0, triggered.1)? == Value::Boolean(true) {
            if let Value::Real(t0) = master.get(ci, time.0, time.1)? {
                reading.trigger_time = Some(t0);
                if let Value::Integer(n) = master.get(ci, count.0, count.1)? {
                    // The trigger's own exlo -> high change is not a switch of the strategy.
                    reading.switches_after_trigger = Some(n - 1);
                }
            }
        }
        return Ok(Some(reading));
    }
    Ok(None)
}

/// The [`EndReport`] of the trigger: `triggered at 273.415 µs, dwell 1.2 ms, 3 switches
/// after the trigger`, or `no trigger`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Trigger;

impl EndReport for Trigger {
    fn report(
        &self,
        system: &System,
        master: &mut Master,
        summary: &RunSummary,
    ) -> Result<Option<String>, MasterError> {
        let seconds = readable::seconds;
        let Some(reading) = read(system, master)? else {
            return Ok(None);
        };
        let Some(t0) = reading.trigger_time else {
            return Ok(Some("no trigger".into()));
        };
        let mut note = format!(
            "triggered at {}, dwell {}",
            seconds(t0),
            seconds(summary.end_time - t0)
        );
        if summary.ended_by.is_none() {
            note.push_str(" (still trapped at the stop time)");
        }
        if let Some(s) = reading.switches_after_trigger {
            let plural = if s == 1 { "" } else { "es" };
            note.push_str(&format!(", {s} switch{plural} after the trigger"));
        }
        Ok(Some(note))
    }
}

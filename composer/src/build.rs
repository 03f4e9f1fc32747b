//! A system's master: every component instantiated from its FMU with the system's start
//! values, the connections typed, the experiment's integer ticks.

use crate::run::RunError;
use cosim_master::fmus::FmuCache;
use cosim_master::{Component, Connection, Experiment, Kind, Master, Scheme, Slave};
use cosim_system::System;

/// Builds the master of `system`: every component instantiated from `cache` with its start
/// values set, the connections typed, the experiment's integer ticks.
pub fn build(system: &System, cache: &mut FmuCache, scheme: Scheme) -> Result<Master, RunError> {
    let slaves = instantiate(system, cache)?;
    Ok(assemble(system, slaves, scheme))
}

/// Every component of `system` instantiated from `cache` with its start values set, in
/// the stepping order (the first half of [`build`]).
pub fn instantiate(system: &System, cache: &mut FmuCache) -> Result<Vec<Box<dyn Slave>>, RunError> {
    let mut slaves = Vec::with_capacity(system.components.len());
    for c in &system.components {
        let fmu = cache.get(&c.fmu)?;
        if fmu.token() != c.guid {
            return Err(RunError::Mismatch {
                component: c.name.clone(),
                message: format!(
                    "{} changed since the system was checked (GUID {} now, {} then); run again",
                    c.fmu.display(),
                    fmu.token(),
                    c.guid
                ),
            });
        }
        let mut slave = fmu
            .slave(&c.name)
            .map_err(|message| RunError::Instantiate {
                component: c.name.clone(),
                message,
            })?;
        for sv in &c.start_values {
            slave
                .set(sv.value_reference, &sv.value)
                .map_err(|e| RunError::StartValue {
                    component: c.name.clone(),
                    variable: sv.name.clone(),
                    message: format!(
                        "{}{}",
                        e.message,
                        e.last_log.map_or(String::new(), |l| format!(" ({l})"))
                    ),
                })?;
        }
        slaves.push(slave);
    }
    Ok(slaves)
}

/// The master of `system` over `slaves`, one per component in the stepping order (the
/// second half of [`build`]): the connections typed, the experiment's integer ticks.
pub fn assemble(system: &System, slaves: Vec<Box<dyn Slave>>, scheme: Scheme) -> Master {
    assert_eq!(
        slaves.len(),
        system.components.len(),
        "one slave per component"
    );
    let components = system
        .components
        .iter()
        .zip(slaves)
        .map(|(c, slave)| Component {
            name: c.name.clone(),
            slave,
        })
        .collect();
    let connections = system
        .connections
        .iter()
        .map(|c| {
            let v = system.components[c.from.component]
                .model
                .variable(c.from.value_reference)
                .expect("a resolved connection names a variable of its FMU");
            Connection {
                from: (c.from.component, c.from.value_reference),
                to: (c.to.component, c.to.value_reference),
                kind: Kind::of(&v.kind),
            }
        })
        .collect();
    let e = system.experiment;
    Master::new(
        components,
        connections,
        scheme,
        Experiment {
            start: e.start_time,
            stop: e.stop_time,
            step: e.interval,
            tolerance: e.tolerance,
        },
    )
}

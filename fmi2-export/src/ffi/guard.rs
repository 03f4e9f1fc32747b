//! The panic guard and the allowed-state check around every instance function.

use crate::instance::{Failure, Instance, State, Status, INSTANCE_MAGIC};
use crate::model::Model;
use fmi2_sys::{fmi2Component, fmi2Status};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The text of a panic payload.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(non-string panic payload)".into())
}

/// Resolves the component pointer, checks the state mask and runs `f` under a panic
/// guard; logs failures. This is the single path of every instance function.
///
/// # Safety
/// `c` is null or a pointer returned by `fmi2Instantiate` for the same `M` and not freed.
pub unsafe fn guarded<M: Model>(
    c: fmi2Component,
    fname: &str,
    allowed: u8,
    f: impl FnOnce(&mut Instance<M>) -> Result<Status, Failure>,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return Status::Error as fmi2Status;
    };
    let state = inst.state();
    if allowed & state as u8 == 0 {
        inst.log.error(&format!(
            "{fname} is not allowed in state {} (allowed in: {})",
            inst.api.state_name(state),
            inst.api.state_names(allowed)
        ));
        return Status::Error as fmi2Status;
    }
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(Ok(s)) => s as fmi2Status,
        Ok(Err(failure)) => {
            inst.log.error(&format!("{fname}: {}", failure.message));
            if failure.enter_error_state {
                inst.set_state(State::Error);
            }
            Status::Error as fmi2Status
        }
        Err(p) => {
            inst.set_state(State::Fatal);
            inst.log.log(
                Status::Fatal,
                "logStatusFatal",
                &format!(
                    "{fname}: the model panicked: {}; this instance is unusable now, free it \
                     with {}FreeInstance",
                    panic_message(&*p),
                    inst.api.prefix()
                ),
            );
            Status::Fatal as fmi2Status
        }
    }
}

/// The instance behind a component pointer, or `None` for NULL and foreign pointers.
///
/// # Safety
/// As for [`guarded`].
pub unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: non-null; the importer passes back the pointer fmi2Instantiate returned.
    // The magic check (offset 0, `repr(C)`) catches stale or foreign pointers in the
    // common case of freed or unrelated memory that is still mapped.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
}

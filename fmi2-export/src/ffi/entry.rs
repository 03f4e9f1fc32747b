//! The 34 entry points, one per FMI 2.0 function, named after the fields of
//! [`fmi2_sys::Fmi2Functions`] and with the signatures of [`fmi2_sys::fmi2_functions!`]:
//! the `extern "C"` thunks of [`export_fmu!`](crate::export_fmu) call exactly these.
//!
//! # Safety
//! Every `unsafe fn` here requires the FMI 2.0 calling convention of the function it
//! implements: `c` is null or an instance this FMU returned and did not free, pointers
//! are null or valid for the element counts passed with them, strings NUL-terminated.

use super::args::{slice_arg, str_arg};
use super::guard::{guarded, panic_message};
use super::values::{self, Boolean, Integer, Real, Str};
use crate::instance::{mask, Api, Failure, Instance, LogTarget, Sink, Status, Stepped};
use crate::model::{InstanceContext, Model};
use fmi2_sys::*;
use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};

pub fn get_types_platform<M: Model>() -> fmi2String {
    fmi2TypesPlatform.as_ptr()
}

pub fn get_version<M: Model>() -> fmi2String {
    fmi2Version.as_ptr()
}

/// fmi2Instantiate.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    callbacks: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: the importer passes null or a valid fmi2CallbackFunctions; we copy the
    // two fields we keep, so its lifetime does not matter afterwards.
    let (logger, env) = match unsafe { callbacks.as_ref() } {
        Some(cb) => (cb.logger, cb.componentEnvironment),
        None => (None, std::ptr::null_mut()),
    };
    // SAFETY: null or NUL-terminated strings, per the FMI calling convention.
    let name = unsafe { str_arg(instance_name) }
        .map(|s| s.into_owned())
        .unwrap_or_default();
    // SAFETY: as above.
    let guid = unsafe { str_arg(guid) }.map(|s| s.into_owned());
    // SAFETY: as above.
    let resources_uri = unsafe { str_arg(resource_location) }.map(|s| s.into_owned());
    let log = LogTarget::new(logger.map(Sink::Fmi2), env, &name, logging_on != 0);
    let result = catch_unwind(AssertUnwindSafe(move || {
        if fmu_type != fmi2CoSimulation {
            log.error(&format!(
                "fmi2Instantiate: fmuType = {fmu_type} is not supported: this FMU only \
                 implements Co-Simulation (fmi2CoSimulation = 1)"
            ));
            return std::ptr::null_mut();
        }
        let Some(guid) = guid else {
            log.error("fmi2Instantiate: fmuGUID is NULL; pass the guid of modelDescription.xml");
            return std::ptr::null_mut();
        };
        let resources = resources_uri.as_deref().and_then(super::resource_path);
        if resources.is_none() {
            if let Some(uri) = &resources_uri {
                log.log(
                    Status::Ok,
                    "logEvents",
                    &format!("fmuResourceLocation {uri:?} is not a file: URI; no resources"),
                );
            }
        }
        let ctx = InstanceContext {
            instance_name: name,
            resources,
        };
        match Instance::<M>::new(&guid, ctx, log, Api::Fmi2) {
            Ok(inst) => Box::into_raw(inst) as fmi2Component,
            Err((log, message)) => {
                log.error(&format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    match result {
        Ok(c) => c,
        Err(p) => {
            let log = LogTarget::new(logger.map(Sink::Fmi2), env, "", false);
            log.log(
                Status::Fatal,
                "logStatusFatal",
                &format!(
                    "fmi2Instantiate: the model panicked: {}",
                    panic_message(&*p)
                ),
            );
            std::ptr::null_mut()
        }
    }
}

/// fmi2FreeInstance: allowed in every state (even Fatal), so no instance leaks. The FMU
/// states the importer did not free go with the instance.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: forwarded contract; the magic check rejects foreign pointers.
    if unsafe { super::guard::instance::<M>(c) }.is_none() {
        return;
    }
    // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed exactly once
    // (the magic is cleared before the memory is released).
    let mut inst = unsafe { Box::from_raw(c as *mut Instance<M>) };
    inst.magic = 0;
    // The model's Drop could panic; never let that unwind into the host.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(inst)));
}

/// fmi2SetDebugLogging.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `n` category pointers, per the FMI calling convention.
    let cats = unsafe { slice_arg(categories, n) };
    let cats: Option<Vec<String>> = cats.map(|cs| {
        cs.iter()
            // SAFETY: each entry is a NUL-terminated string (or null, skipped).
            .filter_map(|p| unsafe { str_arg(*p) }.map(|s| s.into_owned()))
            .collect()
    });
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            c,
            "fmi2SetDebugLogging",
            mask::SET_DEBUG_LOGGING,
            |inst| match &cats {
                None => Err(Failure::rejected("categories is NULL but nCategories > 0")),
                Some(cats) => inst.set_debug_logging(logging_on != 0, cats),
            },
        )
    }
}

/// fmi2SetupExperiment.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            inst.log_call(|| {
                format!(
                    "fmi2SetupExperiment(startTime={start_time}, stopTime={})",
                    if stop_time_defined != 0 {
                        stop_time.to_string()
                    } else {
                        "undefined".into()
                    }
                )
            });
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
        })
    }
}

/// The calls with no argument but the instance, and the unsupported calls: their entry
/// points, each forwarding to the one generic function of its kind.
macro_rules! forward {
    ($(simple $fn:ident $name:literal $mask:ident;)* $(unsupported $ufn:ident $uname:literal $umask:ident $why:literal ($($arg:ident: $t:ty),*);)*) => {
        $(
            #[doc = concat!("`", $name, "`.")]
            pub unsafe fn $fn<M: Model>(c: fmi2Component) -> fmi2Status {
                // SAFETY: forwarded contract.
                unsafe {
                    guarded::<M>(c, $name, mask::$mask, |inst| {
                        inst.log_call(|| format!("{}()", $name));
                        inst.$fn()
                    })
                }
            }
        )*
        $(
            #[doc = concat!("`", $uname, "`: not supported, ", $why, ".")]
            pub unsafe fn $ufn<M: Model>(c: fmi2Component, $(_: $t),*) -> fmi2Status {
                // SAFETY: forwarded contract.
                unsafe {
                    guarded::<M>(c, $uname, mask::$umask, |_| {
                        Err(Failure::rejected(format!("not supported: {}", $why)))
                    })
                }
            }
        )*
    };
}

forward! {
    simple enter_initialization_mode "fmi2EnterInitializationMode" ENTER_INITIALIZATION_MODE;
    simple exit_initialization_mode "fmi2ExitInitializationMode" EXIT_INITIALIZATION_MODE;
    simple terminate "fmi2Terminate" TERMINATE;
    simple reset "fmi2Reset" RESET;
    unsupported get_directional_derivative "fmi2GetDirectionalDerivative"
        GET_DIRECTIONAL_DERIVATIVE "providesDirectionalDerivative is false" (
        u: *const fmi2ValueReference, nu: usize, z: *const fmi2ValueReference, nz: usize,
        dv: *const fmi2Real, dz: *mut fmi2Real
    );
    unsupported set_real_input_derivatives "fmi2SetRealInputDerivatives"
        SET_REAL_INPUT_DERIVATIVES "canInterpolateInputs is false" (
        vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *const fmi2Real
    );
    unsupported get_real_output_derivatives "fmi2GetRealOutputDerivatives"
        GET_REAL_OUTPUT_DERIVATIVES "maxOutputDerivativeOrder is 0" (
        vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *mut fmi2Real
    );
    unsupported cancel_step "fmi2CancelStep" CANCEL_STEP
        "fmi2DoStep is synchronous, no step is ever in progress" ();
}

/// The get/set entry points, one instance each of the generic [`values::get`] and
/// [`values::set`].
macro_rules! value_calls {
    ($($get:ident $set:ident $ty:ty, $c:ty;)*) => {
        $(
            #[doc = concat!("`", stringify!($get), "` for ", stringify!($ty), " variables.")]
            pub unsafe fn $get<M: Model>(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *mut $c,
            ) -> fmi2Status {
                // SAFETY: forwarded contract.
                unsafe { values::get::<M, $ty>(c, vr, n, value) }
            }
            #[doc = concat!("`", stringify!($set), "` for ", stringify!($ty), " variables.")]
            pub unsafe fn $set<M: Model>(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                value: *const $c,
            ) -> fmi2Status {
                // SAFETY: forwarded contract.
                unsafe { values::set::<M, $ty>(c, vr, n, value) }
            }
        )*
    };
}

value_calls! {
    get_real set_real Real, fmi2Real;
    get_integer set_integer Integer, fmi2Integer;
    get_boolean set_boolean Boolean, fmi2Boolean;
    get_string set_string Str, fmi2String;
}

/// The six FMU-state entry points: [`super::fmu_state`]'s functions, called as FMI 2.0.
macro_rules! fmu_state_calls {
    ($($fn:ident ($($arg:ident: $t:ty),*);)*) => {
        $(
            #[doc = concat!("The FMI 2.0 entry of [`super::fmu_state::", stringify!($fn), "`].")]
            pub unsafe fn $fn<M: Model>(c: fmi2Component, $($arg: $t),*) -> fmi2Status {
                // SAFETY: forwarded contract.
                unsafe { super::fmu_state::$fn::<M>(Api::Fmi2, c, $($arg),*) }
            }
        )*
    };
}

fmu_state_calls! {
    get_fmu_state(state: *mut fmi2FMUstate);
    set_fmu_state(state: fmi2FMUstate);
    free_fmu_state(state: *mut fmi2FMUstate);
    serialized_fmu_state_size(state: fmi2FMUstate, size: *mut usize);
}

/// fmi2SerializeFMUstate.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: forwarded contract (an fmi2Byte is a byte).
    unsafe { super::fmu_state::serialize_fmu_state::<M>(Api::Fmi2, c, state, buf.cast(), size) }
}

/// fmi2DeSerializeFMUstate.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: forwarded contract (an fmi2Byte is a byte).
    unsafe { super::fmu_state::deserialize_fmu_state::<M>(Api::Fmi2, c, buf.cast(), size, state) }
}

/// fmi2DoStep.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi2DoStep", mask::DO_STEP, |inst| {
            inst.log_call(|| {
                format!("fmi2DoStep(currentCommunicationPoint={t:e}, communicationStepSize={h:e})")
            });
            match inst.do_step(t, h)? {
                Stepped::Reached => Ok(Status::Ok),
                Stepped::Terminated { at } => {
                    inst.log.log(
                        Status::Discard,
                        "logStatusDiscard",
                        &format!(
                            "the model ended the simulation at t = {at:e} s (fmi2Terminated is \
                             true, fmi2LastSuccessfulTime = {at:e} s)"
                        ),
                    );
                    Ok(Status::Discard)
                }
            }
        })
    }
}

/// The fmi2Get*Status functions: what is available is answered, the rest is fmi2Discard.
///
/// # Safety
/// As for `guarded`; `value` is null or writable.
unsafe fn status<M: Model, T>(
    c: fmi2Component,
    fname: &str,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, fname, mask::GET_STATUS, |inst| {
            if value.is_null() {
                return Err(Failure::rejected("value is NULL"));
            }
            match answer(inst, kind) {
                Some(v) => {
                    *value = v;
                    Ok(Status::Ok)
                }
                None => {
                    inst.log.log(
                        Status::Discard,
                        "logStatusDiscard",
                        &format!("{fname}: status kind {kind} is not available from this FMU"),
                    );
                    Ok(Status::Discard)
                }
            }
        })
    }
}

/// fmi2GetStatus: fmi2DoStepStatus is Discard after the model ended the run.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        status::<M, _>(c, "fmi2GetStatus", kind, value, |inst, kind| {
            let s = if inst.terminated() {
                Status::Discard
            } else {
                Status::Ok
            };
            (kind == fmi2DoStepStatus).then_some(s as fmi2Status)
        })
    }
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        status::<M, _>(c, "fmi2GetRealStatus", kind, value, |inst, kind| {
            (kind == fmi2LastSuccessfulTime).then(|| inst.last_successful_time())
        })
    }
}

/// fmi2GetIntegerStatus: no kind applies.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { status::<M, _>(c, "fmi2GetIntegerStatus", kind, value, |_, _| None) }
}

/// fmi2GetBooleanStatus: fmi2Terminated.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        status::<M, _>(c, "fmi2GetBooleanStatus", kind, value, |inst, kind| {
            (kind == fmi2Terminated).then(|| c_int::from(inst.terminated()))
        })
    }
}

/// fmi2GetStringStatus: fmi2PendingStatus never applies (fmi2DoStep is synchronous).
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { status::<M, _>(c, "fmi2GetStringStatus", kind, value, |_, _| None) }
}

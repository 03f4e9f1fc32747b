//! The 75 entry points, one per FMI 3.0 function, named after the fields of
//! [`fmi3_sys::Fmi3Functions`] and with the signatures of [`fmi3_sys::fmi3_functions!`]:
//! the `extern "C"` thunks of [`export_fmu!`](crate::export_fmu) call exactly these.
//!
//! # Safety
//! Every `unsafe fn` here requires the FMI 3.0 calling convention of the function it
//! implements: `instance` is null or an instance this FMU returned and did not free,
//! pointers are null or valid for the element counts passed with them, strings
//! NUL-terminated.

use crate::values::*;
use fmi2_export::core::{fmu_state, get, set};
use fmi2_export::core::{
    guarded, mask, panic_message, slice_arg, str_arg, Api, Failure, FmiType, Instance, LogTarget,
    Sink, Status, Stepped,
};
use fmi2_export::{InstanceContext, Model};
use fmi3_sys::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub fn get_version<M: Model>() -> *const fmi3Char {
    fmi3Version.as_ptr()
}

/// fmi3SetDebugLogging.
pub unsafe fn set_debug_logging<M: Model>(
    instance: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: `n` category pointers, per the FMI calling convention.
    let cats: Option<Vec<String>> = unsafe { slice_arg(categories, n) }.map(|cs| {
        cs.iter()
            // SAFETY: each entry is a NUL-terminated string (or null, skipped).
            .filter_map(|p| unsafe { str_arg(*p) }.map(|s| s.into_owned()))
            .collect()
    });
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            instance,
            "fmi3SetDebugLogging",
            mask::SET_DEBUG_LOGGING,
            |inst| match &cats {
                None => Err(Failure::rejected("categories is NULL but nCategories > 0")),
                Some(cats) => inst.set_debug_logging(logging_on != 0, cats),
            },
        )
    }
}

/// The resources folder from fmi3Instantiate*'s `resourcePath`: a native path (FMI 3.0
/// §2.3.1), though a `file:` URI, as FMI 2.0 passed it, is understood too.
fn resources(path: Option<&str>) -> Option<PathBuf> {
    let path = path?;
    if path.starts_with("file:") {
        return fmi2_export::core::resource_path(path);
    }
    (!path.is_empty()).then(|| PathBuf::from(path))
}

/// fmi3InstantiateCoSimulation. Event Mode and early return are declined (the
/// modelDescription says so): an importer asking for them gets an FMU that never signals
/// an event and never returns early, which the standard allows.
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    _event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    _n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // SAFETY: null or NUL-terminated strings, per the FMI calling convention.
    let name = unsafe { str_arg(instance_name) }
        .map(|s| s.into_owned())
        .unwrap_or_default();
    // SAFETY: as above.
    let token = unsafe { str_arg(instantiation_token) }.map(|s| s.into_owned());
    // SAFETY: as above.
    let resource_path = unsafe { str_arg(resource_path) }.map(|s| s.into_owned());
    let sink = log_message.map(Sink::Fmi3);
    let log = LogTarget::new(sink, instance_environment, &name, logging_on != 0);
    let result = catch_unwind(AssertUnwindSafe(move || {
        let Some(token) = token else {
            log.error(
                "fmi3InstantiateCoSimulation: instantiationToken is NULL; pass the \
                 instantiationToken of modelDescription.xml",
            );
            return std::ptr::null_mut();
        };
        let ctx = InstanceContext {
            instance_name: name,
            resources: resources(resource_path.as_deref()),
        };
        match Instance::<M>::new(&token, ctx, log, Api::Fmi3) {
            Ok(inst) => Box::into_raw(inst) as fmi3Instance,
            Err((log, message)) => {
                log.error(&format!("fmi3InstantiateCoSimulation: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    result.unwrap_or_else(|p| {
        LogTarget::new(sink, instance_environment, "", false).log(
            Status::Fatal,
            "logStatusFatal",
            &format!(
                "fmi3InstantiateCoSimulation: the model panicked: {}",
                panic_message(&*p)
            ),
        );
        std::ptr::null_mut()
    })
}

/// The interfaces this FMU does not implement: logged through the importer's logger,
/// NULL returned.
fn not_implemented(
    fname: &str,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    LogTarget::new(log_message.map(Sink::Fmi3), env, "", false).error(&format!(
        "{fname}: this FMU implements Co-Simulation only (modelDescription.xml has no \
         <ModelExchange> or <ScheduledExecution>); use fmi3InstantiateCoSimulation"
    ));
    std::ptr::null_mut()
}

/// fmi3InstantiateModelExchange: not implemented (Co-Simulation only).
pub unsafe fn instantiate_model_exchange<M: Model>(
    _instance_name: fmi3String,
    _instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    not_implemented(
        "fmi3InstantiateModelExchange",
        instance_environment,
        log_message,
    )
}

/// fmi3InstantiateScheduledExecution: not implemented (Co-Simulation only).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    _instance_name: fmi3String,
    _instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock_preemption: fmi3LockPreemptionCallback,
    _unlock_preemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    not_implemented(
        "fmi3InstantiateScheduledExecution",
        instance_environment,
        log_message,
    )
}

/// fmi3FreeInstance: allowed in every state (even Fatal), so no instance leaks.
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // The FMI 2.0 entry does exactly this (the instance is the same type).
    // SAFETY: forwarded contract.
    unsafe { fmi2_export::ffi::entry::free_instance::<M>(c) }
}

/// fmi3EnterInitializationMode: the experiment's times (FMI 2.0's fmi2SetupExperiment)
/// and the mode in one call.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(
            c,
            "fmi3EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
            |inst| {
                inst.log_call(|| {
                    format!(
                        "fmi3EnterInitializationMode(startTime={start_time}, stopTime={})",
                        if stop_time_defined != 0 {
                            stop_time.to_string()
                        } else {
                            "undefined".into()
                        }
                    )
                });
                inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))?;
                inst.enter_initialization_mode()
            },
        )
    }
}

/// The calls with no argument but the instance.
macro_rules! simple {
    ($($fn:ident $name:literal $mask:ident;)*) => {
        $(
            #[doc = concat!("`", $name, "`.")]
            pub unsafe fn $fn<M: Model>(c: fmi3Instance) -> fmi3Status {
                // SAFETY: forwarded contract.
                unsafe {
                    guarded::<M>(c, $name, mask::$mask, |inst| {
                        inst.log_call(|| format!("{}()", $name));
                        inst.$fn()
                    })
                }
            }
        )*
    };
}

simple! {
    exit_initialization_mode "fmi3ExitInitializationMode" EXIT_INITIALIZATION_MODE;
    terminate "fmi3Terminate" TERMINATE;
    reset "fmi3Reset" RESET;
}

/// The calls of the capabilities this FMU declines: each logs why and answers
/// fmi3Error, in any state but Fatal.
macro_rules! declined {
    ($($fn:ident $name:literal $why:literal ($($arg:ident: $t:ty),*);)*) => {
        $(
            #[doc = concat!("`", $name, "`: not supported, ", $why, ".")]
            pub unsafe fn $fn<M: Model>(c: fmi3Instance, $(_: $t),*) -> fmi3Status {
                // SAFETY: forwarded contract.
                unsafe {
                    guarded::<M>(c, $name, mask::NOT_FATAL, |_| {
                        Err(Failure::rejected(format!("not supported: {}", $why)))
                    })
                }
            }
        )*
    };
}

declined! {
    enter_event_mode "fmi3EnterEventMode" "hasEventMode is false: this FMU has no events" ();
    get_number_of_variable_dependencies "fmi3GetNumberOfVariableDependencies"
        "the dependencies are those of <ModelStructure> (providesPerElementDependencies is false)"
        (vr: fmi3ValueReference, n: *mut usize);
    get_variable_dependencies "fmi3GetVariableDependencies"
        "the dependencies are those of <ModelStructure> (providesPerElementDependencies is false)"
        (dependent: fmi3ValueReference, a: *mut usize, b: *mut fmi3ValueReference,
         d: *mut usize, k: *mut fmi3DependencyKind, n: usize);
    get_directional_derivative "fmi3GetDirectionalDerivative"
        "providesDirectionalDerivatives is false"
        (u: *const fmi3ValueReference, nu: usize, k: *const fmi3ValueReference, nk: usize,
         s: *const fmi3Float64, ns: usize, o: *mut fmi3Float64, no: usize);
    get_adjoint_derivative "fmi3GetAdjointDerivative" "providesAdjointDerivatives is false"
        (u: *const fmi3ValueReference, nu: usize, k: *const fmi3ValueReference, nk: usize,
         s: *const fmi3Float64, ns: usize, o: *mut fmi3Float64, no: usize);
    enter_configuration_mode "fmi3EnterConfigurationMode" "this FMU has no structural parameters" ();
    exit_configuration_mode "fmi3ExitConfigurationMode" "this FMU has no structural parameters" ();
    get_interval_decimal "fmi3GetIntervalDecimal" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, i: *mut fmi3Float64, q: *mut fmi3IntervalQualifier);
    get_interval_fraction "fmi3GetIntervalFraction" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, c: *mut fmi3UInt64, r: *mut fmi3UInt64,
         q: *mut fmi3IntervalQualifier);
    get_shift_decimal "fmi3GetShiftDecimal" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, s: *mut fmi3Float64);
    get_shift_fraction "fmi3GetShiftFraction" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, c: *mut fmi3UInt64, r: *mut fmi3UInt64);
    set_interval_decimal "fmi3SetIntervalDecimal" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, i: *const fmi3Float64);
    set_interval_fraction "fmi3SetIntervalFraction" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, c: *const fmi3UInt64, r: *const fmi3UInt64);
    set_shift_decimal "fmi3SetShiftDecimal" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, s: *const fmi3Float64);
    set_shift_fraction "fmi3SetShiftFraction" "this FMU has no clocks"
        (vr: *const fmi3ValueReference, n: usize, c: *const fmi3UInt64, r: *const fmi3UInt64);
    evaluate_discrete_states "fmi3EvaluateDiscreteStates"
        "providesEvaluateDiscreteStates is false" ();
    update_discrete_states "fmi3UpdateDiscreteStates" "hasEventMode is false: this FMU has no events"
        (a: *mut fmi3Boolean, b: *mut fmi3Boolean, c: *mut fmi3Boolean, d: *mut fmi3Boolean,
         e: *mut fmi3Boolean, f: *mut fmi3Float64);
    enter_continuous_time_mode "fmi3EnterContinuousTimeMode"
        "this FMU implements Co-Simulation only" ();
    completed_integrator_step "fmi3CompletedIntegratorStep"
        "this FMU implements Co-Simulation only"
        (n: fmi3Boolean, e: *mut fmi3Boolean, t: *mut fmi3Boolean);
    set_time "fmi3SetTime" "this FMU implements Co-Simulation only" (t: fmi3Float64);
    set_continuous_states "fmi3SetContinuousStates" "this FMU implements Co-Simulation only"
        (x: *const fmi3Float64, n: usize);
    get_continuous_state_derivatives "fmi3GetContinuousStateDerivatives"
        "this FMU implements Co-Simulation only" (x: *mut fmi3Float64, n: usize);
    get_event_indicators "fmi3GetEventIndicators" "this FMU implements Co-Simulation only"
        (x: *mut fmi3Float64, n: usize);
    get_continuous_states "fmi3GetContinuousStates" "this FMU implements Co-Simulation only"
        (x: *mut fmi3Float64, n: usize);
    get_nominals_of_continuous_states "fmi3GetNominalsOfContinuousStates"
        "this FMU implements Co-Simulation only" (x: *mut fmi3Float64, n: usize);
    get_number_of_event_indicators "fmi3GetNumberOfEventIndicators"
        "this FMU implements Co-Simulation only" (n: *mut usize);
    get_number_of_continuous_states "fmi3GetNumberOfContinuousStates"
        "this FMU implements Co-Simulation only" (n: *mut usize);
    enter_step_mode "fmi3EnterStepMode"
        "hasEventMode is false: the instance is in Step Mode from fmi3ExitInitializationMode on" ();
    get_output_derivatives "fmi3GetOutputDerivatives" "maxOutputDerivativeOrder is 0"
        (vr: *const fmi3ValueReference, n: usize, o: *const fmi3Int32, v: *mut fmi3Float64,
         nv: usize);
    activate_model_partition "fmi3ActivateModelPartition"
        "this FMU implements Co-Simulation only (no Scheduled Execution)"
        (clock: fmi3ValueReference, t: fmi3Float64);
}

/// A get or set of `nValues` values for `nValueReferences` variables: every variable of
/// this FMU is a scalar, so the two must agree.
///
/// # Safety
/// As for `guarded`.
unsafe fn scalars<M: Model>(
    c: fmi3Instance,
    fname: &str,
    nvr: usize,
    n: usize,
) -> Option<fmi3Status> {
    (nvr != n).then(|| {
        // SAFETY: forwarded contract.
        unsafe {
            guarded::<M>(c, fname, mask::NOT_FATAL, |_| {
                Err(Failure::rejected(format!(
                    "nValues = {n} but nValueReferences = {nvr}: every variable of this FMU \
                     is a scalar (one value each)"
                )))
            })
        }
    })
}

/// The get/set entry points of each value type, one instance each of the generic `get`
/// and `set`.
macro_rules! value_calls {
    ($($get:ident $set:ident $ty:ty;)*) => {
        $(
            #[doc = concat!("`fmi3Get` for ", stringify!($ty), " variables.")]
            pub unsafe fn $get<M: Model>(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                values: *mut <$ty as FmiType>::C,
                n: usize,
            ) -> fmi3Status {
                // SAFETY: forwarded contract.
                unsafe {
                    scalars::<M>(c, <$ty as FmiType>::GET, nvr, n)
                        .unwrap_or_else(|| get::<M, $ty>(c, vr, nvr, values))
                }
            }
            #[doc = concat!("`fmi3Set` for ", stringify!($ty), " variables.")]
            pub unsafe fn $set<M: Model>(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                nvr: usize,
                values: *const <$ty as FmiType>::C,
                n: usize,
            ) -> fmi3Status {
                // SAFETY: forwarded contract.
                unsafe {
                    scalars::<M>(c, <$ty as FmiType>::SET, nvr, n)
                        .unwrap_or_else(|| set::<M, $ty>(c, vr, nvr, values))
                }
            }
        )*
    };
}

value_calls! {
    get_float32 set_float32 Float32;
    get_float64 set_float64 Float64;
    get_int8 set_int8 Int8;
    get_uint8 set_uint8 UInt8;
    get_int16 set_int16 Int16;
    get_uint16 set_uint16 UInt16;
    get_int32 set_int32 Int32;
    get_uint32 set_uint32 UInt32;
    get_uint64 set_uint64 UInt64;
    get_boolean set_boolean Boolean;
    get_string set_string Str;
}

/// fmi3GetInt64: the enumerations.
pub unsafe fn get_int64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int64,
    n: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        scalars::<M>(c, Int64::GET, nvr, n).unwrap_or_else(|| get::<M, Int64>(c, vr, nvr, values))
    }
}

/// fmi3SetInt64: the enumerations; a value outside the 32-bit range of every item here
/// is refused before the generic set (which checks the items) sees it.
pub unsafe fn set_int64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int64,
    n: usize,
) -> fmi3Status {
    if let Some(status) = unsafe { scalars::<M>(c, Int64::SET, nvr, n) } {
        return status;
    }
    // SAFETY: `n` values, per the FMI calling convention.
    let outside = unsafe { slice_arg(values, n) }.and_then(|v| {
        v.iter()
            .position(|x| i32::try_from(*x).is_err())
            .map(|i| (i, v[i]))
    });
    if let Some((i, x)) = outside {
        // SAFETY: forwarded contract.
        return unsafe {
            guarded::<M>(c, Int64::SET, mask::SET, |_| {
                Err(Failure::rejected(format!(
                    "value {i} ({x}) is not an item of any enumeration of this FMU (its items \
                     are 32-bit integers)"
                )))
            })
        };
    }
    // SAFETY: forwarded contract.
    unsafe { set::<M, Int64>(c, vr, nvr, values) }
}

/// fmi3GetBinary: no variable is Binary; each value reference is refused with the call
/// that serves it.
pub unsafe fn get_binary<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _sizes: *mut usize,
    values: *mut fmi3Binary,
    n: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        scalars::<M>(c, Binary::GET, nvr, n).unwrap_or_else(|| get::<M, Binary>(c, vr, nvr, values))
    }
}

/// fmi3SetBinary: as [`get_binary`].
pub unsafe fn set_binary<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    _sizes: *const usize,
    values: *const fmi3Binary,
    n: usize,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        scalars::<M>(c, Binary::SET, nvr, n).unwrap_or_else(|| set::<M, Binary>(c, vr, nvr, values))
    }
}

/// fmi3GetClock: no variable is a clock.
pub unsafe fn get_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { get::<M, Clock>(c, vr, nvr, values) }
}

/// fmi3SetClock: no variable is a clock.
pub unsafe fn set_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe { set::<M, Clock>(c, vr, nvr, values) }
}

/// The FMU-state calls: fmi2-export's, named as FMI 3.0.
macro_rules! fmu_state_calls {
    ($($fn:ident ($($arg:ident: $t:ty),*);)*) => {
        $(
            #[doc = concat!("The FMI 3.0 entry of `", stringify!($fn), "`.")]
            pub unsafe fn $fn<M: Model>(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
                // SAFETY: forwarded contract.
                unsafe { fmu_state::$fn::<M>(Api::Fmi3, c, $($arg),*) }
            }
        )*
    };
}

fmu_state_calls! {
    get_fmu_state(state: *mut fmi3FMUState);
    set_fmu_state(state: fmi3FMUState);
    free_fmu_state(state: *mut fmi3FMUState);
    serialized_fmu_state_size(state: fmi3FMUState, size: *mut usize);
    serialize_fmu_state(state: fmi3FMUState, buf: *mut fmi3Byte, size: usize);
    deserialize_fmu_state(buf: *const fmi3Byte, size: usize, state: *mut fmi3FMUState);
}

/// Writes `value` through an out-argument the importer may have left NULL.
///
/// # Safety
/// `p` is null or valid for a write of `T`.
unsafe fn put<T>(p: *mut T, value: T) {
    if !p.is_null() {
        // SAFETY: non-null, valid per the contract.
        unsafe { p.write(value) }
    }
}

/// fmi3DoStep: a model that ends the simulation (the atom left, say) answers fmi3OK with
/// `terminateSimulation` true and `lastSuccessfulTime` at the end; the importer then
/// calls fmi3Terminate. No event is ever signalled and the step never returns early.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_fmu_state_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: forwarded contract.
    unsafe {
        guarded::<M>(c, "fmi3DoStep", mask::DO_STEP, |inst| {
            inst.log_call(|| {
                format!("fmi3DoStep(currentCommunicationPoint={t:e}, communicationStepSize={h:e})")
            });
            let stepped = inst.do_step(t, h)?;
            let terminated = matches!(stepped, Stepped::Terminated { .. });
            if let Stepped::Terminated { at } = stepped {
                inst.log.log(
                    Status::Ok,
                    "logEvents",
                    &format!(
                        "the model ended the simulation at t = {at:e} s (terminateSimulation \
                         = true, lastSuccessfulTime = {at:e} s)"
                    ),
                );
            }
            put(event_handling_needed, fmi3False);
            put(terminate_simulation, u8::from(terminated));
            put(early_return, fmi3False);
            put(last_successful_time, inst.last_successful_time());
            Ok(Status::Ok)
        })
    }
}

//! The FMI 3.0 C ABI, declared once for the whole project: the platform types of
//! `fmi3PlatformTypes.h`, the enumerations and callbacks of `fmi3FunctionTypes.h`, and
//! the function types of all 75 functions of `fmi3Functions.h`. An importer such as fmpy
//! looks every one of them up when it loads a binary, whatever interface it uses, so a
//! Co-Simulation FMU defines them all (the ones it does not support answer fmi3Error).
//!
//! Declarations only, no logic. The exporter (`fmi3-export`) expands the one signature
//! table, [`fmi3_functions!`], into its `extern "C"` definitions; this crate expands it
//! into the function types, [`FUNCTION_NAMES`] and [`Fmi3Functions`], so a signature or a
//! name cannot differ between two sides.
//!
//! As in `fmi2-sys`, the C enumerations are `c_int` constants, not Rust enums (a value
//! outside a Rust enum is undefined behaviour, and a foreign side may pass anything), and
//! `fmi3Boolean` (C `bool`) is declared `u8`: a Rust `bool` holding anything but 0 or 1
//! is undefined behaviour, so a byte is read and compared with 0 instead.

#![no_std]
#![forbid(unsafe_code)]
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use core::ffi::{c_char, c_int, c_void, CStr};

/// An FMU instance, opaque to the importer.
pub type fmi3Instance = *mut c_void;
/// The importer's pointer passed back in every callback, opaque to the FMU.
pub type fmi3InstanceEnvironment = *mut c_void;
/// A saved FMU state, opaque to the importer.
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool` (one byte): `fmi3True` or `fmi3False`; read as a byte, non-zero is true.
pub type fmi3Boolean = u8;
pub type fmi3Char = c_char;
/// A NUL-terminated UTF-8 string (`const fmi3Char*`).
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
/// `const fmi3Byte*`: binary data, its length passed beside it.
pub type fmi3Binary = *const fmi3Byte;
/// C `bool`: `fmi3ClockActive` or `fmi3ClockInactive`.
pub type fmi3Clock = u8;

pub const fmi3True: fmi3Boolean = 1;
pub const fmi3False: fmi3Boolean = 0;

/// The version string `fmi3GetVersion` returns (`fmi3Version` of `fmi3Functions.h`).
pub const fmi3Version: &CStr = c"3.0";

/// `fmi3Status`.
pub type fmi3Status = c_int;
pub const fmi3OK: fmi3Status = 0;
pub const fmi3Warning: fmi3Status = 1;
pub const fmi3Discard: fmi3Status = 2;
pub const fmi3Error: fmi3Status = 3;
pub const fmi3Fatal: fmi3Status = 4;

/// `fmi3DependencyKind`.
pub type fmi3DependencyKind = c_int;
pub const fmi3Independent: fmi3DependencyKind = 0;
pub const fmi3Constant: fmi3DependencyKind = 1;
pub const fmi3Fixed: fmi3DependencyKind = 2;
pub const fmi3Tunable: fmi3DependencyKind = 3;
pub const fmi3Discrete: fmi3DependencyKind = 4;
pub const fmi3Dependent: fmi3DependencyKind = 5;

/// `fmi3IntervalQualifier`.
pub type fmi3IntervalQualifier = c_int;
pub const fmi3IntervalNotYetKnown: fmi3IntervalQualifier = 0;
pub const fmi3IntervalUnchanged: fmi3IntervalQualifier = 1;
pub const fmi3IntervalChanged: fmi3IntervalQualifier = 2;

/// The function of an `fmi3LogMessageCallback`: not variadic, `message` is the text
/// itself.
pub type fmi3LogMessageFn = unsafe extern "C" fn(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
);
/// `fmi3LogMessageCallback`; `None` is a NULL pointer (the importer logs nothing).
pub type fmi3LogMessageCallback = Option<fmi3LogMessageFn>;
/// `fmi3ClockUpdateCallback` (Scheduled Execution).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(env: fmi3InstanceEnvironment)>;
/// `fmi3IntermediateUpdateCallback`: only called by FMUs that provide intermediate
/// updates.
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        env: fmi3InstanceEnvironment,
        intermediate_update_time: fmi3Float64,
        intermediate_variable_set_requested: fmi3Boolean,
        intermediate_variable_get_allowed: fmi3Boolean,
        intermediate_step_finished: fmi3Boolean,
        can_return_early: fmi3Boolean,
        early_return_requested: *mut fmi3Boolean,
        early_return_time: *mut fmi3Float64,
    ),
>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// The signature table of the 75 functions, in the order of `fmi3FunctionTypes.h`: for
/// each one its field name in [`Fmi3Functions`], its C name, the name of its function
/// type (`<name>TYPE`) and its signature.
///
/// `fmi3_functions!([path::to::callback] extra tokens)` expands to
/// `path::to::callback! { [extra tokens] entry; entry; ... }` with every entry of the form
///
/// ```text
/// field_name fmi3Name fmi3NameTYPE (arg: Type, ...) -> Return;
/// ```
///
/// (no `-> Return` for `fmi3FreeInstance`).
#[macro_export]
macro_rules! fmi3_functions {
    ([$($callback:tt)*] $($extra:tt)*) => {
        $($callback)*! { [$($extra)*]
            get_version fmi3GetVersion fmi3GetVersionTYPE () -> *const $crate::fmi3Char;
            set_debug_logging fmi3SetDebugLogging fmi3SetDebugLoggingTYPE (
                instance: $crate::fmi3Instance,
                logging_on: $crate::fmi3Boolean,
                n_categories: usize,
                categories: *const $crate::fmi3String
            ) -> $crate::fmi3Status;
            instantiate_model_exchange fmi3InstantiateModelExchange fmi3InstantiateModelExchangeTYPE (
                instance_name: $crate::fmi3String,
                instantiation_token: $crate::fmi3String,
                resource_path: $crate::fmi3String,
                visible: $crate::fmi3Boolean,
                logging_on: $crate::fmi3Boolean,
                instance_environment: $crate::fmi3InstanceEnvironment,
                log_message: $crate::fmi3LogMessageCallback
            ) -> $crate::fmi3Instance;
            instantiate_co_simulation fmi3InstantiateCoSimulation fmi3InstantiateCoSimulationTYPE (
                instance_name: $crate::fmi3String,
                instantiation_token: $crate::fmi3String,
                resource_path: $crate::fmi3String,
                visible: $crate::fmi3Boolean,
                logging_on: $crate::fmi3Boolean,
                event_mode_used: $crate::fmi3Boolean,
                early_return_allowed: $crate::fmi3Boolean,
                required_intermediate_variables: *const $crate::fmi3ValueReference,
                n_required_intermediate_variables: usize,
                instance_environment: $crate::fmi3InstanceEnvironment,
                log_message: $crate::fmi3LogMessageCallback,
                intermediate_update: $crate::fmi3IntermediateUpdateCallback
            ) -> $crate::fmi3Instance;
            instantiate_scheduled_execution fmi3InstantiateScheduledExecution fmi3InstantiateScheduledExecutionTYPE (
                instance_name: $crate::fmi3String,
                instantiation_token: $crate::fmi3String,
                resource_path: $crate::fmi3String,
                visible: $crate::fmi3Boolean,
                logging_on: $crate::fmi3Boolean,
                instance_environment: $crate::fmi3InstanceEnvironment,
                log_message: $crate::fmi3LogMessageCallback,
                clock_update: $crate::fmi3ClockUpdateCallback,
                lock_preemption: $crate::fmi3LockPreemptionCallback,
                unlock_preemption: $crate::fmi3UnlockPreemptionCallback
            ) -> $crate::fmi3Instance;
            free_instance fmi3FreeInstance fmi3FreeInstanceTYPE (
                instance: $crate::fmi3Instance
            );
            enter_initialization_mode fmi3EnterInitializationMode fmi3EnterInitializationModeTYPE (
                instance: $crate::fmi3Instance,
                tolerance_defined: $crate::fmi3Boolean,
                tolerance: $crate::fmi3Float64,
                start_time: $crate::fmi3Float64,
                stop_time_defined: $crate::fmi3Boolean,
                stop_time: $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            exit_initialization_mode fmi3ExitInitializationMode fmi3ExitInitializationModeTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            enter_event_mode fmi3EnterEventMode fmi3EnterEventModeTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            terminate fmi3Terminate fmi3TerminateTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            reset fmi3Reset fmi3ResetTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            get_float32 fmi3GetFloat32 fmi3GetFloat32TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Float32,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_float64 fmi3GetFloat64 fmi3GetFloat64TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Float64,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_int8 fmi3GetInt8 fmi3GetInt8TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Int8,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_uint8 fmi3GetUInt8 fmi3GetUInt8TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3UInt8,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_int16 fmi3GetInt16 fmi3GetInt16TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Int16,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_uint16 fmi3GetUInt16 fmi3GetUInt16TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3UInt16,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_int32 fmi3GetInt32 fmi3GetInt32TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Int32,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_uint32 fmi3GetUInt32 fmi3GetUInt32TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3UInt32,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_int64 fmi3GetInt64 fmi3GetInt64TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Int64,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_uint64 fmi3GetUInt64 fmi3GetUInt64TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3UInt64,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_boolean fmi3GetBoolean fmi3GetBooleanTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Boolean,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_string fmi3GetString fmi3GetStringTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3String,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_binary fmi3GetBinary fmi3GetBinaryTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                value_sizes: *mut usize,
                values: *mut $crate::fmi3Binary,
                n_values: usize
            ) -> $crate::fmi3Status;
            get_clock fmi3GetClock fmi3GetClockTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *mut $crate::fmi3Clock
            ) -> $crate::fmi3Status;
            set_float32 fmi3SetFloat32 fmi3SetFloat32TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Float32,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_float64 fmi3SetFloat64 fmi3SetFloat64TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Float64,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_int8 fmi3SetInt8 fmi3SetInt8TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Int8,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_uint8 fmi3SetUInt8 fmi3SetUInt8TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3UInt8,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_int16 fmi3SetInt16 fmi3SetInt16TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Int16,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_uint16 fmi3SetUInt16 fmi3SetUInt16TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3UInt16,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_int32 fmi3SetInt32 fmi3SetInt32TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Int32,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_uint32 fmi3SetUInt32 fmi3SetUInt32TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3UInt32,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_int64 fmi3SetInt64 fmi3SetInt64TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Int64,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_uint64 fmi3SetUInt64 fmi3SetUInt64TYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3UInt64,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_boolean fmi3SetBoolean fmi3SetBooleanTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Boolean,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_string fmi3SetString fmi3SetStringTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3String,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_binary fmi3SetBinary fmi3SetBinaryTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                value_sizes: *const usize,
                values: *const $crate::fmi3Binary,
                n_values: usize
            ) -> $crate::fmi3Status;
            set_clock fmi3SetClock fmi3SetClockTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                values: *const $crate::fmi3Clock
            ) -> $crate::fmi3Status;
            get_number_of_variable_dependencies fmi3GetNumberOfVariableDependencies fmi3GetNumberOfVariableDependenciesTYPE (
                instance: $crate::fmi3Instance,
                value_reference: $crate::fmi3ValueReference,
                n_dependencies: *mut usize
            ) -> $crate::fmi3Status;
            get_variable_dependencies fmi3GetVariableDependencies fmi3GetVariableDependenciesTYPE (
                instance: $crate::fmi3Instance,
                dependent: $crate::fmi3ValueReference,
                element_indices_of_dependent: *mut usize,
                independents: *mut $crate::fmi3ValueReference,
                element_indices_of_independents: *mut usize,
                dependency_kinds: *mut $crate::fmi3DependencyKind,
                n_dependencies: usize
            ) -> $crate::fmi3Status;
            get_fmu_state fmi3GetFMUState fmi3GetFMUStateTYPE (
                instance: $crate::fmi3Instance,
                state: *mut $crate::fmi3FMUState
            ) -> $crate::fmi3Status;
            set_fmu_state fmi3SetFMUState fmi3SetFMUStateTYPE (
                instance: $crate::fmi3Instance,
                state: $crate::fmi3FMUState
            ) -> $crate::fmi3Status;
            free_fmu_state fmi3FreeFMUState fmi3FreeFMUStateTYPE (
                instance: $crate::fmi3Instance,
                state: *mut $crate::fmi3FMUState
            ) -> $crate::fmi3Status;
            serialized_fmu_state_size fmi3SerializedFMUStateSize fmi3SerializedFMUStateSizeTYPE (
                instance: $crate::fmi3Instance,
                state: $crate::fmi3FMUState,
                size: *mut usize
            ) -> $crate::fmi3Status;
            serialize_fmu_state fmi3SerializeFMUState fmi3SerializeFMUStateTYPE (
                instance: $crate::fmi3Instance,
                state: $crate::fmi3FMUState,
                serialized_state: *mut $crate::fmi3Byte,
                size: usize
            ) -> $crate::fmi3Status;
            deserialize_fmu_state fmi3DeserializeFMUState fmi3DeserializeFMUStateTYPE (
                instance: $crate::fmi3Instance,
                serialized_state: *const $crate::fmi3Byte,
                size: usize,
                state: *mut $crate::fmi3FMUState
            ) -> $crate::fmi3Status;
            get_directional_derivative fmi3GetDirectionalDerivative fmi3GetDirectionalDerivativeTYPE (
                instance: $crate::fmi3Instance,
                unknowns: *const $crate::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const $crate::fmi3ValueReference,
                n_knowns: usize,
                seed: *const $crate::fmi3Float64,
                n_seed: usize,
                sensitivity: *mut $crate::fmi3Float64,
                n_sensitivity: usize
            ) -> $crate::fmi3Status;
            get_adjoint_derivative fmi3GetAdjointDerivative fmi3GetAdjointDerivativeTYPE (
                instance: $crate::fmi3Instance,
                unknowns: *const $crate::fmi3ValueReference,
                n_unknowns: usize,
                knowns: *const $crate::fmi3ValueReference,
                n_knowns: usize,
                seed: *const $crate::fmi3Float64,
                n_seed: usize,
                sensitivity: *mut $crate::fmi3Float64,
                n_sensitivity: usize
            ) -> $crate::fmi3Status;
            enter_configuration_mode fmi3EnterConfigurationMode fmi3EnterConfigurationModeTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            exit_configuration_mode fmi3ExitConfigurationMode fmi3ExitConfigurationModeTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            get_interval_decimal fmi3GetIntervalDecimal fmi3GetIntervalDecimalTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                intervals: *mut $crate::fmi3Float64,
                qualifiers: *mut $crate::fmi3IntervalQualifier
            ) -> $crate::fmi3Status;
            get_interval_fraction fmi3GetIntervalFraction fmi3GetIntervalFractionTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                counters: *mut $crate::fmi3UInt64,
                resolutions: *mut $crate::fmi3UInt64,
                qualifiers: *mut $crate::fmi3IntervalQualifier
            ) -> $crate::fmi3Status;
            get_shift_decimal fmi3GetShiftDecimal fmi3GetShiftDecimalTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                shifts: *mut $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            get_shift_fraction fmi3GetShiftFraction fmi3GetShiftFractionTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                counters: *mut $crate::fmi3UInt64,
                resolutions: *mut $crate::fmi3UInt64
            ) -> $crate::fmi3Status;
            set_interval_decimal fmi3SetIntervalDecimal fmi3SetIntervalDecimalTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                intervals: *const $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            set_interval_fraction fmi3SetIntervalFraction fmi3SetIntervalFractionTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                counters: *const $crate::fmi3UInt64,
                resolutions: *const $crate::fmi3UInt64
            ) -> $crate::fmi3Status;
            set_shift_decimal fmi3SetShiftDecimal fmi3SetShiftDecimalTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                shifts: *const $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            set_shift_fraction fmi3SetShiftFraction fmi3SetShiftFractionTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                counters: *const $crate::fmi3UInt64,
                resolutions: *const $crate::fmi3UInt64
            ) -> $crate::fmi3Status;
            evaluate_discrete_states fmi3EvaluateDiscreteStates fmi3EvaluateDiscreteStatesTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            update_discrete_states fmi3UpdateDiscreteStates fmi3UpdateDiscreteStatesTYPE (
                instance: $crate::fmi3Instance,
                discrete_states_need_update: *mut $crate::fmi3Boolean,
                terminate_simulation: *mut $crate::fmi3Boolean,
                nominals_of_continuous_states_changed: *mut $crate::fmi3Boolean,
                values_of_continuous_states_changed: *mut $crate::fmi3Boolean,
                next_event_time_defined: *mut $crate::fmi3Boolean,
                next_event_time: *mut $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            enter_continuous_time_mode fmi3EnterContinuousTimeMode fmi3EnterContinuousTimeModeTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            completed_integrator_step fmi3CompletedIntegratorStep fmi3CompletedIntegratorStepTYPE (
                instance: $crate::fmi3Instance,
                no_set_state_prior_to_current_point: $crate::fmi3Boolean,
                enter_event_mode: *mut $crate::fmi3Boolean,
                terminate_simulation: *mut $crate::fmi3Boolean
            ) -> $crate::fmi3Status;
            set_time fmi3SetTime fmi3SetTimeTYPE (
                instance: $crate::fmi3Instance,
                time: $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            set_continuous_states fmi3SetContinuousStates fmi3SetContinuousStatesTYPE (
                instance: $crate::fmi3Instance,
                continuous_states: *const $crate::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::fmi3Status;
            get_continuous_state_derivatives fmi3GetContinuousStateDerivatives fmi3GetContinuousStateDerivativesTYPE (
                instance: $crate::fmi3Instance,
                derivatives: *mut $crate::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::fmi3Status;
            get_event_indicators fmi3GetEventIndicators fmi3GetEventIndicatorsTYPE (
                instance: $crate::fmi3Instance,
                event_indicators: *mut $crate::fmi3Float64,
                n_event_indicators: usize
            ) -> $crate::fmi3Status;
            get_continuous_states fmi3GetContinuousStates fmi3GetContinuousStatesTYPE (
                instance: $crate::fmi3Instance,
                continuous_states: *mut $crate::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::fmi3Status;
            get_nominals_of_continuous_states fmi3GetNominalsOfContinuousStates fmi3GetNominalsOfContinuousStatesTYPE (
                instance: $crate::fmi3Instance,
                nominals: *mut $crate::fmi3Float64,
                n_continuous_states: usize
            ) -> $crate::fmi3Status;
            get_number_of_event_indicators fmi3GetNumberOfEventIndicators fmi3GetNumberOfEventIndicatorsTYPE (
                instance: $crate::fmi3Instance,
                n_event_indicators: *mut usize
            ) -> $crate::fmi3Status;
            get_number_of_continuous_states fmi3GetNumberOfContinuousStates fmi3GetNumberOfContinuousStatesTYPE (
                instance: $crate::fmi3Instance,
                n_continuous_states: *mut usize
            ) -> $crate::fmi3Status;
            enter_step_mode fmi3EnterStepMode fmi3EnterStepModeTYPE (
                instance: $crate::fmi3Instance
            ) -> $crate::fmi3Status;
            get_output_derivatives fmi3GetOutputDerivatives fmi3GetOutputDerivativesTYPE (
                instance: $crate::fmi3Instance,
                value_references: *const $crate::fmi3ValueReference,
                n_value_references: usize,
                orders: *const $crate::fmi3Int32,
                values: *mut $crate::fmi3Float64,
                n_values: usize
            ) -> $crate::fmi3Status;
            do_step fmi3DoStep fmi3DoStepTYPE (
                instance: $crate::fmi3Instance,
                current_communication_point: $crate::fmi3Float64,
                communication_step_size: $crate::fmi3Float64,
                no_set_state_prior_to_current_point: $crate::fmi3Boolean,
                event_handling_needed: *mut $crate::fmi3Boolean,
                terminate_simulation: *mut $crate::fmi3Boolean,
                early_return: *mut $crate::fmi3Boolean,
                last_successful_time: *mut $crate::fmi3Float64
            ) -> $crate::fmi3Status;
            activate_model_partition fmi3ActivateModelPartition fmi3ActivateModelPartitionTYPE (
                instance: $crate::fmi3Instance,
                clock_reference: $crate::fmi3ValueReference,
                activation_time: $crate::fmi3Float64
            ) -> $crate::fmi3Status;
        }
    };
}

/// The declarations this crate derives from [`fmi3_functions!`].
macro_rules! declare {
    ([] $($field:ident $name:ident $ty:ident ($($arg:ident: $t:ty),*) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("The type of `", stringify!($name), "`.")]
            pub type $ty = unsafe extern "C" fn($($arg: $t),*) $(-> $ret)?;
        )*

        /// The C names of the 75 functions, in the order of [`Fmi3Functions`].
        pub const FUNCTION_NAMES: [&str; 75] = [$(stringify!($name)),*];

        /// The 75 functions of one FMU binary, resolved by an importer.
        #[derive(Debug, Clone, Copy)]
        pub struct Fmi3Functions {
            $(
                #[doc = concat!("`", stringify!($name), "`")]
                pub $field: $ty,
            )*
        }
    };
}

fmi3_functions!([declare]);

//! The FMI 2.0 C ABI, declared once for the whole project: the platform types of
//! `fmi2TypesPlatform.h`, the enumerations and the callback struct of
//! `fmi2FunctionTypes.h`, and the function types of the 34 functions a Co-Simulation FMU
//! exports (the common ones and the CS ones; an importer looks every one of them up).
//!
//! Declarations only, no logic. The exporter (`fmi2-export`) defines the 34 symbols with
//! these signatures, the importer (`fmi2-import`) resolves them into a [`Fmi2Functions`]
//! table. Both expand the one signature table, [`fmi2_functions!`], so a signature or a
//! name cannot differ between the two sides.
//!
//! The C enumerations (`fmi2Status`, `fmi2Type`, `fmi2StatusKind`) are declared as
//! `c_int` with one constant per enumerator, not as Rust enums: a value outside a Rust
//! enum is undefined behaviour, and a foreign FMU may return anything.

#![no_std]
#![forbid(unsafe_code)]
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use core::ffi::{c_char, c_int, c_uint, c_void, CStr};

/// An FMU instance, opaque to the importer.
pub type fmi2Component = *mut c_void;
/// The importer's pointer passed back in every callback, opaque to the FMU.
pub type fmi2ComponentEnvironment = *mut c_void;
/// A saved FMU state, opaque to the importer.
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
/// `fmi2True` or `fmi2False`.
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
/// A NUL-terminated UTF-8 string (`const fmi2Char*`).
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// The types-platform string `fmi2GetTypesPlatform` returns for these types.
pub const fmi2TypesPlatform: &CStr = c"default";
/// The version string `fmi2GetVersion` returns.
pub const fmi2Version: &CStr = c"2.0";

/// `fmi2Status`.
pub type fmi2Status = c_int;
pub const fmi2OK: fmi2Status = 0;
pub const fmi2Warning: fmi2Status = 1;
pub const fmi2Discard: fmi2Status = 2;
pub const fmi2Error: fmi2Status = 3;
pub const fmi2Fatal: fmi2Status = 4;
pub const fmi2Pending: fmi2Status = 5;

/// `fmi2Type`, the `fmuType` argument of `fmi2Instantiate`.
pub type fmi2Type = c_int;
pub const fmi2ModelExchange: fmi2Type = 0;
pub const fmi2CoSimulation: fmi2Type = 1;

/// `fmi2StatusKind`, the kind asked for by the `fmi2Get*Status` functions.
pub type fmi2StatusKind = c_int;
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2Terminated: fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: printf-style, `message` is the format of the variadic rest.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    env: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`: calloc semantics.
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(obj: *mut c_void);
/// `fmi2StepFinished`: only called by FMUs that run `fmi2DoStep` asynchronously.
pub type fmi2StepFinished = unsafe extern "C" fn(env: fmi2ComponentEnvironment, status: fmi2Status);

/// `fmi2CallbackFunctions`, passed to `fmi2Instantiate`. A null function pointer is
/// `None`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocateMemory: Option<fmi2CallbackAllocateMemory>,
    pub freeMemory: Option<fmi2CallbackFreeMemory>,
    pub stepFinished: Option<fmi2StepFinished>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// The signature table of the 34 functions, in the order of `fmi2Functions.h`: for each
/// one its field name in [`Fmi2Functions`], its C name, the name of its function type
/// (`<name>TYPE`, as in `fmi2FunctionTypes.h`) and its signature.
///
/// `fmi2_functions!([path::to::callback] extra tokens)` expands to
/// `path::to::callback! { [extra tokens] entry; entry; ... }` with every entry of the form
///
/// ```text
/// field_name fmi2Name fmi2NameTYPE (arg: Type, ...) -> Return;
/// ```
///
/// (no `-> Return` for the `void` functions). The callback decides what to generate:
/// this crate generates the function types, [`FUNCTION_NAMES`] and [`Fmi2Functions`];
/// the exporter the `extern "C"` definitions; the importer the symbol lookup.
#[macro_export]
macro_rules! fmi2_functions {
    ([$($callback:tt)*] $($extra:tt)*) => {
        $($callback)*! { [$($extra)*]
            get_types_platform fmi2GetTypesPlatform fmi2GetTypesPlatformTYPE
                () -> $crate::fmi2String;
            get_version fmi2GetVersion fmi2GetVersionTYPE () -> $crate::fmi2String;
            set_debug_logging fmi2SetDebugLogging fmi2SetDebugLoggingTYPE (
                c: $crate::fmi2Component,
                logging_on: $crate::fmi2Boolean,
                n_categories: usize,
                categories: *const $crate::fmi2String
            ) -> $crate::fmi2Status;
            instantiate fmi2Instantiate fmi2InstantiateTYPE (
                instance_name: $crate::fmi2String,
                fmu_type: $crate::fmi2Type,
                fmu_guid: $crate::fmi2String,
                fmu_resource_location: $crate::fmi2String,
                functions: *const $crate::fmi2CallbackFunctions,
                visible: $crate::fmi2Boolean,
                logging_on: $crate::fmi2Boolean
            ) -> $crate::fmi2Component;
            free_instance fmi2FreeInstance fmi2FreeInstanceTYPE (c: $crate::fmi2Component);
            setup_experiment fmi2SetupExperiment fmi2SetupExperimentTYPE (
                c: $crate::fmi2Component,
                tolerance_defined: $crate::fmi2Boolean,
                tolerance: $crate::fmi2Real,
                start_time: $crate::fmi2Real,
                stop_time_defined: $crate::fmi2Boolean,
                stop_time: $crate::fmi2Real
            ) -> $crate::fmi2Status;
            enter_initialization_mode fmi2EnterInitializationMode
                fmi2EnterInitializationModeTYPE (c: $crate::fmi2Component) -> $crate::fmi2Status;
            exit_initialization_mode fmi2ExitInitializationMode
                fmi2ExitInitializationModeTYPE (c: $crate::fmi2Component) -> $crate::fmi2Status;
            terminate fmi2Terminate fmi2TerminateTYPE
                (c: $crate::fmi2Component) -> $crate::fmi2Status;
            reset fmi2Reset fmi2ResetTYPE (c: $crate::fmi2Component) -> $crate::fmi2Status;
            get_real fmi2GetReal fmi2GetRealTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2Real
            ) -> $crate::fmi2Status;
            get_integer fmi2GetInteger fmi2GetIntegerTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2Integer
            ) -> $crate::fmi2Status;
            get_boolean fmi2GetBoolean fmi2GetBooleanTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2Boolean
            ) -> $crate::fmi2Status;
            get_string fmi2GetString fmi2GetStringTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2String
            ) -> $crate::fmi2Status;
            set_real fmi2SetReal fmi2SetRealTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2Real
            ) -> $crate::fmi2Status;
            set_integer fmi2SetInteger fmi2SetIntegerTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2Integer
            ) -> $crate::fmi2Status;
            set_boolean fmi2SetBoolean fmi2SetBooleanTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2Boolean
            ) -> $crate::fmi2Status;
            set_string fmi2SetString fmi2SetStringTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2String
            ) -> $crate::fmi2Status;
            get_fmu_state fmi2GetFMUstate fmi2GetFMUstateTYPE (
                c: $crate::fmi2Component,
                state: *mut $crate::fmi2FMUstate
            ) -> $crate::fmi2Status;
            set_fmu_state fmi2SetFMUstate fmi2SetFMUstateTYPE (
                c: $crate::fmi2Component,
                state: $crate::fmi2FMUstate
            ) -> $crate::fmi2Status;
            free_fmu_state fmi2FreeFMUstate fmi2FreeFMUstateTYPE (
                c: $crate::fmi2Component,
                state: *mut $crate::fmi2FMUstate
            ) -> $crate::fmi2Status;
            serialized_fmu_state_size fmi2SerializedFMUstateSize
                fmi2SerializedFMUstateSizeTYPE (
                c: $crate::fmi2Component,
                state: $crate::fmi2FMUstate,
                size: *mut usize
            ) -> $crate::fmi2Status;
            serialize_fmu_state fmi2SerializeFMUstate fmi2SerializeFMUstateTYPE (
                c: $crate::fmi2Component,
                state: $crate::fmi2FMUstate,
                serialized_state: *mut $crate::fmi2Byte,
                size: usize
            ) -> $crate::fmi2Status;
            deserialize_fmu_state fmi2DeSerializeFMUstate fmi2DeSerializeFMUstateTYPE (
                c: $crate::fmi2Component,
                serialized_state: *const $crate::fmi2Byte,
                size: usize,
                state: *mut $crate::fmi2FMUstate
            ) -> $crate::fmi2Status;
            get_directional_derivative fmi2GetDirectionalDerivative
                fmi2GetDirectionalDerivativeTYPE (
                c: $crate::fmi2Component,
                v_unknown_ref: *const $crate::fmi2ValueReference,
                n_unknown: usize,
                v_known_ref: *const $crate::fmi2ValueReference,
                n_known: usize,
                dv_known: *const $crate::fmi2Real,
                dv_unknown: *mut $crate::fmi2Real
            ) -> $crate::fmi2Status;
            set_real_input_derivatives fmi2SetRealInputDerivatives
                fmi2SetRealInputDerivativesTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::fmi2Integer,
                value: *const $crate::fmi2Real
            ) -> $crate::fmi2Status;
            get_real_output_derivatives fmi2GetRealOutputDerivatives
                fmi2GetRealOutputDerivativesTYPE (
                c: $crate::fmi2Component,
                vr: *const $crate::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::fmi2Integer,
                value: *mut $crate::fmi2Real
            ) -> $crate::fmi2Status;
            do_step fmi2DoStep fmi2DoStepTYPE (
                c: $crate::fmi2Component,
                current_communication_point: $crate::fmi2Real,
                communication_step_size: $crate::fmi2Real,
                no_set_fmu_state_prior_to_current_point: $crate::fmi2Boolean
            ) -> $crate::fmi2Status;
            cancel_step fmi2CancelStep fmi2CancelStepTYPE
                (c: $crate::fmi2Component) -> $crate::fmi2Status;
            get_status fmi2GetStatus fmi2GetStatusTYPE (
                c: $crate::fmi2Component,
                kind: $crate::fmi2StatusKind,
                value: *mut $crate::fmi2Status
            ) -> $crate::fmi2Status;
            get_real_status fmi2GetRealStatus fmi2GetRealStatusTYPE (
                c: $crate::fmi2Component,
                kind: $crate::fmi2StatusKind,
                value: *mut $crate::fmi2Real
            ) -> $crate::fmi2Status;
            get_integer_status fmi2GetIntegerStatus fmi2GetIntegerStatusTYPE (
                c: $crate::fmi2Component,
                kind: $crate::fmi2StatusKind,
                value: *mut $crate::fmi2Integer
            ) -> $crate::fmi2Status;
            get_boolean_status fmi2GetBooleanStatus fmi2GetBooleanStatusTYPE (
                c: $crate::fmi2Component,
                kind: $crate::fmi2StatusKind,
                value: *mut $crate::fmi2Boolean
            ) -> $crate::fmi2Status;
            get_string_status fmi2GetStringStatus fmi2GetStringStatusTYPE (
                c: $crate::fmi2Component,
                kind: $crate::fmi2StatusKind,
                value: *mut $crate::fmi2String
            ) -> $crate::fmi2Status;
        }
    };
}

/// The declarations this crate derives from [`fmi2_functions!`].
macro_rules! declare {
    ([] $($field:ident $name:ident $ty:ident ($($arg:ident: $t:ty),*) $(-> $ret:ty)?;)*) => {
        $(
            #[doc = concat!("The type of `", stringify!($name), "`.")]
            pub type $ty = unsafe extern "C" fn($($arg: $t),*) $(-> $ret)?;
        )*

        /// The C names of the 34 functions, in the order of [`Fmi2Functions`].
        pub const FUNCTION_NAMES: [&str; 34] = [$(stringify!($name)),*];

        /// The 34 functions of one FMU binary, resolved by an importer.
        #[derive(Debug, Clone, Copy)]
        pub struct Fmi2Functions {
            $(
                #[doc = concat!("`", stringify!($name), "`")]
                pub $field: $ty,
            )*
        }
    };
}

fmi2_functions!([declare]);

//! The C types and function signatures of the FMI 2.0 standard (`fmi2TypesPlatform.h`,
//! `fmi2FunctionTypes.h`, platform "default"), under the standard's own names, for both sides
//! of the C boundary: the exporter (`fmi2-export`) and the importers (`fmi2-import`,
//! `fmi2-test-master`). Nothing here runs; [`Fmi2Functions`] is the table of every common and
//! Co-Simulation function that a master resolves from a library.

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};

#[cfg(feature = "logger")]
pub mod logger;

// ------------------------------------------------------------------ fmi2TypesPlatform.h

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// The value of `fmi2GetTypesPlatform()` for these types.
pub const fmi2TypesPlatform: &str = "default";
/// The value of `fmi2GetVersion()`.
pub const fmi2Version: &str = "2.0";

// ------------------------------------------------------------------ fmi2FunctionTypes.h: enums

/// `fmi2Status`, an `int`-sized C enum. Kept as an integer so that a master never holds an
/// out-of-range enum value returned by a broken FMU.
pub type fmi2Status = c_int;
pub const fmi2OK: fmi2Status = 0;
pub const fmi2Warning: fmi2Status = 1;
pub const fmi2Discard: fmi2Status = 2;
pub const fmi2Error: fmi2Status = 3;
pub const fmi2Fatal: fmi2Status = 4;
pub const fmi2Pending: fmi2Status = 5;

/// `fmi2Status` as a Rust enum, for code on either side that works with statuses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    /// The status of a raw `fmi2Status`, or `None` for a value outside the enum.
    pub fn from_raw(raw: fmi2Status) -> Option<Status> {
        Some(match raw {
            fmi2OK => Status::Ok,
            fmi2Warning => Status::Warning,
            fmi2Discard => Status::Discard,
            fmi2Error => Status::Error,
            fmi2Fatal => Status::Fatal,
            fmi2Pending => Status::Pending,
            _ => return None,
        })
    }

    pub fn raw(self) -> fmi2Status {
        self as fmi2Status
    }

    /// The C name, e.g. `fmi2OK`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        }
    }
}

/// `fmi2Type`.
pub type fmi2Type = c_int;
pub const fmi2ModelExchange: fmi2Type = 0;
pub const fmi2CoSimulation: fmi2Type = 1;

/// `fmi2StatusKind`.
pub type fmi2StatusKind = c_int;
pub const fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2Terminated: fmi2StatusKind = 3;

// ------------------------------------------------------------------ callbacks

/// `fmi2CallbackLogger`: C-variadic, printf-style
/// (`logger(env, instanceName, status, category, format, ...)`).
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

/// `fmi2CallbackFunctions`. Every field may arrive NULL from a careless master, hence `Option`
/// (a NULL function pointer is `None` with the same layout).
#[repr(C)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocateMemory: Option<fmi2CallbackAllocateMemory>,
    pub freeMemory: Option<fmi2CallbackFreeMemory>,
    pub stepFinished: Option<fmi2StepFinished>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

// ------------------------------------------------------------------ function types

pub type fmi2GetTypesPlatformTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
pub type fmi2InstantiateTYPE = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub type fmi2FreeInstanceTYPE = unsafe extern "C" fn(fmi2Component);
pub type fmi2SetupExperimentTYPE = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    fmi2Real,
    fmi2Real,
    fmi2Boolean,
    fmi2Real,
) -> fmi2Status;
/// fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset,
/// fmi2CancelStep.
pub type fmi2ComponentTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub type fmi2EnterInitializationModeTYPE = fmi2ComponentTYPE;
pub type fmi2ExitInitializationModeTYPE = fmi2ComponentTYPE;
pub type fmi2TerminateTYPE = fmi2ComponentTYPE;
pub type fmi2ResetTYPE = fmi2ComponentTYPE;
pub type fmi2CancelStepTYPE = fmi2ComponentTYPE;

pub type fmi2GetTYPE<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status;
pub type fmi2SetTYPE<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const T) -> fmi2Status;
pub type fmi2GetRealTYPE = fmi2GetTYPE<fmi2Real>;
pub type fmi2GetIntegerTYPE = fmi2GetTYPE<fmi2Integer>;
pub type fmi2GetBooleanTYPE = fmi2GetTYPE<fmi2Boolean>;
pub type fmi2GetStringTYPE = fmi2GetTYPE<fmi2String>;
pub type fmi2SetRealTYPE = fmi2SetTYPE<fmi2Real>;
pub type fmi2SetIntegerTYPE = fmi2SetTYPE<fmi2Integer>;
pub type fmi2SetBooleanTYPE = fmi2SetTYPE<fmi2Boolean>;
pub type fmi2SetStringTYPE = fmi2SetTYPE<fmi2String>;

pub type fmi2GetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2SetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
pub type fmi2FreeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
pub type fmi2SerializedFMUstateSizeTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
pub type fmi2SerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
pub type fmi2DeSerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;

pub type fmi2GetDirectionalDerivativeTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
    *mut fmi2Real,
) -> fmi2Status;

pub type fmi2SetRealInputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
pub type fmi2GetRealOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *mut fmi2Real,
) -> fmi2Status;
pub type fmi2DoStepTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;

pub type fmi2GetStatusTYPE<T> =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;
pub type fmi2GetStatusTYPE_ = fmi2GetStatusTYPE<fmi2Status>;
pub type fmi2GetRealStatusTYPE = fmi2GetStatusTYPE<fmi2Real>;
pub type fmi2GetIntegerStatusTYPE = fmi2GetStatusTYPE<fmi2Integer>;
pub type fmi2GetBooleanStatusTYPE = fmi2GetStatusTYPE<fmi2Boolean>;
pub type fmi2GetStringStatusTYPE = fmi2GetStatusTYPE<fmi2String>;

// ------------------------------------------------------------------ Model Exchange

/// What fmi2NewDiscreteStates fills in (FMI 2.0, section 3.2.2).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

pub type fmi2EnterEventModeTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub type fmi2NewDiscreteStatesTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
pub type fmi2EnterContinuousTimeModeTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub type fmi2CompletedIntegratorStepTYPE = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    *mut fmi2Boolean,
    *mut fmi2Boolean,
) -> fmi2Status;
pub type fmi2SetTimeTYPE = unsafe extern "C" fn(fmi2Component, fmi2Real) -> fmi2Status;
pub type fmi2SetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
/// fmi2GetDerivatives, fmi2GetEventIndicators, fmi2GetContinuousStates and
/// fmi2GetNominalsOfContinuousStates share this signature.
pub type fmi2GetRealVectorTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;

/// The functions a Model Exchange FMU exports beyond the common ones, named as in C.
#[derive(Clone, Copy)]
pub struct Fmi2ModelExchangeFunctions {
    pub fmi2EnterEventMode: fmi2EnterEventModeTYPE,
    pub fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE,
    pub fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE,
    pub fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE,
    pub fmi2SetTime: fmi2SetTimeTYPE,
    pub fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE,
    pub fmi2GetDerivatives: fmi2GetRealVectorTYPE,
    pub fmi2GetEventIndicators: fmi2GetRealVectorTYPE,
    pub fmi2GetContinuousStates: fmi2GetRealVectorTYPE,
    pub fmi2GetNominalsOfContinuousStates: fmi2GetRealVectorTYPE,
}

/// The names of the fields of [`Fmi2ModelExchangeFunctions`], in order.
pub const MODEL_EXCHANGE_FUNCTIONS: &[&str] = &[
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

// ------------------------------------------------------------------ the function table

macro_rules! functions {
    ($($name:ident : $ty:ty),* $(,)?) => {
        /// Every FMI 2.0 common and Co-Simulation function, named as in C. A master fills it
        /// from a library (`dlsym`/`GetProcAddress` of each name in [`CO_SIMULATION_FUNCTIONS`]);
        /// an exporter can hand out its own, for a master in the same process.
        #[derive(Clone, Copy)]
        pub struct Fmi2Functions {
            $(pub $name: $ty,)*
        }

        /// The names of the fields of [`Fmi2Functions`], in order: the symbols a Co-Simulation
        /// FMU exports.
        pub const CO_SIMULATION_FUNCTIONS: &[&str] = &[$(stringify!($name)),*];
    };
}

functions! {
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE_,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
}

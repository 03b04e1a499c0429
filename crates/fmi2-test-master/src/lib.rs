//! An in-process FMI 2.0 Co-Simulation master for tests, benches and fuzz targets.
//!
//! It knows no model: it drives whatever FMU hands it its [`Fmi2Functions`] table and GUID,
//! calling the `fmi2*` functions exactly as a C importer would. Each [`Instance`] has its own
//! [`Sink`] for log lines (fed by the real C-variadic logger of `fmi2-sys`), typed helpers that
//! return [`Status`], and its raw component handle for tests that misuse the ABI on purpose.
//! The allocator callbacks ([`alloc`]) include broken ones for fault tests.
//!
//! ```
//! use fmi2_test_master::{Master, Status};
//!
//! // Any FMU linked into the process: here the hpis model.
//! const FMU: Master = Master::new(&hpis::fmi::FUNCTIONS, hpis::fmi::GUID);
//! let f = FMU.instance("test");
//! f.init();
//! assert_eq!(f.step(0.0, 0.01), Status::Ok);
//! assert_eq!(f.enter(), Status::Error);
//! assert!(f.last_log().contains("fmi2EnterInitializationMode"));
//! ```

pub mod alloc;
mod instance;
mod log;

pub use fmi2_sys::{self as sys, Fmi2Functions, Status};
pub use instance::Instance;
pub use log::{LogLine, Sink};

use fmi2_sys::{fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2Status};
use std::ffi::{CStr, CString};

/// An FMU's function table and GUID: everything the master needs to instantiate it.
#[derive(Clone, Copy)]
pub struct Master {
    fns: &'static Fmi2Functions,
    guid: &'static str,
}

/// How to instantiate, beyond name and GUID. The default: no resource location, invisible,
/// logging off, `calloc`/`free`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options<'a> {
    pub resource_location: Option<&'a CStr>,
    pub visible: bool,
    pub logging_on: bool,
    pub allocator: alloc::Allocator,
}

impl Master {
    pub const fn new(fns: &'static Fmi2Functions, guid: &'static str) -> Master {
        Master { fns, guid }
    }

    /// The FMU's function table, for calls with raw arguments.
    pub fn fns(&self) -> &'static Fmi2Functions {
        self.fns
    }

    pub fn guid(&self) -> &'static str {
        self.guid
    }

    /// A Co-Simulation instance with the FMU's GUID, logging off; panics if refused.
    pub fn instance(&self, name: &str) -> Instance {
        self.try_instance(name, self.guid)
            .unwrap_or_else(|log| panic!("fmi2Instantiate({name}) refused: {log:?}"))
    }

    /// An instance with any GUID; if refused, the lines logged while refusing.
    pub fn try_instance(&self, name: &str, guid: &str) -> Result<Instance, Vec<String>> {
        self.instance_with(name, guid, Options::default())
    }

    pub fn instance_with(
        &self,
        name: &str,
        guid: &str,
        options: Options,
    ) -> Result<Instance, Vec<String>> {
        Instance::new(*self, name, guid, options)
    }

    /// `fmi2Instantiate` with raw callbacks (which may lack a logger, an allocator, ...);
    /// the caller frees the component, and keeps the callbacks and what their
    /// `componentEnvironment` points to alive until then. `None` passes NULL.
    pub fn instantiate_raw(
        &self,
        name: Option<&CStr>,
        guid: Option<&CStr>,
        resource_location: Option<&CStr>,
        callbacks: Option<&fmi2CallbackFunctions>,
        visible: bool,
        logging_on: bool,
    ) -> fmi2Component {
        self.instantiate_raw_as(
            name,
            fmi2CoSimulation,
            guid,
            resource_location,
            callbacks,
            visible,
            logging_on,
        )
    }

    /// [`Master::instantiate_raw`] with any `fmi2Type`.
    #[allow(clippy::too_many_arguments)]
    pub fn instantiate_raw_as(
        &self,
        name: Option<&CStr>,
        fmu_type: fmi2_sys::fmi2Type,
        guid: Option<&CStr>,
        resource_location: Option<&CStr>,
        callbacks: Option<&fmi2CallbackFunctions>,
        visible: bool,
        logging_on: bool,
    ) -> fmi2Component {
        let ptr = |s: Option<&CStr>| s.map_or(std::ptr::null(), CStr::as_ptr);
        // SAFETY: every pointer is NULL or a valid C string / struct for the call's duration;
        // the FMU must cope with the NULLs (that is what such tests check).
        unsafe {
            (self.fns.fmi2Instantiate)(
                ptr(name),
                fmu_type,
                ptr(guid),
                ptr(resource_location),
                callbacks.map_or(std::ptr::null(), |c| c as *const _),
                visible as i32,
                logging_on as i32,
            )
        }
    }
}

/// A status from the FMU; a value outside `fmi2Status` is a broken FMU.
pub fn status(raw: fmi2Status) -> Status {
    Status::from_raw(raw).unwrap_or_else(|| panic!("not an fmi2Status: {raw}"))
}

/// A test's own string as a C string (tests do not pass interior NULs).
pub(crate) fn c_string(s: &str) -> CString {
    CString::new(s).unwrap_or_else(|_| panic!("interior NUL in {s:?}"))
}

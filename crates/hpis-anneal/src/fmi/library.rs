//! Loading the FMU's shared library (`dlopen`) and resolving every FMI 2.0
//! common and Co-Simulation function.

use std::ffi::{CStr, CString, c_void};
use std::path::{Path, PathBuf};

use super::error::{Error, Result};
use super::ffi::*;

/// Owns a `dlopen` handle; `dlclose` on drop.
struct Handle {
    raw: *mut c_void,
    path: PathBuf,
}

impl Handle {
    fn open(path: &Path) -> Result<Handle> {
        let c_path =
            CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| Error::Dlopen {
                path: path.to_path_buf(),
                message: "the path contains a NUL byte".into(),
            })?;
        // SAFETY: c_path is a valid NUL-terminated string. Loading a library
        // runs its initialisers: that is inherent to importing an FMU.
        let raw = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if raw.is_null() {
            return Err(Error::Dlopen {
                path: path.to_path_buf(),
                message: last_dl_error().unwrap_or_else(|| "unknown dlopen error".into()),
            });
        }
        Ok(Handle {
            raw,
            path: path.to_path_buf(),
        })
    }

    fn symbol(&self, name: &'static str) -> Result<*mut c_void> {
        let c_name = CString::new(name).expect("symbol names have no NUL");
        // SAFETY: raw is a live handle; dlerror is cleared first so that a
        // NULL result can be told apart from a symbol whose value is NULL.
        unsafe {
            libc::dlerror();
            let p = libc::dlsym(self.raw, c_name.as_ptr());
            if p.is_null() {
                return Err(Error::MissingSymbol {
                    symbol: name,
                    library: self.path.clone(),
                    message: last_dl_error(),
                });
            }
            Ok(p)
        }
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: the handle came from dlopen and no function pointer of it
        // outlives the `Library` (every `Instance` keeps the `Fmu` alive).
        unsafe {
            libc::dlclose(self.raw);
        }
    }
}

fn last_dl_error() -> Option<String> {
    // SAFETY: dlerror returns NULL or a NUL-terminated string valid until the
    // next dl* call on this thread; it is copied at once.
    unsafe {
        let e = libc::dlerror();
        (!e.is_null()).then(|| CStr::from_ptr(e).to_string_lossy().into_owned())
    }
}

macro_rules! fmi2_functions {
    ($($field:ident : $ty:ty = $sym:literal),* $(,)?) => {
        /// Every FMI 2.0 common and Co-Simulation function of one library.
        pub(crate) struct Functions {
            $(pub(crate) $field: $ty,)*
        }

        impl Functions {
            fn resolve(h: &Handle) -> Result<Functions> {
                Ok(Functions {
                    $(
                        // SAFETY: the symbol is declared by the FMI 2.0
                        // standard with exactly this C signature.
                        $field: unsafe { std::mem::transmute::<*mut c_void, $ty>(h.symbol($sym)?) },
                    )*
                })
            }
        }

        /// The names of all functions that are resolved, in order.
        pub const REQUIRED_FUNCTIONS: &[&str] = &[$($sym),*];
    };
}

fmi2_functions! {
    get_types_platform: GetTypesPlatformFn = "fmi2GetTypesPlatform",
    get_version: GetVersionFn = "fmi2GetVersion",
    set_debug_logging: SetDebugLoggingFn = "fmi2SetDebugLogging",
    instantiate: InstantiateFn = "fmi2Instantiate",
    free_instance: FreeInstanceFn = "fmi2FreeInstance",
    setup_experiment: SetupExperimentFn = "fmi2SetupExperiment",
    enter_initialization_mode: ComponentFn = "fmi2EnterInitializationMode",
    exit_initialization_mode: ComponentFn = "fmi2ExitInitializationMode",
    terminate: ComponentFn = "fmi2Terminate",
    reset: ComponentFn = "fmi2Reset",
    get_real: GetFn<Fmi2Real> = "fmi2GetReal",
    get_integer: GetFn<Fmi2Integer> = "fmi2GetInteger",
    get_boolean: GetFn<Fmi2Boolean> = "fmi2GetBoolean",
    get_string: GetFn<Fmi2String> = "fmi2GetString",
    set_real: SetFn<Fmi2Real> = "fmi2SetReal",
    set_integer: SetFn<Fmi2Integer> = "fmi2SetInteger",
    set_boolean: SetFn<Fmi2Boolean> = "fmi2SetBoolean",
    set_string: SetFn<Fmi2String> = "fmi2SetString",
    get_fmu_state: GetFmuStateFn = "fmi2GetFMUstate",
    set_fmu_state: SetFmuStateFn = "fmi2SetFMUstate",
    free_fmu_state: GetFmuStateFn = "fmi2FreeFMUstate",
    serialized_fmu_state_size: SerializedFmuStateSizeFn = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: SerializeFmuStateFn = "fmi2SerializeFMUstate",
    de_serialize_fmu_state: DeSerializeFmuStateFn = "fmi2DeSerializeFMUstate",
    get_directional_derivative: GetDirectionalDerivativeFn = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: SetRealInputDerivativesFn = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: GetRealOutputDerivativesFn = "fmi2GetRealOutputDerivatives",
    do_step: DoStepFn = "fmi2DoStep",
    cancel_step: ComponentFn = "fmi2CancelStep",
    get_status: GetStatusFn<Fmi2Status> = "fmi2GetStatus",
    get_real_status: GetStatusFn<Fmi2Real> = "fmi2GetRealStatus",
    get_integer_status: GetStatusFn<Fmi2Integer> = "fmi2GetIntegerStatus",
    get_boolean_status: GetStatusFn<Fmi2Boolean> = "fmi2GetBooleanStatus",
    get_string_status: GetStatusFn<Fmi2String> = "fmi2GetStringStatus",
}

/// A loaded FMU library with all its FMI functions resolved.
pub(crate) struct Library {
    // Field order: the function table is dropped before the handle.
    pub(crate) fns: Functions,
    pub(crate) version: String,
    pub(crate) types_platform: String,
    _handle: Handle,
}

// SAFETY: the handle is only used by dlclose on drop; the function pointers
// are plain code addresses. FMI 2.0 requires an FMU's functions to be callable
// for different instances from different threads; per-instance exclusivity is
// enforced by `Instance` being `!Sync`.
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

impl Library {
    /// dlopen `path`, resolve every function, and check `fmi2GetVersion()`
    /// and `fmi2GetTypesPlatform()`.
    pub(crate) fn load(path: &Path) -> Result<Library> {
        let handle = Handle::open(path)?;
        let fns = Functions::resolve(&handle)?;
        // SAFETY: both functions take no argument and return a static string.
        let version = unsafe { c_str_or_empty((fns.get_version)()) };
        let types_platform = unsafe { c_str_or_empty((fns.get_types_platform)()) };
        if version != "2.0" {
            return Err(Error::BadLibrary {
                function: "fmi2GetVersion",
                found: version,
                expected: "2.0",
            });
        }
        if types_platform != "default" {
            return Err(Error::BadLibrary {
                function: "fmi2GetTypesPlatform",
                found: types_platform,
                expected: "default",
            });
        }
        Ok(Library {
            fns,
            version,
            types_platform,
            _handle: handle,
        })
    }
}

/// Copy a C string returned by the FMU (NULL gives "").
///
/// # Safety
/// `p` must be NULL or point to a NUL-terminated string.
pub(crate) unsafe fn c_str_or_empty(p: *const std::ffi::c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

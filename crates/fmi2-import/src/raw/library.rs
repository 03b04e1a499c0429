//! Loading an FMU's shared library and resolving every FMI 2.0 common and
//! Co-Simulation function into an [`Fmi2Functions`] table.

use std::ffi::c_void;
use std::path::{Path, PathBuf};

use fmi2_sys::{CO_SIMULATION_FUNCTIONS, Fmi2Functions, fmi2TypesPlatform, fmi2Version};

use super::string_or_empty;
use crate::error::{Error, Result};

/// `dlopen(path, RTLD_NOW | RTLD_LOCAL)`: every symbol is bound at load time (a library
/// that cannot be bound fails here, not at its first call) and none leaks into the symbol
/// namespace of the next FMU loaded.
#[cfg(unix)]
fn open(path: &Path) -> std::result::Result<libloading::Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: loading a library runs its initialisers: that is inherent to importing an FMU.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
}

/// `LoadLibraryExW(path, LOAD_WITH_ALTERED_SEARCH_PATH)`: the DLL's own folder is searched
/// for the DLLs it imports, as FMI 2.0 (section 2.3) asks of an importer on Windows.
#[cfg(windows)]
fn open(path: &Path) -> std::result::Result<libloading::Library, libloading::Error> {
    use libloading::os::windows::{LOAD_WITH_ALTERED_SEARCH_PATH, Library};
    // SAFETY: loading a library runs its initialisers: that is inherent to importing an FMU.
    unsafe { Library::load_with_flags(path, LOAD_WITH_ALTERED_SEARCH_PATH) }.map(Into::into)
}

/// The loader's own description of why `path` did not load.
fn load_error_message(e: &libloading::Error) -> String {
    match e {
        libloading::Error::DlOpenUnknown => "unknown dlopen error".into(),
        libloading::Error::LoadLibraryExWUnknown => "unknown LoadLibraryExW error".into(),
        // The OS's text (dlerror) is the error's source; its Display only says "dlopen failed".
        e => std::error::Error::source(e).map_or_else(|| e.to_string(), ToString::to_string),
    }
}

/// The address of `name`, or [`Error::MissingSymbol`] with the loader's reason.
fn symbol(lib: &libloading::Library, name: &'static str, path: &Path) -> Result<*mut c_void> {
    let missing = |message| Error::MissingSymbol {
        symbol: name,
        library: path.to_path_buf(),
        message,
    };
    // SAFETY: read as a plain address; it is given its C type only in `resolve`.
    match unsafe { lib.get::<*mut c_void>(name.as_bytes()) } {
        Ok(p) if !p.is_null() => Ok(*p),
        Ok(_) => Err(missing(None)),
        Err(e) => Err(missing(Some(
            std::error::Error::source(&e).map_or_else(|| e.to_string(), ToString::to_string),
        ))),
    }
}

/// Every name of [`CO_SIMULATION_FUNCTIONS`] resolved in its order (so that the first
/// missing one is reported), then the table filled by field name.
#[expect(
    clippy::missing_transmute_annotations,
    reason = "each target type is the field's, as fmi2-sys declares it"
)]
fn resolve(lib: &libloading::Library, path: &Path) -> Result<Fmi2Functions> {
    let addresses = CO_SIMULATION_FUNCTIONS
        .iter()
        .map(|&name| symbol(lib, name, path))
        .collect::<Result<Vec<_>>>()?;
    let address = |name: &str| {
        let i = CO_SIMULATION_FUNCTIONS
            .iter()
            .position(|&n| n == name)
            .expect("every field of Fmi2Functions is named in CO_SIMULATION_FUNCTIONS");
        addresses[i]
    };
    macro_rules! table {
        ($($f:ident),* $(,)?) => {
            Fmi2Functions {
                $(
                    // SAFETY: the symbol is declared by the FMI 2.0 standard with exactly the
                    // C signature of this field; a non-NULL address of the same size.
                    $f: unsafe { std::mem::transmute::<*mut c_void, _>(address(stringify!($f))) },
                )*
            }
        };
    }
    Ok(table!(
        fmi2GetTypesPlatform,
        fmi2GetVersion,
        fmi2SetDebugLogging,
        fmi2Instantiate,
        fmi2FreeInstance,
        fmi2SetupExperiment,
        fmi2EnterInitializationMode,
        fmi2ExitInitializationMode,
        fmi2Terminate,
        fmi2Reset,
        fmi2GetReal,
        fmi2GetInteger,
        fmi2GetBoolean,
        fmi2GetString,
        fmi2SetReal,
        fmi2SetInteger,
        fmi2SetBoolean,
        fmi2SetString,
        fmi2GetFMUstate,
        fmi2SetFMUstate,
        fmi2FreeFMUstate,
        fmi2SerializedFMUstateSize,
        fmi2SerializeFMUstate,
        fmi2DeSerializeFMUstate,
        fmi2GetDirectionalDerivative,
        fmi2SetRealInputDerivatives,
        fmi2GetRealOutputDerivatives,
        fmi2DoStep,
        fmi2CancelStep,
        fmi2GetStatus,
        fmi2GetRealStatus,
        fmi2GetIntegerStatus,
        fmi2GetBooleanStatus,
        fmi2GetStringStatus,
    ))
}

/// A loaded FMU library with all its FMI functions resolved. Unloaded on drop.
pub struct Library {
    // Field order: the function table is dropped before the library is unloaded.
    functions: Fmi2Functions,
    version: String,
    types_platform: String,
    path: PathBuf,
    _library: libloading::Library,
}

// SAFETY: the function pointers are plain code addresses and the loaded library is only
// unloaded on drop. FMI 2.0 requires an FMU's functions to be callable for different
// instances from different threads; per-instance exclusivity is the caller's (the safe
// layer's `Instance` is `!Sync`).
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

impl Library {
    /// Load `path`, resolve every function, and check `fmi2GetVersion()` ("2.0") and
    /// `fmi2GetTypesPlatform()` ("default").
    pub fn load(path: &Path) -> Result<Library> {
        if path.as_os_str().as_encoded_bytes().contains(&0) {
            return Err(Error::Dlopen {
                path: path.to_path_buf(),
                message: "the path contains a NUL byte".into(),
            });
        }
        let library = open(path).map_err(|e| Error::Dlopen {
            path: path.to_path_buf(),
            message: load_error_message(&e),
        })?;
        let functions = resolve(&library, path)?;
        // SAFETY: both functions take no argument and return a static string.
        let (version, types_platform) = unsafe {
            (
                string_or_empty((functions.fmi2GetVersion)()),
                string_or_empty((functions.fmi2GetTypesPlatform)()),
            )
        };
        if version != fmi2Version {
            return Err(Error::BadLibrary {
                function: "fmi2GetVersion",
                found: version,
                expected: fmi2Version,
            });
        }
        if types_platform != fmi2TypesPlatform {
            return Err(Error::BadLibrary {
                function: "fmi2GetTypesPlatform",
                found: types_platform,
                expected: fmi2TypesPlatform,
            });
        }
        Ok(Library {
            functions,
            version,
            types_platform,
            path: path.to_path_buf(),
            _library: library,
        })
    }

    /// The FMI functions, named as in C. Calling one is `unsafe`: its arguments must be
    /// what the standard demands of a master (a live component, buffers of the lengths
    /// passed, the state machine respected).
    pub fn functions(&self) -> &Fmi2Functions {
        &self.functions
    }

    /// What `fmi2GetVersion()` returned at load ("2.0").
    pub fn version(&self) -> &str {
        &self.version
    }

    /// What `fmi2GetTypesPlatform()` returned at load ("default").
    pub fn types_platform(&self) -> &str {
        &self.types_platform
    }

    /// The file this was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl std::fmt::Debug for Library {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Library")
            .field("path", &self.path)
            .field("version", &self.version)
            .finish_non_exhaustive()
    }
}

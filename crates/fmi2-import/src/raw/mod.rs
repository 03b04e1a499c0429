//! The raw layer: the FMI 2.0 C API as an FMU's shared library offers it, checked for
//! nothing. [`Library`] loads the library of this [`PLATFORM`] and resolves its
//! [`Fmi2Functions`](sys::Fmi2Functions) (fields named like the C functions, so a raw call
//! reads `(lib.functions().fmi2DoStep)(c, t, h, fmi2True)`); [`LogSink`] is a
//! `componentEnvironment` that collects the FMU's log lines, and [`callback_functions`]
//! the `fmi2CallbackFunctions` that feed it. Every C type is [`sys`]'s (`fmi2-sys`).
//! The safe layer ([`Instance`](crate::Instance)) makes every call through this.

mod library;
mod logger;
mod platform;
mod status;

pub use fmi2_sys as sys;
pub use library::Library;
pub use logger::{LogLine, LogSink, MAX_LOG_LINES, callback_functions};
pub use platform::{PLATFORM, binary_path};
pub use status::{StatusCode, StatusKind};

/// Copy a C string that the FMU returned or passed (NULL gives "").
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
pub unsafe fn string_or_empty(p: *const std::ffi::c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::ffi::CStr::from_ptr(p) }
            .to_string_lossy()
            .into_owned()
    }
}

//! A formatting `fmi2CallbackLogger` for masters (feature `logger`).
//!
//! `logger.c` implements the C-variadic callback: it formats the message with `vsnprintf` and
//! calls the [`ForwardFn`] found in the first field of the struct that the instance's
//! `componentEnvironment` points to. A master puts an [`EnvHeader`] first in its own
//! `#[repr(C)]` sink and gets whole lines of text.

use crate::{fmi2CallbackLogger, fmi2Status};
use std::ffi::{c_char, c_void};

/// Receives one formatted log line: `(env, instanceName, status, category, message)`.
pub type ForwardFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, fmi2Status, *const c_char, *const c_char);

/// The first field of whatever `componentEnvironment` points to.
#[repr(C)]
pub struct EnvHeader {
    pub forward: ForwardFn,
}

unsafe extern "C" {
    /// Defined in `logger.c`.
    fn fmi2sys_logger(
        env: *mut c_void,
        instance_name: *const c_char,
        status: fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

/// The logger to put into `fmi2CallbackFunctions`.
pub fn formatting_logger() -> fmi2CallbackLogger {
    fmi2sys_logger
}

//! The master's logger behind a safe call: the one callback the adapter calls after
//! fmi2Instantiate (memory callbacks are used by `abi.rs` itself).

use crate::sys::{Status, fmi2CallbackLogger, fmi2ComponentEnvironment};
use std::ffi::{CStr, CString};

/// The master's logger and its environment; copyable, so a model can log while the instance
/// is borrowed.
#[derive(Clone, Copy)]
pub(crate) struct Logger {
    logger: Option<fmi2CallbackLogger>,
    env: fmi2ComponentEnvironment,
}

impl Logger {
    /// # Safety
    /// `logger` and `env` as the master passed them in `fmi2CallbackFunctions`: FMI 2.0 makes
    /// them valid until fmi2FreeInstance, and the `Logger` must not be used after it.
    pub(crate) unsafe fn new(
        logger: Option<fmi2CallbackLogger>,
        env: fmi2ComponentEnvironment,
    ) -> Logger {
        Logger { logger, env }
    }

    /// Calls the master's logger with `"%s"` as the format, so a `%` in a message stays text.
    pub(crate) fn log(&self, instance: &CStr, status: Status, category: &CStr, message: &str) {
        let Some(logger) = self.logger else { return };
        let msg = CString::new(message.replace('\0', "\\0")).expect("NULs replaced");
        // SAFETY: `new`'s contract makes the logger callable with `env`; every string is
        // NUL-terminated and outlives the call, and one `%s` argument matches the format.
        unsafe {
            logger(
                self.env,
                instance.as_ptr(),
                status.raw(),
                category.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            )
        };
    }
}

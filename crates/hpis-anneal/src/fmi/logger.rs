//! Per-instance collection of the FMU's log lines.
//!
//! The C shim `logger.c` implements the variadic `fmi2CallbackLogger`,
//! formats the message and calls [`LogSink`]'s `forward` function, which is
//! the first field of the sink (the FMU's `componentEnvironment`).

use std::collections::VecDeque;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

use super::ffi::Fmi2CallbackLogger;
use super::status::Status;

/// The logger to put into `fmi2CallbackFunctions`.
pub(crate) fn c_logger() -> Fmi2CallbackLogger {
    fmi2_sys::logger::formatting_logger()
}

/// One message the FMU sent to the logger callback (already formatted).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLine {
    /// The instance name the FMU passed.
    pub instance: String,
    pub status: Status,
    pub category: String,
    pub message: String,
}

impl fmt::Display for LogLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}] [{}] {}: {}",
            self.status, self.category, self.instance, self.message
        )
    }
}

/// Maximum number of lines kept per instance; older ones are dropped.
pub const MAX_LOG_LINES: usize = 10_000;

type ForwardFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

struct Lines {
    lines: VecDeque<LogLine>,
}

/// An instance's log sink. Its address is the FMU's `componentEnvironment`;
/// `logger.c` reads the first field, so the layout is `repr(C)`.
#[repr(C)]
pub(crate) struct LogSink {
    forward: ForwardFn,
    lines: Mutex<Lines>,
    /// Lines ever pushed (a monotonic mark for "lines since a call began"). Atomic, so that
    /// taking a mark before every FMU call costs a load, not a lock.
    pushed: AtomicU64,
}

impl LogSink {
    pub(crate) fn new() -> LogSink {
        LogSink {
            forward: forward_log_line,
            lines: Mutex::new(Lines {
                lines: VecDeque::new(),
            }),
            pushed: AtomicU64::new(0),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Lines> {
        // A poisoned lock only means a panic elsewhere; the lines are fine.
        self.lines.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn push(&self, line: LogLine) {
        let mut g = self.lock();
        if g.lines.len() == MAX_LOG_LINES {
            g.lines.pop_front();
        }
        g.lines.push_back(line);
        // Under the lock, so `since` sees lines and count agree.
        self.pushed.fetch_add(1, Ordering::Release);
    }

    /// A mark to pass to [`LogSink::since`].
    pub(crate) fn mark(&self) -> u64 {
        self.pushed.load(Ordering::Acquire)
    }

    /// Copies of the lines pushed since `mark` (those still kept).
    pub(crate) fn since(&self, mark: u64) -> Vec<LogLine> {
        let g = self.lock();
        let pushed = self.pushed.load(Ordering::Acquire);
        let n = usize::try_from(pushed - mark)
            .unwrap_or(usize::MAX)
            .min(g.lines.len());
        g.lines.iter().skip(g.lines.len() - n).cloned().collect()
    }

    /// Take all kept lines.
    pub(crate) fn drain(&self) -> Vec<LogLine> {
        self.lock().lines.drain(..).collect()
    }
}

/// Copy a possibly-NULL C string.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
unsafe fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Called by `logger.c` with the formatted message.
///
/// # Safety
/// `env` points to a live [`LogSink`]; the strings are NULL or NUL-terminated.
unsafe extern "C" fn forward_log_line(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the `componentEnvironment` handed to fmi2Instantiate,
    // i.e. the boxed LogSink that lives as long as the instance.
    let sink = unsafe { &*(env as *const LogSink) };
    // SAFETY: strings from the FMU / the shim, checked for NULL.
    let line = unsafe {
        LogLine {
            instance: lossy(instance_name),
            status: Status::from_raw(status),
            category: lossy(category),
            message: lossy(message),
        }
    };
    sink.push(line);
}

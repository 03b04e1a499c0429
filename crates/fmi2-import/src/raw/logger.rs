//! Per-instance collection of the FMU's log lines, and the `fmi2CallbackFunctions` that
//! send them there.
//!
//! `fmi2_sys::logger::formatting_logger()` is the C-variadic `fmi2CallbackLogger`: it
//! formats the message and calls the [`EnvHeader`]'s `forward`, the first field of the
//! [`LogSink`] that the instance's `componentEnvironment` points to.

use std::collections::VecDeque;
use std::ffi::{c_char, c_void};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use fmi2_sys::logger::{EnvHeader, formatting_logger};
use fmi2_sys::{fmi2CallbackFunctions, fmi2Status};

use super::status::StatusCode;
use super::string_or_empty;

/// The callbacks of an instance whose log lines go to `sink`: the formatting logger,
/// `calloc` and `free`, no `stepFinished`. The FMU keeps the pointer to `sink` until
/// `fmi2FreeInstance`, so the caller keeps `sink` (and the returned struct) alive until then.
pub fn callback_functions(sink: &Arc<LogSink>) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(formatting_logger()),
        allocateMemory: Some(libc::calloc),
        freeMemory: Some(libc::free),
        stepFinished: None,
        componentEnvironment: Arc::as_ptr(sink) as *mut c_void,
    }
}

/// One message the FMU sent to the logger callback (already formatted).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLine {
    /// The instance name the FMU passed.
    pub instance: String,
    pub status: StatusCode,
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

struct Lines {
    lines: VecDeque<LogLine>,
}

/// An instance's log sink. Its address is the FMU's `componentEnvironment`;
/// the formatting logger reads the [`EnvHeader`] first, so the layout is `repr(C)`.
#[repr(C)]
pub struct LogSink {
    header: EnvHeader,
    lines: Mutex<Lines>,
    /// Lines ever pushed (a monotonic mark for "lines since a call began"). Atomic, so that
    /// taking a mark before every FMU call costs a load, not a lock.
    pushed: AtomicU64,
}

impl LogSink {
    pub fn new() -> LogSink {
        LogSink {
            header: EnvHeader {
                forward: forward_log_line,
            },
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
    pub fn mark(&self) -> u64 {
        self.pushed.load(Ordering::Acquire)
    }

    /// Copies of the lines pushed since `mark` (those still kept).
    pub fn since(&self, mark: u64) -> Vec<LogLine> {
        let g = self.lock();
        let pushed = self.pushed.load(Ordering::Acquire);
        let n = usize::try_from(pushed - mark)
            .unwrap_or(usize::MAX)
            .min(g.lines.len());
        g.lines.iter().skip(g.lines.len() - n).cloned().collect()
    }

    /// Take all kept lines.
    pub fn drain(&self) -> Vec<LogLine> {
        self.lock().lines.drain(..).collect()
    }
}

impl Default for LogSink {
    fn default() -> LogSink {
        LogSink::new()
    }
}

/// Called by the formatting logger with the formatted message.
///
/// # Safety
/// `env` points to a live [`LogSink`]; the strings are NULL or NUL-terminated.
unsafe extern "C" fn forward_log_line(
    env: *mut c_void,
    instance_name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the `componentEnvironment` handed to fmi2Instantiate,
    // i.e. the boxed LogSink that lives as long as the instance.
    let sink = unsafe { &*(env as *const LogSink) };
    // SAFETY: strings from the FMU / the formatting logger, NULL or NUL-terminated.
    let line = unsafe {
        LogLine {
            instance: string_or_empty(instance_name),
            status: StatusCode::from_raw(status),
            category: string_or_empty(category),
            message: string_or_empty(message),
        }
    };
    sink.push(line);
}

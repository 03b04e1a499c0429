//! Where an instance's log lines go: a [`Sink`] is the `componentEnvironment`, and the
//! formatting logger of `fmi2-sys` forwards each formatted line to it.

use crate::alloc;
use fmi2_sys::fmi2CallbackFunctions;
use fmi2_sys::fmi2Status;
use fmi2_sys::logger::{EnvHeader, formatting_logger};
use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;

/// One line the FMU logged.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogLine {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

impl std::fmt::Display for LogLine {
    /// `[status] category: message`, the form the tests match on.
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "[{}] {}: {}", self.status, self.category, self.message)
    }
}

/// A log sink. `#[repr(C)]` with the [`EnvHeader`] first, as the formatting logger requires.
#[repr(C)]
pub struct Sink {
    header: EnvHeader,
    lines: Mutex<Vec<LogLine>>,
}

unsafe extern "C" fn forward(
    env: *mut c_void,
    instance: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the logger passes NUL-terminated strings valid for this call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: `env` is the componentEnvironment we gave, a live `Sink` (see `callbacks`).
    let sink = unsafe { &*(env as *const Sink) };
    let line = LogLine {
        instance: text(instance),
        status,
        category: text(category),
        message: text(message),
    };
    // A poisoned sink (a test assertion failed elsewhere) still takes lines.
    sink.lines
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(line);
}

impl Sink {
    /// Boxed: its address goes to the FMU and must not move.
    pub fn new() -> Box<Sink> {
        Box::new(Sink {
            header: EnvHeader { forward },
            lines: Mutex::new(Vec::new()),
        })
    }

    /// Callbacks that log into this sink and allocate with `calloc`/`free`
    /// ([`alloc::calloc`]); change fields for fault tests. The sink must outlive every
    /// instance made with them.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        let (allocate, free) = alloc::Allocator::Libc.functions();
        fmi2CallbackFunctions {
            logger: Some(formatting_logger()),
            allocateMemory: Some(allocate),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: self as *const Sink as *mut c_void,
        }
    }

    fn locked(&self) -> std::sync::MutexGuard<'_, Vec<LogLine>> {
        self.lines.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The lines so far, removed from the sink.
    pub fn take_lines(&self) -> Vec<LogLine> {
        std::mem::take(&mut *self.locked())
    }

    /// The lines so far as `[status] category: message`, removed from the sink.
    pub fn take_log(&self) -> Vec<String> {
        self.take_lines().iter().map(LogLine::to_string).collect()
    }

    /// The lines so far as `[status] category: message`, left in the sink.
    pub fn log(&self) -> Vec<String> {
        self.locked().iter().map(LogLine::to_string).collect()
    }

    /// The last line as `[status] category: message` (empty if none), left in the sink.
    pub fn last_log(&self) -> String {
        self.locked()
            .last()
            .map(LogLine::to_string)
            .unwrap_or_default()
    }

    /// How many lines are in the sink.
    pub fn len(&self) -> usize {
        self.locked().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn clear(&self) {
        self.locked().clear();
    }

    /// The lines so far (left in the sink) that satisfy `keep`.
    pub fn lines_where(&self, keep: impl Fn(&LogLine) -> bool) -> Vec<LogLine> {
        self.locked().iter().filter(|l| keep(l)).cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sink receives the formatted text of a printf-style call, with the instance name,
    /// status and category.
    #[test]
    fn the_formatting_logger_fills_the_sink() {
        let sink = Sink::new();
        let cb = sink.callbacks();
        let log = cb.logger.expect("a logger");
        // SAFETY: a printf-style call with arguments that match its format.
        unsafe {
            log(
                cb.componentEnvironment,
                c"inst".as_ptr(),
                3,
                c"logStatusError".as_ptr(),
                c"%s: %d of %.1f".as_ptr(),
                c"fmi2DoStep".as_ptr(),
                7,
                2.5f64,
            );
        }
        assert_eq!(sink.last_log(), "[3] logStatusError: fmi2DoStep: 7 of 2.5");
        let lines = sink.take_lines();
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].instance, "inst");
        assert!(sink.is_empty());
    }
}

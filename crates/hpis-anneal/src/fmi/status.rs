//! `fmi2Status` and `fmi2StatusKind` as Rust enums.

use std::fmt;

use super::ffi::{Fmi2Status, Fmi2StatusKind};

/// The status an FMU function returned (or a log line carried).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A value outside the `fmi2Status` enum (a broken FMU).
    Unknown(i32),
}

impl Status {
    pub fn from_raw(raw: Fmi2Status) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Unknown(other),
        }
    }

    /// The `fmi2...` name of this status.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
            Status::Unknown(_) => "unknown fmi2Status",
        }
    }

    /// Whether a call returning this status is treated as successful
    /// (`fmi2OK` and `fmi2Warning`).
    pub fn is_success(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Unknown(v) => write!(f, "unknown fmi2Status {v}"),
            s => f.write_str(s.name()),
        }
    }
}

/// `fmi2StatusKind`, the argument of the `fmi2Get*Status` functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusKind {
    DoStepStatus,
    PendingStatus,
    LastSuccessfulTime,
    Terminated,
}

impl StatusKind {
    pub(crate) fn raw(self) -> Fmi2StatusKind {
        match self {
            StatusKind::DoStepStatus => 0,
            StatusKind::PendingStatus => 1,
            StatusKind::LastSuccessfulTime => 2,
            StatusKind::Terminated => 3,
        }
    }
}

//! The status an FMU hands back, and `fmi2StatusKind`.
//!
//! A correct FMU only ever returns one of the standard's [`Status`] values. A broken one can
//! return any `int`; [`StatusCode`] keeps such a value as it came instead of assuming it away.

use std::fmt;

use fmi2_sys::{
    Status, fmi2DoStepStatus, fmi2LastSuccessfulTime, fmi2PendingStatus, fmi2Status,
    fmi2StatusKind, fmi2Terminated,
};

/// An `fmi2Status` as an FMU returned or logged it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StatusCode {
    /// One of the standard's values.
    Known(Status),
    /// A value outside the `fmi2Status` enum (a broken FMU).
    OutOfRange(fmi2Status),
}

impl StatusCode {
    pub fn from_raw(raw: fmi2Status) -> StatusCode {
        Status::from_raw(raw).map_or(StatusCode::OutOfRange(raw), StatusCode::Known)
    }

    /// The standard's status, or `None` for an out-of-range value.
    pub fn known(self) -> Option<Status> {
        match self {
            StatusCode::Known(s) => Some(s),
            StatusCode::OutOfRange(_) => None,
        }
    }

    /// Whether a call returning this is treated as successful (`fmi2OK` and `fmi2Warning`).
    pub fn is_success(self) -> bool {
        matches!(self, StatusCode::Known(Status::Ok | Status::Warning))
    }
}

impl From<Status> for StatusCode {
    fn from(s: Status) -> StatusCode {
        StatusCode::Known(s)
    }
}

impl PartialEq<Status> for StatusCode {
    fn eq(&self, other: &Status) -> bool {
        *self == StatusCode::Known(*other)
    }
}

impl fmt::Display for StatusCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StatusCode::Known(s) => f.write_str(s.name()),
            StatusCode::OutOfRange(v) => write!(f, "unknown fmi2Status {v}"),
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
    pub fn raw(self) -> fmi2StatusKind {
        match self {
            StatusKind::DoStepStatus => fmi2DoStepStatus,
            StatusKind::PendingStatus => fmi2PendingStatus,
            StatusKind::LastSuccessfulTime => fmi2LastSuccessfulTime,
            StatusKind::Terminated => fmi2Terminated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_values_are_kept_and_shown() {
        assert_eq!(StatusCode::from_raw(3), Status::Error);
        assert!(StatusCode::from_raw(1).is_success());
        let broken = StatusCode::from_raw(42);
        assert_eq!(broken, StatusCode::OutOfRange(42));
        assert_eq!(broken.known(), None);
        assert!(!broken.is_success());
        assert_eq!(broken.to_string(), "unknown fmi2Status 42");
        assert_eq!(StatusCode::from(Status::Pending).to_string(), "fmi2Pending");
    }
}

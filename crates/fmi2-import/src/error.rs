//! The importer's error type.

use std::path::PathBuf;

use crate::model::VariableType;
use crate::raw::{LogLine, PLATFORM, StatusCode};

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong opening or driving an FMU.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("FMU file {path} does not exist")]
    FileNotFound { path: PathBuf },

    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{path} is not a zip archive, so not an FMU ({source})")]
    NotZip {
        path: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },

    #[error("cannot unpack FMU {path}: {source}")]
    Unzip {
        path: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },

    #[error("{path} is a zip archive but not an FMU: it has no modelDescription.xml at its root")]
    NoModelDescription { path: PathBuf },

    #[error("modelDescription.xml is malformed{}: {message}", fmt_position(*.line, *.column))]
    Xml {
        message: String,
        line: Option<usize>,
        column: Option<usize>,
    },

    #[error("the FMU is for FMI version {found:?}; only FMI 2.0 is supported")]
    WrongFmiVersion { found: String },

    #[error(
        "FMU '{model_name}' has no <CoSimulation> element (Model Exchange only); \
         this importer needs an FMI 2.0 Co-Simulation FMU"
    )]
    NotCoSimulation { model_name: String },

    #[error(
        "the FMU has no binary for {}: {expected} is missing{}",
        PLATFORM,
        fmt_platforms(.available)
    )]
    MissingBinary {
        expected: PathBuf,
        /// The platform folders found under `binaries/`.
        available: Vec<String>,
    },

    #[error("cannot load {path}: {message}")]
    Dlopen { path: PathBuf, message: String },

    #[error(
        "{library} does not export the FMI 2.0 function {symbol}{}",
        .message.as_deref().map(|m| format!(" ({m})")).unwrap_or_default()
    )]
    MissingSymbol {
        symbol: &'static str,
        library: PathBuf,
        message: Option<String>,
    },

    #[error("{function}() returned {found:?}, expected {expected:?}")]
    BadLibrary {
        function: &'static str,
        found: String,
        expected: &'static str,
    },

    #[error("no variable named {name:?} in the FMU{}", fmt_suggestions(.suggestions))]
    UnknownVariable {
        name: String,
        suggestions: Vec<String>,
    },

    #[error("variable {name:?} is of type {actual}, not {requested}")]
    WrongType {
        name: String,
        actual: VariableType,
        requested: String,
    },

    #[error(
        "enumeration variable {variable:?} has no item {item:?}; its items are: {}",
        .items.join(", ")
    )]
    UnknownEnumItem {
        variable: String,
        item: String,
        items: Vec<String>,
    },

    #[error("fmi2Instantiate returned NULL for instance {instance:?}{}", fmt_log(.log))]
    InstantiateFailed { instance: String, log: Vec<LogLine> },

    #[error("{function} returned {status} (instance {instance:?}){}", fmt_log(.log))]
    CallFailed {
        function: &'static str,
        status: StatusCode,
        instance: String,
        /// The FMU's log lines captured during the failing call.
        log: Vec<LogLine>,
    },

    #[error("{function} misbehaved (instance {instance:?}): {message}")]
    FmuMisbehaved {
        function: &'static str,
        instance: String,
        message: String,
    },

    #[error(
        "an earlier call returned fmi2Fatal: no further FMU call is allowed for any instance \
         (refused {function})"
    )]
    FmuFatal { function: &'static str },

    #[error("the FMU does not support this: {capability} is false in modelDescription.xml")]
    NotSupported { capability: &'static str },

    #[error("{what}: got {found} values for {expected} value references")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        found: usize,
    },

    #[error("string value contains a NUL byte: {0:?}")]
    NulInString(String),

    #[error("this FMU state belongs to another instance")]
    ForeignState,

    #[error("invalid argument: {0}")]
    InvalidArgument(String),
}

fn fmt_position(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(" at line {l}, column {c}"),
        (Some(l), None) => format!(" at line {l}"),
        _ => String::new(),
    }
}

fn fmt_platforms(available: &[String]) -> String {
    if available.is_empty() {
        " (the FMU contains no binaries at all; it may be a source-only FMU)".into()
    } else {
        format!(" (binaries present for: {})", available.join(", "))
    }
}

fn fmt_suggestions(s: &[String]) -> String {
    if s.is_empty() {
        String::new()
    } else {
        let quoted: Vec<String> = s.iter().map(|n| format!("{n:?}")).collect();
        format!("; did you mean {}?", quoted.join(" or "))
    }
}

fn fmt_log(log: &[LogLine]) -> String {
    if log.is_empty() {
        "; the FMU logged nothing".into()
    } else {
        let mut s = String::from("; FMU log:");
        for l in log {
            s.push_str("\n  ");
            s.push_str(&l.to_string());
        }
        s
    }
}

impl Error {
    /// The FMU's log lines attached to this error (empty if none).
    pub fn log(&self) -> &[LogLine] {
        match self {
            Error::CallFailed { log, .. } | Error::InstantiateFailed { log, .. } => log,
            _ => &[],
        }
    }

    /// The status of a failed FMU call, if this is one.
    pub fn status(&self) -> Option<StatusCode> {
        match self {
            Error::CallFailed { status, .. } => Some(*status),
            _ => None,
        }
    }
}

//! Errors of the model: every one names what is wrong, the value, and why.

use std::fmt;

/// A number as a message shows it: plain in the usual range, in exponent form beyond it
/// (Rust's plain form of 1e300 has 301 digits).
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A value outside its declared range.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeError {
    pub name: &'static str,
    pub value: f64,
    pub reason: &'static str,
    pub lo: f64,
    pub hi: f64,
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {} {}", self.name, num(self.value), self.reason)?;
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => write!(f, " (allowed: [{}, {}])", num(self.lo), num(self.hi)),
            (true, false) => write!(f, " (allowed: >= {})", num(self.lo)),
            (false, true) => write!(f, " (allowed: <= {})", num(self.hi)),
            (false, false) => Ok(()),
        }
    }
}

/// Which strut or wheel: 0 front, 1 rear.
pub fn corner_name(i: usize) -> &'static str {
    if i == 0 { "front" } else { "rear" }
}

/// Why the model cannot go on.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// A single value outside its range.
    Range(RangeError),
    /// A parameter that is in range but inconsistent with the others (names the parameter).
    Inconsistent {
        name: &'static str,
        value: f64,
        reason: String,
    },
    /// The gas volume ratio fell below the safety margin: the gas law is near its singularity.
    GasSingular {
        corner: usize,
        t: f64,
        x: f64,
        ratio: f64,
        min: f64,
    },
    /// A state or output became NaN or infinite.
    NonFinite { what: &'static str, t: f64 },
    /// The static equilibrium could not be found.
    Equilibrium { reason: String },
    /// A restored FMU state does not hang together.
    CorruptState { what: String },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Range(e) => e.fmt(f),
            ModelError::Inconsistent {
                name,
                value,
                reason,
            } if value.is_nan() => {
                write!(f, "{name}: {reason}")
            }
            ModelError::Inconsistent {
                name,
                value,
                reason,
            } => {
                write!(f, "{name} = {}: {reason}", num(*value))
            }
            ModelError::GasSingular {
                corner,
                t,
                x,
                ratio,
                min,
            } => write!(
                f,
                "at t = {t} s the {} strut is compressed to x = {x:.6} m: gas volume ratio \
                 1 - kappa*x/H0 = {ratio:.4} is below gas_volume_min = {min} (the gas law is \
                 singular at 0; the input or the stops drive the strut too far)",
                corner_name(*corner)
            ),
            ModelError::NonFinite { what, t } => {
                write!(
                    f,
                    "at t = {t} s {what} became NaN or infinite (the step diverged)"
                )
            }
            ModelError::Equilibrium { reason } => write!(f, "no static equilibrium: {reason}"),
            ModelError::CorruptState { what } => write!(f, "the FMU state is inconsistent: {what}"),
        }
    }
}

impl std::error::Error for ModelError {}

impl From<RangeError> for ModelError {
    fn from(e: RangeError) -> Self {
        ModelError::Range(e)
    }
}

//! What one objective evaluation produces, and the exact key of a point.

use serde::{Deserialize, Serialize};

/// The exact identity of a point: the IEEE-754 bits of each coordinate.
/// Two points share a key only if every coordinate is bit-for-bit equal
/// (so `0.0` and `-0.0` are different points).
pub type Key = Vec<u64>;

/// The key of `x`.
pub fn key_of(x: &[f64]) -> Key {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The outcome of evaluating the objective at one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The objective value; `+inf` for a failed evaluation. Never NaN.
    #[serde(with = "finite_or_null")]
    pub f: f64,
    /// The components the objective was built from (for an FMU study the
    /// raw value of each objective term); empty for a plain function.
    #[serde(default)]
    pub terms: Vec<f64>,
    /// Why the evaluation failed, if it did (for an FMU: the error and the
    /// FMU's log lines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

impl Evaluation {
    /// A successful evaluation with value `f` (NaN becomes a failure).
    pub fn value(f: f64) -> Evaluation {
        Evaluation::with_terms(f, Vec::new())
    }

    /// A successful evaluation with its terms (NaN becomes a failure).
    pub fn with_terms(f: f64, terms: Vec<f64>) -> Evaluation {
        if f.is_nan() {
            return Evaluation::failed("the objective value is NaN");
        }
        Evaluation {
            f,
            terms,
            failure: None,
        }
    }

    /// A failed evaluation: `f = +inf`.
    pub fn failed(reason: impl Into<String>) -> Evaluation {
        Evaluation {
            f: f64::INFINITY,
            terms: Vec::new(),
            failure: Some(reason.into()),
        }
    }

    pub fn is_failure(&self) -> bool {
        self.failure.is_some() || !self.f.is_finite()
    }
}

/// Serialises non-finite values as `null` (JSON has no infinity) and reads
/// `null` back as `+inf`.
pub(crate) mod finite_or_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

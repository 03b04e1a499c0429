//! The model's plain data, generated from `modelDescription/variables.toml`: the parameter,
//! input, output and static structs with their defaults, and the enumerations.

use super::error::RangeError;

include!(concat!(env!("OUT_DIR"), "/model_types.rs"));

/// A Real must be finite, inside `[lo, hi]`, and `> 0` where the table says `positive`.
fn check_real(
    name: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    positive: bool,
) -> Result<(), RangeError> {
    let reason = if !v.is_finite() {
        "must be finite"
    } else if positive && v <= 0.0 {
        "must be > 0"
    } else if v < lo {
        "is below its minimum"
    } else if v > hi {
        "is above its maximum"
    } else {
        return Ok(());
    };
    Err(RangeError {
        name,
        value: v,
        reason,
        lo,
        hi,
    })
}

fn check_integer(name: &'static str, v: i32, lo: i32, hi: i32) -> Result<(), RangeError> {
    if v < lo || v > hi {
        let reason = if v < lo {
            "is below its minimum"
        } else {
            "is above its maximum"
        };
        return Err(RangeError {
            name,
            value: v as f64,
            reason,
            lo: lo as f64,
            hi: hi as f64,
        });
    }
    Ok(())
}

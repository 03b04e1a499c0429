//! Number formats of the report's cells.

use super::ACCURACY;
use super::results::{Results, Run};

/// An integer in groups of three digits: "2 401 443".
pub fn thousands(x: f64) -> String {
    let n = x.round() as i64;
    let s = n.abs().to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    if n < 0 { format!("-{out}") } else { out }
}

/// A rate with about three significant digits.
pub fn rate_s(x: Option<f64>) -> String {
    match x {
        Some(v) if v >= 100.0 => thousands(v),
        Some(v) if v >= 10.0 => format!("{v:.1}"),
        Some(v) => format!("{v:.2}"),
        None => "—".into(),
    }
}

/// A relative error in percent.
pub fn pct(e: Option<f64>) -> String {
    match e {
        Some(0.0) => "0".into(),
        Some(e) if e < 1e-5 => format!("{:.1e} %", e * 100.0),
        Some(e) => format!("{:.3} %", e * 100.0),
        None => "—".into(),
    }
}

/// A ratio with two decimals (two significant digits below 0.1).
pub fn ratio_s(x: Option<f64>) -> String {
    match x {
        Some(v) if v != 0.0 && v.abs() < 0.1 => format!("{v:.2e}"),
        Some(v) => format!("{v:.2}"),
        None => "—".into(),
    }
}

/// A step in milliseconds, without the unit: "5", "12.5", "0.25".
pub fn ms_num(x: f64) -> String {
    // Rounded to 1e-6 ms: 12.5e-3 * 1e3 need not be 12.5 exactly.
    let v = (x * 1e9).round() / 1e6;
    if v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

pub fn ms(x: f64) -> String {
    format!("{} ms", ms_num(x))
}

/// Steps [s] as a list: "5, 10, 12.5, 15 ms".
pub fn steps_list(steps: &[f64]) -> String {
    if steps.is_empty() {
        return "—".into();
    }
    let v: Vec<String> = steps.iter().map(|&x| ms_num(x)).collect();
    format!("{} ms", v.join(", "))
}

/// A target's verdict.
pub fn status(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "**met**",
        Some(false) => "**missed**",
        None => "not measured",
    }
}

/// Whether an error meets the accuracy (NaN does not).
pub fn within(e: f64) -> bool {
    e < ACCURACY
}

/// An error with a ✓ when every RMS is within `ACCURACY`.
pub fn mark(e: Option<f64>) -> String {
    match e {
        Some(e) if e < ACCURACY => format!("{} ✓", pct(Some(e))),
        e => pct(e),
    }
}

/// A run's error against the fine reference, or why there is none.
pub fn err_cell(res: &Results, r: Option<&Run>) -> String {
    match r {
        Some(r) if r.error.is_some() => "failed".into(),
        Some(r) => pct(res.err(r).map(|e| e.0)),
        None => "—".into(),
    }
}

/// A run's rate, or its failure.
pub fn rate_cell(r: Option<&Run>) -> String {
    match r {
        Some(r) if r.error.is_some() => format!("failed: {}", r.error.as_deref().unwrap_or("")),
        Some(r) => rate_s(r.rate()),
        None => "—".into(),
    }
}

//! Section 12: the external road, whose inputs change at every communication point.

use super::super::LAYOUTS;
use super::super::format::{rate_s, ratio_s};
use super::super::results::Run;
use super::{Report, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    let find = |l: &str, comm: f64| {
        res.rust.iter().find(|r| {
            r.section == "external"
                && r.layout == l
                && r.comm.is_some_and(|c| (c - comm).abs() < 1e-12)
        })
    };
    if !res.rust.iter().any(|r| r.section == "external") {
        return;
    }
    let mut rows = String::new();
    for l in LAYOUTS {
        let (f10, f1) = (
            find(l, 0.01).and_then(Run::rate),
            find(l, 0.001).and_then(Run::rate),
        );
        let internal = res
            .rust("headline", "fmu", l, "default", res.default_dt, Some(0.01))
            .and_then(Run::rate);
        let _ = writeln!(
            rows,
            "| {l} | {} | {} | {} | {} |",
            rate_s(f10),
            rate_s(f1),
            ratio_s(f1.zip(f10).map(|(a, b)| a / b)),
            ratio_s(f10.zip(internal).map(|(a, b)| a / b)),
        );
    }
    w.push_str(&fill(
        include_str!("../templates/s12.md"),
        &[
            ("dt", format!("{}", res.default_dt * 1e3)),
            ("t", format!("{}", res.t)),
            ("rows", rows),
        ],
    ));
}

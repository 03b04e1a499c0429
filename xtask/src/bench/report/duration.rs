//! Section 5: cost over the simulated duration (what a run costs besides its steps).

use super::super::format::{ms_num, rate_s, ratio_s};
use super::super::results::Run;
use super::{Report, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    w.push_str(&fill(
        include_str!("../templates/s5.md"),
        &[("dt0", ms_num(res.default_dt))],
    ));
    let _ = writeln!(
        w,
        "| T [s] | native CPU [ms] | native rate | .fmu CPU [ms] | .fmu rate | .fmu / native |\n\
         |---|---|---|---|---|---|"
    );
    let mut durations: Vec<f64> = res
        .rust
        .iter()
        .filter(|r| r.section == "duration")
        .map(|r| r.t_end)
        .collect();
    durations.sort_by(f64::total_cmp);
    durations.dedup();
    for d in durations {
        let find = |kind: &str| {
            res.rust
                .iter()
                .find(|r| r.section == "duration" && r.kind == kind && r.t_end == d)
        };
        let (nat, f) = (find("native"), find("fmu"));
        let c = |r: Option<&Run>| {
            r.and_then(|r| r.cpu)
                .map_or("—".into(), |c| format!("{:.3}", c * 1e3))
        };
        let rt = |r: Option<&Run>| {
            if d > 0.0 {
                rate_s(r.and_then(Run::rate))
            } else {
                "—".into()
            }
        };
        let ratio = match (nat.and_then(|r| r.cpu), f.and_then(|r| r.cpu)) {
            (Some(a), Some(b)) if b > 0.0 => ratio_s(Some(a / b)),
            _ => "—".into(),
        };
        let _ = writeln!(
            w,
            "| {d} | {} | {} | {} | {} | {ratio} |",
            c(nat),
            rt(nat),
            c(f),
            rt(f)
        );
    }
}

//! Section 11: cost over the road's sample spacing (the step integrals' cost must not grow with
//! the knots a step spans).

use super::super::format::{rate_s, ratio_s};
use super::super::results::Run;
use super::{Report, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    let runs: Vec<&Run> = res.rust.iter().filter(|r| r.section == "road_ds").collect();
    let Some(first) = runs.first() else {
        return;
    };
    let mut spacings: Vec<f64> = runs.iter().filter_map(|r| r.road_ds).collect();
    spacings.sort_by(|a, b| b.total_cmp(a));
    spacings.dedup();
    let dt = first.dt.unwrap_or(res.default_dt);
    let find = |ds: f64, kind: &str, mode: &str| {
        runs.iter()
            .find(|r| r.road_ds == Some(ds) && r.kind == kind && r.road_mode == mode)
            .copied()
    };
    let base = spacings
        .first()
        .and_then(|&ds| find(ds, "fmu", "shared"))
        .and_then(Run::rate);
    let mut same = 0;
    let mut pairs = 0;
    let mut rows = String::new();
    for &ds in &spacings {
        let rate = |kind, mode| find(ds, kind, mode).and_then(Run::rate);
        for kind in ["native", "fmu"] {
            if let (Some(a), Some(b)) = (find(ds, kind, "shared"), find(ds, kind, "own"))
                && let (Some(x), Some(y)) = (a.rms, b.rms)
            {
                pairs += 1;
                same += usize::from(x.map(f64::to_bits) == y.map(f64::to_bits));
            }
        }
        let fmu = rate("fmu", "shared");
        let _ = writeln!(
            rows,
            "| {} mm | {:.1} | {} | {} | {} | {} | {} |",
            ds * 1e3,
            10.0 * dt / ds,
            rate_s(rate("native", "shared")),
            rate_s(rate("native", "own")),
            rate_s(fmu),
            rate_s(rate("fmu", "own")),
            ratio_s(fmu.zip(base).map(|(a, b)| a / b)),
        );
    }
    w.push_str(&fill(
        include_str!("../templates/s11.md"),
        &[
            ("dt", format!("{}", dt * 1e3)),
            ("t", format!("{}", first.t_end)),
            ("rows", rows),
            ("same", same.to_string()),
            ("pairs", pairs.to_string()),
        ],
    ));
}

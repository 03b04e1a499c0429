//! Section 3: the road generated once (shared) or by every run (own), S2 on the kernel road.

use super::super::format::{mark, ms, rate_cell, rate_s};
use super::super::kernel::Kernel;
use super::super::results::{Results, Run, distinct_steps};
use super::{Report, accuracy_pct, fill};
use std::fmt::Write as _;

/// The err cell of a shared and an own run: one value if they agree, both if not. Counts the
/// pairs with both RMS and those equal bit for bit in `pairs`.
fn both_err(res: &Results, a: Option<&Run>, b: Option<&Run>, pairs: &mut (usize, usize)) -> String {
    if let (Some(ra), Some(rb)) = (a.and_then(|r| r.rms), b.and_then(|r| r.rms)) {
        pairs.1 += 1;
        if ra == rb {
            pairs.0 += 1;
        }
    }
    let ea = a.and_then(|r| res.err(r)).map(|e| e.0);
    let eb = b.and_then(|r| res.err(r)).map(|e| e.0);
    match (a, b) {
        (None, None) => "—".to_string(),
        _ if ea == eb || eb.is_none() => mark(ea),
        _ if ea.is_none() => mark(eb),
        _ => format!("{} (own: {})", mark(ea), mark(eb)),
    }
}

/// A range of CPU times [s] in milliseconds: "3.2 ms" or "3.1 to 3.4 ms".
fn range(v: &[f64]) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if v.is_empty() {
        "—".to_string()
    } else if (hi - lo).abs() < 5e-4 {
        format!("{:.1} ms", 1e3 * lo)
    } else {
        format!("{:.1} to {:.1} ms", 1e3 * lo, 1e3 * hi)
    }
}

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    let k = res.kernel.as_ref();
    let kv = r.tg.kernel_variant.unwrap_or(0);
    let reps = res
        .headline_reps
        .map_or("several".into(), |n| n.to_string());
    w.push_str(&fill(
        include_str!("../templates/s3.md"),
        &[("reps", reps), ("accuracy", accuracy_pct())],
    ));
    if let Some(k) = k {
        w.push_str(&fill(
            include_str!("../templates/s3_kernel.md"),
            &[("road_gen", format!("{:.4}", k.road_gen_cpu))],
        ));
    }
    let _ = writeln!(w);
    let (kernel_head, kernel_sep) = if k.is_some() {
        (format!(" kernel v{kv} rate | kernel err |"), "---|---|")
    } else {
        (String::new(), "")
    };
    let _ = writeln!(
        w,
        "| step |{kernel_head} native shared | native own | native err | .fmu shared | .fmu own | \
         .fmu err |\n|---|{kernel_sep}---|---|---|---|---|---|"
    );
    let mode_steps = distinct_steps(
        res.rust
            .iter()
            .filter(|r| r.section == "road_mode")
            .filter_map(|r| r.dt),
    );
    let kernel_grid: Vec<f64> = k
        .map(Kernel::steps_ms)
        .unwrap_or_default()
        .iter()
        .map(|h| h * 1e-3)
        .collect();
    let steps = distinct_steps(kernel_grid.into_iter().chain(mode_steps.iter().copied()));
    // Shared and own runs must agree bit for bit; the err column shows both if they do not.
    let mut pairs = (0, 0);
    for &h in &steps {
        let kernel_cells = k.map_or(String::new(), |k| {
            let kb = k.row(kv, h * 1e3);
            format!(
                " {} | {} |",
                kb.map_or("—".into(), |r| format!(
                    "{} ({})",
                    rate_s(Some(k.rate(r))),
                    rate_s(Some(k.rate_with_road(r)))
                )),
                kb.map_or("—".into(), |r| mark(Some(r.maxrel)))
            )
        });
        let ns = res.mode_run("native", "shared", h);
        let no = res.mode_run("native", "own", h);
        let fs = res.mode_run("fmu", "shared", h);
        let fo = res.mode_run("fmu", "own", h);
        let _ = writeln!(
            w,
            "| {} |{kernel_cells} {} | {} | {} | {} | {} | {} |",
            ms(h),
            rate_cell(ns),
            rate_cell(no),
            both_err(res, ns, no, &mut pairs),
            rate_cell(fs),
            rate_cell(fo),
            both_err(res, fs, fo, &mut pairs),
        );
    }
    // What generating the road costs a run: own minus shared CPU at each step.
    let extra = |kind: &str| -> Vec<f64> {
        mode_steps
            .iter()
            .filter_map(|&h| {
                let s = res.mode_run(kind, "shared", h)?.cpu?;
                let o = res.mode_run(kind, "own", h)?.cpu?;
                Some(o - s)
            })
            .collect()
    };
    w.push_str(&fill(
        include_str!("../templates/s3_summary.md"),
        &[
            ("same", pairs.0.to_string()),
            ("pairs", pairs.1.to_string()),
            ("t", format!("{}", res.t)),
            ("native_extra", range(&extra("native"))),
            ("fmu_extra", range(&extra("fmu"))),
        ],
    ));
    if let Some(k) = k {
        w.push_str(&fill(
            include_str!("../templates/s3_kernel_road.md"),
            &[("road_gen_ms", format!("{:.1}", 1e3 * k.road_gen_cpu))],
        ));
    }
    if res
        .rust
        .iter()
        .any(|r| r.section == "road_mode" && r.error.is_some())
    {
        w.push_str(include_str!("../templates/s3_failed.md"));
    }
}

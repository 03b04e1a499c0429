//! The targets table: each target, what was measured, met or missed.

use super::super::format::{
    ms, ms_num, pct, rate_s, ratio_s, status, steps_list, thousands, within,
};
use super::super::kernel::Kernel;
use super::super::results::{Results, Run, close};
use super::super::targets::{
    ABI_MIN, COMM_1MS_MIN, EQUAL_ACCURACY_MIN, SPACING_SPREAD_MAX, THREADS_MIN, Targets,
};
use super::{Report, accuracy_pct, fill};
use std::fmt::Write as _;

/// Caveats of a coarsest step, in brackets: the grid's coarsest step passes (a coarser one might
/// too), or a finer step of the grid misses the accuracy (the error need not grow with the
/// step: a lucky coarse step shows as one).
fn notes(dt: Option<f64>, grid: &[f64], fails: Vec<String>) -> String {
    let mut n = Vec::new();
    if let (Some(d), Some(&last)) = (dt, grid.last())
        && close(Some(d), Some(last))
    {
        n.push("the coarsest step of its grid: a coarser one might pass too".to_string());
    }
    if !fails.is_empty() {
        n.push(format!(
            "finer steps missing the accuracy: {}",
            fails.join(", ")
        ));
    }
    if n.is_empty() {
        String::new()
    } else {
        format!(" [{}]", n.join("; "))
    }
}

/// The runs of `f`'s grid (same section, kind, layout, road, road mode) finer than `f` that miss
/// the accuracy.
fn run_fails(res: &Results, f: &Run) -> Vec<String> {
    res.rust
        .iter()
        .filter(|r| {
            r.section == f.section
                && r.kind == f.kind
                && r.layout == f.layout
                && r.road == f.road
                && r.road_mode == f.road_mode
                && r.dt.unwrap_or(0.0) < f.dt.unwrap_or(0.0) - 1e-12
        })
        .filter(|r| r.error.is_some() || res.err(r).is_none_or(|e| !within(e.0)))
        .map(|r| {
            format!(
                "{} ({})",
                r.dt.map_or("—".into(), ms),
                if r.error.is_some() {
                    "failed".into()
                } else {
                    pct(res.err(r).map(|e| e.0))
                }
            )
        })
        .collect()
}

fn fmu_desc(res: &Results, f: Option<&Run>, grid: &[f64]) -> String {
    match f {
        Some(f) => format!(
            ".fmu dt = {}, {} communication steps, {} sim-s/CPU-s, err {}{}",
            f.dt.map_or("—".into(), ms),
            f.comm.map_or("—".into(), ms),
            rate_s(f.rate()),
            pct(res.err(f).map(|e| e.0)),
            notes(f.dt, grid, run_fails(res, f))
        ),
        None => format!(".fmu: no step within {} % measured", accuracy_pct()),
    }
}

/// The rows comparing the .fmu with the C kernel at equal accuracy.
fn kernel_rows(w: &mut String, res: &Results, tg: &Targets, k: &Kernel, kv: usize) {
    let acc = accuracy_pct();
    // The grids the coarsest steps are searched on.
    let fmu_grid = res.steps("road_mode", "fmu", "kernel");
    let kernel_grid: Vec<f64> = k.steps_ms().iter().map(|h| h * 1e-3).collect();
    let kernel_fails = tg.kernel_h.map_or(Vec::new(), |h| {
        k.rows
            .iter()
            .filter(|r| r.variant == kv && r.h_ms < h - 1e-9 && !within(r.maxrel))
            .map(|r| format!("{} ms ({})", r.h_ms, pct(Some(r.maxrel))))
            .collect()
    });
    let kernel_desc = format!(
        "kernel v{kv} at h = {}, {} sim-s/CPU-s, err {}{}",
        tg.kernel_h.map_or("—".into(), |h| format!("{h} ms")),
        rate_s(tg.kernel_rate),
        pct(tg.kernel_err),
        notes(tg.kernel_h.map(|h| h * 1e-3), &kernel_grid, kernel_fails)
    );
    w.push_str(&fill(
        include_str!("../templates/targets_equal_accuracy.md"),
        &[
            ("min", format!("{EQUAL_ACCURACY_MIN}")),
            ("accuracy", acc.clone()),
            ("fmu_grid", steps_list(&fmu_grid)),
            ("kernel_grid", steps_list(&kernel_grid)),
            ("ratio", ratio_s(tg.equal_accuracy)),
            ("fmu", fmu_desc(res, tg.fmu_shared.as_ref(), &fmu_grid)),
            ("kernel", kernel_desc),
            (
                "verdict",
                status(tg.equal_accuracy.map(|r| r >= EQUAL_ACCURACY_MIN)).into(),
            ),
        ],
    ));
    w.push_str(&fill(
        include_str!("../templates/targets_own_road.md"),
        &[
            ("ratio", ratio_s(tg.equal_accuracy_own)),
            ("fmu", fmu_desc(res, tg.fmu_own.as_ref(), &fmu_grid)),
            (
                "verdict",
                status(tg.equal_accuracy_own.map(|r| r >= EQUAL_ACCURACY_MIN)).into(),
            ),
        ],
    ));
    w.push_str(&fill(
        include_str!("../templates/targets_road_gen.md"),
        &[
            ("road_gen", format!("{:.4}", k.road_gen_cpu)),
            ("samples", thousands(k.road_samples)),
            ("own", ratio_s(tg.equal_accuracy_road_gen)),
            ("shared", ratio_s(tg.equal_accuracy_road_gen_shared)),
        ],
    ));
    if let (Some(f), Some(kr)) = (tg.default_road_best.as_ref(), tg.kernel_rate) {
        let grid = res.steps("fmu_dt", "fmu", "default");
        w.push_str(&fill(
            include_str!("../templates/targets_default_road.md"),
            &[
                ("grid", steps_list(&grid)),
                ("accuracy", acc),
                ("dt", f.dt.map_or("—".into(), ms)),
                ("comm", f.comm.map_or("—".into(), ms)),
                ("rate", rate_s(f.rate())),
                ("err", pct(res.err(f).map(|e| e.0))),
                ("notes", notes(f.dt, &grid, run_fails(res, f))),
                ("ratio", ratio_s(f.rate().map(|r| r / kr))),
            ],
        ));
    }
}

pub fn write(w: &mut String, r: &Report) {
    let (res, tg) = (r.res, r.tg);
    let _ = writeln!(w, "\n## Targets\n");
    let _ = writeln!(w, "| target | measured | |\n|---|---|---|");
    if let (Some(k), Some(kv)) = (res.kernel.as_ref(), tg.kernel_variant) {
        kernel_rows(w, res, tg, k, kv);
    }
    for (l, road, ratio) in &tg.abi_ratios {
        w.push_str(&fill(
            include_str!("../templates/targets_abi.md"),
            &[
                ("min", format!("{ABI_MIN}")),
                ("layout", l.clone()),
                ("road", road.clone()),
                ("dt0", ms_num(res.default_dt)),
                ("ratio", ratio.map_or("—".into(), |x| format!("{x:.3}"))),
                ("verdict", status(ratio.map(|x| x >= ABI_MIN)).into()),
            ],
        ));
    }
    let times = |x: Option<f64>| x.map_or("—".into(), |x| format!("{x:.2}×"));
    w.push_str(&fill(
        include_str!("../templates/targets_threads.md"),
        &[
            ("min", format!("{THREADS_MIN}")),
            ("fmu", times(tg.thread_fmu)),
            ("native", times(tg.thread_native)),
            (
                "verdict",
                status(tg.thread_fmu.map(|x| x >= THREADS_MIN)).into(),
            ),
        ],
    ));
    for (layout, ratio) in &tg.comm_1ms {
        w.push_str(&fill(
            include_str!("../templates/targets_comm_1ms.md"),
            &[
                ("min", format!("{COMM_1MS_MIN}")),
                ("layout", layout.clone()),
                ("ratio", ratio_s(*ratio)),
                ("verdict", status(ratio.map(|x| x >= COMM_1MS_MIN)).into()),
            ],
        ));
    }
    let spacing = |(ds, rate): (f64, f64)| format!("{} mm: {}", ds * 1e3, rate_s(Some(rate)));
    w.push_str(&fill(
        include_str!("../templates/targets_spacing.md"),
        &[
            ("max", format!("{:.0}", SPACING_SPREAD_MAX * 100.0)),
            (
                "measured",
                match (tg.spacing_range, tg.spacing_spread()) {
                    (Some((lo, hi)), Some(s)) => format!(
                        "{:.1} % (slowest {}, fastest {})",
                        s * 100.0,
                        spacing(lo),
                        spacing(hi)
                    ),
                    _ => "not measured".into(),
                },
            ),
            (
                "verdict",
                status(tg.spacing_spread().map(|s| s <= SPACING_SPREAD_MAX)).into(),
            ),
        ],
    ));
    if res.kernel.is_none() {
        w.push_str(include_str!("../templates/targets_no_kernel.md"));
    }
}

//! Observations computed from the tables: each bullet's claim follows from the numbers it
//! quotes.

use super::super::LAYOUTS;
use super::super::callgrind::Hotspots;
use super::super::format::{ms_num, pct};
use super::super::results::{Results, max_rel};
use super::super::targets::{THREADS_MIN, best_thread};
use super::{Report, fill};
use std::fmt::Write as _;

/// Other processes' load [cores] under which the machine counts as quiet for the threads.
const THREADS_QUIET: f64 = 0.2;

/// Symbols of the FMI layers, as opposed to the model's own code: the exported `fmi2*`
/// functions and the crates named for the standard (`fmi2_export`, `fmi2_import`, `fmi2_sys`),
/// the model's FMI face `hpis::fmi`, and the harness.
fn fmi_layer(symbol: &str) -> bool {
    symbol.contains("fmi2") || symbol.contains("hpis::fmi::") || symbol.starts_with("hpis_bench")
}

pub fn write(w: &mut String, r: &Report) {
    w.push_str(include_str!("../templates/observations.md"));
    communication_step(w, r.res);
    road_cost(w, r.res);
    per_call(w, r.res);
    profiles(w, r.hot);
    threads(w, r);
}

/// Communication steps that split the internal step.
fn communication_step(w: &mut String, res: &Results) {
    let dt0 = res.default_dt;
    // The largest difference: (it, layout, road, err at 1 ms, err at 10 ms).
    type Worst<'a> = (f64, &'a str, &'a str, Option<f64>, Option<f64>);
    let mut worst: Option<Worst> = None;
    let mut cost_ratio = Vec::new();
    for road in ["default", "kernel"] {
        for l in LAYOUTS {
            let a = res.rust("headline", "fmu", l, road, dt0, Some(0.01));
            let b = res.rust("headline", "fmu", l, road, dt0, Some(0.001));
            if let (Some(a), Some(b)) = (a, b)
                && let (Some(ra), Some(rb)) = (a.rms, b.rms)
            {
                let d = max_rel(&rb, &ra).0;
                if worst.as_ref().is_none_or(|w| d > w.0) {
                    let e = |r| res.err(r).map(|e| e.0);
                    worst = Some((d, l, road, e(b), e(a)));
                }
                if let (Some(ca), Some(cb)) = (a.cpu, b.cpu) {
                    cost_ratio.push(cb / ca);
                }
            }
        }
    }
    let Some((d, layout, road, err_1ms, err_10ms)) = worst else {
        return;
    };
    let lo = cost_ratio.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = cost_ratio.iter().copied().fold(0.0, f64::max);
    w.push_str(if d > 0.0 {
        include_str!("../templates/obs_comm_step_changes.md")
    } else {
        include_str!("../templates/obs_comm_step_same.md")
    });
    if d == 0.0 {
        // Bit for bit: the dense output served the points inside the steps.
        w.push_str(&fill(
            include_str!("../templates/obs_comm_step_dense.md"),
            &[
                ("dt0", ms_num(dt0)),
                ("lo", format!("{lo:.2}")),
                ("hi", format!("{hi:.2}")),
            ],
        ));
        return;
    }
    w.push_str(&fill(
        include_str!("../templates/obs_comm_step.md"),
        &[
            ("dt0", ms_num(dt0)),
            ("lo", format!("{lo:.1}")),
            ("hi", format!("{hi:.1}")),
            ("moved", pct(Some(d))),
            ("layout", layout.to_string()),
            ("road", road.to_string()),
            ("err_1ms", pct(err_1ms)),
            ("err_10ms", pct(err_10ms)),
        ],
    ));
    if d > 0.0
        && let (Some(e1), Some(e10)) = (err_1ms, err_10ms)
    {
        w.push_str(if e1 < e10 {
            include_str!("../templates/obs_comm_step_closer.md")
        } else {
            include_str!("../templates/obs_comm_step_farther.md")
        });
    }
}

/// What the kernel road costs the native model, shared and own.
fn road_cost(w: &mut String, res: &Results) {
    let dt0 = res.default_dt;
    let cpu = |road: &str| {
        res.rust("headline", "native", "S2", road, dt0, None)
            .and_then(|r| r.cpu)
    };
    let (Some(nd), Some(nk)) = (cpu("default"), cpu("kernel")) else {
        return;
    };
    // Own over shared, both from section 3 (the same interleaved repetitions).
    let own_over_shared = match (
        res.mode_run("native", "own", dt0).and_then(|r| r.cpu),
        res.mode_run("native", "shared", dt0).and_then(|r| r.cpu),
    ) {
        (Some(o), Some(s)) if s > 0.0 => format!("{:.2}", o / s),
        _ => "—".into(),
    };
    w.push_str(&fill(
        include_str!("../templates/obs_road_cost.md"),
        &[
            ("dt0", ms_num(dt0)),
            ("ratio", format!("{:.1}", nk / nd)),
            ("pieces", format!("{:.0}", 10.0 / 0.0025)),
            ("own_over_shared", own_over_shared),
        ],
    ));
    if let Some(k) = res.kernel.as_ref() {
        w.push_str(&fill(
            include_str!("../templates/obs_road_cost_kernel.md"),
            &[(
                "ns_per_sample",
                format!("{:.1}", 1e9 * k.road_gen_cpu / k.road_samples.max(1.0)),
            )],
        ));
    }
}

/// Per-call overheads of the importer and fmpy over the native model.
fn per_call(w: &mut String, res: &Results) {
    let dt0 = res.default_dt;
    let mut overhead = Vec::new();
    for l in LAYOUTS {
        let n = res
            .rust("headline", "native", l, "default", dt0, None)
            .and_then(|r| r.cpu);
        let f = res
            .rust("headline", "fmu", l, "default", dt0, Some(0.01))
            .and_then(|r| r.cpu);
        let p = Results::find(
            &res.python,
            "fmpy",
            "fmpy_loop",
            l,
            "default",
            Some(dt0),
            Some(0.01),
        )
        .and_then(|r| r.cpu);
        let calls = res.t / 0.01;
        if let (Some(n), Some(f)) = (n, f) {
            overhead.push(format!(
                "{l}: importer + FMI wrapper {:.0} ns{}",
                (f - n) / calls * 1e9,
                p.map_or(String::new(), |p| format!(
                    ", fmpy {:.2} µs",
                    (p - n) / calls * 1e6
                ))
            ));
        }
    }
    if !overhead.is_empty() {
        w.push_str(include_str!("../templates/obs_per_call.md"));
        let _ = writeln!(w, "  {}.", overhead.join("; "));
    }
}

/// The four largest exclusive shares of a profile.
fn top(h: &Hotspots) -> String {
    h.by_symbol
        .iter()
        .take(4)
        .map(|(s, ex, _)| format!("`{s}` {:.1} %", 100.0 * *ex as f64 / h.total.max(1) as f64))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the profiles show: 1 ms steps, the own road, and the .fmu's extra instructions.
fn profiles(w: &mut String, hot: &[Hotspots]) {
    if let Some(h) = hot.iter().find(|h| h.extra && !h.own_road) {
        w.push_str(include_str!("../templates/obs_1ms.md"));
        let _ = writeln!(w, "  {}.", top(h));
    }
    if let Some(h) = hot.iter().find(|h| h.own_road) {
        w.push_str(include_str!("../templates/obs_own_road.md"));
        let _ = writeln!(w, "  {}.", top(h));
        if let Some(s) = hot.iter().find(|s| s.road == h.road && s.fmu) {
            w.push_str(&fill(
                include_str!("../templates/obs_own_road_shared.md"),
                &[(
                    "ratio",
                    format!("{:.2}", h.total as f64 / s.total.max(1) as f64),
                )],
            ));
            let _ = writeln!(w, "  {}.", top(s));
        }
    }
    for road in ["default", "kernel"] {
        let (Some(n), Some(f)) = (
            hot.iter().find(|h| h.road == road && !h.fmu && !h.extra),
            hot.iter().find(|h| h.road == road && h.fmu),
        ) else {
            continue;
        };
        let fmi: u64 = f
            .by_symbol
            .iter()
            .filter(|(s, _, _)| fmi_layer(s))
            .map(|s| s.1)
            .sum();
        let extra = f.total as f64 - n.total as f64;
        let of_native = |x: f64| 100.0 * x / n.total.max(1) as f64;
        w.push_str(&fill(
            include_str!("../templates/obs_fmi_layers.md"),
            &[
                ("road", road.to_string()),
                ("extra", format!("{:+.1}", of_native(extra))),
                ("fmi", format!("{:.1}", of_native(fmi as f64))),
                ("rest", format!("{:+.1}", of_native(extra - fmi as f64))),
            ],
        ));
    }
}

/// How two threads scale, and why.
fn threads(w: &mut String, r: &Report) {
    let (res, tg) = (r.res, r.tg);
    let (Some(f), Some(n)) = (tg.thread_fmu, tg.thread_native) else {
        return;
    };
    let load = ["fmu", "native"]
        .iter()
        .flat_map(|k| [1, 2].map(|n| best_thread(res, k, n)))
        .flatten()
        .filter_map(|j| j["others"].as_f64())
        .fold(0.0, f64::max);
    w.push_str(&fill(
        include_str!("../templates/obs_threads.md"),
        &[("fmu", format!("{f:.2}")), ("native", format!("{n:.2}"))],
    ));
    let quiet = [
        ("quiet", format!("{THREADS_QUIET}")),
        ("target", format!("{THREADS_MIN}")),
    ];
    w.push_str(&if load >= THREADS_QUIET {
        fill(
            include_str!("../templates/obs_threads_loaded.md"),
            &[("load", format!("{load:.2}"))],
        )
    } else if n < THREADS_MIN {
        fill(include_str!("../templates/obs_threads_machine.md"), &quiet)
    } else if f < THREADS_MIN {
        fill(include_str!("../templates/obs_threads_fmu.md"), &quiet)
    } else {
        fill(include_str!("../templates/obs_threads_quiet.md"), &quiet)
    });
    // The same ratio round by round, to show how much the machine moved it.
    let per_round = |kind: &str| -> Option<(f64, f64)> {
        let rate = |round: u64, n: u64| {
            res.threads.iter().find_map(|j| {
                (j["kind"] == kind
                    && j["threads"].as_u64() == Some(n)
                    && j["round"].as_u64() == Some(round))
                .then(|| j["evals_per_wall_s"].as_f64())
                .flatten()
            })
        };
        let ratios: Vec<f64> = (0..16)
            .filter_map(|r| Some(rate(r, 2)? / rate(r, 1)?))
            .collect();
        let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ratios.iter().copied().fold(0.0, f64::max);
        (!ratios.is_empty()).then_some((lo, hi))
    };
    if let (Some((a, b)), Some((c, d))) = (per_round("fmu"), per_round("native")) {
        w.push_str(&fill(
            include_str!("../templates/obs_threads_rounds.md"),
            &[
                ("fmu_lo", format!("{a:.2}")),
                ("fmu_hi", format!("{b:.2}")),
                ("native_lo", format!("{c:.2}")),
                ("native_hi", format!("{d:.2}")),
            ],
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::fmi_layer;

    #[test]
    fn fmi_layer_symbols_are_told_from_the_model() {
        assert!(fmi_layer("fmi2DoStep"));
        assert!(fmi_layer("fmi2_import::instance::Instance::do_step"));
        assert!(fmi_layer("hpis::fmi::Hpis::set_real"));
        assert!(fmi_layer(
            "<hpis::fmi::Hpis as fmi2_export::Model>::do_step"
        ));
        assert!(fmi_layer("hpis_bench::fmu_once"));
        assert!(!fmi_layer("hpis::sim::Simulation::advance"));
        assert!(!fmi_layer("hpis::model::road::Road::step"));
    }
}

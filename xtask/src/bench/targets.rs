//! The targets: the ratios the benchmarks are for, computed from the results.

use super::LAYOUTS;
use super::results::{Results, Run};
use serde_json::Value;

/// (3)/(1): the .fmu through the importer against the C kernel at equal accuracy.
pub const EQUAL_ACCURACY_MIN: f64 = 0.5;
/// (3)/(2): the .fmu through the importer against the native model at 10 ms steps.
pub const ABI_MIN: f64 = 0.95;
/// Evaluations on 2 threads over 1.
pub const THREADS_MIN: f64 = 1.8;
/// The .fmu at 1 ms communication steps over its own 10 ms rate (default road).
pub const COMM_1MS_MIN: f64 = 0.8;
/// The largest spread of the .fmu's shared-road rates over the road's sample spacings
/// (fastest over slowest, minus one).
pub const SPACING_SPREAD_MAX: f64 = 0.15;

/// The targets' measured values (None: not measured).
pub struct Targets {
    /// (3)/(1) at equal accuracy, the .fmu on the shared road (the headline).
    pub equal_accuracy: Option<f64>,
    /// The same, each .fmu run generating its own road.
    pub equal_accuracy_own: Option<f64>,
    /// The kernel's road generation charged to it: against the .fmu's own-road and
    /// shared-road runs.
    pub equal_accuracy_road_gen: Option<f64>,
    pub equal_accuracy_road_gen_shared: Option<f64>,
    /// The .fmu's runs at its coarsest dt within the accuracy (road-mode section).
    pub fmu_shared: Option<Run>,
    pub fmu_own: Option<Run>,
    pub kernel_h: Option<f64>,
    pub kernel_rate: Option<f64>,
    pub kernel_err: Option<f64>,
    /// The kernel variant compared with (the fastest exact one); None without a kernel.
    pub kernel_variant: Option<usize>,
    pub abi_ratios: Vec<(String, String, Option<f64>)>,
    pub thread_fmu: Option<f64>,
    pub thread_native: Option<f64>,
    /// Per layout on the default road: the .fmu's rate at 1 ms over its rate at 10 ms.
    pub comm_1ms: Vec<(String, Option<f64>)>,
    pub default_road_best: Option<Run>,
    /// The .fmu's shared-road rates over the road's sample spacing: (spacing [m], rate) of
    /// the slowest and of the fastest.
    pub spacing_range: Option<((f64, f64), (f64, f64))>,
}

impl Targets {
    /// Fastest over slowest minus one, of the rates over the road's spacing.
    pub fn spacing_spread(&self) -> Option<f64> {
        self.spacing_range.map(|((_, lo), (_, hi))| hi / lo - 1.0)
    }
}

impl Targets {
    /// Whether a target is missed or could not be measured (the kernel's, only with a kernel).
    pub fn missed(&self) -> bool {
        let kernel_missed = self.kernel_variant.is_some()
            && (self.equal_accuracy.is_none_or(|r| r < EQUAL_ACCURACY_MIN)
                || self
                    .equal_accuracy_own
                    .is_none_or(|r| r < EQUAL_ACCURACY_MIN));
        kernel_missed
            || self
                .abi_ratios
                .iter()
                .any(|(_, _, r)| r.is_none_or(|r| r < ABI_MIN))
            || self.thread_fmu.is_none_or(|r| r < THREADS_MIN)
            || self
                .comm_1ms
                .iter()
                .any(|(_, r)| r.is_none_or(|r| r < COMM_1MS_MIN))
            || self.spacing_spread().is_none_or(|s| s > SPACING_SPREAD_MAX)
    }
}

/// The fastest of the rounds' `n`-thread runs of `kind` (by evaluations per wall-second): best
/// of the repetitions, as every rate of this report. Choosing a round by the other processes'
/// load did not work: it is near zero in every round, while the cores a VM's two threads get
/// still vary from round to round.
pub fn best_thread<'a>(res: &'a Results, kind: &str, n: u64) -> Option<&'a Value> {
    res.threads
        .iter()
        .filter(|j| j["kind"] == kind && j["threads"].as_u64() == Some(n) && j["error"].is_null())
        .max_by(|a, b| {
            let r = |j: &Value| j["evals_per_wall_s"].as_f64().unwrap_or(0.0);
            r(a).total_cmp(&r(b))
        })
}

/// Evaluations per wall-second on 2 threads over 1, best round of each.
fn thread_scaling(res: &Results, kind: &str) -> Option<f64> {
    let one = best_thread(res, kind, 1)?["evals_per_wall_s"].as_f64()?;
    let two = best_thread(res, kind, 2)?["evals_per_wall_s"].as_f64()?;
    Some(two / one)
}

/// Computes the targets from the results.
pub fn targets(res: &Results) -> Targets {
    let kernel = res.kernel.as_ref();
    let kv = kernel.map(|k| k.best_variant());
    let kc = kernel.zip(kv).and_then(|(k, v)| k.coarsest(v));
    // The FMU through the importer at its coarsest dt within the accuracy, S2, kernel road,
    // from the road-mode section (interleaved repetitions), in either road mode.
    let fmu_shared = res.coarsest_within("road_mode", "fmu", "kernel", "shared");
    let fmu_own = res.coarsest_within("road_mode", "fmu", "kernel", "own");
    let over = |f: Option<&Run>, with_road: bool| match (f, kernel, kc) {
        (Some(f), Some(k), Some(r)) => {
            let kernel_rate = if with_road {
                k.rate_with_road(r)
            } else {
                k.rate(r)
            };
            f.rate().map(|x| x / kernel_rate)
        }
        _ => None,
    };
    let mut abi_ratios = Vec::new();
    for road in ["default", "kernel"] {
        for l in LAYOUTS {
            let nat = res.rust("headline", "native", l, road, res.default_dt, None);
            let f10 = res.rust("headline", "fmu", l, road, res.default_dt, Some(0.01));
            let r = match (nat.and_then(Run::rate), f10.and_then(Run::rate)) {
                (Some(n), Some(f)) => Some(f / n),
                _ => None,
            };
            abi_ratios.push((l.to_string(), road.to_string(), r));
        }
    }
    let comm_1ms = LAYOUTS
        .iter()
        .map(|l| {
            let at = |c| {
                res.rust("headline", "fmu", l, "default", res.default_dt, Some(c))
                    .and_then(Run::rate)
            };
            (l.to_string(), at(0.001).zip(at(0.01)).map(|(a, b)| a / b))
        })
        .collect();
    let spacing: Vec<(f64, f64)> = res
        .rust
        .iter()
        .filter(|r| r.section == "road_ds" && r.kind == "fmu" && r.road_mode == "shared")
        .filter_map(|r| r.road_ds.zip(r.rate()))
        .collect();
    let by_rate = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
    let spacing_range = spacing
        .iter()
        .min_by(by_rate)
        .copied()
        .zip(spacing.iter().max_by(by_rate).copied());
    Targets {
        spacing_range,
        comm_1ms,
        equal_accuracy: over(fmu_shared, false),
        equal_accuracy_own: over(fmu_own, false),
        equal_accuracy_road_gen: over(fmu_own, true),
        equal_accuracy_road_gen_shared: over(fmu_shared, true),
        fmu_shared: fmu_shared.cloned(),
        fmu_own: fmu_own.cloned(),
        kernel_h: kc.map(|r| r.h_ms),
        kernel_rate: kernel.zip(kc).map(|(k, r)| k.rate(r)),
        kernel_err: kc.map(|r| r.maxrel),
        kernel_variant: kv,
        abi_ratios,
        thread_fmu: thread_scaling(res, "fmu"),
        thread_native: thread_scaling(res, "native"),
        default_road_best: res
            .coarsest_within("fmu_dt", "fmu", "default", "shared")
            .cloned(),
    }
}

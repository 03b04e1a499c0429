//! Section 6: parallel instances, 1 and 2 threads.

use super::super::THREADS_T;
use super::super::format::rate_s;
use super::super::targets::best_thread;
use super::{Report, fill};
use serde_json::Value;
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    w.push_str(&fill(
        include_str!("../templates/s6.md"),
        &[("threads_t", format!("{THREADS_T}"))],
    ));
    let _ = writeln!(
        w,
        "| | threads | round | evaluations | wall [s] | evaluations / wall-s | sim-s / wall-s | CPU \
         per evaluation [ms] | cores obtained | other processes [cores] | scaling |\n\
         |---|---|---|---|---|---|---|---|---|---|---|"
    );
    for kind in ["fmu", "native"] {
        let one = best_thread(res, kind, 1).and_then(|j| j["evals_per_wall_s"].as_f64());
        for n in [1u64, 2] {
            let Some(j) = best_thread(res, kind, n) else {
                continue;
            };
            let evals = j["evals"].as_f64().unwrap_or(0.0);
            let cpu: f64 = j["cpu_per_thread"]
                .as_array()
                .map(|a| a.iter().filter_map(Value::as_f64).sum())
                .unwrap_or(0.0);
            let eps = j["evals_per_wall_s"].as_f64();
            let _ = writeln!(
                w,
                "| {} | {n} | {} | {evals} | {:.3} | {:.1} | {} | {:.2} | {:.2} | {:.2} | {} |",
                if kind == "fmu" {
                    ".fmu via the importer"
                } else {
                    "native"
                },
                j["round"]
                    .as_u64()
                    .map_or("—".into(), |r| (r + 1).to_string()),
                j["wall"].as_f64().unwrap_or(0.0),
                eps.unwrap_or(0.0),
                rate_s(j["sim_s_per_wall_s"].as_f64()),
                cpu / evals.max(1.0) * 1e3,
                j["cores_obtained"].as_f64().unwrap_or(0.0),
                j["others"].as_f64().unwrap_or(0.0),
                match (eps, one) {
                    (Some(e), Some(o)) => format!("{:.2}×", e / o),
                    _ => "—".into(),
                }
            );
        }
    }
}

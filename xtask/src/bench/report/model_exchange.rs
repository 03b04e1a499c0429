//! Section 10: the Model Exchange interface under fmpy's CVode against Co-Simulation.

use super::super::format::rate_s;
use super::super::results::Run;
use super::{Report, fill};
use std::fmt::Write as _;

const KINDS: [(&str, &str); 3] = [
    ("cs", "Co-Simulation (RK4 inside)"),
    ("me_cvode_default", "ME, CVode rtol 1e-5 (fmpy's default)"),
    ("me_cvode_1e-7", "ME, CVode rtol 1e-7"),
];

pub fn write(w: &mut String, r: &Report) {
    let runs: Vec<&Run> = r
        .res
        .python
        .iter()
        .filter(|x| x.section == "fmpy_me")
        .collect();
    let Some(t) = runs.first().map(|x| x.t_end) else {
        return;
    };
    w.push_str(&fill(
        include_str!("../templates/model_exchange.md"),
        &[("t", format!("{t}"))],
    ));
    let _ = writeln!(
        w,
        "| layout | interface | CPU [s] | sim-s / CPU-s | fmi2GetDerivatives per sim-s | event \
         iterations | RMS vs CS |\n|---|---|---|---|---|---|---|"
    );
    for layout in ["S0", "S1", "S2"] {
        let find = |kind: &str| runs.iter().find(|x| x.layout == layout && x.kind == kind);
        let cs = find("cs").and_then(|x| x.rms);
        for (kind, label) in KINDS {
            let Some(run) = find(kind) else { continue };
            if let Some(e) = &run.error {
                let _ = writeln!(w, "| {layout} | {label} | failed: {e} | | | | |");
                continue;
            }
            let cpu = run.cpu.map_or("—".into(), |c| format!("{c:.2}"));
            let per_s = run
                .nfev
                .map_or("—".into(), |n| format!("{:.0}", n as f64 / run.t_end));
            let events = run.events.map_or("—".into(), |n| n.to_string());
            let diff = match (run.rms, cs) {
                _ if kind == "cs" => "—".to_string(),
                (Some(a), Some(b)) => {
                    let worst = a
                        .iter()
                        .zip(&b)
                        .map(|(x, y)| ((x - y) / y).abs())
                        .fold(0.0, f64::max);
                    format!("{worst:.1e}")
                }
                _ => "—".to_string(),
            };
            let _ = writeln!(
                w,
                "| {layout} | {label} | {cpu} | {} | {per_s} | {events} | {diff} |",
                rate_s(run.rate())
            );
        }
    }
    let _ = writeln!(w);
}

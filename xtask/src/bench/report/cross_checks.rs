//! Section 7: cross-checks of the RMS values: SciPy, the C kernel, and the masters.

use super::super::format::{ms, pct};
use super::super::results::{Results, max_rel};
use super::super::{LAYOUTS, SCIPY_T, rms_labels};
use super::{Report, fill};
use std::fmt::Write as _;

/// The largest relative difference of `b` from `a`, or "—".
fn diff(a: Option<[f64; 6]>, b: Option<[f64; 6]>) -> String {
    match (a, b) {
        (Some(a), Some(b)) => pct(Some(max_rel(&b, &a).0)),
        _ => "—".into(),
    }
}

/// Relative differences per index: "+1.23e-5 | ...".
fn per_index(a: &[f64; 6], b: &[f64; 6]) -> String {
    (0..6)
        .map(|i| format!("{:+.2e}", a[i] / b[i] - 1.0))
        .collect::<Vec<_>>()
        .join(" | ")
}

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    let dt0 = res.default_dt;
    w.push_str(&fill(
        include_str!("../templates/s7_scipy.md"),
        &[("scipy_t", format!("{SCIPY_T}"))],
    ));
    let _ = writeln!(
        w,
        "| layout | {} | largest |\n|---|---|---|---|---|---|---|---|",
        rms_labels().join(" | ")
    );
    for l in LAYOUTS {
        let sc = res
            .python
            .iter()
            .find(|r| r.kind == "solve_ivp_DOP853_1e-8" && r.layout == l);
        match (
            sc.and_then(|r| r.rms),
            sc.and_then(|r| res.fine(l, "default", r.t_end)),
        ) {
            (Some(a), Some(b)) => {
                let _ = writeln!(
                    w,
                    "| {l} | {} | {} |",
                    per_index(&a, &b),
                    pct(Some(max_rel(&a, &b).0))
                );
            }
            _ => {
                let _ = writeln!(w, "| {l} | not measured |||||||");
            }
        }
    }
    if let Some(k) = res.kernel.as_ref() {
        w.push_str(&fill(
            include_str!("../templates/s7_kernel.md"),
            &[("t", format!("{}", res.t))],
        ));
        if let (Some(kf), Some(ff)) = (k.finest(0), res.fine("S2", "kernel", res.t)) {
            let _ = writeln!(
                w,
                "| | {} |\n|---|---|---|---|---|---|---|",
                rms_labels().join(" | ")
            );
            let _ = writeln!(w, "| kernel / FMU − 1 | {} |", per_index(&kf.rms, &ff));
        }
    }
    w.push_str(include_str!("../templates/s7_masters.md"));
    let _ = writeln!(w, "| comparison | S0 | S1 | S2 |\n|---|---|---|---|");
    let row = |w: &mut String, label: String, cell: &dyn Fn(&str) -> String| {
        let cells: String = LAYOUTS.iter().map(|l| format!(" {} |", cell(l))).collect();
        let _ = writeln!(w, "| {label} |{cells}");
    };
    let fmu = |l: &str, road: &str, comm: f64| {
        res.rust("headline", "fmu", l, road, dt0, Some(comm))
            .and_then(|r| r.rms)
    };
    for road in ["default", "kernel"] {
        row(
            w,
            format!(
                ".fmu (importer, 10 ms) vs native, dt = {}, {road} road",
                ms(dt0)
            ),
            &|l| {
                let nat = res
                    .rust("headline", "native", l, road, dt0, None)
                    .and_then(|r| r.rms);
                diff(nat, fmu(l, road, 0.01))
            },
        );
    }
    for comm in [0.01, 0.001] {
        row(
            w,
            format!(
                "fmpy vs the Rust importer, {} steps, default road",
                ms(comm)
            ),
            &|l| {
                let p = Results::find(
                    &res.python,
                    "fmpy",
                    "fmpy_loop",
                    l,
                    "default",
                    Some(dt0),
                    Some(comm),
                )
                .and_then(|r| r.rms);
                diff(fmu(l, "default", comm), p)
            },
        );
    }
    for road in ["default", "kernel"] {
        row(
            w,
            format!(
                ".fmu at 1 ms vs 10 ms communication steps (dt = {}), {road} road",
                ms(dt0)
            ),
            &|l| diff(fmu(l, road, 0.01), fmu(l, road, 0.001)),
        );
    }
}

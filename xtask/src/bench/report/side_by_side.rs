//! Section 1: every master side by side, S0, S1 and S2, at the default accuracy.

use super::super::format::{err_cell, ms, ms_num, pct, rate_cell, rate_s, ratio_s};
use super::super::kernel::KernelRow;
use super::super::results::{Results, Run, close};
use super::super::{LAYOUTS, SCIPY_T};
use super::{Report, accuracy_pct, fill};
use std::fmt::Write as _;

/// The Python rows and their labels (the SciPy model and its RK4, on the default road only).
const SCIPY_ROWS: [(&str, &str); 3] = [
    (
        "solve_ivp_DOP853_1e-8",
        "(5) SciPy `hpis_ref.simulate`: solve_ivp DOP853, rtol 1e-8",
    ),
    (
        "solve_ivp_RK45_1e-5",
        "(5) SciPy `hpis_ref.simulate`: solve_ivp RK45, rtol 1e-5",
    ),
    (
        "python_rk4_5ms",
        "(5) Python `hpis_ref.simulate_rk4`: RK4, h = 5 ms",
    ),
];

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    let k = res.kernel.as_ref();
    let kv = r.tg.kernel_variant.unwrap_or(0);
    w.push_str(&fill(
        include_str!("../templates/s1.md"),
        &[
            ("dt0", ms_num(res.default_dt)),
            (
                "reps",
                res.headline_reps
                    .map_or("several".into(), |n| n.to_string()),
            ),
            (
                "reps_1ms",
                res.headline_reps
                    .map_or("fewer".into(), |n| n.min(5).to_string()),
            ),
        ],
    ));
    if k.is_some() {
        w.push_str(&fill(
            include_str!("../templates/s1_kernel.md"),
            &[("accuracy", accuracy_pct()), ("kv", kv.to_string())],
        ));
    }
    let _ = writeln!(w);
    for road in ["default", "kernel"] {
        road_table(w, res, r, road);
    }
    w.push_str(&fill(
        include_str!("../templates/s1_scipy.md"),
        &[("scipy_t", format!("{SCIPY_T}"))],
    ));
}

fn road_table(w: &mut String, res: &Results, r: &Report, road: &str) {
    let t = res.t;
    let dt0 = res.default_dt;
    let k = res.kernel.as_ref();
    let kv = r.tg.kernel_variant.unwrap_or(0);
    let kbest = k.zip(r.tg.kernel_h).and_then(|(k, h)| k.row(kv, h));
    let kbase = k.zip(r.tg.kernel_h).and_then(|(k, h)| k.row(0, h));
    let _ = writeln!(
        w,
        "### {} road\n\n| | S0 rate | S0 err | S1 rate | S1 err | S2 rate | S2 err |{} S2 vs (2) |\n\
         |---|---|---|---|---|---|---|{}---|",
        if road == "default" {
            "Default (2.5 cm)"
        } else {
            "Kernel (2.5 mm)"
        },
        if k.is_some() { " S2 vs (1) |" } else { "" },
        if k.is_some() { "---|" } else { "" },
    );
    let nat_s2 = res
        .rust("headline", "native", "S2", road, dt0, None)
        .and_then(Run::rate);
    // The "vs (1)" cell, with a kernel only.
    let vs1 = |x: Option<f64>| match (k, x, kbest) {
        (None, _, _) => String::new(),
        (Some(k), Some(x), Some(kr)) if road == "kernel" => {
            format!(" {} |", ratio_s(Some(x / k.rate(kr))))
        }
        _ => " — |".into(),
    };
    let vs2 = |x: Option<f64>| match (x, nat_s2) {
        (Some(x), Some(n)) => ratio_s(Some(x / n)),
        _ => "—".into(),
    };
    if let Some(k) = k.filter(|_| road == "kernel") {
        let name = |v: usize| k.names.get(&v).map_or("", String::as_str);
        let rows: [(String, Option<&KernelRow>); 2] = [
            (
                format!(
                    "(1) C kernel v{kv} ({}), h = {}",
                    name(kv),
                    r.tg.kernel_h.map_or("—".into(), |h| format!("{h} ms"))
                ),
                kbest,
            ),
            (format!("(1) C kernel v0 ({}), same h", name(0)), kbase),
        ];
        for (label, row) in rows {
            let rate = row.map(|x| k.rate(x));
            let _ = writeln!(
                w,
                "| {label} | — | — | — | — | {} | {} |{} {} |",
                rate_s(rate),
                pct(row.map(|x| x.maxrel)),
                vs1(rate),
                vs2(rate)
            );
        }
    }
    let mut line = |label: String, get: &dyn Fn(&str) -> Option<Run>| {
        let mut cells = String::new();
        let mut s2 = None;
        for l in LAYOUTS {
            let run = get(l);
            let _ = write!(
                cells,
                " {} | {} |",
                rate_cell(run.as_ref()),
                err_cell(res, run.as_ref())
            );
            if l == "S2" {
                s2 = run.as_ref().and_then(Run::rate);
            }
        }
        let _ = writeln!(w, "| {label} |{cells}{} {} |", vs1(s2), vs2(s2));
    };
    line(format!("(2) native Rust API, dt = {}", ms(dt0)), &|l| {
        res.rust("headline", "native", l, road, dt0, None).cloned()
    });
    for comm in [0.01, 0.001] {
        line(
            format!(
                "(3) .fmu via the importer, {} communication steps",
                ms(comm)
            ),
            &|l| {
                res.rust("headline", "fmu", l, road, dt0, Some(comm))
                    .cloned()
            },
        );
    }
    // fmpy runs whose library was unloaded after the run generated their own road.
    let own_note = |kind: &str, comm: f64| {
        if res.python.iter().any(|r| {
            r.kind == kind && r.road == road && close(r.comm, Some(comm)) && r.road_mode == "own"
        }) {
            ", own road"
        } else {
            ""
        }
    };
    for comm in [0.01, 0.001] {
        let label = format!(
            "(4) fmpy `FMU2Slave` loop, {}{}",
            ms(comm),
            own_note("fmpy_loop", comm)
        );
        line(label, &|l| {
            Results::find(
                &res.python,
                "fmpy",
                "fmpy_loop",
                l,
                road,
                Some(dt0),
                Some(comm),
            )
            .cloned()
        });
    }
    if road == "default" {
        for comm in [0.01, 0.001] {
            let run = res
                .python
                .iter()
                .find(|r| r.kind == "fmpy_simulate" && close(r.comm, Some(comm)));
            let label = format!(
                "(4) fmpy `simulate_fmu`, {}{}{}",
                ms(comm),
                own_note("fmpy_simulate", comm),
                run.map_or(String::new(), |r| if (r.t_end - t).abs() > 1e-9 {
                    format!(" ({} s simulated: it records every point)", r.t_end)
                } else {
                    String::new()
                })
            );
            line(label, &|l| run.filter(|r| r.layout == l).cloned());
        }
        for (kind, label) in SCIPY_ROWS {
            let tt = res
                .python
                .iter()
                .find(|r| r.kind == kind)
                .map_or(SCIPY_T, |r| r.t_end);
            line(format!("{label} ({tt} s simulated)"), &|l| {
                res.python
                    .iter()
                    .find(|r| r.kind == kind && r.layout == l)
                    .cloned()
            });
        }
    }
    let _ = writeln!(w);
}

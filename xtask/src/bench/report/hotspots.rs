//! Section 8: where the time goes, from the callgrind profiles.

use super::super::callgrind::Hotspots;
use super::super::format::{ms_num, thousands};
use super::{Profiling, Report, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    w.push_str(include_str!("../templates/s8.md"));
    if r.hot.is_empty() {
        w.push_str(match r.profiling {
            Profiling::Off => include_str!("../templates/s8_not_profiled_flag.md"),
            Profiling::NotNeeded => include_str!("../templates/s8_not_profiled_met.md"),
            Profiling::Done => include_str!("../templates/s8_profiles_failed.md"),
        });
    }
    for h in r.hot {
        profile(w, h);
    }
    for road in ["default", "kernel"] {
        pair(w, r, road);
    }
}

/// One profile: by source function, then by machine-code symbol.
fn profile(w: &mut String, h: &Hotspots) {
    let share = |c: u64| 100.0 * c as f64 / h.total.max(1) as f64;
    let _ = write!(w, "### {}\n\n`{}` ", h.title, h.command);
    w.push_str(&fill(
        include_str!("../templates/s8_profile.md"),
        &[("instructions", thousands(h.total as f64))],
    ));
    for (name, c) in h.rows.iter().take(14) {
        let _ = writeln!(w, "| {name} | {:.1} % |", share(*c));
    }
    w.push_str(include_str!("../templates/s8_symbols.md"));
    for (name, ex, inc) in h.by_symbol.iter().take(10) {
        let _ = writeln!(
            w,
            "| `{name}` | {:.1} % | {:.1} % |",
            share(*ex),
            share(*inc)
        );
    }
    if let Some((_, _, inc)) = h
        .by_symbol
        .iter()
        .find(|s| s.0 == "hpis::sim::Simulation::advance")
    {
        let template = if h.title.starts_with(".fmu") {
            include_str!("../templates/s8_advance_fmu.md")
        } else {
            include_str!("../templates/s8_advance_native.md")
        };
        w.push_str(&fill(
            template,
            &[
                ("advance", format!("{:.1}", share(*inc))),
                ("rest", format!("{:.1}", 100.0 - share(*inc))),
            ],
        ));
    }
    let _ = writeln!(w);
}

/// Native vs .fmu on one road, instruction by instruction per internal step.
fn pair(w: &mut String, r: &Report, road: &str) {
    let dt0 = r.res.default_dt;
    let (Some(n), Some(f)) = (
        r.hot.iter().find(|h| h.road == road && !h.fmu && !h.extra),
        r.hot.iter().find(|h| h.road == road && h.fmu),
    ) else {
        return;
    };
    let steps = n.t / dt0;
    let per = |c: u64| c as f64 / steps;
    w.push_str(&fill(
        include_str!("../templates/s8_pair.md"),
        &[
            ("road", road.to_string()),
            ("t", format!("{}", n.t)),
            ("dt0", ms_num(dt0)),
        ],
    ));
    let mut names: Vec<&str> = Vec::new();
    for h in [n, f] {
        for (s, _, _) in h.by_symbol.iter().take(8) {
            if !names.contains(&s.as_str()) {
                names.push(s);
            }
        }
    }
    let get =
        |h: &Hotspots, name: &str| h.by_symbol.iter().find(|s| s.0 == name).map_or(0, |s| s.1);
    for name in names {
        let (a, b) = (get(n, name), get(f, name));
        let _ = writeln!(
            w,
            "| `{name}` | {:.0} | {:.0} | {:+.0} |",
            per(a),
            per(b),
            per(b) - per(a)
        );
    }
    let _ = writeln!(
        w,
        "| **total** | {:.0} | {:.0} | {:+.0} ({:+.1} %) |\n",
        per(n.total),
        per(f.total),
        per(f.total) - per(n.total),
        100.0 * (f.total as f64 / n.total.max(1) as f64 - 1.0)
    );
}

//! The machine, and what other processes used during each phase.

use super::super::phase::{QUIET, WAIT_BUDGET};
use super::{Report, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let _ = writeln!(w, "\n## Machine\n\n| | |\n|---|---|");
    for (k, v) in r.machine.iter().chain(&r.res.py_versions) {
        let _ = writeln!(w, "| {k} | {v} |");
    }
    w.push_str(&fill(
        include_str!("../templates/machine.md"),
        &[
            ("budget", format!("{WAIT_BUDGET:.0}")),
            ("quiet", format!("{QUIET}")),
        ],
    ));
    let _ = writeln!(
        w,
        "| phase | wall [s] | other processes before / during [cores] |\n|---|---|---|"
    );
    for p in r.phases {
        let _ = writeln!(
            w,
            "| {} | {:.1} | {:.2} / {:.2} |",
            p.name, p.wall, p.others_before, p.others_during
        );
    }
}

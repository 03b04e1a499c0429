//! Section 4: cost over the FMU's `dt`, every layout, native and .fmu.

use super::super::LAYOUTS;
use super::super::format::{ms, pct, rate_s};
use super::super::results::{comm_for, distinct_steps};
use super::{Report, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    w.push_str(&fill(
        include_str!("../templates/s4.md"),
        &[(
            "reps",
            res.headline_reps
                .map_or("several".into(), |n| n.to_string()),
        )],
    ));
    for road in ["default", "kernel"] {
        let _ = writeln!(
            w,
            "### {road} road\n\n| dt | S0 native | S0 .fmu | S1 native | S1 .fmu | S2 native | S2 \
             .fmu |\n|---|---|---|---|---|---|---|"
        );
        let steps = distinct_steps(
            res.rust
                .iter()
                .filter(|r| (r.section == "sweep" || r.section == "fmu_dt") && r.road == road)
                .filter_map(|r| r.dt),
        );
        for h in steps {
            let mut cells = String::new();
            for l in LAYOUTS {
                let nat = res.rust("sweep", "native", l, road, h, None);
                let f = res.rust("fmu_dt", "fmu", l, road, h, Some(comm_for(h)));
                for run in [nat, f] {
                    let _ = match run {
                        Some(run) if run.error.is_none() => write!(
                            cells,
                            " {} / {} |",
                            rate_s(run.rate()),
                            pct(res.err(run).map(|e| e.0))
                        ),
                        Some(run) => {
                            write!(cells, " failed: {} |", run.error.as_deref().unwrap_or(""))
                        }
                        None => write!(cells, " — |"),
                    };
                }
            }
            let _ = writeln!(w, "| {} |{cells}", ms(h));
        }
        let _ = writeln!(w);
    }
}

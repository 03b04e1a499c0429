//! Section 2: cost over accuracy, S2 on the kernel road: the kernel's step and the FMU's `dt`.

use super::super::format::{mark, ms, rate_cell, rate_s, ratio_s};
use super::super::kernel::{Kernel, KernelRow};
use super::super::results::{Run, comm_for, distinct_steps};
use super::{Report, accuracy_pct, fill};
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    let k = res.kernel.as_ref();
    let kv = r.tg.kernel_variant.unwrap_or(0);
    w.push_str(include_str!("../templates/s2.md"));
    if let Some(k) = k {
        w.push_str(&fill(
            include_str!("../templates/s2_kernel.md"),
            &[("spread", format!("{:.0e}", k.variant_spread().max(1e-16)))],
        ));
    }
    let _ = writeln!(w);
    let (kernel_head, kernel_sep, ratio_head) = if k.is_some() {
        (
            format!(" kernel v0 rate | kernel v{kv} rate | kernel err |"),
            "---|---|---|",
            format!(" .fmu / kernel v{kv} |"),
        )
    } else {
        (String::new(), "", String::new())
    };
    let _ = writeln!(
        w,
        "| step |{kernel_head} native rate | native err | .fmu rate | .fmu err |{ratio_head}\n\
         |---|{kernel_sep}---|---|---|---|{}",
        if k.is_some() { "---|" } else { "" }
    );
    let steps = distinct_steps(
        k.map(Kernel::steps_ms)
            .unwrap_or_default()
            .into_iter()
            .map(|h| h * 1e-3)
            .chain(res.steps("sweep", "native", "kernel"))
            .chain(res.steps("fmu_dt", "fmu", "kernel")),
    );
    for h in steps {
        let nat = res.rust("sweep", "native", "S2", "kernel", h, None);
        let f = res.rust("fmu_dt", "fmu", "S2", "kernel", h, Some(comm_for(h)));
        let (kernel_cells, ratio) = match k {
            Some(k) => kernel_cells(k, kv, h, f),
            None => (String::new(), String::new()),
        };
        let _ = writeln!(
            w,
            "| {} |{kernel_cells} {} | {} | {} | {} |{ratio}",
            ms(h),
            rate_cell(nat),
            mark(nat.and_then(|r| res.err(r)).map(|e| e.0)),
            rate_cell(f),
            mark(f.and_then(|r| res.err(r)).map(|e| e.0)),
        );
    }
    w.push_str(&fill(
        include_str!("../templates/accuracy_mark.md"),
        &[("accuracy", accuracy_pct())],
    ));
}

/// The kernel's cells at step `h` [s] and the .fmu's rate over its variant `kv`'s.
fn kernel_cells(k: &Kernel, kv: usize, h: f64, f: Option<&Run>) -> (String, String) {
    let hm = h * 1e3;
    let k0 = k.row(0, hm);
    let kb = k.row(kv, hm);
    let kr = |r: Option<&KernelRow>| {
        r.map_or("—".into(), |r| {
            format!(
                "{} ({})",
                rate_s(Some(k.rate(r))),
                rate_s(Some(k.rate_with_road(r)))
            )
        })
    };
    let ratio = match (f.and_then(Run::rate), kb) {
        (Some(fr), Some(kb)) => ratio_s(Some(fr / k.rate(kb))),
        _ => "—".into(),
    };
    (
        format!(
            " {} | {} | {} |",
            kr(k0),
            kr(kb),
            mark(kb.map(|r| r.maxrel))
        ),
        format!(" {ratio} |"),
    )
}

//! How to run each piece alone.

use super::super::{KERNEL_DT0_MS, KERNEL_MULTS, KERNEL_REPS};
use super::{Report, fill};

pub fn write(w: &mut String, r: &Report) {
    let t = format!("{}", r.res.t);
    w.push_str(include_str!("../templates/reproducing.md"));
    if r.res.kernel.is_some() {
        w.push_str(&fill(
            include_str!("../templates/reproducing_kernel.md"),
            &[
                ("t", t.clone()),
                ("reps", KERNEL_REPS.to_string()),
                ("dt0_ms", KERNEL_DT0_MS.to_string()),
                ("mults", KERNEL_MULTS.to_string()),
            ],
        ));
    }
    w.push_str(&fill(
        include_str!("../templates/reproducing_rest.md"),
        &[("t", t)],
    ));
}

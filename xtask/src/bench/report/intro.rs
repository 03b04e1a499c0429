//! The title, how the figures were made, and the two roads.

use super::{Report, fill};

pub fn write(w: &mut String, r: &Report) {
    let res = r.res;
    w.push_str(&fill(
        include_str!("../templates/intro.md"),
        &[
            ("args", if r.quick { " --quick" } else { "" }.to_string()),
            ("wall", format!("{:.0}", r.wall)),
            ("t", format!("{}", res.t)),
        ],
    ));
    if r.quick {
        w.push_str(&fill(
            include_str!("../templates/quick.md"),
            &[("t", format!("{}", res.t))],
        ));
    }
    if res.kernel.is_none() {
        w.push_str(include_str!("../templates/no_kernel.md"));
    }
    w.push_str(include_str!("../templates/roads.md"));
    if res
        .python
        .iter()
        .any(|r| r.section == "fmpy" && r.road_mode == "own")
    {
        w.push_str(include_str!("../templates/fmpy_own_road.md"));
    }
}

//! The exact commands, builds first.

use super::Report;
use std::fmt::Write as _;

pub fn write(w: &mut String, r: &Report) {
    w.push_str(include_str!("../templates/commands.md"));
    let _ = writeln!(w, "```sh");
    for b in r.builds {
        let _ = writeln!(w, "{b}");
    }
    for p in r.phases {
        let _ = writeln!(w, "{}", p.command);
    }
    let _ = writeln!(w, "```");
}

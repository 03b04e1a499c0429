//! BENCHMARKS.md, one module per section. Fixed prose lives in `../templates/*.md`, filled in
//! with numbers only; every claim that depends on a number is computed here.

mod commands;
mod cross_checks;
mod dt_sweep;
mod duration;
mod equal_accuracy;
mod external_road;
mod hotspots;
mod intro;
mod machine;
mod model_exchange;
mod observations;
mod reproducing;
mod road_modes;
mod road_spacing;
mod side_by_side;
mod targets;
mod threads;

use super::callgrind::Hotspots;
use super::phase::Phase;
use super::results::Results;
use super::targets::Targets;

/// Whether and why the callgrind profiles were taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Profiling {
    /// `--no-profile`.
    Off,
    /// By default, and every target was met.
    NotNeeded,
    /// `--profile`, or a target was missed.
    Done,
}

/// Everything the report shows.
pub struct Report<'a> {
    pub quick: bool,
    pub res: &'a Results,
    pub tg: &'a Targets,
    pub machine: &'a [(String, String)],
    pub builds: &'a [String],
    pub phases: &'a [Phase],
    pub hot: &'a [Hotspots],
    pub profiling: Profiling,
    pub criterion: Option<&'a str>,
    /// Wall seconds the harness took.
    pub wall: f64,
}

/// The whole of BENCHMARKS.md.
pub fn render(r: &Report) -> String {
    let mut w = String::new();
    intro::write(&mut w, r);
    machine::write(&mut w, r);
    commands::write(&mut w, r);
    targets::write(&mut w, r);
    side_by_side::write(&mut w, r);
    equal_accuracy::write(&mut w, r);
    road_modes::write(&mut w, r);
    dt_sweep::write(&mut w, r);
    duration::write(&mut w, r);
    threads::write(&mut w, r);
    cross_checks::write(&mut w, r);
    observations::write(&mut w, r);
    hotspots::write(&mut w, r);
    if let Some(c) = r.criterion {
        w.push_str(include_str!("../templates/s9.md"));
        w.push_str(&format!("```text\n{}\n```\n", c.trim()));
    }
    model_exchange::write(&mut w, r);
    road_spacing::write(&mut w, r);
    external_road::write(&mut w, r);
    reproducing::write(&mut w, r);
    w
}

/// `template` with each `{name}` of `vars` replaced by its value.
pub fn fill(template: &str, vars: &[(&str, String)]) -> String {
    let mut out = template.to_string();
    for (name, value) in vars {
        out = out.replace(&format!("{{{name}}}"), value);
    }
    debug_assert!(
        unfilled(&out).is_none(),
        "template placeholder {:?} not filled",
        unfilled(&out)
    );
    out
}

/// The first `{name}` left in `text` (a lower-case identifier in braces).
fn unfilled(text: &str) -> Option<&str> {
    let mut rest = text;
    while let Some(i) = rest.find('{') {
        let after = &rest[i + 1..];
        let name_len = after
            .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
            .unwrap_or(after.len());
        if name_len > 0 && after[name_len..].starts_with('}') {
            return Some(&rest[i..i + name_len + 2]);
        }
        rest = after;
    }
    None
}

/// The accuracy the targets ask for, in percent, as the prose writes it ("0.5").
pub fn accuracy_pct() -> String {
    format!("{}", super::ACCURACY * 100.0)
}

#[cfg(test)]
mod tests;

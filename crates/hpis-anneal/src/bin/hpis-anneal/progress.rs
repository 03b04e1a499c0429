//! Progress display: an indicatif bar on a terminal, plain lines with
//! `--progress` elsewhere, nothing otherwise.

use std::cell::Cell;
use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use hpis_anneal::anneal::Progress;
use hpis_anneal::commands::format_f64;

pub enum Display {
    Bar(ProgressBar),
    /// Prints a line each time another tenth of the budget is spent.
    Lines(Cell<usize>),
    Quiet,
}

impl Display {
    pub fn new(budget: usize, forced: bool) -> Display {
        if std::io::stderr().is_terminal() {
            let bar =
                ProgressBar::with_draw_target(Some(budget as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} evaluations  {msg}",
            )
            .map(|s| s.progress_chars("=> "));
            if let Ok(style) = style {
                bar.set_style(style);
            }
            Display::Bar(bar)
        } else if forced {
            Display::Lines(Cell::new(0))
        } else {
            Display::Quiet
        }
    }

    pub fn update(&self, p: &Progress) {
        match self {
            Display::Bar(bar) => {
                bar.set_position(p.evaluations as u64);
                bar.set_message(format!(
                    "{}  best f = {}",
                    p.phase.name(),
                    format_f64(p.best_f)
                ));
            }
            Display::Lines(last) => {
                let tenth = (p.evaluations * 10) / p.budget.max(1);
                if tenth > last.get() || p.evaluations == 0 {
                    last.set(tenth.max(1));
                    eprintln!(
                        "progress: {}/{} evaluations ({}), best f = {}",
                        p.evaluations,
                        p.budget,
                        p.phase.name(),
                        format_f64(p.best_f)
                    );
                }
            }
            Display::Quiet => {}
        }
    }

    pub fn finish(&self) {
        if let Display::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }

    /// Print a line without tearing the bar.
    pub fn println(&self, line: &str) {
        match self {
            Display::Bar(bar) => bar.suspend(|| eprintln!("{line}")),
            _ => eprintln!("{line}"),
        }
    }
}

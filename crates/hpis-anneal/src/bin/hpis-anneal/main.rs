//! `hpis-anneal`: optimise the parameters of an FMU, or simulate it once.

mod cli;
mod progress;

use std::cell::Cell;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;

use cli::{Cli, Command, OptimizeArgs, SimulateArgs};
use hpis_anneal::commands::{Hooks, StudyError, format_f64, optimize, simulate, stop_explanation};
use progress::Display;

static STOP: AtomicBool = AtomicBool::new(false);

/// Failures echoed on stderr before the rest go only to failures.log.
const SHOWN_FAILURES: usize = 3;

fn fail(e: &StudyError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(1))
}

fn run_optimize(args: &OptimizeArgs) -> ExitCode {
    let req = match args.request() {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    let first = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("second interrupt: exiting now");
            std::process::exit(130);
        }
        eprintln!("interrupt: finishing the evaluations in flight (Ctrl-C again to quit now)");
    });
    if let Err(e) = first {
        eprintln!("warning: cannot install the Ctrl-C handler ({e}); Ctrl-C will stop at once");
    }
    let display = Display::new(req.anneal.budget, args.progress);
    let progress = |p: &hpis_anneal::anneal::Progress| display.update(p);
    let failures = Cell::new(0usize);
    let out = req.out.clone();
    let on_failure = |x: &[f64], reason: &str| {
        let n = failures.get() + 1;
        failures.set(n);
        if n <= SHOWN_FAILURES {
            let first_line = reason.lines().next().unwrap_or_default();
            display.println(&format!("evaluation failed at {x:?}: {first_line}"));
        }
        if n == SHOWN_FAILURES + 1 {
            display.println(&format!(
                "(further failures are logged in {})",
                out.join("failures.log").display()
            ));
        }
    };
    let hooks = Hooks {
        stop: &STOP,
        progress: Some(&progress),
        on_failure: Some(&on_failure),
    };
    let outcome = optimize(&req, hooks);
    display.finish();
    let outcome = match outcome {
        Ok(o) => o,
        Err(e) => return fail(&e),
    };
    let r = &outcome.result;
    match &r.best {
        Some(best) => {
            println!("best f = {}", format_f64(best.f));
            for (name, v) in outcome.plan.parameter_names().iter().zip(&best.x) {
                println!("  {name} = {}", format_f64(*v));
            }
            for (term, v) in outcome.plan.terms.iter().zip(&best.terms) {
                println!("  {term}: {}", format_f64(*v));
            }
        }
        None => println!(
            "no evaluation succeeded (see {})",
            req.out.join("failures.log").display()
        ),
    }
    println!(
        "{} evaluations ({} cache hits, {} failed); this run simulated {}, took {} from the journal",
        r.counts.evaluations,
        r.counts.cache_hits,
        r.counts.failed,
        outcome.report.computed,
        outcome.report.from_journal
    );
    println!("stopped: {}", stop_explanation(r));
    println!("wrote {}", outcome.result_path.display());
    if r.best.is_some() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn run_simulate(args: &SimulateArgs) -> ExitCode {
    match simulate(&args.request()) {
        Ok(values) => {
            for (name, v) in values {
                match v {
                    fmi2_import::Value::Real(x) => println!("{name} = {}", format_f64(x)),
                    other => println!("{name} = {other}"),
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match &cli.command {
        Command::Optimize(args) => run_optimize(args),
        Command::Simulate(args) => run_simulate(args),
    }
}

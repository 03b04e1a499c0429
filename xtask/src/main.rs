//! Project tasks (the `cargo xtask` pattern): `cargo xtask <task>`.
//!
//! - `fmu`: build the FMU in release mode and bundle `target/fmu/hpis.fmu`.
//! - `test`: every test: `cargo test`, then the `.fmu` and the pytest suites of `fmu-tests/`
//!   in a Python virtual environment this task creates under `target/`.
//! - `robust`: the robustness checks that are not `cargo test` (valgrind, RSS, fuzzing,
//!   AddressSanitizer; ROBUSTNESS.md). `test` runs them too.
//! - `bench`: the benchmarks of BENCHMARKS.md (not part of `test`: speed is measured here).
//! - `readme`: refresh the README's variable table from the variable table.
//! - `study`: the paper's optimisation study (see `study.rs`).

mod bench;
mod fmu;
mod python;
mod robust;
mod study;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => fmu::build().map(|p| println!("{}", p.display())),
        Some("test") => test(&args[1..]),
        Some("readme") => fmu::readme(false),
        Some("check-readme") => fmu::readme(true),
        Some("robust") => robust::run(),
        Some("bench") => bench::run(&args[1..]),
        Some("study") => study::run(&args[1..]),
        Some("calibrate") => study::calibrate(&args[1..]),
        Some("study-evidence") => study::evidence(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask <study [options] | test [pytest args] | fmu | robust | \
                 bench [options] | calibrate [options] | study-evidence [options] | readme | \
                 check-readme>"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Runs a command, failing with its description if it fails.
pub fn run(cmd: &mut std::process::Command) -> Result<(), String> {
    let shown = format!("{cmd:?}");
    eprintln!("+ {shown}");
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run {shown}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{shown} failed ({status})"))
    }
}

/// The workspace root (this crate lives in `xtask/`).
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask/ has a parent")
        .to_path_buf()
}

fn test(pytest_args: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    // The .fmu first: the importer's tests drive the real one too.
    let fmu = fmu::build()?;
    run(std::process::Command::new(&cargo)
        .current_dir(root())
        .env("HPIS_FMU", &fmu)
        .args(["test", "--workspace"]))?;
    fmu::readme(true)?;
    let py = python::venv()?;
    let mut cmd = std::process::Command::new(py);
    cmd.current_dir(root())
        .env("HPIS_FMU", &fmu)
        .args(["-m", "pytest", "fmu-tests", "-q", "-ra"])
        .args(pytest_args);
    run(&mut cmd)?;
    robust::run()
}

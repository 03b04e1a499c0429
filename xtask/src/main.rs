//! Project tasks (the `cargo xtask` pattern): `cargo xtask TASK`; `cargo xtask --help` lists
//! them and `cargo xtask TASK --help` their options.

mod bench;
mod fmu;
mod font;
mod golden;
mod paper;
mod platforms;
mod python;
mod robust;
mod sketch;
mod toolchain;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    bin_name = "cargo xtask",
    about = "The project's tasks."
)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// The paper's optimisation study: S1 and S2 against S0 for every preset (STUDY.md).
    Study(paper::StudyArgs),
    /// Every test: `cargo test`, the `.fmu` and pytest suites of fmu-tests/, then `robust`.
    Test {
        /// Passed on to pytest (e.g. `-k reference`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        pytest_args: Vec<String>,
    },
    /// Build the FMU's linux64 and win64 binaries and bundle target/fmu/hpis.fmu.
    Fmu,
    /// Build the test FMUs target/fmu/bump_road.fmu and target/fmu/rastrigin.fmu (linux64).
    TestFmus,
    /// The robustness checks that are not `cargo test` (ROBUSTNESS.md).
    Robust,
    /// The benchmarks of BENCHMARKS.md (speed is measured here, not in `test`).
    Bench(bench::BenchArgs),
    /// Fit the `paper` preset: the vehicle the paper omits, to Table 3's S0 row.
    Calibrate(paper::CalibrateArgs),
    /// Measure how run length and settling time spread the study's objective.
    StudyEvidence(paper::EvidenceArgs),
    /// Regenerate the golden result fmu-tests/golden/hpis_ref.csv from the built FMU.
    Golden,
    /// Refresh the README's variable table from the variable table.
    Readme,
    /// Fail if the README's variable table is not the variable table's.
    CheckReadme,
}

fn main() -> ExitCode {
    let result = match Cli::parse().task {
        Task::Study(a) => paper::run(&a),
        Task::Test { pytest_args } => test(&pytest_args),
        Task::Fmu => fmu::build().map(|p| println!("{}", p.display())),
        Task::TestFmus => fmu::build_bump_road()
            .and_then(|b| Ok((b, fmu::build_rastrigin()?)))
            .map(|(b, r)| println!("{}\n{}", b.display(), r.display())),
        Task::Robust => robust::run(),
        Task::Bench(a) => bench::run(&a),
        Task::Calibrate(a) => paper::calibrate(&a),
        Task::StudyEvidence(a) => paper::evidence(&a),
        Task::Golden => golden::run(),
        Task::Readme => fmu::readme(false),
        Task::CheckReadme => fmu::readme(true),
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
    let programs = platforms::build()?;
    let bump_road = fmu::build_bump_road()?;
    let py = python::venv()?;
    let mut cmd = std::process::Command::new(py);
    cmd.current_dir(root())
        .env("HPIS_FMU", &fmu)
        .env("HPIS_PLATFORM_TESTS", &programs)
        .env("HPIS_BUMP_ROAD_FMU", &bump_road)
        .env("WINEPREFIX", root().join("target").join("wine"))
        .env("WINEDEBUG", "-all")
        .args(["-m", "pytest", "fmu-tests", "-q", "-ra"])
        .args(pytest_args);
    run(&mut cmd)?;
    robust::run()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn every_task_and_option_has_a_description() {
        let cli = Cli::command();
        cli.clone().debug_assert();
        for task in cli.get_subcommands() {
            assert!(
                task.get_about().is_some(),
                "task {} has no help",
                task.get_name()
            );
            for arg in task.get_arguments() {
                assert!(
                    arg.get_help().is_some(),
                    "{} {} has no help",
                    task.get_name(),
                    arg.get_id()
                );
            }
        }
    }

    #[test]
    fn pytest_arguments_pass_through() {
        let cli = Cli::try_parse_from(["xtask", "test", "-k", "reference", "-x"]).unwrap();
        let Task::Test { pytest_args } = cli.task else {
            panic!("not the test task");
        };
        assert_eq!(pytest_args, ["-k", "reference", "-x"]);
    }
}

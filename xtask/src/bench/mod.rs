//! `cargo xtask bench`: the measurement harness behind BENCHMARKS.md.
//!
//! One invocation measures, side by side, the optional C kernel `hpis_ck.c` (the speed limit,
//! S2 only; see `kernel`), the native model through its Rust API, the `.fmu` through its C ABI
//! from Rust (the importer), the `.fmu` from Python (fmpy) and the independent SciPy model, and
//! writes `BENCHMARKS.md` with the machine, the exact commands, the tables and the ratios.
//!
//! Timing is CPU time (clock_gettime(CLOCK_PROCESS_CPUTIME_ID) in Rust, clock() in the kernel,
//! time.process_time() in Python), best of several repetitions. The machine is shared: before
//! measuring, the harness waits (within a budget) for other processes to go quiet, and it
//! reports how many cores other processes used during each phase.
//!
//! Stages, in order: `build` (the .fmu and `hpis-bench`), `kernel` (compile and run the C
//! kernel), `runs` (`hpis-bench` for the native model and the .fmu, `bench_python.py` for fmpy
//! and SciPy), `targets`, `callgrind` (profiles where a target is missed), then `report`.
//! Artifacts go to `target/bench/`: a copy of the `.fmu` measured, the kernel's binary and
//! output, `rust.json`, `python.json` and the callgrind profiles.

mod build;
mod callgrind;
mod format;
mod kernel;
mod machine;
mod phase;
mod report;
mod results;
mod runs;
mod targets;

use crate::root;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// The six indices' labels, as the paper's experiment names them.
fn rms_labels() -> [&'static str; 6] {
    crate::paper::published::INDICES.map(|i| i.label)
}
const LAYOUTS: [&str; 3] = ["S0", "S1", "S2"];
/// The accuracy the targets ask for: every RMS within 0.5 % of the fine reference.
const ACCURACY: f64 = 0.005;
/// Kernel step multiples of its 0.25 ms base grid (0.25, 0.5, 1, 2, 5, 6, 7, 10 ms). The kernel
/// takes at most 8 (`NSUB` in hpis_ck.c) and silently drops the rest: checked after its run.
const KERNEL_MULTS: &str = "1,2,4,8,20,24,28,40";
/// The kernel's base step [ms] (its reference), as passed to it.
const KERNEL_DT0_MS: &str = "0.25";
const KERNEL_REPS: &str = "3";
/// Simulated seconds of the SciPy runs and of each evaluation on threads.
const SCIPY_T: f64 = 20.0;
const THREADS_T: f64 = 60.0;

/// Measure the C kernel, the native model and the .fmu from Rust and from Python, and write
/// BENCHMARKS.md.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Simulate 60 s with single repetitions: a smoke test of the harness, not a benchmark.
    #[arg(long)]
    pub quick: bool,
    /// Simulated seconds per run [default: 600, or 60 with --quick].
    #[arg(long = "t", value_name = "SECONDS")]
    pub t: Option<f64>,
    /// Leave out fmpy and SciPy (no Python environment needed).
    #[arg(long)]
    pub no_python: bool,
    /// Run callgrind on the native run and the .fmu always (default: when a target is missed).
    #[arg(long, conflicts_with = "no_profile")]
    pub profile: bool,
    /// Never run callgrind.
    #[arg(long)]
    pub no_profile: bool,
    /// Also run the criterion benches (`cargo bench --bench step --bench do_step`) and quote
    /// their estimates.
    #[arg(long)]
    pub criterion: bool,
    /// The C kernel's source [default: $HPIS_CK_SRC, else ../shared/bench/hpis_ck.c beside the
    /// repository when it exists; without one, its rows are left out].
    #[arg(long, value_name = "PATH")]
    pub kernel: Option<PathBuf>,
}

impl BenchArgs {
    fn t(&self) -> f64 {
        self.t.unwrap_or(if self.quick { 60.0 } else { 600.0 })
    }

    /// Some(true) to profile always, Some(false) never, None when a target is missed.
    fn profile(&self) -> Option<bool> {
        if self.profile {
            Some(true)
        } else if self.no_profile {
            Some(false)
        } else {
            None
        }
    }
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    let t = args.t();
    if !(t.is_finite() && t > 0.0) {
        return Err(format!("bench: --t {t}: give a positive number of seconds"));
    }
    let started = Instant::now();
    let root = root();
    let out_dir = root.join("target").join("bench");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;

    let kernel_src = kernel::source(args.kernel.as_deref(), &root)?;
    if kernel_src.is_none() {
        eprintln!("bench: no C kernel (set HPIS_CK_SRC or --kernel PATH); its rows are left out");
    }

    // Builds first (nothing is measured while they run).
    let built = build::build(&root, &out_dir)?;
    let mut builds = built.commands.clone();
    let kernel_exe = match &kernel_src {
        Some(src) => {
            let (exe, command) = kernel::compile(src, &root, &out_dir)?;
            builds.push(command);
            Some(exe)
        }
        None => None,
    };
    let py = if args.no_python {
        None
    } else {
        Some(crate::python::venv()?)
    };
    let mut machine = machine::machine(&root);
    machine.push(machine::builds_row(built.same_source));

    let mut phases = Vec::new();
    // (1) the C kernel.
    let kernel = match &kernel_exe {
        Some(exe) => Some(kernel::run(&mut phases, &root, exe, &out_dir, t)?),
        None => None,
    };
    // (2), (3) the native model and the .fmu through the importer; (4), (5) fmpy and SciPy.
    let res = runs::run(
        &mut phases,
        &root,
        &out_dir,
        &built,
        py.as_deref(),
        t,
        args.quick,
        kernel,
    )?;
    let tg = targets::targets(&res);

    // Profiles where a target is missed.
    let profiling = match args.profile() {
        Some(false) => report::Profiling::Off,
        None if !tg.missed() => report::Profiling::NotNeeded,
        _ => report::Profiling::Done,
    };
    let hot = if profiling == report::Profiling::Done {
        callgrind::profiles(&mut phases, &root, &out_dir, &built.exe, &built.fmu, t)
    } else {
        Vec::new()
    };
    let criterion = if args.criterion {
        Some(criterion(&mut phases, &root)?)
    } else {
        None
    };

    let md = report::render(&report::Report {
        quick: args.quick,
        res: &res,
        tg: &tg,
        machine: &machine,
        builds: &builds,
        phases: &phases,
        hot: &hot,
        profiling,
        criterion: criterion.as_deref(),
        wall: started.elapsed().as_secs_f64(),
    });
    let path = root.join("BENCHMARKS.md");
    std::fs::write(&path, &md).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("{}", path.display());
    // The targets on the terminal too.
    if let Some(i) = md.find("## Targets") {
        let end = md[i..].find("\n## 1.").map_or(md.len(), |j| i + j);
        eprintln!("{}", &md[i..end]);
    }
    Ok(())
}

/// Runs the criterion benches; returns their estimates.
fn criterion(phases: &mut Vec<phase::Phase>, root: &std::path::Path) -> Result<String, String> {
    let mut cmd = Command::new(build::cargo());
    cmd.current_dir(root).args([
        "bench",
        "--package",
        "hpis",
        "--bench",
        "step",
        "--bench",
        "do_step",
        "--",
        "--warm-up-time",
        "1",
        "--measurement-time",
        "3",
    ]);
    let out = phase::measure(phases, root, "criterion benches", &mut cmd, true)?;
    Ok(out
        .lines()
        .filter(|l| {
            l.contains("time:")
                || (!l.starts_with(' ')
                    && !l.is_empty()
                    && !l.starts_with("Found")
                    && !l.starts_with("Benchmarking"))
        })
        .collect::<Vec<_>>()
        .join("\n"))
}

//! `cargo xtask bench`: the measurement harness of issue 5.
//!
//! One run measures, side by side, the C kernel `shared/bench/hpis_ck.c` (the speed limit, S2
//! only), the native model through its Rust API, the `.fmu` through its C ABI from Rust (the
//! driver's importer), the `.fmu` from Python (fmpy) and the independent SciPy model, and writes
//! `BENCHMARKS.md` with the machine, the exact commands, the tables and the ratios.
//!
//! ```text
//! cargo xtask bench [--quick] [--t SECONDS] [--no-python] [--profile | --no-profile] [--criterion]
//! ```
//!
//! - `--quick`: 60 s simulated and single repetitions (a smoke test of the harness; its
//!   figures are not benchmarks).
//! - `--profile` / `--no-profile`: run valgrind's callgrind on the native run always / never
//!   (default: when a target is missed).
//! - `--criterion`: also run the criterion benches (`cargo bench --bench step --bench do_step`)
//!   and quote their estimates.
//!
//! Timing is CPU time (clock_gettime(CLOCK_PROCESS_CPUTIME_ID) in Rust, clock() in the kernel,
//! time.process_time() in Python), best of several repetitions. The machine is shared: before
//! measuring, the harness waits (up to 2 minutes) for other processes to go quiet, and it
//! reports how many cores other processes used during each phase.
//!
//! Artifacts go to `target/bench/`: a copy of the `.fmu` measured, the kernel's binary and
//! output, `rust.json`, `python.json` and the callgrind profiles.

use crate::{fmu, python, root};
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const RMS_LABELS: [&str; 6] = [
    "body acc",
    "pitch acc",
    "SWS front",
    "SWS rear",
    "DTL front",
    "DTL rear",
];
const LAYOUTS: [&str; 3] = ["S0", "S1", "S2"];
/// The accuracy the targets ask for: every RMS within 0.5 % of the fine reference.
const ACCURACY: f64 = 0.005;
/// Kernel step multiples of its 0.25 ms base grid (0.25, 0.5, 1, 2, 5, 6, 7, 10 ms). The kernel
/// takes at most 8 (`NSUB` in hpis_ck.c) and silently drops the rest: checked after its run.
const KERNEL_MULTS: &str = "1,2,4,8,20,24,28,40";
/// The kernel's base step [ms] (its reference), as passed to it.
const KERNEL_DT0_MS: &str = "0.25";
const KERNEL_REPS: &str = "3";
const SCIPY_T: f64 = 20.0;
const THREADS_T: f64 = 60.0;

struct Opts {
    quick: bool,
    t: f64,
    python: bool,
    profile: Option<bool>,
    criterion: bool,
}

fn parse(args: &[String]) -> Result<Opts, String> {
    let mut o = Opts {
        quick: false,
        t: 600.0,
        python: true,
        profile: None,
        criterion: false,
    };
    let mut t_given = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => o.quick = true,
            "--t" => {
                let v = it.next().ok_or("--t needs a value")?;
                t_given = Some(v.parse::<f64>().map_err(|e| format!("--t {v}: {e}"))?);
            }
            "--no-python" => o.python = false,
            "--profile" => o.profile = Some(true),
            "--no-profile" => o.profile = Some(false),
            "--criterion" => o.criterion = true,
            _ => {
                return Err(format!(
                    "bench: unknown argument {a} (usage: cargo xtask bench [--quick] [--t SECONDS] \
                     [--no-python] [--profile | --no-profile] [--criterion])"
                ));
            }
        }
    }
    o.t = t_given.unwrap_or(if o.quick { 60.0 } else { 600.0 });
    Ok(o)
}

// ------------------------------------------------------------------------------- load meter

/// Busy and total jiffies of the whole machine (/proc/stat), and this process's own plus its
/// waited-for children's (/proc/self/stat): the difference is what other processes used.
#[derive(Clone, Copy)]
struct CpuSample {
    busy: f64,
    total: f64,
    own: f64,
    at: Instant,
}

fn cpu_sample() -> CpuSample {
    let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let mut busy = 0.0;
    let mut total = 0.0;
    if let Some(line) = stat.lines().find(|l| l.starts_with("cpu ")) {
        let v: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .filter_map(|x| x.parse().ok())
            .collect();
        // user nice system idle iowait irq softirq steal (guest is inside user)
        for (i, x) in v.iter().take(8).enumerate() {
            total += x;
            if i != 3 && i != 4 {
                busy += x;
            }
        }
    }
    let own_stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let own = own_stat
        .rsplit_once(')')
        .map(|(_, rest)| {
            let f: Vec<&str> = rest.split_whitespace().collect();
            // after ')': state(0) ... utime(11) stime(12) cutime(13) cstime(14)
            (11..15)
                .filter_map(|i| f.get(i).and_then(|x| x.parse::<f64>().ok()))
                .sum()
        })
        .unwrap_or(0.0);
    CpuSample {
        busy,
        total,
        own,
        at: Instant::now(),
    }
}

fn ncpu() -> f64 {
    std::thread::available_parallelism().map_or(1.0, |n| n.get() as f64)
}

/// Cores used by other processes between two samples (children must have been waited for).
fn others(a: &CpuSample, b: &CpuSample) -> f64 {
    let total = b.total - a.total;
    if total <= 0.0 {
        return 0.0;
    }
    let per_core = total / ncpu();
    ((b.busy - a.busy) - (b.own - a.own)).max(0.0) / per_core
}

/// Seconds the whole run may spend waiting for a quiet machine (the run should stay within
/// about ten minutes).
const WAIT_BUDGET: f64 = 100.0;

static WAITED_MS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Waits (within the run's budget) until other processes use less than 0.3 cores; returns
/// their load when measuring starts.
fn wait_quiet(label: &str) -> f64 {
    use std::sync::atomic::Ordering;
    loop {
        let a = cpu_sample();
        std::thread::sleep(Duration::from_millis(1500));
        let load = others(&a, &cpu_sample());
        let waited = WAITED_MS.load(Ordering::Relaxed) as f64 / 1e3;
        if load < 0.3 || waited >= WAIT_BUDGET {
            if load >= 0.3 {
                eprintln!(
                    "bench: other processes still use {load:.2} cores; measuring {label} anyway"
                );
            }
            return load;
        }
        eprintln!("bench: other processes use {load:.2} cores; waiting before {label}");
        std::thread::sleep(Duration::from_secs(3));
        WAITED_MS.fetch_add(4500, Ordering::Relaxed);
    }
}

// ------------------------------------------------------------------------------- commands

struct Phase {
    name: String,
    command: String,
    wall: f64,
    others_before: f64,
    others_during: f64,
}

fn shown(cmd: &Command, root: &Path) -> String {
    let prog = cmd.get_program().to_string_lossy().into_owned();
    let rel = |s: String| match Path::new(&s).strip_prefix(root) {
        Ok(r) => r.display().to_string(),
        Err(_) => s,
    };
    let mut out = rel(prog);
    for a in cmd.get_args() {
        let a = rel(a.to_string_lossy().into_owned());
        if a.contains(' ') {
            let _ = write!(out, " '{a}'");
        } else {
            let _ = write!(out, " {a}");
        }
    }
    out
}

/// Runs one measuring phase: waits for a quiet machine, runs `cmd`, captures its stdout if
/// `capture`, and notes the load others put on the machine meanwhile.
fn measure(
    phases: &mut Vec<Phase>,
    root: &Path,
    name: &str,
    cmd: &mut Command,
    capture: bool,
) -> Result<String, String> {
    let before = wait_quiet(name);
    let command = shown(cmd, root);
    eprintln!("+ {command}");
    let a = cpu_sample();
    let out = if capture {
        let o = cmd
            .stderr(Stdio::inherit())
            .output()
            .map_err(|e| format!("cannot run {command}: {e}"))?;
        if !o.status.success() {
            return Err(format!("{command} failed ({})", o.status));
        }
        String::from_utf8_lossy(&o.stdout).into_owned()
    } else {
        let s = cmd
            .status()
            .map_err(|e| format!("cannot run {command}: {e}"))?;
        if !s.success() {
            return Err(format!("{command} failed ({s})"));
        }
        String::new()
    };
    let b = cpu_sample();
    phases.push(Phase {
        name: name.into(),
        command,
        wall: (b.at - a.at).as_secs_f64(),
        others_before: before,
        others_during: others(&a, &b),
    });
    Ok(out)
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// Builds the Rust benchmark binary (release) and returns its path.
fn build_bench_binary(root: &Path) -> Result<PathBuf, String> {
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root)
        .args([
            "build",
            "--release",
            "--package",
            "hpis-bench",
            "--message-format=json-render-diagnostics",
        ])
        .stdout(Stdio::piped());
    eprintln!("+ {cmd:?}");
    let out = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !out.status.success() {
        return Err("cargo build of hpis-bench failed".into());
    }
    let mut exe = None;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<Value>(line) else {
            continue;
        };
        if msg["reason"] == "compiler-artifact"
            && msg["target"]["name"] == "hpis-bench"
            && let Some(e) = msg["executable"].as_str()
        {
            exe = Some(PathBuf::from(e));
        }
    }
    exe.ok_or_else(|| "cargo reported no hpis-bench executable".into())
}

/// `shared/bench/hpis_ck.c` beside the repository (or `$HPIS_CK_SRC`).
fn kernel_source(root: &Path) -> Result<PathBuf, String> {
    if let Ok(p) = std::env::var("HPIS_CK_SRC") {
        return Ok(PathBuf::from(p));
    }
    let candidates = [
        root.join("../shared/bench/hpis_ck.c"),
        PathBuf::from("/work/shared/bench/hpis_ck.c"),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .map(|p| p.canonicalize().unwrap_or_else(|_| p.clone()))
        .ok_or_else(|| {
            format!(
                "the C kernel hpis_ck.c is not at {} (set HPIS_CK_SRC)",
                candidates[0].display()
            )
        })
}

/// A fingerprint (FNV-1a) of the model's sources: `src/`, `build.rs`, `modelDescription/`.
/// Taken before the .fmu's build and after the native build: if it changed, the two measured
/// builds may come from different sources (others edit `src/` while the bench runs).
fn source_fingerprint(root: &Path) -> u64 {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(&root.join("src"), &mut files);
    walk(&root.join("modelDescription"), &mut files);
    files.push(root.join("build.rs"));
    files.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for f in files {
        let bytes = std::fs::read(&f).unwrap_or_default();
        for b in f.to_string_lossy().bytes().chain(bytes) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn first_line(cmd: &str, args: &[&str]) -> String {
    Command::new(cmd)
        .args(args)
        .output()
        .ok()
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .next()
                .unwrap_or("")
                .trim()
                .to_string()
        })
        .unwrap_or_else(|| "(not found)".into())
}

fn machine(root: &Path) -> Vec<(String, String)> {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |k: &str| {
        cpuinfo
            .lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
            .unwrap_or_default()
    };
    let flags = field("flags");
    let simd: Vec<&str> = ["sse4_2", "avx", "avx2", "fma", "avx512f"]
        .into_iter()
        .filter(|f| flags.split_whitespace().any(|x| x == *f))
        .collect();
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            m.lines()
                .find(|l| l.starts_with("MemTotal"))
                .map(|l| l.split_whitespace().nth(1).unwrap_or("0").to_string())
        })
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(String::new(), |kb| format!("{:.1} GiB", kb / 1048576.0));
    let git = first_line(
        "git",
        &["-C", &root.display().to_string(), "rev-parse", "HEAD"],
    );
    let dirty = Command::new("git")
        .args(["-C", &root.display().to_string(), "status", "--porcelain"])
        .output()
        .map(|o| !o.stdout.is_empty())
        .unwrap_or(false);
    vec![
        ("CPU".into(), field("model name")),
        (
            "cores".into(),
            format!(
                "nproc = {}; /proc/cpuinfo: {} siblings, {} cores per package, {} MHz, cache {}",
                first_line("nproc", &[]),
                field("siblings"),
                field("cpu cores"),
                field("cpu MHz"),
                field("cache size")
            ),
        ),
        ("SIMD flags".into(), simd.join(" ")),
        ("memory".into(), mem),
        ("kernel".into(), first_line("uname", &["-sr"])),
        ("rustc".into(), first_line("rustc", &["--version"])),
        ("gcc".into(), first_line("gcc", &["--version"])),
        ("valgrind".into(), first_line("valgrind", &["--version"])),
        (
            "source".into(),
            format!(
                "git {git}{}",
                if dirty {
                    " with uncommitted changes (the work tree as it was at the run)"
                } else {
                    ""
                }
            ),
        ),
    ]
}

// ------------------------------------------------------------------------------- results

#[derive(Clone, Debug)]
struct Run {
    section: String,
    kind: String,
    layout: String,
    road: String,
    /// "shared" (the road up to the stop time from the process's shared sequence) or "own"
    /// (generated by the run); records without the field predate the modes: "shared".
    road_mode: String,
    dt: Option<f64>,
    comm: Option<f64>,
    t_end: f64,
    cpu: Option<f64>,
    rms: Option<[f64; 6]>,
    error: Option<String>,
}

impl Run {
    fn rate(&self) -> Option<f64> {
        self.cpu.filter(|c| *c > 0.0).map(|c| self.t_end / c)
    }
}

fn runs_of(doc: &Value) -> Vec<Run> {
    doc["runs"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| Run {
            section: r["section"].as_str().unwrap_or("").into(),
            kind: r["kind"].as_str().unwrap_or("").into(),
            layout: r["layout"].as_str().unwrap_or("").into(),
            road: r["road"].as_str().unwrap_or("").into(),
            road_mode: r["road_mode"].as_str().unwrap_or("shared").into(),
            dt: r["dt"].as_f64(),
            comm: r["comm"].as_f64(),
            t_end: r["t_end"].as_f64().unwrap_or(0.0),
            cpu: r["cpu"].as_f64(),
            rms: r["rms"].as_array().and_then(|a| {
                let v: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
                <[f64; 6]>::try_from(v).ok()
            }),
            error: r["error"].as_str().map(String::from),
        })
        .collect()
}

fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * (1.0 + x.abs().max(y.abs())),
        _ => false,
    }
}

struct Results {
    rust: Vec<Run>,
    python: Vec<Run>,
    threads: Vec<Value>,
    kernel: Kernel,
    py_versions: Vec<(String, String)>,
    t: f64,
    default_dt: f64,
    /// Repetitions of the interleaved sections (the headline and the road modes).
    headline_reps: Option<u64>,
}

impl Results {
    fn find<'a>(
        list: &'a [Run],
        section: &str,
        kind: &str,
        layout: &str,
        road: &str,
        dt: Option<f64>,
        comm: Option<f64>,
    ) -> Option<&'a Run> {
        list.iter().find(|r| {
            r.section == section
                && r.kind == kind
                && r.layout == layout
                && r.road == road
                && close(r.dt, dt)
                && close(r.comm, comm)
        })
    }

    fn rust(
        &self,
        section: &str,
        kind: &str,
        layout: &str,
        road: &str,
        dt: f64,
        comm: Option<f64>,
    ) -> Option<&Run> {
        Self::find(&self.rust, section, kind, layout, road, Some(dt), comm)
    }

    /// The finely stepped reference: the native model at dt = 0.25 ms, same layout, road and
    /// duration.
    fn fine(&self, layout: &str, road: &str, t_end: f64) -> Option<[f64; 6]> {
        self.rust
            .iter()
            .find(|r| {
                r.kind == "native"
                    && r.layout == layout
                    && r.road == road
                    && close(r.dt, Some(0.25e-3))
                    && close(Some(r.t_end), Some(t_end))
                    && r.rms.is_some()
            })
            .and_then(|r| r.rms)
    }

    /// Largest relative error of a run's six RMS values against the fine reference.
    fn err(&self, r: &Run) -> Option<(f64, usize)> {
        let fine = self.fine(&r.layout, &r.road, r.t_end)?;
        r.rms.map(|rms| max_rel(&rms, &fine))
    }

    /// A run of the road-mode section (S2, kernel road).
    fn mode_run(&self, kind: &str, mode: &str, dt: f64) -> Option<&Run> {
        self.rust.iter().find(|r| {
            r.section == "road_mode"
                && r.kind == kind
                && r.road_mode == mode
                && r.layout == "S2"
                && r.road == "kernel"
                && close(r.dt, Some(dt))
        })
    }

    /// The coarsest `dt` of the S2 runs of `section` and `kind` on `road` in road `mode` with
    /// every RMS within `ACCURACY` of the fine reference.
    fn coarsest_within(&self, section: &str, kind: &str, road: &str, mode: &str) -> Option<&Run> {
        self.rust
            .iter()
            .filter(|r| {
                r.section == section
                    && r.kind == kind
                    && r.layout == "S2"
                    && r.road == road
                    && r.road_mode == mode
                    && r.error.is_none()
                    && r.rate().is_some()
            })
            .filter(|r| self.err(r).is_some_and(|e| e.0 < ACCURACY))
            .max_by(|a, b| a.dt.unwrap_or(0.0).total_cmp(&b.dt.unwrap_or(0.0)))
    }

    /// The steps of a section's S2 runs on `road` (sorted, distinct).
    fn steps(&self, section: &str, kind: &str, road: &str) -> Vec<f64> {
        distinct_steps(
            self.rust
                .iter()
                .filter(|r| {
                    r.section == section && r.kind == kind && r.layout == "S2" && r.road == road
                })
                .filter_map(|r| r.dt),
        )
    }
}

/// Sorted, distinct step sizes (equal to 1e-9 relative).
fn distinct_steps(it: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = it.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| close(Some(*a), Some(*b)));
    v
}

/// The .fmu's communication step at internal step `dt` (as hpis-bench chooses it): 10 ms, or
/// `dt` if larger.
fn comm_for(dt: f64) -> f64 {
    if dt > 0.01 { dt } else { 0.01 }
}

fn max_rel(a: &[f64; 6], b: &[f64; 6]) -> (f64, usize) {
    let mut m = (0.0, 0);
    for i in 0..6 {
        let d = (a[i] / b[i] - 1.0).abs();
        // NaN counts as the worst.
        if d.is_nan() || d > m.0 {
            m = (d, i);
        }
    }
    m
}

// ------------------------------------------------------------------------------- kernel

#[derive(Clone, Debug)]
struct KernelRow {
    variant: usize,
    h_ms: f64,
    cpu: f64,
    rms: [f64; 6],
    maxrel: f64,
}

#[derive(Default, Debug)]
struct Kernel {
    t: f64,
    road_gen_cpu: f64,
    road_samples: f64,
    names: BTreeMap<usize, String>,
    rows: Vec<KernelRow>,
}

impl Kernel {
    fn parse(text: &str, t: f64) -> Kernel {
        let mut k = Kernel {
            t,
            ..Kernel::default()
        };
        let mut variant = None;
        for line in text.lines() {
            let l = line.trim();
            if l.starts_with("# HPIS") {
                // "... road gen 0.0319 s CPU for 2401443 samples (13.3 ns/sample)"
                if let Some(rest) = l.split("road gen ").nth(1) {
                    let w: Vec<&str> = rest.split_whitespace().collect();
                    k.road_gen_cpu = w.first().and_then(|x| x.parse().ok()).unwrap_or(0.0);
                    k.road_samples = w.get(4).and_then(|x| x.parse().ok()).unwrap_or(0.0);
                }
            } else if let Some(rest) = l.strip_prefix("## variant ") {
                if let Some((n, name)) = rest.split_once(':') {
                    let n: usize = n.trim().parse().unwrap_or(99);
                    let name = name.split("(cpu_s").next().unwrap_or("").trim().to_string();
                    k.names.insert(n, name);
                    variant = Some(n);
                }
            } else if l.starts_with("## ") {
                variant = None;
            } else if let Some(rest) = l.strip_prefix("RMS v") {
                // "RMS v5 h_ms=5.000 r0 .. r5": full precision
                let w: Vec<&str> = rest.split_whitespace().collect();
                let (Some(v), Some(h)) = (
                    w.first().and_then(|x| x.parse::<usize>().ok()),
                    w.get(1)
                        .and_then(|x| x.strip_prefix("h_ms="))
                        .and_then(|x| x.parse::<f64>().ok()),
                ) else {
                    continue;
                };
                let vals: Vec<f64> = w[2..].iter().filter_map(|x| x.parse().ok()).collect();
                if let (Ok(rms), Some(row)) = (
                    <[f64; 6]>::try_from(vals),
                    k.rows
                        .iter_mut()
                        .find(|r| r.variant == v && (r.h_ms - h).abs() < 1e-9),
                ) {
                    row.rms = rms;
                }
            } else if let Some(v) = variant {
                let parts: Vec<&str> = l.split('|').collect();
                if parts.len() < 3 {
                    continue;
                }
                let left: Vec<f64> = parts[0]
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                let mid: Vec<f64> = parts[1]
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                let right: Option<f64> = parts[2]
                    .split_whitespace()
                    .next()
                    .and_then(|x| x.parse().ok());
                if left.len() >= 3
                    && let (Ok(rms), Some(maxrel)) = (<[f64; 6]>::try_from(mid), right)
                {
                    k.rows.push(KernelRow {
                        variant: v,
                        h_ms: left[0],
                        cpu: left[2],
                        rms,
                        maxrel,
                    });
                }
            }
        }
        // The accuracy column is the printed maxrel; recompute it from the full-precision RMS
        // against the variant's own finest step.
        let rows = k.rows.clone();
        for r in &mut k.rows {
            if let Some(fine) = rows
                .iter()
                .filter(|f| f.variant == r.variant)
                .min_by(|a, b| a.h_ms.total_cmp(&b.h_ms))
            {
                r.maxrel = max_rel(&r.rms, &fine.rms).0;
            }
        }
        k
    }

    /// The largest relative difference of an exact variant's (1 to 5) RMS values from variant
    /// 0's at the same step.
    fn variant_spread(&self) -> f64 {
        self.rows
            .iter()
            .filter(|r| (1..=5).contains(&r.variant))
            .filter_map(|r| self.row(0, r.h_ms).map(|b| max_rel(&r.rms, &b.rms).0))
            .fold(0.0, |m, d| if d.is_nan() || d > m { d } else { m })
    }

    /// Its steps [ms] (those of variant 0, which every run has).
    fn steps_ms(&self) -> Vec<f64> {
        distinct_steps(self.rows.iter().filter(|r| r.variant == 0).map(|r| r.h_ms))
    }

    /// Every requested step, and nothing else, came out for every variant (the kernel takes at
    /// most `NSUB` = 8 multiples and drops the others silently).
    fn check(&self, dt0_ms: f64, mults: &str) -> Result<(), String> {
        let want: Vec<f64> = distinct_steps(
            mults
                .split(',')
                .filter_map(|m| m.trim().parse::<f64>().ok()),
        )
        .into_iter()
        .map(|m| m * dt0_ms)
        .collect();
        if self.names.is_empty() {
            return Err("the C kernel's output has no variant table".into());
        }
        for v in self.names.keys() {
            let got = distinct_steps(self.rows.iter().filter(|r| r.variant == *v).map(|r| r.h_ms));
            let same =
                got.len() == want.len() && got.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-6);
            if !same {
                return Err(format!(
                    "the C kernel's variant {v} reports the steps {got:?} ms, not the requested \
                     {want:?} ms (it takes at most 8 multiples: NSUB in hpis_ck.c)"
                ));
            }
        }
        Ok(())
    }

    fn row(&self, variant: usize, h_ms: f64) -> Option<&KernelRow> {
        self.rows
            .iter()
            .find(|r| r.variant == variant && (r.h_ms - h_ms).abs() < 1e-9)
    }

    fn rate(&self, r: &KernelRow) -> f64 {
        self.t / r.cpu
    }

    /// The rate with the road's generation (done once, outside the kernel's timed loop)
    /// charged to the run: every step size needs the same fine road for the same realisation.
    fn rate_with_road(&self, r: &KernelRow) -> f64 {
        self.t / (r.cpu + self.road_gen_cpu)
    }

    /// The coarsest step of `variant` whose six RMS values are all within `ACCURACY`.
    fn coarsest(&self, variant: usize) -> Option<&KernelRow> {
        self.rows
            .iter()
            .filter(|r| r.variant == variant && r.maxrel < ACCURACY)
            .max_by(|a, b| a.h_ms.total_cmp(&b.h_ms))
    }

    fn finest(&self, variant: usize) -> Option<&KernelRow> {
        self.rows
            .iter()
            .filter(|r| r.variant == variant)
            .min_by(|a, b| a.h_ms.total_cmp(&b.h_ms))
    }

    /// The fastest exact variant (1..=5; 0 is plain pow, 6 a linear model, not the same one).
    fn best_variant(&self) -> usize {
        (0..=5)
            .filter_map(|v| self.coarsest(v).map(|r| (v, r.cpu / r.h_ms)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or(5, |(v, _)| v)
    }
}

// ------------------------------------------------------------------------------- callgrind

struct Hotspots {
    road: String,
    /// The .fmu at 10 ms communication steps.
    fmu: bool,
    /// Another .fmu profile (not paired with the native one).
    extra: bool,
    /// The run generated its own road.
    own_road: bool,
    /// Simulated seconds profiled.
    t: f64,
    title: String,
    command: String,
    total: u64,
    rows: Vec<(String, u64)>,
    /// Symbol, exclusive and inclusive instructions.
    by_symbol: Vec<(String, u64, u64)>,
}

/// Where a Rust source line sits: `Type::function` of the nearest enclosing `fn`.
struct SourceIndex {
    files: HashMap<String, Vec<(usize, String)>>,
}

impl SourceIndex {
    fn new() -> Self {
        SourceIndex {
            files: HashMap::new(),
        }
    }

    fn function_at(&mut self, path: &str, line: usize) -> Option<String> {
        let defs = self.files.entry(path.to_string()).or_insert_with(|| {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            let mut defs = Vec::new();
            let mut current_impl: Option<String> = None;
            for (i, l) in text.lines().enumerate() {
                let indent = l.len() - l.trim_start().len();
                let t = l.trim_start();
                if indent == 0 && (t.starts_with("impl") || t.starts_with("unsafe impl")) {
                    let head = t.split('{').next().unwrap_or("");
                    let head = head.rsplit(" for ").next().unwrap_or(head);
                    let head = head
                        .trim_start_matches("unsafe ")
                        .trim_start_matches("impl");
                    // drop the impl's own generics
                    let head = if head.starts_with('<') {
                        let mut depth = 0;
                        let mut end = 0;
                        for (j, c) in head.char_indices() {
                            match c {
                                '<' => depth += 1,
                                '>' => {
                                    depth -= 1;
                                    if depth == 0 {
                                        end = j + 1;
                                        break;
                                    }
                                }
                                _ => {}
                            }
                        }
                        &head[end..]
                    } else {
                        head
                    };
                    let name: String = head
                        .trim()
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    current_impl = (!name.is_empty()).then_some(name);
                } else if indent == 0 && t.starts_with('}') {
                    current_impl = None;
                }
                if let Some(pos) = t.find("fn ") {
                    let before = &t[..pos];
                    let is_def = before.split_whitespace().all(|w| {
                        [
                            "pub",
                            "pub(crate)",
                            "pub(super)",
                            "const",
                            "unsafe",
                            "extern",
                            "\"C\"",
                            "async",
                        ]
                        .contains(&w)
                    });
                    if is_def {
                        let name: String = t[pos + 3..]
                            .chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect();
                        if !name.is_empty() {
                            let full = match (&current_impl, indent) {
                                (Some(ty), i) if i > 0 => format!("{ty}::{name}"),
                                _ => name,
                            };
                            defs.push((i + 1, full));
                        }
                    }
                }
            }
            defs
        });
        defs.iter()
            .rev()
            .find(|(l, _)| *l <= line)
            .map(|(_, n)| n.clone())
    }
}

fn demangled_short(sym: &str) -> String {
    // "hpis::sim::Simulation::advance" -> keep; strip hashes like "::h0123..." if any
    let s = sym.split(" [").next().unwrap_or(sym);
    match s.rfind("::h") {
        Some(i) if s[i + 3..].chars().all(|c| c.is_ascii_hexdigit()) && s.len() - i > 10 => {
            s[..i].to_string()
        }
        _ => s.to_string(),
    }
}

/// Exclusive instruction counts of a callgrind profile, attributed to the Rust function each
/// source line belongs to (inlined code included, through the line tables), or to the symbol
/// for code without sources (libm, libc).
type Profile = (u64, Vec<(String, u64)>, Vec<(String, u64, u64)>);

fn parse_callgrind(path: &Path, root: &Path) -> Result<Profile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut file_names: HashMap<String, String> = HashMap::new();
    let mut fn_names: HashMap<String, String> = HashMap::new();
    let resolve = |table: &mut HashMap<String, String>, spec: &str| -> String {
        let spec = spec.trim();
        if let Some(rest) = spec.strip_prefix('(')
            && let Some((id, name)) = rest.split_once(')')
        {
            let name = name.trim();
            if name.is_empty() {
                return table.get(id).cloned().unwrap_or_default();
            }
            table.insert(id.to_string(), name.to_string());
            return name.to_string();
        }
        spec.to_string()
    };
    let mut cur_fl = String::new();
    let mut cur_file = String::new();
    let mut cur_fn = String::new();
    let mut last: i64 = 0;
    let mut skip_cost = false;
    let mut costs: HashMap<(String, String, i64), u64> = HashMap::new();
    let mut call_costs: HashMap<String, u64> = HashMap::new();
    let mut total = 0u64;
    for line in text.lines() {
        if let Some(s) = line.strip_prefix("fl=") {
            cur_fl = resolve(&mut file_names, s);
            cur_file = cur_fl.clone();
        } else if let Some(s) = line
            .strip_prefix("fi=")
            .or_else(|| line.strip_prefix("fe="))
        {
            cur_file = resolve(&mut file_names, s);
        } else if let Some(s) = line.strip_prefix("fn=") {
            cur_fn = resolve(&mut fn_names, s);
            cur_file = cur_fl.clone();
        } else if let Some(s) = line
            .strip_prefix("cfi=")
            .or_else(|| line.strip_prefix("cfl="))
        {
            resolve(&mut file_names, s);
        } else if let Some(s) = line.strip_prefix("cfn=") {
            resolve(&mut fn_names, s);
        } else if line.starts_with("calls=") {
            skip_cost = true;
        } else if line
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit() || c == '+' || c == '-' || c == '*')
        {
            let mut w = line.split_whitespace();
            let pos = w.next().unwrap_or("*");
            let p = if pos == "*" {
                last
            } else if let Some(d) = pos.strip_prefix('+') {
                last + d.parse::<i64>().unwrap_or(0)
            } else if let Some(d) = pos.strip_prefix('-') {
                last - d.parse::<i64>().unwrap_or(0)
            } else {
                pos.parse::<i64>().unwrap_or(0)
            };
            last = p;
            let c: u64 = w.next().and_then(|x| x.parse().ok()).unwrap_or(0);
            if skip_cost {
                skip_cost = false;
                *call_costs.entry(cur_fn.clone()).or_default() += c;
                continue;
            }
            total += c;
            *costs
                .entry((cur_fn.clone(), cur_file.clone(), p))
                .or_default() += c;
        } else if line.starts_with("jump=") || line.starts_with("jcnd=") {
            // jump counts carry no instruction cost
        }
    }
    let root_s = root.display().to_string();
    let mut index = SourceIndex::new();
    let mut labels: HashMap<String, u64> = HashMap::new();
    let mut symbols: HashMap<String, u64> = HashMap::new();
    for ((func, file, line), c) in costs {
        *symbols.entry(demangled_short(&func)).or_default() += c;
        let label = if file.starts_with(&root_s) {
            let rel = file
                .strip_prefix(&root_s)
                .unwrap_or(&file)
                .trim_start_matches('/');
            match index.function_at(&file, line.max(0) as usize) {
                Some(f) => format!("`{f}` ({rel})"),
                None => format!("{rel} (no line information)"),
            }
        } else if let Some(i) = file.find("/library/") {
            format!(
                "std/core `{}` (inlined into `{}`)",
                &file[i + 9..],
                demangled_short(&func)
            )
        } else {
            format!(
                "`{}` ({})",
                demangled_short(&func),
                file.rsplit('/').next().unwrap_or(&file)
            )
        };
        *labels.entry(label).or_default() += c;
    }
    let mut rows: Vec<(String, u64)> = labels.into_iter().collect();
    rows.sort_by_key(|r| std::cmp::Reverse(r.1));
    let mut inclusive: HashMap<String, u64> = HashMap::new();
    for (f, c) in call_costs {
        *inclusive.entry(demangled_short(&f)).or_default() += c;
    }
    let mut syms: Vec<(String, u64, u64)> = symbols
        .into_iter()
        .map(|(name, ex)| {
            let inc = ex + inclusive.get(&name).copied().unwrap_or(0);
            (name, ex, inc)
        })
        .collect();
    syms.sort_by_key(|r| std::cmp::Reverse(r.1));
    Ok((total, rows, syms))
}

#[allow(clippy::too_many_arguments)]
fn profile(
    phases: &mut Vec<Phase>,
    root: &Path,
    out_dir: &Path,
    exe: &Path,
    road: &str,
    t: f64,
    fmu: Option<(&Path, f64)>,
    own_road: bool,
) -> Result<Hotspots, String> {
    let what = match fmu {
        Some((_, comm)) => format!("fmu{}ms", (comm * 1e3).round()),
        None => "native".into(),
    };
    let mode = if own_road { "-own" } else { "" };
    let out = out_dir.join(format!("callgrind.{what}-S2-{road}{mode}.out"));
    let mut cmd = Command::new("valgrind");
    // Only the run itself (not the process start, nor unpacking and loading the .fmu).
    let collect = if fmu.is_some() {
        "fmu_once"
    } else {
        "native_once"
    };
    cmd.args([
        "--tool=callgrind",
        &format!("--toggle-collect=*{collect}*"),
        &format!("--callgrind-out-file={}", out.display()),
    ])
    .arg(exe)
    .args([
        "profile",
        "--layout",
        "S2",
        "--road",
        road,
        "--dt",
        "0.005",
        "--t",
        &format!("{t}"),
    ]);
    if let Some((f, comm)) = fmu {
        cmd.arg("--fmu").arg(f).args(["--comm", &format!("{comm}")]);
    }
    if own_road {
        cmd.args(["--road-mode", "own"]);
    }
    cmd.stdout(Stdio::null()).stderr(Stdio::null());
    let command = shown(&cmd, root);
    let label = match fmu {
        Some((_, comm)) => format!(
            "callgrind, .fmu via the importer at {}, S2 {road} road{}",
            ms(comm),
            if own_road { ", own road" } else { "" }
        ),
        None => format!("callgrind, native S2 {road} road"),
    };
    let generated = if own_road {
        "own road, generated during the run"
    } else {
        "shared, generated before the profiled run"
    };
    measure(phases, root, &label, &mut cmd, false)?;
    let (total, rows, by_symbol) = parse_callgrind(&out, root)?;
    Ok(Hotspots {
        road: road.to_string(),
        // The native-vs-.fmu comparison pairs the 10 ms profiles on the shared road.
        fmu: !own_road && fmu.is_some_and(|(_, c)| (c - 0.01).abs() < 1e-12),
        extra: own_road || fmu.is_some_and(|(_, c)| (c - 0.01).abs() >= 1e-12),
        own_road,
        t,
        title: match fmu {
            Some((_, comm)) => format!(
                ".fmu via the importer, S2, {road} road ({generated}), dt = 5 ms, {} \
                 communication steps, {t} s",
                ms(comm)
            ),
            None => format!("native S2, {road} road ({generated}), dt = 5 ms, {t} s"),
        },
        command,
        total,
        rows,
        by_symbol,
    })
}

// ------------------------------------------------------------------------------- formatting

fn thousands(x: f64) -> String {
    let n = x.round() as i64;
    let s = n.abs().to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    if n < 0 { format!("-{out}") } else { out }
}

fn rate_s(x: Option<f64>) -> String {
    match x {
        Some(v) if v >= 100.0 => thousands(v),
        Some(v) if v >= 10.0 => format!("{v:.1}"),
        Some(v) => format!("{v:.2}"),
        None => "—".into(),
    }
}

fn pct(e: Option<f64>) -> String {
    match e {
        Some(0.0) => "0".into(),
        Some(e) if e < 1e-5 => format!("{:.1e} %", e * 100.0),
        Some(e) => format!("{:.3} %", e * 100.0),
        None => "—".into(),
    }
}

fn ratio_s(x: Option<f64>) -> String {
    match x {
        Some(v) if v != 0.0 && v.abs() < 0.1 => format!("{v:.2e}"),
        Some(v) => format!("{v:.2}"),
        None => "—".into(),
    }
}

/// A step in milliseconds, without the unit: "5", "12.5", "0.25".
fn ms_num(x: f64) -> String {
    // Rounded to 1e-6 ms: 12.5e-3 * 1e3 need not be 12.5 exactly.
    let v = (x * 1e9).round() / 1e6;
    if v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

fn ms(x: f64) -> String {
    format!("{} ms", ms_num(x))
}

/// Steps [s] as a list: "5, 10, 12.5, 15 ms".
fn steps_list(steps: &[f64]) -> String {
    if steps.is_empty() {
        return "—".into();
    }
    let v: Vec<String> = steps.iter().map(|&x| ms_num(x)).collect();
    format!("{} ms", v.join(", "))
}

fn status(ok: Option<bool>) -> &'static str {
    match ok {
        Some(true) => "**met**",
        Some(false) => "**missed**",
        None => "not measured",
    }
}

/// Whether an error meets the accuracy (NaN does not).
fn within(e: f64) -> bool {
    e < ACCURACY
}

/// An error with a ✓ when every RMS is within `ACCURACY`.
fn mark(e: Option<f64>) -> String {
    match e {
        Some(e) if e < ACCURACY => format!("{} ✓", pct(Some(e))),
        e => pct(e),
    }
}

fn err_cell(res: &Results, r: Option<&Run>) -> String {
    match r {
        Some(r) if r.error.is_some() => "failed".into(),
        Some(r) => pct(res.err(r).map(|e| e.0)),
        None => "—".into(),
    }
}

fn rate_cell(r: Option<&Run>) -> String {
    match r {
        Some(r) if r.error.is_some() => format!("failed: {}", r.error.as_deref().unwrap_or("")),
        Some(r) => rate_s(r.rate()),
        None => "—".into(),
    }
}

// ------------------------------------------------------------------------------- the report

struct Targets {
    /// (3)/(1) at equal accuracy, the .fmu on the shared road (the headline).
    equal_accuracy: Option<f64>,
    /// The same, each .fmu run generating its own road.
    equal_accuracy_own: Option<f64>,
    /// The kernel's road generation charged to it: against the .fmu's own-road and
    /// shared-road runs.
    equal_accuracy_road_gen: Option<f64>,
    equal_accuracy_road_gen_shared: Option<f64>,
    /// The .fmu's runs at its coarsest dt within the accuracy (road-mode section).
    fmu_shared: Option<Run>,
    fmu_own: Option<Run>,
    kernel_h: Option<f64>,
    kernel_rate: Option<f64>,
    kernel_err: Option<f64>,
    kernel_variant: usize,
    abi_ratios: Vec<(String, String, Option<f64>)>,
    thread_fmu: Option<f64>,
    thread_native: Option<f64>,
    default_road_best: Option<Run>,
}

impl Targets {
    fn missed(&self) -> bool {
        self.equal_accuracy.is_none_or(|r| r < 0.5)
            || self.equal_accuracy_own.is_none_or(|r| r < 0.5)
            || self
                .abi_ratios
                .iter()
                .any(|(_, _, r)| r.is_none_or(|r| r < 0.95))
            || self.thread_fmu.is_none_or(|r| r < 1.8)
    }
}

/// The fastest of the rounds' `n`-thread runs of `kind` (by evaluations per wall-second): best
/// of the repetitions, as every rate of this report. Choosing a round by the other processes'
/// load did not work: it is near zero in every round, while the cores a VM's two threads get
/// still vary from round to round.
fn best_thread<'a>(res: &'a Results, kind: &str, n: u64) -> Option<&'a Value> {
    res.threads
        .iter()
        .filter(|j| j["kind"] == kind && j["threads"].as_u64() == Some(n) && j["error"].is_null())
        .max_by(|a, b| {
            let r = |j: &Value| j["evals_per_wall_s"].as_f64().unwrap_or(0.0);
            r(a).total_cmp(&r(b))
        })
}

fn thread_scaling(res: &Results, kind: &str) -> Option<f64> {
    let one = best_thread(res, kind, 1)?["evals_per_wall_s"].as_f64()?;
    let two = best_thread(res, kind, 2)?["evals_per_wall_s"].as_f64()?;
    Some(two / one)
}

fn targets(res: &Results) -> Targets {
    let kv = res.kernel.best_variant();
    let kc = res.kernel.coarsest(kv);
    // The FMU through the importer at its coarsest dt within the accuracy, S2, kernel road,
    // from the road-mode section (interleaved repetitions), in either road mode.
    let fmu_shared = res.coarsest_within("road_mode", "fmu", "kernel", "shared");
    let fmu_own = res.coarsest_within("road_mode", "fmu", "kernel", "own");
    let over = |f: Option<&Run>, kernel_rate: &dyn Fn(&KernelRow) -> f64| match (f, kc) {
        (Some(f), Some(k)) => f.rate().map(|r| r / kernel_rate(k)),
        _ => None,
    };
    let plain = |k: &KernelRow| res.kernel.rate(k);
    let with_road = |k: &KernelRow| res.kernel.rate_with_road(k);
    let mut abi_ratios = Vec::new();
    for road in ["default", "kernel"] {
        for l in LAYOUTS {
            let nat = res.rust("headline", "native", l, road, res.default_dt, None);
            let f10 = res.rust("headline", "fmu", l, road, res.default_dt, Some(0.01));
            let r = match (nat.and_then(Run::rate), f10.and_then(Run::rate)) {
                (Some(n), Some(f)) => Some(f / n),
                _ => None,
            };
            abi_ratios.push((l.to_string(), road.to_string(), r));
        }
    }
    Targets {
        equal_accuracy: over(fmu_shared, &plain),
        equal_accuracy_own: over(fmu_own, &plain),
        equal_accuracy_road_gen: over(fmu_own, &with_road),
        equal_accuracy_road_gen_shared: over(fmu_shared, &with_road),
        fmu_shared: fmu_shared.cloned(),
        fmu_own: fmu_own.cloned(),
        kernel_h: kc.map(|k| k.h_ms),
        kernel_rate: kc.map(|k| res.kernel.rate(k)),
        kernel_err: kc.map(|k| k.maxrel),
        kernel_variant: kv,
        abi_ratios,
        thread_fmu: thread_scaling(res, "fmu"),
        thread_native: thread_scaling(res, "native"),
        default_road_best: res
            .coarsest_within("fmu_dt", "fmu", "default", "shared")
            .cloned(),
    }
}

#[allow(clippy::too_many_arguments)]
fn report(
    o: &Opts,
    res: &Results,
    tg: &Targets,
    machine: &[(String, String)],
    builds: &[String],
    phases: &[Phase],
    hot: &[Hotspots],
    criterion: Option<&str>,
    wall: f64,
) -> String {
    let mut s = String::new();
    let t = res.t;
    let k = &res.kernel;
    let kv = tg.kernel_variant;
    let dt0 = res.default_dt;
    let w = &mut s;
    let _ = writeln!(w, "# Benchmarks (issue 5)\n");
    let _ = writeln!(
        w,
        "Generated by `cargo xtask bench{}` (xtask/src/bench.rs) in {:.0} s; do not edit by hand. \
         Rates are **simulated seconds per CPU-second**, best of several repetitions, {t} s \
         simulated unless a table says otherwise. \"err\" is the largest relative error of the \
         six RMS values (body acc, pitch acc, SWS front/rear, DTL front/rear) against a finely \
         stepped reference on the same road: for the native model and the .fmu (all masters) \
         the same model at `dt` = 0.25 ms; for the C kernel its own 0.25 ms run.",
        if o.quick { " --quick" } else { "" },
        wall
    );
    if o.quick {
        let _ = writeln!(
            w,
            "\n> **This is a `--quick` run (60 s simulated, single repetitions): a smoke test of \
             the harness, not a benchmark.**"
        );
    }
    let _ = writeln!(
        w,
        "\nTwo roads, both ISO 8608 class B at 10 m/s from the same generator \
        (xoshiro256+ seeded by splitmix64, Marsaglia polar normals, seed 1):\n\n\
        - **default road**: the FMU's default, `road_ds` = 2.5 cm;\n\
        - **kernel road**: the C kernel's, its 0.25 ms time grid at 10 m/s, i.e. `road_ds` = 2.5 mm, \
        with the kernel's `m3 = 2*A1*P0/g` and `J = m3*a*b` (the FMU's defaults round them to \
        10689.5 kg and 34634 kg m²). The FMU integrates (and, on its own road, generates) ten \
        times as many road samples per second here.\n\n\
        Every run reads its road from the process's shared sequence (the **shared** road mode: \
        the native model calls `Simulation::share_road(t_end)`, the masters give \
        fmi2SetupExperiment the stop time; the samples up to it are generated once per process, \
        by its first such run, and results are the same bit for bit), except where a table says \
        **own** (each run generates its road, as the first run of a process does): section 3 \
        compares the two. The C kernel generates its road once, outside its timed loop.{}",
        if res
            .python
            .iter()
            .any(|r| r.section == "fmpy" && r.road_mode == "own")
        {
            " fmpy gives the stop time too, but unloads the .fmu's library in freeInstance, and \
             the shared road with it (the library was no longer mapped after its runs): its rows \
             say **own road**."
        } else {
            ""
        }
    );

    // ---------------------------------------------------------------- machine
    let _ = writeln!(w, "\n## Machine\n\n| | |\n|---|---|");
    for (k, v) in machine {
        let _ = writeln!(w, "| {k} | {v} |");
    }
    for (k, v) in &res.py_versions {
        let _ = writeln!(w, "| {k} | {v} |");
    }
    let _ = writeln!(
        w,
        "\nThe machine is shared. Before each phase the harness waits (at most {WAIT_BUDGET:.0} s \
         over the whole run) until other processes use less than 0.3 cores, and it records what they used meanwhile; CPU time is \
         much less sensitive to that than wall time, but not immune (shared caches, SMT):\n"
    );
    let _ = writeln!(
        w,
        "| phase | wall [s] | other processes before / during [cores] |\n|---|---|---|"
    );
    for p in phases {
        let _ = writeln!(
            w,
            "| {} | {:.1} | {:.2} / {:.2} |",
            p.name, p.wall, p.others_before, p.others_during
        );
    }

    // ---------------------------------------------------------------- commands
    let _ = writeln!(w, "\n## Commands\n\nRun from the repository root:\n\n```sh");
    for b in builds {
        let _ = writeln!(w, "{b}");
    }
    for p in phases {
        let _ = writeln!(w, "{}", p.command);
    }
    let _ = writeln!(w, "```");

    // ---------------------------------------------------------------- targets
    let _ = writeln!(w, "\n## Targets\n");
    let _ = writeln!(w, "| target | measured | |\n|---|---|---|");
    // The grids the coarsest steps are searched on.
    let fmu_grid = res.steps("road_mode", "fmu", "kernel");
    let kernel_grid: Vec<f64> = k.steps_ms().iter().map(|h| h * 1e-3).collect();
    // Caveats of a coarsest step, in brackets: the grid's coarsest step passes (a coarser one
    // might too), or a finer step of the grid misses the accuracy (the error need not grow
    // with the step: a lucky coarse step shows as one).
    let notes = |dt: Option<f64>, grid: &[f64], fails: Vec<String>| {
        let mut n = Vec::new();
        if let (Some(d), Some(&last)) = (dt, grid.last())
            && close(Some(d), Some(last))
        {
            n.push("the coarsest step of its grid: a coarser one might pass too".to_string());
        }
        if !fails.is_empty() {
            n.push(format!(
                "finer steps missing the accuracy: {}",
                fails.join(", ")
            ));
        }
        if n.is_empty() {
            String::new()
        } else {
            format!(" [{}]", n.join("; "))
        }
    };
    // The runs of `f`'s grid (same section, kind, layout, road, road mode) finer than `f` that
    // miss the accuracy.
    let run_fails = |f: &Run| -> Vec<String> {
        res.rust
            .iter()
            .filter(|r| {
                r.section == f.section
                    && r.kind == f.kind
                    && r.layout == f.layout
                    && r.road == f.road
                    && r.road_mode == f.road_mode
                    && r.dt.unwrap_or(0.0) < f.dt.unwrap_or(0.0) - 1e-12
            })
            .filter(|r| r.error.is_some() || res.err(r).is_none_or(|e| !within(e.0)))
            .map(|r| {
                format!(
                    "{} ({})",
                    r.dt.map_or("—".into(), ms),
                    if r.error.is_some() {
                        "failed".into()
                    } else {
                        pct(res.err(r).map(|e| e.0))
                    }
                )
            })
            .collect()
    };
    let fmu_desc = |f: Option<&Run>| match f {
        Some(f) => format!(
            ".fmu dt = {}, {} communication steps, {} sim-s/CPU-s, err {}{}",
            f.dt.map_or("—".into(), ms),
            f.comm.map_or("—".into(), ms),
            rate_s(f.rate()),
            pct(res.err(f).map(|e| e.0)),
            notes(f.dt, &fmu_grid, run_fails(f))
        ),
        None => ".fmu: no step within 0.5 % measured".into(),
    };
    let kernel_fails = tg.kernel_h.map_or(Vec::new(), |h| {
        k.rows
            .iter()
            .filter(|r| r.variant == kv && r.h_ms < h - 1e-9 && !within(r.maxrel))
            .map(|r| format!("{} ms ({})", r.h_ms, pct(Some(r.maxrel))))
            .collect()
    });
    let kernel_desc = format!(
        "kernel v{kv} at h = {}, {} sim-s/CPU-s, err {}{}",
        tg.kernel_h.map_or("—".into(), |h| format!("{h} ms")),
        rate_s(tg.kernel_rate),
        pct(tg.kernel_err),
        notes(tg.kernel_h.map(|h| h * 1e-3), &kernel_grid, kernel_fails)
    );
    let _ = writeln!(
        w,
        "| (3)/(1) ≥ 0.5 at equal accuracy (aim 1.0): .fmu via the importer vs the C kernel, S2, \
         kernel road, each at its coarsest step with every RMS within 0.5 % (.fmu dt in {}, \
         kernel h in {}; section 3). The kernel's road is generated once, outside its timed \
         loop; the .fmu's is shared across runs the same way (the stop time given to \
         fmi2SetupExperiment: generated once per process, by an earlier run) | {} ({}; {}) | {} |",
        steps_list(&fmu_grid),
        steps_list(&kernel_grid),
        ratio_s(tg.equal_accuracy),
        fmu_desc(tg.fmu_shared.as_ref()),
        kernel_desc,
        status(tg.equal_accuracy.map(|r| r >= 0.5)),
    );
    let _ = writeln!(
        w,
        "| the same, each .fmu run generating its own road (no stop time given) | {} ({}) | {} |",
        ratio_s(tg.equal_accuracy_own),
        fmu_desc(tg.fmu_own.as_ref()),
        status(tg.equal_accuracy_own.map(|r| r >= 0.5)),
    );
    let _ = writeln!(
        w,
        "| the same, with the kernel's road generation (done once outside its timed loop: {:.4} s \
         for {} samples) charged to it | {} against the .fmu generating its own road; {} against \
         the .fmu on the shared road | (for information) |",
        k.road_gen_cpu,
        thousands(k.road_samples),
        ratio_s(tg.equal_accuracy_road_gen),
        ratio_s(tg.equal_accuracy_road_gen_shared),
    );
    if let (Some(f), Some(kr)) = (tg.default_road_best.as_ref(), tg.kernel_rate) {
        let grid = res.steps("fmu_dt", "fmu", "default");
        let _ = writeln!(
            w,
            "| the same with the .fmu on its default road (2.5 cm; a different realisation of the \
             same class; shared road; dt in {}, section 4): coarsest dt within 0.5 % = {}, {} \
             communication steps, {} sim-s/CPU-s, err {}{} | {} | (for information) |",
            steps_list(&grid),
            f.dt.map_or("—".into(), ms),
            f.comm.map_or("—".into(), ms),
            rate_s(f.rate()),
            pct(res.err(f).map(|e| e.0)),
            notes(f.dt, &grid, run_fails(f)),
            ratio_s(f.rate().map(|r| r / kr))
        );
    }
    for (l, road, r) in &tg.abi_ratios {
        let _ = writeln!(
            w,
            "| (3)/(2) ≥ 0.95 at 10 ms communication steps: {l}, {road} road, dt = {} | {} | {} |",
            ms(dt0),
            r.map_or("—".into(), |r| format!("{r:.3}")),
            status(r.map(|r| r >= 0.95))
        );
    }
    let _ = writeln!(
        w,
        "| driver evaluations on 2 threads ≥ 1.8× 1 thread (.fmu instance throughput) | {} \
         (native model on the same 2 threads: {}) | {} |",
        tg.thread_fmu.map_or("—".into(), |x| format!("{x:.2}×")),
        tg.thread_native.map_or("—".into(), |x| format!("{x:.2}×")),
        status(tg.thread_fmu.map(|r| r >= 1.8))
    );

    // ---------------------------------------------------------------- side by side
    let _ = writeln!(
        w,
        "\n## 1. Side by side: S0, S1, S2 on a class-B road at the default accuracy\n\n\
         Default accuracy: the FMU's `dt` = {}; the kernel at its coarsest step within 0.5 % \
         (the kernel does S2 only: S0 and S1 cells are empty for it). Communication steps as \
         given. \"vs (1)\" divides an S2 rate by the kernel's (variant {kv}, {}) on the kernel \
         road; \"vs (2)\" by the native model's on the same road. Rows (2) and (3): best of {} \
         interleaved repetitions (1 ms: {}); fmpy: best of 3 (1 ms: 2).\n",
        ms(dt0),
        k.names.get(&kv).map_or("", String::as_str),
        res.headline_reps
            .map_or("several".into(), |n| n.to_string()),
        res.headline_reps
            .map_or("fewer".into(), |n| n.min(5).to_string()),
    );
    let kbest = tg.kernel_h.and_then(|h| k.row(kv, h));
    let kbase = tg.kernel_h.and_then(|h| k.row(0, h));
    for road in ["default", "kernel"] {
        let _ = writeln!(
            w,
            "### {} road\n\n| | S0 rate | S0 err | S1 rate | S1 err | S2 rate | S2 err | S2 vs (1) | S2 vs (2) |\n|---|---|---|---|---|---|---|---|---|",
            if road == "default" {
                "Default (2.5 cm)"
            } else {
                "Kernel (2.5 mm)"
            }
        );
        let nat_s2 = res
            .rust("headline", "native", "S2", road, dt0, None)
            .and_then(Run::rate);
        let vs1 = |x: Option<f64>| match (x, kbest) {
            (Some(x), Some(kr)) if road == "kernel" => ratio_s(Some(x / k.rate(kr))),
            _ => "—".into(),
        };
        let vs2 = |x: Option<f64>| match (x, nat_s2) {
            (Some(x), Some(n)) => ratio_s(Some(x / n)),
            _ => "—".into(),
        };
        if road == "kernel" {
            for (label, row) in [
                (
                    format!(
                        "(1) C kernel v{kv} ({}), h = {}",
                        k.names.get(&kv).map_or("", String::as_str),
                        tg.kernel_h.map_or("—".into(), |h| format!("{h} ms"))
                    ),
                    kbest,
                ),
                (
                    format!(
                        "(1) C kernel v0 ({}), same h",
                        k.names.get(&0).map_or("", String::as_str)
                    ),
                    kbase,
                ),
            ] {
                let rate = row.map(|r| k.rate(r));
                let _ = writeln!(
                    w,
                    "| {label} | — | — | — | — | {} | {} | {} | {} |",
                    rate_s(rate),
                    pct(row.map(|r| r.maxrel)),
                    vs1(rate),
                    vs2(rate)
                );
            }
        }
        let mut line = |label: String, get: &dyn Fn(&str) -> Option<Run>| {
            let mut cells = String::new();
            let mut s2 = None;
            for l in LAYOUTS {
                let r = get(l);
                let _ = write!(
                    cells,
                    " {} | {} |",
                    rate_cell(r.as_ref()),
                    err_cell(res, r.as_ref())
                );
                if l == "S2" {
                    s2 = r.as_ref().and_then(Run::rate);
                }
            }
            let _ = writeln!(w, "| {label} |{cells} {} | {} |", vs1(s2), vs2(s2));
        };
        line(format!("(2) native Rust API, dt = {}", ms(dt0)), &|l| {
            res.rust("headline", "native", l, road, dt0, None).cloned()
        });
        for comm in [0.01, 0.001] {
            line(
                format!(
                    "(3) .fmu via the importer, {} communication steps",
                    ms(comm)
                ),
                &|l| {
                    res.rust("headline", "fmu", l, road, dt0, Some(comm))
                        .cloned()
                },
            );
        }
        // fmpy runs whose library was unloaded after the run generated their own road.
        let own_note = |kind: &str, comm: f64| {
            if res.python.iter().any(|r| {
                r.kind == kind
                    && r.road == road
                    && close(r.comm, Some(comm))
                    && r.road_mode == "own"
            }) {
                ", own road"
            } else {
                ""
            }
        };
        for comm in [0.01, 0.001] {
            let label = format!(
                "(4) fmpy `FMU2Slave` loop, {}{}",
                ms(comm),
                own_note("fmpy_loop", comm)
            );
            line(label, &|l| {
                Results::find(
                    &res.python,
                    "fmpy",
                    "fmpy_loop",
                    l,
                    road,
                    Some(dt0),
                    Some(comm),
                )
                .cloned()
            });
        }
        if road == "default" {
            for comm in [0.01, 0.001] {
                let r = res
                    .python
                    .iter()
                    .find(|r| r.kind == "fmpy_simulate" && close(r.comm, Some(comm)));
                let label = format!(
                    "(4) fmpy `simulate_fmu`, {}{}{}",
                    ms(comm),
                    own_note("fmpy_simulate", comm),
                    r.map_or(String::new(), |r| if (r.t_end - t).abs() > 1e-9 {
                        format!(" ({} s simulated: it records every point)", r.t_end)
                    } else {
                        String::new()
                    })
                );
                line(label, &|l| r.filter(|r| r.layout == l).cloned());
            }
            for (kind, label) in [
                (
                    "solve_ivp_DOP853_1e-8",
                    "(5) SciPy `hpis_ref.simulate`: solve_ivp DOP853, rtol 1e-8",
                ),
                (
                    "solve_ivp_RK45_1e-5",
                    "(5) SciPy `hpis_ref.simulate`: solve_ivp RK45, rtol 1e-5",
                ),
                (
                    "python_rk4_5ms",
                    "(5) Python `hpis_ref.simulate_rk4`: RK4, h = 5 ms",
                ),
            ] {
                let tt = res
                    .python
                    .iter()
                    .find(|r| r.kind == kind)
                    .map_or(SCIPY_T, |r| r.t_end);
                line(format!("{label} ({tt} s simulated)"), &|l| {
                    res.python
                        .iter()
                        .find(|r| r.kind == kind && r.layout == l)
                        .cloned()
                });
            }
        }
        let _ = writeln!(w);
    }
    let _ = writeln!(
        w,
        "The SciPy rows' \"err\" is against the FMU's 0.25 ms run over the same {SCIPY_T} s: for \
         DOP853 at rtol 1e-8 it is the cross-check of the two independent implementations (see \
         section 7). The SciPy model samples its RMS on a 1 ms grid (left-point rule), the FMU \
         integrates it."
    );

    // ---------------------------------------------------------------- equal accuracy
    let _ = writeln!(
        w,
        "\n## 2. Cost over accuracy: S2 on the kernel road, the kernel's step and the FMU's `dt`\n\n\
         The kernel (its exact variants 1 to 5 give the same RMS as variant 0 to {:.0e} at every \
         step) and the FMU, each against its own 0.25 ms run. The .fmu is driven by the importer \
         at 10 ms communication steps (at a `dt` above 10 ms: `dt`), on the shared road. Rates \
         with the kernel's road generation charged to it in brackets.\n",
        k.variant_spread().max(1e-16)
    );
    let _ = writeln!(
        w,
        "| step | kernel v0 rate | kernel v{kv} rate | kernel err | native rate | native err | .fmu rate | .fmu err | .fmu / kernel v{kv} |\n|---|---|---|---|---|---|---|---|---|"
    );
    let steps2 = distinct_steps(
        k.steps_ms()
            .into_iter()
            .map(|h| h * 1e-3)
            .chain(res.steps("sweep", "native", "kernel"))
            .chain(res.steps("fmu_dt", "fmu", "kernel")),
    );
    for h in steps2 {
        let hm = h * 1e3;
        let k0 = k.row(0, hm);
        let kb = k.row(kv, hm);
        let nat = res.rust("sweep", "native", "S2", "kernel", h, None);
        let f = res.rust("fmu_dt", "fmu", "S2", "kernel", h, Some(comm_for(h)));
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
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            ms(h),
            kr(k0),
            kr(kb),
            mark(kb.map(|r| r.maxrel)),
            rate_cell(nat),
            mark(nat.and_then(|r| res.err(r)).map(|e| e.0)),
            rate_cell(f),
            mark(f.and_then(|r| res.err(r)).map(|e| e.0)),
            ratio
        );
    }
    let _ = writeln!(w, "\n✓: every RMS within 0.5 % of the 0.25 ms reference.");

    // ---------------------------------------------------------------- road modes
    let _ = writeln!(
        w,
        "\n## 3. The road generated once or by every run: S2 on the kernel road\n\n\
         The equal-accuracy comparison of the targets. **Shared**: the run reads its road samples \
         up to the stop time from the process's shared sequence, which an earlier run generated \
         (native: `Simulation::share_road(t_end)`; the .fmu: the stop time given to \
         fmi2SetupExperiment); the C kernel, likewise, generates its road once before its timed \
         loop. **Own**: every run generates its own road (native: no `share_road`; the .fmu: no \
         stop time), as the first run of a process does. The .fmu via the importer at 10 ms \
         communication steps (at a `dt` above 10 ms: `dt`). Best of {} interleaved repetitions. \
         \"err\" against the native 0.25 ms run on the same road (section 2); the kernel against \
         its own 0.25 ms run, its rate for the timed loop with, in brackets, its road generation \
         ({:.4} s) charged to it. ✓: every RMS within 0.5 %.\n",
        res.headline_reps
            .map_or("several".into(), |n| n.to_string()),
        k.road_gen_cpu,
    );
    let _ = writeln!(
        w,
        "| step | kernel v{kv} rate | kernel err | native shared | native own | native err | \
         .fmu shared | .fmu own | .fmu err |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mode_steps = distinct_steps(
        res.rust
            .iter()
            .filter(|r| r.section == "road_mode")
            .filter_map(|r| r.dt),
    );
    let steps3 = distinct_steps(
        kernel_grid
            .iter()
            .copied()
            .chain(mode_steps.iter().copied()),
    );
    // Shared and own runs must agree bit for bit; the err column shows both if they do not.
    let mut pairs = (0, 0);
    let both_err = |a: Option<&Run>, b: Option<&Run>, pairs: &mut (usize, usize)| {
        if let (Some(ra), Some(rb)) = (a.and_then(|r| r.rms), b.and_then(|r| r.rms)) {
            pairs.1 += 1;
            if ra == rb {
                pairs.0 += 1;
            }
        }
        let ea = a.and_then(|r| res.err(r)).map(|e| e.0);
        let eb = b.and_then(|r| res.err(r)).map(|e| e.0);
        match (a, b) {
            (None, None) => "—".to_string(),
            _ if ea == eb || eb.is_none() => mark(ea),
            _ if ea.is_none() => mark(eb),
            _ => format!("{} (own: {})", mark(ea), mark(eb)),
        }
    };
    for &h in &steps3 {
        let kb = k.row(kv, h * 1e3);
        let ns = res.mode_run("native", "shared", h);
        let no = res.mode_run("native", "own", h);
        let fs = res.mode_run("fmu", "shared", h);
        let fo = res.mode_run("fmu", "own", h);
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            ms(h),
            kb.map_or("—".into(), |r| format!(
                "{} ({})",
                rate_s(Some(k.rate(r))),
                rate_s(Some(k.rate_with_road(r)))
            )),
            kb.map_or("—".into(), |r| mark(Some(r.maxrel))),
            rate_cell(ns),
            rate_cell(no),
            both_err(ns, no, &mut pairs),
            rate_cell(fs),
            rate_cell(fo),
            both_err(fs, fo, &mut pairs),
        );
    }
    // What generating the road costs a run: own minus shared CPU at each step.
    let extra = |kind: &str| -> Vec<f64> {
        mode_steps
            .iter()
            .filter_map(|&h| {
                let s = res.mode_run(kind, "shared", h)?.cpu?;
                let o = res.mode_run(kind, "own", h)?.cpu?;
                Some(o - s)
            })
            .collect()
    };
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if v.is_empty() {
            "—".to_string()
        } else if (hi - lo).abs() < 5e-4 {
            format!("{:.1} ms", 1e3 * lo)
        } else {
            format!("{:.1} to {:.1} ms", 1e3 * lo, 1e3 * hi)
        }
    };
    let _ = writeln!(
        w,
        "\nShared and own runs gave the same six RMS values bit for bit in {} of {} pairs. \
         Generating its own road costs a {t} s run, over these steps, {} of CPU natively and {} \
         through the .fmu (own minus shared, best of each); the kernel's generation of the same \
         road took {:.1} ms.{}",
        pairs.0,
        pairs.1,
        range(&extra("native")),
        range(&extra("fmu")),
        1e3 * k.road_gen_cpu,
        if res
            .rust
            .iter()
            .any(|r| r.section == "road_mode" && r.error.is_some())
        {
            " Failed cells: the error the run reported (a refused `dt`, for instance)."
        } else {
            ""
        }
    );

    // ---------------------------------------------------------------- dt sweep, all layouts
    let _ = writeln!(
        w,
        "\n## 4. Cost over the FMU's `dt`, all layouts\n\n\
         Native model (`Simulation::advance`), and the .fmu via the importer at 10 ms \
         communication steps (at a `dt` above 10 ms: `dt`), both on the shared road. Rate / \
         err; best of 5 (of 2 below 1 ms), so single cells are noisier than section 1's \
         interleaved best of {}.\n",
        res.headline_reps
            .map_or("several".into(), |n| n.to_string())
    );
    for road in ["default", "kernel"] {
        let _ = writeln!(
            w,
            "### {road} road\n\n| dt | S0 native | S0 .fmu | S1 native | S1 .fmu | S2 native | S2 .fmu |\n|---|---|---|---|---|---|---|"
        );
        let steps4 = distinct_steps(
            res.rust
                .iter()
                .filter(|r| (r.section == "sweep" || r.section == "fmu_dt") && r.road == road)
                .filter_map(|r| r.dt),
        );
        for h in steps4 {
            let mut cells = String::new();
            for l in LAYOUTS {
                let nat = res.rust("sweep", "native", l, road, h, None);
                let f = res.rust("fmu_dt", "fmu", l, road, h, Some(comm_for(h)));
                for r in [nat, f] {
                    let _ = match r {
                        Some(r) if r.error.is_none() => write!(
                            cells,
                            " {} / {} |",
                            rate_s(r.rate()),
                            pct(res.err(r).map(|e| e.0))
                        ),
                        Some(r) => write!(cells, " failed: {} |", r.error.as_deref().unwrap_or("")),
                        None => write!(cells, " — |"),
                    };
                }
            }
            let _ = writeln!(w, "| {} |{cells}", ms(h));
        }
        let _ = writeln!(w);
    }

    // ---------------------------------------------------------------- duration
    let _ = writeln!(
        w,
        "## 5. Cost over the simulated duration\n\n\
         S2, default road, dt = {}; the .fmu via the importer at 10 ms steps. A run is everything \
         from `Simulation::new` (native) or fmi2Instantiate (the .fmu) to reading the six RMS \
         values (and fmi2FreeInstance). T = 0: set-up only (parameters, static equilibrium, \
         stability check).\n",
        ms(dt0)
    );
    let _ = writeln!(
        w,
        "| T [s] | native CPU [ms] | native rate | .fmu CPU [ms] | .fmu rate | .fmu / native |\n|---|---|---|---|---|---|"
    );
    let mut durations: Vec<f64> = res
        .rust
        .iter()
        .filter(|r| r.section == "duration")
        .map(|r| r.t_end)
        .collect();
    durations.sort_by(f64::total_cmp);
    durations.dedup();
    for d in durations {
        let nat = res
            .rust
            .iter()
            .find(|r| r.section == "duration" && r.kind == "native" && r.t_end == d);
        let f = res
            .rust
            .iter()
            .find(|r| r.section == "duration" && r.kind == "fmu" && r.t_end == d);
        let c = |r: Option<&Run>| {
            r.and_then(|r| r.cpu)
                .map_or("—".into(), |c| format!("{:.3}", c * 1e3))
        };
        let rt = |r: Option<&Run>| {
            if d > 0.0 {
                rate_s(r.and_then(Run::rate))
            } else {
                "—".into()
            }
        };
        let ratio = match (nat.and_then(|r| r.cpu), f.and_then(|r| r.cpu)) {
            (Some(a), Some(b)) if b > 0.0 => ratio_s(Some(a / b)),
            _ => "—".into(),
        };
        let _ = writeln!(
            w,
            "| {d} | {} | {} | {} | {} | {ratio} |",
            c(nat),
            rt(nat),
            c(f),
            rt(f)
        );
    }

    // ---------------------------------------------------------------- threads
    let _ = writeln!(
        w,
        "\n## 6. Parallel instances: 1 and 2 threads\n\n\
         Whole evaluations as the annealer's workers make them: `hpis_anneal::fmi::run` on one \
         instance per thread (fmi2Reset between runs), S2 with slightly different b1, b2, c1, c2 \
         each time, {THREADS_T} s at 10 ms communication steps, the six RMS values read by name. \
         The native row runs `Simulation` the same way (the machine's own scaling); both read \
         the shared road (`fmi::run` gives the stop time; the native workers call \
         `Simulation::share_road`). Wall time \
         from a barrier to the last thread's end. The harness runs rounds (3 to 6, waiting for a quiet \
         machine before each) and reports for each thread count its fastest round (best of the \
         rounds, as every rate here is a best of repetitions; the round is given); \"cores \
         obtained\" is the threads' CPU time over the wall time.\n"
    );
    let _ = writeln!(
        w,
        "| | threads | round | evaluations | wall [s] | evaluations / wall-s | sim-s / wall-s | CPU per evaluation [ms] | cores obtained | other processes [cores] | scaling |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for kind in ["fmu", "native"] {
        let one = best_thread(res, kind, 1).and_then(|j| j["evals_per_wall_s"].as_f64());
        for n in [1u64, 2] {
            if let Some(j) = best_thread(res, kind, n) {
                let evals = j["evals"].as_f64().unwrap_or(0.0);
                let cpu: f64 = j["cpu_per_thread"]
                    .as_array()
                    .map(|a| a.iter().filter_map(Value::as_f64).sum())
                    .unwrap_or(0.0);
                let eps = j["evals_per_wall_s"].as_f64();
                let _ = writeln!(
                    w,
                    "| {} | {n} | {} | {evals} | {:.3} | {:.1} | {} | {:.2} | {:.2} | {:.2} | {} |",
                    if kind == "fmu" {
                        ".fmu via the importer"
                    } else {
                        "native"
                    },
                    j["round"]
                        .as_u64()
                        .map_or("—".into(), |r| (r + 1).to_string()),
                    j["wall"].as_f64().unwrap_or(0.0),
                    eps.unwrap_or(0.0),
                    rate_s(j["sim_s_per_wall_s"].as_f64()),
                    cpu / evals.max(1.0) * 1e3,
                    j["cores_obtained"].as_f64().unwrap_or(0.0),
                    j["others"].as_f64().unwrap_or(0.0),
                    match (eps, one) {
                        (Some(e), Some(o)) => format!("{:.2}×", e / o),
                        _ => "—".into(),
                    }
                );
            }
        }
    }

    // ---------------------------------------------------------------- cross-checks
    let _ = writeln!(w, "\n## 7. Cross-checks of the RMS values\n");
    let _ = writeln!(
        w,
        "**SciPy (solve_ivp DOP853, rtol 1e-8) vs the FMU's model at dt = 0.25 ms**, default \
         road, {SCIPY_T} s, relative difference per index:\n"
    );
    let _ = writeln!(
        w,
        "| layout | {} | largest |\n|---|---|---|---|---|---|---|---|",
        RMS_LABELS.join(" | ")
    );
    for l in LAYOUTS {
        let sc = res
            .python
            .iter()
            .find(|r| r.kind == "solve_ivp_DOP853_1e-8" && r.layout == l);
        match (
            sc.and_then(|r| r.rms),
            sc.and_then(|r| res.fine(l, "default", r.t_end)),
        ) {
            (Some(a), Some(b)) => {
                let cells: Vec<String> = (0..6)
                    .map(|i| format!("{:+.2e}", a[i] / b[i] - 1.0))
                    .collect();
                let _ = writeln!(
                    w,
                    "| {l} | {} | {} |",
                    cells.join(" | "),
                    pct(Some(max_rel(&a, &b).0))
                );
            }
            _ => {
                let _ = writeln!(w, "| {l} | not measured |||||||");
            }
        }
    }
    let _ = writeln!(
        w,
        "\n**The C kernel vs the FMU's model on the kernel road**, S2, both at 0.25 ms, {t} s. \
         Expected differences: the kernel starts from its equilibrium on a zero road, the FMU on \
         the actual road heights at t = 0; the kernel samples the RMS at each step's start, the \
         FMU integrates it (trapezoid plus the road's exact integral); the kernel's S2 branch is \
         plain RK4, the FMU's exponential.\n"
    );
    if let (Some(kf), Some(ff)) = (k.finest(0), res.fine("S2", "kernel", t)) {
        let cells: Vec<String> = (0..6)
            .map(|i| format!("{:+.2e}", kf.rms[i] / ff[i] - 1.0))
            .collect();
        let _ = writeln!(
            w,
            "| | {} |\n|---|---|---|---|---|---|---|",
            RMS_LABELS.join(" | ")
        );
        let _ = writeln!(w, "| kernel / FMU − 1 | {} |", cells.join(" | "));
    }
    let _ = writeln!(
        w,
        "\n**Same configuration, different masters** (largest relative difference of the six RMS values):\n"
    );
    let _ = writeln!(w, "| comparison | S0 | S1 | S2 |\n|---|---|---|---|");
    for road in ["default", "kernel"] {
        let mut cells = String::new();
        for l in LAYOUTS {
            let nat = res
                .rust("headline", "native", l, road, dt0, None)
                .and_then(|r| r.rms);
            let f = res
                .rust("headline", "fmu", l, road, dt0, Some(0.01))
                .and_then(|r| r.rms);
            let _ = write!(
                cells,
                " {} |",
                match (nat, f) {
                    (Some(a), Some(b)) => pct(Some(max_rel(&b, &a).0)),
                    _ => "—".into(),
                }
            );
        }
        let _ = writeln!(
            w,
            "| .fmu (importer, 10 ms) vs native, dt = {}, {road} road |{cells}",
            ms(dt0)
        );
    }
    for comm in [0.01, 0.001] {
        let mut cells = String::new();
        for l in LAYOUTS {
            let f = res
                .rust("headline", "fmu", l, "default", dt0, Some(comm))
                .and_then(|r| r.rms);
            let p = Results::find(
                &res.python,
                "fmpy",
                "fmpy_loop",
                l,
                "default",
                Some(dt0),
                Some(comm),
            )
            .and_then(|r| r.rms);
            let _ = write!(
                cells,
                " {} |",
                match (f, p) {
                    (Some(a), Some(b)) => pct(Some(max_rel(&b, &a).0)),
                    _ => "—".into(),
                }
            );
        }
        let _ = writeln!(
            w,
            "| fmpy vs the Rust importer, {} steps, default road |{cells}",
            ms(comm)
        );
    }
    for road in ["default", "kernel"] {
        let mut cells = String::new();
        for l in LAYOUTS {
            let a = res
                .rust("headline", "fmu", l, road, dt0, Some(0.01))
                .and_then(|r| r.rms);
            let b = res
                .rust("headline", "fmu", l, road, dt0, Some(0.001))
                .and_then(|r| r.rms);
            let _ = write!(
                cells,
                " {} |",
                match (a, b) {
                    (Some(a), Some(b)) => pct(Some(max_rel(&b, &a).0)),
                    _ => "—".into(),
                }
            );
        }
        let _ = writeln!(
            w,
            "| .fmu at 1 ms vs 10 ms communication steps (dt = {}), {road} road |{cells}",
            ms(dt0)
        );
    }

    // ---------------------------------------------------------------- observations
    let _ = writeln!(w, "\n## Observations (computed from the tables above)\n");
    {
        // Communication steps that split the internal step.
        let mut worst: Option<(f64, String)> = None;
        let mut cost_ratio = Vec::new();
        for road in ["default", "kernel"] {
            for l in LAYOUTS {
                let a = res.rust("headline", "fmu", l, road, dt0, Some(0.01));
                let b = res.rust("headline", "fmu", l, road, dt0, Some(0.001));
                if let (Some(a), Some(b)) = (a, b)
                    && let (Some(ra), Some(rb)) = (a.rms, b.rms)
                {
                    let d = max_rel(&rb, &ra).0;
                    if worst.as_ref().is_none_or(|w| d > w.0) {
                        worst = Some((
                            d,
                            format!(
                                "{l}, {road} road: err {} at 1 ms vs {} at 10 ms",
                                pct(res.err(b).map(|e| e.0)),
                                pct(res.err(a).map(|e| e.0))
                            ),
                        ));
                    }
                    if let (Some(ca), Some(cb)) = (a.cpu, b.cpu) {
                        cost_ratio.push(cb / ca);
                    }
                }
            }
        }
        if let Some((d, where_)) = worst {
            let lo = cost_ratio.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = cost_ratio.iter().copied().fold(0.0, f64::max);
            let _ = writeln!(
                w,
                "- **The communication step changes the result.** With dt = {} and 1 ms \
                 communication steps every fmi2DoStep ends inside an internal step: the FMU steps \
                 to the communication point and finishes the internal step in the next call, so \
                 the trajectory is integrated in 1 ms pieces. That costs {lo:.1}× to {hi:.1}× the \
                 10 ms run and moves the RMS values by up to {} ({where_}): more accurate, but not \
                 independent of how the master chops time at the level of the discretisation error.",
                ms(dt0),
                pct(Some(d)),
            );
        }
        // The roads.
        let nd = res
            .rust("headline", "native", "S2", "default", dt0, None)
            .and_then(|r| r.cpu);
        let nk = res
            .rust("headline", "native", "S2", "kernel", dt0, None)
            .and_then(|r| r.cpu);
        // Own over shared, both from section 3 (the same interleaved repetitions).
        let own_over_shared = match (
            res.mode_run("native", "own", dt0).and_then(|r| r.cpu),
            res.mode_run("native", "shared", dt0).and_then(|r| r.cpu),
        ) {
            (Some(o), Some(s)) if s > 0.0 => Some(o / s),
            _ => None,
        };
        if let (Some(nd), Some(nk)) = (nd, nk) {
            let _ = writeln!(
                w,
                "- **The road's cost.** On the kernel road the native S2 run at dt = {} costs \
                 {:.1}× its default-road cost, both on the shared road: the FMU integrates the \
                 road exactly over every 2.5 mm piece ({:.0} per simulated second) in each step. \
                 Generating it too (own road: Marsaglia's polar method, a log and a sqrt per pair \
                 of normals) the kernel-road run costs {} its shared-road cost (section 3). The \
                 kernel's timed loop does neither: it generates its road once, before timing \
                 ({:.1} ns per sample), and reads the end points of each step only (its half-step \
                 road is their mean).",
                ms(dt0),
                nk / nd,
                10.0 / 0.0025,
                own_over_shared.map_or("(not measured)".into(), |r| format!("{r:.2}×")),
                1e9 * k.road_gen_cpu / k.road_samples.max(1.0),
            );
        }
        // Per-call overheads.
        let mut overhead = Vec::new();
        for l in LAYOUTS {
            let n = res
                .rust("headline", "native", l, "default", dt0, None)
                .and_then(|r| r.cpu);
            let f = res
                .rust("headline", "fmu", l, "default", dt0, Some(0.01))
                .and_then(|r| r.cpu);
            let p = Results::find(
                &res.python,
                "fmpy",
                "fmpy_loop",
                l,
                "default",
                Some(dt0),
                Some(0.01),
            )
            .and_then(|r| r.cpu);
            let calls = t / 0.01;
            if let (Some(n), Some(f)) = (n, f) {
                overhead.push(format!(
                    "{l}: importer + FMI wrapper {:.0} ns{}",
                    (f - n) / calls * 1e9,
                    p.map_or(String::new(), |p| format!(
                        ", fmpy {:.2} µs",
                        (p - n) / calls * 1e6
                    ))
                ));
            }
        }
        if !overhead.is_empty() {
            let _ = writeln!(
                w,
                "- **Per fmi2DoStep call** (10 ms steps, default road, CPU time over the native run \
                 divided by the number of calls): {}.",
                overhead.join("; ")
            );
        }
        let top = |h: &Hotspots| -> String {
            h.by_symbol
                .iter()
                .take(4)
                .map(|(s, ex, _)| {
                    format!("`{s}` {:.1} %", 100.0 * *ex as f64 / h.total.max(1) as f64)
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        // What the 1 ms communication steps spend their time on.
        if let Some(h) = hot.iter().find(|h| h.extra && !h.own_road) {
            let _ = writeln!(
                w,
                "- **At 1 ms communication steps** (S2, default road, profiled in section 8) the \
                 largest exclusive shares are: {}.",
                top(h)
            );
        }
        // What a run that generates its own road spends its time on.
        if let Some(h) = hot.iter().find(|h| h.own_road) {
            let shared =
                hot.iter()
                    .find(|s| s.road == h.road && s.fmu)
                    .map_or(String::new(), |s| {
                        format!(
                            " On the shared road the same run executes {:.2}× fewer instructions; \
                         its largest shares: {}.",
                            h.total as f64 / s.total.max(1) as f64,
                            top(s)
                        )
                    });
            let _ = writeln!(
                w,
                "- **A run generating its own road** (S2, kernel road, .fmu at 10 ms \
                 communication steps, profiled in section 8): the largest exclusive shares are \
                 {}.{shared}",
                top(h)
            );
        }
        // The .fmu's extra instructions: the FMI layers, or the library's own code generation.
        for road in ["default", "kernel"] {
            let (Some(n), Some(f)) = (
                hot.iter().find(|h| h.road == road && !h.fmu && !h.extra),
                hot.iter().find(|h| h.road == road && h.fmu),
            ) else {
                continue;
            };
            let fmi_layer: u64 = f
                .by_symbol
                .iter()
                .filter(|(s, _, _)| {
                    s.contains("fmi2")
                        || s.starts_with("hpis_anneal")
                        || s.contains("hpis::fmi2::")
                        || s.contains("as hpis::fmi2::model::Model>")
                        || s.contains("hpis::binding::")
                        || s.starts_with("hpis_bench")
                })
                .map(|s| s.1)
                .sum();
            let extra = f.total as f64 - n.total as f64;
            let _ = writeln!(
                w,
                "- **Where the .fmu's extra time goes ({road} road).** Under callgrind the .fmu run \
                 executes {:+.1} % instructions against the native one; the FMI layers (the \
                 exported functions, the adapter's state checks and binding, the importer) account \
                 for {:.1} points of it, the rest ({:+.1} points) is the model's own code compiled \
                 differently into the shared library (see the per-symbol table in section 8).",
                100.0 * extra / n.total.max(1) as f64,
                100.0 * fmi_layer as f64 / n.total.max(1) as f64,
                100.0 * (extra - fmi_layer as f64) / n.total.max(1) as f64,
            );
        }
        if let (Some(f), Some(n)) = (tg.thread_fmu, tg.thread_native) {
            let load = ["fmu", "native"]
                .iter()
                .flat_map(|k| [1, 2].map(|n| best_thread(res, k, n)))
                .flatten()
                .filter_map(|j| j["others"].as_f64())
                .fold(0.0, f64::max);
            let why = if load >= 0.2 {
                format!(
                    "other processes used up to {load:.2} cores during these runs, so the figures \
                     say more about the machine's load than about the .fmu"
                )
            } else if n < 1.8 {
                "the machine was quiet (other processes under 0.2 cores) yet the native model does \
                 not scale either: the two vCPUs do not give two threads twice the throughput"
                    .to_string()
            } else if f < 1.8 {
                "the machine was quiet and the native model scales, so the shortfall is the .fmu's \
                 (or the importer's) own"
                    .to_string()
            } else {
                "the machine was quiet".to_string()
            };
            // The same ratio round by round, to show how much the machine moved it.
            let per_round = |kind: &str| -> Option<(f64, f64)> {
                let rate = |round: u64, n: u64| {
                    res.threads.iter().find_map(|j| {
                        (j["kind"] == kind
                            && j["threads"].as_u64() == Some(n)
                            && j["round"].as_u64() == Some(round))
                        .then(|| j["evals_per_wall_s"].as_f64())
                        .flatten()
                    })
                };
                let ratios: Vec<f64> = (0..16)
                    .filter_map(|r| Some(rate(r, 2)? / rate(r, 1)?))
                    .collect();
                let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = ratios.iter().copied().fold(0.0, f64::max);
                (!ratios.is_empty()).then_some((lo, hi))
            };
            let spread = match (per_round("fmu"), per_round("native")) {
                (Some((a, b)), Some((c, d))) => format!(
                    " Round by round the ratio ranged {a:.2}–{b:.2}× for the .fmu and \
                     {c:.2}–{d:.2}× for the native model."
                ),
                _ => String::new(),
            };
            let _ = writeln!(
                w,
                "- **Two threads.** The .fmu's evaluations scale by {f:.2}×, the native model's by \
                 {n:.2}× on the same two cores (best round of each): {why}.{spread}"
            );
        }
    }

    // ---------------------------------------------------------------- hot spots
    let _ = writeln!(w, "\n## 8. Where the time goes (callgrind)\n");
    if hot.is_empty() {
        let _ = writeln!(
            w,
            "Not profiled in this run (every target met, or `--no-profile`)."
        );
    }
    for h in hot {
        let _ = writeln!(
            w,
            "### {}\n\n`{}` — {} instructions. Exclusive instruction counts, attributed through \
             the line tables to the Rust function each line belongs to (so inlined code is \
             named), or to the symbol for code without sources (libm, libc; valgrind finds no \
             line tables in the .fmu's library, so its code is named by symbol, `(???)`):\n",
            h.title,
            h.command,
            thousands(h.total as f64)
        );
        let _ = writeln!(
            w,
            "| function (source) | share of instructions |\n|---|---|"
        );
        for (name, c) in h.rows.iter().take(14) {
            let _ = writeln!(
                w,
                "| {name} | {:.1} % |",
                100.0 * *c as f64 / h.total.max(1) as f64
            );
        }
        let _ = writeln!(
            w,
            "\nBy machine-code symbol (what is left after inlining), exclusive and inclusive:\n\n| symbol | exclusive | inclusive |\n|---|---|---|"
        );
        let share = |c: u64| 100.0 * c as f64 / h.total.max(1) as f64;
        for (name, ex, inc) in h.by_symbol.iter().take(10) {
            let _ = writeln!(
                w,
                "| `{name}` | {:.1} % | {:.1} % |",
                share(*ex),
                share(*inc)
            );
        }
        if let Some((_, _, inc)) = h
            .by_symbol
            .iter()
            .find(|s| s.0 == "hpis::sim::Simulation::advance")
        {
            let _ = writeln!(
                w,
                "\n`Simulation::advance` (the model's stepping, all it calls included): {:.1} %; \
                 everything else (set-up{}): {:.1} %.",
                share(*inc),
                if h.title.starts_with(".fmu") {
                    ", the FMI wrapper, the importer, the logger shim"
                } else {
                    ", the harness"
                },
                100.0 - share(*inc)
            );
        }
        let _ = writeln!(w);
    }
    // Native vs .fmu, instruction by instruction.
    for road in ["default", "kernel"] {
        let (Some(n), Some(f)) = (
            hot.iter().find(|h| h.road == road && !h.fmu && !h.extra),
            hot.iter().find(|h| h.road == road && h.fmu),
        ) else {
            continue;
        };
        let steps = n.t / dt0;
        let per = |c: u64| c as f64 / steps;
        let _ = writeln!(
            w,
            "### Native vs .fmu, {road} road: instructions per internal step\n\n\
             The same S2 run ({} s, dt = {}); the .fmu at 10 ms communication steps through the \
             importer. By machine-code symbol, exclusive:\n\n\
             | symbol | native | .fmu | .fmu − native |\n|---|---|---|---|",
            n.t,
            ms(dt0)
        );
        let mut names: Vec<&str> = Vec::new();
        for h in [n, f] {
            for (s, _, _) in h.by_symbol.iter().take(8) {
                if !names.contains(&s.as_str()) {
                    names.push(s);
                }
            }
        }
        let get =
            |h: &Hotspots, name: &str| h.by_symbol.iter().find(|s| s.0 == name).map_or(0, |s| s.1);
        for name in names {
            let (a, b) = (get(n, name), get(f, name));
            let _ = writeln!(
                w,
                "| `{name}` | {:.0} | {:.0} | {:+.0} |",
                per(a),
                per(b),
                per(b) - per(a)
            );
        }
        let _ = writeln!(
            w,
            "| **total** | {:.0} | {:.0} | {:+.0} ({:+.1} %) |\n",
            per(n.total),
            per(f.total),
            per(f.total) - per(n.total),
            100.0 * (f.total as f64 / n.total.max(1) as f64 - 1.0)
        );
    }
    if let Some(c) = criterion {
        let _ = writeln!(w, "\n## 9. Criterion benches\n\n```text\n{}\n```", c.trim());
    }
    let _ = writeln!(
        w,
        "\n## Reproducing pieces\n\n\
         - Kernel alone: `gcc -O2 -march=x86-64 -o target/bench/hpis_ck ../shared/bench/hpis_ck.c -lm && target/bench/hpis_ck {t} {KERNEL_REPS} 1 all {KERNEL_DT0_MS} {KERNEL_MULTS}`\n\
         - Rust side alone: `cargo run --release -p hpis-bench -- run --fmu target/bench/hpis.fmu --out target/bench/rust.json --t {t}`\n\
         - Python side alone: `target/venv/bin/python fmu-tests/bench/bench_python.py --fmu target/bench/hpis.fmu --out target/bench/python.json --t {t}`\n\
         - One internal step and one fmi2DoStep, statistically: `cargo bench --bench step --bench do_step` (criterion)\n\
         - A profile: `valgrind --tool=callgrind <hpis-bench> profile --layout S2 --road default --dt 0.005 --t {t}` then `callgrind_annotate --inclusive=yes`"
    );
    s
}

// ------------------------------------------------------------------------------- entry

pub fn run(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let started = Instant::now();
    let root = root();
    let out_dir = root.join("target").join("bench");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let t_arg = format!("{}", o.t);
    let mut builds = Vec::new();
    let fmu_path = out_dir.join("hpis.fmu");

    // Builds first (nothing is measured while they run).
    // The .fmu and the native benchmark must come from the same sources: others may be
    // editing src/ meanwhile, so build both again (once) if the sources moved.
    let mut attempt = 0;
    let (exe, same_source) = loop {
        let before = source_fingerprint(&root);
        let built = fmu::build()?;
        std::fs::copy(&built, &fmu_path).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
        let exe = build_bench_binary(&root)?;
        let same = source_fingerprint(&root) == before;
        attempt += 1;
        if same || attempt == 2 {
            break (exe, same);
        }
        eprintln!("bench: the model's sources changed during the builds; building both again");
    };
    builds.push("cargo xtask fmu   # cargo build --release --package hpis --lib, bundled as target/fmu/hpis.fmu; measured as a copy, target/bench/hpis.fmu".to_string());
    builds.push("cargo build --release --package hpis-bench".to_string());
    if !same_source {
        eprintln!(
            "bench: the model's sources changed while the .fmu and the native binary were built: \
             the two may differ (see BENCHMARKS.md)"
        );
    }
    let ck_src = kernel_source(&root)?;
    let ck = out_dir.join("hpis_ck");
    let mut gcc = Command::new("gcc");
    gcc.args(["-O2", "-march=x86-64", "-o"])
        .arg(&ck)
        .arg(&ck_src)
        .arg("-lm");
    builds.push(shown(&gcc, &root));
    crate::run(&mut gcc)?;
    let py = if o.python {
        Some(python::venv()?)
    } else {
        None
    };
    let mut machine = machine(&root);
    machine.push((
        "builds".into(),
        if same_source {
            "the .fmu and the native benchmark were built from the same sources (fingerprint of \
             src/, build.rs, modelDescription/ unchanged across both builds)"
                .into()
        } else {
            "**the model's sources changed between the .fmu's build and the native build: the two \
             measured builds may differ**"
                .into()
        },
    ));

    let mut phases = Vec::new();
    // (1) the C kernel.
    let kernel_txt = measure(
        &mut phases,
        &root,
        "C kernel",
        Command::new(&ck).args([
            t_arg.as_str(),
            KERNEL_REPS,
            "1",
            "all",
            KERNEL_DT0_MS,
            KERNEL_MULTS,
        ]),
        true,
    )?;
    std::fs::write(out_dir.join("kernel.txt"), &kernel_txt).map_err(|e| e.to_string())?;
    Kernel::parse(&kernel_txt, o.t).check(
        KERNEL_DT0_MS
            .parse()
            .map_err(|e| format!("{KERNEL_DT0_MS}: {e}"))?,
        KERNEL_MULTS,
    )?;
    // (2), (3) the native model and the .fmu through the importer.
    let rust_json = out_dir.join("rust.json");
    let mut cmd = Command::new(&exe);
    cmd.args(["run", "--fmu"])
        .arg(&fmu_path)
        .arg("--out")
        .arg(&rust_json)
        .args([
            "--t",
            &t_arg,
            "--scipy-t",
            &format!("{SCIPY_T}"),
            "--threads-t",
            &format!("{THREADS_T}"),
        ]);
    if o.quick {
        cmd.arg("--quick");
    }
    measure(
        &mut phases,
        &root,
        "native model and .fmu via the importer",
        &mut cmd,
        false,
    )?;
    // (4), (5) fmpy and SciPy.
    let py_json = out_dir.join("python.json");
    if let Some(py) = &py {
        let mut cmd = Command::new(py);
        cmd.arg(root.join("fmu-tests/bench/bench_python.py"))
            .arg("--fmu")
            .arg(&fmu_path)
            .arg("--out")
            .arg(&py_json)
            .args(["--t", &t_arg, "--scipy-t", &format!("{SCIPY_T}")]);
        if o.quick {
            cmd.arg("--quick");
        }
        measure(&mut phases, &root, "fmpy and SciPy", &mut cmd, false)?;
    }

    let read = |p: &Path| -> Result<Value, String> {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
    };
    let rust = read(&rust_json)?;
    let pydoc = if py.is_some() {
        read(&py_json)?
    } else {
        Value::Null
    };
    let mut py_versions = Vec::new();
    for (k, label) in [
        ("python", "Python"),
        ("fmpy", "fmpy"),
        ("numpy", "NumPy"),
        ("scipy", "SciPy"),
    ] {
        if let Some(v) = pydoc[k].as_str() {
            py_versions.push((label.to_string(), v.to_string()));
        }
    }
    let res = Results {
        rust: runs_of(&rust),
        python: runs_of(&pydoc),
        threads: rust["threads"].as_array().cloned().unwrap_or_default(),
        kernel: Kernel::parse(&kernel_txt, o.t),
        py_versions,
        t: o.t,
        default_dt: rust["default_dt"].as_f64().unwrap_or(0.005),
        headline_reps: rust["headline_reps"].as_u64(),
    };
    let tg = targets(&res);

    // Profiles where a target is missed.
    let mut hot = Vec::new();
    if o.profile.unwrap_or_else(|| tg.missed()) {
        for road in ["default", "kernel"] {
            // The shares do not depend on the duration; 60 s keeps valgrind quick.
            match profile(
                &mut phases,
                &root,
                &out_dir,
                &exe,
                road,
                o.t.min(60.0),
                None,
                false,
            ) {
                Ok(h) => hot.push(h),
                Err(e) => eprintln!("bench: profiling skipped: {e}"),
            }
        }
        // Where the FMI layers' share goes (the (3)/(2) target).
        for road in ["default", "kernel"] {
            match profile(
                &mut phases,
                &root,
                &out_dir,
                &exe,
                road,
                o.t.min(60.0),
                Some((&fmu_path, 0.01)),
                false,
            ) {
                Ok(h) => hot.push(h),
                Err(e) => eprintln!("bench: profiling skipped: {e}"),
            }
        }
        // What generating its own road costs a run (the own-road (3)/(1) target).
        match profile(
            &mut phases,
            &root,
            &out_dir,
            &exe,
            "kernel",
            o.t.min(60.0),
            Some((&fmu_path, 0.01)),
            true,
        ) {
            Ok(h) => hot.push(h),
            Err(e) => eprintln!("bench: profiling skipped: {e}"),
        }
        // What 1 ms communication steps cost (every call ends inside an internal step).
        match profile(
            &mut phases,
            &root,
            &out_dir,
            &exe,
            "default",
            o.t.min(20.0),
            Some((&fmu_path, 0.001)),
            false,
        ) {
            Ok(h) => hot.push(h),
            Err(e) => eprintln!("bench: profiling skipped: {e}"),
        }
    }
    let criterion = if o.criterion {
        let mut cmd = Command::new(cargo());
        cmd.current_dir(&root).args([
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
        let out = measure(&mut phases, &root, "criterion benches", &mut cmd, true)?;
        Some(
            out.lines()
                .filter(|l| {
                    l.contains("time:")
                        || (!l.starts_with(' ')
                            && !l.is_empty()
                            && !l.starts_with("Found")
                            && !l.starts_with("Benchmarking"))
                })
                .collect::<Vec<_>>()
                .join("\n"),
        )
    } else {
        None
    };

    let md = report(
        &o,
        &res,
        &tg,
        &machine,
        &builds,
        &phases,
        &hot,
        criterion.as_deref(),
        started.elapsed().as_secs_f64(),
    );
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

//! The robustness checks that are not `cargo test` (ROBUSTNESS.md):
//!
//! 1. valgrind memcheck over instantiate–simulate–serialize–restore–reset–free lifecycles
//!    driven by the C harness `fmu-tests/harness/cycles.c` (dlopen of the release library);
//! 2. the resident set size over 100 000 instantiate/free cycles (and 20 000 cycles that also
//!    initialize, step and take a state), which must not grow;
//! 3. a bounded cargo-fuzz run of the `deserialize` and `sequence` targets (`fuzz/`), from
//!    the committed seeds, if a nightly toolchain is there (cargo-fuzz is installed if
//!    missing);
//! 4. the hpis test suite under AddressSanitizer with the nightly toolchain (about 5.5 minutes
//!    on 2 cores, most of it building; well inside CI's 90).
//!
//! Environment: `HPIS_FUZZ_SECONDS` (per fuzz target, default 20), `HPIS_VALGRIND_CYCLES`
//! (default 30), `HPIS_ROBUST_SKIP` (comma-separated: `valgrind`, `rss`, `fuzz`, `asan`).
//! Everything it builds goes under the target directory.

use crate::root;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Runs the checks; `Err` names the first one that failed.
pub fn run() -> Result<(), String> {
    let started = Instant::now();
    let mut summary = Vec::new();
    let lib = build_library()?;
    let harness = build_harness()?;
    if skip("valgrind") {
        summary.push("valgrind: skipped (HPIS_ROBUST_SKIP)".to_string());
    } else {
        summary.push(valgrind(&harness, &lib)?);
    }
    if skip("rss") {
        summary.push("rss: skipped (HPIS_ROBUST_SKIP)".to_string());
    } else {
        summary.extend(rss(&harness, &lib)?);
    }
    if skip("fuzz") {
        summary.push("fuzz: skipped (HPIS_ROBUST_SKIP)".to_string());
    } else {
        summary.extend(fuzz()?);
    }
    if skip("asan") {
        summary.push("asan: skipped (HPIS_ROBUST_SKIP)".to_string());
    } else {
        summary.push(asan()?);
    }
    eprintln!(
        "\nrobustness checks passed in {:.0} s:\n  {}",
        started.elapsed().as_secs_f64(),
        summary.join("\n  ")
    );
    Ok(())
}

fn skip(what: &str) -> bool {
    std::env::var("HPIS_ROBUST_SKIP").is_ok_and(|v| v.split(',').any(|s| s.trim() == what))
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

/// This task's own scratch directory.
fn work_dir() -> Result<PathBuf, String> {
    let d = target_dir().join("robust");
    std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
    Ok(d)
}

/// Runs `cmd`, capturing its output into `log`; on failure, shows the log's end.
fn run_logged(cmd: &mut Command, log: &Path) -> Result<String, String> {
    let shown = format!("{cmd:?}");
    eprintln!("+ {shown}");
    let out = cmd
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run {shown}: {e}"))?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::write(log, &text);
    if out.status.success() {
        Ok(text)
    } else {
        let tail: Vec<&str> = text.lines().rev().take(40).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        Err(format!(
            "{shown} failed ({}); log {}:\n{}",
            out.status,
            log.display(),
            tail.join("\n")
        ))
    }
}

/// The release library and the modelDescription.xml of the same build.
struct Library {
    so: PathBuf,
    model_description: PathBuf,
}

fn build_library() -> Result<Library, String> {
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root())
        .args([
            "build",
            "--release",
            "--package",
            "hpis",
            "--lib",
            "--message-format=json-render-diagnostics",
        ])
        .stdout(Stdio::piped());
    eprintln!("+ {cmd:?}");
    let out = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !out.status.success() {
        return Err("cargo build --release of hpis failed".into());
    }
    let (mut so, mut out_dir) = (None, None);
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        match msg["reason"].as_str() {
            Some("compiler-artifact") if msg["target"]["name"] == "hpis" => {
                for f in msg["filenames"].as_array().into_iter().flatten() {
                    if let Some(f) = f.as_str().filter(|f| f.ends_with(".so")) {
                        so = Some(PathBuf::from(f));
                    }
                }
            }
            Some("build-script-executed")
                if msg["package_id"].as_str().is_some_and(|id| {
                    id.contains("hpis#") || id.contains("/main#") || id.contains("hpis@")
                }) =>
            {
                out_dir = msg["out_dir"].as_str().map(PathBuf::from);
            }
            _ => {}
        }
    }
    Ok(Library {
        so: so.ok_or("cargo reported no libhpis.so")?,
        model_description: out_dir
            .ok_or("cargo reported no build-script output for hpis")?
            .join("modelDescription.xml"),
    })
}

/// Compiles the C harness; with fmpy's FMI headers when the test venv has them (a check that
/// the harness's calls match the standard's prototypes), else with its own typedefs.
fn build_harness() -> Result<PathBuf, String> {
    let src = root().join("fmu-tests/harness/cycles.c");
    let exe = work_dir()?.join("cycles");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut cmd = Command::new(&cc);
    cmd.args(["-std=c11", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(&src);
    if let Some(dir) = fmpy_headers() {
        cmd.arg("-DHPIS_FMI_HEADERS")
            .arg(format!("-I{}", dir.display()));
    }
    cmd.arg("-ldl");
    crate::run(&mut cmd)?;
    Ok(exe)
}

fn fmpy_headers() -> Option<PathBuf> {
    let lib = root().join("target/venv/lib");
    std::fs::read_dir(lib)
        .ok()?
        .flatten()
        .map(|e| e.path().join("site-packages/fmpy/c-code"))
        .find(|d| d.join("fmi2FunctionTypes.h").exists())
}

fn harness(exe: &Path, lib: &Library) -> Command {
    let mut cmd = Command::new(exe);
    cmd.arg(&lib.so)
        .env("HPIS_MODEL_DESCRIPTION", &lib.model_description);
    cmd
}

fn valgrind(exe: &Path, lib: &Library) -> Result<String, String> {
    let cycles = env_number("HPIS_VALGRIND_CYCLES", 30);
    let started = Instant::now();
    let mut cmd = Command::new("valgrind");
    cmd.args([
        "--error-exitcode=99",
        "--leak-check=full",
        "--show-leak-kinds=definite,indirect",
        "--errors-for-leak-kinds=definite,indirect",
    ])
    .arg(exe)
    .arg(&lib.so)
    .args(["cycles", &cycles.to_string()])
    .env("HPIS_MODEL_DESCRIPTION", &lib.model_description);
    let out = run_logged(&mut cmd, &work_dir()?.join("valgrind.log"))?;
    let pick = |key: &str| {
        out.lines()
            .find(|l| l.contains(key))
            .map(|l| l.split_once(key).map_or(l, |(_, r)| r).trim().to_string())
            .unwrap_or_else(|| "?".into())
    };
    Ok(format!(
        "valgrind memcheck, {cycles} lifecycles: errors {}; definitely lost {}; indirectly lost \
         {}; ({:.1} s)",
        pick("ERROR SUMMARY:"),
        pick("definitely lost:"),
        pick("indirectly lost:"),
        started.elapsed().as_secs_f64()
    ))
}

fn rss(exe: &Path, lib: &Library) -> Result<Vec<String>, String> {
    let mut lines = Vec::new();
    for (mode, n) in [("rss", 100_000), ("rss-full", 20_000)] {
        let mut cmd = harness(exe, lib);
        cmd.args([mode, &n.to_string()]);
        let out = run_logged(&mut cmd, &work_dir()?.join(format!("{mode}.log")))?;
        lines.extend(
            out.lines()
                .filter(|l| l.starts_with(mode))
                .map(String::from),
        );
    }
    Ok(lines)
}

fn fuzz() -> Result<Vec<String>, String> {
    let seconds = env_number("HPIS_FUZZ_SECONDS", 20);
    if seconds == 0 {
        return Ok(vec!["fuzz: skipped (HPIS_FUZZ_SECONDS=0)".into()]);
    }
    let has = |args: &[&str]| {
        Command::new(cargo())
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !has_nightly() {
        return Ok(vec![
            "fuzz: skipped (no nightly toolchain: `rustup toolchain install nightly`)".into(),
        ]);
    }
    if !has(&["fuzz", "--version"]) {
        crate::run(Command::new(cargo()).args(["install", "cargo-fuzz", "--locked"]))?;
    }
    let work = work_dir()?;
    let mut lines = Vec::new();
    for target in ["deserialize", "sequence"] {
        let corpus = work.join("corpus").join(target);
        let artifacts = work.join("artifacts");
        for d in [&corpus, &artifacts] {
            std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
        }
        let started = Instant::now();
        let mut cmd = Command::new("cargo");
        cmd.current_dir(root())
            .args([
                "+nightly",
                "fuzz",
                "run",
                "--fuzz-dir",
                "fuzz",
                "--target-dir",
            ])
            .arg(work.join("fuzz-build"))
            .arg(target)
            .arg(&corpus)
            .arg(root().join("fuzz/corpus").join(target))
            .arg("--")
            .arg(format!("-max_total_time={seconds}"))
            .args(["-timeout=10", "-rss_limit_mb=2048", "-print_final_stats=1"])
            .arg(format!(
                "-artifact_prefix={}/{target}-",
                artifacts.display()
            ))
            // cargo-fuzz builds for the host with ASan; keep cargo's own environment out.
            .env_remove("CARGO_TARGET_DIR")
            .env_remove("RUSTFLAGS");
        let out = run_logged(&mut cmd, &work.join(format!("fuzz-{target}.log")))?;
        let stat = |key: &str| {
            out.lines()
                .find_map(|l| l.strip_prefix(key))
                .map(|v| v.trim().to_string())
                .unwrap_or_else(|| "?".into())
        };
        lines.push(format!(
            "cargo fuzz {target}: {} inputs in {seconds} s ({} per second), {} new corpus \
             entries, no crash ({:.0} s with the build)",
            stat("stat::number_of_executed_units:"),
            stat("stat::average_exec_per_sec:"),
            stat("stat::new_units_added:"),
            started.elapsed().as_secs_f64()
        ));
    }
    Ok(lines)
}

/// Whether the nightly toolchain is there (rustup's proxy reads `+nightly`; a plain cargo
/// does not know it).
fn has_nightly() -> bool {
    Command::new("cargo")
        .args(["+nightly", "--version"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn asan() -> Result<String, String> {
    if !has_nightly() {
        return Ok(
            "asan: skipped (no nightly toolchain: `rustup toolchain install nightly`)".into(),
        );
    }
    let started = Instant::now();
    let host = Command::new("rustc")
        .args(["+nightly", "-vV"])
        .output()
        .map_err(|e| format!("rustc +nightly -vV: {e}"))?;
    let host = String::from_utf8_lossy(&host.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(String::from))
        .ok_or("rustc +nightly -vV gave no host triple")?;
    let mut cmd = Command::new("cargo");
    cmd.current_dir(root())
        .args(["+nightly", "test", "--target", &host, "-p", "hpis"])
        .env("RUSTFLAGS", "-Zsanitizer=address")
        .env("CARGO_TARGET_DIR", work_dir()?.join("asan"))
        .env("ASAN_OPTIONS", "detect_leaks=1");
    let out = run_logged(&mut cmd, &work_dir()?.join("asan.log"))?;
    let passed: u64 = out
        .lines()
        .filter_map(|l| l.strip_prefix("test result: ok. "))
        .filter_map(|l| l.split(' ').next()?.parse::<u64>().ok())
        .sum();
    Ok(format!(
        "asan: the hpis test suite under AddressSanitizer: {passed} tests passed, no report \
         ({:.0} s)",
        started.elapsed().as_secs_f64()
    ))
}

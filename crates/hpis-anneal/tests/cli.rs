//! The `hpis-anneal` command on the oscillator fixture: bit-identical
//! results for 1, 2 and 4 threads, and resume after `kill -9` or Ctrl-C.

// The oscillator fixture, built as the importer's own tests build it.
#[path = "../../fmi2-import/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use common::*;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hpis-anneal"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = work_dir().join("cli").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn study_args(out: &Path, threads: usize, stop_time: &str, budget: &str) -> Vec<String> {
    let fmu = oscillator_fmu();
    [
        "optimize",
        "--fmu",
        fmu.to_str().unwrap(),
        "--param",
        "c=0.1:5",
        "--param",
        "f=0.3:2",
        "--objective",
        "rms:x",
        "--objective",
        "final:rms_x@0.5",
        "--settle",
        "10",
        "--stop",
        stop_time,
        "--budget",
        budget,
        "--seed",
        "5",
        "--threads",
        &threads.to_string(),
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn run_ok(args: &[String]) -> Output {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "hpis-anneal failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn run_json(out: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&out.join("run.json"))).unwrap()
}

#[test]
fn identical_results_for_1_2_and_4_threads() {
    let dirs: Vec<PathBuf> = [1, 2, 4]
        .iter()
        .map(|&t| {
            let d = out_dir(&format!("threads-{t}"));
            let out = run_ok(&study_args(&d, t, "20", "300"));
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(stdout.contains("best f = "));
            assert!(stdout.contains("stopped: "), "{stdout}");
            assert_eq!(run_json(&d)["workers"], t);
            d
        })
        .collect();
    let result = read(&dirs[0].join("result.json"));
    let history = read(&dirs[0].join("convergence.csv"));
    assert!(history.lines().count() > 100);
    assert!(history.starts_with(
        "lookup,evaluations,phase,chain,temperature,candidate_f,current_f,best_f,cached\n"
    ));
    for d in &dirs[1..] {
        assert_eq!(read(&d.join("result.json")), result, "{}", d.display());
        assert_eq!(read(&d.join("convergence.csv")), history, "{}", d.display());
    }
    let json: serde_json::Value = serde_json::from_str(&result).unwrap();
    // The stop rule may end the study before the budget, the same way for
    // any thread count; the budget is a hard cap.
    let evaluations = json["counts"]["evaluations"].as_u64().unwrap();
    assert!(evaluations <= 300, "{evaluations}");
    assert_eq!(
        json["stop"]["run"],
        if evaluations == 300 {
            "budget"
        } else {
            "converged"
        }
    );
    assert!(
        json["stop"]["why"]
            .as_str()
            .unwrap()
            .contains("evaluations")
    );
    assert_eq!(json["settings"]["search"]["seed"], 5);
    for flag in [
        "adaptive",
        "multistart",
        "local_search",
        "memory",
        "parallel",
    ] {
        assert_eq!(json["improvements"][flag], true, "{flag}");
    }
}

fn point_lines(journal: &Path) -> usize {
    read(journal)
        .lines()
        .filter(|l| l.starts_with(r#"{"x""#))
        .count()
}

/// Start a study and stop it with `signal` once its journal holds
/// `after` evaluations.
fn interrupted(args: &[String], journal: &Path, after: usize, signal: i32) -> Output {
    let mut child: Child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        let n = std::fs::read_to_string(journal)
            .map(|t| t.lines().filter(|l| l.starts_with(r#"{"x""#)).count())
            .unwrap_or(0);
        if n >= after {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the study ended ({status}) before it could be interrupted: make it longer");
        }
        assert!(started.elapsed() < Duration::from_secs(30), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: plain kill(2) on our own child.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
    child.wait_with_output().unwrap()
}

/// Simulations of 60 s (a few ms each), so there is time to interrupt.
const LONG: &str = "60";

/// `result.json` and `convergence.csv` of the uninterrupted study (they
/// do not depend on the output folder).
fn reference() -> &'static (String, String) {
    static REFERENCE: OnceLock<(String, String)> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = out_dir("resume-reference");
        run_ok(&study_args(&dir, 2, LONG, "150"));
        (
            read(&dir.join("result.json")),
            read(&dir.join("convergence.csv")),
        )
    })
}

fn check_resume(name: &str, signal: i32) {
    let (expected, history) = reference();
    let json: serde_json::Value = serde_json::from_str(expected).unwrap();
    // Evaluations of the uninterrupted study (the stop rule may end it
    // before its budget of 150).
    let total = json["counts"]["evaluations"].as_u64().unwrap() as usize;
    assert!(total > 60, "{total}");
    let dir = out_dir(name);
    let args = study_args(&dir, 2, LONG, "150");
    let journal = dir.join("journal.jsonl");
    let out = interrupted(&args, &journal, 30, signal);
    assert!(
        !dir.join("result.json").exists(),
        "an interrupted study writes no result"
    );
    let kept = point_lines(&journal);
    assert!(
        (30..total).contains(&kept),
        "{kept} evaluations in the journal"
    );

    run_ok(&args);
    assert_eq!(&read(&dir.join("result.json")), expected);
    assert_eq!(&read(&dir.join("convergence.csv")), history);
    let run = run_json(&dir);
    // Everything the interrupted run journaled was reused, nothing twice.
    assert_eq!(run["from_journal"], kept);
    assert_eq!(run["computed"].as_u64().unwrap() as usize + kept, total);
    assert_eq!(point_lines(&journal), total);

    // A rerun of the finished study evaluates nothing.
    run_ok(&args);
    assert_eq!(&read(&dir.join("result.json")), expected);
    assert_eq!(run_json(&dir)["computed"], 0);
    assert_eq!(run_json(&dir)["from_journal"], total);
    assert_eq!(point_lines(&journal), total);
    if signal == libc::SIGKILL {
        assert_eq!(out.status.code(), None, "killed by the signal");
    }
}

#[test]
fn resumes_exactly_after_kill_9() {
    check_resume("kill-9", libc::SIGKILL);
}

#[test]
fn stops_gracefully_on_ctrl_c_and_resumes_exactly() {
    check_resume("ctrl-c", libc::SIGINT);
}

#[test]
fn ctrl_c_exits_130_with_a_resume_hint() {
    let dir = out_dir("ctrl-c-message");
    let args = study_args(&dir, 2, LONG, "150");
    let out = interrupted(&args, &dir.join("journal.jsonl"), 10, libc::SIGINT);
    assert_eq!(out.status.code(), Some(130));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("interrupted after"), "{stderr}");
    assert!(
        stderr.contains("run the same command again to resume"),
        "{stderr}"
    );
}

#[test]
fn simulate_prints_final_values() {
    let fmu = oscillator_fmu();
    let out = bin()
        .args(["simulate", "--fmu", fmu.to_str().unwrap(), "--set", "c=0.8"])
        .args([
            "--set",
            "forcing=cosine",
            "--stop",
            "5",
            "--output",
            "n_steps",
        ])
        .args(["--output", "rms_x", "--output", "forcing"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines[0], "n_steps = 5000");
    assert!(lines[1].starts_with("rms_x = 0."), "{stdout}");
    assert_eq!(lines[2], "forcing = 3");
}

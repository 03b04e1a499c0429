//! Measuring phases: wait for a quiet machine, run a command, note what other processes used.

use loadmeter::{Sample, others};
use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Seconds the whole harness may spend waiting for a quiet machine (it should stay within
/// about ten minutes).
pub const WAIT_BUDGET: f64 = 100.0;
/// Other processes' load [cores] below which the machine counts as quiet.
pub const QUIET: f64 = 0.3;

static WAITED_MS: AtomicU64 = AtomicU64::new(0);

/// One measured command, as the report lists it.
pub struct Phase {
    pub name: String,
    pub command: String,
    pub wall: f64,
    pub others_before: f64,
    pub others_during: f64,
}

/// Waits (within the budget) until other processes use less than `QUIET` cores; returns their
/// load when measuring starts.
fn wait_quiet(label: &str) -> f64 {
    loop {
        let a = Sample::now();
        std::thread::sleep(Duration::from_millis(1500));
        let load = others(&a, &Sample::now());
        let waited = WAITED_MS.load(Ordering::Relaxed) as f64 / 1e3;
        if load < QUIET || waited >= WAIT_BUDGET {
            if load >= QUIET {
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

/// A command as the report shows it: paths under `root` relative to it.
pub fn shown(cmd: &Command, root: &Path) -> String {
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
pub fn measure(
    phases: &mut Vec<Phase>,
    root: &Path,
    name: &str,
    cmd: &mut Command,
    capture: bool,
) -> Result<String, String> {
    let before = wait_quiet(name);
    let command = shown(cmd, root);
    eprintln!("+ {command}");
    let a = Sample::now();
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
    let b = Sample::now();
    phases.push(Phase {
        name: name.into(),
        command,
        wall: (b.at - a.at).as_secs_f64(),
        others_before: before,
        others_during: others(&a, &b),
    });
    Ok(out)
}

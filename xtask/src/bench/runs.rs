//! The native and .fmu runs (`hpis-bench`) and the Python ones (`bench_python.py`), read back
//! into `Results`.

use super::build::Builds;
use super::kernel::Kernel;
use super::phase::{Phase, measure};
use super::results::{Results, runs_of};
use super::{SCIPY_T, THREADS_T};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn read(p: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// Runs `hpis-bench` (the native model and the .fmu through the importer) and, with a Python
/// `py`, `bench_python.py` (fmpy and SciPy), for `t` simulated seconds.
#[allow(clippy::too_many_arguments)]
pub fn run(
    phases: &mut Vec<Phase>,
    root: &Path,
    out_dir: &Path,
    built: &Builds,
    py: Option<&Path>,
    t: f64,
    quick: bool,
    kernel: Option<Kernel>,
) -> Result<Results, String> {
    let t_arg = format!("{t}");
    let rust_json = out_dir.join("rust.json");
    let mut cmd = Command::new(&built.exe);
    cmd.args(["run", "--fmu"])
        .arg(&built.fmu)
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
    if quick {
        cmd.arg("--quick");
    }
    measure(
        phases,
        root,
        "native model and .fmu via the importer",
        &mut cmd,
        false,
    )?;
    let py_json = out_dir.join("python.json");
    if let Some(py) = py {
        let mut cmd = Command::new(py);
        cmd.arg(root.join("fmu-tests/bench/bench_python.py"))
            .arg("--fmu")
            .arg(&built.fmu)
            .arg("--out")
            .arg(&py_json)
            .args(["--t", &t_arg, "--scipy-t", &format!("{SCIPY_T}")]);
        if quick {
            cmd.arg("--quick");
        }
        measure(phases, root, "fmpy and SciPy", &mut cmd, false)?;
    }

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
    Ok(Results {
        rust: runs_of(&rust),
        python: runs_of(&pydoc),
        threads: rust["threads"].as_array().cloned().unwrap_or_default(),
        kernel,
        py_versions,
        t,
        default_dt: rust["default_dt"].as_f64().unwrap_or(0.005),
        headline_reps: rust["headline_reps"].as_u64(),
    })
}

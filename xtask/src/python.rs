//! The Python virtual environment of the FMU tests, created under `target/` from
//! `fmu-tests/requirements.txt` (pinned), and recreated when that file changes.

use crate::{root, run};
use std::path::PathBuf;
use std::process::Command;

pub fn venv() -> Result<PathBuf, String> {
    let dir = root().join("target").join("venv");
    let python = dir.join("bin").join("python");
    let req = root().join("fmu-tests").join("requirements.txt");
    let wanted = std::fs::read_to_string(&req).map_err(|e| format!("{}: {e}", req.display()))?;
    let stamp = dir.join("requirements.installed");
    if python.exists() && std::fs::read_to_string(&stamp).ok().as_deref() == Some(wanted.as_str()) {
        return Ok(python);
    }
    let base = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    run(Command::new(&base).args(["-m", "venv"]).arg(&dir))?;
    run(Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-r",
        ])
        .arg(&req))?;
    std::fs::write(&stamp, wanted).map_err(|e| e.to_string())?;
    Ok(python)
}

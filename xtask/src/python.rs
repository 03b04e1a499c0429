//! Python virtual environments under `target/`, each created from a pinned requirements file
//! and recreated when that file changes: the FMU tests' (`fmu-tests/requirements.txt`) and
//! the build tools' (`xtask/build-tools.txt`: zig and cargo-zigbuild).

use crate::{root, run};
use std::path::PathBuf;
use std::process::Command;

/// The FMU tests' environment; returns its `python`.
pub fn venv() -> Result<PathBuf, String> {
    venv_from("venv", &root().join("fmu-tests").join("requirements.txt"))
}

/// The build tools' environment; returns its `bin/` folder.
pub fn build_tools() -> Result<PathBuf, String> {
    let python = venv_from("build-tools", &root().join("xtask").join("build-tools.txt"))?;
    Ok(python
        .parent()
        .expect("bin/python has a parent")
        .to_path_buf())
}

fn venv_from(name: &str, req: &std::path::Path) -> Result<PathBuf, String> {
    let dir = root().join("target").join(name);
    let python = dir.join("bin").join("python");
    let wanted = std::fs::read_to_string(req).map_err(|e| format!("{}: {e}", req.display()))?;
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
        .arg(req))?;
    std::fs::write(&stamp, wanted).map_err(|e| e.to_string())?;
    Ok(python)
}

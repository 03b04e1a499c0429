//! The programs `fmu-tests/test_platforms.py` runs the `.fmu`'s binaries with, built into
//! `target/platform-tests/`: the portable C master for linux64 (gcc) and win64 (mingw-w64),
//! `hpis-anneal` for both, and, beside the Windows programs, the `bcryptprimitives.dll` shim
//! that Wine 8 lacks (fmu-tests/harness/bcryptprimitives_shim.c).

use crate::{root, run, toolchain};
use std::path::PathBuf;
use std::process::Command;

/// Builds the programs and returns their folder.
pub fn build() -> Result<PathBuf, String> {
    for tool in [&toolchain::MINGW, &toolchain::WINE, &toolchain::OBJDUMP] {
        toolchain::ensure(tool)?;
    }
    toolchain::ensure_rust_target(toolchain::WIN64)?;
    let dir = root().join("target").join("platform-tests");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let harness = root().join("fmu-tests").join("harness");
    let warnings = ["-std=c11", "-O1", "-Wall", "-Wextra", "-Werror"];
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    run(Command::new(cc)
        .args(warnings)
        .arg("-o")
        .arg(dir.join("master"))
        .arg(harness.join("master.c"))
        .args(["-ldl", "-lm"]))?;
    run(Command::new(toolchain::MINGW.program)
        .args(warnings)
        .args(["-static", "-o"])
        .arg(dir.join("master.exe"))
        .arg(harness.join("master.c")))?;
    run(Command::new(toolchain::MINGW.program)
        .args(warnings)
        .args(["-shared", "-o"])
        .arg(dir.join("bcryptprimitives.dll"))
        .arg(harness.join("bcryptprimitives_shim.c"))
        .arg("-ladvapi32"))?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    for (target, exe) in [
        (None, "hpis-anneal"),
        (Some(toolchain::WIN64), "hpis-anneal.exe"),
    ] {
        let mut cmd = Command::new(&cargo);
        cmd.current_dir(root())
            .args(["build", "--release", "--package", "hpis-anneal"]);
        let mut built = root().join("target");
        if let Some(t) = target {
            cmd.args(["--target", t]);
            built.push(t);
        }
        run(&mut cmd)?;
        let from = built.join("release").join(exe);
        std::fs::copy(&from, dir.join(exe)).map_err(|e| format!("{}: {e}", from.display()))?;
    }
    Ok(dir)
}

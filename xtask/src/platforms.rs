//! The programs `fmu-tests/test_platforms.py` runs the `.fmu`'s binaries with, built into
//! `target/platform-tests/`: the portable C master for linux64 (gcc, and zig against glibc
//! 2.17 for older systems) and win64 (mingw-w64), `hpis-anneal` for both, the
//! `bcryptprimitives.dll` shim that Wine 8 lacks (fmu-tests/harness/bcryptprimitives_shim.c),
//! a Debian 11 tree (glibc 2.31) to run the linux64 binary in, and, to show that this test can
//! fail, `hpis-native.so`: the library as a plain `cargo build --release` links it here.

use crate::{root, run, toolchain};
use std::path::PathBuf;
use std::process::Command;

/// Builds the programs and returns their folder.
pub fn build() -> Result<PathBuf, String> {
    toolchain::ensure(&[
        &toolchain::MINGW,
        &toolchain::WINE,
        &toolchain::OBJDUMP,
        &toolchain::DEBOOTSTRAP,
    ])?;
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
    let tools = crate::python::build_tools()?;
    run(Command::new(tools.join("python"))
        .args(["-m", "ziglang", "cc", "-target"])
        .arg(format!("x86_64-linux-gnu.{}", crate::fmu::GLIBC_FLOOR))
        .args(warnings)
        .arg("-o")
        .arg(dir.join("master-glibc-floor"))
        .arg(harness.join("master.c"))
        .args(["-ldl", "-lm"]))?;
    debian(&dir.join(DEBIAN_SUITE))?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(Command::new(&cargo).current_dir(root()).args([
        "build",
        "--release",
        "--package",
        "hpis",
        "--lib",
    ]))?;
    let native = root().join("target/release/libhpis.so");
    std::fs::copy(&native, dir.join("hpis-native.so"))
        .map_err(|e| format!("{}: {e}", native.display()))?;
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

/// Debian 11 "bullseye", glibc 2.31: older than the glibc this machine builds against, and one
/// of the systems a binary linked here by default does not load on.
const DEBIAN_SUITE: &str = "bullseye";

/// A minimal Debian tree at `dir` (debootstrap, once: about 100 MB, 1.5 min).
fn debian(dir: &std::path::Path) -> Result<(), String> {
    let done = dir.join(".hpis-debootstrap-complete");
    if done.exists() {
        return Ok(());
    }
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    // Twice: a download from the Debian mirror can fail once for reasons of its own.
    let mut last = Ok(());
    for _ in 0..2 {
        last = run(Command::new(toolchain::DEBOOTSTRAP.program)
            .args(["--variant=minbase", DEBIAN_SUITE])
            .arg(dir)
            .arg("http://deb.debian.org/debian"));
        if last.is_ok() {
            break;
        }
        // What a failed run left (if anything) is not a tree to keep.
        let _ = std::fs::remove_dir_all(dir);
    }
    last?;
    std::fs::write(&done, "").map_err(|e| format!("{}: {e}", done.display()))
}

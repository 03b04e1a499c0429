//! The cross toolchains the `.fmu` is built and tested with, installed when missing: rustup
//! targets, and Debian packages (as root, with apt-get). Where that cannot be done, one line
//! says what to install.

use crate::run;
use std::process::{Command, Stdio};

/// The Windows target of `binaries/win64`.
pub const WIN64: &str = "x86_64-pc-windows-gnu";

/// A program and the Debian packages that provide it.
pub struct Tool {
    pub program: &'static str,
    pub packages: &'static [&'static str],
    pub purpose: &'static str,
}

/// The mingw-w64 C compiler and linker of the win64 binaries.
pub const MINGW: Tool = Tool {
    program: "x86_64-w64-mingw32-gcc",
    packages: &["gcc-mingw-w64-x86-64"],
    purpose: "links binaries/win64/hpis.dll",
};

/// Wine, which runs the win64 tests.
pub const WINE: Tool = Tool {
    program: "wine",
    packages: &["wine", "wine64"],
    purpose: "runs the win64 binary in the tests",
};

/// debootstrap, which makes the Debian 11 tree the linux64 binary is run in.
pub const DEBOOTSTRAP: Tool = Tool {
    program: "debootstrap",
    packages: &["debootstrap"],
    purpose: "makes the Debian 11 (glibc 2.31) tree the tests load the linux64 binary in",
};

/// binutils' objdump, which the tests read symbol versions and imports with.
pub const OBJDUMP: Tool = Tool {
    program: "objdump",
    packages: &["binutils"],
    purpose: "checks the binaries' imports in the tests",
};

fn found(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok()
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Makes sure every tool's program runs, installing the packages of the missing ones with
/// one apt-get call.
pub fn ensure(tools: &[&Tool]) -> Result<(), String> {
    let missing: Vec<&Tool> = tools
        .iter()
        .copied()
        .filter(|t| !found(t.program))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let what = missing
        .iter()
        .map(|t| format!("{} ({})", t.program, t.purpose))
        .collect::<Vec<_>>()
        .join(", ");
    let packages: Vec<&str> = missing
        .iter()
        .flat_map(|t| t.packages.iter().copied())
        .collect();
    let wanted = packages.join(" ");
    if !(found("apt-get") && is_root()) {
        return Err(format!(
            "missing: {what}; install Debian's {wanted} (apt-get install {wanted})"
        ));
    }
    eprintln!("xtask: missing: {what}; installing {wanted}");
    let apt = |args: &[&str]| {
        let mut cmd = Command::new("apt-get");
        cmd.env("DEBIAN_FRONTEND", "noninteractive").args(args);
        cmd
    };
    run(&mut apt(&["update", "-qq"]))?;
    let mut install = apt(&["install", "-y", "-qq", "--no-install-recommends"]);
    run(install.args(&packages))?;
    match missing.iter().find(|t| !found(t.program)) {
        None => Ok(()),
        Some(t) => Err(format!(
            "{} still does not run after installing {wanted}",
            t.program
        )),
    }
}

/// Makes sure rustup has the standard library of `triple`.
pub fn ensure_rust_target(triple: &str) -> Result<(), String> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| {
            format!("cannot run rustup ({e}): add the target {triple} to your Rust toolchain")
        })?;
    if String::from_utf8_lossy(&out.stdout)
        .lines()
        .any(|l| l.trim() == triple)
    {
        return Ok(());
    }
    run(Command::new("rustup").args(["target", "add", triple]))
}

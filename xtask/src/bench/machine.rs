//! The machine and the sources measured, for the report's first table.

use std::path::Path;
use std::process::Command;

/// The first line of a command's output, or "(not found)".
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

/// CPU, cores, memory, tool versions and the git revision, as (name, value) rows.
pub fn machine(root: &Path) -> Vec<(String, String)> {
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
                    " with uncommitted changes (the work tree as measured)"
                } else {
                    ""
                }
            ),
        ),
    ]
}

/// The table row saying whether both measured builds came from the same sources.
pub fn builds_row(same_source: bool) -> (String, String) {
    (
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
    )
}

//! The builds, before anything is measured: the .fmu and the native benchmark binary, from the
//! same sources.

use crate::fmu;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// What the builds produced.
pub struct Builds {
    /// The copy of the .fmu that is measured.
    pub fmu: PathBuf,
    /// The `hpis-bench` binary.
    pub exe: PathBuf,
    /// The model's sources did not change across both builds.
    pub same_source: bool,
    /// The build commands, as the report lists them.
    pub commands: Vec<String>,
}

/// Builds the .fmu (copied to `out_dir`) and the native benchmark. Others may be editing `src/`
/// meanwhile: if the sources moved, both are built again (once).
pub fn build(root: &Path, out_dir: &Path) -> Result<Builds, String> {
    let fmu_path = out_dir.join("hpis.fmu");
    let mut attempt = 0;
    let (exe, same_source) = loop {
        let before = source_fingerprint(root);
        let built = fmu::build()?;
        std::fs::copy(&built, &fmu_path).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
        let exe = build_bench_binary(root)?;
        let same = source_fingerprint(root) == before;
        attempt += 1;
        if same || attempt == 2 {
            break (exe, same);
        }
        eprintln!("bench: the model's sources changed during the builds; building both again");
    };
    if !same_source {
        eprintln!(
            "bench: the model's sources changed while the .fmu and the native binary were built: \
             the two may differ (see BENCHMARKS.md)"
        );
    }
    Ok(Builds {
        fmu: fmu_path,
        exe,
        same_source,
        commands: vec![
            "cargo xtask fmu   # cargo build --release --package hpis --lib, bundled as \
             target/fmu/hpis.fmu; measured as a copy, target/bench/hpis.fmu"
                .to_string(),
            "cargo build --release --package hpis-bench".to_string(),
        ],
    })
}

/// Builds the Rust benchmark binary (release) and returns its path.
fn build_bench_binary(root: &Path) -> Result<PathBuf, String> {
    let mut cmd = Command::new(cargo());
    cmd.current_dir(root)
        .args([
            "build",
            "--release",
            "--package",
            "hpis-bench",
            "--message-format=json-render-diagnostics",
        ])
        .stdout(Stdio::piped());
    eprintln!("+ {cmd:?}");
    let out = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !out.status.success() {
        return Err("cargo build of hpis-bench failed".into());
    }
    let mut exe = None;
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<Value>(line) else {
            continue;
        };
        if msg["reason"] == "compiler-artifact"
            && msg["target"]["name"] == "hpis-bench"
            && let Some(e) = msg["executable"].as_str()
        {
            exe = Some(PathBuf::from(e));
        }
    }
    exe.ok_or_else(|| "cargo reported no hpis-bench executable".into())
}

/// A fingerprint (FNV-1a) of the model's sources: `src/`, `build.rs`, `modelDescription/`.
/// Taken before the .fmu's build and after the native build: if it changed, the two measured
/// builds may come from different sources (others edit `src/` while the bench runs).
fn source_fingerprint(root: &Path) -> u64 {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(&root.join("src"), &mut files);
    walk(&root.join("modelDescription"), &mut files);
    files.push(root.join("build.rs"));
    files.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for f in files {
        let bytes = std::fs::read(&f).unwrap_or_default();
        for b in f.to_string_lossy().bytes().chain(bytes) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

//! Builds the C fixture FMU (fmu-tests/fixtures/oscillator) for the tests:
//! gcc compiles `oscillator.c` into a shared library and the zip crate packs
//! it with `modelDescription.xml` into an `.fmu`. Everything goes under
//! `CARGO_TARGET_TMPDIR/fixtures/<test crate>/`, rebuilt once per test process.
//! hpis-anneal's command-line tests include this file too (`#[path]`).
#![allow(dead_code)]

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

use zip::write::SimpleFileOptions;

/// The fixture's source folder.
pub fn fixture_src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fmu-tests/fixtures/oscillator")
}

/// A scratch folder for this test binary.
pub fn work_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fixtures")
        .join(env!("CARGO_CRATE_NAME"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The fixture's modelDescription.xml.
pub fn oscillator_xml() -> String {
    std::fs::read_to_string(fixture_src().join("modelDescription.xml")).unwrap()
}

/// Compile oscillator.c with extra flags (e.g. `-DOMIT_DOSTEP`) into
/// `<work>/<tag>/oscillator.so`.
fn compile(tag: &str, flags: &[&str]) -> PathBuf {
    let dir = work_dir().join(tag);
    std::fs::create_dir_all(&dir).unwrap();
    let so = dir.join("oscillator.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "gcc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-fPIC", "-shared"])
        .arg("-fvisibility=hidden")
        .args(flags)
        .arg("-o")
        .arg(&so)
        .arg(fixture_src().join("oscillator.c"))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cc}: {e}"));
    assert!(
        out.status.success(),
        "{cc} failed on oscillator.c:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    if !out.stderr.is_empty() {
        eprintln!(
            "{cc} warnings for oscillator.c:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    so
}

/// One compiled library per flag set, per process.
fn cached_so(tag: &'static str, flags: &'static [&'static str]) -> PathBuf {
    static CACHE: OnceLock<Mutex<HashMap<&'static str, PathBuf>>> = OnceLock::new();
    let mut map = CACHE.get_or_init(Default::default).lock().unwrap();
    map.entry(tag)
        .or_insert_with(|| compile(tag, flags))
        .clone()
}

/// The normal fixture library.
pub fn oscillator_so() -> PathBuf {
    cached_so("so-normal", &[])
}

/// The fixture library without fmi2DoStep.
pub fn oscillator_so_without_dostep() -> PathBuf {
    cached_so("so-omit-dostep", &["-DOMIT_DOSTEP"])
}

/// Write a zip with these (name, bytes) entries.
pub fn write_zip(path: &Path, entries: &[(&str, &[u8])]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o755);
    for (name, bytes) in entries {
        zip.start_file(*name, opts).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

/// Pack `xml` and (if given) `so` as `binaries/linux64/oscillator.so` into
/// `<work>/<name>.fmu`.
pub fn make_fmu(name: &str, xml: &str, so: Option<&Path>) -> PathBuf {
    let path = work_dir().join(format!("{name}.fmu"));
    let so_bytes = so.map(|p| std::fs::read(p).unwrap());
    let mut entries: Vec<(&str, &[u8])> = vec![("modelDescription.xml", xml.as_bytes())];
    if let Some(b) = &so_bytes {
        entries.push(("binaries/linux64/oscillator.so", b));
    }
    write_zip(&path, &entries);
    path
}

/// The standard fixture FMU, built once per process.
pub fn oscillator_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| make_fmu("oscillator", &oscillator_xml(), Some(&oscillator_so())))
        .clone()
}

/// Defaults of the fixture (modelDescription.xml start values).
pub const M: f64 = 1.0;
pub const K: f64 = 39.478_417_604_357_43;
pub const C: f64 = 0.4;
pub const A: f64 = 1.0;
pub const F: f64 = 0.8;

/// Analytic steady-state amplitude of x for forcing A sin(2 pi f t).
pub fn steady_amplitude(m: f64, k: f64, c: f64, a: f64, f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f;
    a / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt()
}

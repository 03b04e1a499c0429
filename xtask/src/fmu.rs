//! Building and bundling the `.fmu`.

use crate::{root, toolchain};
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// What one `cargo build` produced: the shared library and the build script's output folder
/// (for `hpis`: the generated modelDescription.xml and documentation).
struct Built {
    library: PathBuf,
    out_dir: Option<PathBuf>,
}

impl Built {
    fn generated(&self, name: &str) -> Result<PathBuf, String> {
        let dir = self
            .out_dir
            .as_ref()
            .ok_or("cargo reported no build-script output for the package")?;
        Ok(dir.join(name))
    }
}

/// The builds of an FMU's cdylib (`hpis`, and the test FMUs `bump-road` and `rastrigin-fmu`).
#[derive(Clone, Copy)]
enum Build {
    /// A debug build for this machine, for the generated tables only.
    Host,
    /// `binaries/linux64`: linked by zig against glibc 2.17 (manylinux2014), so that it loads
    /// on RHEL 8, Debian 11, Ubuntu 20.04 and later, not only where it was built.
    Linux64,
    /// `binaries/win64`: mingw-w64, with its runtime linked in.
    Win64,
}

/// The glibc the linux64 binary is linked against (cargo-zigbuild's target suffix).
pub const GLIBC_FLOOR: &str = "2.17";

/// Builds the cdylib of `package` (whose library target is `package` with `_` for `-`).
fn cargo_build(build: Build, package: &str) -> Result<Built, String> {
    let lib_name = package.replace('-', "_");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = match build {
        Build::Host => Command::new(&cargo),
        Build::Linux64 => {
            let tools = crate::python::build_tools()?;
            let path = std::env::var_os("PATH").unwrap_or_default();
            let mut dirs = vec![tools.clone()];
            dirs.extend(std::env::split_paths(&path));
            let mut cmd = Command::new(tools.join("cargo-zigbuild"));
            cmd.env(
                "PATH",
                std::env::join_paths(dirs).map_err(|e| e.to_string())?,
            )
            .env("CARGO", &cargo)
            .arg("zigbuild")
            .args([
                "--target",
                &format!("x86_64-unknown-linux-gnu.{GLIBC_FLOOR}"),
            ]);
            cmd
        }
        Build::Win64 => {
            toolchain::ensure(&[&toolchain::MINGW])?;
            toolchain::ensure_rust_target(toolchain::WIN64)?;
            let mut cmd = Command::new(&cargo);
            cmd.args(["build", "--target", toolchain::WIN64]);
            cmd
        }
    };
    if let Build::Host = build {
        cmd.arg("build");
    } else {
        cmd.args(["--profile", "fmu-release"]);
    }
    cmd.current_dir(root())
        .args([
            "--package",
            package,
            "--lib",
            "--message-format=json-render-diagnostics",
        ])
        .stdout(Stdio::piped());
    eprintln!("+ {cmd:?}");
    let out = cmd.output().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !out.status.success() {
        return Err("cargo build of the FMU failed".into());
    }
    let suffix = if let Build::Win64 = build {
        ".dll"
    } else {
        ".so"
    };
    let (mut library, mut out_dir) = (None, None);
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        let is_package = msg["target"]["name"] == lib_name.as_str();
        match msg["reason"].as_str() {
            Some("compiler-artifact") if is_package => {
                for f in msg["filenames"].as_array().into_iter().flatten() {
                    if let Some(f) = f.as_str().filter(|f| f.ends_with(suffix)) {
                        library = Some(PathBuf::from(f));
                    }
                }
            }
            Some("build-script-executed")
                if msg["package_id"].as_str().is_some_and(|id| {
                    // `path+file:///…/hpis#0.1.0`, or `…/dir#hpis@0.1.0` in a folder named otherwise
                    id.contains(&format!("{package}#")) || id.contains(&format!("{package}@"))
                }) =>
            {
                out_dir = msg["out_dir"].as_str().map(PathBuf::from);
            }
            _ => {}
        }
    }
    Ok(Built {
        library: library.ok_or(format!("cargo reported no {lib_name}{suffix}"))?,
        out_dir,
    })
}

fn read(path: &std::path::Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Builds `target/fmu/hpis.fmu` (linux64 and win64 binaries) and returns its path.
pub fn build() -> Result<PathBuf, String> {
    let linux = cargo_build(Build::Linux64, "hpis")?;
    let windows = cargo_build(Build::Win64, "hpis")?;
    let xml = read(&linux.generated("modelDescription.xml")?)?;
    if read(&windows.generated("modelDescription.xml")?)? != xml {
        return Err("the linux64 and win64 builds generated different modelDescription.xml".into());
    }
    let dir = root().join("target").join("fmu");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let icon = dir.join("model.png");
    crate::sketch::png(&icon)?;
    if let Some(problem) = crate::font::font_problem() {
        eprintln!("xtask: model.png: {problem}");
    }
    let path = dir.join("hpis.fmu");
    let tmp = dir.join("hpis.fmu.part");
    let entries: [(&str, Vec<u8>, u32); 5] = [
        ("modelDescription.xml", xml.clone(), 0o644),
        ("model.png", read(&icon)?, 0o644),
        ("binaries/linux64/hpis.so", read(&linux.library)?, 0o755),
        ("binaries/win64/hpis.dll", read(&windows.library)?, 0o755),
        (
            "documentation/index.html",
            read(&linux.generated("index.html")?)?,
            0o644,
        ),
    ];
    write_zip(&tmp, &entries)?;
    std::fs::rename(&tmp, &path).map_err(|e| format!("{}: {e}", path.display()))?;
    // Also unpacked beside it, for readers and for tools that want the XML.
    std::fs::write(dir.join("modelDescription.xml"), xml).map_err(|e| e.to_string())?;
    Ok(path)
}

/// Writes a zip archive of `(name, bytes, unix mode)` entries.
fn write_zip(path: &std::path::Path, entries: &[(&str, Vec<u8>, u32)]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, data, mode) in entries {
        zip.start_file(*name, opts.unix_permissions(*mode))
            .map_err(|e| e.to_string())?;
        zip.write_all(data).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// Builds `target/fmu/bump_road.fmu` (linux64): the road-bump FMU of the co-simulation tests
/// (crates/bump-road), and returns its path.
pub fn build_bump_road() -> Result<PathBuf, String> {
    build_test_fmu("bump-road", "bump_road")
}

/// Builds `target/fmu/rastrigin.fmu` (linux64): the multimodal test problem of the optimiser
/// (crates/rastrigin-fmu, fmu-tests/bench/multimodal.py), and returns its path.
pub fn build_rastrigin() -> Result<PathBuf, String> {
    build_test_fmu("rastrigin-fmu", "rastrigin")
}

/// Packs a test FMU crate's linux64 library with the modelDescription.xml beside its manifest
/// into `target/fmu/<model identifier>.fmu`.
fn build_test_fmu(package: &str, identifier: &str) -> Result<PathBuf, String> {
    let built = cargo_build(Build::Linux64, package)?;
    let crate_dir = root().join("crates").join(package);
    let dir = root().join("target").join("fmu");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join(format!("{identifier}.fmu"));
    let library = format!("binaries/linux64/{identifier}.so");
    let entries = [
        (
            "modelDescription.xml",
            read(&crate_dir.join("modelDescription.xml"))?,
            0o644,
        ),
        (library.as_str(), read(&built.library)?, 0o755),
    ];
    write_zip(&path, &entries)?;
    Ok(path)
}

const BEGIN: &str = "<!-- BEGIN VARIABLES (generated by `cargo xtask readme` from modelDescription/variables.toml) -->";
const END: &str = "<!-- END VARIABLES -->";

/// Puts the generated variable table into README.md between its markers, or (`check`) fails
/// if the README is out of step with the table.
pub fn readme(check: bool) -> Result<(), String> {
    let built = cargo_build(Build::Host, "hpis")?;
    let table =
        std::fs::read_to_string(built.generated("variables.md")?).map_err(|e| e.to_string())?;
    let path = root().join("README.md");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (Some(b), Some(e)) = (text.find(BEGIN), text.find(END)) else {
        return Err(format!("README.md lacks the markers {BEGIN} ... {END}"));
    };
    let new = format!("{}{BEGIN}\n\n{table}{}", &text[..b], &text[e..]);
    if new == text {
        return Ok(());
    }
    if check {
        return Err("README.md's variable table is out of step with modelDescription/variables.toml: run `cargo xtask readme`".into());
    }
    std::fs::write(&path, new).map_err(|e| e.to_string())?;
    eprintln!("README.md: variable table updated");
    Ok(())
}

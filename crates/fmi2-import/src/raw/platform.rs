//! Where an FMU keeps the shared library for the platform this importer runs on
//! (FMI 2.0, section 2.3: `binaries/<platform>/<modelIdentifier>.<suffix>`).
//!
//! One `cfg` entry per platform: a new one (the standard's `darwin64` with `.dylib`) is a
//! new entry here plus its loader in `library.rs`.

use std::path::PathBuf;

#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
const PLATFORM_AND_SUFFIX: (&str, &str) = ("linux64", "so");

#[cfg(all(windows, target_pointer_width = "64"))]
const PLATFORM_AND_SUFFIX: (&str, &str) = ("win64", "dll");

#[cfg(not(any(
    all(target_os = "linux", target_pointer_width = "64"),
    all(windows, target_pointer_width = "64")
)))]
compile_error!(
    "fmi2-import knows the FMI 2.0 binary folders linux64 and win64 only (see raw/platform.rs)"
);

/// The FMI 2.0 platform folder under `binaries/` for this build, e.g. `linux64`.
pub const PLATFORM: &str = PLATFORM_AND_SUFFIX.0;

/// The shared library of `model_identifier` inside an unpacked FMU, relative to its root:
/// `binaries/linux64/<model_identifier>.so` on linux64, `binaries/win64/<model_identifier>.dll` on win64.
pub fn binary_path(model_identifier: &str) -> PathBuf {
    let (platform, suffix) = PLATFORM_AND_SUFFIX;
    [
        "binaries",
        platform,
        &format!("{model_identifier}.{suffix}"),
    ]
    .iter()
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    #[test]
    fn linux64_library_path() {
        assert_eq!(
            binary_path("osc"),
            std::path::Path::new("binaries/linux64/osc.so")
        );
        assert_eq!(PLATFORM, "linux64");
    }

    #[cfg(all(windows, target_pointer_width = "64"))]
    #[test]
    fn win64_library_path() {
        assert_eq!(
            binary_path("osc"),
            std::path::Path::new("binaries/win64/osc.dll")
        );
        assert_eq!(PLATFORM, "win64");
    }
}

//! Unpacking an `.fmu` (a zip archive) into a temporary directory.

use std::fs::File;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use tempfile::TempDir;

use crate::error::{Error, Result};
use crate::raw::binary_path;

/// An unpacked FMU; the directory is removed when this is dropped.
pub(crate) struct Unpacked {
    pub(crate) dir: TempDir,
}

impl Unpacked {
    pub(crate) fn root(&self) -> &Path {
        self.dir.path()
    }

    pub(crate) fn model_description(&self) -> PathBuf {
        self.root().join("modelDescription.xml")
    }

    /// The shared library for this platform, e.g. `binaries/linux64/<model_identifier>.so`.
    pub(crate) fn binary(&self, model_identifier: &str) -> PathBuf {
        self.root().join(binary_path(model_identifier))
    }

    /// The platform folders under `binaries/` (for error messages).
    pub(crate) fn platforms(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(self.root().join("binaries"))
            .map(|rd| {
                rd.filter_map(|e| e.ok())
                    .filter(|e| e.path().is_dir())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    }

    pub(crate) fn resources_dir(&self) -> PathBuf {
        self.root().join("resources")
    }
}

/// Unzip `path`. Refuses a file that is missing, is not a zip, or has no
/// `modelDescription.xml` at its root. Entries that would escape the target
/// directory are rejected by the zip crate.
pub(crate) fn unpack(path: &Path) -> Result<Unpacked> {
    let file = File::open(path).map_err(|e| match e.kind() {
        ErrorKind::NotFound => Error::FileNotFound {
            path: path.to_path_buf(),
        },
        _ => Error::Io {
            path: path.to_path_buf(),
            source: e,
        },
    })?;
    if path.is_dir() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                ErrorKind::InvalidInput,
                "is a directory, not an .fmu file",
            ),
        });
    }
    let mut zip = zip::ZipArchive::new(file).map_err(|e| Error::NotZip {
        path: path.to_path_buf(),
        source: e,
    })?;
    if zip.index_for_name("modelDescription.xml").is_none() {
        return Err(Error::NoModelDescription {
            path: path.to_path_buf(),
        });
    }
    let dir = tempfile::Builder::new()
        .prefix("fmi2-import-")
        .tempdir()
        .map_err(|e| Error::Io {
            path: std::env::temp_dir(),
            source: e,
        })?;
    zip.extract(dir.path()).map_err(|e| Error::Unzip {
        path: path.to_path_buf(),
        source: e,
    })?;
    Ok(Unpacked { dir })
}

/// A `file://` URI for a local absolute path (RFC 3986 percent-encoding of
/// everything but unreserved characters and `/`). A Windows path `C:\\a\\b` becomes
/// `file:///C:/a/b` (RFC 8089, appendix E.2).
pub(crate) fn file_uri(path: &Path) -> String {
    uri_of(path.as_os_str().as_encoded_bytes(), cfg!(windows))
}

fn uri_of(path: &[u8], windows: bool) -> String {
    let mut s = String::from("file://");
    let mut rest = path;
    if windows {
        rest = rest.strip_prefix(br"\\?\").unwrap_or(rest);
        if let [drive, b':', tail @ ..] = rest
            && drive.is_ascii_alphabetic()
        {
            s.push('/');
            s.push(*drive as char);
            s.push(':');
            rest = tail;
        }
    }
    for &b in rest {
        if windows && b == b'\\' {
            s.push('/');
        } else if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uri_escapes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/resources")),
            "file:///tmp/a%20b/resources"
        );
    }

    #[test]
    fn windows_paths() {
        assert_eq!(
            uri_of(br"C:\Users\a b\resources", true),
            "file:///C:/Users/a%20b/resources"
        );
        assert_eq!(uri_of(br"\\?\Z:\tmp\x", true), "file:///Z:/tmp/x");
    }
}

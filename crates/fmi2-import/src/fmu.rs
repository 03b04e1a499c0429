//! [`Fmu`]: an opened `.fmu` (unpacked, described, library loaded).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::archive::{self, Unpacked};
use crate::error::{Error, Result};
use crate::instance::Instance;
use crate::model::{ModelDescription, ScalarVariable};
use crate::raw::Library;
use crate::suggest::suggest;
use crate::xml::parse_model_description;

/// An opened FMI 2.0 Co-Simulation FMU. Share it between threads with
/// `Arc<Fmu>`; create one [`Instance`] per thread.
pub struct Fmu {
    // Field order matters for drop: the library is closed before the
    // unpacked directory is removed.
    library: Library,
    md: ModelDescription,
    by_name: HashMap<String, usize>,
    unpacked: Unpacked,
    source: PathBuf,
    fatal: AtomicBool,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("source", &self.source)
            .field("model_name", &self.md.model_name)
            .field("guid", &self.md.guid)
            .field("unpacked", &self.unpacked.root())
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Open an `.fmu`: unzip it into a temporary directory (removed when the
    /// `Fmu` is dropped), parse `modelDescription.xml`, check it is FMI 2.0
    /// with `<CoSimulation>`, load this platform's `binaries/linux64/<modelIdentifier>.so`
    /// or `binaries/win64/<modelIdentifier>.dll`
    /// (see [`raw::binary_path`](crate::raw::binary_path)) and resolve every
    /// FMI 2.0 common and Co-Simulation function.
    pub fn open(path: impl AsRef<Path>) -> Result<Arc<Fmu>> {
        let path = path.as_ref();
        let unpacked = archive::unpack(path)?;
        let md_path = unpacked.model_description();
        let bytes = std::fs::read(&md_path).map_err(|e| Error::Io {
            path: md_path.clone(),
            source: e,
        })?;
        let md = parse_model_description(&bytes)?;
        let binary = unpacked.binary(&md.co_simulation.model_identifier);
        if !binary.is_file() {
            return Err(Error::MissingBinary {
                expected: binary
                    .strip_prefix(unpacked.root())
                    .unwrap_or(&binary)
                    .to_path_buf(),
                available: unpacked.platforms(),
            });
        }
        let library = Library::load(&binary)?;
        let by_name = md
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();
        Ok(Arc::new(Fmu {
            library,
            md,
            by_name,
            unpacked,
            source: path.to_path_buf(),
            fatal: AtomicBool::new(false),
        }))
    }

    /// Create an instance (`visible = false`). Same as [`Instance::new`].
    pub fn instantiate(self: &Arc<Self>, name: &str, logging_on: bool) -> Result<Instance> {
        Instance::new(Arc::clone(self), name, logging_on)
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// The variable with this name, or [`Error::UnknownVariable`] with close
    /// names suggested.
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable> {
        match self.by_name.get(name) {
            Some(&i) => Ok(&self.md.variables[i]),
            None => Err(Error::UnknownVariable {
                name: name.to_owned(),
                suggestions: suggest(name, self.md.variables.iter().map(|v| v.name.as_str())),
            }),
        }
    }

    /// The value reference of the variable with this name.
    pub fn value_reference(&self, name: &str) -> Result<u32> {
        self.variable(name).map(|v| v.value_reference)
    }

    /// The `.fmu` file this was opened from.
    pub fn path(&self) -> &Path {
        &self.source
    }

    /// Where the FMU is unpacked (valid while the `Fmu` lives).
    pub fn unpacked_dir(&self) -> &Path {
        self.unpacked.root()
    }

    /// `fmi2GetVersion()` ("2.0").
    pub fn version(&self) -> &str {
        self.library.version()
    }

    /// `fmi2GetTypesPlatform()` ("default").
    pub fn types_platform(&self) -> &str {
        self.library.types_platform()
    }

    /// The raw layer under this FMU: its loaded library and function table.
    pub fn library(&self) -> &Library {
        &self.library
    }

    pub(crate) fn resource_uri(&self) -> String {
        archive::file_uri(&self.unpacked.resources_dir())
    }

    pub(crate) fn is_fatal(&self) -> bool {
        self.fatal.load(Ordering::Acquire)
    }

    pub(crate) fn set_fatal(&self) {
        self.fatal.store(true, Ordering::Release);
    }
}

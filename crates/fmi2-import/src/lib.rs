//! `fmi2-import`: opens any FMI 2.0 Co-Simulation `.fmu` from outside, as an importer
//! would, in two layers as FMPy has them: [`raw`] mirrors the C API (the shared library,
//! its `fmi2*` function table, the logger callback), and the safe layer over it here
//! ([`Fmu`], [`Instance`], [`simulate`], the model description) checks every call.
//!
//! ```no_run
//! use fmi2_import::{Fmu, SimSpec, simulate};
//! let fmu = Fmu::open("model.fmu")?;
//! let r = simulate(&fmu, &SimSpec::new().stop(10.0).step(0.01).set("c", 0.3).output("x"))?;
//! println!("x(10) = {:?}", r.real("x"));
//! # Ok::<(), fmi2_import::Error>(())
//! ```
//!
//! Files of the safe layer: `archive` (unzip), `xml` + `model` (modelDescription.xml),
//! `fmu`, `instance`, `access` (by-name values), `state` (FMU state snapshots),
//! `simulate`, `value`, `error`.

mod access;
mod archive;
mod error;
mod fmu;
mod instance;
mod model;
pub mod raw;
mod simulate;
mod state;
mod suggest;
mod value;
mod xml;

pub use error::{Error, Result};
pub use fmi2_sys::Status;
pub use fmu::Fmu;
pub use instance::Instance;
pub use model::{
    Causality, CoSimulation, DefaultExperiment, EnumItem, Initial, LogCategory, ModelDescription,
    ScalarVariable, SimpleType, SimpleTypeKind, Variability, VariableType,
};
pub use raw::{LogLine, MAX_LOG_LINES, StatusCode, StatusKind};
pub use simulate::{Series, SimResult, SimSpec, run, simulate};
pub use state::FmuState;
pub use value::Value;
pub use xml::parse_model_description;

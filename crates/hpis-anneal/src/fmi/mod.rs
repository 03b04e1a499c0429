//! The importer: open any FMI 2.0 Co-Simulation `.fmu` from outside, as an
//! importer would, and drive it through a safe API.
//!
//! ```no_run
//! use hpis_anneal::fmi::{Fmu, SimSpec, simulate};
//! let fmu = Fmu::open("model.fmu")?;
//! let r = simulate(&fmu, &SimSpec::new().stop(10.0).step(0.01).set("c", 0.3).output("x"))?;
//! println!("x(10) = {:?}", r.real("x"));
//! # Ok::<(), hpis_anneal::fmi::Error>(())
//! ```
//!
//! Files: `archive` (unzip), `xml` + `model` (modelDescription.xml),
//! `library` + `ffi` (dlopen, the C ABI), `logger` + `logger.c` (the
//! variadic logger callback), `fmu`, `instance`, `access` (by-name values),
//! `state` (FMU state snapshots), `simulate`.

mod access;
mod archive;
mod error;
pub mod ffi;
mod fmu;
mod instance;
mod library;
mod logger;
mod model;
mod simulate;
mod state;
mod status;
mod suggest;
mod value;
mod xml;

pub use error::{Error, Result};
pub use fmu::Fmu;
pub use instance::Instance;
pub use library::REQUIRED_FUNCTIONS;
pub use logger::{LogLine, MAX_LOG_LINES};
pub use model::{
    Causality, CoSimulation, DefaultExperiment, EnumItem, Initial, LogCategory, ModelDescription,
    ScalarVariable, SimpleType, SimpleTypeKind, Variability, VariableType,
};
pub use simulate::{Series, SimResult, SimSpec, run, simulate};
pub use state::FmuState;
pub use status::{Status, StatusKind};
pub use value::Value;
pub use xml::parse_model_description;

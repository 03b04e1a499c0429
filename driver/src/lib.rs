//! `hpis-anneal`: drives FMI 2.0 Co-Simulation FMUs from outside.
//!
//! The [`fmi`] module is the importer: it knows only the `.fmu` file (it does
//! not link the `hpis` crate) and works with any FMI 2.0 CS FMU for linux64.

pub mod fmi;

pub use fmi::{Error, Fmu, Instance, Result, SimResult, SimSpec, Value, simulate};

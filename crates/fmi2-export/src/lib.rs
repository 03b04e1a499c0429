//! A generic FMI 2.0 Co-Simulation adapter, with Model Exchange for a model that also implements
//! [`ContinuousModel`]. A model implements [`Model`] (its variable table,
//! how to store and compute values); the adapter does the rest: the standard's state machine,
//! pointer, value-reference, type, range and permission checks, logging, FMU states and their
//! serialized form, and the handle registry that turns a stale or foreign `fmi2Component` into
//! fmi2Error instead of undefined behaviour.
//!
//! One invocation in the model's crate exports every `fmi2*` function of the C API:
//!
//! ```ignore
//! fmi2_export::export_fmi2!(MyModel);                 // Co-Simulation
//! fmi2_export::export_fmi2!(MyModel, model_exchange); // and Model Exchange
//! ```
//!
//! Layers: [`abi`] (the generic functions behind the exported symbols, the callbacks and the
//! macro) holds all of the crate's `unsafe`; every other module forbids it.

#![deny(unsafe_code)]

#[allow(unsafe_code)]
pub mod abi;
mod exchange;
mod instance;
pub mod model;
mod registry;
pub mod state;
pub mod vars;

/// The FMI 2.0 C types, so that [`export_fmi2!`] and its users can name them as
/// `fmi2_export::sys`.
pub use fmi2_sys as sys;

pub use model::{ContinuousModel, EventInfo, Failure, Model, Phase};
pub use vars::{Causality, FmiType, Initial, Kind, VarInfo, Variability};

//! A generic FMI 2.0 Co-Simulation adapter: the C ABI ([`abi`]), one instance's state machine
//! ([`instance`]), FMU-state serialization ([`state`]) and the handle registry. All the crate's
//! `unsafe` is in `abi.rs`; a model plugs in through [`model::Model`].

#[allow(non_snake_case)]
pub mod abi;
pub mod instance;
pub mod model;
mod registry;
pub mod state;
pub mod types;
pub mod vars;

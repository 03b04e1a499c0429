//! # hpis
//!
//! An FMI 2.0 Co-Simulation FMU of a half-car with a hydro-pneumatic inerter suspension
//! (Huang et al., World Electr. Veh. J. 2024, 15(2), 36), and its native Rust API.
//!
//! - [`model`]: the physics (strut, half-car, road), pure and safe, no FMI.
//! - [`solver`]: one internal integration step.
//! - [`sim`]: a running simulation, the native API: [`Simulation`].
//! - `binding` and `fmi2`: the FMI face. `fmi2` is a generic adapter (the only `unsafe`
//!   code); `binding` maps the variable table onto the simulation.

// Physics indexes corners and coordinates by number, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod model;
pub mod sim;
pub mod solver;

pub mod binding;
pub mod fmi2;

pub use model::error::ModelError;
pub use model::types::{
    Inputs, Layout, Outputs, Params, RearTrack, RoadClass, RoadSource, Statics,
};
pub use sim::{Event, Simulation};

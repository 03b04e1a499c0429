//! A shifted, anisotropic Rastrigin function of four parameters `x1..x4`, as an FMI 2.0
//! Co-Simulation FMU behind the same generic adapter as `hpis` (`export_fmi2!`): the
//! multimodal test problem for `hpis-anneal optimize` (tests/optimize.rs) and for the peers
//! benchmark (fmu-tests/bench/multimodal.py, PEERS.md). Its output `f` is
//! [`rastrigin`] of the parameters, from the first instant on; stepping changes nothing.
//! Its model description is `modelDescription.xml` beside this crate's manifest; the model
//! (`model.rs`) forbids `unsafe`, which only the adapter's generated functions hold.
mod model;

pub use model::{BOX, MINIMUM, Rastrigin, SCALE, WEIGHT, rastrigin};

fmi2_export::export_fmi2!(Rastrigin);

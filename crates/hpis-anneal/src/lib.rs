//! `hpis-anneal`: drives FMI 2.0 Co-Simulation FMUs from outside and tunes
//! their parameters.
//!
//! * [`fmi`]: the importer. It knows only the `.fmu` file (it does not link
//!   the `hpis` crate) and works with any FMI 2.0 CS FMU for linux64.
//! * [`anneal`]: the optimiser (improved simulated annealing over a box),
//!   with no FMI in it.
//! * [`journal`]: the append-only evaluation journal (resume, memory).
//! * [`objective`]: an FMU study's objective (terms, baseline, penalty) and
//!   its per-thread FMU workers.
//! * [`study`]: `optimize` and `simulate` as the command line runs them.

pub mod anneal;
pub mod fmi;
pub mod journal;
pub mod objective;
pub mod study;

pub use fmi::{Error, Fmu, Instance, Result, SimResult, SimSpec, Value, simulate};

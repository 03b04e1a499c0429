//! An FMU study's objective: which parameters are tuned (and within which
//! bounds), what is fixed, which terms make the objective ([`terms`]), the
//! optional baseline with its penalty, and the per-thread [`FmuWorker`]
//! that evaluates candidates.

pub mod assign;
mod plan;
pub mod terms;
mod worker;

pub use plan::{ObjectivePlan, ObjectiveRequest, SimTimes};
pub use terms::{Penalty, Statistic, Term};
pub use worker::FmuWorker;

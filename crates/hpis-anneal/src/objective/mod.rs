//! An FMU study's objective: which parameters are tuned (and within which
//! bounds), what is fixed, which terms make the objective ([`terms`]), the
//! optional baseline with its penalty, the per-thread [`FmuWorker`]
//! that evaluates candidates, and the [`ReusedInstance`] it runs them on.

pub mod assign;
mod instance;
mod plan;
pub mod terms;
mod worker;

pub use instance::{ReusedInstance, RunFailure};
pub use plan::{ObjectivePlan, ObjectiveRequest, SimTimes};
pub use terms::{Penalty, Statistic, Term};
pub use worker::FmuWorker;

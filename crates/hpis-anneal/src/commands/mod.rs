//! The two commands as library calls: [`optimize`] (an FMU study: checks,
//! journal, baseline, workers, search, result files) and [`simulate`].

mod error;
mod optimize;
mod output;
mod simulate;
mod store;

pub use error::StudyError;
pub use optimize::{Hooks, OptimizeRequest, StudyOutcome, optimize};
pub use output::{RunReport, convergence_csv, format_f64, result_json, stop_explanation};
pub use simulate::{SimulateRequest, simulate};
pub use store::FailureHook;

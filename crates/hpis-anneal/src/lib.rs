//! `hpis-anneal`: tunes the parameters of an FMI 2.0 Co-Simulation FMU by improved
//! simulated annealing. It drives the `.fmu` through the importer `fmi2_import` and
//! knows nothing else of the model.
//!
//! * [`anneal`]: the optimiser (improved simulated annealing over a box), with no FMI in it.
//! * [`journal`]: the append-only evaluation journal (resume, memory).
//! * [`objective`]: an FMU study's objective (terms, baseline, penalty) and its per-thread
//!   FMU workers, the bridge between the two.
//! * [`commands`]: `optimize` and `simulate` as the command line runs them.

pub mod anneal;
pub mod commands;
pub mod journal;
pub mod objective;

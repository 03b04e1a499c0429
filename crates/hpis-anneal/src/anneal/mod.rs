//! The optimiser: an "improved" simulated annealing over a box, for any
//! objective `f(x) -> f64`. Nothing here knows about FMUs; the FMU study
//! ([`crate::commands`]) plugs in its own [`Worker`]s and an on-disk
//! [`EvaluationStore`] (the journal).
//!
//! # Algorithm
//!
//! *Defaults are the paper's where it gives them (initial temperature
//! 1000, geometric cooling 0.98, multi-start from a grid); the rest is
//! ours and documented here.*
//!
//! 1. **Starts** (`starts`): one chain per point of the start grid, the
//!    Cartesian product of per-dimension values: explicit lists, or the
//!    centres of `points_per_dimension` (default 3) equal cells of each
//!    range. Without multi-start: one chain from the centre of the box.
//! 2. **Moves**: one coordinate chosen at random (or, with
//!    `Neighbourhood::All`, every coordinate) moves by
//!    `N(0, sigma^2) * range`, `sigma` the step size (default 0.1, fixed),
//!    reflected at the bounds.
//! 3. **Acceptance**: Metropolis, `exp(-(f' - f) / T)`; a failed
//!    evaluation has `f = +inf` and is never accepted by a chain at a
//!    finite point (but a chain stuck on a failure moves on).
//! 4. **Early local search** (`polish`): before the start points, a
//!    bounded compass search from the centre of the box, first step 0.25
//!    of each range, down to 1e-3; after them, the same from the best
//!    `polish.early_points` (default 1) start points, if the best start is
//!    better than what the search from the centre found. Its steps are
//!    clamped into the box, so it lands exactly on a face when the optimum
//!    is there (every optimum of the HPIS study is), and a good answer
//!    comes within the first hundred evaluations, not only at the end of
//!    the budget. Either search may use the whole budget.
//!
//!    **Pruning** ([`PruneConfig`], on by default): after
//!    `prune.rounds` (default 1) rounds of every chain, only the
//!    `prune.keep` (default 1) chains with the lowest best values go on,
//!    each from its best point (not while every chain has failed).
//!
//!    **Local search during annealing** (`polish.in_anneal`, on by
//!    default): after a round that lowered the best value by more than the
//!    stop rule's tolerance, a compass search from the new best point
//!    (step 0.02 down to 1e-5, at most `polish.anneal_evaluations` = 200
//!    evaluations); the chain that proposed the point moves to where the
//!    search ended, so chains compare basins by depth (dual annealing's
//!    idea). Optionally also every `polish.anneal_period` evaluations from
//!    the best chain's current point.
//! 5. **Temperature stages**: the chains share one temperature; after
//!    `chain_length` (default 10) rounds it is updated (`adaptive`): plain
//!    `T <- 0.98 T`, or adaptively from the stage's acceptance rate, which
//!    is steered along a target falling from 0.5 to 0.005 over the budget;
//!    a saturated stage drops the temperature to the scale of its uphill
//!    moves.
//! 6. **Stopping**: annealing stops when the temperature falls below
//!    `min_temperature` (default 1e-6), when the annealing share of the
//!    budget (default: all but 10 %) is spent, or, by the stop rule
//!    ([`StopRule`], on by default), once the best value has gone
//!    `max(patience * budget, g)` evaluations without a gain, `g` the
//!    evaluation that brought the last gain (patience 0.4; a gain lowers
//!    the best by more than `1e-6 * max(1, |best|)`): the run has had at
//!    least that share of its budget, and as many evaluations again as it
//!    needed to find its best, without finding anything better. The final
//!    local search then runs until it converges, and the run ends
//!    (`AnnealResult::stop` = `Converged`) or the budget, always a hard
//!    cap, runs out (`Budget`).
//! 7. **Local search** (`polish`): a bounded compass search from the
//!    best `polish.points` (default 3) points of the elite archive, with
//!    the rest of the budget, until the step falls below `polish.min_step`.
//!    A search whose point comes within its own step of a point at least
//!    as good of another search stops there (`merged_into`).
//! 8. **Memory** (`memory`): a point evaluated before in the study
//!    (same bits) costs nothing; an elite archive keeps the best point of
//!    each basin; an [`EvaluationStore`] supplies values computed by an
//!    earlier session (resume) without changing any decision.
//! 9. **Parallel** (`pool`): each round's points are one batch.
//!
//! # Determinism
//!
//! Chains run in lock-step rounds: all proposals of a round are drawn from
//! the chains' own random streams (`random`: ChaCha8, stream = chain
//! index) before any evaluation; the batch is evaluated in parallel with
//! results stored by index; decisions are applied in chain order; the
//! local search is deterministic. The budget counts charged lookups, which
//! depend only on the sequence of points. So for a given seed the result,
//! its history included, is bit-identical for any number of threads, and a
//! resumed study makes the same decisions as an uninterrupted one.
//!
//! ```
//! use hpis_anneal::anneal::{AnnealConfig, SearchBox, minimize};
//! let space = SearchBox::unnamed(&[(-5.0, 5.0), (-5.0, 5.0)]).unwrap();
//! let config = AnnealConfig { budget: 2000, ..AnnealConfig::default() };
//! let sphere = |x: &[f64]| (x[0] - 1.0).powi(2) + (x[1] + 2.0).powi(2);
//! let r = minimize(&sphere, &space, &config, 2).unwrap();
//! assert!(r.best.unwrap().f < 1e-8);
//! ```

pub mod adaptive;
mod chain;
mod config;
mod engine;
mod evaluation;
mod ledger;
pub mod memory;
mod polish;
pub mod pool;
mod random;
mod result;
mod space;
pub mod starts;

pub use config::{
    AnnealConfig, ConfigError, EliteConfig, Improvements, Neighbourhood, PolishConfig, PruneConfig,
    StartGrid, StopRule,
};
pub use engine::{AnnealError, Progress, RunControl, anneal, minimize};
pub use evaluation::{Evaluation, Key, key_of};
pub use memory::{EvaluationStore, NoStore, StoreError};
pub use pool::{BatchError, BatchEvaluator, FnWorker, Worker, WorkerFailure, WorkerPool};
pub use result::{
    AnnealResult, BestPoint, ChainSummary, Counts, ElitePoint, HistoryRecord, Phase, PolishSummary,
    SessionStats, StopReason,
};
pub use space::{SearchBox, SpaceError};

//! [`AnnealResult`]: what a search found and how it got there.

use serde::Serialize;

use super::config::AnnealConfig;
use super::evaluation::finite_or_null;

/// The phase a lookup belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Evaluating a chain's start point.
    Start,
    /// The compass searches from the best start points.
    EarlyPolish,
    Anneal,
    /// A compass search from a new best point found by annealing.
    AnnealPolish,
    Polish,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Start => "start",
            Phase::EarlyPolish => "early_polish",
            Phase::Anneal => "anneal",
            Phase::AnnealPolish => "anneal_polish",
            Phase::Polish => "polish",
        }
    }
}

/// One objective lookup of the search, in the order the search made them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistoryRecord {
    /// 1-based index of the lookup.
    pub lookup: usize,
    /// Evaluations charged to the budget so far (this one included).
    pub evaluations: usize,
    pub phase: Phase,
    /// The chain (start/anneal) or the polished point (polish).
    pub chain: usize,
    /// The chain's temperature when it proposed the point (none in polish).
    pub temperature: Option<f64>,
    #[serde(with = "finite_or_null")]
    pub candidate_f: f64,
    /// The chain's (or polished point's) value after the decision.
    #[serde(with = "finite_or_null")]
    pub current_f: f64,
    /// The best value found so far.
    #[serde(with = "finite_or_null")]
    pub best_f: f64,
    /// Answered by the study's memory (not charged).
    pub cached: bool,
}

/// The best point found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BestPoint {
    pub x: Vec<f64>,
    pub f: f64,
    /// The evaluation's terms (see [`crate::anneal::Evaluation::terms`]).
    pub terms: Vec<f64>,
    /// The lookup that found it.
    pub lookup: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainSummary {
    pub start: Vec<f64>,
    #[serde(with = "finite_or_null")]
    pub start_f: f64,
    pub final_x: Vec<f64>,
    #[serde(with = "finite_or_null")]
    pub final_f: f64,
    pub best_x: Vec<f64>,
    #[serde(with = "finite_or_null")]
    pub best_f: f64,
    pub proposals: usize,
    pub accepted: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolishSummary {
    pub start_x: Vec<f64>,
    pub start_f: f64,
    pub final_x: Vec<f64>,
    pub final_f: f64,
    /// Last step, as a fraction of each range.
    pub final_step: f64,
    /// Polls (one per stencil evaluated).
    pub polls: usize,
    /// The step fell below the minimum, or the search joined another
    /// (rather than the budget running out).
    pub converged: bool,
    /// The search (index) whose point it reached, if it stopped there.
    pub merged_into: Option<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElitePoint {
    pub x: Vec<f64>,
    pub f: f64,
}

/// Why a phase ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Its share of the budget was used.
    Budget,
    /// Every chain went below the minimum temperature.
    MinTemperature,
    /// Every polished point reached the minimum step.
    Converged,
    /// The stop rule: no gain for its patience (see
    /// [`crate::anneal::StopRule`]).
    Stalled,
    /// Switched off.
    Skipped,
}

/// Counts that depend only on the study (not on threads or a journal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Counts {
    /// Objective lookups made by the search.
    pub lookups: usize,
    /// Lookups charged to the budget (objective values computed for it).
    pub evaluations: usize,
    /// Lookups answered by the study's memory (free).
    pub cache_hits: usize,
    /// Charged evaluations that failed (`f = +inf`).
    pub failed: usize,
}

/// What this process did (differs between a fresh run and a resumed one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct SessionStats {
    /// Evaluations actually computed by the workers.
    pub computed: usize,
    /// Charged evaluations whose value came from the store (journal).
    pub from_store: usize,
    pub workers: usize,
}

/// The outcome of [`crate::anneal::anneal`]. Everything except `session`
/// is a function of the objective, the box and the config alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnnealResult {
    /// `None` if no evaluation succeeded.
    pub best: Option<BestPoint>,
    pub counts: Counts,
    pub anneal_stop: StopReason,
    pub polish_stop: StopReason,
    /// The temperature when annealing stopped.
    pub final_temperature: f64,
    /// Temperature stages completed.
    pub stages: usize,
    pub chains: Vec<ChainSummary>,
    pub polish: Vec<PolishSummary>,
    /// The early compass searches from the best start points.
    pub early_polish: Vec<PolishSummary>,
    /// The compass searches run during annealing from new best points.
    pub anneal_polish: Vec<PolishSummary>,
    /// Why the whole run ended: `Budget` (the hard cap) or `Converged`
    /// (the final local search converged before it; with the stop rule on,
    /// after annealing stalled or ran out of its share).
    pub stop: StopReason,
    /// The evaluation that brought the last gain before annealing ended
    /// (see the stop rule).
    pub last_gain: usize,
    /// Evaluations charged when annealing ended.
    pub anneal_end: usize,
    /// The elite archive at the end, best first (empty without memory).
    pub elite: Vec<ElitePoint>,
    pub config: AnnealConfig,
    pub history: Vec<HistoryRecord>,
    #[serde(skip)]
    pub session: SessionStats,
}

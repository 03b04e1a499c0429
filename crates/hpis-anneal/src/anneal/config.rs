//! [`AnnealConfig`]: every setting of the search, with the paper's defaults.

use serde::{Deserialize, Serialize};

use super::space::SearchBox;

/// The five improvements of the paper; each can be switched off to measure
/// its effect (all on by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Improvements {
    /// The cooling rate follows the acceptance rate towards a falling
    /// target (see [`crate::anneal::adaptive`]); off: plain geometric
    /// cooling.
    pub adaptive: bool,
    /// One chain per point of the start grid; off: one chain from the
    /// centre of the box.
    pub multistart: bool,
    /// Bounded compass search from the best points after annealing; off:
    /// the whole budget goes to annealing.
    pub local_search: bool,
    /// Evaluation cache (a point already evaluated in the study is free)
    /// and elite archive (diverse good points, the seeds of the local
    /// search); off: repeats are charged again and only the best point is
    /// polished.
    pub memory: bool,
    /// Evaluate each round's candidates on several workers; off: one
    /// worker. Results never depend on it.
    pub parallel: bool,
}

impl Default for Improvements {
    fn default() -> Improvements {
        Improvements {
            adaptive: true,
            multistart: true,
            local_search: true,
            memory: true,
            parallel: true,
        }
    }
}

/// Which coordinates a move changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Neighbourhood {
    /// One coordinate, chosen uniformly (as in Corana et al.'s SA for
    /// continuous variables); it lets a chain cross from basin to basin
    /// along one axis at a time.
    One,
    /// Every coordinate at once.
    All,
}

/// Where the chains start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartGrid {
    /// Values per dimension when no explicit list is given: the centres of
    /// `points_per_dimension` equal cells of the range.
    pub points_per_dimension: usize,
    /// Explicit start values per dimension (`None`: use the cell centres).
    /// Empty means `None` for every dimension.
    pub explicit: Vec<Option<Vec<f64>>>,
}

impl Default for StartGrid {
    fn default() -> StartGrid {
        StartGrid {
            points_per_dimension: 3,
            explicit: Vec::new(),
        }
    }
}

/// The local search after annealing (improvement 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PolishConfig {
    /// Share of the budget kept for the local search.
    pub budget_fraction: f64,
    /// How many points are polished (the best of the elite archive).
    pub points: usize,
    /// First step of the compass search, as a fraction of each range.
    pub initial_step: f64,
    /// The search of one point stops when its step falls below this
    /// fraction of each range.
    pub min_step: f64,
    /// Early compass searches: from the box's centre before the start
    /// points, then from the best this many of them if the best is better
    /// than the centre's search found (0: neither). Optima on the box's
    /// faces are reached by steps clamped onto them, so the answer comes
    /// early, not only in the final share of the budget.
    pub early_points: usize,
    /// First step of those early searches (fraction of each range).
    pub early_step: f64,
    /// They stop below this step; the final local search refines on from
    /// there.
    pub early_min_step: f64,
    /// Compass searches during annealing (memetic, as dual annealing's
    /// local search): after each round that lowered the best value, a
    /// search from the new best point, at most `anneal_evaluations`
    /// evaluations long; the chain that found the point moves to where the
    /// search ended, so chains compare basins by their depth rather than
    /// their ripple. Off: annealing as the paper has it.
    pub in_anneal: bool,
    /// First step of those searches (fraction of each range).
    pub anneal_step: f64,
    /// They stop below this step.
    pub anneal_min_step: f64,
    /// Evaluations one such search may use.
    pub anneal_evaluations: usize,
    /// Also every this many annealing evaluations without such a search, one
    /// from the current point of the best chain (0: only from new best
    /// points).
    pub anneal_period: usize,
}

impl Default for PolishConfig {
    fn default() -> PolishConfig {
        PolishConfig {
            budget_fraction: 0.1,
            points: 3,
            initial_step: 0.05,
            min_step: 1e-6,
            early_points: 1,
            early_step: 0.25,
            early_min_step: 1e-3,
            in_anneal: true,
            anneal_step: 0.02,
            anneal_min_step: 1e-5,
            anneal_evaluations: 200,
            anneal_period: 0,
        }
    }
}

/// When a run ends before its budget (see [`crate::anneal`], *Stopping*).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopRule {
    /// Off: annealing spends its whole share of the budget.
    pub enabled: bool,
    /// Annealing stops once the best value has gone without a gain for
    /// `max(patience * budget, g)` evaluations, `g` the evaluation that
    /// brought the last gain: the run has had as many evaluations again
    /// as it needed for its best, and at least this share of the budget.
    pub patience: f64,
    /// A gain lowers the best value by more than
    /// `tolerance * max(1, |best|)`.
    pub tolerance: f64,
}

impl Default for StopRule {
    fn default() -> StopRule {
        StopRule {
            enabled: true,
            patience: 0.4,
            tolerance: 1e-6,
        }
    }
}

impl StopRule {
    /// Whether annealing stops after `done` evaluations, the last gain at
    /// `last_gain`, in a run of `budget`.
    pub fn stalled(&self, budget: usize, done: usize, last_gain: usize) -> bool {
        let wait = ((self.patience * budget as f64).ceil() as usize).max(last_gain);
        self.enabled && done - last_gain >= wait
    }
}

/// Pruning the start chains (part of improvement 2): after `rounds`
/// annealing rounds of every chain, only the `keep` chains with the lowest
/// best values go on (each from its best point), so the rest of the
/// schedule is not spread over every start point (the cut waits while
/// every chain's value is infinite). The cut does not depend
/// on the budget, so a shorter run is still a prefix of a longer one there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PruneConfig {
    /// Off: every chain anneals to the end.
    pub enabled: bool,
    pub keep: usize,
    /// Annealing rounds before the cut.
    pub rounds: usize,
}

impl Default for PruneConfig {
    fn default() -> PruneConfig {
        PruneConfig {
            enabled: true,
            keep: 1,
            rounds: 1,
        }
    }
}

/// The elite archive (part of improvement 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EliteConfig {
    /// How many points the archive keeps.
    pub size: usize,
    /// Two archived points are at least this far apart (largest coordinate
    /// difference as a fraction of its range); a better point replaces the
    /// worse ones within this radius.
    pub separation: f64,
}

impl Default for EliteConfig {
    fn default() -> EliteConfig {
        EliteConfig {
            size: 20,
            separation: 0.05,
        }
    }
}

/// Every setting of a search. `Default` gives the paper's settings
/// (initial temperature 1000, cooling factor 0.98, a 3-point start grid per
/// dimension) plus our choices for what the paper leaves open.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnnealConfig {
    /// Seed of every chain's random stream.
    pub seed: u64,
    /// Objective evaluations the study may spend (points answered by the
    /// cache are free).
    pub budget: usize,
    pub initial_temperature: f64,
    /// Geometric cooling factor per temperature stage.
    pub cooling_factor: f64,
    /// A chain stops when its temperature falls below this.
    pub min_temperature: f64,
    /// Proposals per chain at each temperature (one stage).
    pub chain_length: usize,
    /// Standard deviation of a move, as a fraction of each range.
    pub step_size: f64,
    pub neighbourhood: Neighbourhood,
    /// Target acceptance rate of adaptive cooling at the start ...
    pub initial_acceptance: f64,
    /// ... and at the end of the annealing budget.
    pub final_acceptance: f64,
    pub starts: StartGrid,
    pub polish: PolishConfig,
    pub elite: EliteConfig,
    pub stop: StopRule,
    #[serde(default)]
    pub prune: PruneConfig,
    pub improvements: Improvements,
}

impl Default for AnnealConfig {
    fn default() -> AnnealConfig {
        AnnealConfig {
            seed: 1,
            budget: 20_000,
            initial_temperature: 1000.0,
            cooling_factor: 0.98,
            min_temperature: 1e-6,
            chain_length: 10,
            step_size: 0.1,
            neighbourhood: Neighbourhood::One,
            initial_acceptance: 0.5,
            final_acceptance: 0.005,
            starts: StartGrid::default(),
            polish: PolishConfig::default(),
            elite: EliteConfig::default(),
            stop: StopRule::default(),
            prune: PruneConfig::default(),
            improvements: Improvements::default(),
        }
    }
}

/// A setting that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid search setting: {0}")]
pub struct ConfigError(pub String);

fn check(ok: bool, message: impl FnOnce() -> String) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError(message()))
    }
}

impl AnnealConfig {
    /// Check every setting against each other and against `space`.
    pub fn validate(&self, space: &SearchBox) -> Result<(), ConfigError> {
        check(self.budget >= 1, || {
            "the budget must be at least 1 evaluation".into()
        })?;
        let t0 = self.initial_temperature;
        check(t0.is_finite() && t0 > 0.0, || {
            format!("the initial temperature must be > 0, got {t0}")
        })?;
        let a = self.cooling_factor;
        check(a > 0.0 && a < 1.0, || {
            format!("the cooling factor must be in (0, 1), got {a}")
        })?;
        let tm = self.min_temperature;
        check(tm > 0.0 && tm < t0, || {
            format!(
                "the minimum temperature must be > 0 and below the initial temperature {t0}, got {tm}"
            )
        })?;
        check(self.chain_length >= 1, || {
            "the chain length must be at least 1".into()
        })?;
        let s = self.step_size;
        check(s > 0.0 && s <= 1.0, || {
            format!("the step size must be in (0, 1] (a fraction of each range), got {s}")
        })?;
        let (r0, r1) = (self.initial_acceptance, self.final_acceptance);
        check(r0 > 0.0 && r0 <= 1.0 && r1 > 0.0 && r1 <= r0, || {
            format!(
                "the target acceptance rates must satisfy 0 < final <= initial <= 1, \
                 got initial {r0}, final {r1}"
            )
        })?;
        self.validate_starts(space)?;
        let p = &self.polish;
        check((0.0..1.0).contains(&p.budget_fraction), || {
            format!(
                "the local-search share of the budget must be in [0, 1), got {}",
                p.budget_fraction
            )
        })?;
        check(p.points >= 1, || {
            "at least one point must be polished".into()
        })?;
        check(p.initial_step > 0.0 && p.initial_step <= 1.0, || {
            format!(
                "the local-search step must be in (0, 1], got {}",
                p.initial_step
            )
        })?;
        check(p.min_step > 0.0 && p.min_step <= p.initial_step, || {
            format!(
                "the local-search minimum step must be in (0, {}], got {}",
                p.initial_step, p.min_step
            )
        })?;
        check(p.early_step > 0.0 && p.early_step <= 1.0, || {
            format!(
                "the early local-search step must be in (0, 1], got {}",
                p.early_step
            )
        })?;
        check(
            p.early_min_step > 0.0 && p.early_min_step <= p.early_step,
            || {
                format!(
                    "the early local-search minimum step must be in (0, {}], got {}",
                    p.early_step, p.early_min_step
                )
            },
        )?;
        check(p.anneal_step > 0.0 && p.anneal_step <= 1.0, || {
            format!(
                "the annealing local-search step must be in (0, 1], got {}",
                p.anneal_step
            )
        })?;
        check(
            p.anneal_min_step > 0.0 && p.anneal_min_step <= p.anneal_step,
            || {
                format!(
                    "the annealing local-search minimum step must be in (0, {}], got {}",
                    p.anneal_step, p.anneal_min_step
                )
            },
        )?;
        let st = &self.stop;
        check(st.patience > 0.0 && st.patience <= 1.0, || {
            format!(
                "the stop rule's patience must be in (0, 1] (a share of the budget), got {}",
                st.patience
            )
        })?;
        check(st.tolerance >= 0.0 && st.tolerance.is_finite(), || {
            format!(
                "the stop rule's tolerance must be >= 0, got {}",
                st.tolerance
            )
        })?;
        let pr = &self.prune;
        check(pr.keep >= 1, || "pruning must keep at least 1 chain".into())?;
        check(self.elite.size >= 1, || {
            "the elite archive must hold at least 1 point".into()
        })?;
        let sep = self.elite.separation;
        check((0.0..=1.0).contains(&sep), || {
            format!("the elite separation must be in [0, 1], got {sep}")
        })
    }

    fn validate_starts(&self, space: &SearchBox) -> Result<(), ConfigError> {
        let g = &self.starts;
        check(g.points_per_dimension >= 1, || {
            "the start grid needs at least 1 point per dimension".into()
        })?;
        if g.explicit.is_empty() {
            return Ok(());
        }
        check(g.explicit.len() == space.dimension(), || {
            format!(
                "start values are given for {} dimensions, the box has {}",
                g.explicit.len(),
                space.dimension()
            )
        })?;
        for (i, values) in g.explicit.iter().enumerate() {
            let Some(values) = values else { continue };
            let name = &space.names()[i];
            check(!values.is_empty(), || {
                format!("the start list of {name:?} is empty")
            })?;
            let (lo, hi) = (space.lower()[i], space.upper()[i]);
            for &v in values {
                check(v >= lo && v <= hi, || {
                    format!("start value {v} of {name:?} is outside its bounds [{lo}, {hi}]")
                })?;
            }
        }
        check(self.improvements.multistart, || {
            "explicit start values need multi-start (it is switched off)".into()
        })
    }

    /// Evaluations kept for the local search.
    pub(crate) fn polish_reserve(&self) -> usize {
        if self.improvements.local_search {
            (self.polish.budget_fraction * self.budget as f64).round() as usize
        } else {
            0
        }
    }
}

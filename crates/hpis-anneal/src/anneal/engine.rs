//! [`anneal`]: the search loop. Chains advance in lock-step rounds:
//! every active chain proposes one point from its own random stream, the
//! round's points are evaluated as one batch (in parallel), then each
//! chain decides on its point in chain order. Nothing in a decision depends
//! on which worker evaluated what, or on when, so the search is the same
//! for any number of threads.

use std::sync::atomic::{AtomicBool, Ordering};

use super::adaptive::{next_temperature, target_acceptance};
use super::chain::Chain;
use super::config::{AnnealConfig, ConfigError};
use super::evaluation::Evaluation;
use super::ledger::{Ledger, Looked};
use super::memory::{EliteArchive, EvaluationStore, NoStore, StoreError};
use super::polish::Compass;
use super::pool::{BatchError, BatchEvaluator, FnWorker, WorkerFailure, WorkerPool};
use super::result::{AnnealResult, BestPoint, HistoryRecord, Phase, StopReason};
use super::space::SearchBox;
use super::starts::start_points;

/// Why a search did not finish.
#[derive(Debug, thiserror::Error)]
pub enum AnnealError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("interrupted after {evaluations} evaluations")]
    Interrupted { evaluations: usize },
    #[error("evaluation aborted the search: {0}")]
    Worker(WorkerFailure),
    #[error("cannot store an evaluation: {0}")]
    Store(StoreError),
}

impl From<BatchError> for AnnealError {
    fn from(e: BatchError) -> AnnealError {
        match e {
            // The ledger fills in the count.
            BatchError::Interrupted => AnnealError::Interrupted { evaluations: 0 },
            BatchError::Worker(w) => AnnealError::Worker(w),
            BatchError::Store(s) => AnnealError::Store(s),
        }
    }
}

impl From<StoreError> for AnnealError {
    fn from(e: StoreError) -> AnnealError {
        AnnealError::Store(e)
    }
}

/// Progress after each round.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub phase: Phase,
    pub evaluations: usize,
    pub budget: usize,
    pub best_f: f64,
}

/// How a caller watches and stops a search.
#[derive(Clone, Copy)]
pub struct RunControl<'a> {
    /// Set it (e.g. from a Ctrl-C handler) to stop after the evaluations
    /// in flight; the search then returns [`AnnealError::Interrupted`].
    pub stop: &'a AtomicBool,
    pub progress: Option<&'a dyn Fn(&Progress)>,
}

struct Search<'a, 's> {
    space: &'s SearchBox,
    config: &'s AnnealConfig,
    ledger: Ledger<'a>,
    elite: Option<EliteArchive>,
    best: Option<BestPoint>,
    history: Vec<HistoryRecord>,
    /// Charged lookups booked so far.
    charged: usize,
    /// `charged` when the best value last fell by more than the stop
    /// rule's tolerance.
    last_gain: usize,
    progress: Option<&'a dyn Fn(&Progress)>,
}

impl Search<'_, '_> {
    fn lookup(&mut self, points: &[Vec<f64>], limit: usize) -> Result<Vec<Looked>, AnnealError> {
        self.ledger.lookup(points, limit).map_err(|e| match e {
            AnnealError::Interrupted { .. } => AnnealError::Interrupted {
                evaluations: self.ledger.counts.evaluations,
            },
            other => other,
        })
    }

    fn best_f(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |b| b.f)
    }

    /// Book one answered lookup.
    fn note(
        &mut self,
        phase: Phase,
        chain: usize,
        temperature: Option<f64>,
        x: &[f64],
        looked: &Looked,
        current_f: f64,
    ) {
        let e: &Evaluation = &looked.evaluation;
        let lookup = self.history.len() + 1;
        if !looked.cached {
            self.charged += 1;
        }
        if e.f < self.best_f() {
            let old = self.best_f();
            let margin = self.config.stop.tolerance * e.f.abs().max(1.0);
            if !old.is_finite() || old - e.f > margin {
                self.last_gain = self.charged;
            }
            self.best = Some(BestPoint {
                x: x.to_vec(),
                f: e.f,
                terms: e.terms.clone(),
                lookup,
            });
        }
        if let Some(elite) = &mut self.elite {
            elite.offer(self.space, x, e.f);
        }
        self.history.push(HistoryRecord {
            lookup,
            evaluations: self.charged,
            phase,
            chain,
            temperature,
            candidate_f: e.f,
            current_f,
            best_f: self.best_f(),
            cached: looked.cached,
        });
    }

    fn report(&self, phase: Phase) {
        if let Some(p) = self.progress {
            p(&Progress {
                phase,
                evaluations: self.ledger.counts.evaluations,
                budget: self.config.budget,
                best_f: self.best_f(),
            });
        }
    }
}

/// Minimise the objective evaluated by `evaluator` over `space`.
/// Evaluations are taken from `store` when it has them and recorded in it
/// as soon as they are computed.
pub fn anneal(
    space: &SearchBox,
    config: &AnnealConfig,
    evaluator: &mut dyn BatchEvaluator,
    store: &mut dyn EvaluationStore,
    control: RunControl<'_>,
) -> Result<AnnealResult, AnnealError> {
    config.validate(space)?;
    let memory = config.improvements.memory;
    let mut search = Search {
        space,
        config,
        ledger: Ledger::new(memory, store, evaluator, control.stop),
        elite: memory.then(|| EliteArchive::new(config.elite.size, config.elite.separation)),
        best: None,
        history: Vec::new(),
        charged: 0,
        last_gain: 0,
        progress: control.progress,
    };
    let stop = control.stop;
    let interrupted = |s: &Search| AnnealError::Interrupted {
        evaluations: s.ledger.counts.evaluations,
    };

    let mut chains: Vec<Chain> = start_points(space, config)
        .into_iter()
        .enumerate()
        .map(|(i, x)| Chain::new(i, x, config))
        .collect();
    let starts_charged = chains.len().min(config.budget);
    let anneal_limit = config.budget - config.polish_reserve().min(config.budget - starts_charged);

    // Local search first: a compass search from the box's centre, before
    // the start grid, so that a good answer does not wait for the grid's
    // evaluations (it may use the whole budget; the grid then gets what
    // is left).
    if stop.load(Ordering::SeqCst) {
        return Err(interrupted(&search));
    }
    let early_on = config.improvements.local_search && config.polish.early_points > 0;
    let mut early: Vec<Compass> = Vec::new();
    if early_on {
        let centre = space.centre();
        if let Some(looked) = search
            .lookup(std::slice::from_ref(&centre), config.budget)?
            .pop()
        {
            let f = looked.evaluation.f;
            search.note(Phase::EarlyPolish, 0, None, &centre, &looked, f);
            if f.is_finite() {
                early.push(Compass::new(centre, f, config.polish.early_step));
                let min_step = config.polish.early_min_step;
                let (budget, phase) = (config.budget, Phase::EarlyPolish);
                run_compass(&mut search, &mut early, 0, stop, budget, min_step, phase)?;
            }
        }
    }

    // Round 0: the start points.
    if stop.load(Ordering::SeqCst) {
        return Err(interrupted(&search));
    }
    let mut temperature = config.initial_temperature;
    let points: Vec<Vec<f64>> = chains.iter().map(|c| c.start_point().to_vec()).collect();
    let answers = search.lookup(&points, anneal_limit)?;
    for (chain, looked) in chains.iter_mut().zip(&answers) {
        chain.set_start_value(looked.evaluation.f);
        let (i, f) = (chain.index, chain.f);
        search.note(Phase::Start, i, Some(temperature), &points[i], looked, f);
    }
    search.report(Phase::Start);

    // Then from the best start points, if the grid found better than
    // the search from the centre.
    let probe_f = early.first().map_or(f64::INFINITY, |c| c.f);
    let best_start = chains.iter().map(|c| c.f).fold(f64::INFINITY, f64::min);
    if early_on && best_start < probe_f {
        let more = early_polish(&mut search, &chains, stop, config.budget, early.len())?;
        early.extend(more);
    }

    // Annealing rounds; a stage is `chain_length` rounds.
    let (mut stages, mut rounds_in_stage) = (0usize, 0usize);
    let (mut stage_proposed, mut stage_accepted) = (0usize, 0usize);
    let mut uphill: Vec<f64> = Vec::new();
    let memetic = config.improvements.local_search && config.polish.in_anneal;
    let mut anneal_polish: Vec<Compass> = Vec::new();
    let mut last_memetic = search.ledger.counts.evaluations;
    let mut rounds = 0usize;
    let mut pruned = !(config.prune.enabled && chains.len() > config.prune.keep);
    let anneal_stop = loop {
        if stop.load(Ordering::SeqCst) {
            return Err(interrupted(&search));
        }
        if temperature < config.min_temperature {
            break StopReason::MinTemperature;
        }
        // No ranking while every chain has failed: the cut waits for a
        // finite value.
        if !pruned && rounds >= config.prune.rounds && chains.iter().any(|c| c.best_f().is_finite())
        {
            prune(&mut chains, config.prune.keep);
            pruned = true;
        }
        let active: Vec<usize> = (0..chains.len())
            .filter(|&c| chains[c].started && !chains[c].pruned)
            .collect();
        if active.is_empty() || search.ledger.counts.evaluations >= anneal_limit {
            break StopReason::Budget;
        }
        let done = search.ledger.counts.evaluations;
        if config.stop.stalled(config.budget, done, search.last_gain) {
            break StopReason::Stalled;
        }
        let points: Vec<Vec<f64>> = active
            .iter()
            .map(|&c| chains[c].propose(space, config.step_size, config.neighbourhood))
            .collect();
        let answers = search.lookup(&points, anneal_limit)?;
        let cut = answers.len() < active.len();
        let gain_before = search.last_gain;
        for (k, looked) in answers.iter().enumerate() {
            let chain = &mut chains[active[k]];
            let rise = looked.evaluation.f - chain.f;
            if rise > 0.0 && rise.is_finite() {
                uphill.push(rise);
            }
            let accepted = chain.decide(points[k].clone(), looked.evaluation.f, temperature);
            stage_proposed += 1;
            stage_accepted += usize::from(accepted);
            let f = chain.f;
            search.note(
                Phase::Anneal,
                active[k],
                Some(temperature),
                &points[k],
                looked,
                f,
            );
        }
        search.report(Phase::Anneal);
        if cut {
            break StopReason::Budget;
        }
        if memetic {
            let since = search.ledger.counts.evaluations - last_memetic;
            let period = config.polish.anneal_period;
            let from = if search.last_gain != gain_before {
                // The new best point, and the chain whose proposal it was.
                search.best.as_ref().and_then(|b| {
                    let k = points[..answers.len()].iter().position(|x| *x == b.x)?;
                    Some((active[k], b.x.clone(), b.f))
                })
            } else if period > 0 && since >= period {
                // The active chain with the lowest current value, unless it
                // sits where a search ended.
                active
                    .iter()
                    .filter(|&&c| chains[c].f.is_finite())
                    .min_by(|&&a, &&b| chains[a].f.total_cmp(&chains[b].f).then(a.cmp(&b)))
                    .filter(|&&c| !anneal_polish.iter().any(|s: &Compass| s.x == chains[c].x))
                    .map(|&c| (c, chains[c].x.clone(), chains[c].f))
            } else {
                None
            };
            if let Some((c, x, f)) = from {
                let done =
                    anneal_compass(&mut search, x, f, stop, anneal_limit, anneal_polish.len())?;
                chains[c].relocate(done.x.clone(), done.f);
                anneal_polish.push(done);
                last_memetic = search.ledger.counts.evaluations;
            } else if period > 0 && since >= period {
                last_memetic = search.ledger.counts.evaluations;
            }
        }
        rounds += 1;
        rounds_in_stage += 1;
        if rounds_in_stage == config.chain_length {
            let done = search.ledger.counts.evaluations;
            let progress = done as f64 / anneal_limit.max(1) as f64;
            let target =
                target_acceptance(progress, config.initial_acceptance, config.final_acceptance);
            temperature = next_temperature(
                temperature,
                config.cooling_factor,
                stage_accepted,
                stage_proposed,
                target,
                config.improvements.adaptive,
                &mut uphill,
            );
            stages += 1;
            (rounds_in_stage, stage_proposed, stage_accepted) = (0, 0, 0);
            uphill.clear();
        }
    };

    let (anneal_end, last_gain) = (search.ledger.counts.evaluations, search.last_gain);
    let (polish, polish_stop) = if config.improvements.local_search {
        polish(&mut search, &early, stop)?
    } else {
        (Vec::new(), StopReason::Skipped)
    };
    let run_stop = if search.ledger.counts.evaluations >= config.budget {
        StopReason::Budget
    } else {
        StopReason::Converged
    };

    Ok(AnnealResult {
        best: search.best.clone(),
        counts: search.ledger.counts,
        anneal_stop,
        polish_stop,
        final_temperature: temperature,
        stages,
        chains: chains.iter().map(Chain::summary).collect(),
        polish: polish.iter().map(Compass::summary).collect(),
        early_polish: early.iter().map(Compass::summary).collect(),
        anneal_polish: anneal_polish.iter().map(Compass::summary).collect(),
        stop: run_stop,
        last_gain,
        anneal_end,
        elite: search
            .elite
            .as_ref()
            .map(EliteArchive::points)
            .unwrap_or_default(),
        config: config.clone(),
        history: search.history,
        session: search.ledger.session,
    })
}

/// Improvement 3 early: compass searches from the best
/// `polish.early_points` start points (lowest f, then lowest index),
/// within `limit` evaluations.
fn early_polish(
    search: &mut Search<'_, '_>,
    chains: &[Chain],
    stop: &AtomicBool,
    limit: usize,
    first_index: usize,
) -> Result<Vec<Compass>, AnnealError> {
    let p = &search.config.polish;
    let mut order: Vec<&Chain> = chains.iter().filter(|c| c.f.is_finite()).collect();
    order.sort_by(|a, b| a.f.total_cmp(&b.f).then(a.index.cmp(&b.index)));
    let mut searches: Vec<Compass> = order
        .iter()
        .take(p.early_points)
        .map(|c| Compass::new(c.start_point().to_vec(), c.f, p.early_step))
        .collect();
    let min_step = p.early_min_step;
    run_compass(
        search,
        &mut searches,
        first_index,
        stop,
        limit,
        min_step,
        Phase::EarlyPolish,
    )?;
    Ok(searches)
}

/// Keep the `keep` started chains with the lowest best values (ties: the
/// lower index), each going on from its best point; stop the others.
fn prune(chains: &mut [Chain], keep: usize) {
    let mut order: Vec<usize> = (0..chains.len()).filter(|&c| chains[c].started).collect();
    order.sort_by(|&a, &b| {
        chains[a]
            .best_f()
            .total_cmp(&chains[b].best_f())
            .then(a.cmp(&b))
    });
    for (rank, &c) in order.iter().enumerate() {
        if rank < keep {
            chains[c].return_to_best();
        } else {
            chains[c].pruned = true;
        }
    }
}

/// Improvement 3 inside annealing: a compass search from `x` (value `f`)
/// for at most `polish.anneal_evaluations` evaluations (and within
/// `limit`), run after a round that lowered the best value (from the new
/// best point) or every `polish.anneal_period` evaluations (from the best
/// current chain point); the chain moves to where it ends.
fn anneal_compass(
    search: &mut Search<'_, '_>,
    x: Vec<f64>,
    f: f64,
    stop: &AtomicBool,
    limit: usize,
    index: usize,
) -> Result<Compass, AnnealError> {
    let p = &search.config.polish;
    let cap = (search.ledger.counts.evaluations + p.anneal_evaluations).min(limit);
    let mut one = [Compass::new(x, f, p.anneal_step)];
    let min_step = p.anneal_min_step;
    run_compass(
        search,
        &mut one,
        index,
        stop,
        cap,
        min_step,
        Phase::AnnealPolish,
    )?;
    let [done] = one;
    Ok(done)
}

/// The final local-search phase: compass searches from the best elite
/// points (or from the best point without memory), polled together each
/// round. A point an early search left converged starts at twice its
/// final step, as that search had already tried every larger one.
fn polish(
    search: &mut Search<'_, '_>,
    early: &[Compass],
    stop: &AtomicBool,
) -> Result<(Vec<Compass>, StopReason), AnnealError> {
    let config = search.config;
    let seeds: Vec<(Vec<f64>, f64)> = match &search.elite {
        Some(elite) => elite
            .points()
            .into_iter()
            .take(config.polish.points)
            .map(|p| (p.x, p.f))
            .collect(),
        None => search.best.iter().map(|b| (b.x.clone(), b.f)).collect(),
    };
    let mut searches: Vec<Compass> = seeds
        .into_iter()
        .map(|(x, f)| {
            let step = early
                .iter()
                .find(|e| e.converged && e.x == x)
                .map_or(config.polish.initial_step, |e| {
                    (2.0 * e.step).min(config.polish.initial_step)
                });
            Compass::new(x, f, step)
        })
        .collect();
    let min_step = config.polish.min_step;
    let reason = run_compass(
        search,
        &mut searches,
        0,
        stop,
        config.budget,
        min_step,
        Phase::Polish,
    )?;
    Ok((searches, reason))
}

/// Poll every unconverged search in one batch per round until all have
/// converged (step below `min_step`) or `limit` evaluations are charged.
fn run_compass(
    search: &mut Search<'_, '_>,
    searches: &mut [Compass],
    // History numbers the searches from here.
    first_index: usize,
    stop: &AtomicBool,
    limit: usize,
    min_step: f64,
    phase: Phase,
) -> Result<StopReason, AnnealError> {
    let space = search.space;
    let reason = loop {
        if stop.load(Ordering::SeqCst) {
            return Err(AnnealError::Interrupted {
                evaluations: search.ledger.counts.evaluations,
            });
        }
        let mut polls: Vec<(usize, Vec<Vec<f64>>)> = Vec::new();
        for (i, s) in searches.iter_mut().enumerate() {
            if s.converged {
                continue;
            }
            let stencil = s.stencil(space);
            if stencil.is_empty() {
                s.converged = true;
            } else {
                polls.push((i, stencil));
            }
        }
        if polls.is_empty() {
            break StopReason::Converged;
        }
        if search.ledger.counts.evaluations >= limit {
            break StopReason::Budget;
        }
        let points: Vec<Vec<f64>> = polls.iter().flat_map(|(_, p)| p.iter().cloned()).collect();
        let answers = search.lookup(&points, limit)?;
        let cut = answers.len() < points.len();
        let mut offset = 0;
        for (i, stencil) in &polls {
            let got = answers.len().saturating_sub(offset).min(stencil.len());
            let mine = &answers[offset..offset + got];
            let values: Vec<f64> = mine.iter().map(|l| l.evaluation.f).collect();
            let s = &mut searches[*i];
            if got > 0 {
                s.update(stencil, &values, got == stencil.len(), min_step);
            }
            let current = s.f;
            for (k, looked) in mine.iter().enumerate() {
                search.note(phase, first_index + *i, None, &stencil[k], looked, current);
            }
            offset += stencil.len();
            if got < stencil.len() {
                break;
            }
        }
        merge(space, searches);
        search.report(phase);
        if cut {
            break StopReason::Budget;
        }
    };
    Ok(reason)
}

/// Searches heading into the same basin: one whose point lies within its
/// own step of a point at least as good (ties: the lower index) of another
/// search stops there, as its next polls would only repeat that search's.
fn merge(space: &SearchBox, searches: &mut [Compass]) {
    for j in 0..searches.len() {
        if searches[j].converged {
            continue;
        }
        let into = (0..searches.len()).find(|&i| {
            let (a, b) = (&searches[i], &searches[j]);
            i != j
                && (a.f < b.f || (a.f == b.f && i < j))
                && space.scaled_distance(&a.x, &b.x) <= b.step
        });
        if let Some(i) = into {
            searches[j].converged = true;
            searches[j].merged_into = Some(i);
        }
    }
}

/// Minimise a plain function over `space` with `threads` workers (one if
/// parallel evaluation is switched off), keeping nothing on disk.
pub fn minimize<F: Fn(&[f64]) -> f64 + Sync>(
    f: &F,
    space: &SearchBox,
    config: &AnnealConfig,
    threads: usize,
) -> Result<AnnealResult, AnnealError> {
    let n = if config.improvements.parallel {
        threads.max(1)
    } else {
        1
    };
    let mut pool =
        WorkerPool::new((0..n).map(|_| FnWorker(f)).collect()).map_err(AnnealError::Worker)?;
    let stop = AtomicBool::new(false);
    anneal(
        space,
        config,
        &mut pool,
        &mut NoStore,
        RunControl {
            stop: &stop,
            progress: None,
        },
    )
}

//! [`Ledger`]: answers the search's lookups from memory, the store or the
//! workers, and keeps the budget.
//!
//! A lookup is a *cache hit* when the study has already evaluated that
//! exact point (or an earlier point of the same batch is that point): it is
//! free. Every other lookup is *charged* one evaluation of the budget, and
//! its value comes from the store (an earlier session's journal) or is
//! computed by the workers. Which lookups are charged depends only on the
//! sequence of points, never on the store, so a resumed study charges and
//! decides exactly as an uninterrupted one.

use std::collections::HashMap;
use std::sync::atomic::AtomicBool;

use super::engine::AnnealError;
use super::evaluation::{Evaluation, Key, key_of};
use super::memory::EvaluationStore;
use super::pool::BatchEvaluator;
use super::result::{Counts, SessionStats};

/// The answer to one lookup.
pub(crate) struct Looked {
    pub(crate) evaluation: Evaluation,
    pub(crate) cached: bool,
}

enum Source {
    Memory(Evaluation),
    SameBatch(usize),
    Store(Evaluation),
    Compute(usize),
}

pub(crate) struct Ledger<'a> {
    /// The study's memory (`None` with memory switched off).
    memory: Option<HashMap<Key, Evaluation>>,
    store: &'a mut dyn EvaluationStore,
    evaluator: &'a mut dyn BatchEvaluator,
    stop: &'a AtomicBool,
    pub(crate) counts: Counts,
    pub(crate) session: SessionStats,
}

impl<'a> Ledger<'a> {
    pub(crate) fn new(
        memory: bool,
        store: &'a mut dyn EvaluationStore,
        evaluator: &'a mut dyn BatchEvaluator,
        stop: &'a AtomicBool,
    ) -> Ledger<'a> {
        let workers = evaluator.workers();
        Ledger {
            memory: memory.then(HashMap::new),
            store,
            evaluator,
            stop,
            counts: Counts::default(),
            session: SessionStats {
                workers,
                ..SessionStats::default()
            },
        }
    }

    /// Look up `points` in order while the charged evaluations stay within
    /// `limit`; returns the answers for the leading points that fit.
    pub(crate) fn lookup(
        &mut self,
        points: &[Vec<f64>],
        limit: usize,
    ) -> Result<Vec<Looked>, AnnealError> {
        let mut plan = Vec::with_capacity(points.len());
        let mut to_compute: Vec<Vec<f64>> = Vec::new();
        let mut in_batch: HashMap<Key, usize> = HashMap::new();
        let mut charged = self.counts.evaluations;
        for (i, x) in points.iter().enumerate() {
            let key = key_of(x);
            if let Some(memory) = &self.memory {
                if let Some(e) = memory.get(&key) {
                    plan.push(Source::Memory(e.clone()));
                    continue;
                }
                if let Some(&j) = in_batch.get(&key) {
                    plan.push(Source::SameBatch(j));
                    continue;
                }
            }
            if charged >= limit {
                break;
            }
            charged += 1;
            let source = match self.store.lookup(&key) {
                Some(e) => Source::Store(e),
                None => {
                    to_compute.push(x.clone());
                    Source::Compute(to_compute.len() - 1)
                }
            };
            if self.memory.is_some() {
                in_batch.insert(key, i);
            }
            plan.push(source);
        }

        let computed = if to_compute.is_empty() {
            Vec::new()
        } else {
            let store = &mut *self.store;
            let result = self
                .evaluator
                .evaluate_batch(&to_compute, self.stop, &mut |i, e| {
                    store.record(&to_compute[i], e)
                });
            let synced = store.checkpoint();
            let computed = result?;
            synced?;
            computed
        };
        self.session.computed += computed.len();

        let mut answers: Vec<Looked> = Vec::with_capacity(plan.len());
        for (i, source) in plan.into_iter().enumerate() {
            let (evaluation, cached) = match source {
                Source::Memory(e) => (e, true),
                Source::SameBatch(j) => (answers[j].evaluation.clone(), true),
                Source::Store(e) => {
                    self.session.from_store += 1;
                    (e, false)
                }
                Source::Compute(k) => (computed[k].clone(), false),
            };
            self.counts.lookups += 1;
            if cached {
                self.counts.cache_hits += 1;
            } else {
                self.counts.evaluations += 1;
                if evaluation.is_failure() {
                    self.counts.failed += 1;
                }
                if let Some(memory) = &mut self.memory {
                    memory.insert(key_of(&points[i]), evaluation.clone());
                }
            }
            answers.push(Looked { evaluation, cached });
        }
        Ok(answers)
    }
}

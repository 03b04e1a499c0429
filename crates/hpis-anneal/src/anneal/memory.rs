//! Improvement 4, memory: the persistent [`EvaluationStore`] (the journal
//! implements it) and the [`EliteArchive`] of diverse good points.

use super::evaluation::{Evaluation, Key};
use super::result::ElitePoint;
use super::space::SearchBox;

/// Why a store could not record or look up an evaluation.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct StoreError(pub String);

/// Evaluations kept outside the run (for example an append-only journal on
/// disk), so an interrupted study can resume and a finished one is not
/// recomputed. A store only supplies values: whether a point is charged to
/// the budget is decided by the study itself, so a store never changes the
/// course of a search.
pub trait EvaluationStore {
    /// The stored evaluation of this exact point, if any.
    fn lookup(&self, key: &Key) -> Option<Evaluation>;

    /// Keep a new evaluation. Called as soon as it is computed, before the
    /// search uses it.
    fn record(&mut self, x: &[f64], evaluation: &Evaluation) -> Result<(), StoreError>;

    /// Called after each batch (e.g. to sync a file to disk).
    fn checkpoint(&mut self) -> Result<(), StoreError> {
        Ok(())
    }
}

/// A store that keeps nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoStore;

impl EvaluationStore for NoStore {
    fn lookup(&self, _: &Key) -> Option<Evaluation> {
        None
    }

    fn record(&mut self, _: &[f64], _: &Evaluation) -> Result<(), StoreError> {
        Ok(())
    }
}

/// Up to `size` good points, pairwise at least `separation` apart (largest
/// coordinate difference as a fraction of its range). A new point enters
/// unless an archived point within the radius is at least as good; it then
/// evicts the worse points within its radius, and the worst point drops out
/// when the archive is full. So the archive keeps one representative per
/// basin rather than many copies of the best point.
pub(crate) struct EliteArchive {
    size: usize,
    separation: f64,
    /// Sorted by `f`, then by the order of discovery.
    entries: Vec<(f64, usize, Vec<f64>)>,
    discovered: usize,
}

impl EliteArchive {
    pub(crate) fn new(size: usize, separation: f64) -> EliteArchive {
        EliteArchive {
            size,
            separation,
            entries: Vec::new(),
            discovered: 0,
        }
    }

    pub(crate) fn offer(&mut self, space: &SearchBox, x: &[f64], f: f64) {
        if !f.is_finite() {
            return;
        }
        let near = |e: &(f64, usize, Vec<f64>)| space.scaled_distance(&e.2, x) <= self.separation;
        if self.entries.iter().any(|e| near(e) && e.0 <= f) {
            return;
        }
        self.entries.retain(|e| !near(e));
        self.discovered += 1;
        let entry = (f, self.discovered, x.to_vec());
        let at = self
            .entries
            .partition_point(|e| (e.0, e.1) < (entry.0, entry.1));
        self.entries.insert(at, entry);
        self.entries.truncate(self.size);
    }

    /// The archived points, best first.
    pub(crate) fn points(&self) -> Vec<ElitePoint> {
        self.entries
            .iter()
            .map(|(f, _, x)| ElitePoint {
                x: x.clone(),
                f: *f,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_one_point_per_basin() {
        let space = SearchBox::unnamed(&[(0.0, 1.0)]).unwrap();
        let mut a = EliteArchive::new(3, 0.05);
        a.offer(&space, &[0.50], 3.0);
        a.offer(&space, &[0.51], 2.0); // replaces 0.50
        a.offer(&space, &[0.52], 2.5); // dominated by 0.51
        a.offer(&space, &[0.10], 1.0);
        a.offer(&space, &[0.90], 5.0);
        a.offer(&space, &[0.70], 4.0); // full: 0.90 drops out
        a.offer(&space, &[0.30], f64::INFINITY);
        let p = a.points();
        let xs: Vec<f64> = p.iter().map(|e| e.x[0]).collect();
        assert_eq!(xs, [0.10, 0.51, 0.70]);
    }
}

//! Improvement 5, parallel evaluation: a [`WorkerPool`] evaluates a batch
//! of points on its workers, one thread per worker (each worker owns its
//! evaluation state, e.g. one FMU instance, made once and reused).
//!
//! Points are handed out in index order to whichever worker is free, and
//! each result is stored at its point's index, so the batch's results do
//! not depend on the number of workers or on timing, as long as a worker's
//! result depends only on the point (an FMU worker resets its instance
//! between runs). [`WorkerPool::map`] runs any other jobs on the same
//! workers the same way.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::thread;

use super::evaluation::Evaluation;
use super::memory::StoreError;

/// A failure after which no further evaluation makes sense (say the FMU
/// returned `fmi2Fatal`). It aborts the study. An ordinary failed
/// evaluation is an [`Evaluation::failed`] instead, and the search goes on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct WorkerFailure(pub String);

/// Evaluates the objective at one point at a time.
pub trait Worker: Send {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure>;
}

/// A plain function as a worker.
pub struct FnWorker<'f, F>(pub &'f F);

impl<F: Fn(&[f64]) -> f64 + Sync> Worker for FnWorker<'_, F> {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
        Ok(Evaluation::value((self.0)(x)))
    }
}

/// Why a batch did not complete.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("interrupted")]
    Interrupted,
    #[error(transparent)]
    Worker(#[from] WorkerFailure),
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// Evaluates batches of points.
pub trait BatchEvaluator {
    /// Evaluate every point. `on_done(i, &e)` runs on the calling thread as
    /// soon as point `i` is done (in any order); an error from it stops the
    /// batch. Once `stop` is set no new point is started, the points
    /// already running finish (and are passed to `on_done`), and the batch
    /// ends with [`BatchError::Interrupted`].
    fn evaluate_batch(
        &mut self,
        points: &[Vec<f64>],
        stop: &AtomicBool,
        on_done: &mut dyn FnMut(usize, &Evaluation) -> Result<(), StoreError>,
    ) -> Result<Vec<Evaluation>, BatchError>;

    /// Number of workers.
    fn workers(&self) -> usize;
}

/// One thread per worker, for the duration of each batch.
pub struct WorkerPool<W> {
    workers: Vec<W>,
}

impl<W> WorkerPool<W> {
    /// A pool of these workers (at least one).
    pub fn new(workers: Vec<W>) -> Result<WorkerPool<W>, WorkerFailure> {
        if workers.is_empty() {
            return Err(WorkerFailure(
                "a worker pool needs at least one worker".into(),
            ));
        }
        Ok(WorkerPool { workers })
    }

    pub fn into_workers(self) -> Vec<W> {
        self.workers
    }
}

impl<W: Send> WorkerPool<W> {
    /// `work(worker, job)` for every job, one thread per worker: jobs are
    /// handed out in index order to whichever worker is free, and the
    /// results come back in job order (so they do not depend on the number
    /// of workers as long as a result depends only on its job).
    pub fn map<J, R, F>(&mut self, jobs: &[J], work: F) -> Vec<R>
    where
        J: Sync,
        R: Send,
        F: Fn(&mut W, &J) -> R + Sync,
    {
        if self.workers.len() == 1 || jobs.len() <= 1 {
            let worker = &mut self.workers[0];
            return jobs.iter().map(|j| work(worker, j)).collect();
        }
        let next = AtomicUsize::new(0);
        let mut results: Vec<Option<R>> = (0..jobs.len()).map(|_| None).collect();
        thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            for worker in self.workers.iter_mut().take(jobs.len()) {
                let (tx, next, work) = (tx.clone(), &next, &work);
                scope.spawn(move || {
                    loop {
                        let i = next.fetch_add(1, Ordering::SeqCst);
                        if i >= jobs.len() || tx.send((i, work(worker, &jobs[i]))).is_err() {
                            break;
                        }
                    }
                });
            }
            drop(tx);
            for (i, r) in rx {
                results[i] = Some(r);
            }
        });
        results
            .into_iter()
            .map(|r| r.expect("every job ran: a panicking job ends the scope first"))
            .collect()
    }
}

fn guarded<W: Worker>(worker: &mut W, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
    match catch_unwind(AssertUnwindSafe(|| worker.evaluate(x))) {
        Ok(r) => r,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(WorkerFailure(format!("an evaluation panicked: {message}")))
        }
    }
}

impl<W: Worker> BatchEvaluator for WorkerPool<W> {
    fn evaluate_batch(
        &mut self,
        points: &[Vec<f64>],
        stop: &AtomicBool,
        on_done: &mut dyn FnMut(usize, &Evaluation) -> Result<(), StoreError>,
    ) -> Result<Vec<Evaluation>, BatchError> {
        let n = points.len();
        let mut results: Vec<Option<Evaluation>> = vec![None; n];
        if self.workers.len() == 1 || n <= 1 {
            let worker = &mut self.workers[0];
            for (i, x) in points.iter().enumerate() {
                if stop.load(Ordering::SeqCst) {
                    return Err(BatchError::Interrupted);
                }
                let e = guarded(worker, x)?;
                on_done(i, &e)?;
                results[i] = Some(e);
            }
        } else {
            let next = AtomicUsize::new(0);
            let abort = AtomicBool::new(false);
            let mut first_error: Option<BatchError> = None;
            thread::scope(|scope| {
                let (tx, rx) = mpsc::channel();
                for worker in self.workers.iter_mut().take(n) {
                    let (tx, next, abort) = (tx.clone(), &next, &abort);
                    scope.spawn(move || {
                        loop {
                            if stop.load(Ordering::SeqCst) || abort.load(Ordering::SeqCst) {
                                break;
                            }
                            let i = next.fetch_add(1, Ordering::SeqCst);
                            if i >= n {
                                break;
                            }
                            let r = guarded(worker, &points[i]);
                            let failed = r.is_err();
                            if tx.send((i, r)).is_err() || failed {
                                abort.store(true, Ordering::SeqCst);
                                break;
                            }
                        }
                    });
                }
                drop(tx);
                for (i, r) in rx {
                    match r {
                        Ok(e) => {
                            if first_error.is_none()
                                && let Err(err) = on_done(i, &e)
                            {
                                first_error = Some(err.into());
                                abort.store(true, Ordering::SeqCst);
                            }
                            results[i] = Some(e);
                        }
                        Err(failure) => {
                            first_error.get_or_insert(failure.into());
                            abort.store(true, Ordering::SeqCst);
                        }
                    }
                }
            });
            if let Some(e) = first_error {
                return Err(e);
            }
        }
        results
            .into_iter()
            .collect::<Option<Vec<_>>>()
            .ok_or(BatchError::Interrupted)
    }

    fn workers(&self) -> usize {
        self.workers.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_returns_results_in_job_order_from_every_worker() {
        for workers in [1, 3] {
            let mut pool = WorkerPool::new(vec![0usize; workers]).unwrap();
            let jobs: Vec<u64> = (0..20).collect();
            let out = pool.map(&jobs, |runs: &mut usize, j: &u64| {
                *runs += 1;
                j * j
            });
            assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
            assert_eq!(pool.into_workers().iter().sum::<usize>(), 20);
        }
    }
}

//! [`StudyStore`]: the journal as the search's store, logging each failed
//! evaluation with its reason (the FMU's error and log lines).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::PathBuf;

use crate::anneal::{Evaluation, EvaluationStore, Key, StoreError};
use crate::journal::Journal;

/// Called with each failed point and the reason.
pub type FailureHook<'a> = &'a dyn Fn(&[f64], &str);

pub(crate) struct StudyStore<'a> {
    pub(crate) journal: &'a mut Journal,
    pub(crate) names: Vec<String>,
    pub(crate) failures_path: PathBuf,
    failures: Option<File>,
    pub(crate) on_failure: Option<FailureHook<'a>>,
}

impl<'a> StudyStore<'a> {
    pub(crate) fn new(
        journal: &'a mut Journal,
        names: Vec<String>,
        failures_path: PathBuf,
        on_failure: Option<FailureHook<'a>>,
    ) -> StudyStore<'a> {
        StudyStore {
            journal,
            names,
            failures_path,
            failures: None,
            on_failure,
        }
    }

    fn log_failure(&mut self, x: &[f64], reason: &str) -> Result<(), StoreError> {
        if let Some(hook) = self.on_failure {
            hook(x, reason);
        }
        let path = &self.failures_path;
        let io = |e: std::io::Error| StoreError(format!("{}: {e}", path.display()));
        if self.failures.is_none() {
            let file = OpenOptions::new()
                .create(true)
                .append(true)
                .open(path)
                .map_err(io)?;
            self.failures = Some(file);
        }
        let point: Vec<String> = self
            .names
            .iter()
            .zip(x)
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        let line = format!("{}: {}\n", point.join(", "), reason.replace('\n', "\n    "));
        if let Some(file) = &mut self.failures {
            file.write_all(line.as_bytes()).map_err(io)?;
        }
        Ok(())
    }
}

impl EvaluationStore for StudyStore<'_> {
    fn lookup(&self, key: &Key) -> Option<Evaluation> {
        self.journal.lookup(key)
    }

    fn record(&mut self, x: &[f64], evaluation: &Evaluation) -> Result<(), StoreError> {
        self.journal.record(x, evaluation)?;
        if let Some(reason) = &evaluation.failure {
            self.log_failure(x, reason)?;
        }
        Ok(())
    }

    fn checkpoint(&mut self) -> Result<(), StoreError> {
        self.journal.checkpoint()
    }
}

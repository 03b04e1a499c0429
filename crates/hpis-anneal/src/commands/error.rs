//! [`StudyError`]: why `optimize` or `simulate` stopped, with the exit
//! code the command line uses.

use std::path::PathBuf;

use crate::anneal::AnnealError;
use crate::journal::JournalError;

#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The request cannot work (bad names, values, bounds, settings).
    #[error("{0}")]
    Invalid(String),
    /// The FMU cannot be opened.
    #[error("{0}")]
    Open(fmi2_import::Error),
    /// The FMU failed outside a candidate's evaluation (instantiation, a
    /// plain simulation).
    #[error("{0}")]
    Fmi(fmi2_import::Error),
    #[error(transparent)]
    Journal(#[from] JournalError),
    #[error("{0}")]
    Baseline(String),
    #[error("cannot write {path}: {source}")]
    Output {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "interrupted after {evaluations} evaluations; they are kept in {}: run the same \
         command again to resume",
        journal.display()
    )]
    Interrupted {
        evaluations: usize,
        journal: PathBuf,
    },
    #[error("{0}")]
    Search(AnnealError),
}

impl StudyError {
    /// 2: refused input; 130: interrupted; 1: failed while running.
    pub fn exit_code(&self) -> i32 {
        match self {
            StudyError::Invalid(_) | StudyError::Open(_) => 2,
            StudyError::Journal(
                JournalError::Mismatch { .. }
                | JournalError::NotAJournal { .. }
                | JournalError::Locked { .. },
            ) => 2,
            StudyError::Interrupted { .. } => 130,
            _ => 1,
        }
    }
}

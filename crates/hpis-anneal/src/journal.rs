//! [`Journal`]: the append-only evaluation journal of a study.
//!
//! One JSON object per line. The first line is the header, naming the
//! format and the study's *identity* (for an FMU study: the FMU's GUID and
//! every setting that determines the objective's values). Every other line
//! is one evaluation: `{"x":[...],"f":...,"terms":[...],"failure":...}`
//! (`f` is `null` for a failure), or a named one such as the baseline run:
//! `{"name":"baseline",...}`. Numbers are written in shortest round-trip
//! form and read back exactly, so a value from the journal is bit-identical
//! to the one computed.
//!
//! Each line is written with one `write` call as soon as its evaluation
//! is done, before the search uses it, so a run stopped by Ctrl-C or
//! `kill -9` loses at most the evaluations still running. (The file is
//! also synced to disk after a batch if a second has passed since the last
//! sync, and when the journal is closed, which bounds what an OS crash or
//! power cut can take.) A last line cut short by a kill is dropped
//! (and the file truncated to the last whole line) when the journal is
//! reopened; a damaged line anywhere else is an error. Reopening a journal
//! whose identity differs from the study's is refused, so results of
//! different objectives never mix. An open journal holds an exclusive
//! lock on its file, so a second process that opens it is refused with a
//! clear message instead of interleaving its lines.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::anneal::{Evaluation, EvaluationStore, Key, StoreError, key_of};

const FORMAT: &str = "hpis-anneal-journal";
const VERSION: u32 = 1;
/// Least time between two syncs of the file after a batch.
const SYNC_INTERVAL: Duration = Duration::from_secs(1);

#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    #[error("journal {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not an hpis-anneal journal: {reason}")]
    NotAJournal { path: PathBuf, reason: String },
    #[error(
        "journal {path} was written for a different study, so its evaluations cannot be reused:\n  {}\n\
         Use another --journal (or --out) for this study, or delete the journal to start over.",
        .differences.join("\n  ")
    )]
    Mismatch {
        path: PathBuf,
        differences: Vec<String>,
    },
    #[error(
        "journal {path}, line {line}: {reason} (the file is damaged; it is not repaired automatically)"
    )]
    Corrupt {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    #[error(
        "journal {path} is in use by another process (another run with the same --journal or \
         --out?): two runs writing one journal would mix their lines. Wait for it to finish, or \
         use another journal"
    )]
    Locked { path: PathBuf },
}

#[derive(Serialize, Deserialize)]
struct Header {
    format: String,
    version: u32,
    identity: Value,
}

#[derive(Serialize, Deserialize)]
struct Line {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    x: Option<Vec<f64>>,
    f: Option<f64>,
    #[serde(default)]
    terms: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    failure: Option<String>,
}

impl Line {
    fn new(name: Option<&str>, x: Option<&[f64]>, e: &Evaluation) -> Line {
        Line {
            name: name.map(str::to_owned),
            x: x.map(<[f64]>::to_vec),
            f: e.f.is_finite().then_some(e.f),
            terms: e.terms.clone(),
            failure: e.failure.clone(),
        }
    }

    fn evaluation(&self) -> Evaluation {
        Evaluation {
            f: self.f.unwrap_or(f64::INFINITY),
            terms: self.terms.clone(),
            failure: match (&self.failure, self.f) {
                (None, None) => Some("failed (no reason recorded)".into()),
                (failure, _) => failure.clone(),
            },
        }
    }
}

/// The paths where two JSON values differ, with both sides.
fn differences(path: &str, journal: Option<&Value>, study: Option<&Value>, out: &mut Vec<String>) {
    let show = |v: Option<&Value>| v.map_or_else(|| "nothing".to_owned(), Value::to_string);
    match (journal, study) {
        (Some(Value::Object(a)), Some(Value::Object(b))) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let sub = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                differences(&sub, a.get(k), b.get(k), out);
            }
        }
        (a, b) if a != b => out.push(format!(
            "{path}: the journal has {}, this study has {}",
            show(a),
            show(b)
        )),
        _ => {}
    }
}

/// An open journal: its evaluations in memory, the file open for appending.
pub struct Journal {
    path: PathBuf,
    file: File,
    entries: HashMap<Key, Evaluation>,
    named: HashMap<String, Evaluation>,
    replayed: usize,
    appended: usize,
    repaired_tail: bool,
    last_sync: Instant,
}

impl Drop for Journal {
    fn drop(&mut self) {
        let _ = self.file.sync_data();
    }
}

impl std::fmt::Debug for Journal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Journal")
            .field("path", &self.path)
            .field("entries", &self.entries.len())
            .finish_non_exhaustive()
    }
}

impl Journal {
    /// Open the journal at `path` for a study of this `identity`: replay it
    /// if it exists (refusing another study's journal), else create it.
    pub fn open(path: impl AsRef<Path>, identity: &Value) -> Result<Journal, JournalError> {
        let path = path.as_ref().to_path_buf();
        let io = |source| JournalError::Io {
            path: path.clone(),
            source,
        };
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(&path)
            .map_err(io)?;
        // An exclusive advisory lock for as long as the journal is open (the OS drops it with
        // the process, so a killed run leaves no stale lock), taken before the file is read.
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(JournalError::Locked { path });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        let mut existing = Vec::new();
        std::io::Read::read_to_end(&mut file, &mut existing).map_err(io)?;
        let mut journal = Journal {
            file,
            path: path.clone(),
            entries: HashMap::new(),
            named: HashMap::new(),
            replayed: 0,
            appended: 0,
            repaired_tail: false,
            last_sync: Instant::now(),
        };
        if existing.is_empty() {
            let header = Header {
                format: FORMAT.into(),
                version: VERSION,
                identity: identity.clone(),
            };
            journal.append(&header)?;
            journal.file.sync_data().map_err(io)?;
        } else {
            journal.replay(&existing, identity)?;
        }
        Ok(journal)
    }

    fn replay(&mut self, bytes: &[u8], identity: &Value) -> Result<(), JournalError> {
        let path = self.path.clone();
        let not_journal = |reason: String| JournalError::NotAJournal {
            path: path.clone(),
            reason,
        };
        let text =
            std::str::from_utf8(bytes).map_err(|_| not_journal("it is not UTF-8 text".into()))?;
        let mut lines = text.split_inclusive('\n');
        let first = lines.next().unwrap_or_default();
        let header: Header = serde_json::from_str(first.trim_end())
            .map_err(|e| not_journal(format!("its first line is not a journal header ({e})")))?;
        if header.format != FORMAT || header.version != VERSION {
            return Err(not_journal(format!(
                "its header says format {:?} version {}, expected {FORMAT:?} version {VERSION}",
                header.format, header.version
            )));
        }
        let mut diffs = Vec::new();
        differences("", Some(&header.identity), Some(identity), &mut diffs);
        if !diffs.is_empty() {
            return Err(JournalError::Mismatch {
                path,
                differences: diffs,
            });
        }
        let mut offset = first.len();
        for (i, raw) in lines.enumerate() {
            let number = i + 2;
            let complete = raw.ends_with('\n');
            let parsed = serde_json::from_str::<Line>(raw.trim_end());
            match parsed {
                Ok(line) => {
                    let e = line.evaluation();
                    match (&line.name, &line.x) {
                        (Some(name), _) => {
                            self.named.insert(name.clone(), e);
                        }
                        (None, Some(x)) => {
                            self.entries.insert(key_of(x), e);
                        }
                        (None, None) => {
                            return Err(JournalError::Corrupt {
                                path,
                                line: number,
                                reason: "an entry with neither x nor name".into(),
                            });
                        }
                    }
                    self.replayed += 1;
                    if !complete {
                        // Whole entry, but its newline was lost.
                        self.write_raw(b"\n")?;
                    }
                }
                Err(_) if !complete => {
                    // The last line was cut short (the writer was killed).
                    self.file
                        .set_len(offset as u64)
                        .map_err(|e| JournalError::Io {
                            path: path.clone(),
                            source: e,
                        })?;
                    self.repaired_tail = true;
                }
                Err(e) => {
                    return Err(JournalError::Corrupt {
                        path,
                        line: number,
                        reason: e.to_string(),
                    });
                }
            }
            offset += raw.len();
        }
        Ok(())
    }

    fn write_raw(&mut self, bytes: &[u8]) -> Result<(), JournalError> {
        self.file
            .write_all(bytes)
            .and_then(|()| self.file.flush())
            .map_err(|e| JournalError::Io {
                path: self.path.clone(),
                source: e,
            })
    }

    fn append<T: Serialize>(&mut self, line: &T) -> Result<(), JournalError> {
        let mut text = serde_json::to_string(line).map_err(|e| JournalError::Io {
            path: self.path.clone(),
            source: e.into(),
        })?;
        text.push('\n');
        self.write_raw(text.as_bytes())
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Entries read from the file when it was opened.
    pub fn replayed(&self) -> usize {
        self.replayed
    }

    /// Entries written by this process.
    pub fn appended(&self) -> usize {
        self.appended
    }

    /// Whether a cut-short last line was dropped when opening.
    pub fn repaired_tail(&self) -> bool {
        self.repaired_tail
    }

    /// Distinct points with an evaluation.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// A named evaluation (e.g. `"baseline"`).
    pub fn named(&self, name: &str) -> Option<&Evaluation> {
        self.named.get(name)
    }

    /// Record a named evaluation.
    pub fn record_named(&mut self, name: &str, e: &Evaluation) -> Result<(), JournalError> {
        self.append(&Line::new(Some(name), None, e))?;
        self.appended += 1;
        self.named.insert(name.to_owned(), e.clone());
        self.file.sync_data().map_err(|e| JournalError::Io {
            path: self.path.clone(),
            source: e,
        })
    }

    /// Record the evaluation of `x`.
    pub fn record_point(&mut self, x: &[f64], e: &Evaluation) -> Result<(), JournalError> {
        self.append(&Line::new(None, Some(x), e))?;
        self.appended += 1;
        self.entries.insert(key_of(x), e.clone());
        Ok(())
    }
}

impl EvaluationStore for Journal {
    fn lookup(&self, key: &Key) -> Option<Evaluation> {
        self.entries.get(key).cloned()
    }

    fn record(&mut self, x: &[f64], evaluation: &Evaluation) -> Result<(), StoreError> {
        self.record_point(x, evaluation)
            .map_err(|e| StoreError(e.to_string()))
    }

    fn checkpoint(&mut self) -> Result<(), StoreError> {
        if self.last_sync.elapsed() < SYNC_INTERVAL {
            return Ok(());
        }
        self.last_sync = Instant::now();
        self.file
            .sync_data()
            .map_err(|e| StoreError(format!("journal {}: {e}", self.path.display())))
    }
}

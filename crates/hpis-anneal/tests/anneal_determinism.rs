//! The same seed gives the same search, bit for bit, for any number of
//! threads, and a study interrupted and resumed from its journal gives
//! exactly the result of an uninterrupted one without recomputing
//! anything the journal holds.

mod functions;

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use functions::rastrigin;
use hpis_anneal::anneal::{
    AnnealConfig, AnnealError, AnnealResult, Evaluation, FnWorker, Key, RunControl, SearchBox,
    Worker, WorkerFailure, WorkerPool, anneal, key_of, minimize,
};
use hpis_anneal::journal::Journal;
use serde_json::json;

fn space() -> SearchBox {
    SearchBox::unnamed(&[(-5.12, 5.12); 4]).unwrap()
}

fn config(budget: usize) -> AnnealConfig {
    AnnealConfig {
        budget,
        seed: 42,
        ..AnnealConfig::default()
    }
}

fn to_json(r: &AnnealResult) -> String {
    serde_json::to_string(r).unwrap()
}

#[test]
fn identical_for_1_2_and_4_threads() {
    let runs: Vec<String> = [1, 2, 4]
        .iter()
        .map(|&t| to_json(&minimize(&rastrigin, &space(), &config(4_000), t).unwrap()))
        .collect();
    assert!(runs[0].len() > 100_000, "the JSON holds the full history");
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
}

#[test]
fn another_seed_gives_another_search() {
    let a = minimize(&rastrigin, &space(), &config(1_000), 2).unwrap();
    let mut c = config(1_000);
    c.seed = 43;
    let b = minimize(&rastrigin, &space(), &c, 2).unwrap();
    assert_ne!(a.history, b.history);
}

/// Rastrigin that remembers which points it computed and can raise the
/// stop flag after a number of evaluations (an interruption).
struct Counting<'a> {
    computed: &'a Mutex<Vec<Key>>,
    stop_after: Option<(usize, &'a AtomicUsize, &'a AtomicBool)>,
}

impl Worker for Counting<'_> {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
        self.computed.lock().unwrap().push(key_of(x));
        if let Some((limit, count, stop)) = self.stop_after
            && count.fetch_add(1, Ordering::SeqCst) + 1 >= limit
        {
            stop.store(true, Ordering::SeqCst);
        }
        FnWorker(&rastrigin).evaluate(x)
    }
}

fn journal_path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("anneal_determinism");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn identity() -> serde_json::Value {
    json!({ "function": "rastrigin", "dimension": 4 })
}

/// One session on `journal`; returns the result (or the error) and the
/// points it computed.
fn session(
    journal: &PathBuf,
    config: &AnnealConfig,
    threads: usize,
    stop_after: Option<usize>,
) -> (Result<AnnealResult, AnnealError>, Vec<Key>) {
    let computed = Mutex::new(Vec::new());
    let count = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let workers = (0..threads)
        .map(|_| Counting {
            computed: &computed,
            stop_after: stop_after.map(|n| (n, &count, &stop)),
        })
        .collect();
    let mut pool = WorkerPool::new(workers).unwrap();
    let mut store = Journal::open(journal, &identity()).unwrap();
    let r = anneal(
        &space(),
        config,
        &mut pool,
        &mut store,
        RunControl {
            stop: &stop,
            progress: None,
        },
    );
    drop(pool);
    (r, computed.into_inner().unwrap())
}

fn journal_keys(path: &PathBuf) -> HashSet<Key> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let x: Vec<f64> = serde_json::from_value(v["x"].clone()).unwrap();
            key_of(&x)
        })
        .collect()
}

#[test]
fn interrupted_then_resumed_equals_uninterrupted() {
    let cfg = config(3_000);
    let (reference, _) = session(&journal_path("reference.jsonl"), &cfg, 2, None);
    let reference = reference.unwrap();

    let path = journal_path("interrupted.jsonl");
    let (first, computed_first) = session(&path, &cfg, 2, Some(700));
    match first {
        Err(AnnealError::Interrupted { evaluations }) => assert!(evaluations < 3_000),
        other => panic!("expected an interruption, got {other:?}"),
    }
    // Every evaluation that was computed is in the journal (none lost).
    let before = journal_keys(&path);
    assert!(computed_first.len() >= 700);
    assert_eq!(before.len(), computed_first.len());

    let (second, computed_second) = session(&path, &cfg, 3, None);
    let second = second.unwrap();
    assert_eq!(to_json(&second), to_json(&reference));
    // Nothing the journal held was computed again.
    assert!(computed_second.iter().all(|k| !before.contains(k)));
    assert_eq!(second.session.from_store, before.len());
    assert_eq!(
        second.session.computed + second.session.from_store,
        reference.counts.evaluations
    );

    // A rerun of the finished study computes nothing.
    let (third, computed_third) = session(&path, &cfg, 1, None);
    assert_eq!(to_json(&third.unwrap()), to_json(&reference));
    assert!(computed_third.is_empty());
}

#[test]
fn a_budget_cut_run_resumed_with_the_full_budget_equals_uninterrupted() {
    let cfg = config(2_000);
    let (reference, _) = session(&journal_path("reference-cut.jsonl"), &cfg, 2, None);
    let reference = reference.unwrap();
    let path = journal_path("cut.jsonl");
    let (short, _) = session(&path, &config(500), 2, None);
    assert_eq!(short.unwrap().counts.evaluations, 500);
    let before = journal_keys(&path);
    let (full, computed) = session(&path, &cfg, 4, None);
    let full = full.unwrap();
    assert_eq!(to_json(&full), to_json(&reference));
    assert!(computed.iter().all(|k| !before.contains(k)));
    // The short run is a prefix of the full one's until its final local
    // search, its stop rule (whose patience is a share of the budget) or,
    // once pruning has left one chain, its first cooling stage (the target
    // acceptance falls over the budget): most of its evaluations were
    // reused (318 of 500 measured; 350 or more before pruning).
    assert!(
        full.session.from_store >= 300,
        "{}",
        full.session.from_store
    );
}

/// Sleeps a point-dependent time, so results arrive out of order.
struct Jittery;

impl Worker for Jittery {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
        let jitter = x[0].to_bits() % 4;
        std::thread::sleep(std::time::Duration::from_micros(200 * jitter));
        FnWorker(&rastrigin).evaluate(x)
    }
}

#[test]
fn out_of_order_completion_changes_nothing() {
    let cfg = config(400);
    let run = |threads: usize, name: &str| {
        let mut pool = WorkerPool::new((0..threads).map(|_| Jittery).collect()).unwrap();
        let mut store = Journal::open(journal_path(name), &identity()).unwrap();
        let stop = AtomicBool::new(false);
        let control = RunControl {
            stop: &stop,
            progress: None,
        };
        to_json(&anneal(&space(), &cfg, &mut pool, &mut store, control).unwrap())
    };
    assert_eq!(run(1, "jitter-1.jsonl"), run(4, "jitter-4.jsonl"));
}

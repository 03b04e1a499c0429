//! [`optimize`]: an FMU study from request to result files.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use fmi2_import::Fmu;

use super::error::StudyError;
use super::output::{RunReport, write_outputs};
use super::store::{FailureHook, StudyStore};
use crate::anneal::{
    AnnealConfig, AnnealError, AnnealResult, Evaluation, Progress, RunControl, WorkerPool, anneal,
};
use crate::journal::Journal;
use crate::objective::assign::parse_start_list;
use crate::objective::{FmuWorker, ObjectivePlan, ObjectiveRequest};

/// Everything `hpis-anneal optimize` is asked to do.
#[derive(Debug, Clone)]
pub struct OptimizeRequest {
    pub fmu: PathBuf,
    pub objective: ObjectiveRequest,
    /// `NAME=V1,V2,...` start values of tuned parameters (multi-start).
    pub starts: Vec<String>,
    pub anneal: AnnealConfig,
    /// Worker threads (one FMU instance each); 1 if parallel is off.
    pub threads: usize,
    /// Default: `OUT/journal.jsonl`.
    pub journal: Option<PathBuf>,
    /// Where `result.json`, `convergence.csv`, `run.json` and
    /// `failures.log` go.
    pub out: PathBuf,
}

/// How the caller watches and stops a study.
#[derive(Clone, Copy)]
pub struct Hooks<'a> {
    pub stop: &'a AtomicBool,
    pub progress: Option<&'a dyn Fn(&Progress)>,
    /// Called with each failed candidate and its reason as it happens.
    pub on_failure: Option<FailureHook<'a>>,
}

/// A finished study.
#[derive(Debug)]
pub struct StudyOutcome {
    pub result: AnnealResult,
    pub plan: ObjectivePlan,
    pub baseline: Option<Vec<f64>>,
    pub report: RunReport,
    pub result_path: PathBuf,
    pub convergence_path: PathBuf,
}

/// The start lists by dimension.
fn explicit_starts(
    plan: &ObjectivePlan,
    lists: &[String],
    multistart: bool,
) -> Result<Vec<Option<Vec<f64>>>, StudyError> {
    if lists.is_empty() {
        return Ok(Vec::new());
    }
    if !multistart {
        return Err(StudyError::Invalid(
            "--start NAME=V1,V2,... gives multi-start values, but --no-multistart switches \
             multi-start off; drop one of them"
                .into(),
        ));
    }
    let names = plan.parameter_names();
    let mut explicit = vec![None; names.len()];
    for s in lists {
        let (name, values) = parse_start_list(s).map_err(StudyError::Invalid)?;
        let i = names.iter().position(|n| *n == name).ok_or_else(|| {
            StudyError::Invalid(format!(
                "--start {s:?}: {name:?} is not a tuned parameter (tuned: {})",
                names.join(", ")
            ))
        })?;
        if explicit[i].is_some() {
            return Err(StudyError::Invalid(format!(
                "--start gives values for {name:?} twice"
            )));
        }
        explicit[i] = Some(values);
    }
    Ok(explicit)
}

fn remove_stale(path: &Path) -> Result<(), StudyError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(StudyError::Output {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// The baseline's term values: from the journal, or run once and journaled.
fn baseline_values(
    plan: &ObjectivePlan,
    journal: &mut Journal,
    worker: &mut FmuWorker,
) -> Result<Option<Vec<f64>>, StudyError> {
    if plan.baseline.is_none() {
        return Ok(None);
    }
    if let Some(e) = journal.named("baseline")
        && !e.is_failure()
        && e.terms.len() == plan.terms.len()
    {
        return Ok(Some(e.terms.clone()));
    }
    let values = worker.run_baseline().map_err(StudyError::Baseline)?;
    let f = plan.combine(&values, Some(&values));
    journal.record_named("baseline", &Evaluation::with_terms(f, values.clone()))?;
    Ok(Some(values))
}

/// Run the study `req` describes and write its result files.
pub fn optimize(req: &OptimizeRequest, hooks: Hooks<'_>) -> Result<StudyOutcome, StudyError> {
    let started = Instant::now();
    let fmu = Fmu::open(&req.fmu).map_err(StudyError::Open)?;
    let plan = ObjectivePlan::new(&fmu, &req.objective).map_err(StudyError::Invalid)?;
    let space = plan.search_box();
    let mut config = req.anneal.clone();
    config.starts.explicit = explicit_starts(&plan, &req.starts, config.improvements.multistart)?;
    config
        .validate(&space)
        .map_err(|e| StudyError::Invalid(e.to_string()))?;
    if req.threads == 0 {
        return Err(StudyError::Invalid("--threads must be at least 1".into()));
    }

    std::fs::create_dir_all(&req.out).map_err(|e| StudyError::Output {
        path: req.out.clone(),
        source: e,
    })?;
    let journal_path = req
        .journal
        .clone()
        .unwrap_or_else(|| req.out.join("journal.jsonl"));
    let mut journal = Journal::open(&journal_path, &plan.identity())?;
    let replayed = journal.replayed();
    let result_path = req.out.join("result.json");
    let convergence_path = req.out.join("convergence.csv");
    remove_stale(&result_path)?;
    remove_stale(&convergence_path)?;

    let workers_wanted = if config.improvements.parallel {
        req.threads
    } else {
        1
    };
    let shared_plan = Arc::new(plan.clone());
    let mut workers = (0..workers_wanted)
        .map(|i| {
            FmuWorker::new(
                Arc::clone(&fmu),
                Arc::clone(&shared_plan),
                format!("worker-{i}"),
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(StudyError::Fmi)?;
    let baseline = baseline_values(&plan, &mut journal, &mut workers[0])?;
    if let Some(values) = &baseline {
        let values = Arc::new(values.clone());
        for w in &mut workers {
            w.set_baseline(Arc::clone(&values));
        }
    }
    let mut pool = WorkerPool::new(workers).map_err(|e| StudyError::Invalid(e.0))?;

    let names = plan.parameter_names();
    let result = {
        let mut store = StudyStore::new(
            &mut journal,
            names,
            req.out.join("failures.log"),
            hooks.on_failure,
        );
        anneal(
            &space,
            &config,
            &mut pool,
            &mut store,
            RunControl {
                stop: hooks.stop,
                progress: hooks.progress,
            },
        )
    };
    let result = match result {
        Ok(r) => r,
        Err(AnnealError::Interrupted { evaluations }) => {
            return Err(StudyError::Interrupted {
                evaluations,
                journal: journal_path,
            });
        }
        Err(e) => return Err(StudyError::Search(e)),
    };

    let report = RunReport {
        fmu: req.fmu.clone(),
        journal: journal_path,
        threads: req.threads,
        workers: result.session.workers,
        computed: result.session.computed,
        from_journal: result.session.from_store,
        journal_entries_replayed: replayed,
        journal_tail_repaired: journal.repaired_tail(),
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    write_outputs(&req.out, &plan, baseline.as_deref(), &result, &report)?;
    Ok(StudyOutcome {
        result,
        plan,
        baseline,
        report,
        result_path,
        convergence_path,
    })
}

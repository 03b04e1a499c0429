//! The result files of a study.
//!
//! * `result.json`: the best point and its terms, the baseline, every
//!   setting, which improvements were on, the counts, the chains, the
//!   local searches and the elite archive. It is a function of the FMU, the
//!   settings and the seed alone: bit-identical for any number of threads
//!   and for a resumed study (no paths, times or thread counts in it).
//! * `convergence.csv`: the full history, one row per lookup.
//! * `run.json`: what this session did (threads, evaluations computed or
//!   taken from the journal, wall time).
//!
//! Each file is written to a temporary name and renamed into place.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{Value, json};

use super::error::StudyError;
use crate::anneal::AnnealResult;
use crate::objective::ObjectivePlan;
use crate::objective::assign::value_json;

/// What one session of a study did (`run.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub fmu: PathBuf,
    pub journal: PathBuf,
    pub threads: usize,
    pub workers: usize,
    /// Evaluations simulated in this session.
    pub computed: usize,
    /// Charged evaluations answered by the journal.
    pub from_journal: usize,
    pub journal_entries_replayed: usize,
    pub journal_tail_repaired: bool,
    pub wall_seconds: f64,
}

fn write_atomically(path: &Path, text: &str) -> Result<(), StudyError> {
    let err = |e| StudyError::Output {
        path: path.to_path_buf(),
        source: e,
    };
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// `v` in its shortest round-trip form, in scientific notation when it is
/// very small or very large (Rust's `{}` never uses an exponent).
pub fn format_f64(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

fn number(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The `result.json` document.
pub fn result_json(plan: &ObjectivePlan, baseline: Option<&[f64]>, r: &AnnealResult) -> Value {
    let names = plan.parameter_names();
    let named = |x: &[f64]| -> Value {
        Value::Object(
            names
                .iter()
                .zip(x)
                .map(|(n, v)| (n.clone(), json!(v)))
                .collect(),
        )
    };
    let best = r.best.as_ref().map(|b| {
        let terms: Vec<Value> = plan
            .terms
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let value = b.terms.get(k).copied().unwrap_or(f64::NAN);
                let base = baseline.map(|v| v[k]);
                json!({
                    "term": t.to_string(),
                    "weight": t.weight,
                    "value": number(value),
                    "baseline": base.map(number),
                    "ratio": base.map(|bv| number(value / bv)),
                })
            })
            .collect();
        json!({ "x": named(&b.x), "f": number(b.f), "terms": terms, "lookup": b.lookup })
    });
    let baseline = baseline.map(|values| {
        let overrides: serde_json::Map<String, Value> = plan
            .baseline
            .iter()
            .flatten()
            .map(|(n, v)| (n.clone(), value_json(v)))
            .collect();
        let terms: Vec<Value> = plan
            .terms
            .iter()
            .zip(values)
            .map(|(t, v)| json!({ "term": t.to_string(), "value": v }))
            .collect();
        json!({ "overrides": overrides, "terms": terms })
    });
    let chains: Vec<Value> = r
        .chains
        .iter()
        .map(|c| {
            json!({
                "start": named(&c.start),
                "start_f": number(c.start_f),
                "best": named(&c.best_x),
                "best_f": number(c.best_f),
                "final": named(&c.final_x),
                "final_f": number(c.final_f),
                "proposals": c.proposals,
                "accepted": c.accepted,
            })
        })
        .collect();
    let compass = |p: &crate::anneal::PolishSummary| {
        json!({
            "start": named(&p.start_x),
            "start_f": number(p.start_f),
            "final": named(&p.final_x),
            "final_f": number(p.final_f),
            "final_step": p.final_step,
            "polls": p.polls,
            "converged": p.converged,
            "merged_into": p.merged_into,
        })
    };
    let early_polish: Vec<Value> = r.early_polish.iter().map(compass).collect();
    let anneal_polish: Vec<Value> = r.anneal_polish.iter().map(compass).collect();
    let polish: Vec<Value> = r.polish.iter().map(compass).collect();
    let elite: Vec<Value> = r
        .elite
        .iter()
        .map(|e| json!({ "x": named(&e.x), "f": number(e.f) }))
        .collect();
    let parameters: Vec<Value> = plan
        .parameters
        .iter()
        .map(|(n, lo, hi)| json!({ "name": n, "lower": lo, "upper": hi }))
        .collect();
    json!({
        "format": "hpis-anneal-result",
        "version": 1,
        "best": best,
        "baseline": baseline,
        "improvements": r.config.improvements,
        "counts": r.counts,
        "stop": {
            "run": r.stop,
            "anneal": r.anneal_stop,
            "polish": r.polish_stop,
            "last_gain": r.last_gain,
            "anneal_end": r.anneal_end,
            "why": stop_explanation(r),
        },
        "final_temperature": r.final_temperature,
        "stages": r.stages,
        "settings": {
            "study": plan.identity(),
            "parameters": parameters,
            "search": r.config,
        },
        "chains": chains,
        "early_polish": early_polish,
        "anneal_polish": anneal_polish,
        "polish": polish,
        "elite": elite,
    })
}

/// Why the run ended, in one sentence (result.json and the command line).
pub fn stop_explanation(r: &AnnealResult) -> String {
    use crate::anneal::StopReason;
    let n = r.counts.evaluations;
    let budget = r.config.budget;
    let anneal = match r.anneal_stop {
        StopReason::Stalled => format!(
            "annealing stopped at evaluation {}, {} evaluations after its last gain",
            r.anneal_end,
            r.anneal_end - r.last_gain
        ),
        StopReason::MinTemperature => "annealing reached the minimum temperature".into(),
        StopReason::Budget => "annealing used its share of the budget".into(),
        _ => "no annealing".into(),
    };
    match (r.stop, r.polish_stop) {
        (StopReason::Budget, _) => {
            format!("the budget of {budget} evaluations is spent ({anneal})")
        }
        (_, StopReason::Skipped) => {
            format!("ended after {n} of {budget} evaluations: {anneal}, no local search")
        }
        _ => format!(
            "converged after {n} of {budget} evaluations: {anneal}, then the local search \
             converged"
        ),
    }
}

/// The `convergence.csv` text.
pub fn convergence_csv(r: &AnnealResult) -> String {
    let mut s = String::from(
        "lookup,evaluations,phase,chain,temperature,candidate_f,current_f,best_f,cached\n",
    );
    for h in &r.history {
        let temperature = h.temperature.map(format_f64).unwrap_or_default();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            h.lookup,
            h.evaluations,
            h.phase.name(),
            h.chain,
            temperature,
            format_f64(h.candidate_f),
            format_f64(h.current_f),
            format_f64(h.best_f),
            u8::from(h.cached)
        );
    }
    s
}

/// Write `result.json`, `convergence.csv` and `run.json` into `out`.
pub fn write_outputs(
    out: &Path,
    plan: &ObjectivePlan,
    baseline: Option<&[f64]>,
    r: &AnnealResult,
    report: &RunReport,
) -> Result<(), StudyError> {
    let pretty = |v: &Value| serde_json::to_string_pretty(v).unwrap_or_default() + "\n";
    write_atomically(
        &out.join("result.json"),
        &pretty(&result_json(plan, baseline, r)),
    )?;
    write_atomically(&out.join("convergence.csv"), &convergence_csv(r))?;
    let report = serde_json::to_value(report).unwrap_or(Value::Null);
    write_atomically(&out.join("run.json"), &pretty(&report))
}

//! Plain FMU runs on the optimiser's pieces: one `ReusedInstance` per
//! thread of a `WorkerPool`, settings checked against the FMU by name.

use std::sync::Arc;

use fmi2_import::{Fmu, SimResult, SimSpec, Value};
use hpis_anneal::anneal::WorkerPool;
use hpis_anneal::objective::ReusedInstance;
use hpis_anneal::objective::assign::parse_setting;

use super::published::INDICES;

/// Check `NAME=VALUE` strings against the FMU and type their values.
pub fn typed(fmu: &Fmu, sets: &[String], what: &str) -> Result<Vec<(String, Value)>, String> {
    let mut out: Vec<(String, Value)> = Vec::new();
    for s in sets {
        let (n, v) = parse_setting(fmu, s, what)?;
        if let Some(slot) = out.iter_mut().find(|(m, _)| *m == n) {
            slot.1 = v;
        } else {
            out.push((n, v));
        }
    }
    Ok(out)
}

/// The start value of the FMU's Real variable `name`.
pub fn real_start(fmu: &Fmu, name: &str) -> Result<f64, String> {
    match fmu.variable(name).map_err(|e| e.to_string())?.start {
        Some(Value::Real(v)) => Ok(v),
        _ => Err(format!("the FMU has no Real start value for {name}")),
    }
}

/// A spec: these start values, from 0 to `stop` in steps of `step`.
pub fn spec(values: Vec<(String, Value)>, stop: f64, step: f64, outputs: Vec<String>) -> SimSpec {
    SimSpec {
        start_time: Some(0.0),
        stop_time: Some(stop),
        step_size: Some(step),
        start_values: values,
        outputs,
        ..SimSpec::default()
    }
}

/// One FMU instance, reset between runs (made anew if the reset fails).
pub struct Runner(ReusedInstance);

impl Runner {
    pub fn new(fmu: &Arc<Fmu>, name: &str) -> Result<Runner, String> {
        ReusedInstance::new(Arc::clone(fmu), name.to_owned())
            .map(Runner)
            .map_err(|e| e.to_string())
    }

    pub fn run(&mut self, spec: &SimSpec) -> Result<SimResult, String> {
        self.0.run(spec).map_err(|e| e.to_string())
    }

    /// The six RMS values at the end of a run of `spec` (its outputs are
    /// replaced by the six RMS outputs, plus `extra`).
    pub fn rms(&mut self, spec: &SimSpec, extra: &[&str]) -> Result<(Vec<f64>, Vec<f64>), String> {
        let mut spec = spec.clone();
        spec.outputs = INDICES.iter().map(|i| i.rms.to_owned()).collect();
        spec.outputs.extend(extra.iter().map(|s| s.to_string()));
        spec.record = false;
        let r = self.run(&spec)?;
        let get = |n: &str| {
            r.value(n)
                .and_then(Value::as_f64)
                .ok_or_else(|| format!("no value of {n}"))
        };
        let rms = INDICES
            .iter()
            .map(|i| get(i.rms))
            .collect::<Result<Vec<_>, _>>()?;
        let more = extra
            .iter()
            .map(|n| get(n))
            .collect::<Result<Vec<_>, _>>()?;
        Ok((rms, more))
    }
}

/// `threads` runners named `{prefix}-{i}`.
pub fn runners(fmu: &Arc<Fmu>, threads: usize, prefix: &str) -> Result<Vec<Runner>, String> {
    (0..threads.max(1))
        .map(|i| Runner::new(fmu, &format!("{prefix}-{i}")))
        .collect()
}

/// Run `jobs` on `threads` runners, results in job order.
pub fn parallel<J: Sync, R: Send>(
    fmu: &Arc<Fmu>,
    threads: usize,
    jobs: &[J],
    work: &(dyn Fn(&mut Runner, &J) -> R + Sync),
) -> Result<Vec<R>, String> {
    let mut pool = WorkerPool::new(runners(fmu, threads, "job")?).map_err(|e| e.0)?;
    Ok(pool.map(jobs, work))
}

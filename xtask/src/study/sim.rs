//! Plain FMU runs through the importer (`hpis_anneal::fmi`): one reusable
//! instance per thread, settings checked against the FMU by name.

use std::sync::Arc;

use hpis_anneal::fmi::{self, Fmu, Instance, SimResult, SimSpec, Value};
use hpis_anneal::objective::assign::parse_setting;

use super::paper::INDICES;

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

/// The six running-RMS output names.
pub fn rms_outputs() -> Vec<String> {
    INDICES.iter().map(|i| i.rms.to_owned()).collect()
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
pub struct Runner {
    fmu: Arc<Fmu>,
    name: String,
    inst: Option<Instance>,
    used: bool,
}

impl Runner {
    pub fn new(fmu: &Arc<Fmu>, name: &str) -> Result<Runner, String> {
        let inst = Instance::new(Arc::clone(fmu), name, false).map_err(|e| e.to_string())?;
        Ok(Runner {
            fmu: Arc::clone(fmu),
            name: name.to_owned(),
            inst: Some(inst),
            used: false,
        })
    }

    pub fn run(&mut self, spec: &SimSpec) -> Result<SimResult, String> {
        if self.used
            && let Some(inst) = &self.inst
            && inst.reset().is_err()
        {
            self.inst = None;
        }
        let inst = match self.inst.take() {
            Some(i) => i,
            None => Instance::new(Arc::clone(&self.fmu), &self.name, false)
                .map_err(|e| e.to_string())?,
        };
        self.used = true;
        let r = fmi::run(&inst, spec).map_err(|e| e.to_string());
        self.inst = Some(inst);
        r
    }

    /// The six RMS values at the end of a run of `spec` (its outputs are
    /// replaced by the six RMS outputs, plus `extra`).
    pub fn rms(&mut self, spec: &SimSpec, extra: &[&str]) -> Result<(Vec<f64>, Vec<f64>), String> {
        let mut spec = spec.clone();
        spec.outputs = rms_outputs();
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

/// Run `jobs` on `threads` runners, results in job order.
pub fn parallel<J: Sync, R: Send>(
    fmu: &Arc<Fmu>,
    threads: usize,
    jobs: &[J],
    work: &(dyn Fn(&mut Runner, &J) -> R + Sync),
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<R>, String> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..jobs.len()).map(|_| None).collect());
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for t in 0..threads.max(1) {
            let (next, results, errors) = (&next, &results, &errors);
            s.spawn(move || {
                let mut runner = match Runner::new(fmu, &format!("job-{t}")) {
                    Ok(r) => r,
                    Err(e) => {
                        errors.lock().unwrap().push(e);
                        return;
                    }
                };
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= jobs.len() {
                        break;
                    }
                    let r = work(&mut runner, &jobs[i]);
                    results.lock().unwrap()[i] = Some(r);
                    on_done();
                }
            });
        }
    });
    let errors = errors.into_inner().unwrap();
    if let Some(e) = errors.first() {
        return Err(e.clone());
    }
    Ok(results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect())
}

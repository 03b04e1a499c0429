//! [`FmuWorker`]: evaluates candidates on one FMU instance of its own.
//!
//! The instance is a [`ReusedInstance`]: reset before every run after the
//! first, so each run's result depends on the candidate alone. A run that
//! fails (any FMU error) is a failed evaluation carrying the error and the
//! FMU's log lines; `fmi2Fatal` aborts the study, since no instance of the
//! FMU may be used after it.

use std::sync::Arc;

use fmi2_import::{Error, Fmu, Status};

use super::instance::{ReusedInstance, RunFailure};
use super::plan::ObjectivePlan;
use crate::anneal::{Evaluation, Worker, WorkerFailure};

pub struct FmuWorker {
    plan: Arc<ObjectivePlan>,
    /// Term values of the baseline run (baseline mode only).
    baseline: Option<Arc<Vec<f64>>>,
    instance: ReusedInstance,
}

fn is_fatal(e: &Error) -> bool {
    matches!(e, Error::FmuFatal { .. }) || e.status() == Some(Status::Fatal.into())
}

impl FmuWorker {
    /// A worker with its own instance, named `name` (instantiated now).
    pub fn new(fmu: Arc<Fmu>, plan: Arc<ObjectivePlan>, name: String) -> Result<FmuWorker, Error> {
        Ok(FmuWorker {
            plan,
            baseline: None,
            instance: ReusedInstance::new(fmu, name)?,
        })
    }

    /// Use these baseline term values to normalise (baseline mode).
    pub fn set_baseline(&mut self, values: Arc<Vec<f64>>) {
        self.baseline = Some(values);
    }

    /// The baseline run's term values.
    pub fn run_baseline(&mut self) -> Result<Vec<f64>, String> {
        let spec = self.plan.baseline_spec();
        let r = self
            .instance
            .run(&spec)
            .map_err(|e| format!("the baseline run failed: {e}"))?;
        let values = self
            .plan
            .measure(&r)
            .map_err(|e| format!("the baseline run failed: {e}"))?;
        self.plan.check_baseline(&values)?;
        Ok(values)
    }
}

impl Worker for FmuWorker {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
        let spec = self.plan.candidate_spec(x);
        let plan = Arc::clone(&self.plan);
        let point = || {
            let names = plan.parameter_names();
            let parts: Vec<String> = names
                .iter()
                .zip(x)
                .map(|(n, v)| format!("{n}={v}"))
                .collect();
            parts.join(", ")
        };
        match self.instance.run(&spec) {
            Ok(r) => match self.plan.measure(&r) {
                Ok(values) => {
                    let f = self
                        .plan
                        .combine(&values, self.baseline.as_deref().map(|b| &b[..]));
                    Ok(Evaluation::with_terms(f, values))
                }
                Err(why) => Ok(Evaluation::failed(why)),
            },
            Err(RunFailure::Simulation(e)) if is_fatal(&e) => Err(WorkerFailure(format!(
                "the FMU failed fatally at {}: {e}",
                point()
            ))),
            Err(RunFailure::Simulation(e)) => Ok(Evaluation::failed(e.to_string())),
            Err(RunFailure::NoInstance(e)) => Err(WorkerFailure(format!(
                "cannot get a usable FMU instance after a failed reset: {e}"
            ))),
        }
    }
}

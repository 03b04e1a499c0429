//! [`FmuWorker`]: evaluates candidates on one FMU instance of its own.
//!
//! The instance is made once; before every run after the first it is
//! reset with `fmi2Reset` (and made anew only if the reset fails), so each
//! run starts from the same state and its result depends on the candidate
//! alone. A run that fails (any FMU error) is a failed evaluation carrying
//! the error and the FMU's log lines; `fmi2Fatal` aborts the study, since
//! no instance of the FMU may be used after it.

use std::sync::Arc;

use super::plan::ObjectivePlan;
use crate::anneal::{Evaluation, Worker, WorkerFailure};
use crate::fmi::{self, Error, Fmu, Instance, SimSpec, Status};

pub struct FmuWorker {
    fmu: Arc<Fmu>,
    plan: Arc<ObjectivePlan>,
    /// Term values of the baseline run (baseline mode only).
    baseline: Option<Arc<Vec<f64>>>,
    name: String,
    instance: Option<Instance>,
    needs_reset: bool,
}

/// Why a run did not finish.
enum RunFailure {
    /// The simulation of the candidate failed (a failed evaluation).
    Simulation(Error),
    /// No usable instance (the FMU's problem, not the candidate's).
    NoInstance(Error),
}

fn is_fatal(e: &Error) -> bool {
    matches!(e, Error::FmuFatal { .. }) || e.status() == Some(Status::Fatal)
}

impl FmuWorker {
    /// A worker with its own instance, named `name` (instantiated now).
    pub fn new(fmu: Arc<Fmu>, plan: Arc<ObjectivePlan>, name: String) -> Result<FmuWorker, Error> {
        let instance = Instance::new(Arc::clone(&fmu), &name, false)?;
        Ok(FmuWorker {
            fmu,
            plan,
            baseline: None,
            name,
            instance: Some(instance),
            needs_reset: false,
        })
    }

    /// Use these baseline term values to normalise (baseline mode).
    pub fn set_baseline(&mut self, values: Arc<Vec<f64>>) {
        self.baseline = Some(values);
    }

    /// The worker's instance, reset if it was used (made anew if the reset
    /// fails). An error here is the FMU's, not the candidate's.
    fn fresh_instance(&mut self) -> Result<Instance, Error> {
        if self.needs_reset
            && let Some(inst) = &self.instance
            && inst.reset().is_err()
        {
            self.instance = None;
        }
        let inst = match self.instance.take() {
            Some(inst) => inst,
            None => Instance::new(Arc::clone(&self.fmu), &self.name, false)?,
        };
        self.needs_reset = true;
        Ok(inst)
    }

    /// Run `spec` on a fresh instance.
    fn run(&mut self, spec: &SimSpec) -> Result<fmi::SimResult, RunFailure> {
        let inst = self.fresh_instance().map_err(RunFailure::NoInstance)?;
        let result = fmi::run(&inst, spec).map_err(RunFailure::Simulation);
        self.instance = Some(inst);
        result
    }

    /// The baseline run's term values.
    pub fn run_baseline(&mut self) -> Result<Vec<f64>, String> {
        let spec = self.plan.baseline_spec();
        let r = self.run(&spec).map_err(|e| {
            let (RunFailure::Simulation(e) | RunFailure::NoInstance(e)) = e;
            format!("the baseline run failed: {e}")
        })?;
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
        match self.run(&spec) {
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

//! [`ReusedInstance`]: one FMU instance for run after run.
//!
//! The instance is made once; before every run after the first it is
//! reset with `fmi2Reset` (and made anew only if the reset fails), so each
//! run starts from the same state and its result depends on its
//! [`SimSpec`] alone.

use std::sync::Arc;

use fmi2_import::{Error, Fmu, Instance, SimResult, SimSpec};

/// Why a run did not finish.
#[derive(Debug)]
pub enum RunFailure {
    /// The simulation failed (the run's problem).
    Simulation(Error),
    /// No usable instance (the FMU's problem, not the run's).
    NoInstance(Error),
}

impl RunFailure {
    pub fn error(&self) -> &Error {
        let (RunFailure::Simulation(e) | RunFailure::NoInstance(e)) = self;
        e
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error().fmt(f)
    }
}

pub struct ReusedInstance {
    fmu: Arc<Fmu>,
    name: String,
    instance: Option<Instance>,
    needs_reset: bool,
}

impl ReusedInstance {
    /// An instance of `fmu` named `name`, instantiated now.
    pub fn new(fmu: Arc<Fmu>, name: String) -> Result<ReusedInstance, Error> {
        let instance = Instance::new(Arc::clone(&fmu), &name, false)?;
        Ok(ReusedInstance {
            fmu,
            name,
            instance: Some(instance),
            needs_reset: false,
        })
    }

    /// The instance, reset if it was used (made anew if the reset fails).
    fn fresh(&mut self) -> Result<Instance, Error> {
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

    /// Run `spec` from the instance's initial state.
    pub fn run(&mut self, spec: &SimSpec) -> Result<SimResult, RunFailure> {
        let inst = self.fresh().map_err(RunFailure::NoInstance)?;
        let result = fmi2_import::run(&inst, spec).map_err(RunFailure::Simulation);
        self.instance = Some(inst);
        result
    }
}

//! [`simulate`]: one run of an FMU with settings, returning final values.

use std::path::PathBuf;

use fmi2_import::{Fmu, SimSpec, Value, run};

use super::error::StudyError;
use crate::objective::assign::{parse_setting, variable};

#[derive(Debug, Clone, Default)]
pub struct SimulateRequest {
    pub fmu: PathBuf,
    /// `NAME=VALUE`.
    pub sets: Vec<String>,
    /// Variables to report (default: every output).
    pub outputs: Vec<String>,
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
}

/// Simulate and return `(name, final value)` per requested variable.
pub fn simulate(req: &SimulateRequest) -> Result<Vec<(String, Value)>, StudyError> {
    let fmu = Fmu::open(&req.fmu).map_err(StudyError::Open)?;
    let mut spec = SimSpec::new();
    spec.start_time = req.start;
    spec.stop_time = req.stop;
    spec.step_size = req.step;
    for s in &req.sets {
        let (name, value) = parse_setting(&fmu, s, "--set").map_err(StudyError::Invalid)?;
        if spec.start_values.iter().any(|(n, _)| *n == name) {
            return Err(StudyError::Invalid(format!(
                "{name:?} is given twice in --set"
            )));
        }
        spec.start_values.push((name, value));
    }
    if req.outputs.is_empty() {
        spec.outputs = fmu
            .model_description()
            .variables
            .iter()
            .filter(|v| v.causality == fmi2_import::Causality::Output)
            .map(|v| v.name.clone())
            .collect();
    } else {
        for name in &req.outputs {
            variable(&fmu, name).map_err(|e| StudyError::Invalid(format!("--output: {e}")))?;
        }
        spec.outputs = req.outputs.clone();
    }
    let de = fmu.model_description().default_experiment;
    if spec.stop_time.or(de.stop_time).is_none() {
        return Err(StudyError::Invalid(
            "no stop time: give --stop (the FMU's DefaultExperiment has no stopTime)".into(),
        ));
    }
    if spec.step_size.or(de.step_size).is_none() {
        return Err(StudyError::Invalid(
            "no communication step: give --step (the FMU's DefaultExperiment has no stepSize)"
                .into(),
        ));
    }
    let inst = fmu
        .instantiate("simulate", false)
        .map_err(StudyError::Fmi)?;
    let r = run(&inst, &spec).map_err(|e| match e {
        fmi2_import::Error::InvalidArgument(m) => StudyError::Invalid(m),
        other => StudyError::Fmi(other),
    })?;
    Ok(r.names.into_iter().zip(r.final_values).collect())
}

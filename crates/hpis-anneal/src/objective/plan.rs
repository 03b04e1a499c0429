//! [`ObjectivePlan`]: an FMU study's objective, checked against the FMU.

use std::collections::BTreeMap;

use fmi2_import::{Causality, Fmu, SimResult, SimSpec, Value, VariableType};
use serde_json::json;

use super::assign::{causality_name, parse_setting, parse_tuned, value_json, variable};
use super::terms::{Penalty, Statistic, Term, combine};
use crate::anneal::SearchBox;

/// Simulation times as given (unset: the FMU's DefaultExperiment).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimTimes {
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    /// Seconds after the start before `rms:` terms begin to count.
    pub settle: f64,
}

/// The study's objective as the user wrote it.
#[derive(Debug, Clone, Default)]
pub struct ObjectiveRequest {
    /// `NAME=LO:HI` per tuned parameter.
    pub params: Vec<String>,
    /// `NAME=VALUE` fixed for every run.
    pub sets: Vec<String>,
    /// Terms (see [`super::terms`]).
    pub objectives: Vec<String>,
    /// `NAME=VALUE[,NAME=VALUE...]` overrides of the baseline run.
    pub baseline: Vec<String>,
    /// `step:P`, `graded:W` or `none` (default `step:200` with a baseline).
    pub penalty: Option<String>,
    pub times: SimTimes,
}

/// The checked objective: every name resolved, every value typed.
#[derive(Debug, Clone)]
pub struct ObjectivePlan {
    pub model_name: String,
    pub guid: String,
    /// Tuned parameters and their bounds, in order (the order of `x`).
    pub parameters: Vec<(String, f64, f64)>,
    pub fixed: Vec<(String, Value)>,
    pub terms: Vec<Term>,
    /// Overrides of the baseline run (`None`: no baseline mode).
    pub baseline: Option<Vec<(String, Value)>>,
    pub penalty: Penalty,
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub tolerance: Option<f64>,
    pub settle: f64,
    /// The distinct outputs the terms read.
    outputs: Vec<String>,
}

fn duplicate_check<'a>(names: impl Iterator<Item = &'a str>, what: &str) -> Result<(), String> {
    let mut seen = std::collections::HashSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(format!("{n:?} is given twice in {what}"));
        }
    }
    Ok(())
}

fn output_term(fmu: &Fmu, text: &str) -> Result<Term, String> {
    let term = Term::parse(text)?;
    let v = variable(fmu, &term.output).map_err(|e| format!("objective term {text:?}: {e}"))?;
    if v.causality != Causality::Output {
        let outputs: Vec<&str> = fmu
            .model_description()
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.name.as_str())
            .collect();
        let shown = if outputs.len() <= 20 {
            outputs.join(", ")
        } else {
            format!(
                "{}, ... ({} in all)",
                outputs[..20].join(", "),
                outputs.len()
            )
        };
        return Err(format!(
            "objective term {text:?}: {:?} is not an output (its causality is {}); \
             the FMU's outputs are: {shown}",
            v.name,
            causality_name(v.causality)
        ));
    }
    if v.var_type == VariableType::String {
        return Err(format!(
            "objective term {text:?}: {:?} is a String output, not a number",
            v.name
        ));
    }
    Ok(term)
}

impl ObjectivePlan {
    /// Check `req` against `fmu`. Every message says what is wrong and,
    /// where it can, what would be right.
    pub fn new(fmu: &Fmu, req: &ObjectiveRequest) -> Result<ObjectivePlan, String> {
        let md = fmu.model_description();
        if req.params.is_empty() {
            return Err("nothing to tune: give at least one --param NAME=LO:HI".into());
        }
        if req.objectives.is_empty() {
            return Err(
                "no objective: give at least one --objective (e.g. final:NAME or rms:NAME)".into(),
            );
        }
        let parameters = req
            .params
            .iter()
            .map(|p| parse_tuned(fmu, p))
            .collect::<Result<Vec<_>, String>>()?;
        duplicate_check(parameters.iter().map(|p| p.0.as_str()), "--param")?;
        let fixed = req
            .sets
            .iter()
            .map(|s| parse_setting(fmu, s, "--set"))
            .collect::<Result<Vec<_>, String>>()?;
        duplicate_check(fixed.iter().map(|s| s.0.as_str()), "--set")?;
        if let Some((name, _)) = fixed
            .iter()
            .find(|(n, _)| parameters.iter().any(|p| &p.0 == n))
        {
            return Err(format!(
                "{name:?} is both tuned (--param) and fixed (--set); choose one"
            ));
        }
        let terms = req
            .objectives
            .iter()
            .map(|t| output_term(fmu, t))
            .collect::<Result<Vec<_>, String>>()?;
        let baseline = if req.baseline.is_empty() {
            None
        } else {
            let overrides = req
                .baseline
                .iter()
                .flat_map(|list| list.split(','))
                .map(|s| parse_setting(fmu, s.trim(), "--baseline"))
                .collect::<Result<Vec<_>, String>>()?;
            duplicate_check(overrides.iter().map(|s| s.0.as_str()), "--baseline")?;
            Some(overrides)
        };
        let penalty = match (&req.penalty, &baseline) {
            (Some(p), Some(_)) => Penalty::parse(p)?,
            (None, Some(_)) => Penalty::Step(200.0),
            (Some(p), None) if p == "none" => Penalty::None,
            (Some(_), None) => {
                return Err(
                    "--penalty needs --baseline: the penalty compares each term \
                            with the baseline's"
                        .into(),
                );
            }
            (None, None) => Penalty::None,
        };

        let de = md.default_experiment;
        let t = &req.times;
        let start_time = t.start.or(de.start_time).unwrap_or(0.0);
        let stop_time = t
            .stop
            .or(de.stop_time)
            .ok_or("no stop time: give --stop (the FMU's DefaultExperiment has no stopTime)")?;
        let step_size = t.step.or(de.step_size).ok_or(
            "no communication step: give --step (the FMU's DefaultExperiment has no stepSize)",
        )?;
        if !(start_time.is_finite() && stop_time.is_finite() && stop_time > start_time) {
            return Err(format!(
                "the stop time {stop_time} must be after the start time {start_time}"
            ));
        }
        if !(step_size.is_finite() && step_size > 0.0) {
            return Err(format!(
                "the communication step must be > 0, got {step_size}"
            ));
        }
        if !(t.settle.is_finite() && t.settle >= 0.0) {
            return Err(format!("--settle must be >= 0, got {}", t.settle));
        }
        if terms.iter().any(|t| t.statistic == Statistic::Rms)
            && stop_time <= start_time + t.settle + 1e-9 * step_size
        {
            return Err(format!(
                "no communication point after the settle time: --settle {} leaves nothing \
                 of [{start_time}, {stop_time}] for the rms: terms",
                t.settle
            ));
        }
        let mut outputs: Vec<String> = Vec::new();
        for term in &terms {
            if !outputs.contains(&term.output) {
                outputs.push(term.output.clone());
            }
        }
        Ok(ObjectivePlan {
            model_name: md.model_name.clone(),
            guid: md.guid.clone(),
            parameters,
            fixed,
            terms,
            baseline,
            penalty,
            start_time,
            stop_time,
            step_size,
            tolerance: de.tolerance,
            settle: t.settle,
            outputs,
        })
    }

    /// The box of the tuned parameters.
    pub fn search_box(&self) -> SearchBox {
        SearchBox::new(self.parameters.iter().cloned())
            .expect("the parameters were checked when the plan was made")
    }

    pub fn parameter_names(&self) -> Vec<String> {
        self.parameters.iter().map(|p| p.0.clone()).collect()
    }

    fn base_spec(&self) -> SimSpec {
        SimSpec {
            start_time: Some(self.start_time),
            stop_time: Some(self.stop_time),
            step_size: Some(self.step_size),
            tolerance: self.tolerance,
            outputs: self.outputs.clone(),
            record: self.terms.iter().any(|t| t.statistic == Statistic::Rms),
            ..SimSpec::default()
        }
    }

    /// The run of candidate `x`: the fixed values and the tuned ones.
    pub fn candidate_spec(&self, x: &[f64]) -> SimSpec {
        let mut spec = self.base_spec();
        spec.start_values = self.fixed.clone();
        spec.start_values.extend(
            self.parameters
                .iter()
                .zip(x)
                .map(|(p, &v)| (p.0.clone(), Value::Real(v))),
        );
        spec
    }

    /// The baseline run: the fixed values, overridden and extended by the
    /// baseline's (tuned parameters it does not name keep the FMU's start
    /// values).
    pub fn baseline_spec(&self) -> SimSpec {
        let mut spec = self.base_spec();
        let overrides = self.baseline.as_deref().unwrap_or_default();
        spec.start_values = self
            .fixed
            .iter()
            .filter(|(n, _)| !overrides.iter().any(|(o, _)| o == n))
            .cloned()
            .collect();
        spec.start_values.extend(overrides.iter().cloned());
        spec
    }

    /// The value of each term from a finished run.
    pub fn measure(&self, r: &SimResult) -> Result<Vec<f64>, String> {
        let t_settle = self.start_time + self.settle;
        self.terms
            .iter()
            .map(|term| {
                let statistic = match term.statistic {
                    Statistic::Final => r
                        .value(&term.output)
                        .and_then(Value::as_f64)
                        .ok_or_else(|| format!("no final value of {:?}", term.output))?,
                    Statistic::Rms => {
                        let (times, column) = r
                            .time()
                            .zip(r.column(&term.output))
                            .ok_or_else(|| format!("{:?} was not recorded", term.output))?;
                        let eps = 1e-9 * self.step_size;
                        let (sum, n) = times
                            .iter()
                            .zip(column)
                            .filter(|(t, _)| **t > t_settle + eps)
                            .fold((0.0, 0usize), |(s, n), (_, v)| (s + v * v, n + 1));
                        if n == 0 {
                            return Err("no communication point after the settle time".into());
                        }
                        (sum / n as f64).sqrt()
                    }
                };
                let value = term.value(statistic);
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(format!(
                        "term {term} is {value} (the simulation produced a non-finite value)"
                    ))
                }
            })
            .collect()
    }

    /// The objective value of these term values.
    pub fn combine(&self, values: &[f64], baseline: Option<&[f64]>) -> f64 {
        combine(&self.terms, values, baseline, self.penalty)
    }

    /// Check the baseline's term values can normalise.
    pub fn check_baseline(&self, values: &[f64]) -> Result<(), String> {
        for (term, &b) in self.terms.iter().zip(values) {
            if !(b.is_finite() && b > 0.0) {
                return Err(format!(
                    "the baseline's value of term {term} is {b}: the ratio J/J(base) needs a \
                     positive baseline value"
                ));
            }
        }
        Ok(())
    }

    /// Everything that determines `f(x)`: a journal written under another
    /// identity cannot be reused. (Bounds, seed and search settings are not
    /// part of it: they change which points are visited, not their values.)
    pub fn identity(&self) -> serde_json::Value {
        let fixed: BTreeMap<&str, serde_json::Value> = self
            .fixed
            .iter()
            .map(|(n, v)| (n.as_str(), value_json(v)))
            .collect();
        let baseline = self.baseline.as_ref().map(|b| {
            b.iter()
                .map(|(n, v)| (n.as_str(), value_json(v)))
                .collect::<BTreeMap<_, _>>()
        });
        json!({
            "fmu": { "guid": self.guid, "model_name": self.model_name },
            "parameters": self.parameter_names(),
            "fixed": fixed,
            "objective": self.terms.iter().map(Term::to_string).collect::<Vec<_>>(),
            "baseline": baseline,
            "penalty": self.penalty.to_string(),
            "simulation": {
                "start_time": self.start_time,
                "stop_time": self.stop_time,
                "step_size": self.step_size,
                "tolerance": self.tolerance,
                "settle": self.settle,
            },
        })
    }
}

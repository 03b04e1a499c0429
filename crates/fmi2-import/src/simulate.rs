//! A generic fixed-step co-simulation run of one FMU.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::instance::Instance;
use crate::model::{Causality, VariableType};
use crate::raw::LogLine;
use crate::value::Value;

/// What to simulate. Unset times fall back to the FMU's
/// `<DefaultExperiment>` (start time 0 if that is unset too).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimSpec {
    /// Instance name (default "sim").
    pub instance_name: Option<String>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    /// Communication step size `h`.
    pub step_size: Option<f64>,
    /// Passed to `fmi2SetupExperiment` (default: the DefaultExperiment's).
    pub tolerance: Option<f64>,
    /// Values set by name before initialisation (see [`run`]).
    pub start_values: Vec<(String, Value)>,
    /// Variables whose final values are returned (and recorded).
    pub outputs: Vec<String>,
    /// Record `outputs` at every communication point (including the start).
    pub record: bool,
    /// `loggingOn` of `fmi2Instantiate`.
    pub logging_on: bool,
}

impl SimSpec {
    pub fn new() -> SimSpec {
        SimSpec::default()
    }

    pub fn start(mut self, t: f64) -> Self {
        self.start_time = Some(t);
        self
    }

    pub fn stop(mut self, t: f64) -> Self {
        self.stop_time = Some(t);
        self
    }

    pub fn step(mut self, h: f64) -> Self {
        self.step_size = Some(h);
        self
    }

    pub fn tolerance(mut self, tol: f64) -> Self {
        self.tolerance = Some(tol);
        self
    }

    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.instance_name = Some(name.into());
        self
    }

    /// Add a start value (set by name; enumerations accept item names).
    pub fn set(mut self, name: impl Into<String>, value: impl Into<Value>) -> Self {
        self.start_values.push((name.into(), value.into()));
        self
    }

    pub fn output(mut self, name: impl Into<String>) -> Self {
        self.outputs.push(name.into());
        self
    }

    pub fn outputs<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.outputs.extend(names.into_iter().map(Into::into));
        self
    }

    pub fn record(mut self, on: bool) -> Self {
        self.record = on;
        self
    }

    pub fn logging(mut self, on: bool) -> Self {
        self.logging_on = on;
        self
    }
}

/// The outcome of [`simulate`] / [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// The time reached (the stop time).
    pub final_time: f64,
    /// Number of `fmi2DoStep` calls.
    pub steps: u64,
    /// `SimSpec::outputs`, in order.
    pub names: Vec<String>,
    /// Final value of each output, same order as `names`.
    pub final_values: Vec<Value>,
    /// With `record`: the communication points and one column per output
    /// (as f64: Integer/Enumeration exactly, Boolean as 0/1).
    pub series: Option<Series>,
    /// The instance's log lines collected during the run.
    pub log: Vec<LogLine>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    pub time: Vec<f64>,
    pub columns: Vec<Vec<f64>>,
}

impl SimResult {
    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Final value of an output.
    pub fn value(&self, name: &str) -> Option<&Value> {
        self.index(name).map(|i| &self.final_values[i])
    }

    /// Final value of a Real output.
    pub fn real(&self, name: &str) -> Option<f64> {
        self.value(name).and_then(Value::as_real)
    }

    /// Recorded values of an output.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.index(name)?;
        self.series.as_ref().map(|s| s.columns[i].as_slice())
    }

    /// Recorded communication points.
    pub fn time(&self) -> Option<&[f64]> {
        self.series.as_ref().map(|s| s.time.as_slice())
    }
}

/// Instantiate `fmu` and [`run`] `spec` on the new instance.
pub fn simulate(fmu: &Arc<Fmu>, spec: &SimSpec) -> Result<SimResult> {
    let name = spec.instance_name.as_deref().unwrap_or("sim");
    let inst = Instance::new(Arc::clone(fmu), name, spec.logging_on)?;
    run(&inst, spec)
}

/// Run `spec` on a freshly instantiated (or reset) instance:
/// `fmi2SetupExperiment`; start values of non-inputs (state *instantiated*);
/// `fmi2EnterInitializationMode`; start values of inputs;
/// `fmi2ExitInitializationMode`; steps of `h` from start to stop (the last
/// one shorter when stop - start is not a multiple of h); `fmi2Terminate`.
/// `spec.logging_on` is ignored here (it is an instantiation argument).
pub fn run(inst: &Instance, spec: &SimSpec) -> Result<SimResult> {
    let fmu = inst.fmu();
    let de = fmu.model_description().default_experiment;
    let start = spec.start_time.or(de.start_time).unwrap_or(0.0);
    let stop = spec.stop_time.or(de.stop_time).ok_or_else(|| {
        Error::InvalidArgument(
            "no stop time: set SimSpec::stop_time (no DefaultExperiment stopTime)".into(),
        )
    })?;
    let h = spec.step_size.or(de.step_size).ok_or_else(|| {
        Error::InvalidArgument(
            "no step size: set SimSpec::step_size (no DefaultExperiment stepSize)".into(),
        )
    })?;
    if !(start.is_finite() && stop.is_finite() && stop >= start) {
        return Err(Error::InvalidArgument(format!(
            "need finite start <= stop, got start={start}, stop={stop}"
        )));
    }
    if !(h.is_finite() && h > 0.0) {
        return Err(Error::InvalidArgument(format!(
            "step size must be > 0, got {h}"
        )));
    }
    let tolerance = spec.tolerance.or(de.tolerance);

    // Resolve every name before touching the FMU.
    let mut early = Vec::new();
    let mut inputs = Vec::new();
    for (name, value) in &spec.start_values {
        let v = fmu.variable(name)?;
        if !value.fits(v.var_type) {
            return Err(Error::WrongType {
                name: name.clone(),
                actual: v.var_type,
                requested: value.type_name().to_owned(),
            });
        }
        if v.causality == Causality::Input {
            inputs.push((name, value));
        } else {
            early.push((name, value));
        }
    }
    let recorder = Recorder::new(fmu, &spec.outputs, spec.record)?;

    inst.setup_experiment(tolerance, start, Some(stop))?;
    for (name, value) in early {
        inst.set_value(name, value.clone())?;
    }
    inst.enter_initialization_mode()?;
    for (name, value) in inputs {
        inst.set_value(name, value.clone())?;
    }
    inst.exit_initialization_mode()?;

    let mut series = spec.record.then(|| Series {
        time: Vec::new(),
        columns: vec![Vec::new(); spec.outputs.len()],
    });
    if let Some(s) = series.as_mut() {
        recorder.record(inst, start, s)?;
    }

    let eps = 1e-9 * h;
    let n_full = ((stop - start + eps) / h).floor() as u64;
    let mut t = start;
    let mut steps = 0u64;
    let mut advance = |next: f64, t: &mut f64| -> Result<()> {
        inst.do_step(*t, next - *t)?;
        *t = next;
        steps += 1;
        if let Some(s) = series.as_mut() {
            recorder.record(inst, next, s)?;
        }
        Ok(())
    };
    for i in 1..=n_full {
        let next = start + i as f64 * h;
        let next = if (stop - next).abs() <= eps {
            stop
        } else {
            next.min(stop)
        };
        advance(next, &mut t)?;
    }
    if stop - t > eps {
        advance(stop, &mut t)?;
    }

    let final_values = spec
        .outputs
        .iter()
        .map(|n| inst.get_value(n))
        .collect::<Result<Vec<_>>>()?;
    inst.terminate()?;
    Ok(SimResult {
        final_time: t,
        steps,
        names: spec.outputs.clone(),
        final_values,
        series,
        log: inst.drain_log(),
    })
}

/// Value references and series columns of the outputs of one base type.
#[derive(Default)]
struct Group {
    vrs: Vec<u32>,
    cols: Vec<usize>,
}

impl Group {
    fn push(&mut self, vr: u32, col: usize) {
        self.vrs.push(vr);
        self.cols.push(col);
    }

    fn store(&self, values: impl IntoIterator<Item = f64>, s: &mut Series) {
        for (x, &col) in values.into_iter().zip(&self.cols) {
            s.columns[col].push(x);
        }
    }
}

/// Reads the recorded outputs with one FMI call per base type.
#[derive(Default)]
struct Recorder {
    reals: Group,
    integers: Group,
    booleans: Group,
}

impl Recorder {
    fn new(fmu: &Fmu, outputs: &[String], record: bool) -> Result<Recorder> {
        let mut r = Recorder::default();
        for (col, name) in outputs.iter().enumerate() {
            let v = fmu.variable(name)?;
            let vr = v.value_reference;
            match v.var_type {
                VariableType::Real => r.reals.push(vr, col),
                VariableType::Integer | VariableType::Enumeration => r.integers.push(vr, col),
                VariableType::Boolean => r.booleans.push(vr, col),
                VariableType::String if record => {
                    return Err(Error::WrongType {
                        name: name.clone(),
                        actual: VariableType::String,
                        requested: "a numeric type (for recording)".into(),
                    });
                }
                VariableType::String => {}
            }
        }
        Ok(r)
    }

    fn record(&self, inst: &Instance, t: f64, s: &mut Series) -> Result<()> {
        s.time.push(t);
        if !self.reals.vrs.is_empty() {
            self.reals.store(inst.get_real(&self.reals.vrs)?, s);
        }
        if !self.integers.vrs.is_empty() {
            let v = inst.get_integer(&self.integers.vrs)?;
            self.integers.store(v.into_iter().map(f64::from), s);
        }
        if !self.booleans.vrs.is_empty() {
            let v = inst.get_boolean(&self.booleans.vrs)?;
            self.booleans
                .store(v.into_iter().map(|b| if b { 1.0 } else { 0.0 }), s);
        }
        Ok(())
    }
}

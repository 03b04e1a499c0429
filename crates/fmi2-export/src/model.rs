//! What a model must provide to sit behind the generic FMI 2.0 adapter. The adapter does the
//! state machine, pointer checks, value-reference lookup, type/range/permission checks,
//! logging and FMU-state handling; a model only stores values and computes.
//!
//! String variables are constants here: the adapter reads them and refuses to set them.

#![forbid(unsafe_code)]

use crate::vars::{FmiType, VarInfo};
use serde::{Serialize, de::DeserializeOwned};

/// Where the instance is in FMI's state machine (only the states a model needs to know).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    Stepping,
}

/// A model's failure, as the text the adapter logs with fmi2Error.
pub type Failure = String;

/// A model behind the adapter. Its serde form is the payload of a serialized FMU state, so
/// it must hold everything needed to continue exactly where it was.
pub trait Model: Clone + Serialize + DeserializeOwned + 'static {
    /// The GUID of the matching modelDescription.xml.
    const GUID: &'static str;
    /// The model identifier of modelDescription.xml (the shared library's name); it names
    /// the FMU in log lines written before an instance has a name.
    const MODEL_IDENTIFIER: &'static str;
    /// The first 8 bytes of every serialized FMU state of this model.
    const STATE_MAGIC: [u8; 8];
    /// The declared log categories.
    const LOG_CATEGORIES: &'static [&'static str];
    /// Why the model ignores fmi2SetupExperiment's tolerance in Co-Simulation, if it does:
    /// then a defined tolerance is logged as a warning with this reason.
    const TOLERANCE_IGNORED: Option<&'static str> = None;
    /// Whether fmi2Instantiate accepts fmi2ModelExchange: true exactly for a
    /// [`ContinuousModel`] exported with `export_fmi2!(Model, model_exchange)`.
    const MODEL_EXCHANGE: bool = false;

    /// Every variable, in modelDescription order.
    fn variables() -> &'static [VarInfo];
    /// Index into `variables()` of the variable of this FMI type and value reference.
    fn index_of(ty: FmiType, vr: u32) -> Option<usize>;

    /// A model with every variable at its start value.
    fn new() -> Self;
    /// Called right after `new` with whether the instance is for Model Exchange (only a
    /// [`ContinuousModel`] is ever told true).
    fn set_model_exchange(&mut self, _model_exchange: bool) {}

    fn get_real(&mut self, vr: u32, phase: Phase) -> Result<f64, Failure>;
    fn get_integer(&mut self, vr: u32, phase: Phase) -> Result<i32, Failure>;
    fn get_boolean(&mut self, vr: u32, phase: Phase) -> Result<bool, Failure>;
    fn get_string(&mut self, vr: u32) -> Result<&'static str, Failure>;

    /// Values arrive checked against the variable's kind and range, in a phase where the
    /// variable may be set.
    fn set_real(&mut self, vr: u32, v: f64, phase: Phase) -> Result<(), Failure>;
    fn set_integer(&mut self, vr: u32, v: i32, phase: Phase) -> Result<(), Failure>;
    fn set_boolean(&mut self, vr: u32, v: bool, phase: Phase) -> Result<(), Failure>;

    /// fmi2SetRealInputDerivatives for one input.
    fn set_input_derivative(
        &mut self,
        vr: u32,
        order: i32,
        value: f64,
        phase: Phase,
    ) -> Result<(), Failure>;

    /// The arguments of fmi2SetupExperiment, checked (finite; `stop >= start`; tolerance > 0).
    fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>);
    fn exit_initialization(&mut self) -> Result<(), Failure>;
    /// Advances from `t` (the model's own time) to `t + h`. `on_event` receives physical events
    /// as log text, and is `None` when nobody listens (so nothing is formatted).
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        on_event: Option<&mut dyn FnMut(String)>,
    ) -> Result<(), Failure>;
    /// The time of the last successful internal step.
    fn last_successful_time(&self) -> f64;

    /// After deserializing untrusted bytes: rebuild what is not serialized, check the rest,
    /// including that the model is at the state's communication time `time`.
    fn restored(&mut self, time: f64) -> Result<(), Failure>;
}

/// What fmi2NewDiscreteStates reports (FMI 2.0's fmi2EventInfo).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if there is one.
    pub next_event_time: Option<f64>,
}

/// A model that also offers FMI 2.0 Model Exchange: the importer's integrator owns time and
/// the continuous states between events and asks the model for derivatives and event
/// indicators. The adapter checks every call's state, pointers and array lengths first.
pub trait ContinuousModel: Model {
    /// The number of continuous states (`ModelStructure/Derivatives`).
    const STATES: usize;
    /// The number of event indicators (`numberOfEventIndicators`).
    const EVENT_INDICATORS: usize;

    /// fmi2SetTime: the time of the next evaluation.
    fn set_time(&mut self, t: f64) -> Result<(), Failure>;
    /// fmi2SetContinuousStates; `x.len() == STATES`, every value finite.
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Failure>;
    /// fmi2GetContinuousStates into `x` (`STATES` long); also in initialization mode, where
    /// the model may first have to compute them.
    fn continuous_states(&mut self, x: &mut [f64]) -> Result<(), Failure>;
    /// fmi2GetNominalsOfContinuousStates into `x` (`STATES` long).
    fn nominals(&self, x: &mut [f64]);
    /// fmi2GetDerivatives at the current time and states into `dx` (`STATES` long).
    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), Failure>;
    /// fmi2GetEventIndicators into `z` (`EVENT_INDICATORS` long): a sign change between two
    /// evaluations is a state event.
    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), Failure>;
    /// fmi2NewDiscreteStates: the event iteration at the current time. `on_event` as for
    /// [`Model::do_step`].
    fn new_discrete_states(
        &mut self,
        on_event: Option<&mut dyn FnMut(String)>,
    ) -> Result<EventInfo, Failure>;
    /// fmi2CompletedIntegratorStep: an accepted integrator step; whether an event must be
    /// handled now (`enterEventMode`).
    fn completed_integrator_step(&mut self) -> Result<bool, Failure>;
}

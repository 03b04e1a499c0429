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
    /// Why the model ignores fmi2SetupExperiment's tolerance, if it does: then a defined
    /// tolerance is logged as a warning with this reason.
    const TOLERANCE_IGNORED: Option<&'static str> = None;

    /// Every variable, in modelDescription order.
    fn variables() -> &'static [VarInfo];
    /// Index into `variables()` of the variable of this FMI type and value reference.
    fn index_of(ty: FmiType, vr: u32) -> Option<usize>;

    /// A model with every variable at its start value.
    fn new() -> Self;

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

//! One FMU instance behind the C ABI: FMI 2.0's Co-Simulation state machine, logging, and the
//! checks every call gets before the model sees it. Generic over the [`Model`]; safe code
//! (the pointers are unpacked in `abi.rs`).

#![forbid(unsafe_code)]

use crate::abi::callbacks::Logger;
use crate::model::{Model, Phase};
use crate::state::{self, FsmState, Snapshot};
use crate::sys::Status;
use crate::vars::{Causality, FmiType, VarInfo, Variability, settable_while_stepping};
use std::collections::HashSet;
use std::ffi::{CStr, CString};

/// Which states allow which call (FMI 2.0, sections 3.2.3 and 4.2.4). A Co-Simulation instance
/// never enters EventMode or ContinuousTimeMode, a Model Exchange instance never a Step state;
/// the functions of one interface are refused on an instance of the other by [`Interface`].
pub mod allowed {
    use super::FsmState::*;
    const fn mask(states: &[super::FsmState]) -> u16 {
        let mut m = 0;
        let mut i = 0;
        while i < states.len() {
            m |= 1 << (states[i] as u16);
            i += 1;
        }
        m
    }
    pub const SET_DEBUG_LOGGING: u16 = mask(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    // fmi2FreeInstance is allowed in every state, Fatal included, so that a master can at
    // least release the memory: it has no mask.
    pub const SETUP_EXPERIMENT: u16 = mask(&[Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: u16 = mask(&[Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: u16 = mask(&[InitializationMode]);
    pub const TERMINATE: u16 = mask(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
    pub const RESET: u16 = SET_DEBUG_LOGGING;
    pub const GET: u16 = mask(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const SET: u16 = mask(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const FMU_STATE: u16 = SET_DEBUG_LOGGING;
    pub const DIRECTIONAL_DERIVATIVE: u16 = GET;
    pub const SET_INPUT_DERIVATIVES: u16 = mask(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET_OUTPUT_DERIVATIVES: u16 =
        mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const DO_STEP: u16 = mask(&[StepComplete]);
    /// Only in StepInProgress, which this FMU never enters (no asynchronous steps).
    pub const CANCEL_STEP: u16 = 0;
    pub const GET_STATUS: u16 = mask(&[StepComplete, StepFailed, Terminated]);
    // Model Exchange only.
    pub const ENTER_EVENT_MODE: u16 = mask(&[EventMode, ContinuousTimeMode]);
    pub const NEW_DISCRETE_STATES: u16 = mask(&[EventMode]);
    pub const ENTER_CONTINUOUS_TIME_MODE: u16 = mask(&[EventMode]);
    pub const COMPLETED_INTEGRATOR_STEP: u16 = mask(&[ContinuousTimeMode]);
    pub const SET_TIME: u16 = mask(&[EventMode, ContinuousTimeMode]);
    pub const SET_CONTINUOUS_STATES: u16 = mask(&[ContinuousTimeMode]);
    pub const GET_EVENT_INDICATORS: u16 = mask(&[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
    pub const GET_CONTINUOUS_STATES: u16 = GET_EVENT_INDICATORS;
    pub const GET_DERIVATIVES: u16 = mask(&[EventMode, ContinuousTimeMode, Terminated, Error]);
    pub const GET_NOMINALS: u16 = mask(&[
        Instantiated,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ]);
}

/// The interface an instance was instantiated for (fmi2Instantiate's fmuType).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// One instance of model `M`.
pub struct Instance<M: Model> {
    pub(crate) name: CString,
    pub(crate) interface: Interface,
    pub(crate) logger: Logger,
    pub(crate) state: FsmState,
    logging_on: bool,
    /// The declared categories, and whether each is on.
    categories: Vec<(CString, bool)>,
    pub(crate) model: M,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    stop_time: Option<f64>,
    /// FMU states handed out and not yet freed (as addresses): only these are accepted back.
    pub(crate) snapshots: HashSet<usize>,
    /// fmi2GetString's results, valid until the next call on this instance.
    strings: Vec<CString>,
}

const CAT_ERROR: &CStr = c"logStatusError";
const CAT_FATAL: &CStr = c"logStatusFatal";
const CAT_WARNING: &CStr = c"logStatusWarning";
const CAT_DISCARD: &CStr = c"logStatusDiscard";
const CAT_CALLS: &CStr = c"logCalls";
pub(crate) const CAT_EVENTS: &CStr = c"logEvents";

/// A time tolerance: two communication points this close are the same point.
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

impl<M: Model> Instance<M> {
    pub fn new(name: CString, logger: Logger, logging_on: bool, interface: Interface) -> Self {
        let categories = M::LOG_CATEGORIES
            .iter()
            .map(|c| {
                (
                    CString::new(*c).expect("category names have no NUL"),
                    logging_on,
                )
            })
            .collect();
        Instance {
            name,
            interface,
            logger,
            state: FsmState::Instantiated,
            logging_on,
            categories,
            model: Self::fresh_model(interface),
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            snapshots: HashSet::new(),
            strings: Vec::new(),
        }
    }

    /// A model at its start values, told which interface it serves.
    fn fresh_model(interface: Interface) -> M {
        let mut model = M::new();
        model.set_model_exchange(interface == Interface::ModelExchange);
        model
    }

    fn log(&self, status: Status, category: &CStr, message: &str) {
        self.logger.log(&self.name, status, category, message);
    }

    pub(crate) fn enabled(&self, category: &CStr) -> bool {
        self.logging_on
            && self
                .categories
                .iter()
                .any(|(c, on)| *on && c.as_c_str() == category)
    }

    pub fn log_call(&self, text: impl FnOnce() -> String) {
        if self.enabled(CAT_CALLS) {
            self.log(Status::Ok, CAT_CALLS, &text());
        }
    }

    pub fn warn(&self, message: &str) {
        if self.enabled(CAT_WARNING) {
            self.log(Status::Warning, CAT_WARNING, message);
        }
    }

    /// Logs an error (always: failing loudly is the point) and enters the Error state.
    pub fn error(&mut self, function: &str, message: &str) -> Status {
        self.log(Status::Error, CAT_ERROR, &format!("{function}: {message}"));
        if self.state != FsmState::Fatal {
            self.state = FsmState::Error;
        }
        Status::Error
    }

    /// A status the FMU cannot give (FMI 2.0: fmi2Discard, the state does not change). Logged
    /// always, so a master learns why.
    pub fn discard(&self, function: &str, message: &str) -> Status {
        self.log(
            Status::Discard,
            CAT_DISCARD,
            &format!("{function}: {message}"),
        );
        Status::Discard
    }

    /// After a panic: the instance cannot be trusted any more.
    pub fn fatal(&mut self, function: &str, message: &str) -> Status {
        self.log(
            Status::Fatal,
            CAT_FATAL,
            &format!("{function}: internal error ({message}); the instance can only be freed"),
        );
        self.state = FsmState::Fatal;
        Status::Fatal
    }

    /// Refuses a call the state machine does not allow now.
    #[inline]
    pub fn check(&mut self, function: &str, mask: u16) -> Result<(), Status> {
        if mask & self.state.bit() != 0 {
            return Ok(());
        }
        self.refuse(function)
    }

    /// Refuses a call of the other interface's functions, or one the state machine does not
    /// allow now.
    #[inline]
    pub fn check_in(
        &mut self,
        function: &str,
        interface: Interface,
        mask: u16,
    ) -> Result<(), Status> {
        if self.interface != interface {
            let msg = format!(
                "{function} is a {} function, and this instance was instantiated for {}",
                interface.name(),
                self.interface.name()
            );
            return Err(self.error(function, &msg));
        }
        self.check(function, mask)
    }

    #[cold]
    #[inline(never)]
    fn refuse(&mut self, function: &str) -> Result<(), Status> {
        let now = self.state.name();
        let msg = match self.state {
            FsmState::Fatal => "the instance is in the Fatal state after an internal error; only fmi2FreeInstance is allowed".to_string(),
            FsmState::Error => "illegal call in state Error: after an fmi2Error only getting values, \
                                fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance are allowed"
                .to_string(),
            _ => format!("illegal call sequence: {function} is not allowed in state {now}"),
        };
        Err(self.error(function, &msg))
    }

    fn phase(&self) -> Phase {
        match self.state {
            FsmState::Instantiated => Phase::Instantiated,
            FsmState::InitializationMode => Phase::Initialization,
            _ => Phase::Stepping,
        }
    }

    // ------------------------------------------------------------------------ lifecycle

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&CStr]) -> Status {
        if let Err(s) = self.check("fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING) {
            return s;
        }
        for c in categories {
            if !self.categories.iter().any(|(k, _)| k.as_c_str() == *c) {
                let known: Vec<&str> = M::LOG_CATEGORIES.to_vec();
                let msg = format!(
                    "unknown log category '{}' (declared: {})",
                    c.to_string_lossy(),
                    known.join(", ")
                );
                return self.error("fmi2SetDebugLogging", &msg);
            }
        }
        self.logging_on = on;
        for (k, enabled) in &mut self.categories {
            if categories.is_empty() || categories.contains(&k.as_c_str()) {
                *enabled = on;
            }
        }
        Status::Ok
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        const F: &str = "fmi2SetupExperiment";
        if let Err(s) = self.check(F, allowed::SETUP_EXPERIMENT) {
            return s;
        }
        if !start.is_finite() {
            return self.error(
                F,
                &format!("startTime = {start} refused: it must be finite"),
            );
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return self.error(
                F,
                &format!("stopTime = {stop} refused: it must be finite and >= startTime = {start}"),
            );
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return self.error(
                F,
                &format!("tolerance = {tol} refused: it must be finite and > 0"),
            );
        }
        // In Model Exchange the tolerance is the importer's integrator's.
        let cs = self.interface == Interface::CoSimulation;
        if let (Some(_), Some(why), true) = (tolerance, M::TOLERANCE_IGNORED, cs) {
            self.warn(&format!("the tolerance is ignored: {why}"));
        }
        self.time = start;
        self.start_time = start;
        self.stop_time = stop;
        self.model.setup_experiment(tolerance, start, stop);
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.check(
            "fmi2EnterInitializationMode",
            allowed::ENTER_INITIALIZATION_MODE,
        ) {
            return s;
        }
        self.state = FsmState::InitializationMode;
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        const F: &str = "fmi2ExitInitializationMode";
        if let Err(s) = self.check(F, allowed::EXIT_INITIALIZATION_MODE) {
            return s;
        }
        match self.model.exit_initialization() {
            Ok(()) => {
                self.state = match self.interface {
                    Interface::CoSimulation => FsmState::StepComplete,
                    Interface::ModelExchange => FsmState::EventMode,
                };
                Status::Ok
            }
            Err(e) => self.error(F, &e),
        }
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.check("fmi2Terminate", allowed::TERMINATE) {
            return s;
        }
        self.state = FsmState::Terminated;
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.check("fmi2Reset", allowed::RESET) {
            return s;
        }
        self.model = Self::fresh_model(self.interface);
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.state = FsmState::Instantiated;
        Status::Ok
    }

    // ------------------------------------------------------------------------ values

    /// The variable of FMI type `ty` with value reference `vr`, or the reason there is none.
    fn variable(ty: FmiType, vr: u32) -> Result<&'static VarInfo, String> {
        if let Some(i) = M::index_of(ty, vr) {
            return Ok(&M::variables()[i]);
        }
        match M::variables().iter().find(|v| v.vr == vr) {
            Some(v) => Err(format!(
                "value reference {vr} is '{}', a {}: use fmi2{}{}",
                v.name,
                v.kind.type_name(),
                "Get/Set",
                v.kind.fmi_type().name()
            )),
            None => Err(format!(
                "value reference {vr} does not exist (no {} variable has it)",
                ty.name()
            )),
        }
    }

    /// Whether `v` may be set now, per FMI 2.0's rules for each state.
    fn settable(&self, v: &VarInfo) -> Result<(), String> {
        let name = v.name;
        let what = match v.causality {
            Causality::Output => "an output",
            Causality::CalculatedParameter => "a calculated parameter",
            Causality::Local => "a local variable",
            Causality::Parameter | Causality::Input => "",
        };
        if !what.is_empty() {
            return Err(format!("'{name}' is {what} and cannot be set"));
        }
        if v.variability == Variability::Constant {
            return Err(format!("'{name}' is a constant and cannot be set"));
        }
        match self.state {
            FsmState::Instantiated | FsmState::InitializationMode => Ok(()),
            FsmState::ContinuousTimeMode => {
                if v.causality == Causality::Input
                    && v.variability == Variability::Continuous
                    && v.kind.fmi_type() == FmiType::Real
                {
                    Ok(())
                } else {
                    Err(format!(
                        "'{name}' cannot be set in ContinuousTimeMode, where only continuous-time \
                         inputs can (FMI 2.0, section 3.2.3): set it in EventMode"
                    ))
                }
            }
            FsmState::StepComplete | FsmState::EventMode => {
                if v.causality == Causality::Input || v.variability == Variability::Tunable {
                    Ok(())
                } else {
                    Err(format!(
                        "'{name}' is a fixed parameter: it can only be set before fmi2ExitInitializationMode \
                         ({})",
                        settable_while_stepping(M::variables())
                    ))
                }
            }
            s => Err(format!("'{name}' cannot be set in state {}", s.name())),
        }
    }

    /// Reads `vrs` into `out` through `read`, refusing an unknown value reference or (for
    /// Reals) a non-finite value: the FMU never hands out NaN.
    fn get_values<T: Copy + std::fmt::Display>(
        &mut self,
        function: &str,
        ty: FmiType,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&mut M, u32, Phase) -> Result<T, String>,
        finite: impl Fn(T) -> bool,
    ) -> Status {
        if let Err(s) = self.check(function, allowed::GET) {
            return s;
        }
        let phase = self.phase();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = match Self::variable(ty, *vr) {
                Ok(v) => v,
                Err(e) => return self.error(function, &e),
            };
            match read(&mut self.model, *vr, phase) {
                Ok(x) if finite(x) => *o = x,
                Ok(x) => return self.error(function, &format!("'{}' = {x} is not finite", v.name)),
                Err(e) => return self.error(function, &format!("'{}': {e}", v.name)),
            }
        }
        Status::Ok
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get_values(
            "fmi2GetReal",
            FmiType::Real,
            vrs,
            out,
            M::get_real,
            f64::is_finite,
        )
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get_values(
            "fmi2GetInteger",
            FmiType::Integer,
            vrs,
            out,
            M::get_integer,
            |_| true,
        )
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        let read = |m: &mut M, vr, phase| m.get_boolean(vr, phase).map(i32::from);
        self.get_values("fmi2GetBoolean", FmiType::Boolean, vrs, out, read, |_| true)
    }

    /// The strings stay valid until the next call on this instance that returns strings.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<&[CString], Status> {
        const F: &str = "fmi2GetString";
        self.check(F, allowed::GET)?;
        self.strings.clear();
        for vr in vrs {
            let v = Self::variable(FmiType::String, *vr).map_err(|e| self.error(F, &e))?;
            let s = self
                .model
                .get_string(*vr)
                .map_err(|e| self.error(F, &format!("'{}': {e}", v.name)))?;
            self.strings
                .push(CString::new(s.replace('\0', "")).expect("NULs removed"));
        }
        Ok(&self.strings)
    }

    /// Sets `vrs` to `values`: every variable and value is checked first (`valid`), so a
    /// refused array changes nothing, then each is stored through `write`.
    fn set_values<T: Copy + std::fmt::Display>(
        &mut self,
        function: &str,
        ty: FmiType,
        vrs: &[u32],
        values: &[T],
        valid: impl Fn(&VarInfo, T) -> Result<(), String>,
        write: impl Fn(&mut M, u32, T, Phase) -> Result<(), String>,
    ) -> Status {
        if let Err(s) = self.check(function, allowed::SET) {
            return s;
        }
        // All are checked before any is written. The checked variables of the usual few
        // values stay on the stack: a master sets inputs before every step.
        const FEW: usize = 16;
        let mut few: [Option<&'static VarInfo>; FEW] = [None; FEW];
        let mut many = Vec::new();
        for (k, (vr, x)) in vrs.iter().zip(values).enumerate() {
            let checked = Self::variable(ty, *vr)
                .and_then(|v| self.settable(v).and(valid(v, *x)).map(|()| v));
            match checked {
                Ok(v) if vrs.len() <= FEW => few[k] = Some(v),
                Ok(v) => many.push(v),
                Err(e) => return self.error(function, &e),
            }
        }
        let phase = self.phase();
        for (v, x) in few.iter().flatten().chain(&many).zip(values) {
            if let Err(e) = write(&mut self.model, v.vr, *x, phase) {
                return self.error(function, &format!("{} = {x} refused: {e}", v.name));
            }
        }
        Status::Ok
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set_values(
            "fmi2SetReal",
            FmiType::Real,
            vrs,
            values,
            VarInfo::check_real,
            M::set_real,
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set_values(
            "fmi2SetInteger",
            FmiType::Integer,
            vrs,
            values,
            VarInfo::check_integer,
            M::set_integer,
        )
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        let valid = |v: &VarInfo, x: i32| match x {
            0 | 1 => Ok(()),
            _ => Err(format!(
                "{} = {x} refused: an fmi2Boolean is 0 or 1",
                v.name
            )),
        };
        let write = |m: &mut M, vr, x: i32, phase| m.set_boolean(vr, x != 0, phase);
        self.set_values(
            "fmi2SetBoolean",
            FmiType::Boolean,
            vrs,
            values,
            valid,
            write,
        )
    }

    /// String variables are constants (see [`Model`]): checks and refuses.
    pub fn set_string(&mut self, vrs: &[u32]) -> Status {
        const F: &str = "fmi2SetString";
        let values = vec![0u8; vrs.len()];
        let refuse = |v: &VarInfo, _: u8| Err(format!("'{}' cannot be set", v.name));
        self.set_values(
            F,
            FmiType::String,
            vrs,
            &values,
            refuse,
            |_, _, _, _| Ok(()),
        )
    }

    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Status {
        const F: &str = "fmi2SetRealInputDerivatives";
        if let Err(s) = self.check_in(F, Interface::CoSimulation, allowed::SET_INPUT_DERIVATIVES) {
            return s;
        }
        let phase = self.phase();
        for ((vr, order), x) in vrs.iter().zip(orders).zip(values) {
            let v = match Self::variable(FmiType::Real, *vr) {
                Ok(v) if v.causality == Causality::Input => v,
                Ok(v) => return self.error(F, &format!("'{}' is not an input", v.name)),
                Err(e) => return self.error(F, &e),
            };
            if let Err(e) = self.model.set_input_derivative(v.vr, *order, *x, phase) {
                return self.error(F, &format!("'{}': {e}", v.name));
            }
        }
        Status::Ok
    }

    // ------------------------------------------------------------------------ stepping

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        const F: &str = "fmi2DoStep";
        if let Err(s) = self.check_in(F, Interface::CoSimulation, allowed::DO_STEP) {
            return s;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(
                F,
                &format!("communicationStepSize = {h} refused: it must be finite and > 0"),
            );
        }
        if !t.is_finite() || !same_time(t, self.time) {
            let msg = format!(
                "currentCommunicationPoint = {t} refused: the FMU is at t = {} (steps continue where the \
                 last one ended; restore an FMU state to go back)",
                self.time
            );
            return self.error(F, &msg);
        }
        let t_end = t + h;
        if t_end == t {
            return self.error(
                F,
                &format!("communicationStepSize = {h} is below the time resolution at t = {t}"),
            );
        }
        if let Some(stop) = self.stop_time
            && t_end > stop
            && !same_time(t_end, stop)
        {
            return self.error(
                F,
                &format!("the step to t = {t_end} passes stopTime = {stop}"),
            );
        }
        let result = if self.enabled(CAT_EVENTS) {
            let (logger, name) = (self.logger, self.name.as_c_str());
            let mut sink = |msg: String| logger.log(name, Status::Ok, CAT_EVENTS, &msg);
            self.model.do_step(t, h, Some(&mut sink))
        } else {
            self.model.do_step(t, h, None)
        };
        match result {
            Ok(()) => {
                self.time = t_end;
                Status::Ok
            }
            Err(e) => self.error(F, &e),
        }
    }

    pub fn last_successful_time(&mut self) -> Result<f64, Status> {
        self.check_in(
            "fmi2GetRealStatus",
            Interface::CoSimulation,
            allowed::GET_STATUS,
        )?;
        Ok(self.model.last_successful_time())
    }

    pub fn check_status_call(&mut self, function: &str) -> Result<(), Status> {
        self.check_in(function, Interface::CoSimulation, allowed::GET_STATUS)
    }

    // ------------------------------------------------------------------------ FMU state

    pub fn snapshot(&mut self, function: &str) -> Result<Snapshot<M>, Status> {
        self.check(function, allowed::FMU_STATE)?;
        Ok(Snapshot {
            fsm: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            model: self.model.clone(),
        })
    }

    pub fn restore(&mut self, snap: &Snapshot<M>) -> Status {
        const F: &str = "fmi2SetFMUstate";
        if let Err(s) = self.check(F, allowed::FMU_STATE) {
            return s;
        }
        self.model = snap.model.clone();
        self.time = snap.time;
        self.start_time = snap.start_time;
        self.stop_time = snap.stop_time;
        self.state = snap.fsm;
        Status::Ok
    }

    pub fn serialize(&mut self, snap: &Snapshot<M>) -> Result<Vec<u8>, Status> {
        const F: &str = "fmi2SerializeFMUstate";
        self.check(F, allowed::FMU_STATE)?;
        state::encode(snap).map_err(|e| self.error(F, &e))
    }

    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<Snapshot<M>, Status> {
        const F: &str = "fmi2DeSerializeFMUstate";
        self.check(F, allowed::FMU_STATE)?;
        let mut snap =
            state::decode::<M>(bytes).map_err(|e| self.error(F, &format!("refused: {e}")))?;
        if matches!(snap.fsm, FsmState::Fatal) {
            return Err(self.error(F, "refused: the state was taken in the Fatal state"));
        }
        // Only deserialized bytes can come from the other interface: a state this instance
        // took is always its own.
        let foreign = match self.interface {
            Interface::CoSimulation => {
                matches!(snap.fsm, FsmState::EventMode | FsmState::ContinuousTimeMode)
            }
            Interface::ModelExchange => matches!(
                snap.fsm,
                FsmState::StepComplete | FsmState::StepFailed | FsmState::StepCanceled
            ),
        };
        if foreign {
            let msg = format!(
                "refused: the state was taken in {} by a {} instance, and this one is a {} instance",
                snap.fsm.name(),
                match self.interface {
                    Interface::CoSimulation => Interface::ModelExchange.name(),
                    Interface::ModelExchange => Interface::CoSimulation.name(),
                },
                self.interface.name()
            );
            return Err(self.error(F, &msg));
        }
        if !(snap.time.is_finite()
            && snap.start_time.is_finite()
            && snap.stop_time.is_none_or(f64::is_finite))
        {
            return Err(self.error(F, "refused: the state's times are not finite"));
        }
        snap.model
            .restored(snap.time)
            .map_err(|e| self.error(F, &format!("refused: {e}")))?;
        Ok(snap)
    }
}

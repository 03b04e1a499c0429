//! The Model Exchange calls of an instance (FMI 2.0, chapter 3): the state machine's
//! EventMode and ContinuousTimeMode, and the checks before the model sees a call. Safe code;
//! the arrays are unpacked in `abi/exchange.rs`.

#![forbid(unsafe_code)]

use crate::instance::{CAT_EVENTS, Instance, Interface, allowed};
use crate::model::{ContinuousModel, EventInfo};
use crate::state::FsmState;
use crate::sys::Status;

const ME: Interface = Interface::ModelExchange;

impl<M: ContinuousModel> Instance<M> {
    /// The length check every array argument gets: the standard fixes it by the model.
    fn length(&mut self, function: &str, what: &str, n: usize, want: usize) -> Result<(), Status> {
        if n == want {
            return Ok(());
        }
        Err(self.error(
            function,
            &format!("{what} = {n} refused: this model has {want}"),
        ))
    }

    pub fn enter_event_mode(&mut self) -> Status {
        match self.check_in("fmi2EnterEventMode", ME, allowed::ENTER_EVENT_MODE) {
            Ok(()) => {
                self.state = FsmState::EventMode;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn enter_continuous_time_mode(&mut self) -> Status {
        const F: &str = "fmi2EnterContinuousTimeMode";
        match self.check_in(F, ME, allowed::ENTER_CONTINUOUS_TIME_MODE) {
            Ok(()) => {
                self.state = FsmState::ContinuousTimeMode;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn new_discrete_states(&mut self) -> Result<EventInfo, Status> {
        const F: &str = "fmi2NewDiscreteStates";
        self.check_in(F, ME, allowed::NEW_DISCRETE_STATES)?;
        let result = if self.enabled(CAT_EVENTS) {
            let (logger, name) = (self.logger, self.name.as_c_str());
            let mut sink = |msg: String| logger.log(name, Status::Ok, CAT_EVENTS, &msg);
            self.model.new_discrete_states(Some(&mut sink))
        } else {
            self.model.new_discrete_states(None)
        };
        let info = result.map_err(|e| self.error(F, &e))?;
        if let Some(t) = info.next_event_time
            && !t.is_finite()
        {
            return Err(self.error(F, &format!("the model's next event time {t} is not finite")));
        }
        Ok(info)
    }

    /// Whether the importer must enter event mode now.
    pub fn completed_integrator_step(&mut self) -> Result<bool, Status> {
        const F: &str = "fmi2CompletedIntegratorStep";
        self.check_in(F, ME, allowed::COMPLETED_INTEGRATOR_STEP)?;
        self.model
            .completed_integrator_step()
            .map_err(|e| self.error(F, &e))
    }

    pub fn set_time(&mut self, t: f64) -> Status {
        const F: &str = "fmi2SetTime";
        if let Err(s) = self.check_in(F, ME, allowed::SET_TIME) {
            return s;
        }
        if !t.is_finite() {
            return self.error(F, &format!("time = {t} refused: it must be finite"));
        }
        if t < self.start_time {
            let msg = format!(
                "time = {t} refused: it is before the start time {}",
                self.start_time
            );
            return self.error(F, &msg);
        }
        match self.model.set_time(t) {
            Ok(()) => {
                self.time = t;
                Status::Ok
            }
            Err(e) => self.error(F, &format!("time = {t} refused: {e}")),
        }
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        const F: &str = "fmi2SetContinuousStates";
        if let Err(s) = self.check_in(F, ME, allowed::SET_CONTINUOUS_STATES) {
            return s;
        }
        if let Err(s) = self.length(F, "nx", x.len(), M::STATES) {
            return s;
        }
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return self.error(F, &format!("x[{i}] = {v} refused: it must be finite"));
        }
        match self.model.set_continuous_states(x) {
            Ok(()) => Status::Ok,
            Err(e) => self.error(F, &format!("refused: {e}")),
        }
    }

    /// The checks of the four calls that fill a vector: the state, then its length.
    fn vector_call(
        &mut self,
        function: &str,
        mask: u16,
        what: &str,
        n: usize,
        want: usize,
    ) -> Result<(), Status> {
        self.check_in(function, ME, mask)?;
        self.length(function, what, n, want)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        const F: &str = "fmi2GetContinuousStates";
        if let Err(s) =
            self.vector_call(F, allowed::GET_CONTINUOUS_STATES, "nx", x.len(), M::STATES)
        {
            return s;
        }
        match self.model.continuous_states(x) {
            Ok(()) => self.finite(F, "state", x),
            Err(e) => self.error(F, &e),
        }
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        match self.vector_call(F, allowed::GET_NOMINALS, "nx", x.len(), M::STATES) {
            Ok(()) => {
                self.model.nominals(x);
                Status::Ok
            }
            Err(s) => s,
        }
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        const F: &str = "fmi2GetDerivatives";
        if let Err(s) = self.vector_call(F, allowed::GET_DERIVATIVES, "nx", dx.len(), M::STATES) {
            return s;
        }
        match self.model.derivatives(dx) {
            Ok(()) => self.finite(F, "derivative", dx),
            Err(e) => self.error(F, &e),
        }
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        const F: &str = "fmi2GetEventIndicators";
        let n = M::EVENT_INDICATORS;
        if let Err(s) = self.vector_call(F, allowed::GET_EVENT_INDICATORS, "ni", z.len(), n) {
            return s;
        }
        match self.model.event_indicators(z) {
            Ok(()) => self.finite(F, "event indicator", z),
            Err(e) => self.error(F, &e),
        }
    }

    /// The FMU never hands out NaN: a non-finite result is an error naming its index.
    fn finite(&mut self, function: &str, what: &str, values: &[f64]) -> Status {
        match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            None => Status::Ok,
            Some((i, v)) => self.error(function, &format!("{what} {i} = {v} is not finite")),
        }
    }
}

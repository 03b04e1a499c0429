//! [`Hpis`]: the generated variable table mapped onto [`Simulation`], as the adapter's
//! [`Model`].
//!
//! Before initialization ends the values live in `Params`/`Inputs`; the simulation (and with
//! it the static equilibrium) is built on demand: when a calculated value is read during
//! initialization, and at fmi2ExitInitializationMode. Tunables set while stepping go straight
//! to the running simulation.

#![forbid(unsafe_code)]

use super::generated::{self, vr};
use crate::model::types::{Inputs, Outputs, Params, Statics};
use crate::sim::continuous::{self, STATES};
use crate::sim::{Event, Simulation};
use fmi2_export::{Causality, ContinuousModel, EventInfo, Failure, FmiType, Model, Phase, VarInfo};
use serde::{Deserialize, Serialize};

/// One HPIS instance's model data.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Hpis {
    params: Params,
    inputs: Inputs,
    /// Input slopes from fmi2SetRealInputDerivatives [m/s].
    input_slopes: [f64; 2],
    start_time: f64,
    /// Built from `params` on demand; `None` while parameters may still change.
    sim: Option<Simulation>,
    /// From fmi2SetupExperiment: the road up to it is shared with the process's other runs.
    stop_time: Option<f64>,
    /// Instantiated for Model Exchange: the simulation is integrated by the importer.
    model_exchange: bool,
}

/// The most internal steps one fmi2DoStep may take: beyond it, a typo in the step size would
/// hang the master for hours.
const MAX_STEPS_PER_CALL: f64 = 1e9;

impl Hpis {
    /// The simulation, built from the current parameters if it is not there yet.
    #[inline]
    fn sim(&mut self) -> Result<&mut Simulation, Failure> {
        if self.sim.is_none() {
            return self.build_sim();
        }
        Ok(self.sim.as_mut().expect("checked"))
    }

    /// The slow path of [`sim`](Self::sim), kept out of line: every fmi2DoStep goes through
    /// the fast one.
    #[cold]
    #[inline(never)]
    fn build_sim(&mut self) -> Result<&mut Simulation, Failure> {
        if self.sim.is_none() {
            let mut sim = Simulation::new(self.params.clone(), self.start_time, &self.inputs)
                .map_err(|e| e.to_string())?;
            if self.model_exchange {
                sim.begin_continuous().map_err(|e| e.to_string())?;
            }
            self.sim = Some(sim);
        }
        Ok(self.sim.as_mut().expect("just built"))
    }

    fn outputs(&mut self) -> Result<Outputs, Failure> {
        self.sim()?.outputs().map_err(|e| e.to_string())
    }

    fn statics(&mut self) -> Result<Statics, Failure> {
        Ok(self.sim()?.statics().clone())
    }

    /// The road inputs reach a running simulation at once (from the current time on).
    fn push_inputs(&mut self) -> Result<(), Failure> {
        if let Some(sim) = self.sim.as_mut() {
            sim.set_road_input(
                [self.inputs.zr_front, self.inputs.zr_rear],
                self.input_slopes,
            )
            .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// The causality of the variable of this FMI type and value reference.
    fn causality(ty: FmiType, vr: u32) -> Option<Causality> {
        Self::index_of(ty, vr).map(|i| generated::VARIABLES[i].causality)
    }

    /// Whether reading the variable needs the simulation: outputs and calculated parameters.
    fn is_output_or_calculated(ty: FmiType, vr: u32) -> bool {
        matches!(
            Self::causality(ty, vr),
            Some(Causality::Output | Causality::CalculatedParameter)
        )
    }
}

impl Model for Hpis {
    const GUID: &'static str = generated::GUID;
    const MODEL_IDENTIFIER: &'static str = generated::MODEL_IDENTIFIER;
    const STATE_MAGIC: [u8; 8] = *b"HPIS-FMU";
    const LOG_CATEGORIES: &'static [&'static str] = generated::LOG_CATEGORIES;
    const TOLERANCE_IGNORED: Option<&'static str> =
        Some("this FMU integrates with the fixed step dt");
    const MODEL_EXCHANGE: bool = true;

    fn variables() -> &'static [VarInfo] {
        generated::VARIABLES
    }

    fn index_of(ty: FmiType, vr: u32) -> Option<usize> {
        match ty {
            FmiType::Real => generated::index_real(vr),
            FmiType::Integer => generated::index_integer(vr),
            FmiType::Boolean => generated::index_boolean(vr),
            FmiType::String => generated::index_string(vr),
        }
    }

    fn new() -> Self {
        Hpis {
            params: Params::default(),
            inputs: Inputs::default(),
            input_slopes: [0.0; 2],
            start_time: 0.0,
            sim: None,
            stop_time: None,
            model_exchange: false,
        }
    }

    fn set_model_exchange(&mut self, model_exchange: bool) {
        self.model_exchange = model_exchange;
    }

    fn get_real(&mut self, vr: u32, _phase: Phase) -> Result<f64, Failure> {
        if let Some(k) = generated::state_of(vr) {
            return Ok(self.sim()?.continuous_states()[k]);
        }
        if let Some(k) = generated::derivative_of(vr) {
            return Ok(self.sim()?.derivatives().map_err(|e| e.to_string())?[k]);
        }
        let (out, statics) = if Self::is_output_or_calculated(FmiType::Real, vr) {
            (self.outputs()?, self.statics()?)
        } else {
            (Outputs::default(), Statics::default())
        };
        generated::get_real(&self.params, &self.inputs, &out, &statics, vr)
            .ok_or_else(|| format!("no Real with value reference {vr}"))
    }

    fn get_integer(&mut self, vr: u32, _phase: Phase) -> Result<i32, Failure> {
        let out = if Self::is_output_or_calculated(FmiType::Integer, vr) {
            self.outputs()?
        } else {
            Outputs::default()
        };
        generated::get_integer(&self.params, &self.inputs, &out, &Statics::default(), vr)
            .ok_or_else(|| format!("no Integer with value reference {vr}"))
    }

    fn get_boolean(&mut self, vr: u32, _phase: Phase) -> Result<bool, Failure> {
        generated::get_boolean(
            &self.params,
            &self.inputs,
            &Outputs::default(),
            &Statics::default(),
            vr,
        )
        .ok_or_else(|| format!("no Boolean with value reference {vr}"))
    }

    fn get_string(&mut self, vr: u32) -> Result<&'static str, Failure> {
        generated::get_string(vr).ok_or_else(|| format!("no String with value reference {vr}"))
    }

    fn set_real(&mut self, vr: u32, v: f64, phase: Phase) -> Result<(), Failure> {
        let is_input = Self::causality(FmiType::Real, vr) == Some(Causality::Input);
        match (phase, is_input) {
            (Phase::Stepping, true) => {
                generated::set_real(&mut self.params, &mut self.inputs, vr, v);
                // A new value restarts the ramp: hold it unless a derivative follows.
                self.input_slopes[(vr == vr::ZR_REAR) as usize] = 0.0;
                self.push_inputs()
            }
            (Phase::Stepping, false) => {
                // The adapter lets only tunables through: the ISD's b1, b2, c1, c2.
                let mut p = self.params.clone();
                if !generated::set_real(&mut p, &mut self.inputs, vr, v) {
                    return Err(format!("value reference {vr} cannot be set"));
                }
                let sim = self.sim()?;
                sim.set_isd([p.b1, p.b2], [p.c1, p.c2])
                    .map_err(|e| e.to_string())?;
                self.params = p;
                Ok(())
            }
            _ => {
                if !generated::set_real(&mut self.params, &mut self.inputs, vr, v) {
                    return Err(format!("value reference {vr} cannot be set"));
                }
                self.sim = None;
                Ok(())
            }
        }
    }

    fn set_integer(&mut self, vr: u32, v: i32, _phase: Phase) -> Result<(), Failure> {
        if !generated::set_integer(&mut self.params, &mut self.inputs, vr, v) {
            return Err(format!("value reference {vr} cannot be set to {v}"));
        }
        self.sim = None;
        Ok(())
    }

    fn set_boolean(&mut self, vr: u32, v: bool, _phase: Phase) -> Result<(), Failure> {
        if !generated::set_boolean(&mut self.params, &mut self.inputs, vr, v) {
            return Err(format!("value reference {vr} cannot be set"));
        }
        self.sim = None;
        Ok(())
    }

    fn set_input_derivative(
        &mut self,
        vr: u32,
        order: i32,
        value: f64,
        phase: Phase,
    ) -> Result<(), Failure> {
        let corner = match vr {
            vr::ZR_FRONT => 0,
            vr::ZR_REAR => 1,
            _ => return Err(format!("value reference {vr} is not an input")),
        };
        if order != 1 {
            return Err(format!(
                "order {order} refused: this FMU interpolates its inputs linearly (order 1 only)"
            ));
        }
        if !value.is_finite() {
            let name = if corner == 0 { "zr_front" } else { "zr_rear" };
            return Err(format!(
                "the derivative of {name} = {value} refused: it must be finite"
            ));
        }
        self.input_slopes[corner] = value;
        if phase == Phase::Stepping {
            self.push_inputs()
        } else {
            Ok(())
        }
    }

    fn setup_experiment(&mut self, _tolerance: Option<f64>, start: f64, stop: Option<f64>) {
        self.start_time = start;
        self.stop_time = stop;
        self.sim = None;
    }

    fn exit_initialization(&mut self) -> Result<(), Failure> {
        let stop = self.stop_time;
        let sim = self.sim()?;
        if let Some(stop) = stop {
            sim.share_road(stop);
        }
        self.push_inputs()
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        on_event: Option<&mut dyn FnMut(String)>,
    ) -> Result<(), Failure> {
        let sim = self.sim()?;
        if h > MAX_STEPS_PER_CALL * sim.params().dt {
            let steps = h / sim.params().dt;
            return Err(format!(
                "communicationStepSize = {h} s needs {steps:.3e} internal steps of dt = {} s \
                 (at most {MAX_STEPS_PER_CALL:.0e} per call): split it, or raise dt",
                sim.params().dt
            ));
        }
        let result = match on_event {
            Some(log) => sim.advance(t + h, &mut |e| log(describe(e))),
            None => sim.advance(t + h, &mut |_| {}),
        };
        result.map_err(|e| e.to_string())
    }

    fn last_successful_time(&self) -> f64 {
        self.sim.as_ref().map_or(self.start_time, Simulation::time)
    }

    fn restored(&mut self, time: f64) -> Result<(), Failure> {
        self.params.check_ranges().map_err(|e| e.to_string())?;
        self.inputs.check_ranges().map_err(|e| e.to_string())?;
        if !(self.start_time.is_finite() && self.input_slopes.iter().all(|s| s.is_finite())) {
            return Err("the FMU state's time or input slopes are not finite".into());
        }
        let at = self.sim.as_ref().map_or(self.start_time, Simulation::time);
        if (at - time).abs() > 1e-9 * (1.0 + time.abs()) {
            return Err(format!(
                "the FMU state says t = {time} but its simulation is at t = {at}"
            ));
        }
        if let Some(sim) = self.sim.as_mut() {
            if sim.is_continuous() != self.model_exchange {
                return Err("the FMU state's simulation is for the other interface".into());
            }
            if sim.params() != &self.params {
                return Err("the FMU state's parameters disagree with its simulation".into());
            }
            sim.rebuild().map_err(|e| e.to_string())?;
            // A deserialized road generates its own samples; reading the shared ones again
            // gives the same (an untrusted stop time only sizes what is shared, within the cap).
            if let Some(stop) = self.stop_time {
                sim.share_road(stop);
            }
        }
        Ok(())
    }
}

/// Model Exchange: the importer's integrator drives [`Simulation`]'s continuous face.
impl ContinuousModel for Hpis {
    const STATES: usize = generated::NUMBER_OF_STATES;
    const EVENT_INDICATORS: usize = generated::NUMBER_OF_EVENT_INDICATORS;

    fn set_time(&mut self, t: f64) -> Result<(), Failure> {
        self.sim()?.set_time(t).map_err(|e| e.to_string())
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Failure> {
        let x: &[f64; STATES] = x.try_into().map_err(|_| "wrong number of states")?;
        self.sim()?
            .set_continuous_states(x)
            .map_err(|e| e.to_string())
    }

    fn continuous_states(&mut self, x: &mut [f64]) -> Result<(), Failure> {
        x.copy_from_slice(&self.sim()?.continuous_states());
        Ok(())
    }

    fn nominals(&self, x: &mut [f64]) {
        x.copy_from_slice(&continuous::nominals(&self.params));
    }

    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), Failure> {
        dx.copy_from_slice(&self.sim()?.derivatives().map_err(|e| e.to_string())?);
        Ok(())
    }

    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), Failure> {
        z.copy_from_slice(&self.sim()?.event_indicators().map_err(|e| e.to_string())?);
        Ok(())
    }

    fn new_discrete_states(
        &mut self,
        on_event: Option<&mut dyn FnMut(String)>,
    ) -> Result<EventInfo, Failure> {
        let sim = self.sim()?;
        let update = match on_event {
            Some(log) => sim.update_discrete(&mut |e| log(describe(e))),
            None => sim.update_discrete(&mut |_| {}),
        }
        .map_err(|e| e.to_string())?;
        Ok(EventInfo {
            next_event_time: update.next_event_time,
            values_of_continuous_states_changed: update.states_changed,
            ..EventInfo::default()
        })
    }

    fn completed_integrator_step(&mut self) -> Result<bool, Failure> {
        self.sim()?.needs_event().map_err(|e| e.to_string())
    }
}

fn describe(e: Event) -> String {
    use crate::model::error::corner_name;
    match e {
        Event::StopEngaged { corner, t, x } => {
            let which = if x > 0.0 { "jounce" } else { "rebound" };
            format!(
                "t = {t:.6} s: the {} strut reached its {which} stop (x = {x:.4} m)",
                corner_name(corner)
            )
        }
        Event::LiftOff { corner, t } => format!(
            "t = {t:.6} s: the {} wheel lifted off the road",
            corner_name(corner)
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rms_outputs_are_the_tables_rms_outputs_in_index_order() {
        let table: Vec<&str> = Hpis::variables()
            .iter()
            .filter(|v| v.causality == Causality::Output && v.name.starts_with("rms_"))
            .map(|v| v.name)
            .collect();
        assert_eq!(table, crate::fmi::RMS_OUTPUTS);
        let vrs = crate::fmi::RMS_OUTPUTS
            .map(|n| Hpis::variables().iter().find(|v| v.name == n).map(|v| v.vr));
        use crate::fmi::vr;
        let expected = [
            vr::RMS_BODY_ACC,
            vr::RMS_PITCH_ACC,
            vr::RMS_SWS_FRONT,
            vr::RMS_SWS_REAR,
            vr::RMS_DTL_FRONT,
            vr::RMS_DTL_REAR,
        ];
        assert_eq!(vrs, expected.map(Some));
    }

    #[test]
    fn causality_picks_the_values_that_need_the_simulation() {
        // In this table they are exactly value references 100..190 (190 is a String).
        for v in Hpis::variables() {
            let needs_sim = (100..190).contains(&v.vr);
            assert_eq!(
                Hpis::is_output_or_calculated(v.kind.fmi_type(), v.vr),
                needs_sim,
                "{}",
                v.name
            );
        }
    }

    #[test]
    fn the_fixed_parameter_error_names_the_tunables_and_inputs() {
        assert_eq!(
            fmi2_export::vars::settable_while_stepping(Hpis::variables()),
            "tunable are b1, b2, c1, c2; inputs zr_front, zr_rear"
        );
    }
}

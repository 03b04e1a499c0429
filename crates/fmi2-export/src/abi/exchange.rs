//! The Model Exchange functions of the C API (FMI 2.0, section 3.2), generic over a
//! [`ContinuousModel`]: pointers unpacked and checked here, everything else in
//! `exchange.rs`. `export_fmi2!(Model, model_exchange)` exports them.

use super::{null_arg, slice, slice_mut, with};
use crate::model::ContinuousModel;
use crate::sys::{
    Status, fmi2Boolean, fmi2Component, fmi2EventInfo, fmi2False, fmi2Real, fmi2Status, fmi2True,
};

fn boolean(b: bool) -> fmi2Boolean {
    if b { fmi2True } else { fmi2False }
}

pub unsafe fn enter_event_mode<M: ContinuousModel>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2EnterEventMode", |i| i.enter_event_mode())
}

pub unsafe fn enter_continuous_time_mode<M: ContinuousModel>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2EnterContinuousTimeMode", |i| {
        i.enter_continuous_time_mode()
    })
}

pub unsafe fn new_discrete_states<M: ContinuousModel>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    with::<M>(c, F, |i| {
        if event_info.is_null() || !event_info.is_aligned() {
            return i.error(F, "fmi2EventInfo is NULL (or misaligned)");
        }
        match i.new_discrete_states() {
            Ok(e) => {
                let out = fmi2EventInfo {
                    newDiscreteStatesNeeded: boolean(e.new_discrete_states_needed),
                    terminateSimulation: boolean(e.terminate_simulation),
                    nominalsOfContinuousStatesChanged: boolean(
                        e.nominals_of_continuous_states_changed,
                    ),
                    valuesOfContinuousStatesChanged: boolean(e.values_of_continuous_states_changed),
                    nextEventTimeDefined: boolean(e.next_event_time.is_some()),
                    nextEventTime: e.next_event_time.unwrap_or(0.0),
                };
                // SAFETY: checked non-NULL and aligned; the master's writable fmi2EventInfo.
                unsafe { event_info.write(out) };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn completed_integrator_step<M: ContinuousModel>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    with::<M>(c, F, |i| {
        for (p, what) in [
            (enter_event_mode, "enterEventMode"),
            (terminate_simulation, "terminateSimulation"),
        ] {
            if p.is_null() || !p.is_aligned() {
                return i.error(F, &format!("{what} is NULL (or misaligned)"));
            }
        }
        match i.completed_integrator_step() {
            Ok(event) => {
                // SAFETY: both checked non-NULL and aligned; the master's writable booleans.
                unsafe {
                    enter_event_mode.write(boolean(event));
                    terminate_simulation.write(fmi2False);
                }
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn set_time<M: ContinuousModel>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    with::<M>(c, "fmi2SetTime", |i| i.set_time(time))
}

pub unsafe fn set_continuous_states<M: ContinuousModel>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    const F: &str = "fmi2SetContinuousStates";
    with::<M>(c, F, |i| match unsafe { slice(x, nx) } {
        Some(x) => i.set_continuous_states(x),
        None => null_arg(i, F, "x", nx),
    })
}

/// The four functions that fill a Real vector of the model's length.
macro_rules! vector_out {
    ($($name:ident => $method:ident, $c_name:literal, $arg:literal;)*) => {
        $(
            pub unsafe fn $name<M: ContinuousModel>(
                c: fmi2Component,
                out: *mut fmi2Real,
                n: usize,
            ) -> fmi2Status {
                with::<M>(c, $c_name, |i| match unsafe { slice_mut(out, n) } {
                    Some(out) => i.$method(out),
                    None => null_arg(i, $c_name, $arg, n),
                })
            }
        )*
    };
}

vector_out! {
    get_derivatives => get_derivatives, "fmi2GetDerivatives", "derivatives";
    get_event_indicators => get_event_indicators, "fmi2GetEventIndicators", "eventIndicators";
    get_continuous_states => get_continuous_states, "fmi2GetContinuousStates", "x";
    get_nominals_of_continuous_states => get_nominals, "fmi2GetNominalsOfContinuousStates", "x_nominal";
}

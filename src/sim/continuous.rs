//! The simulation as a Model Exchange model (docs/MODEL.md §11): the importer's integrator
//! owns time and the continuous states; the model gives derivatives, event indicators and the
//! event iteration, from the same right-hand side the fixed-step solver uses.
//!
//! - States: `[q, q', u]` as stepping, then the six integrals of the squared indices
//!   (`rms = sqrt(integral / (t - t_settle))`). Those integrals start at the time event
//!   `t_start + t_settle`, where the model switches their derivatives on.
//! - Event indicators: where a force has a kink or a jump, so that a variable-step integrator
//!   locates it: per strut the jounce and rebound limits and the zero of each engaged stop's
//!   force; per tyre the contact force (with `tyre_one_sided`). The internal road's knots
//!   (slope jumps every `road_ds`) are left to the integrator's error control.
//! - The counters `stop_engagements` and `tyre_liftoffs` are discrete states: they change in
//!   event mode only.

use super::{Simulation, indices};
use crate::model::error::ModelError;
use crate::model::halfcar::NY;
use crate::model::types::{Params, RoadSource};
use serde::{Deserialize, Serialize};

/// Continuous states: the mechanical state `[q, q', u]` and six integrals of squares.
pub const STATES: usize = NY + 6;
/// Event indicators: four per strut, one per tyre.
pub const EVENT_INDICATORS: usize = 10;

/// The discrete state of a Model Exchange simulation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Continuous {
    /// Whether the time event at `t_settle` has passed: the integrals of the squares run.
    settled: bool,
    /// A tunable changed the states in event mode (S2's branch force rescales with `c`).
    pub(super) states_changed: bool,
}

/// What the event iteration found (FMI's fmi2EventInfo, as far as this model needs it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventUpdate {
    pub next_event_time: Option<f64>,
    pub states_changed: bool,
}

impl Simulation {
    /// From now on the importer integrates (Model Exchange); call right after `new`.
    /// Refused where the model cannot be stated as an ODE in the inputs: tyre damping on the
    /// external road needs the road's rate, which Model Exchange does not pass (it has no
    /// input derivatives), and a silent 0 would be a different model.
    pub fn begin_continuous(&mut self) -> Result<(), ModelError> {
        if self.params.road_source == RoadSource::External {
            for (name, ct) in [("ct1", self.params.ct1), ("ct2", self.params.ct2)] {
                if ct != 0.0 {
                    return Err(ModelError::Inconsistent {
                        name,
                        value: ct,
                        reason: "tyre damping acts on the road's rate, which Model Exchange \
                                 does not pass for an external road: set it to 0, use the \
                                 built-in road, or use Co-Simulation with \
                                 fmi2SetRealInputDerivatives"
                            .into(),
                    });
                }
            }
        }
        self.continuous = Some(Continuous::default());
        self.k = 0;
        self.now = None;
        Ok(())
    }

    /// Whether this simulation is integrated by its importer.
    pub fn is_continuous(&self) -> bool {
        self.continuous.is_some()
    }

    fn t_settle(&self) -> f64 {
        self.t_start + self.params.t_settle
    }

    /// Whether the RMS integrals run now: a discrete state in Model Exchange, the time
    /// otherwise.
    fn settled(&self) -> bool {
        match &self.continuous {
            Some(c) => c.settled,
            None => self.t >= self.t_settle() - 1e-12 * (1.0 + self.t.abs()),
        }
    }

    /// The time of the next evaluation (not before the start).
    pub fn set_time(&mut self, t: f64) -> Result<(), ModelError> {
        if !(t.is_finite() && t >= self.t_start) {
            return Err(ModelError::Inconsistent {
                name: "time",
                value: t,
                reason: format!(
                    "must be finite and not before the start time {}",
                    self.t_start
                ),
            });
        }
        self.t = t;
        self.rms.time = if self.settled() {
            (t - self.t_settle()).max(0.0)
        } else {
            0.0
        };
        self.now = None;
        Ok(())
    }

    /// New continuous states from the importer (finite values).
    pub fn set_continuous_states(&mut self, x: &[f64; STATES]) -> Result<(), ModelError> {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: STATE_WHAT[i.min(STATE_WHAT.len() - 1)],
                t: self.t,
            });
        }
        self.y.copy_from_slice(&x[..NY]);
        self.rms.sum_sq.copy_from_slice(&x[NY..]);
        self.now = None;
        Ok(())
    }

    /// The continuous states now.
    pub fn continuous_states(&self) -> [f64; STATES] {
        let mut x = [0.0; STATES];
        x[..NY].copy_from_slice(&self.y);
        x[NY..].copy_from_slice(&self.rms.sum_sq);
        x
    }
}

/// The states' scales, for the importer's error control: a typical excursion of each (a
/// dynamic tyre load of 5 % of the static one, from the vehicle's parameters alone, since
/// fmi2GetNominalsOfContinuousStates may come before any equilibrium is solved).
pub fn nominals(p: &Params) -> [f64; STATES] {
    let wheelbase = p.a + p.b;
    let static_load = [
        p.m1 * p.g + p.m3 * p.g * p.b / wheelbase,
        p.m2 * p.g + p.m3 * p.g * p.a / wheelbase,
    ];
    let tyre = static_load.map(|load| (0.05 * load).max(1.0));
    let mut n = [0.0; STATES];
    // q [m, rad, m, m], q' [m/s, rad/s, m/s, m/s], u [N].
    n[..NY].copy_from_slice(&[0.1, 0.01, 0.1, 0.1, 1.0, 0.1, 1.0, 1.0, 1e3, 1e3]);
    // The integrals of squares over a second: accelerations of 1, working spaces of 1 cm.
    let scale = [1.0, 1.0, 0.01, 0.01, tyre[0], tyre[1]];
    for j in 0..6 {
        n[NY + j] = scale[j] * scale[j];
    }
    n
}

impl Simulation {
    /// The time derivatives of the continuous states at the current time and states.
    pub fn derivatives(&mut self) -> Result<[f64; STATES], ModelError> {
        let settled = self.settled();
        let now = self.at_now()?;
        let (k1, forces) = (now.k1, now.forces);
        let veh = &self.derived.veh;
        let mut dx = [0.0; STATES];
        dx[..NY].copy_from_slice(&k1);
        // The right-hand side leaves the S2 branch's linear part to the integrator.
        for i in 0..2 {
            dx[8 + i] = if veh.branch_active(i) {
                k1[8 + i] - veh.branch_rate(i) * self.y[8 + i]
            } else {
                0.0
            };
        }
        if settled {
            let y = indices(&forces, &self.derived.statics);
            for j in 0..6 {
                dx[NY + j] = y[j] * y[j];
            }
        }
        match dx.iter().position(|v| !v.is_finite()) {
            None => Ok(dx),
            Some(i) => Err(ModelError::NonFinite {
                what: STATE_WHAT[i.min(STATE_WHAT.len() - 1)],
                t: self.t,
            }),
        }
    }

    /// The event indicators at the current time and states: a sign change is a kink or a jump
    /// of a force.
    pub fn event_indicators(&mut self) -> Result<[f64; EVENT_INDICATORS], ModelError> {
        let now = self.at_now()?;
        let (f, road) = (now.forces, now.road);
        let veh = &self.derived.veh;
        let mut z = [0.0; EVENT_INDICATORS];
        for i in 0..2 {
            let s = &veh.strut[i];
            let (x, v) = (f.x[i], f.v[i]);
            z[4 * i] = x - s.x_jounce;
            z[4 * i + 1] = s.k_stop * (x - s.x_jounce) + s.c_stop * v;
            z[4 * i + 2] = x - s.x_rebound;
            z[4 * i + 3] = s.k_stop * (s.x_rebound - x) - s.c_stop * v;
            // The contact force before its clamp at 0 (a bilateral tyre has no event).
            z[8 + i] = if veh.one_sided {
                veh.kt[i] * (road.zr[i] - self.y[2 + i]) + veh.ct[i] * (road.zrd[i] - self.y[6 + i])
            } else {
                1.0
            };
        }
        Ok(z)
    }

    /// The event iteration at the current time: the time event at `t_settle`, and the
    /// counters of stop engagements and lift-offs.
    pub fn update_discrete(
        &mut self,
        on_event: &mut dyn FnMut(super::Event),
    ) -> Result<EventUpdate, ModelError> {
        let t_settle = self.t_settle();
        let eps = 1e-12 * (1.0 + self.t.abs());
        let forces = self.at_now()?.forces;
        self.watch(&forces, on_event);
        let t = self.t;
        let c = self.continuous.as_mut().ok_or(ModelError::Inconsistent {
            name: "time",
            value: t,
            reason: "the event iteration is for Model Exchange only".into(),
        })?;
        if !c.settled && t >= t_settle - eps {
            c.settled = true;
        }
        let update = EventUpdate {
            next_event_time: (!c.settled).then_some(t_settle),
            states_changed: std::mem::take(&mut c.states_changed),
        };
        self.set_time(t)?;
        Ok(update)
    }

    /// After an accepted integrator step: whether an event must be handled now (a stop or a
    /// lift-off that the counters have not seen, or the settle time passed).
    pub fn needs_event(&mut self) -> Result<bool, ModelError> {
        let forces = self.at_now()?.forces;
        let veh = &self.derived.veh;
        let changed = (0..2).any(|i| {
            veh.strut[i].stop_engaged(forces.x[i]) != self.engaged[i]
                || (veh.one_sided && forces.tyre[i] <= 0.0) != self.lifted[i]
        });
        let eps = 1e-12 * (1.0 + self.t.abs());
        Ok(changed || (!self.settled() && self.t >= self.t_settle() - eps))
    }

    /// A restored Model Exchange simulation's discrete state agrees with its time.
    pub(super) fn continuous_is_consistent(&self) -> bool {
        let Some(c) = &self.continuous else {
            return true;
        };
        let eps = 1e-9 * (1.0 + self.t.abs());
        let window = self.t - self.t_settle();
        if c.settled {
            window >= -eps && (self.rms.time - window.max(0.0)).abs() <= eps
        } else {
            self.rms.time == 0.0
        }
    }
}

/// What a non-finite state or derivative is, by index group.
const STATE_WHAT: [&str; STATES] = [
    "the body heave",
    "the body pitch",
    "the front axle heave",
    "the rear axle heave",
    "the body heave velocity",
    "the body pitch rate",
    "the front axle velocity",
    "the rear axle velocity",
    "the front S2 branch force",
    "the rear S2 branch force",
    "an RMS integral",
    "an RMS integral",
    "an RMS integral",
    "an RMS integral",
    "an RMS integral",
    "an RMS integral",
];

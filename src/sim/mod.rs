//! A running simulation of the half-car: the native Rust API, which the FMI adapter wraps.
//!
//! Internal steps lie on the grid `t_start + k*dt`. On the built-in road a target time between
//! grid points does not shorten a step: the whole step is computed ahead and the outputs there
//! come from its dense output (`dense`), so the trajectory does not depend on how a caller
//! chops time and a master communicating more often than `dt` costs no extra steps. With the
//! external road the inputs change at communication points, so a target time between grid
//! points splits that one step (the next call finishes it). `t_start + t_settle` is a split
//! point too.
//!
//! For Model Exchange the importer's integrator owns time and state instead: see
//! [`continuous`].

#![forbid(unsafe_code)]

pub mod continuous;
mod dense;

use dense::Ahead;

use crate::model::error::ModelError;
use crate::model::halfcar::{Fault, Forces, NY, S0, S1, S2, State, Vehicle};
use crate::model::road::{ExternalRoad, Road, RoadIntegrals, RoadSample, gd_of};
use crate::model::types::{Inputs, Layout, Outputs, Params, Statics};
use crate::solver::{BranchCoef, InLayout, amplification, step};
use serde::{Deserialize, Serialize};

/// Something physical that happened inside a step, seen at an internal step boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// A jounce (`x > x_jounce`) or rebound stop of strut `corner` engaged at time `t`.
    StopEngaged { corner: usize, t: f64, x: f64 },
    /// Wheel `corner` lost contact with the road at time `t`.
    LiftOff { corner: usize, t: f64 },
}

/// The six indices of docs/MODEL.md §7, in output order: body acc, pitch acc, SWS front/rear,
/// DTL front/rear.
pub type Indices = [f64; 6];

/// Running mean square of the indices: their time integral over the internal steps
/// (docs/MODEL.md §7).
///
/// Each index is `y = s(t) + c . zr(t)`: a part `s` that is a smooth function of the state, and
/// its direct dependence `c` on the road (the tyre loads carry `-kt`). The road is known
/// exactly inside a step (piecewise linear, with knots inside the step), `s` only at its ends.
/// So each step adds `trapezoid(s^2) + 2 int s_lin c.zr + int (c.zr)^2`, with `s_lin` the chord
/// of `s` and the road integrals exact: that is `int (s_lin + c.zr)^2 + h/6 (s_b - s_a)^2`, an
/// integral of a square plus a square, so no step can lower the running value, and the tyre
/// loads (where `s` and `c.zr` nearly cancel) keep their accuracy at every step, not only on
/// average. For an index with no road coupling, or a road held over the step, it is the
/// trapezoid of `y^2`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunningRms {
    sum_sq: [f64; 6],
    time: f64,
}

/// One end of a step, as the RMS integral sees it.
struct StepEnd<'a> {
    y: &'a Indices,
    zr: [f64; 2],
    /// Which tyres touch the road (bit 0 front, bit 1 rear): it selects the road coupling.
    contact: usize,
}

/// The indices' road coupling (`Vehicle::road_coupling`) for each contact state, and which
/// wheels each involves (bit 0 front, bit 1 rear), so that a step tests no coefficient.
#[derive(Clone, Debug, PartialEq)]
struct Couplings {
    c: [[[f64; 2]; 6]; 4],
    wheels: [[u8; 6]; 4],
}

fn couplings(veh: &Vehicle) -> Couplings {
    let c: [[[f64; 2]; 6]; 4] =
        std::array::from_fn(|k| veh.road_coupling([k & 1 != 0, k & 2 != 0]));
    let wheels = c.map(|ck| ck.map(|[c0, c1]| (c0 != 0.0) as u8 | ((c1 != 0.0) as u8) << 1));
    Couplings { c, wheels }
}

/// Whether some index, in some contact state, follows both wheels' roads directly.
fn couples_both(c: &Couplings) -> bool {
    c.wheels.iter().flatten().any(|w| *w == 3)
}

impl RunningRms {
    #[inline(always)]
    fn add_step(
        &mut self,
        a: &StepEnd,
        b: &StepEnd,
        couplings: &Couplings,
        road: &RoadIntegrals,
        h: f64,
    ) {
        let (za, zb) = (a.zr, b.zr);
        // Per wheel: int (1 - tau/h) zr_w and int (tau/h) zr_w, the chord's weights.
        let inv_h = 1.0 / h;
        let w = [0, 1].map(|v| {
            let late = road.i[v][1] * inv_h;
            [road.i[v][0] - late, late]
        });
        let coupling = &couplings.c[a.contact];
        // A tyre that lost or found the road inside the step (the coupling changed): the
        // trapezoid of y^2, as for an index with no road coupling.
        let wheels = if a.contact == b.contact {
            couplings.wheels[a.contact]
        } else {
            [0; 6]
        };
        for j in 0..6 {
            let [c0, c1] = coupling[j];
            let acc = match wheels[j] {
                0 => 0.5 * h * (a.y[j] * a.y[j] + b.y[j] * b.y[j]),
                // One wheel: the general formula without its terms in the other wheel's zero
                // coefficient (they add only zeros).
                1 => {
                    let sa = a.y[j] - c0 * za[0];
                    let sb = b.y[j] - c0 * zb[0];
                    let cross = c0 * (sa * w[0][0] + sb * w[0][1]);
                    0.5 * h * (sa * sa + sb * sb) + 2.0 * cross + c0 * c0 * road.q[0]
                }
                2 => {
                    let sa = a.y[j] - c1 * za[1];
                    let sb = b.y[j] - c1 * zb[1];
                    let cross = c1 * (sa * w[1][0] + sb * w[1][1]);
                    0.5 * h * (sa * sa + sb * sb) + 2.0 * cross + c1 * c1 * road.q[1]
                }
                _ => {
                    let sa = a.y[j] - (c0 * za[0] + c1 * za[1]);
                    let sb = b.y[j] - (c0 * zb[0] + c1 * zb[1]);
                    let cross =
                        c0 * (sa * w[0][0] + sb * w[0][1]) + c1 * (sa * w[1][0] + sb * w[1][1]);
                    0.5 * h * (sa * sa + sb * sb)
                        + 2.0 * cross
                        + c0 * c0 * road.q[0]
                        + c1 * c1 * road.q[1]
                        + 2.0 * c0 * c1 * road.q[2]
                }
            };
            self.sum_sq[j] += acc;
        }
        self.time += h;
    }

    /// The RMS values (0 before anything has been accumulated).
    pub fn rms(&self) -> Indices {
        if self.time > 0.0 {
            self.sum_sq.map(|s| (s / self.time).max(0.0).sqrt())
        } else {
            [0.0; 6]
        }
    }

    /// Accumulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The accumulated integrals of the squares, `rms^2 * time`.
    pub fn integrals(&self) -> Indices {
        self.sum_sq
    }
}

/// The right-hand side at the current state and road, kept from the end of the last step:
/// the next step's first stage, the outputs and the events all need it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct AtNow {
    k1: State,
    forces: Forces,
    road: RoadSample,
}

/// One internal step's result, not yet committed.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Stepped {
    t1: f64,
    y: State,
    end: AtNow,
    /// The running RMS after the step.
    rms: RunningRms,
}

/// Everything derived from the parameters; rebuilt, never trusted from a snapshot.
#[derive(Clone, Debug, PartialEq)]
struct Derived {
    veh: Vehicle,
    coef: [BranchCoef; 2],
    couplings: Couplings,
    /// Whether an index couples to both wheels' roads (S1): then the step's road integrals
    /// include `int z_front z_rear`.
    road_cross: bool,
    statics: Statics,
    /// Static `q` on a flat road: the reference of the heave and pitch outputs.
    q_flat: [f64; 4],
}

impl Default for Derived {
    fn default() -> Self {
        let p = Params::default();
        let veh = Vehicle::new(&p);
        let couplings = couplings(&veh);
        Derived {
            road_cross: couples_both(&couplings),
            couplings,
            veh,
            coef: [BranchCoef::INACTIVE; 2],
            statics: Statics::default(),
            q_flat: [0.0; 4],
        }
    }
}

/// A half-car simulation in progress.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Simulation {
    params: Params,
    road: Road,
    t_start: f64,
    t: f64,
    /// Index of the last grid point at or before `t`.
    k: u64,
    y: State,
    rms: RunningRms,
    stop_engagements: i32,
    tyre_liftoffs: i32,
    engaged: [bool; 2],
    lifted: [bool; 2],
    /// Set for Model Exchange: the importer integrates, and `advance` is refused.
    continuous: Option<continuous::Continuous>,
    /// The caller's time when it lies inside the internal step after `t` (built-in road): the
    /// trajectory stays on the grid, and the outputs at this time come from `ahead`.
    t_out: Option<f64>,
    /// That step, computed ahead (rebuilt from the state when missing).
    #[serde(skip)]
    ahead: Option<Ahead>,
    /// The outputs at `t_out`, once asked for (a master reads them one variable at a time).
    #[serde(skip)]
    inside: Option<(f64, Outputs)>,
    #[serde(skip)]
    derived: Derived,
    #[serde(skip)]
    now: Option<AtNow>,
    /// The S2 coefficients of the last few step lengths shorter than dt.
    #[serde(skip)]
    partial: PartialCoefs,
}

/// How many step lengths shorter than dt keep their S2 coefficients.
const PARTIAL_LENGTHS: usize = 8;

/// S2 coefficients for steps shorter than dt (at communication points), by exact length. A
/// master's communication points cut internal steps into lengths that differ in their last bits
/// (`0.001` comes back as `t_next - t` with a few different roundings), so one entry would keep
/// missing; a restored state recomputes them for the same exact lengths, bit for bit.
#[derive(Clone, Debug, Default, PartialEq)]
struct PartialCoefs {
    h: [f64; PARTIAL_LENGTHS],
    coef: [[BranchCoef; 2]; PARTIAL_LENGTHS],
    len: usize,
    next: usize,
}

impl PartialCoefs {
    fn get(&mut self, h: f64, veh: &Vehicle) -> [BranchCoef; 2] {
        if let Some(i) = self.h[..self.len].iter().position(|&x| x == h) {
            return self.coef[i];
        }
        let i = self.next;
        self.h[i] = h;
        self.coef[i] = BranchCoef::for_vehicle(veh, h);
        self.next = (i + 1) % PARTIAL_LENGTHS;
        self.len = (self.len + 1).min(PARTIAL_LENGTHS);
        self.coef[i]
    }
}

impl Simulation {
    /// A simulation at rest in its static equilibrium at `t_start`, on the road heights there
    /// (the internal road's, or `inputs` for an external road).
    pub fn new(params: Params, t_start: f64, inputs: &Inputs) -> Result<Simulation, ModelError> {
        if !t_start.is_finite() {
            return Err(ModelError::Inconsistent {
                name: "startTime",
                value: t_start,
                reason: "must be finite".into(),
            });
        }
        inputs.check_ranges()?;
        let derived = derive(&params)?;
        let external = ExternalRoad {
            value: [inputs.zr_front, inputs.zr_rear],
            slope: [0.0; 2],
            t_anchor: t_start,
        };
        let mut road = Road::new(&params, t_start, external);
        let zr = road.at(t_start).zr;
        let q = derived
            .veh
            .static_equilibrium(zr)
            .map_err(|reason| ModelError::Equilibrium { reason })?;
        let mut y = [0.0; NY];
        y[..4].copy_from_slice(&q);
        Ok(Simulation {
            params,
            road,
            t_start,
            t: t_start,
            k: 0,
            y,
            rms: RunningRms::default(),
            stop_engagements: 0,
            tyre_liftoffs: 0,
            engaged: [false; 2],
            lifted: [false; 2],
            continuous: None,
            t_out: None,
            ahead: None,
            inside: None,
            derived,
            now: None,
            partial: PartialCoefs::default(),
        })
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Current time [s]: the caller's, which may lie inside the next internal step.
    pub fn time(&self) -> f64 {
        self.t_out.unwrap_or(self.t)
    }

    pub fn statics(&self) -> &Statics {
        &self.derived.statics
    }

    /// The state `[q, q', u]` at the last internal step (`grid_time`).
    pub fn state(&self) -> &State {
        &self.y
    }

    /// The time of the last internal step [s].
    pub fn grid_time(&self) -> f64 {
        self.t
    }

    /// The running RMS accumulated up to the last internal step (`grid_time`); the outputs
    /// give it at the current time.
    pub fn rms(&self) -> &RunningRms {
        &self.rms
    }

    /// New ISD parameters (the tunables `b1, b2, c1, c2`), effective from the current time on.
    /// In S1 this refactors the mass matrix; in S2 the branch force is kept continuous except
    /// that a change of `c` rescales it (`u = c*(x' - s)` with the inerter speed `s` continuous).
    pub fn set_isd(&mut self, b: [f64; 2], c: [f64; 2]) -> Result<(), ModelError> {
        let mut p = self.params.clone();
        (p.b1, p.b2, p.c1, p.c2) = (b[0], b[1], c[0], c[1]);
        p.check_ranges()?;
        let mut veh = self.derived.veh.clone();
        veh.set_isd(b, c);
        check_stability(
            &p,
            &veh,
            [
                self.derived.statics.x1_static,
                self.derived.statics.x2_static,
            ],
        )?;
        // The change takes effect now: the state must be at the current time.
        self.step_to_caller()?;
        if veh.layout == Layout::S2 {
            let before = [self.y[8], self.y[9]];
            for i in 0..2 {
                let (c_old, c_new) = (self.derived.veh.damping[i], c[i]);
                self.y[8 + i] = if veh.branch_active(i) && c_old > 0.0 {
                    self.y[8 + i] * c_new / c_old
                } else {
                    0.0
                };
            }
            if let Some(c) = self.continuous.as_mut() {
                c.states_changed |= before != [self.y[8], self.y[9]];
            }
        }
        self.derived.coef = BranchCoef::for_vehicle(&veh, p.dt);
        self.derived.couplings = couplings(&veh);
        self.derived.road_cross = couples_both(&self.derived.couplings);
        self.derived.veh = veh;
        self.params = p;
        self.now = None;
        self.partial = PartialCoefs::default();
        Ok(())
    }

    /// Shares the internal road up to `t_end` with every other simulation of the process on
    /// the same road (see `model::road::cache`): for a master that knows its stop time, so that
    /// repeated runs on one road generate it once. It changes no result.
    pub fn share_road(&mut self, t_end: f64) {
        if let Road::Internal(road) = &mut self.road {
            road.share(t_end);
        }
    }

    /// The external road from now on: `value` at the current time, ramped with `slope` [m/s].
    pub fn set_road_input(&mut self, value: [f64; 2], slope: [f64; 2]) -> Result<(), ModelError> {
        for (i, (v, s)) in value.iter().zip(&slope).enumerate() {
            let name = if i == 0 { "zr_front" } else { "zr_rear" };
            if !v.is_finite() || !s.is_finite() {
                let value = if v.is_finite() { *s } else { *v };
                return Err(ModelError::Inconsistent {
                    name,
                    value,
                    reason: "must be finite".into(),
                });
            }
        }
        // (A step is computed ahead only on the built-in road, so there is none to finish.)
        if let Road::External(r) = &mut self.road {
            *r = ExternalRoad {
                value,
                slope,
                t_anchor: self.t,
            };
            self.now = None;
        }
        Ok(())
    }

    /// Integrates up to `t_end`, reporting events. On error the state stays at the last
    /// successful internal step (`self.time()` tells which).
    pub fn advance(
        &mut self,
        t_end: f64,
        on_event: &mut dyn FnMut(Event),
    ) -> Result<(), ModelError> {
        if self.continuous.is_some() {
            return Err(ModelError::Inconsistent {
                name: "time",
                value: t_end,
                reason: "a Model Exchange simulation does not step itself: its importer \
                         integrates the continuous states"
                    .into(),
            });
        }
        // The caller's time moving on inside the step computed ahead (a master communicating
        // more often than dt): nothing to compute. Here, not in `advance_grid`, where the
        // set-up of its step loop came first.
        if self.t_out.is_some() {
            let grid_next = self.t_start + (self.k + 1) as f64 * self.params.dt;
            if t_end < grid_next - 1e-12 * (1.0 + t_end.abs()) {
                self.t_out = Some(t_end);
                return Ok(());
            }
        }
        match self.params.layout {
            Layout::S0 => self.advance_layout::<S0>(t_end, on_event),
            Layout::S1 => self.advance_layout::<S1>(t_end, on_event),
            Layout::S2 => self.advance_layout::<S2>(t_end, on_event),
        }
    }

    fn advance_layout<const L: u8>(
        &mut self,
        t_end: f64,
        on_event: &mut dyn FnMut(Event),
    ) -> Result<(), ModelError> {
        let dense = matches!(self.road, Road::Internal(_));
        self.advance_grid::<L>(t_end, dense, on_event)
    }

    /// Walks the grid to `t_end`; with `dense`, a `t_end` inside a step computes the whole
    /// step ahead instead of splitting it.
    fn advance_grid<const L: u8>(
        &mut self,
        t_end: f64,
        dense: bool,
        on_event: &mut dyn FnMut(Event),
    ) -> Result<(), ModelError> {
        let dt = self.params.dt;
        let t_settle = self.t_start + self.params.t_settle;
        let eps = 1e-12 * (1.0 + t_end.abs());
        if self.t_out.is_some() {
            // `advance` has served a `t_end` inside the step ahead: this one reaches its end.
            let grid_next = self.t_start + (self.k + 1) as f64 * dt;
            if self.ahead.is_none() {
                self.ahead = Some(self.compute_ahead::<L>()?);
            }
            // Committed from where it lies (a step ahead is some 600 bytes: moving it out
            // first was a good part of what a step inside a communication interval cost).
            if let Some(a) = &self.ahead {
                let s = &a.step;
                self.y = s.y;
                self.t = s.t1;
                if s.t1 == grid_next {
                    self.k += 1;
                }
                self.rms = s.rms.clone();
                self.now = Some(s.end.clone());
            }
            self.ahead = None;
            self.t_out = None;
        }
        let more = |t: f64| t_end - t > eps;
        if !more(self.t) {
            return Ok(());
        }
        // The right-hand side at the step's start stays a local through the loop (moved in and
        // out of `self.now` once per call, not twice per step); on an error `self.now` stays
        // empty and is evaluated again from the state.
        let mut now = match self.now.take() {
            Some(now) => now,
            None => self.eval_now::<L>()?,
        };
        loop {
            let grid_next = self.t_start + (self.k + 1) as f64 * dt;
            let mut t_next = if grid_next <= t_end + eps {
                grid_next
            } else {
                t_end
            };
            let crosses_settle = self.t < t_settle - eps && grid_next > t_settle + eps;
            if crosses_settle && t_next > t_settle + eps {
                t_next = t_settle;
            }
            self.watch(&now.forces, on_event);
            if dense && !crosses_settle && t_next < grid_next - eps {
                // The caller stops inside this step: take it whole, and serve `t_end` from it.
                let step = self.take_step::<L>(grid_next, &now, t_settle, eps)?;
                self.ahead = Some(Ahead { start: now, step });
                self.inside = None;
                self.t_out = Some(t_end);
                return Ok(());
            }
            let step = self.take_step::<L>(t_next, &now, t_settle, eps)?;
            self.y = step.y;
            self.t = step.t1;
            if step.t1 == grid_next {
                self.k += 1;
            }
            self.rms = step.rms;
            now = step.end;
            if !more(self.t) {
                break;
            }
        }
        self.now = Some(now);
        Ok(())
    }

    /// The internal step from `self.t` to `t_next`, from the right-hand side `now` at its start;
    /// nothing is committed.
    #[inline(always)]
    fn take_step<const L: u8>(
        &mut self,
        t_next: f64,
        now: &AtNow,
        t_settle: f64,
        eps: f64,
    ) -> Result<Stepped, ModelError> {
        let dt = self.params.dt;
        let h = t_next - self.t;
        let road = self.road.step(
            self.t,
            t_next,
            &now.road,
            self.derived.veh.has_tyre_damping(),
            self.derived.road_cross,
        );
        // A step shorter than dt (at a communication point) needs its own S2 coefficients.
        let coef = if L == S2 && (h - dt).abs() > eps {
            &self.partial.get(h, &self.derived.veh)
        } else {
            &self.derived.coef
        };
        let veh = &self.derived.veh;
        let y = step(&InLayout::<L>(veh), coef, &self.y, &now.k1, h, &road.stages)
            .map_err(|f| self.fault(f, t_next))?;
        if !y.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "the state",
                t: t_next,
            });
        }
        let mut k1 = [0.0; NY];
        let forces = veh
            .eval::<L>(&y, &road.end, &mut k1)
            .map_err(|f| self.fault(f, t_next))?;
        let mut rms = self.rms.clone();
        if self.t >= t_settle - eps {
            let end = (&forces, &road.end);
            self.add_rms(&mut rms, (&now.forces, &now.road), end, &road.integrals, h);
        }
        Ok(Stepped {
            t1: t_next,
            y,
            end: AtNow {
                k1,
                forces,
                road: road.end,
            },
            rms,
        })
    }

    /// Adds to `rms` the piece from `a` to `b` (forces and road at each end), `h` long.
    #[inline(always)]
    fn add_rms(
        &self,
        rms: &mut RunningRms,
        a: (&Forces, &RoadSample),
        b: (&Forces, &RoadSample),
        integrals: &RoadIntegrals,
        h: f64,
    ) {
        let statics = &self.derived.statics;
        let end = |(f, r): (&Forces, &RoadSample)| (indices(f, statics), r.zr, self.contact(f));
        let ((ya, za, ca), (yb, zb, cb)) = (end(a), end(b));
        rms.add_step(
            &StepEnd {
                y: &ya,
                zr: za,
                contact: ca,
            },
            &StepEnd {
                y: &yb,
                zr: zb,
                contact: cb,
            },
            &self.derived.couplings,
            integrals,
            h,
        );
    }

    /// The step ahead again, from the state (after a restore, or a change of parameters).
    /// Watching the step's start again counts nothing twice: the counters count changes.
    fn compute_ahead<const L: u8>(&mut self) -> Result<Ahead, ModelError> {
        let t_settle = self.t_start + self.params.t_settle;
        let grid_next = self.t_start + (self.k + 1) as f64 * self.params.dt;
        let eps = 1e-12 * (1.0 + grid_next.abs());
        let now = match self.now.take() {
            Some(now) => now,
            None => self.eval_now::<L>()?,
        };
        self.watch(&now.forces, &mut |_| {});
        let step = self.take_step::<L>(grid_next, &now, t_settle, eps)?;
        Ok(Ahead { start: now, step })
    }

    /// Brings the state to the caller's time inside a step computed ahead, by a step of that
    /// length (the old way), before something changes from now on.
    fn step_to_caller(&mut self) -> Result<(), ModelError> {
        let Some(t_out) = self.t_out.take() else {
            return Ok(());
        };
        self.ahead = None;
        self.inside = None;
        match self.params.layout {
            Layout::S0 => self.advance_grid::<S0>(t_out, false, &mut |_| {}),
            Layout::S1 => self.advance_grid::<S1>(t_out, false, &mut |_| {}),
            Layout::S2 => self.advance_grid::<S2>(t_out, false, &mut |_| {}),
        }
    }

    /// The right-hand side at the current state and road.
    fn eval_now<const L: u8>(&mut self) -> Result<AtNow, ModelError> {
        let road = self.road_at(self.t)?;
        let mut k1 = [0.0; NY];
        let forces = self
            .derived
            .veh
            .eval::<L>(&self.y, &road, &mut k1)
            .map_err(|f| self.fault(f, self.t))?;
        Ok(AtNow { k1, forces, road })
    }

    fn contact(&self, f: &Forces) -> usize {
        let one_sided = self.derived.veh.one_sided;
        (!one_sided || f.tyre[0] > 0.0) as usize | ((!one_sided || f.tyre[1] > 0.0) as usize) << 1
    }

    fn fault(&self, f: Fault, t: f64) -> ModelError {
        ModelError::GasSingular {
            corner: f.corner,
            t,
            x: f.x,
            ratio: f.ratio,
            min: self.params.gas_volume_min,
        }
    }

    /// Counts stop engagements and lift-offs at a step boundary.
    #[inline(always)]
    fn watch(&mut self, f: &Forces, on_event: &mut dyn FnMut(Event)) {
        let veh = &self.derived.veh;
        for i in 0..2 {
            let engaged = veh.strut[i].stop_engaged(f.x[i]);
            if engaged && !self.engaged[i] {
                self.stop_engagements = self.stop_engagements.saturating_add(1);
                on_event(Event::StopEngaged {
                    corner: i,
                    t: self.t,
                    x: f.x[i],
                });
            }
            self.engaged[i] = engaged;
            let lifted = veh.one_sided && f.tyre[i] <= 0.0;
            if lifted && !self.lifted[i] {
                self.tyre_liftoffs = self.tyre_liftoffs.saturating_add(1);
                on_event(Event::LiftOff {
                    corner: i,
                    t: self.t,
                });
            }
            self.lifted[i] = lifted;
        }
    }

    /// The road at `t`: read in step order while stepping, in any order for Model Exchange.
    fn road_at(&mut self, t: f64) -> Result<RoadSample, ModelError> {
        if self.continuous.is_none() {
            return Ok(self.road.at(t));
        }
        self.road
            .at_any(t)
            .map_err(|reach| ModelError::Inconsistent {
                name: "time",
                value: t,
                reason: format!(
                    "the built-in road is {} samples long at most in Model Exchange, which at this \
                 speed and road_ds reaches t = {reach} s: raise road_ds, or give the road \
                 through the inputs",
                    crate::model::road::cache::MAX_SAMPLES
                ),
            })
    }

    /// The right-hand side at the current time and state, evaluated once.
    fn at_now(&mut self) -> Result<&AtNow, ModelError> {
        if self.now.is_none() {
            let now = match self.params.layout {
                Layout::S0 => self.eval_now::<S0>()?,
                Layout::S1 => self.eval_now::<S1>()?,
                Layout::S2 => self.eval_now::<S2>()?,
            };
            self.now = Some(now);
        }
        Ok(self.now.as_ref().expect("just set"))
    }

    /// The road under both wheels now.
    pub fn road_now(&mut self) -> Result<RoadSample, ModelError> {
        self.road_at(self.time())
    }

    /// The outputs at the current time.
    pub fn outputs(&mut self) -> Result<Outputs, ModelError> {
        if let Some(t) = self.t_out {
            return self.outputs_inside(t);
        }
        let now = self.at_now()?;
        let (f, road) = (now.forces, now.road);
        let y = self.y;
        let rms = self.rms.rms();
        self.outputs_of(&y, &f, &road, rms, self.t)
    }

    /// The outputs at `t` inside the step computed ahead: the state from its dense output,
    /// the forces from the right-hand side there, the RMS over the part of the step up to `t`.
    fn outputs_inside(&mut self, t: f64) -> Result<Outputs, ModelError> {
        if let Some((at, out)) = &self.inside
            && *at == t
        {
            return Ok(out.clone());
        }
        if self.ahead.is_none() {
            let ahead = match self.params.layout {
                Layout::S0 => self.compute_ahead::<S0>()?,
                Layout::S1 => self.compute_ahead::<S1>()?,
                Layout::S2 => self.compute_ahead::<S2>()?,
            };
            self.ahead = Some(ahead);
        }
        let a = self.ahead.as_ref().expect("just set");
        let veh = &self.derived.veh;
        let y = dense::state_at(veh, a, self.t, &self.y, t);
        let start = a.start.clone();
        let road = self.road.at(t);
        let mut dy = [0.0; NY];
        let f = self
            .derived
            .veh
            .eval_any(&y, &road, &mut dy)
            .map_err(|f| self.fault(f, t))?;
        let mut rms = self.rms.clone();
        let t_settle = self.t_start + self.params.t_settle;
        if self.t >= t_settle - 1e-12 * (1.0 + t.abs()) {
            let part = self.road.step(
                self.t,
                t,
                &start.road,
                self.derived.veh.has_tyre_damping(),
                self.derived.road_cross,
            );
            let a = (&start.forces, &start.road);
            self.add_rms(&mut rms, a, (&f, &road), &part.integrals, t - self.t);
        }
        let out = self.outputs_of(&y, &f, &road, rms.rms(), t)?;
        self.inside = Some((t, out.clone()));
        Ok(out)
    }

    /// The outputs from the state, forces, road and RMS at time `t`.
    fn outputs_of(
        &self,
        y: &State,
        f: &Forces,
        road: &RoadSample,
        rms: Indices,
        t: f64,
    ) -> Result<Outputs, ModelError> {
        let f = *f;
        let idx = indices(&f, &self.derived.statics);
        let q0 = &self.derived.q_flat;
        let out = Outputs {
            body_acc: idx[0],
            pitch_acc: idx[1],
            sws_front: idx[2],
            sws_rear: idx[3],
            dtl_front: idx[4],
            dtl_rear: idx[5],
            rms_body_acc: rms[0],
            rms_pitch_acc: rms[1],
            rms_sws_front: rms[2],
            rms_sws_rear: rms[3],
            rms_dtl_front: rms[4],
            rms_dtl_rear: rms[5],
            body_heave: y[0] - q0[0],
            body_pitch: y[1] - q0[1],
            axle_heave_front: y[2] - q0[2],
            axle_heave_rear: y[3] - q0[3],
            strut_force_front: f.strut[0],
            strut_force_rear: f.strut[1],
            isd_force_front: f.isd[0],
            isd_force_rear: f.isd[1],
            tyre_force_front: f.tyre[0],
            tyre_force_rear: f.tyre[1],
            road_front: road.zr[0],
            road_rear: road.zr[1],
            stop_engagements: self.stop_engagements,
            tyre_liftoffs: self.tyre_liftoffs,
        };
        let reals = [
            out.body_acc,
            out.pitch_acc,
            out.strut_force_front,
            out.strut_force_rear,
            out.tyre_force_front,
            out.tyre_force_rear,
        ];
        if !reals.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite {
                what: "an output",
                t,
            });
        }
        Ok(out)
    }

    /// Re-derives everything a snapshot does not carry, and checks that untrusted restored
    /// data is coherent (a corrupted snapshot must be refused, not simulated).
    pub fn rebuild(&mut self) -> Result<(), ModelError> {
        let bad = |what: &str| ModelError::CorruptState {
            what: what.to_string(),
        };
        let derived = derive(&self.params)?;
        if !(self.t.is_finite() && self.t_start.is_finite() && self.t >= self.t_start) {
            return Err(bad("its time is not finite or lies before its start"));
        }
        // Everything the road derives from the parameters must be what they give now, and the
        // generated samples must be where a run to this time leaves them.
        let fresh = Road::new(&self.params, self.t_start, ExternalRoad::default());
        let road_ok = match (&self.road, &fresh) {
            (Road::Internal(r), Road::Internal(f)) => {
                r.is_consistent_with(f, self.t, self.continuous.is_some())
            }
            (Road::External(r), Road::External(_)) => {
                r.value.iter().chain(&r.slope).all(|v| v.is_finite()) && r.t_anchor.is_finite()
            }
            _ => false,
        };
        if !road_ok {
            return Err(bad("its road does not match its parameters and time"));
        }
        if !self.y.iter().all(|v| v.is_finite()) {
            return Err(bad("its state vector is not finite"));
        }
        let grid = self.t_start + self.k as f64 * self.params.dt;
        let off_grid = grid > self.t + 1e-9 * (1.0 + self.t.abs())
            || self.t - grid > self.params.dt * (1.0 + 1e-9);
        // Model Exchange has no grid: k stays 0.
        let bad_grid = match &self.continuous {
            None => off_grid,
            Some(_) => self.k != 0,
        };
        if bad_grid {
            return Err(bad("its step grid does not match its time"));
        }
        // Each step's mean-square increment is a sum of squares (see RunningRms), but it is
        // computed from terms far larger than a small index: only finiteness is required.
        let window = (self.t - (self.t_start + self.params.t_settle)).max(0.0);
        if !(self.rms.time >= 0.0
            && self.rms.time <= window * (1.0 + 1e-9) + 1e-9
            && self.rms.sum_sq.iter().all(|s| s.is_finite()))
        {
            return Err(bad("its RMS accumulator does not match its time"));
        }
        if let Some(t_out) = self.t_out {
            let next = self.t_start + (self.k + 1) as f64 * self.params.dt;
            let inside = self.t < t_out && t_out < next;
            if !(inside && matches!(self.road, Road::Internal(_)) && self.continuous.is_none()) {
                return Err(bad(
                    "its time inside a step does not lie inside the next step",
                ));
            }
        }
        self.ahead = None;
        self.inside = None;
        if !self.continuous_is_consistent() {
            return Err(bad(
                "its Model Exchange event state does not match its time",
            ));
        }
        self.derived = derived;
        self.now = None;
        Ok(())
    }
}

/// The six indices from the forces at one instant.
#[inline(always)]
fn indices(f: &Forces, s: &Statics) -> Indices {
    [
        f.qdd[0],
        f.qdd[1],
        f.x[0] - s.x1_static,
        f.x[1] - s.x2_static,
        s.Ft1_static - f.tyre[0],
        s.Ft2_static - f.tyre[1],
    ]
}

/// Validates the parameters together and derives the vehicle, the static equilibrium on a flat
/// road and the step's branch coefficients.
fn derive(p: &Params) -> Result<Derived, ModelError> {
    p.check_ranges()?;
    let inconsistent = |name, value, reason: String| ModelError::Inconsistent {
        name,
        value,
        reason,
    };
    if p.x_rebound >= p.x_jounce {
        return Err(inconsistent(
            "x_rebound",
            p.x_rebound,
            format!(
                "the rebound stop must lie below the jounce stop x_jounce = {}",
                p.x_jounce
            ),
        ));
    }
    let veh = Vehicle::new(p);
    let ratio_at_jounce = veh.strut[0].volume_ratio(p.x_jounce);
    if ratio_at_jounce < p.gas_volume_min {
        return Err(inconsistent(
            "x_jounce",
            p.x_jounce,
            format!(
                "at the jounce stop the gas volume ratio 1 - kappa*x/H0 = {ratio_at_jounce:.4} is \
                 already below gas_volume_min = {}: the stop must engage before the gas law's \
                 singularity",
                p.gas_volume_min
            ),
        ));
    }
    let q_flat = veh
        .static_equilibrium([0.0; 2])
        .map_err(|reason| ModelError::Equilibrium { reason })?;
    let x = [
        -q_flat[0] + p.a * q_flat[1] + q_flat[2],
        -q_flat[0] - p.b * q_flat[1] + q_flat[3],
    ];
    let loads = veh.static_strut_loads();
    for i in 0..2 {
        let which = crate::model::error::corner_name(i);
        if x[i] >= p.x_jounce {
            return Err(inconsistent(
                "m3",
                p.m3,
                format!(
                    "the {which} strut's static load of {:.1} N compresses it to x = {:.4} m, beyond \
                     the jounce stop x_jounce = {}: the gas spring cannot carry this load before \
                     the stop (raise P0 or A1, move the stop, or lower the load)",
                    loads[i], x[i], p.x_jounce
                ),
            ));
        }
        if x[i] <= p.x_rebound {
            return Err(inconsistent(
                "x_rebound",
                p.x_rebound,
                format!(
                    "the {which} strut's static position x = {:.4} m lies on the rebound stop \
                     (the gas preload A1*P0 exceeds the static load by too much)",
                    x[i]
                ),
            ));
        }
    }
    let statics = Statics {
        x1_static: x[0],
        x2_static: x[1],
        k1_static: veh.strut[0].gas_stiffness(x[0]),
        k2_static: veh.strut[1].gas_stiffness(x[1]),
        Ft1_static: p.kt1 * (0.0 - q_flat[2]),
        Ft2_static: p.kt2 * (0.0 - q_flat[3]),
        Cp_effective: Vehicle::cp_effective(p),
        Gd_effective: gd_of(p),
    };
    check_stability(p, &veh, x)?;
    let coef = BranchCoef::for_vehicle(&veh, p.dt);
    let couplings = couplings(&veh);
    Ok(Derived {
        road_cross: couples_both(&couplings),
        couplings,
        veh,
        coef,
        statics,
        q_flat,
    })
}

/// Refuses a `dt` too large for the integrator: linearised at the static position with both
/// stops engaged (the stiffest the vehicle gets), one step must not amplify any mode.
fn check_stability(p: &Params, veh: &Vehicle, xs: [f64; 2]) -> Result<(), ModelError> {
    // Neutral modes (rigid motions, the S2 branch's conserved combination) sit at 1 to round-off.
    let Some(at_dt) = amplification(veh, xs, p.dt) else {
        return Err(ModelError::Inconsistent {
            name: "parameters",
            value: f64::NAN,
            reason: "the linearised car is not finite with these values (a mass near 0, or a \
                     stiffness or damping beyond any physical size): its stability cannot be \
                     assessed"
                .into(),
        });
    };
    let stable = |h: f64| amplification(veh, xs, h).is_some_and(|a| a <= 1.0 + 1e-9);
    if at_dt <= 1.0 + 1e-9 {
        return Ok(());
    }
    let (mut lo, mut hi) = (0.0, p.dt);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) { lo = mid } else { hi = mid }
    }
    Err(ModelError::Inconsistent {
        name: "dt",
        value: p.dt,
        reason: format!(
            "too large for the integrator with these parameters: with the stops engaged (the \
             stiffest case) a step amplifies the fastest mode; stable up to dt = {lo:.3e} s"
        ),
    })
}

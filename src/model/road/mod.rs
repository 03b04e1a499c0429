//! Road input (docs/MODEL.md §6): the ISO 8608 random road generated along the track, or the
//! external road given through the inputs.
//!
//! The internal profile is an Ornstein-Uhlenbeck sequence on a spatial grid of spacing `ds`:
//! `z_0 = sigma*xi_0`, `z_j = phi*z_{j-1} + sigma*sqrt(1 - phi^2)*xi_j`, `phi = exp(-2*pi*n00*ds)`,
//! `sigma^2 = pi*n0^2*Gd/(2*n00)`. At speed `u` this is exactly docs/MODEL.md's ISO-exact
//! time-domain process (`alpha = 2*pi*n00*u`, `beta = sqrt(2)*pi*n0*sqrt(Gd*u)`) sampled every
//! `ds/u`. The road between samples is linear. It depends on its parameters only, never on any
//! step size.
//!
//! One file per job: `rng` (the random numbers), `profile` (one generated profile), `cache`
//! (the sequences shared by every simulation in the process), `sums` (block prefix
//! sums of a profile's samples), `internal` (the profile under
//! both wheels), `external` (the road given through the inputs), `integrals` (the road's exact
//! integrals over a step). This module is the face the solver sees: [`Road`] and its
//! [`step`](Road::step).

pub mod cache;
mod external;
mod integrals;
mod internal;
mod profile;
mod rng;
mod sums;

pub use external::ExternalRoad;
pub use integrals::RoadIntegrals;
pub use internal::{INDEPENDENT_SEED_XOR, InternalRoad};
pub use profile::Profile;
pub use rng::{PolarNormal, Xoshiro256Plus};

use super::types::{Params, RoadClass, RoadSource};
use serde::{Deserialize, Serialize};

/// ISO 8608 reference spatial frequency [1/m].
pub const N0: f64 = 0.1;

/// `Gd(n0)` [m^3] of the road class, or `Gd_n0` for `custom`.
pub fn gd_of(p: &Params) -> f64 {
    let k = match p.road_class {
        RoadClass::A => 0,
        RoadClass::B => 1,
        RoadClass::C => 2,
        RoadClass::D => 3,
        RoadClass::E => 4,
        RoadClass::F => 5,
        RoadClass::G => 6,
        RoadClass::H => 7,
        RoadClass::Custom => return p.Gd_n0,
    };
    16e-6 * 4f64.powi(k)
}

/// Road displacement [m] and velocity [m/s] under the front (0) and rear (1) wheels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RoadSample {
    pub zr: [f64; 2],
    pub zrd: [f64; 2],
}

/// Where the wheels' road comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
// One per simulation: its size does not matter, an indirection on every road read would.
#[allow(clippy::large_enum_variant)]
pub enum Road {
    Internal(InternalRoad),
    External(ExternalRoad),
}

impl Road {
    pub fn new(p: &Params, t_start: f64, external: ExternalRoad) -> Self {
        match p.road_source {
            RoadSource::Internal => Road::Internal(InternalRoad::new(p, t_start, p.dt)),
            RoadSource::External => Road::External(external),
        }
    }

    #[inline]
    pub fn at(&mut self, t: f64) -> RoadSample {
        match self {
            Road::Internal(r) => r.at(t),
            Road::External(r) => r.at(t),
        }
    }

    /// [`at`](Self::at) for reads in any order (Model Exchange): see
    /// [`InternalRoad::at_any`]. `Err` with the last time the internal road reaches.
    pub fn at_any(&mut self, t: f64) -> Result<RoadSample, f64> {
        match self {
            Road::Internal(r) => r.at_any(t),
            Road::External(r) => Ok(r.at(t)),
        }
    }

    /// What an internal step over `[t0, t1]` needs of the road, given the exact road `r0`
    /// at `t0` (which the first stage, the outputs and the events use).
    #[inline]
    /// `cross`: whether `int z_0 z_1` (`RoadIntegrals::q[2]`) is needed (an index that
    /// couples to both wheels' roads); otherwise it is left at zero.
    pub fn step(
        &mut self,
        t0: f64,
        t1: f64,
        r0: &RoadSample,
        slopes: bool,
        cross: bool,
    ) -> StepRoad {
        let h = t1 - t0;
        let end = self.at(t1);
        let integrals = match self {
            Road::Internal(road) => road.integrals(t0, t1, r0.zr, end.zr, cross),
            Road::External(_) => RoadIntegrals::linear(r0.zr, end.zr, h),
        };
        let inv = StepInverse::new(h);
        let mut stages = [RoadSample::default(); 3];
        for w in 0..2 {
            let [m0, m1, m2] = integrals.moments(w, h);
            let z0 = r0.zr[w];
            let z = inv.matched(z0, [m0, m1, m2]);
            for s in 0..3 {
                stages[s].zr[w] = z[s];
            }
            if slopes {
                // zr' by parts: int (h-t)^k zr' dt = (k = 0: z(h)) - h^k z(0) + k int (h-t)^(k-1) zr dt.
                let v = inv.matched(
                    r0.zrd[w],
                    [end.zr[w] - z0, m0 - h * z0, 2.0 * m1 - h * h * z0],
                );
                for s in 0..3 {
                    stages[s].zrd[w] = v[s];
                }
            }
        }
        StepRoad {
            stages,
            end,
            integrals,
        }
    }
}

/// `6/h`, `6/h^2`, `6/h^3` of one step: one division instead of a dozen.
struct StepInverse {
    k1: f64,
    k2: f64,
    k3: f64,
}

impl StepInverse {
    #[inline(always)]
    fn new(h: f64) -> Self {
        let i = 1.0 / h;
        StepInverse {
            k1: 6.0 * i,
            k2: 6.0 * i * i,
            k3: 6.0 * i * i * i,
        }
    }

    /// Stage values `[r2, r3, r4]` for an RK4 step with the forcing's exact start value `r0`
    /// and its moments `M_k = int (h - tau)^k r dtau` over the step.
    ///
    /// The internal road is rough: linear between samples, with a kink at every sample, so
    /// its point values at the stage times misstate what the wheel integrates. For a linear
    /// system `y' = A y + B r(t)`, RK4's result depends on `r` only through
    /// `h/6 (r0 + 2 r2 + 2 r3 + r4)`, `h^2/6 (r0 + r2 + r3)` and `h^3/6 (r0 + r2)` at orders
    /// `A^0, A^1, A^2`, where the exact solution has `M_0, M_1, M_2`. Matching them makes the
    /// step exact in the forcing to that order whatever the road's roughness. For a road
    /// linear over the step they are the plain stage values.
    #[inline(always)]
    fn matched(&self, r0: f64, [m0, m1, m2]: [f64; 3]) -> [f64; 3] {
        let r2 = self.k3 * m2 - r0;
        let sum23 = self.k2 * m1 - r0;
        [r2, sum23 - r2, self.k1 * m0 - r0 - 2.0 * sum23]
    }
}

/// The road as one internal step sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepRoad {
    /// Road values for the RK4 stages 2, 3 and 4 (see `matched`).
    pub stages: [RoadSample; 3],
    /// The exact road at the step's end.
    pub end: RoadSample,
    pub integrals: RoadIntegrals,
}

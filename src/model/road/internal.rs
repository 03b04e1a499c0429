//! The built-in road: the generated profile read under both wheels.

use super::cache::{self, BLOCK};
use super::profile::Profile;
use super::{N0, RoadSample, gd_of};
use crate::model::types::{Params, RearTrack};
use serde::{Deserialize, Serialize};

/// The built-in road: one profile along the track, read under the front wheel and, delayed by
/// the wheelbase, under the rear one (or a second profile for `independent`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InternalRoad {
    pub(super) front: Profile,
    pub(super) rear: Option<Profile>,
    pub(super) track: RearTrack,
    /// Sample position of the front wheel at the start time.
    pub(super) p0: f64,
    /// Samples travelled per second: `u/ds`.
    pub(super) rate: f64,
    /// Wheelbase in samples: `(a+b)/ds`.
    pub(super) delay: f64,
    pub(super) t_start: f64,
}

/// Seed of the second, independent profile.
pub const INDEPENDENT_SEED_XOR: u64 = 0x9e37_79b9_7f4a_7c15;

impl InternalRoad {
    /// `max_step`: the longest internal step, which sets how far ahead the front wheel reads.
    pub fn new(p: &Params, t_start: f64, max_step: f64) -> Self {
        let gd = gd_of(p);
        let sigma = (std::f64::consts::PI * N0 * N0 * gd / (2.0 * p.n00)).sqrt();
        let phi = (-2.0 * std::f64::consts::PI * p.n00 * p.road_ds).exp();
        let delay = (p.a + p.b) / p.road_ds;
        // As hpis_ck.c: the rear wheel starts two samples into the sequence.
        let p0 = (delay + 1e-9).floor() + 2.0;
        let rate = p.speed / p.road_ds;
        let capacity = (delay + rate * max_step).ceil() as usize + 8;
        let seed = p.seed as u64;
        let rear = (p.rear_track == RearTrack::Independent)
            .then(|| Profile::new(seed ^ INDEPENDENT_SEED_XOR, sigma, phi, capacity));
        InternalRoad {
            front: Profile::new(seed, sigma, phi, capacity),
            rear,
            track: p.rear_track,
            p0,
            rate,
            delay,
            t_start,
        }
    }

    /// Reads the road up to time `t_end` from the process's shared sequences
    /// ([`Profile::share`]): a run on a road some earlier run has generated does not generate
    /// it again. Results are the same either way.
    pub fn share(&mut self, t_end: f64) {
        let n = self.p0 + self.rate * (t_end - self.t_start) + 3.0;
        if !(n.is_finite() && n > 0.0 && n <= cache::MAX_SAMPLES as f64) {
            return;
        }
        self.front.share(n as u64);
        if let Some(r) = self.rear.as_mut() {
            r.share(n as u64);
        }
    }

    /// Road displacement and its time derivative under both wheels at time `t`.
    #[inline]
    pub fn at(&mut self, t: f64) -> RoadSample {
        let pf = self.p0 + self.rate * (t - self.t_start);
        let (zf, sf) = self.front.at(pf);
        let (zb, sb) = match self.track {
            RearTrack::Delayed => self.front.at(pf - self.delay),
            RearTrack::Same => (zf, sf),
            RearTrack::Independent => match self.rear.as_mut() {
                Some(r) => r.at(pf),
                None => (zf, sf),
            },
        };
        RoadSample {
            zr: [zf, zb],
            zrd: [sf * self.rate, sb * self.rate],
        }
    }

    /// The road at any time from the start on, read in any order: for a Model Exchange
    /// integrator, which steps ahead, rejects a step and goes back. The ring holds only the
    /// window a fixed step can reach, so these reads come from the process's shared sequence,
    /// lengthened (doubling) as they go further. `Err` with the last time it reaches when `t`
    /// lies beyond [`cache::MAX_SAMPLES`] samples.
    pub fn at_any(&mut self, t: f64) -> Result<RoadSample, f64> {
        let need = self.p0 + self.rate * (t - self.t_start) + 3.0;
        let max = cache::MAX_SAMPLES as f64;
        if need.is_nan() || need > max {
            return Err(self.t_start + (max - 3.0 - self.p0) / self.rate);
        }
        let have = self.front.shared_len();
        if need > have as f64 {
            let n = (need as u64)
                .max(2 * have)
                .max(self.front.generated)
                .min(cache::MAX_SAMPLES);
            self.front.share(n);
            if let Some(r) = self.rear.as_mut() {
                r.share(n);
            }
        }
        Ok(self.at(t))
    }

    /// Whether a restored road is the one its parameters give (`fresh`), read up to time `t`:
    /// the same geometry and profiles, with the samples generated so far where a run to `t`
    /// leaves them. So a corrupted position cannot make the next step generate without end
    /// or read samples outside the window. With `random_access` (see [`at_any`](Self::at_any))
    /// reads may have gone anywhere up to the shared sequences' cap.
    pub fn is_consistent_with(&self, fresh: &InternalRoad, t: f64, random_access: bool) -> bool {
        let same = self.track == fresh.track
            && self.p0 == fresh.p0
            && self.rate == fresh.rate
            && self.delay == fresh.delay
            && self.t_start == fresh.t_start
            && self.rear.is_some() == fresh.rear.is_some();
        if !(same && self.is_consistent()) {
            return false;
        }
        let pf = self.p0 + self.rate * (t - self.t_start);
        let reach = |p: &Profile| {
            if random_access {
                p.generated <= cache::MAX_SAMPLES
            } else {
                (p.generated as f64) <= pf + 3.0 + BLOCK as f64
                    && p.generated as f64 + p.ring.len() as f64 >= pf - self.delay + 1.0
            }
        };
        let ok = |p: &Profile, f: &Profile| {
            p.phi == f.phi
                && p.innovation == f.innovation
                && p.seed == f.seed
                && p.sigma == f.sigma
                && p.ring.len() == f.ring.len()
                && reach(p)
        };
        ok(&self.front, &fresh.front)
            && self
                .rear
                .as_ref()
                .zip(fresh.rear.as_ref())
                .is_none_or(|(r, f)| ok(r, f))
    }

    fn is_consistent(&self) -> bool {
        self.front.is_consistent()
            && self.rear.as_ref().is_none_or(Profile::is_consistent)
            && (self.track == RearTrack::Independent) == self.rear.is_some()
            && self.p0.is_finite()
            && self.rate.is_finite()
            && self.rate >= 0.0
            && self.delay.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rear_follows_the_front_track() {
        let p = Params {
            speed: 10.0,
            road_ds: 0.025,
            ..Params::default()
        };
        let mut road = InternalRoad::new(&p, 0.0, p.dt);
        let tau = (p.a + p.b) / p.speed;
        let mut fronts = Vec::new();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            fronts.push(road.at(t).zr[0]);
        }
        let mut road = InternalRoad::new(&p, 0.0, p.dt);
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            let rear = road.at(t + tau).zr[1];
            assert!((rear - fronts[k]).abs() < 1e-15, "k = {k}");
        }
    }

    #[test]
    fn road_does_not_depend_on_how_it_is_read() {
        let p = Params::default();
        let mut a = InternalRoad::new(&p, 0.0, p.dt);
        let mut b = InternalRoad::new(&p, 0.0, p.dt);
        // a read on a fine grid, b only at a few points: same values.
        let mut fine = Vec::new();
        for k in 0..=10_000 {
            fine.push(a.at(k as f64 * 1e-3));
        }
        for k in (0..=10_000).step_by(997) {
            assert_eq!(b.at(k as f64 * 1e-3), fine[k]);
        }
    }

    #[test]
    fn random_access_reads_what_a_forward_run_reads() {
        let p = Params {
            rear_track: RearTrack::Independent,
            ..Params::default()
        };
        let mut forward = InternalRoad::new(&p, 0.0, p.dt);
        let times: Vec<f64> = (0..=4000).map(|k| k as f64 * 5e-3).collect();
        let fine: Vec<RoadSample> = times.iter().map(|&t| forward.at(t)).collect();
        // Back and forth, far ahead first, as an integrator with rejected steps would read.
        let mut any = InternalRoad::new(&p, 0.0, p.dt);
        for k in [4000, 0, 3999, 1, 2000, 17, 1999, 4000, 2] {
            assert_eq!(any.at_any(times[k]), Ok(fine[k]), "t = {}", times[k]);
        }
        let beyond = any.at_any(1e9).expect_err("beyond the cap");
        assert!(beyond > 0.0 && any.at_any(beyond * 0.999).is_ok());
    }

    #[test]
    fn independent_rear_is_uncorrelated() {
        let p = Params {
            rear_track: RearTrack::Independent,
            ..Params::default()
        };
        let mut r = InternalRoad::new(&p, 0.0, p.dt);
        let (mut sff, mut srr, mut sfr) = (0.0, 0.0, 0.0);
        for k in 0..400_000 {
            let s = r.at(k as f64 * 0.01);
            sff += s.zr[0] * s.zr[0];
            srr += s.zr[1] * s.zr[1];
            sfr += s.zr[0] * s.zr[1];
        }
        let rho = sfr / (sff * srr).sqrt();
        // ~550 correlation lengths: |rho| of two independent tracks stays well below 0.15.
        assert!(rho.abs() < 0.15, "correlation {rho}");
    }
}

//! Road input (MODEL.md section 6): the ISO 8608 random road generated along the track, or the
//! external road given through the inputs.
//!
//! The internal profile is an Ornstein-Uhlenbeck sequence on a spatial grid of spacing `ds`:
//! `z_0 = sigma*xi_0`, `z_j = phi*z_{j-1} + sigma*sqrt(1 - phi^2)*xi_j`, `phi = exp(-2*pi*n00*ds)`,
//! `sigma^2 = pi*n0^2*Gd/(2*n00)`. At speed `u` this is exactly MODEL.md's ISO-exact time-domain
//! process (`alpha = 2*pi*n00*u`, `beta = sqrt(2)*pi*n0*sqrt(Gd*u)`) sampled every `ds/u`. The
//! road between samples is linear. It depends on its parameters only, never on any step size.
//!
//! Random numbers: xoshiro256+ seeded by splitmix64, normals by Marsaglia's polar method: the
//! same generator as `shared/bench/hpis_ck.c`, so at `ds = u*dt0` both see the same road.

use super::types::{Params, RearTrack, RoadClass, RoadSource};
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

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// xoshiro256+ (Blackman and Vigna), seeded by four splitmix64 outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Xoshiro256Plus {
    s: [u64; 4],
}

impl Xoshiro256Plus {
    pub fn from_seed(seed: u64) -> Self {
        let mut x = seed;
        Xoshiro256Plus {
            s: std::array::from_fn(|_| splitmix64(&mut x)),
        }
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on [0, 1) from the top 53 bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Standard normals by Marsaglia's polar method (pairs; the second is kept for the next call).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolarNormal {
    rng: Xoshiro256Plus,
    spare: Option<f64>,
}

impl PolarNormal {
    pub fn from_seed(seed: u64) -> Self {
        PolarNormal {
            rng: Xoshiro256Plus::from_seed(seed),
            spare: None,
        }
    }

    #[inline]
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        loop {
            let u = 2.0 * self.rng.uniform() - 1.0;
            let v = 2.0 * self.rng.uniform() - 1.0;
            let q = u * u + v * v;
            if q < 1.0 && q != 0.0 {
                let f = (-2.0 * q.ln() / q).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }
}

/// One road profile: the OU sequence, generated on demand into a ring buffer that holds the
/// window the wheels can still reach (the wheelbase plus one step).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    normal: PolarNormal,
    phi: f64,
    innovation: f64,
    /// Samples generated so far; the next one has this index.
    generated: u64,
    ring: Vec<f64>,
}

impl Profile {
    /// `capacity`: how many consecutive samples must stay addressable.
    pub fn new(seed: u64, sigma: f64, phi: f64, capacity: usize) -> Self {
        let mut normal = PolarNormal::from_seed(seed);
        let len = capacity.max(4).next_power_of_two();
        let mut ring = vec![0.0; len];
        ring[0] = sigma * normal.sample();
        Profile {
            normal,
            phi,
            innovation: sigma * (1.0 - phi * phi).sqrt(),
            generated: 1,
            ring,
        }
    }

    #[inline]
    fn mask(&self) -> u64 {
        self.ring.len() as u64 - 1
    }

    /// Generates samples up to and including `index`.
    #[inline]
    pub fn ensure(&mut self, index: u64) {
        let mask = self.mask();
        while self.generated <= index {
            let prev = self.ring[((self.generated - 1) & mask) as usize];
            let z = self.phi * prev + self.innovation * self.normal.sample();
            self.ring[(self.generated & mask) as usize] = z;
            self.generated += 1;
        }
    }

    /// Sample `i`, already generated and still in the window.
    #[inline(always)]
    pub fn sample(&self, i: u64) -> f64 {
        debug_assert!(i < self.generated && i + self.ring.len() as u64 >= self.generated);
        self.ring[(i & self.mask()) as usize]
    }

    /// Value and slope (per sample) at fractional sample position `p >= 0`, linear between
    /// samples. Samples older than the ring's window must not be asked for (debug-checked).
    #[inline]
    pub fn at(&mut self, p: f64) -> (f64, f64) {
        debug_assert!(p >= 0.0, "road position {p}");
        // Truncation is floor for p >= 0, and a single instruction (floor is a libm call on
        // baseline x86-64).
        let i = p as u64;
        let frac = p - i as f64;
        self.ensure(i + 1);
        debug_assert!(
            i + self.ring.len() as u64 >= self.generated,
            "road sample {i} evicted"
        );
        let mask = self.mask();
        let z0 = self.ring[(i & mask) as usize];
        let z1 = self.ring[((i + 1) & mask) as usize];
        let dz = z1 - z0;
        (z0 + frac * dz, dz)
    }

    /// Structural sanity after deserialization of untrusted bytes.
    pub fn is_consistent(&self) -> bool {
        self.ring.len().is_power_of_two()
            && self.generated >= 1
            && self.phi.is_finite()
            && self.innovation.is_finite()
            && self.ring.iter().all(|z| z.is_finite())
    }
}

/// The built-in road: one profile along the track, read under the front wheel and, delayed by
/// the wheelbase, under the rear one (or a second profile for `independent`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InternalRoad {
    front: Profile,
    rear: Option<Profile>,
    track: RearTrack,
    /// Sample position of the front wheel at the start time.
    p0: f64,
    /// Samples travelled per second: `u/ds`.
    rate: f64,
    /// Wheelbase in samples: `(a+b)/ds`.
    delay: f64,
    t_start: f64,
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

    /// Integrals of the road over the step `[t0, t1]`, exact for the piecewise-linear
    /// profiles: between consecutive knots of either wheel both roads are linear, and Simpson's
    /// rule on each such piece is exact for the (at most cubic) integrands. `z0` are the
    /// heights at `t0`.
    #[inline]
    pub fn integrals(&mut self, t0: f64, t1: f64, z0: [f64; 2], z1: [f64; 2]) -> RoadIntegrals {
        let h = t1 - t0;
        let mut out = RoadIntegrals::default();
        if self.rate * h < 1e-9 {
            // Standing still (or a vanishing step): the road does not change over it.
            out.add_constant(z0, h);
            return out;
        }
        let pf0 = self.p0 + self.rate * (t0 - self.t_start);
        let pf1 = self.p0 + self.rate * (t1 - self.t_start);
        let inv_rate = 1.0 / self.rate;
        let (mut pa, mut za) = (pf0, z0);
        // The rear wheel's knots sit at front positions k + shift.
        let shift = match self.track {
            RearTrack::Delayed => self.delay - (self.delay as u64) as f64,
            _ => 0.0,
        };
        if shift == 0.0 {
            // Both wheels' knots at whole front positions: read the samples directly.
            let delay = self.delay as u64;
            self.front.ensure(pf1 as u64 + 1);
            if let Some(r) = self.rear.as_mut() {
                r.ensure(pf1 as u64 + 1);
            }
            let mut j = pa as u64 + 1;
            while (j as f64) < pf1 {
                let zf = self.front.sample(j);
                let zb = match self.track {
                    RearTrack::Delayed => self.front.sample(j - delay),
                    RearTrack::Same => zf,
                    RearTrack::Independent => self.rear.as_ref().map_or(zf, |r| r.sample(j)),
                };
                let pb = j as f64;
                out.add_piece((pa - pf0) * inv_rate, (pb - pf0) * inv_rate, za, [zf, zb]);
                (pa, za) = (pb, [zf, zb]);
                j += 1;
            }
        } else {
            loop {
                let next_front = (pa as u64 + 1) as f64;
                let mut next_rear = ((pa - shift) as u64 + 1) as f64 + shift;
                // On a rear knot, rounding can give back `pa` itself: the knot after it is due.
                if next_rear <= pa {
                    next_rear += 1.0;
                }
                let pb = next_front.min(next_rear);
                if pb >= pf1 {
                    break;
                }
                let zb = self.heights_at(pb);
                out.add_piece((pa - pf0) * inv_rate, (pb - pf0) * inv_rate, za, zb);
                (pa, za) = (pb, zb);
            }
        }
        out.add_piece((pa - pf0) * inv_rate, h, za, z1);
        out
    }

    /// Road heights under both wheels at front sample position `p`.
    #[inline]
    fn heights_at(&mut self, p: f64) -> [f64; 2] {
        let zf = self.front.at(p).0;
        let zb = match self.track {
            RearTrack::Delayed => self.front.at(p - self.delay).0,
            RearTrack::Same => zf,
            RearTrack::Independent => self.rear.as_mut().map_or(zf, |r| r.at(p).0),
        };
        [zf, zb]
    }

    /// Whether a restored road is the one its parameters give (`fresh`), read up to time `t`:
    /// the same geometry and profiles, with the samples generated so far where a run to `t`
    /// leaves them. So a corrupted position cannot make the next step generate without end
    /// or read samples outside the window.
    pub fn is_consistent_with(&self, fresh: &InternalRoad, t: f64) -> bool {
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
        let ok = |p: &Profile, f: &Profile| {
            p.phi == f.phi
                && p.innovation == f.innovation
                && p.ring.len() == f.ring.len()
                && (p.generated as f64) <= pf + 3.0
                && p.generated as f64 + p.ring.len() as f64 >= pf - self.delay + 1.0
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

/// Road displacement [m] and velocity [m/s] under the front (0) and rear (1) wheels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RoadSample {
    pub zr: [f64; 2],
    pub zrd: [f64; 2],
}

/// The road given through the inputs: the value set at `t_anchor`, ramped with `slope`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ExternalRoad {
    pub value: [f64; 2],
    pub slope: [f64; 2],
    pub t_anchor: f64,
}

impl ExternalRoad {
    #[inline]
    pub fn at(&self, t: f64) -> RoadSample {
        let dt = t - self.t_anchor;
        RoadSample {
            zr: [
                self.value[0] + self.slope[0] * dt,
                self.value[1] + self.slope[1] * dt,
            ],
            zrd: self.slope,
        }
    }
}

/// Where the wheels' road comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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

    /// What an internal step over `[t0, t1]` needs of the road, given the exact road `r0`
    /// at `t0` (which the first stage, the outputs and the events use).
    #[inline]
    pub fn step(&mut self, t0: f64, t1: f64, r0: &RoadSample, slopes: bool) -> StepRoad {
        let h = t1 - t0;
        let end = self.at(t1);
        let integrals = match self {
            Road::Internal(road) => road.integrals(t0, t1, r0.zr, end.zr),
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

/// Integrals over one step of length `h` (`tau` = time since the step's start) of the road
/// heights `z_w` under the front (0) and rear (1) wheel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RoadIntegrals {
    /// `int tau^k z_w dtau` for k = 0, 1, 2.
    pub i: [[f64; 3]; 2],
    /// `int z_0^2`, `int z_1^2`, `int z_0 z_1`.
    pub q: [f64; 3],
}

impl RoadIntegrals {
    /// Simpson's rule over `[ta, tb]` for both roads linear from `za` to `zb`.
    #[inline(always)]
    fn add_piece(&mut self, ta: f64, tb: f64, za: [f64; 2], zb: [f64; 2]) {
        let w = (tb - ta) / 6.0;
        let tm = 0.5 * (ta + tb);
        let zm = [0.5 * (za[0] + zb[0]), 0.5 * (za[1] + zb[1])];
        for (tau, z, k) in [(ta, za, w), (tm, zm, 4.0 * w), (tb, zb, w)] {
            for v in 0..2 {
                let zw = z[v] * k;
                self.i[v][0] += zw;
                self.i[v][1] += zw * tau;
                self.i[v][2] += zw * tau * tau;
            }
            self.q[0] += z[0] * z[0] * k;
            self.q[1] += z[1] * z[1] * k;
            self.q[2] += z[0] * z[1] * k;
        }
    }

    fn add_constant(&mut self, z: [f64; 2], h: f64) {
        self.add_piece(0.0, h, z, z);
    }

    /// For a road linear over the step from `z0` to `z1`.
    pub fn linear(z0: [f64; 2], z1: [f64; 2], h: f64) -> RoadIntegrals {
        let mut out = RoadIntegrals::default();
        out.add_piece(0.0, h, z0, z1);
        out
    }

    /// `M_k = int (h - tau)^k z_w dtau`, k = 0, 1, 2.
    #[inline(always)]
    pub fn moments(&self, w: usize, h: f64) -> [f64; 3] {
        let [i0, i1, i2] = self.i[w];
        [i0, h * i0 - i1, h * h * i0 - 2.0 * h * i1 + i2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_matches_the_reference_sequence() {
        // splitmix64 from 0 (Vigna's reference values).
        let mut x = 0u64;
        assert_eq!(splitmix64(&mut x), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut x), 0x6e78_9e6a_a1b9_65f4);
        let mut r = Xoshiro256Plus { s: [1, 2, 3, 4] };
        // xoshiro256+ from state {1,2,3,4}: first outputs 5, 211106232532999, ...
        assert_eq!(r.next_u64(), 5);
        assert_eq!(r.next_u64(), 211_106_232_532_999);
    }

    #[test]
    fn normals_have_unit_variance() {
        let mut n = PolarNormal::from_seed(7);
        let k = 200_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..k {
            let x = n.sample();
            s1 += x;
            s2 += x * x;
        }
        let mean = s1 / k as f64;
        let var = s2 / k as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.01, "{var}");
    }

    #[test]
    fn profile_is_stationary_with_the_iso_variance() {
        // sigma^2 = pi*n0^2*Gd/(2*n00); the sample variance over a long track agrees.
        let (gd, n00, ds): (f64, f64, f64) = (64e-6, 0.011, 0.1);
        let sigma = (std::f64::consts::PI * N0 * N0 * gd / (2.0 * n00)).sqrt();
        let phi = (-2.0 * std::f64::consts::PI * n00 * ds).exp();
        let mut var = 0.0;
        let seeds = 50;
        let n = 100_000u64;
        for seed in 0..seeds {
            let mut prof = Profile::new(seed, sigma, phi, 16);
            let mut s2 = 0.0;
            for i in 0..n {
                let (z, _) = prof.at(i as f64);
                s2 += z * z;
            }
            var += s2 / n as f64 / seeds as f64;
        }
        // Correlation length 1/(2 pi n00) = 14.5 m = 145 samples: ~17 000 independent samples,
        // so the variance is known to ~1 %.
        assert!(
            (var / (sigma * sigma) - 1.0).abs() < 0.04,
            "{} vs {}",
            var,
            sigma * sigma
        );
    }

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

    /// The step integrals against brute-force quadrature of the road itself, for a wheelbase
    /// that is a whole number of samples and for ones that are not (the rear's knots then
    /// fall between the front's).
    #[test]
    fn step_integrals_are_exact_for_any_wheelbase() {
        for (a, track) in [
            (1.8, RearTrack::Delayed),
            (1.71, RearTrack::Delayed),
            (1.7137, RearTrack::Delayed),
            (1.8, RearTrack::Independent),
        ] {
            let p = Params {
                a,
                rear_track: track,
                ..Params::default()
            };
            let mut road = InternalRoad::new(&p, 0.0, p.dt);
            let mut brute = InternalRoad::new(&p, 0.0, p.dt);
            let mut t = 0.0;
            for k in 0..400 {
                let h = if k % 7 == 3 { 0.0013 } else { p.dt };
                let (z0, z1) = (road.at(t).zr, road.at(t + h).zr);
                let got = road.integrals(t, t + h, z0, z1);
                let n = 20_000;
                let mut want = RoadIntegrals::default();
                for j in 0..n {
                    let (ta, tb) = (h * j as f64 / n as f64, h * (j + 1) as f64 / n as f64);
                    let (za, zb) = (brute.at(t + ta).zr, brute.at(t + tb).zr);
                    want.add_piece(ta, tb, za, zb);
                }
                for w in 0..2 {
                    for m in 0..3 {
                        let scale = want.i[w][0].abs().max(1e-6) * h.powi(m as i32);
                        assert!(
                            (got.i[w][m] - want.i[w][m]).abs() < 1e-6 * scale,
                            "a {a}, step {k}, wheel {w}, moment {m}"
                        );
                    }
                }
                for q in 0..3 {
                    assert!(
                        (got.q[q] - want.q[q]).abs() < 1e-6 * want.q[q].abs().max(1e-12),
                        "a {a}, step {k}, q{q}"
                    );
                }
                t += h;
            }
        }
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

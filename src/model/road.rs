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

use super::road_cache::{self, BLOCK, Key, Sequence};
use super::types::{Params, RearTrack, RoadClass, RoadSource};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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

    /// `n` normals, the same as `n` calls of [`sample`](Self::sample) give, a pair per
    /// accepted point without the round trip through `spare`.
    #[inline(always)]
    pub fn fill(&mut self, n: usize, mut put: impl FnMut(f64)) {
        let mut left = n;
        if left > 0
            && let Some(s) = self.spare.take()
        {
            put(s);
            left -= 1;
        }
        // In batches: first the accepted points, found without a branch per candidate (the
        // polar method rejects one in five, at random, which a branch predictor cannot learn),
        // then their logarithms and square roots, independent of one another. The same
        // candidates are drawn and the same operations done as one pair at a time.
        const BATCH: usize = 64;
        let (mut us, mut vs, mut qs) = ([0.0; BATCH + 1], [0.0; BATCH + 1], [0.0; BATCH + 1]);
        while left >= 2 {
            let want = (left / 2).min(BATCH);
            let mut got = 0;
            while got < want {
                let u = 2.0 * self.rng.uniform() - 1.0;
                let v = 2.0 * self.rng.uniform() - 1.0;
                let q = u * u + v * v;
                us[got] = u;
                vs[got] = v;
                qs[got] = q;
                got += usize::from(q < 1.0 && q != 0.0);
            }
            for k in 0..want {
                let f = (-2.0 * qs[k].ln() / qs[k]).sqrt();
                put(us[k] * f);
                put(vs[k] * f);
            }
            left -= 2 * want;
        }
        if left == 1 {
            put(self.sample());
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

/// One road profile: the OU sequence, generated in blocks of [`BLOCK`] samples into a ring
/// buffer that holds the window the wheels can still reach (the wheelbase, one step and one
/// block), or read from a sequence shared through [`road_cache`] while that reaches.
///
/// Both ways give the same samples, and the same serialized form: a shared profile serializes
/// as the ring its own generation would have left.
#[derive(Clone, Debug)]
pub struct Profile {
    /// The generator's state after sample `generated - 1`.
    normal: PolarNormal,
    seed: u64,
    sigma: f64,
    phi: f64,
    innovation: f64,
    /// Samples generated so far (a whole number of blocks); the next one has this index.
    generated: u64,
    ring: Vec<f64>,
    /// When set, samples are read from here and `ring` and `normal` are stale.
    shared: Option<Arc<Sequence>>,
}

/// A profile's samples as the hot loops read them: `z[i & mask]`.
#[derive(Clone, Copy)]
struct Window<'a> {
    z: &'a [f64],
    mask: u64,
}

impl Window<'_> {
    #[inline(always)]
    fn get(&self, i: u64) -> f64 {
        self.z[(i & self.mask) as usize]
    }
}

/// The serialized form of a [`Profile`] (its fields in order, the ring as generation leaves it).
#[derive(Serialize, Deserialize)]
struct ProfileState<'a> {
    normal: PolarNormal,
    seed: u64,
    sigma: f64,
    phi: f64,
    innovation: f64,
    generated: u64,
    ring: std::borrow::Cow<'a, [f64]>,
}

impl Serialize for Profile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let (ring, normal) = self.as_generated();
        ProfileState {
            normal,
            seed: self.seed,
            sigma: self.sigma,
            phi: self.phi,
            innovation: self.innovation,
            generated: self.generated,
            ring,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Profile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let st = ProfileState::deserialize(d)?;
        Ok(Profile {
            normal: st.normal,
            seed: st.seed,
            sigma: st.sigma,
            phi: st.phi,
            innovation: st.innovation,
            generated: st.generated,
            ring: st.ring.into_owned(),
            shared: None,
        })
    }
}

impl PartialEq for Profile {
    /// Equal when they would serialize alike: whether samples are shared does not matter.
    fn eq(&self, other: &Self) -> bool {
        self.seed == other.seed
            && self.sigma.to_bits() == other.sigma.to_bits()
            && self.phi.to_bits() == other.phi.to_bits()
            && self.innovation.to_bits() == other.innovation.to_bits()
            && self.generated == other.generated
            && self.as_generated() == other.as_generated()
    }
}

/// Generates the samples `first..first + BLOCK` after `prev` (sample `first - 1`; none for the
/// first block), handing each to `put`.
#[inline(always)]
fn generate_block(
    normal: &mut PolarNormal,
    prev: Option<f64>,
    [sigma, phi, innovation]: [f64; 3],
    mut put: impl FnMut(u64, f64),
) {
    let mut k = 0;
    let mut z = prev.unwrap_or(0.0);
    let first = prev.is_none();
    normal.fill(BLOCK as usize, |xi| {
        z = if first && k == 0 {
            sigma * xi
        } else {
            phi * z + innovation * xi
        };
        put(k, z);
        k += 1;
    });
}

/// The end of the block that holds sample `i`.
#[inline(always)]
fn block_end(i: u64) -> u64 {
    (i / BLOCK + 1) * BLOCK
}

impl Profile {
    /// `capacity`: how many consecutive samples must stay addressable.
    pub fn new(seed: u64, sigma: f64, phi: f64, capacity: usize) -> Self {
        let len = (capacity.max(4) + BLOCK as usize).next_power_of_two();
        Profile {
            normal: PolarNormal::from_seed(seed),
            seed,
            sigma,
            phi,
            innovation: sigma * (1.0 - phi * phi).sqrt(),
            generated: 0,
            ring: vec![0.0; len],
            shared: None,
        }
    }

    fn key(&self) -> Key {
        Key {
            seed: self.seed,
            sigma: self.sigma.to_bits(),
            phi: self.phi.to_bits(),
        }
    }

    #[inline(always)]
    fn coefficients(&self) -> [f64; 3] {
        [self.sigma, self.phi, self.innovation]
    }

    #[inline(always)]
    fn window(&self) -> Window<'_> {
        match &self.shared {
            Some(seq) => Window {
                z: &seq.z,
                mask: u64::MAX,
            },
            None => Window {
                z: &self.ring,
                mask: self.ring.len() as u64 - 1,
            },
        }
    }

    /// Reads the first `n` samples from the process's shared sequence of this profile,
    /// generating and sharing it first if no simulation has yet (see [`road_cache`]). Longer
    /// than [`road_cache::MAX_SAMPLES`]: the profile goes on generating its own.
    pub fn share(&mut self, n: u64) {
        let n = block_end(n.max(1) - 1);
        if n > road_cache::MAX_SAMPLES || n < self.generated {
            return;
        }
        if self.shared.as_ref().is_some_and(|s| s.z.len() as u64 >= n) {
            return;
        }
        let key = self.key();
        let seq = road_cache::get(&key, n).unwrap_or_else(|| {
            let (mut z, mut after) = match road_cache::prefix(&key) {
                Some(p) if (p.z.len() as u64) < n => (p.z.clone(), p.after.clone()),
                _ => (Vec::new(), Vec::new()),
            };
            z.reserve(n as usize - z.len());
            let mut normal = after
                .last()
                .cloned()
                .unwrap_or_else(|| PolarNormal::from_seed(self.seed));
            while (z.len() as u64) < n {
                let prev = z.last().copied();
                generate_block(&mut normal, prev, self.coefficients(), |_, v| z.push(v));
                after.push(normal.clone());
            }
            let seq = Arc::new(Sequence { z, after });
            road_cache::put(key, seq.clone());
            seq
        });
        self.shared = Some(seq);
    }

    /// The ring and generator state as this profile's own generation leaves them.
    fn as_generated(&self) -> (std::borrow::Cow<'_, [f64]>, PolarNormal) {
        match &self.shared {
            None => (std::borrow::Cow::Borrowed(&self.ring), self.normal.clone()),
            Some(seq) => {
                let mut ring = vec![0.0; self.ring.len()];
                let normal = self.unshare_into(seq, &mut ring);
                (std::borrow::Cow::Owned(ring), normal)
            }
        }
    }

    /// Writes into `ring` the window that generating `seq` up to `generated` leaves there, and
    /// returns the generator's state at that point.
    fn unshare_into(&self, seq: &Sequence, ring: &mut [f64]) -> PolarNormal {
        let g = self.generated;
        let mask = ring.len() as u64 - 1;
        for i in g.saturating_sub(ring.len() as u64)..g {
            ring[(i & mask) as usize] = seq.z[i as usize];
        }
        match g / BLOCK {
            0 => PolarNormal::from_seed(self.seed),
            b => seq.after[b as usize - 1].clone(),
        }
    }

    /// Makes samples up to and including `index` available.
    #[inline(always)]
    pub fn ensure(&mut self, index: u64) {
        // Called several times a step; a new block is due every 256 samples.
        if index >= self.generated {
            self.extend(index);
        }
    }

    #[inline(never)]
    fn extend(&mut self, index: u64) {
        let end = block_end(index);
        if let Some(seq) = &self.shared {
            if end <= seq.z.len() as u64 {
                self.generated = end;
                return;
            }
            // Past the shared sequence: generate from here on, from where it leaves off (in
            // place: fmi2DoStep does not allocate).
            if let Some(seq) = self.shared.take() {
                let mut ring = std::mem::take(&mut self.ring);
                self.normal = self.unshare_into(&seq, &mut ring);
                self.ring = ring;
            }
        }
        let mask = self.ring.len() as u64 - 1;
        while self.generated < end {
            let g = self.generated;
            let prev = (g > 0).then(|| self.ring[((g - 1) & mask) as usize]);
            let coefficients = self.coefficients();
            let ring = &mut self.ring;
            generate_block(&mut self.normal, prev, coefficients, |k, z| {
                ring[((g + k) & mask) as usize] = z;
            });
            self.generated += BLOCK;
        }
    }

    /// Sample `i`, already generated and still in the window.
    #[inline(always)]
    pub fn sample(&self, i: u64) -> f64 {
        debug_assert!(i < self.generated && i + self.ring.len() as u64 >= self.generated);
        self.window().get(i)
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
        let w = self.window();
        let z0 = w.get(i);
        let dz = w.get(i + 1) - z0;
        (z0 + frac * dz, dz)
    }

    /// Structural sanity after deserialization of untrusted bytes.
    pub fn is_consistent(&self) -> bool {
        self.ring.len().is_power_of_two()
            && self.ring.len() as u64 > BLOCK
            && self.generated.is_multiple_of(BLOCK)
            && self.sigma.is_finite()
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

    /// Reads the road up to time `t_end` from the process's shared sequences
    /// ([`Profile::share`]): a run on a road some earlier run has generated does not generate
    /// it again. Results are the same either way.
    pub fn share(&mut self, t_end: f64) {
        let n = self.p0 + self.rate * (t_end - self.t_start) + 3.0;
        if !(n.is_finite() && n > 0.0 && n <= road_cache::MAX_SAMPLES as f64) {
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

    /// Integrals of the road over the step `[t0, t1]`, exact for the piecewise-linear
    /// profiles: between consecutive knots of either wheel both roads are linear, and Simpson's
    /// rule on each such piece is exact for the (at most cubic) integrands. `z0` are the
    /// heights at `t0`.
    #[inline]
    pub fn integrals(
        &mut self,
        t0: f64,
        t1: f64,
        z0: [f64; 2],
        z1: [f64; 2],
        cross: bool,
    ) -> RoadIntegrals {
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
            // Both wheels' knots at whole front positions: the partial pieces at the ends by
            // Simpson, the whole pieces between by their knot sums (`KnotSums`).
            let delay = self.delay as u64;
            self.front.ensure(pf1 as u64 + 1);
            if let Some(r) = self.rear.as_mut() {
                r.ensure(pf1 as u64 + 1);
            }
            let first = pa as u64 + 1;
            // The last knot strictly before `pf1`.
            let mut last = pf1 as u64;
            if last as f64 >= pf1 {
                last = last.saturating_sub(1);
            }
            if last >= first {
                let front = self.front.window();
                let rear = match self.track {
                    RearTrack::Independent => self.rear.as_ref().map_or(front, Profile::window),
                    _ => front,
                };
                // The rear wheel reads `rear` `lag` samples behind the front.
                let lag = match self.track {
                    RearTrack::Delayed => delay,
                    _ => 0,
                };
                let heights = |j: u64| [front.get(j), rear.get(j - lag)];
                let (ja, jb) = (heights(first), heights(last));
                let (ta, tb) = (
                    (first as f64 - pf0) * inv_rate,
                    (last as f64 - pf0) * inv_rate,
                );
                out.add_piece(0.0, ta, za, ja);
                if last - first >= FEW_PIECES {
                    let sums = if cross {
                        KnotSums::of::<true>(first, last, front, rear, lag)
                    } else {
                        KnotSums::of::<false>(first, last, front, rear, lag)
                    };
                    sums.add_to(&mut out, inv_rate, ta, tb, ja, jb);
                } else {
                    // A few pieces (the default road): Simpson on each is cheaper than the
                    // sums' set-up.
                    let (mut t, mut z) = (ta, ja);
                    for j in first + 1..=last {
                        let tj = (j as f64 - pf0) * inv_rate;
                        let zj = heights(j);
                        out.add_piece(t, tj, z, zj);
                        (t, z) = (tj, zj);
                    }
                }
                (pa, za) = (last as f64, jb);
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
        if !cross {
            out.q[2] = 0.0;
        }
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
                && p.seed == f.seed
                && p.sigma == f.sigma
                && p.ring.len() == f.ring.len()
                && (p.generated as f64) <= pf + 3.0 + BLOCK as f64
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

/// Sums over the knots `first..=last` of both wheels' piecewise-linear roads, from which the
/// whole pieces between them integrate in closed form: every interior knot carries a full hat
/// function, the two end knots half of one. Some fifteen multiply-adds per knot where Simpson
/// on each piece takes some sixty; the kernel road (2.5 mm) has forty knots per 10 ms step.
struct KnotSums {
    /// Per wheel: `sum z_m`, `sum m z_m`, `sum m^2 z_m` (`m` counts from `first`).
    s: [[f64; 3]; 2],
    /// `sum z0_m^2`, `sum z1_m^2`, `sum z0_m z1_m`.
    p: [f64; 3],
    /// Neighbour products: `2 sum z0_m z0_m+1`, `2 sum z1_m z1_m+1`,
    /// `sum (z0_m z1_m+1 + z0_m+1 z1_m)`.
    x: [f64; 3],
}

/// Two lanes, added and multiplied lane by lane: what LLVM keeps in one SSE2 register.
#[derive(Clone, Copy)]
#[repr(C, align(16))]
struct F2([f64; 2]);

impl std::ops::Add for F2 {
    type Output = F2;
    #[inline(always)]
    fn add(self, o: F2) -> F2 {
        F2([self.0[0] + o.0[0], self.0[1] + o.0[1]])
    }
}

impl std::ops::Mul for F2 {
    type Output = F2;
    #[inline(always)]
    fn mul(self, o: F2) -> F2 {
        F2([self.0[0] * o.0[0], self.0[1] * o.0[1]])
    }
}

impl F2 {
    #[inline(always)]
    fn sum(self) -> f64 {
        self.0[0] + self.0[1]
    }
}

/// Below this many whole pieces in a step, Simpson on each piece.
const FEW_PIECES: u64 = 6;

impl Window<'_> {
    /// Calls `f(run, m)` for the contiguous runs of the ring that hold samples `j..j + n`, `m`
    /// counting the samples before each run.
    #[inline(always)]
    fn runs(&self, mut j: u64, n: usize, mut f: impl FnMut(&[f64], usize)) {
        let mut done = 0;
        while done < n {
            let i = (j & self.mask) as usize;
            let run = (n - done).min(self.z.len() - i);
            f(&self.z[i..i + run], done);
            done += run;
            j += run as u64;
        }
    }
}

/// One wheel's knot sums, lane-wise (lane 1 takes every other knot): `sum z`, `sum m z`,
/// `sum m^2 z`, `sum z^2`, `sum z_m z_m+1`.
#[derive(Clone, Copy)]
struct WheelSums([F2; 5]);

impl WheelSums {
    /// Over knots `j..j + n` of `w` (`m` from 0).
    #[inline(always)]
    fn of(w: Window, j: u64, n: usize) -> Self {
        // Every knot goes to the lane of its parity, in order, however the ring splits the
        // knots into runs: the sums are the same bit for bit from a ring or a shared sequence.
        let zero = F2([0.0; 2]);
        let mut acc = [zero; 5];
        let mut last: Option<f64> = None;
        w.runs(
            j,
            n,
            #[inline(always)]
            |z, m0| {
                let one = |acc: &mut [F2; 5], k: usize| {
                    let (a, m, lane) = (z[k], (m0 + k) as f64, (m0 + k) % 2);
                    acc[0].0[lane] += a;
                    acc[1].0[lane] += m * a;
                    acc[2].0[lane] += m * m * a;
                    acc[3].0[lane] += a * a;
                    if k + 1 < z.len() {
                        acc[4].0[lane] += a * z[k + 1];
                    }
                };
                if let (Some(prev), Some(&first)) = (last, z.first()) {
                    // The neighbours across the end of the ring.
                    acc[4].0[(m0 - 1) % 2] += prev * first;
                }
                let mut k = 0;
                if m0 % 2 == 1 && !z.is_empty() {
                    one(&mut acc, 0);
                    k = 1;
                }
                let [mut s0, mut s1, mut s2, mut p, mut x] = acc;
                let mut m = F2([(m0 + k) as f64, (m0 + k) as f64 + 1.0]);
                while k + 2 < z.len() {
                    let a = F2([z[k], z[k + 1]]);
                    let an = F2([z[k + 1], z[k + 2]]);
                    let m2 = m * m;
                    s0 = s0 + a;
                    s1 = s1 + m * a;
                    s2 = s2 + m2 * a;
                    p = p + a * a;
                    x = x + a * an;
                    m = m + F2([2.0, 2.0]);
                    k += 2;
                }
                acc = [s0, s1, s2, p, x];
                for k in k..z.len() {
                    one(&mut acc, k);
                }
                last = z.last().copied();
            },
        );
        WheelSums(acc)
    }
}

/// `sum f_m r_m` and `sum (f_m r_m+1 + f_m+1 r_m)` over knots `jf..jf + n` of `f` and
/// `jr..jr + n` of `r` (scalar: only S1 needs them).
#[inline(always)]
fn cross_sums(f: Window, jf: u64, r: Window, jr: u64, n: usize) -> (f64, f64) {
    let (mut p, mut x) = (0.0, 0.0);
    let (mut a, mut b) = (f.get(jf), r.get(jr));
    for k in 0..n as u64 {
        p += a * b;
        if k + 1 < n as u64 {
            let (an, bn) = (f.get(jf + k + 1), r.get(jr + k + 1));
            x += a * bn + an * b;
            (a, b) = (an, bn);
        }
    }
    (p, x)
}

impl KnotSums {
    /// The sums over knots `first..=last` of `front`, and of `rear` `lag` samples behind.
    /// Without `CROSS` the products of the two wheels' heights are left at zero.
    #[inline]
    fn of<const CROSS: bool>(first: u64, last: u64, front: Window, rear: Window, lag: u64) -> Self {
        let n = (last - first + 1) as usize;
        let f = WheelSums::of(front, first, n).0.map(F2::sum);
        let r = WheelSums::of(rear, first - lag, n).0.map(F2::sum);
        let (p2, x2) = if CROSS {
            cross_sums(front, first, rear, first - lag, n)
        } else {
            (0.0, 0.0)
        };
        KnotSums {
            s: [[f[0], f[1], f[2]], [r[0], r[1], r[2]]],
            p: [f[3], r[3], p2],
            x: [2.0 * f[4], 2.0 * r[4], x2],
        }
    }

    /// Adds the integrals over `[ta, tb]` (the first and last knot's times; knots `d` apart in
    /// time, heights `za`, `zb` there) to `out`.
    #[inline(always)]
    fn add_to(
        &self,
        out: &mut RoadIntegrals,
        d: f64,
        ta: f64,
        tb: f64,
        za: [f64; 2],
        zb: [f64; 2],
    ) {
        let d2 = d * d;
        for v in 0..2 {
            let [s0, s1, s2] = self.s[v];
            let (a, b) = (za[v], zb[v]);
            out.i[v][0] += d * (s0 - 0.5 * (a + b));
            out.i[v][1] +=
                d * (ta * s0 + d * s1) - 0.5 * d * (ta * a + tb * b) + d2 / 6.0 * (a - b);
            out.i[v][2] += d * (ta * ta * s0 + 2.0 * ta * d * s1 + d2 * s2 + d2 / 6.0 * s0)
                - d * ((0.5 * ta * ta - ta * d / 3.0 + d2 / 12.0) * a
                    + (0.5 * tb * tb + tb * d / 3.0 + d2 / 12.0) * b);
        }
        let ends = [
            za[0] * za[0] + zb[0] * zb[0],
            za[1] * za[1] + zb[1] * zb[1],
            za[0] * za[1] + zb[0] * zb[1],
        ];
        for k in 0..3 {
            out.q[k] += d / 6.0 * (4.0 * self.p[k] - 2.0 * ends[k] + self.x[k]);
        }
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
                let got = road.integrals(t, t + h, z0, z1, true);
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
    fn knot_sums_agree_with_simpson_on_every_piece() {
        // Many knots per step (the kernel's 2.5 mm road), steps that start and end anywhere:
        // the closed-form sums must give what Simpson on each piece gives, to rounding.
        for track in [RearTrack::Delayed, RearTrack::Same, RearTrack::Independent] {
            let p = Params {
                road_ds: 0.0025,
                rear_track: track,
                ..Params::default()
            };
            let mut road = InternalRoad::new(&p, 0.0, 0.05);
            let mut t = 0.0;
            for k in 0..300 {
                let h = [0.01, 0.0137, 0.00031, 0.05, 0.0025, 0.0013][k % 6];
                let (z0, z1) = (road.at(t).zr, road.at(t + h).zr);
                let got = road.integrals(t, t + h, z0, z1, true);
                let mut again = road.clone();
                let without = again.integrals(t, t + h, z0, z1, false);
                assert_eq!((without.i, &without.q[..2]), (got.i, &got.q[..2]));
                assert_eq!(without.q[2], 0.0);
                let pf0 = road.p0 + road.rate * t;
                let pf1 = road.p0 + road.rate * (t + h);
                let mut want = RoadIntegrals::default();
                let (mut ta, mut za) = (0.0, z0);
                let mut j = pf0 as u64 + 1;
                while (j as f64) < pf1 {
                    let tb = (j as f64 - pf0) / road.rate;
                    let zb = road.heights_at(j as f64);
                    want.add_piece(ta, tb, za, zb);
                    (ta, za) = (tb, zb);
                    j += 1;
                }
                want.add_piece(ta, h, za, z1);
                // Relative to the size of the integrand (heights up to some 4 sigma), not of
                // the integral, which can cancel to nearly nothing; the knots' times carry the
                // rounding of the wheel's position (~1e-11 samples at 1e5 samples).
                let zmax = 4.0 * road.front.sigma;
                for w in 0..2 {
                    for m in 0..3 {
                        let scale = zmax * h.powi(m as i32 + 1);
                        assert!(
                            (got.i[w][m] - want.i[w][m]).abs() < 1e-10 * scale,
                            "{track:?}, step {k}, wheel {w}, moment {m}: {} vs {}",
                            got.i[w][m],
                            want.i[w][m]
                        );
                    }
                }
                for q in 0..3 {
                    let scale = zmax * zmax * h;
                    assert!(
                        (got.q[q] - want.q[q]).abs() < 1e-10 * scale,
                        "{track:?}, step {k}, q{q}: {} vs {}",
                        got.q[q],
                        want.q[q]
                    );
                }
                t += h;
            }
        }
    }

    /// The profile sample by sample as its definition gives it, independent of blocks, rings
    /// and caches.
    fn reference_profile(seed: u64, sigma: f64, phi: f64, n: usize) -> Vec<f64> {
        let mut normal = PolarNormal::from_seed(seed);
        let innovation = sigma * (1.0 - phi * phi).sqrt();
        let mut z = vec![sigma * normal.sample()];
        while z.len() < n {
            let prev = z[z.len() - 1];
            z.push(phi * prev + innovation * normal.sample());
        }
        z
    }

    #[test]
    fn shared_profiles_read_and_serialize_as_generated_ones() {
        // A seed no other test uses, so this test fills the cache itself.
        let (seed, sigma, phi) = (0x5eed_cafe, 0.004, 0.9993);
        let n = 5 * BLOCK as usize + 17;
        let want = reference_profile(seed, sigma, phi, n + 3 * BLOCK as usize);
        let mut own = Profile::new(seed, sigma, phi, 1500);
        let mut first = Profile::new(seed, sigma, phi, 1500);
        first.share(n as u64);
        assert!(first.shared.is_some());
        // The second profile finds the sequence the first one left in the cache.
        let mut second = Profile::new(seed, sigma, phi, 1500);
        second.share(n as u64);
        assert!(Arc::ptr_eq(
            first.shared.as_ref().unwrap(),
            second.shared.as_ref().unwrap()
        ));
        // Read past the shared length: the second profile goes on generating its own.
        for i in (0..want.len() - 2).step_by(7) {
            let p = i as f64 + 0.25;
            let (a, b, c) = (own.at(p), second.at(p), first.at(p));
            let exact = want[i] + 0.25 * (want[i + 1] - want[i]);
            assert_eq!(a.0.to_bits(), exact.to_bits(), "sample {i}");
            assert_eq!(b.0.to_bits(), exact.to_bits(), "sample {i}");
            assert_eq!(c.0.to_bits(), exact.to_bits(), "sample {i}");
            assert_eq!(own, second, "sample {i}");
            if i % 700 == 0 {
                let bytes = |p: &Profile| postcard::to_allocvec(p).unwrap();
                assert_eq!(bytes(&own), bytes(&first), "serialized at sample {i}");
            }
        }
        assert!(second.shared.is_none() && first.shared.is_none());
    }

    #[test]
    fn the_shared_cache_stays_within_its_bound() {
        let mut p = Profile::new(0x5eed_0001, 0.004, 0.9993, 16);
        p.share(road_cache::MAX_SAMPLES + 1);
        assert!(p.shared.is_none(), "too long to share");
        for k in 0..6 {
            let mut p = Profile::new(0x5eed_1000 + k, 0.004, 0.9993, 16);
            p.share(road_cache::MAX_SAMPLES / 4);
            assert!(p.shared.is_some());
            assert!(road_cache::held() <= road_cache::MAX_SAMPLES);
        }
    }

    #[test]
    fn knot_sums_do_not_depend_on_where_the_ring_wraps() {
        let z = reference_profile(7, 0.01, 0.999, 3000);
        let linear = Window {
            z: &z,
            mask: u64::MAX,
        };
        for (first, n) in [
            (1000, 40),
            (1010, 37),
            (1023, 2),
            (1020, 300),
            (2047, 1),
            (1990, 77),
        ] {
            // A ring of 1024 that holds samples first - 100 .. first + 924.
            let mut ring = vec![0.0; 1024];
            for i in first - 100..first + 924 {
                ring[i % 1024] = z[i];
            }
            let ring = Window {
                z: &ring,
                mask: 1023,
            };
            let bits = |w: WheelSums| w.0.map(|l| l.0.map(f64::to_bits));
            assert_eq!(
                bits(WheelSums::of(linear, first as u64, n)),
                bits(WheelSums::of(ring, first as u64, n)),
                "knots {first}..{}",
                first + n
            );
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

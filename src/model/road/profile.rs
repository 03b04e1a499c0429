//! One generated ISO 8608 profile: the Ornstein-Uhlenbeck sequence on the spatial grid, made
//! in blocks into a ring buffer, or read from the process's shared sequence.

use super::cache::{self, BLOCK, Key, Sequence};
use super::rng::PolarNormal;
use super::sums::{self, BlockSums};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// One road profile: the OU sequence, generated in blocks of [`BLOCK`] samples into a ring
/// buffer that holds the window the wheels can still reach (the wheelbase, one step and one
/// block), or read from a sequence shared through [`cache`] while that reaches.
///
/// Both ways give the same samples, and the same serialized form: a shared profile serializes
/// as the ring its own generation would have left.
#[derive(Clone, Debug)]
pub struct Profile {
    /// The generator's state after sample `generated - 1`.
    normal: PolarNormal,
    pub(super) seed: u64,
    pub(super) sigma: f64,
    pub(super) phi: f64,
    pub(super) innovation: f64,
    /// Samples generated so far (a whole number of blocks); the next one has this index.
    pub(super) generated: u64,
    pub(super) ring: Vec<f64>,
    /// The block prefix sums ([`sums`]) of the samples in the ring's window, kept as each
    /// block comes in (generated, or read from the shared sequence): small and read where the
    /// wheels are, so a fine road's steps find them in cache. Derived, so not serialized.
    ring_sums: Vec<BlockSums>,
    /// When set, samples are read from here and `ring` and `normal` are stale.
    pub(super) shared: Option<Arc<Sequence>>,
}

/// A profile's samples as the hot loops read them: `z[i & mask]`.
#[derive(Clone, Copy)]
pub(super) struct Window<'a> {
    pub(super) z: &'a [f64],
    pub(super) mask: u64,
    /// The block prefix sums of the samples in the ring's window, indexed as the ring.
    pub(super) s: &'a [BlockSums],
    pub(super) smask: u64,
}

impl Window<'_> {
    #[inline(always)]
    pub(super) fn get(&self, i: u64) -> f64 {
        self.z[(i & self.mask) as usize]
    }

    /// [`sums::over_run`] over samples `j..j + n` (`n >= 1`, within the ring's window).
    #[inline(always)]
    pub(super) fn run_sums(&self, j: u64, n: u64) -> [f64; 5] {
        sums::over_run(j, n, |t| self.get(t), |t| self.s[(t & self.smask) as usize])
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
        let ring = st.ring.into_owned();
        let mut ring_sums = vec![[0.0; 5]; ring.len()];
        sums::fill_all(&ring, &mut ring_sums);
        Ok(Profile {
            normal: st.normal,
            seed: st.seed,
            sigma: st.sigma,
            phi: st.phi,
            innovation: st.innovation,
            generated: st.generated,
            ring,
            ring_sums,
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

/// `floor(p)` as an index, for `p >= 0` (0 below): truncation is floor there, and through
/// `i64` two instructions (floor is a libm call and `f64 as u64` a branchy sequence on
/// baseline x86-64).
#[inline(always)]
pub(super) fn floor_index(p: f64) -> u64 {
    (p as i64).max(0) as u64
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
            ring_sums: vec![[0.0; 5]; len],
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
    pub(super) fn window(&self) -> Window<'_> {
        match &self.shared {
            Some(seq) => Window {
                z: &seq.z,
                mask: u64::MAX,
                s: &self.ring_sums,
                smask: self.ring_sums.len() as u64 - 1,
            },
            None => Window {
                z: &self.ring,
                mask: self.ring.len() as u64 - 1,
                s: &self.ring_sums,
                smask: self.ring_sums.len() as u64 - 1,
            },
        }
    }

    /// Reads the first `n` samples from the process's shared sequence of this profile,
    /// generating and sharing it first if no simulation has yet (see [`cache`]). Longer
    /// than [`cache::MAX_SAMPLES`]: the profile goes on generating its own.
    pub fn share(&mut self, n: u64) {
        let n = block_end(n.max(1) - 1);
        if n > cache::MAX_SAMPLES || n < self.generated {
            return;
        }
        if self.shared.as_ref().is_some_and(|s| s.z.len() as u64 >= n) {
            return;
        }
        let key = self.key();
        let seq = cache::get(&key, n).unwrap_or_else(|| {
            let (mut z, mut after) = match cache::prefix(&key) {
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
            cache::put(key, seq.clone());
            seq
        });
        self.shared = Some(seq);
    }

    /// How many samples the shared sequence holds (0 when not shared).
    pub fn shared_len(&self) -> u64 {
        self.shared.as_ref().map_or(0, |s| s.z.len() as u64)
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
                // The new blocks' prefix sums into the ring, from the shared samples.
                let mask = self.ring_sums.len() as u64 - 1;
                for b in (self.generated..end).step_by(BLOCK as usize) {
                    let at = (b & mask) as usize..((b & mask) + BLOCK) as usize;
                    sums::fill_all(
                        &seq.z[b as usize..(b + BLOCK) as usize],
                        &mut self.ring_sums[at],
                    );
                }
                self.generated = end;
                return;
            }
            // Past the shared sequence: generate from here on, from where it leaves off (in
            // place: fmi2DoStep does not allocate).
            if let Some(seq) = self.shared.take() {
                let mut ring = std::mem::take(&mut self.ring);
                self.normal = self.unshare_into(&seq, &mut ring);
                self.ring = ring;
                sums::fill_all(&self.ring, &mut self.ring_sums);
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
            // A block is contiguous in the ring: its length is a multiple of BLOCK.
            let at = (g & mask) as usize..((g & mask) + BLOCK) as usize;
            sums::fill_all(&self.ring[at.clone()], &mut self.ring_sums[at]);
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
        let i = floor_index(p);
        let frac = p - i as f64;
        self.ensure(i + 1);
        debug_assert!(
            self.shared.is_some() || i + self.ring.len() as u64 >= self.generated,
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
            && self.ring_sums.len() == self.ring.len()
            && self.ring.len() as u64 > BLOCK
            && self.generated.is_multiple_of(BLOCK)
            && self.sigma.is_finite()
            && self.phi.is_finite()
            && self.innovation.is_finite()
            && self.ring.iter().all(|z| z.is_finite())
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::N0;
    use super::*;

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

    /// The profile sample by sample as its definition gives it, independent of blocks, rings
    /// and caches.
    pub(in crate::model::road) fn reference_profile(
        seed: u64,
        sigma: f64,
        phi: f64,
        n: usize,
    ) -> Vec<f64> {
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
}

//! The road's random numbers: xoshiro256+ seeded by splitmix64, standard normals by
//! Marsaglia's polar method. The same generator as the C reference kernel (`hpis_ck.c`), so at
//! `ds = u*dt0` both see the same road.

use serde::{Deserialize, Serialize};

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
}

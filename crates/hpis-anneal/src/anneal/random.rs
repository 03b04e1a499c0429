//! [`ChainRng`]: the random stream of one chain.
//!
//! Each chain draws from its own ChaCha8 stream (`seed`, stream = chain
//! index), so a chain's numbers depend only on the seed and on how many
//! numbers that chain has drawn, never on other chains or on threads.
//! Uniforms and normals are built here from raw 64-bit words, so the
//! sequence does not change with the `rand` crate's distribution code.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

pub(crate) struct ChainRng(ChaCha8Rng);

impl ChainRng {
    pub(crate) fn new(seed: u64, stream: u64) -> ChainRng {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        key[8..24].copy_from_slice(b"hpis-anneal/sa-1");
        let mut rng = ChaCha8Rng::from_seed(key);
        rng.set_stream(stream);
        ChainRng(rng)
    }

    /// Uniform on `[0, 1)` with 53 random bits.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (Box-Muller; two uniforms per draw).
    pub(crate) fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<f64> = (0..5).map(|_| ChainRng::new(7, 0).uniform()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut s0 = ChainRng::new(7, 0);
        let mut s1 = ChainRng::new(7, 1);
        assert_ne!(s0.uniform(), s1.uniform());
    }

    #[test]
    fn normals_have_unit_variance() {
        let mut r = ChainRng::new(1, 3);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }
}

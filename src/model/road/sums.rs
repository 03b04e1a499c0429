//! Prefix sums of a profile within each short block of samples, from which the sums over any
//! run of `n` knots come in O(1 + n/SUB): what a step's road integrals need, whatever the
//! road's resolution (docs/MODEL.md §9.3). A profile's ring keeps them beside its samples,
//! filled once per sample as each block comes in.
//!
//! Blocked rather than global: a prefix over 10⁶ samples of `j² z_j` reaches ~10¹⁶ σ, and the
//! difference of two such values would keep few digits of a 40-knot sum. Within a block of
//! [`SUB`] samples, indexed from the block's start, the weights stay below 2¹², and moving a
//! run's moments from the block's index to the run's loses at most `(SUB/n)²` to cancellation.

/// Samples per block of prefix sums; the generation blocks (`cache::BLOCK`) are whole numbers
/// of them.
pub const SUB: u64 = 64;

/// Inclusive prefix sums at local index `u` of a block (sample `b0 + u`):
/// `[Σ z, Σ u z, Σ u² z, Σ z², Σ z_t z_(t+1)]`, the first four over `t = b0..=b0 + u`, the
/// last over the pairs of the block that end at or before `u`.
pub type BlockSums = [f64; 5];

/// Fills `out` with the prefix sums of the block `z` (same lengths, at most [`SUB`]).
#[inline]
pub fn fill_block(z: &[f64], out: &mut [BlockSums]) {
    let n = z.len().min(out.len());
    let (z, out) = (&z[..n], &mut out[..n]);
    let Some(&z0) = z.first() else {
        return;
    };
    // Index 0 by itself (its weights are 0 and it has no pair), then one pass with the weight
    // counted in f64 (exact: below 2^53) and the previous sample carried.
    let mut acc = [z0, 0.0, 0.0, z0 * z0, 0.0];
    out[0] = acc;
    let (mut w, mut prev) = (0.0, z0);
    for (&zu, o) in z[1..].iter().zip(&mut out[1..]) {
        w += 1.0;
        acc[0] += zu;
        acc[1] += w * zu;
        acc[2] += w * w * zu;
        acc[3] += zu * zu;
        acc[4] += prev * zu;
        prev = zu;
        *o = acc;
    }
}

/// Fills the prefix sums of every whole block of a ring (or a sequence) of samples whose start
/// is a block's.
pub fn fill_all(z: &[f64], out: &mut [BlockSums]) {
    let b = SUB as usize;
    for (zb, ob) in z.chunks_exact(b).zip(out.chunks_exact_mut(b)) {
        fill_block(zb, ob);
    }
}

/// Sums over samples `j..j + n` (`n >= 1`), `m = t - j` counting from 0:
/// `[Σ z, Σ m z, Σ m² z, Σ z², Σ z_m z_(m+1)]` (the last over the `n - 1` neighbour pairs).
/// `z(t)` and `s(t)` read sample `t` and its block sums.
#[inline(always)]
pub fn over_run(j: u64, n: u64, z: impl Fn(u64) -> f64, s: impl Fn(u64) -> BlockSums) -> [f64; 5] {
    let end = j + n - 1;
    let mut out = [0.0; 5];
    let mut a = j;
    loop {
        let b0 = a - a % SUB;
        let b = end.min(b0 + SUB - 1);
        let hi = s(b);
        let at_a = s(a);
        let lo = if a > b0 { s(a - 1) } else { [0.0; 5] };
        let (s0, s1, s2) = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
        // From the block's local index u to m = u + d: exact, both are integers below 2^53
        // (and signed: baseline x86-64 converts i64, not u64, in one instruction).
        let d = (b0 as i64 - j as i64) as f64;
        out[0] += s0;
        out[1] += s1 + d * s0;
        out[2] += s2 + 2.0 * d * s1 + d * d * s0;
        out[3] += hi[3] - lo[3];
        out[4] += hi[4] - at_a[4];
        if b == end {
            return out;
        }
        // The pair that straddles the block boundary.
        out[4] += z(b) * z(b + 1);
        a = b + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::super::cache::BLOCK;
    use super::super::profile::tests::reference_profile;
    use super::*;

    #[test]
    fn run_sums_agree_with_direct_summation() {
        let z = reference_profile(11, 0.01, 0.999, 6 * BLOCK as usize);
        let mut s = vec![[0.0; 5]; z.len()];
        fill_all(&z, &mut s);
        for (j, n) in [
            (0, 1),
            (31, 1),
            (30, 7),
            (25, 9),
            (3, 1),
            (255, 1),
            (255, 2),
            (100, 40),
            (230, 60),
            (256, 256),
            (17, 1000),
            (511, 900),
        ] {
            let got = over_run(j, n, |t| z[t as usize], |t| s[t as usize]);
            let mut want = [0.0; 5];
            let run = &z[j as usize..(j + n) as usize];
            for (m, &v) in run.iter().enumerate() {
                let m = m as f64;
                want[0] += v;
                want[1] += m * v;
                want[2] += m * m * v;
                want[3] += v * v;
            }
            want[4] = run.windows(2).map(|w| w[0] * w[1]).sum();
            // Against the run's scale (|z| ~ 4 sigma) with the block's offsets, not the sum's,
            // which can cancel.
            let zmax = 0.04;
            let (nf, w) = (n as f64, (n + SUB) as f64);
            let scales = [
                zmax * w,
                zmax * nf * w,
                zmax * nf * w * w,
                zmax * zmax * w,
                zmax * zmax * w,
            ];
            for k in 0..5 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-15 * scales[k],
                    "run {j}+{n}, sum {k}: {} vs {}",
                    got[k],
                    want[k]
                );
            }
        }
    }
}

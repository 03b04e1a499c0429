//! Integrals of the road over one step, exact for the piecewise-linear internal road: Simpson
//! on each piece between knots, or closed-form sums over the knots when a step spans many.

use super::internal::InternalRoad;
use super::profile::{Profile, Window, floor_index};
use crate::model::types::RearTrack;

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

impl InternalRoad {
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
            self.front.ensure(floor_index(pf1) + 1);
            if let Some(r) = self.rear.as_mut() {
                r.ensure(floor_index(pf1) + 1);
            }
            let first = floor_index(pa) + 1;
            // The last knot strictly before `pf1`.
            let mut last = floor_index(pf1);
            if last as i64 as f64 >= pf1 {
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
                    (first as i64 as f64 - pf0) * inv_rate,
                    (last as i64 as f64 - pf0) * inv_rate,
                );
                out.add_piece(0.0, ta, za, ja);
                if last - first >= FEW_PIECES {
                    let same = self.track == RearTrack::Same;
                    let sums = KnotSums::of(first, last, (front, rear), lag, same, cross);
                    sums.add_to(&mut out, inv_rate, ta, tb, ja, jb);
                } else {
                    // A few pieces (the default road): Simpson on each is cheaper than the
                    // sums' set-up.
                    let (mut t, mut z) = (ta, ja);
                    for j in first + 1..=last {
                        let tj = (j as i64 as f64 - pf0) * inv_rate;
                        let zj = heights(j);
                        out.add_piece(t, tj, z, zj);
                        (t, z) = (tj, zj);
                    }
                }
                (pa, za) = (last as i64 as f64, jb);
            }
        } else {
            loop {
                let next_front = (floor_index(pa) + 1) as i64 as f64;
                let mut next_rear = (floor_index(pa - shift) + 1) as i64 as f64 + shift;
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
}

/// Sums over the knots `first..=last` of both wheels' piecewise-linear roads, from which the
/// whole pieces between them integrate in closed form: every interior knot carries a full hat
/// function, the two end knots half of one. They come from the profiles' block prefix sums
/// (`sums`) in O(1 + n/64) per wheel, however many knots a step spans (the kernel road, 2.5 mm,
/// has forty per 10 ms step).
struct KnotSums {
    /// Per wheel: `sum z_m`, `sum m z_m`, `sum m^2 z_m` (`m` counts from `first`).
    s: [[f64; 3]; 2],
    /// `sum z0_m^2`, `sum z1_m^2`, `sum z0_m z1_m`.
    p: [f64; 3],
    /// Neighbour products: `2 sum z0_m z0_m+1`, `2 sum z1_m z1_m+1`,
    /// `sum (z0_m z1_m+1 + z0_m+1 z1_m)`.
    x: [f64; 3],
}

/// Below this many whole pieces in a step, Simpson on each piece.
pub(super) const FEW_PIECES: u64 = 6;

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
    /// The sums over knots `first..=last` of `front`, and of `rear` `lag` samples behind
    /// (`same`: the rear wheel reads the front's knots). Without `cross` the products of the two
    /// wheels' heights are left at zero; with it they take O(n) unless `same`.
    #[inline]
    fn of(
        first: u64,
        last: u64,
        (front, rear): (Window, Window),
        lag: u64,
        same: bool,
        cross: bool,
    ) -> Self {
        let n = last - first + 1;
        let f = front.run_sums(first, n);
        let r = if same {
            f
        } else {
            rear.run_sums(first - lag, n)
        };
        let (p2, x2) = match (cross, same) {
            (false, _) => (0.0, 0.0),
            (true, true) => (f[3], 2.0 * f[4]),
            (true, false) => cross_sums(front, first, rear, first - lag, n as usize),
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
    use crate::model::types::Params;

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
}

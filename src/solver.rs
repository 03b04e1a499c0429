//! One internal step: classic RK4 for the mechanical states, and the matching exponential
//! Runge-Kutta formulas (Cox and Matthews' ETDRK4) for the S2 branch forces (docs/MODEL.md §9).
//!
//! The S2 branch force obeys `u' = c*x'' - (c/b)*u`. Its rate `c/b` is unbounded as `b -> 0`, far
//! beyond any explicit step, so the linear part `-(c/b)*u` is integrated exactly and only
//! `N = c*x''` (whose Lipschitz constant `c/m` stays small) explicitly. With `c/b -> 0` the
//! formulas are classic RK4; with `c/b -> infinity` they give `u -> b*x''`, the exact limit.

#![forbid(unsafe_code)]

use crate::model::halfcar::{Fault, NY, S2, State, Vehicle};
use crate::model::road::RoadSample;
use nalgebra::SMatrix;

/// A right-hand side the step can integrate: the vehicle in one layout, or its linearisation
/// (so the stability check analyses the very formulas the simulation uses).
pub trait Rhs {
    /// Whether the S2 branch states exist (and take the exponential formulas).
    fn has_branch(&self) -> bool;
    fn rhs(&self, y: &State, road: &RoadSample, dy: &mut State) -> Result<(), Fault>;
}

/// The vehicle in layout `L`.
pub struct InLayout<'a, const L: u8>(pub &'a Vehicle);

impl<const L: u8> Rhs for InLayout<'_, L> {
    #[inline(always)]
    fn has_branch(&self) -> bool {
        L == S2
    }

    #[inline(always)]
    fn rhs(&self, y: &State, road: &RoadSample, dy: &mut State) -> Result<(), Fault> {
        self.0.eval::<L>(y, road, dy).map(|_| ())
    }
}

/// `y' = J y`: the linearised explicit part (the S2 branch's `-(c/b) u` stays with the
/// exponential coefficients).
pub struct Linear<'a> {
    pub jacobian: &'a SMatrix<f64, NY, NY>,
    pub branch: bool,
}

impl Rhs for Linear<'_> {
    fn has_branch(&self) -> bool {
        self.branch
    }

    fn rhs(&self, y: &State, _road: &RoadSample, dy: &mut State) -> Result<(), Fault> {
        let v = self.jacobian * nalgebra::SVector::<f64, NY>::from_column_slice(y);
        dy.copy_from_slice(v.as_slice());
        Ok(())
    }
}

/// `[phi1, phi2, phi3](z)` with `phi_k(z) = sum_j z^j/(j+k)!`, for `z <= 0`, accurate everywhere:
/// the Taylor series near 0 (where the closed forms cancel), the recurrence
/// `phi_{k+1} = (phi_k - 1/k!)/z` elsewhere (stable for `|z| >= 1`, and fine for `z = -inf`).
pub fn phi123(z: f64) -> [f64; 3] {
    if z.abs() < 1.0 {
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            // sum_{j>=0} z^j/(j+k+1)!, until the terms no longer count.
            let mut term = [1.0, 0.5, 1.0 / 6.0][k];
            let mut sum = term;
            for j in 1..30 {
                term *= z / (j + k + 1) as f64;
                sum += term;
                if term.abs() <= 1e-17 * sum.abs() {
                    break;
                }
            }
            *o = sum;
        }
        out
    } else {
        let p1 = z.exp_m1() / z;
        let p2 = (p1 - 1.0) / z;
        let p3 = (p2 - 0.5) / z;
        [p1, p2, p3]
    }
}

/// ETDRK4 coefficients of one branch for one step length.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BranchCoef {
    /// `exp(z/2)` and `(h/2)*phi1(z/2)`: the half-step stages.
    pub e_half: f64,
    pub p_half: f64,
    /// `exp(z)` and the final weights of `N1`, `N2 + N3`, `N4`.
    pub e_full: f64,
    pub w1: f64,
    pub w23: f64,
    pub w4: f64,
}

impl BranchCoef {
    /// A branch that carries no force (`b = 0` or `c = 0`): `u` stays 0.
    pub const INACTIVE: BranchCoef = BranchCoef {
        e_half: 0.0,
        p_half: 0.0,
        e_full: 0.0,
        w1: 0.0,
        w23: 0.0,
        w4: 0.0,
    };

    /// `rate = c/b >= 0`, step `h > 0`.
    pub fn new(rate: f64, h: f64) -> BranchCoef {
        let z = -rate * h;
        let [h1, _, _] = phi123(0.5 * z);
        let [p1, p2, p3] = phi123(z);
        BranchCoef {
            e_half: (0.5 * z).exp(),
            p_half: 0.5 * h * h1,
            e_full: z.exp(),
            w1: h * (p1 - 3.0 * p2 + 4.0 * p3),
            w23: 2.0 * h * (p2 - 2.0 * p3),
            w4: h * (4.0 * p3 - p2),
        }
    }

    /// The coefficients of both corners of `veh` for step `h`.
    pub fn for_vehicle(veh: &Vehicle, h: f64) -> [BranchCoef; 2] {
        std::array::from_fn(|i| {
            if veh.branch_active(i) {
                BranchCoef::new(veh.branch_rate(i), h)
            } else {
                BranchCoef::INACTIVE
            }
        })
    }
}

/// Advances `y` by `h`. `k1` is the right-hand side at `y` (the caller has it: it also feeds
/// the outputs and events at the step's start); `road` holds the road for stages 2, 3 and 4
/// (see `Road::stage_values`).
#[inline(always)]
pub fn step<R: Rhs>(
    f: &R,
    coef: &[BranchCoef; 2],
    y: &State,
    k1: &State,
    h: f64,
    road: &[RoadSample; 3],
) -> Result<State, Fault> {
    let hh = 0.5 * h;
    let mut yt = [0.0; NY];
    let (mut k2, mut k3, mut k4) = ([0.0; NY], [0.0; NY], [0.0; NY]);

    for i in 0..8 {
        yt[i] = y[i] + hh * k1[i];
    }
    if f.has_branch() {
        for c in 0..2 {
            yt[8 + c] = coef[c].e_half * y[8 + c] + coef[c].p_half * k1[8 + c];
        }
    }
    f.rhs(&yt, &road[0], &mut k2)?;
    let ua = [yt[8], yt[9]];

    for i in 0..8 {
        yt[i] = y[i] + hh * k2[i];
    }
    if f.has_branch() {
        for c in 0..2 {
            yt[8 + c] = coef[c].e_half * y[8 + c] + coef[c].p_half * k2[8 + c];
        }
    }
    f.rhs(&yt, &road[1], &mut k3)?;

    for i in 0..8 {
        yt[i] = y[i] + h * k3[i];
    }
    if f.has_branch() {
        for c in 0..2 {
            yt[8 + c] = coef[c].e_half * ua[c] + coef[c].p_half * (2.0 * k3[8 + c] - k1[8 + c]);
        }
    }
    f.rhs(&yt, &road[2], &mut k4)?;

    let h6 = h / 6.0;
    let mut out = *y;
    for i in 0..8 {
        out[i] = y[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    if f.has_branch() {
        for c in 0..2 {
            let k = &coef[c];
            out[8 + c] = k.e_full * y[8 + c]
                + k.w1 * k1[8 + c]
                + k.w23 * (k2[8 + c] + k3[8 + c])
                + k.w4 * k4[8 + c];
        }
    }
    Ok(out)
}

/// The largest amplification over one step of `dt` of the linearised vehicle: the spectral
/// radius of the step's matrix, built column by column by the step itself. Above 1 the
/// integration is unstable. `None` when it cannot be assessed: parameters so extreme that the
/// linearisation overflows, or its eigenvalues do not converge.
pub fn amplification(veh: &Vehicle, xs: [f64; 2], dt: f64) -> Option<f64> {
    let jacobian = veh.explicit_jacobian(xs);
    if !jacobian.iter().all(|v| v.is_finite()) {
        return None;
    }
    let lin = Linear {
        jacobian: &jacobian,
        branch: veh.layout == crate::model::types::Layout::S2,
    };
    let coef = BranchCoef::for_vehicle(veh, dt);
    let road = [RoadSample::default(); 3];
    let mut phi = SMatrix::<f64, NY, NY>::zeros();
    for j in 0..NY {
        let mut y = [0.0; NY];
        y[j] = 1.0;
        let mut k1 = [0.0; NY];
        let _ = lin.rhs(&y, &road[0], &mut k1);
        let y1 = step(&lin, &coef, &y, &k1, dt, &road).ok()?;
        for i in 0..NY {
            phi[(i, j)] = y1[i];
        }
    }
    if !phi.iter().all(|v| v.is_finite()) {
        return None;
    }
    // A bounded iteration: the unbounded one never returns on pathological matrices.
    let schur = nalgebra::Schur::try_new(phi, f64::EPSILON, 10_000)?;
    let radius = schur
        .complex_eigenvalues()
        .iter()
        .map(|m| m.norm())
        .fold(0.0, f64::max);
    radius.is_finite().then_some(radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_functions_match_closed_forms_and_limits() {
        assert_eq!(phi123(0.0), [1.0, 0.5, 1.0 / 6.0]);
        for z in [-0.3, -0.999, -1.0, -1.5, -7.0, -40.0] {
            let e = f64::exp(z);
            let closed = [
                (e - 1.0) / z,
                (e - 1.0 - z) / (z * z),
                (e - 1.0 - z - z * z / 2.0) / (z * z * z),
            ];
            let got = phi123(z);
            for k in 0..3 {
                // The closed forms lose a few digits to cancellation near 0.
                let tol = if z.abs() < 0.5 { 1e-9 } else { 1e-12 };
                assert!((got[k] / closed[k] - 1.0).abs() < tol, "z = {z}, k = {k}");
            }
        }
        // Near 0 the series: phi_k(z) ~ 1/k! + z/(k+1)!.
        let z = -1e-8;
        let got = phi123(z);
        for (k, f) in [(0, 1.0), (1, 2.0), (2, 6.0)] {
            assert!((got[k] - (1.0 / f + z / (f * (k + 2) as f64))).abs() < 1e-17);
        }
        // Continuity across the switch at |z| = 1.
        let (lo, hi) = (phi123(-1.0 + 1e-12), phi123(-1.0 - 1e-12));
        for k in 0..3 {
            assert!((lo[k] - hi[k]).abs() < 1e-11);
        }
        let inf = phi123(f64::NEG_INFINITY);
        assert!(inf.iter().all(|p| *p == 0.0 && !p.is_nan()));
    }

    #[test]
    fn coefficients_reduce_to_rk4_for_a_slow_branch() {
        let h = 0.01;
        let c = BranchCoef::new(0.0, h);
        assert_eq!(c.e_half, 1.0);
        assert!((c.p_half - h / 2.0).abs() < 1e-18);
        assert!((c.w1 - h / 6.0).abs() < 1e-17);
        assert!((c.w23 - h / 3.0).abs() < 1e-17);
        assert!((c.w4 - h / 6.0).abs() < 1e-17);
    }

    #[test]
    fn etd_is_exact_for_a_linear_relaxation_with_polynomial_forcing() {
        // u' = -g u + N(t) with N quadratic in t: the final ETDRK4 formula is the exponential
        // Simpson rule, exact for N of degree <= 2, for any g h.
        let n = |t: f64| 2.0 + 3.0 * t - 40.0 * t * t;
        for (g, h) in [(0.0, 0.1), (1.0, 0.1), (50.0, 0.1), (1e6, 0.1)] {
            let c = BranchCoef::new(g, h);
            let u0 = 0.7;
            // Stage values of u are irrelevant here because N does not depend on u.
            let u1 =
                c.e_full * u0 + c.w1 * n(0.0) + c.w23 * (n(h / 2.0) + n(h / 2.0)) + c.w4 * n(h);
            // Exact: u(h) = e^{-gh} u0 + int_0^h e^{-g(h-s)} N(s) ds, term by term in closed form.
            let e = (-g * h).exp();
            let moments = if g == 0.0 {
                [h, h * h / 2.0, h * h * h / 3.0]
            } else {
                let m0 = (1.0 - e) / g;
                [
                    m0,
                    h / g - m0 / g,
                    h * h / g - 2.0 * h / (g * g) + 2.0 * m0 / (g * g),
                ]
            };
            let integral = 2.0 * moments[0] + 3.0 * moments[1] - 40.0 * moments[2];
            let exact = (-g * h).exp() * u0 + integral;
            assert!(
                (u1 - exact).abs() < 1e-9 * exact.abs().max(1.0),
                "g = {g}: {u1} vs {exact}"
            );
        }
    }

    #[test]
    fn the_step_matrix_is_rk4s_stability_function_for_a_slow_branch() {
        // A vehicle in S0 linearised: its step matrix's eigenvalues are R(lambda h) with
        // RK4's R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, so stability ends near |lambda| h = 2.8.
        let p = crate::Params {
            layout: crate::Layout::S0,
            ..crate::Params::default()
        };
        let veh = Vehicle::new(&p);
        let fast = veh
            .explicit_jacobian([0.0; 2])
            .complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        assert!(amplification(&veh, [0.0; 2], 2.0 / fast).unwrap() <= 1.0);
        assert!(amplification(&veh, [0.0; 2], 3.5 / fast).unwrap() > 1.0);
    }
}

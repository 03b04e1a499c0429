//! Dense output: the state at a communication point inside an internal step, from the whole
//! step computed ahead (docs/MODEL.md §9.6). The grid trajectory does not depend on where a
//! master communicates, and a master that communicates more often than `dt` costs no extra
//! steps.
//!
//! The mechanical states take the cubic Hermite interpolant of the step's ends and their
//! derivatives, RK4's third-order continuous extension. An S2 branch force that relaxes within
//! the step (`(c/b)*h > 1`) takes the exact solution of `u' = N - (c/b)*u` with `N = c*x''`
//! linear between the ends instead, which stays bounded for any `c/b`, with the mismatch to the
//! step's own end value (the exponential RK4 result) blended out linearly, so both ends are met
//! exactly.

use super::{AtNow, Stepped};
use crate::model::halfcar::{NY, State, Vehicle};
use crate::solver::phi123;

/// A whole internal step computed ahead of the master's time, and the right-hand side at its
/// start.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Ahead {
    pub start: AtNow,
    pub step: Stepped,
}

/// The full time derivative of the state: the right-hand side leaves the S2 branch's linear
/// part `-(c/b)*u` out.
fn derivative(veh: &Vehicle, y: &State, k1: &State) -> State {
    let mut d = *k1;
    for i in 0..2 {
        d[8 + i] = if veh.branch_active(i) {
            k1[8 + i] - veh.branch_rate(i) * y[8 + i]
        } else {
            0.0
        };
    }
    d
}

/// The state at time `t` inside the step that starts at `(t0, y0)`.
pub(super) fn state_at(veh: &Vehicle, a: &Ahead, t0: f64, y0: &State, t: f64) -> State {
    let (y1, h) = (&a.step.y, a.step.t1 - t0);
    let s = t - t0;
    let th = s / h;
    let d0 = derivative(veh, y0, &a.start.k1);
    let d1 = derivative(veh, y1, &a.step.end.k1);
    let th2 = th * th;
    let th3 = th2 * th;
    let (h00, h10) = (2.0 * th3 - 3.0 * th2 + 1.0, th3 - 2.0 * th2 + th);
    let (h01, h11) = (3.0 * th2 - 2.0 * th3, th3 - th2);
    let mut y = [0.0; NY];
    for i in 0..NY {
        y[i] = h00 * y0[i] + h10 * h * d0[i] + h01 * y1[i] + h11 * h * d1[i];
    }
    for i in 0..2 {
        // A slow branch is smooth over the step (the Hermite interpolant serves it, to third
        // order); a fast one relaxes within it, where only the exponential form stays bounded.
        let rate = veh.branch_rate(i);
        if veh.branch_active(i) && rate * h > 1.0 {
            let (n0, n1) = (a.start.k1[8 + i], a.step.end.k1[8 + i]);
            let exact = |s: f64| {
                let z = -rate * s;
                let [p1, p2, _] = phi123(z);
                z.exp() * y0[8 + i] + s * p1 * n0 + s * s / h * p2 * (n1 - n0)
            };
            y[8 + i] = exact(s) + th * (y1[8 + i] - exact(h));
        }
    }
    y
}

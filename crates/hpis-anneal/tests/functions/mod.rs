//! Analytic test functions with known minima.
#![allow(dead_code)]

use std::f64::consts::PI;

pub const SPHERE_SHIFT: [f64; 4] = [1.2, -0.7, 2.5, -3.1];

/// `sum (x_i - s_i)^2`; minimum 0 at `SPHERE_SHIFT`.
pub fn sphere(x: &[f64]) -> f64 {
    x.iter()
        .zip(SPHERE_SHIFT)
        .map(|(v, s)| (v - s).powi(2))
        .sum()
}

/// Minimum 0 at (1, 1).
pub fn rosenbrock(x: &[f64]) -> f64 {
    100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)
}

/// Shift of the Rastrigin minimum, so that no grid point lands on it.
pub const RASTRIGIN_SHIFT: [f64; 4] = [0.37, -1.21, 2.08, -0.55];

/// Shifted Rastrigin: minimum 0 at `RASTRIGIN_SHIFT[..n]`, a local minimum
/// near every other integer offset.
pub fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .zip(RASTRIGIN_SHIFT)
            .map(|(v, s)| {
                let z = v - s;
                z * z - 10.0 * (2.0 * PI * z).cos()
            })
            .sum::<f64>()
}

/// Branin on x1 in [-5, 10], x2 in [0, 15]: three global minima.
pub fn branin(x: &[f64]) -> f64 {
    let (b, c, t) = (5.1 / (4.0 * PI * PI), 5.0 / PI, 1.0 / (8.0 * PI));
    (x[1] - b * x[0] * x[0] + c * x[0] - 6.0).powi(2) + 10.0 * (1.0 - t) * x[0].cos() + 10.0
}

pub const BRANIN_MIN: f64 = 0.397_887_357_729_738;
pub const BRANIN_MINIMA: [[f64; 2]; 3] = [[-PI, 12.275], [PI, 2.275], [9.424_778, 2.475]];

/// Distance to the nearest of Branin's minima, and which one.
pub fn nearest_branin_minimum(x: &[f64]) -> (usize, f64) {
    BRANIN_MINIMA
        .iter()
        .enumerate()
        .map(|(i, m)| (i, ((x[0] - m[0]).powi(2) + (x[1] - m[1]).powi(2)).sqrt()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

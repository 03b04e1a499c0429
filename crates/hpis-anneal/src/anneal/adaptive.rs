//! The cooling rule (improvement 1: adaptive cooling from acceptance
//! feedback).
//!
//! All chains share one temperature. A *stage* is `chain_length` rounds
//! (each active chain proposes once per round); after each stage the
//! temperature is updated from the stage's acceptance rate `rho`
//! (accepted / proposed over all chains, downhill moves included):
//!
//! * **plain** (adaptive off): `T <- alpha * T`, `alpha` the cooling factor
//!   (the paper's 0.98).
//! * **adaptive**: `T <- alpha^m * T` with `m = clamp(rho / rho*, 0.05, 50)`,
//!   where the target `rho*` falls geometrically from `initial_acceptance`
//!   (0.5) to `final_acceptance` (0.005) as the annealing budget is spent:
//!   `rho* = rho0 * (rho1 / rho0)^p`, `p` = share of the annealing budget
//!   used. A stage that accepts twice the target cools twice as fast; one
//!   that accepts half of it, half as fast; so a temperature far above the
//!   objective's scale (as `T0 = 1000` is for ratios near 1) falls by up to
//!   50 nominal stages at once (`0.98^50 = 0.36`), and a temperature that
//!   is already too low waits for the target to come down to it. The
//!   acceptance rate therefore follows the target, and the search goes
//!   from exploring to freezing within whatever budget it is given. A
//!   stage that accepts (nearly) everything, `rho >= 0.95`, cannot tell how
//!   much too hot it is, so it cools at the fastest rate (`m = 50`). (A
//!   stage with no acceptance counts as half an acceptance, so `m` stays
//!   finite and positive: the temperature never rises.) A saturated stage
//!   also tells the objective's scale: the temperature drops at once to
//!   `d / ln(1 / rho*)`, `d` the median rise of the stage's uphill
//!   proposals, at which such a rise is accepted with the target rate
//!   (if that is lower). So a `T0` far above the scale costs one stage,
//!   not tens.

/// Slowest adaptive cooling: `alpha^0.05` per stage.
pub const MIN_COOLING_EXPONENT: f64 = 0.05;
/// Fastest adaptive cooling: `alpha^50` per stage.
pub const MAX_COOLING_EXPONENT: f64 = 50.0;
/// An acceptance rate at or above this cools at the fastest rate.
pub const SATURATED_ACCEPTANCE: f64 = 0.95;

/// The target acceptance rate after a share `progress` (0 to 1) of the
/// annealing budget.
pub fn target_acceptance(progress: f64, initial: f64, last: f64) -> f64 {
    initial * (last / initial).powf(progress.clamp(0.0, 1.0))
}

/// The exponent `m` of the adaptive cooling `T <- alpha^m * T` after a
/// stage that accepted `accepted` of `proposed` moves.
pub fn cooling_exponent(accepted: usize, proposed: usize, target: f64) -> f64 {
    let rate = (accepted as f64).max(0.5) / proposed.max(1) as f64;
    if rate >= SATURATED_ACCEPTANCE {
        return MAX_COOLING_EXPONENT;
    }
    (rate / target).clamp(MIN_COOLING_EXPONENT, MAX_COOLING_EXPONENT)
}

/// The temperature of the next stage; `uphill` holds the rises `f' - f > 0`
/// of the stage's proposals (used when the stage is saturated).
pub fn next_temperature(
    temperature: f64,
    cooling_factor: f64,
    accepted: usize,
    proposed: usize,
    target: f64,
    adaptive: bool,
    uphill: &mut [f64],
) -> f64 {
    if !adaptive {
        return temperature * cooling_factor;
    }
    let cooled = temperature * cooling_factor.powf(cooling_exponent(accepted, proposed, target));
    let rate = (accepted as f64).max(0.5) / proposed.max(1) as f64;
    if rate < SATURATED_ACCEPTANCE || uphill.is_empty() {
        return cooled;
    }
    uphill.sort_by(f64::total_cmp);
    let median = uphill[uphill.len() / 2];
    let scaled = median / (1.0 / target).ln();
    if scaled > 0.0 && scaled.is_finite() {
        cooled.min(scaled)
    } else {
        cooled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_the_target_it_is_plain_geometric_cooling() {
        assert_eq!(cooling_exponent(30, 100, 0.3), 1.0);
        assert_eq!(
            next_temperature(100.0, 0.98, 30, 100, 0.3, true, &mut []),
            98.0
        );
        assert_eq!(
            next_temperature(100.0, 0.98, 100, 100, 0.3, false, &mut [1e-3]),
            98.0
        );
    }

    #[test]
    fn feedback_has_the_right_sign_and_limits() {
        let hot = next_temperature(100.0, 0.98, 100, 100, 0.01, true, &mut []);
        assert!((hot - 100.0 * 0.98f64.powi(50)).abs() < 1e-9, "{hot}");
        let saturated = next_temperature(100.0, 0.98, 96, 100, 0.5, true, &mut []);
        assert_eq!(saturated, hot);
        // Not saturated: the rises do not matter.
        let busy = next_temperature(100.0, 0.98, 90, 100, 0.5, true, &mut [1e-3]);
        assert!((busy - 100.0 * 0.98f64.powf(1.8)).abs() < 1e-9, "{busy}");
        let twice = next_temperature(100.0, 0.98, 60, 100, 0.3, true, &mut []);
        assert!((twice - 100.0 * 0.98f64.powi(2)).abs() < 1e-9, "{twice}");
        let cold = next_temperature(100.0, 0.98, 0, 100, 0.3, true, &mut []);
        assert!(cold < 100.0 && cold > 99.8, "{cold}");
    }

    #[test]
    fn a_saturated_stage_drops_to_the_scale_of_its_rises() {
        // Median rise 0.2: at T = 0.2 / ln 2 such a rise is accepted half the time.
        let mut rises = [0.5, 0.1, 0.2];
        let t = next_temperature(1000.0, 0.98, 100, 100, 0.5, true, &mut rises);
        assert!((t - 0.2 / 2f64.ln()).abs() < 1e-12, "{t}");
        // Never up: a scale above the cooled temperature changes nothing.
        let t = next_temperature(0.01, 0.98, 100, 100, 0.5, true, &mut [5.0]);
        assert_eq!(t, 0.01 * 0.98f64.powi(50));
        // Plain cooling ignores it.
        assert_eq!(
            next_temperature(1000.0, 0.98, 100, 100, 0.5, false, &mut [0.2]),
            980.0
        );
    }

    #[test]
    fn the_target_falls_from_initial_to_final() {
        assert_eq!(target_acceptance(0.0, 0.5, 0.005), 0.5);
        assert!((target_acceptance(1.0, 0.5, 0.005) - 0.005).abs() < 1e-15);
        assert!((target_acceptance(0.5, 0.5, 0.005) - 0.05).abs() < 1e-12);
        assert_eq!(
            target_acceptance(7.0, 0.5, 0.005),
            target_acceptance(1.0, 0.5, 0.005)
        );
    }
}

//! The annealer on analytic functions with known minima, and each
//! improvement switched off.

mod functions;

use functions::*;
use hpis_anneal::anneal::{
    AnnealConfig, AnnealResult, Improvements, Phase, SearchBox, StopReason, minimize,
};

fn solve(
    f: &(dyn Fn(&[f64]) -> f64 + Sync),
    bounds: &[(f64, f64)],
    budget: usize,
    seed: u64,
    improvements: Improvements,
) -> AnnealResult {
    solve_with(f, bounds, budget, seed, improvements, |_| {})
}

/// As `solve`, with `adjust` applied to the configuration.
fn solve_with(
    f: &(dyn Fn(&[f64]) -> f64 + Sync),
    bounds: &[(f64, f64)],
    budget: usize,
    seed: u64,
    improvements: Improvements,
    adjust: impl Fn(&mut AnnealConfig),
) -> AnnealResult {
    let space = SearchBox::unnamed(bounds).unwrap();
    let mut config = AnnealConfig {
        budget,
        seed,
        improvements,
        ..AnnealConfig::default()
    };
    adjust(&mut config);
    minimize(&f, &space, &config, 2).unwrap()
}

/// Every start chain anneals to the end (pruning off): the tests of the
/// paper's multi-chain schedule, archive and stop rule.
fn no_prune(c: &mut AnnealConfig) {
    c.prune.enabled = false;
}

fn max_abs_error(x: &[f64], at: &[f64]) -> f64 {
    x.iter()
        .zip(at)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn shifted_sphere_4d_to_1e_9_in_10000_evaluations() {
    for seed in 1..=3 {
        let r = solve(
            &sphere,
            &[(-5.0, 5.0); 4],
            10_000,
            seed,
            Improvements::default(),
        );
        let best = r.best.unwrap();
        assert!(best.f < 1e-9, "seed {seed}: f = {}", best.f);
        assert!(max_abs_error(&best.x, &SPHERE_SHIFT) < 1e-4, "{:?}", best.x);
        assert!(r.counts.evaluations <= 10_000);
    }
}

#[test]
fn rosenbrock_2d_to_1e_5_in_10000_evaluations() {
    for seed in 1..=3 {
        let r = solve(
            &rosenbrock,
            &[(-2.0, 2.0); 2],
            10_000,
            seed,
            Improvements::default(),
        );
        let best = r.best.unwrap();
        assert!(best.f < 1e-5, "seed {seed}: f = {}", best.f);
        assert!(max_abs_error(&best.x, &[1.0, 1.0]) < 5e-3, "{:?}", best.x);
    }
}

#[test]
fn rastrigin_2d_global_minimum_in_3000_evaluations() {
    for seed in 1..=3 {
        let r = solve(
            &rastrigin,
            &[(-5.12, 5.12); 2],
            3_000,
            seed,
            Improvements::default(),
        );
        let best = r.best.unwrap();
        // The nearest local minima are ~0.99 higher.
        assert!(best.f < 1e-7, "seed {seed}: f = {}", best.f);
        assert!(
            max_abs_error(&best.x, &RASTRIGIN_SHIFT[..2]) < 1e-4,
            "{:?}",
            best.x
        );
        // The start grid (cell centres) is nowhere near the optimum.
        assert!(
            r.chains
                .iter()
                .all(|c| max_abs_error(&c.start, &RASTRIGIN_SHIFT[..2]) > 0.3)
        );
    }
}

#[test]
fn rastrigin_4d_global_minimum_in_30000_evaluations() {
    for seed in 1..=3 {
        let r = solve(
            &rastrigin,
            &[(-5.12, 5.12); 4],
            30_000,
            seed,
            Improvements::default(),
        );
        let best = r.best.unwrap();
        assert!(best.f < 1e-7, "seed {seed}: f = {}", best.f);
        assert!(
            max_abs_error(&best.x, &RASTRIGIN_SHIFT) < 1e-4,
            "{:?}",
            best.x
        );
    }
}

#[test]
fn branin_reaches_a_global_minimum_and_remembers_all_three() {
    for seed in 1..=3 {
        // With every start chain annealing to the end: one chain after
        // pruning need not visit all three basins.
        let r = solve_with(
            &branin,
            &[(-5.0, 10.0), (0.0, 15.0)],
            3_000,
            seed,
            Improvements::default(),
            no_prune,
        );
        let pruned = solve(
            &branin,
            &[(-5.0, 10.0), (0.0, 15.0)],
            3_000,
            seed,
            Improvements::default(),
        );
        let f = pruned.best.unwrap().f;
        assert!(f - BRANIN_MIN < 1e-7, "seed {seed}, pruned: f = {f}");
        let best = r.best.unwrap();
        assert!(best.f - BRANIN_MIN < 1e-7, "seed {seed}: f = {}", best.f);
        let (_, distance) = nearest_branin_minimum(&best.x);
        assert!(distance < 1e-3, "{:?}", best.x);
        // The elite archive keeps one point per basin: all three minima
        // are in it (to within the search's resolution there).
        for (i, m) in BRANIN_MINIMA.iter().enumerate() {
            let near = r
                .elite
                .iter()
                .any(|e| ((e.x[0] - m[0]).powi(2) + (e.x[1] - m[1]).powi(2)).sqrt() < 0.1);
            assert!(
                near,
                "seed {seed}: minimum {i} {m:?} not in the elite {:?}",
                r.elite
            );
        }
    }
}

fn off(f: impl Fn(&mut Improvements)) -> Improvements {
    let mut i = Improvements::default();
    f(&mut i);
    i
}

#[test]
fn without_local_search_there_is_no_polish_and_the_result_is_coarser() {
    let with = solve(
        &sphere,
        &[(-5.0, 5.0); 4],
        3_000,
        1,
        Improvements::default(),
    );
    let without = solve(
        &sphere,
        &[(-5.0, 5.0); 4],
        3_000,
        1,
        off(|i| i.local_search = false),
    );
    assert!(!without.config.improvements.local_search);
    assert_eq!(without.polish_stop, StopReason::Skipped);
    assert!(without.polish.is_empty() && without.early_polish.is_empty());
    assert!(without.history.iter().all(|h| h.phase != Phase::Polish
        && h.phase != Phase::EarlyPolish
        && h.phase != Phase::AnnealPolish));
    assert!(without.anneal_polish.is_empty());
    assert!(!with.early_polish.is_empty());
    assert!(without.counts.evaluations <= 3_000);
    let (fw, fo) = (with.best.unwrap().f, without.best.unwrap().f);
    assert!(fw < fo / 100.0, "with local search {fw}, without {fo}");
}

#[test]
fn without_multistart_one_chain_starts_at_the_centre() {
    let r = solve(
        &rastrigin,
        &[(-5.12, 5.12); 2],
        3_000,
        1,
        off(|i| i.multistart = false),
    );
    assert!(!r.config.improvements.multistart);
    assert_eq!(r.chains.len(), 1);
    assert_eq!(r.chains[0].start, [0.0, 0.0]);
    assert!(r.best.unwrap().f.is_finite());
    let multi = solve(
        &rastrigin,
        &[(-5.12, 5.12); 2],
        3_000,
        1,
        Improvements::default(),
    );
    assert_eq!(multi.chains.len(), 9);
}

#[test]
fn without_memory_repeats_are_charged_and_there_is_no_elite() {
    let with = solve(
        &rastrigin,
        &[(-5.12, 5.12); 2],
        3_000,
        1,
        Improvements::default(),
    );
    let without = solve(
        &rastrigin,
        &[(-5.12, 5.12); 2],
        3_000,
        1,
        off(|i| i.memory = false),
    );
    assert!(!without.config.improvements.memory);
    // The local search revisits points: the cache answers them for free.
    assert!(with.counts.cache_hits > 0);
    assert_eq!(
        with.counts.lookups,
        with.counts.evaluations + with.counts.cache_hits
    );
    assert_eq!(without.counts.cache_hits, 0);
    assert_eq!(without.counts.lookups, without.counts.evaluations);
    assert!(without.elite.is_empty());
    assert_eq!(
        without.polish.len(),
        1,
        "without an elite only the best point is polished"
    );
    assert!(without.best.unwrap().f.is_finite());
}

#[test]
fn without_adaptive_cooling_the_schedule_is_plain_geometric() {
    // With all 9 chains to the end (a stage is 10 rounds of every chain).
    let r = solve_with(
        &rastrigin,
        &[(-5.12, 5.12); 2],
        3_000,
        1,
        off(|i| i.adaptive = false),
        no_prune,
    );
    assert!(!r.config.improvements.adaptive);
    let mut t = 1000.0;
    for _ in 0..r.stages {
        t *= 0.98;
    }
    assert_eq!(r.final_temperature, t);
    assert!(r.stages > 0);
    // With the paper's T0 = 1000 and 0.98 per stage the chains are still
    // hot when the budget ends; adaptive cooling brings them down.
    let adaptive = solve_with(
        &rastrigin,
        &[(-5.12, 5.12); 2],
        3_000,
        1,
        Improvements::default(),
        no_prune,
    );
    assert!(r.final_temperature > 500.0, "{}", r.final_temperature);
    assert!(
        adaptive.final_temperature < 10.0,
        "{}",
        adaptive.final_temperature
    );
    assert!(r.best.unwrap().f.is_finite());
}

#[test]
fn without_parallel_there_is_one_worker_and_the_same_result() {
    let space = SearchBox::unnamed(&[(-5.12, 5.12); 2]).unwrap();
    let mut config = AnnealConfig {
        budget: 2_000,
        ..AnnealConfig::default()
    };
    let parallel = minimize(&rastrigin, &space, &config, 4).unwrap();
    config.improvements.parallel = false;
    let serial = minimize(&rastrigin, &space, &config, 4).unwrap();
    assert_eq!(parallel.session.workers, 4);
    assert_eq!(serial.session.workers, 1);
    assert_eq!(parallel.history, serial.history);
    assert_eq!(parallel.best, serial.best);
}

#[test]
fn with_every_improvement_off_it_still_runs() {
    let none = Improvements {
        adaptive: false,
        multistart: false,
        local_search: false,
        memory: false,
        parallel: false,
    };
    let space = SearchBox::unnamed(&[(-5.0, 10.0), (0.0, 15.0)]).unwrap();
    let mut config = AnnealConfig {
        budget: 1_000,
        improvements: none,
        ..AnnealConfig::default()
    };
    // Without the stop rule the whole budget is spent.
    config.stop.enabled = false;
    let r = minimize(&branin, &space, &config, 2).unwrap();
    assert_eq!(r.config.improvements, none);
    assert_eq!(r.counts.evaluations, 1_000);
    assert_eq!(r.history.len(), 1_000);
    assert_eq!(
        (r.anneal_stop, r.stop),
        (StopReason::Budget, StopReason::Budget)
    );
    assert!(r.best.unwrap().f < 10.0);
}

#[test]
fn a_failing_region_is_avoided_and_the_search_goes_on() {
    // f = +inf (a failed evaluation) on the left half of the box.
    let f = |x: &[f64]| {
        if x[0] < 0.0 {
            f64::NAN
        } else {
            sphere(&[x[0], x[1], 2.5, -3.1])
        }
    };
    let r = solve(
        &f,
        &[(-5.0, 5.0), (-5.0, 5.0)],
        3_000,
        1,
        Improvements::default(),
    );
    assert!(r.counts.failed > 0);
    assert!(r.history.iter().any(|h| h.candidate_f == f64::INFINITY));
    let best = r.best.unwrap();
    assert!(best.f < 1e-8, "{}", best.f);
    assert!(max_abs_error(&best.x, &[1.2, -0.7]) < 1e-3);
}

#[test]
fn invalid_settings_are_refused_with_a_reason() {
    let space = SearchBox::unnamed(&[(0.0, 1.0)]).unwrap();
    let f = |x: &[f64]| x[0];
    for (config, needle) in [
        (
            AnnealConfig {
                budget: 0,
                ..AnnealConfig::default()
            },
            "budget",
        ),
        (
            AnnealConfig {
                cooling_factor: 1.5,
                ..AnnealConfig::default()
            },
            "cooling factor",
        ),
        (
            AnnealConfig {
                min_temperature: 0.0,
                ..AnnealConfig::default()
            },
            "minimum temperature",
        ),
        (
            AnnealConfig {
                step_size: 0.0,
                ..AnnealConfig::default()
            },
            "step size",
        ),
        (
            AnnealConfig {
                chain_length: 0,
                ..AnnealConfig::default()
            },
            "chain length",
        ),
    ] {
        let e = minimize(&f, &space, &config, 1).unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
    }
}

/// A sphere whose centre lies outside the box: the minimum, 5, is on the
/// faces x0 = 5 and x1 = -5 (as every optimum of the HPIS study is on its
/// box's faces).
fn off_centre(x: &[f64]) -> f64 {
    (x[0] - 7.0).powi(2) + (x[1] + 6.0).powi(2) + (x[2] - 1.2).powi(2) + (x[3] + 0.7).powi(2)
}

/// Evaluations after which the best value was within `tol` of `target`.
fn evaluations_to(r: &AnnealResult, target: f64, tol: f64) -> Option<usize> {
    r.history
        .iter()
        .find(|h| h.best_f <= target + tol)
        .map(|h| h.evaluations)
}

#[test]
fn the_early_local_search_lands_on_the_faces_within_the_first_evaluations() {
    let with = solve(
        &off_centre,
        &[(-5.0, 5.0); 4],
        3_000,
        1,
        Improvements::default(),
    );
    let early = &with.early_polish;
    // From the centre, before the start grid; the grid found nothing
    // better, so no second early search.
    assert_eq!(early.len(), 1);
    assert_eq!(early[0].start_x, [0.0; 4]);
    assert_eq!(&early[0].final_x[..2], [5.0, -5.0], "exactly on both faces");
    assert!(with.history[0].phase == Phase::EarlyPolish);
    // Within 1e-3 of the minimum before the 81 start points are evaluated.
    let hit = evaluations_to(&with, 5.0, 1e-3).unwrap();
    assert!(hit < 81, "{hit}");
    // Annealing alone (no local search) is far from it then.
    let without = solve(
        &off_centre,
        &[(-5.0, 5.0); 4],
        3_000,
        1,
        off(|i| i.local_search = false),
    );
    assert!(without.early_polish.is_empty());
    assert!(without.history[0].phase == Phase::Start);
    assert!(evaluations_to(&without, 5.0, 1e-3).is_none_or(|n| n > 4 * hit));
}

#[test]
fn a_start_point_better_than_the_centre_search_is_searched_early_too() {
    // The centre's basin bottoms out at 1, and the search from there never
    // leaves it; the start point 10/3 lies in the narrow basin of the
    // minimum 0 at x = 3.3.
    let two_basins = |x: &[f64]| (x[0] * x[0] + 1.0).min(50.0 * (x[0] - 3.3).powi(2));
    let r = solve(&two_basins, &[(-5.0, 5.0)], 500, 1, Improvements::default());
    let early = &r.early_polish;
    assert_eq!(early.len(), 2, "{early:?}");
    assert_eq!(early[0].start_x, [0.0]);
    assert!(
        (early[0].final_f - 1.0).abs() < 1e-5,
        "{}",
        early[0].final_f
    );
    assert_eq!(early[1].start_x, [-5.0 + 10.0 * 2.5 / 3.0]);
    assert!(
        (early[1].final_x[0] - 3.3).abs() < 1e-2,
        "{:?}",
        early[1].final_x
    );
    assert!(r.best.unwrap().f < 1e-7);
}

#[test]
fn the_stop_rule_ends_a_converged_run_early_without_losing_anything() {
    let space = SearchBox::unnamed(&[(-5.0, 5.0); 4]).unwrap();
    let mut config = AnnealConfig {
        budget: 5_000,
        ..AnnealConfig::default()
    };
    // All 81 chains to the end: one chain after pruning reaches the
    // minimum temperature before the rule would fire.
    no_prune(&mut config);
    let stopped = minimize(&off_centre, &space, &config, 2).unwrap();
    config.stop.enabled = false;
    let full = minimize(&off_centre, &space, &config, 2).unwrap();
    assert_eq!(stopped.anneal_stop, StopReason::Stalled);
    assert_eq!(stopped.stop, StopReason::Converged);
    assert_eq!(full.anneal_stop, StopReason::Budget);
    // The rule: no gain for max(0.4 * budget, last gain) evaluations.
    let waited = stopped.anneal_end - stopped.last_gain;
    assert!(waited >= 2_000 && waited >= stopped.last_gain, "{waited}");
    assert!(waited < 2_000 + 81, "one round more at most: {waited}");
    assert!(
        stopped.counts.evaluations < 3_000,
        "{}",
        stopped.counts.evaluations
    );
    let (fs, ff) = (
        stopped.best.as_ref().unwrap().f,
        full.best.as_ref().unwrap().f,
    );
    assert!(
        fs - 5.0 < 1e-9 && fs <= ff + 1e-9,
        "stopped {fs}, full budget {ff}"
    );
    // Up to where it stopped annealing, the run is the full-budget run.
    let before_polish: Vec<_> = stopped
        .history
        .iter()
        .take_while(|h| h.phase != Phase::Polish)
        .collect();
    assert_eq!(
        before_polish.last().unwrap().evaluations,
        stopped.anneal_end
    );
    let full_prefix: Vec<_> = full.history.iter().take(before_polish.len()).collect();
    assert_eq!(before_polish, full_prefix);
}

#[test]
fn the_budget_stays_a_hard_cap_with_the_stop_rule() {
    for budget in [50, 100, 200] {
        let r = solve(
            &off_centre,
            &[(-5.0, 5.0); 4],
            budget,
            1,
            Improvements::default(),
        );
        assert_eq!(r.counts.evaluations, budget);
        assert_eq!(r.stop, StopReason::Budget);
        assert!(r.best.unwrap().f.is_finite());
    }
}

#[test]
fn compass_searches_that_meet_stop_and_say_where() {
    // On the off-centre sphere every elite point leads to the one minimum:
    // the later final searches join the first instead of repeating it.
    let r = solve(
        &off_centre,
        &[(-5.0, 5.0); 4],
        3_000,
        1,
        Improvements::default(),
    );
    assert!(r.polish.len() > 1);
    assert!(
        r.polish[1..].iter().all(|p| p.merged_into == Some(0)),
        "{:?}",
        r.polish
    );
    assert!(r.polish[0].merged_into.is_none() && r.polish[0].converged);
}

#[test]
fn pruning_leaves_one_chain_after_one_round_and_can_be_switched_off() {
    let bounds = [(-5.12, 5.12); 4];
    let pruned = solve(&rastrigin, &bounds, 3_000, 1, Improvements::default());
    assert_eq!(pruned.chains.len(), 81);
    // The start point and one round each; the best chain goes on.
    let going_on: Vec<_> = pruned.chains.iter().filter(|c| c.proposals > 1).collect();
    assert_eq!(going_on.len(), 1);
    assert!(pruned.chains.iter().all(|c| c.proposals >= 1));
    let all = solve_with(
        &rastrigin,
        &bounds,
        3_000,
        1,
        Improvements::default(),
        no_prune,
    );
    assert!(all.chains.iter().filter(|c| c.proposals > 1).count() == 81);
}

#[test]
fn compass_searches_during_annealing_find_the_4d_rastrigin_minimum_in_3000() {
    let bounds = [(-5.12, 5.12); 4];
    for seed in 1..=3 {
        let r = solve(&rastrigin, &bounds, 3_000, seed, Improvements::default());
        assert!(!r.anneal_polish.is_empty());
        assert!(r.history.iter().any(|h| h.phase == Phase::AnnealPolish));
        let f = r.best.unwrap().f;
        assert!(f < 1e-3, "seed {seed}: f = {f}");
    }
    let off = solve_with(
        &rastrigin,
        &bounds,
        3_000,
        1,
        Improvements::default(),
        |c| c.polish.in_anneal = false,
    );
    assert!(off.anneal_polish.is_empty());
    assert!(off.history.iter().all(|h| h.phase != Phase::AnnealPolish));
}

//! The optimiser on the oscillator fixture FMU, checked against the
//! analytic steady-state amplitude X = A / sqrt((k - m w^2)^2 + (c w)^2).

// The oscillator fixture, built as the importer's own tests build it.
#[path = "../../fmi2-import/tests/common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use common::*;
use hpis_anneal::anneal::AnnealConfig;
use hpis_anneal::commands::{Hooks, OptimizeRequest, StudyOutcome, optimize};
use hpis_anneal::objective::{ObjectiveRequest, SimTimes};

fn out_dir(name: &str) -> PathBuf {
    let d = work_dir().join("studies").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn request(name: &str, params: &[&str], objectives: &[&str], budget: usize) -> OptimizeRequest {
    let mut anneal = AnnealConfig {
        budget,
        seed: 7,
        ..AnnealConfig::default()
    };
    // A 1-D problem needs little annealing; most of the budget polishes.
    anneal.polish.budget_fraction = 0.5;
    OptimizeRequest {
        fmu: oscillator_fmu(),
        objective: ObjectiveRequest {
            params: params.iter().map(|s| s.to_string()).collect(),
            objectives: objectives.iter().map(|s| s.to_string()).collect(),
            ..ObjectiveRequest::default()
        },
        starts: Vec::new(),
        anneal,
        threads: 2,
        journal: None,
        out: out_dir(name),
    }
}

fn run(req: &OptimizeRequest) -> StudyOutcome {
    let stop = AtomicBool::new(false);
    optimize(
        req,
        Hooks {
            stop: &stop,
            progress: None,
            on_failure: None,
        },
    )
    .unwrap_or_else(|e| panic!("study failed: {e}"))
}

fn w() -> f64 {
    2.0 * std::f64::consts::PI * F
}

/// The damping whose steady-state RMS of x is `rms`.
fn damping_for_rms(rms: f64) -> f64 {
    let amplitude = rms * std::f64::consts::SQRT_2;
    let detuning = K - M * w() * w();
    ((A / amplitude).powi(2) - detuning.powi(2)).sqrt() / w()
}

fn result_json(o: &StudyOutcome) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(&o.result_path).unwrap()).unwrap()
}

#[test]
fn tuned_damping_matches_the_analytic_steady_state() {
    // rms:x over t in (10, 20]: eight whole forcing periods, the transient
    // (time constant 2m/c ~ 0.5 s) long gone.
    let mut req = request("target-rms", &["c=0.5:5"], &["target:rms:x=0.03"], 300);
    req.objective.times = SimTimes {
        stop: Some(20.0),
        settle: 10.0,
        ..SimTimes::default()
    };
    let o = run(&req);
    let best = o.result.best.as_ref().unwrap();
    let c_star = damping_for_rms(0.03);
    let c = best.x[0];
    eprintln!(
        "tuned c = {c}, analytic c* = {c_star}, objective {}",
        best.f
    );
    assert!((c - c_star).abs() / c_star < 1e-3, "c = {c}, c* = {c_star}");
    assert!(best.f < 1e-10, "{}", best.f);
    // The tuned damping reproduces the analytic amplitude.
    let x_amp = steady_amplitude(M, K, c, A, F);
    assert!((x_amp / std::f64::consts::SQRT_2 - 0.03).abs() < 1e-4);
    let json = result_json(&o);
    assert_eq!(json["best"]["terms"][0]["term"], "target:rms:x=0.03");
    assert_eq!(json["improvements"]["adaptive"], true);
}

#[test]
fn tuning_the_fmus_own_running_rms_is_close_to_analytic() {
    // final:rms_x is the FMU's RMS from t = 0, start-up transient included:
    // over 60 s that biases it by O(2m / (c T)) ~ 1 %, so the tuned c may
    // differ from the steady-state c* by a few per cent, but the FMU's
    // output itself hits the target.
    let mut req = request("target-final", &["c=0.5:5"], &["target:rms_x=0.03"], 300);
    req.objective.times.stop = Some(60.0);
    let o = run(&req);
    let best = o.result.best.as_ref().unwrap();
    let c_star = damping_for_rms(0.03);
    let c = best.x[0];
    eprintln!(
        "tuned c = {c}, analytic c* = {c_star}, objective {}",
        best.f
    );
    assert!((c - c_star).abs() / c_star < 0.03, "c = {c}, c* = {c_star}");
    assert!(best.f.sqrt() < 1e-5, "|rms_x - 0.03| = {}", best.f.sqrt());
}

/// X(c) / X(c_base) for the steady state.
fn amplitude_ratio(c: f64, c_base: f64) -> f64 {
    steady_amplitude(M, K, c, A, F) / steady_amplitude(M, K, c_base, A, F)
}

fn baseline_request(name: &str, baseline: &str, penalty: Option<&str>) -> OptimizeRequest {
    let mut req = request(name, &["c=0.1:2"], &["rms:x"], 200);
    req.objective.baseline = vec![baseline.to_owned()];
    req.objective.penalty = penalty.map(str::to_owned);
    req.objective.times = SimTimes {
        stop: Some(20.0),
        settle: 10.0,
        ..SimTimes::default()
    };
    req
}

#[test]
fn baseline_ratio_with_the_step_penalty() {
    // The baseline c = 5 damps more than any candidate can: every candidate
    // is worse, so the paper's penalty of 200 applies everywhere, and the
    // best is the upper bound with f = X(2)/X(5) + 200.
    let o = run(&baseline_request("baseline-step", "c=5", None));
    let best = o.result.best.as_ref().unwrap();
    let expected = amplitude_ratio(2.0, 5.0) + 200.0;
    assert_eq!(best.x, [2.0]);
    assert!(
        (best.f - expected).abs() < 1e-5,
        "f = {}, expected {expected}",
        best.f
    );
    let base = o.baseline.as_ref().unwrap()[0];
    let x5 = steady_amplitude(M, K, 5.0, A, F) / std::f64::consts::SQRT_2;
    assert!((base - x5).abs() / x5 < 1e-4, "baseline rms {base} vs {x5}");
    let json = result_json(&o);
    assert_eq!(json["settings"]["study"]["penalty"], "step:200");
    assert_eq!(json["baseline"]["overrides"]["c"], 5.0);
    let ratio = json["best"]["terms"][0]["ratio"].as_f64().unwrap();
    assert!((ratio - amplitude_ratio(2.0, 5.0)).abs() < 1e-5);
}

#[test]
fn baseline_ratio_with_the_graded_penalty() {
    let o = run(&baseline_request(
        "baseline-graded",
        "c=5",
        Some("graded:10"),
    ));
    let best = o.result.best.as_ref().unwrap();
    let r = amplitude_ratio(2.0, 5.0);
    let expected = r + 10.0 * (r - 1.0);
    assert_eq!(best.x, [2.0]);
    assert!(
        (best.f - expected).abs() < 1e-4,
        "f = {}, expected {expected}",
        best.f
    );
}

#[test]
fn baseline_ratio_without_penalty_when_candidates_beat_it() {
    // Against the default c = 0.4 most of the box is better: no penalty.
    // (Its transient decays with 2m/c = 5 s: count only t in (50, 60].)
    let mut req = baseline_request("baseline-beaten", "c=0.4", None);
    req.objective.times = SimTimes {
        stop: Some(60.0),
        settle: 50.0,
        ..SimTimes::default()
    };
    let o = run(&req);
    let best = o.result.best.as_ref().unwrap();
    let expected = amplitude_ratio(2.0, 0.4);
    assert_eq!(best.x, [2.0]);
    assert!(expected < 1.0);
    assert!(
        (best.f - expected).abs() < 1e-4,
        "f = {}, expected {expected}",
        best.f
    );
}

#[test]
fn failing_candidates_get_infinity_and_their_reasons_are_logged() {
    // With a 0.01 s internal step, RK4 diverges for m below k * 0.01^2 / 8
    // = 4.9e-4: a good part of the box fails inside fmi2DoStep.
    let mut req = request("failures", &["m=1e-4:1e-3"], &["final:rms_x"], 150);
    req.objective.sets = vec!["step=0.01".into()];
    let o = run(&req);
    assert!(o.result.counts.failed > 0);
    let best = o.result.best.as_ref().unwrap();
    assert!(best.f.is_finite() && best.x[0] > 4.9e-4, "{best:?}");
    let log = std::fs::read_to_string(o.result_path.with_file_name("failures.log")).unwrap();
    assert!(log.contains("m="), "{log}");
    assert!(log.contains("diverged"), "{log}");
    let journal = std::fs::read_to_string(&o.report.journal).unwrap();
    assert!(journal.contains(r#""f":null"#));
}

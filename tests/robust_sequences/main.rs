//! Random call sequences against the exported fmi2* functions, checked against an independent
//! model of FMI 2.0's Co-Simulation state machine.
//!
//! The model (`standard.rs`) is written from the standard (FMI 2.0.4, section 4.2.4: the state
//! diagram and the table of the functions that may be called in each state, with its footnotes
//! on which variables may be set where), not from the adapter. Each call's arguments are drawn
//! from valid and invalid choices (every value reference of every type, unknown ones, NULL
//! arrays with and without elements, bogus and freed component and FMU-state pointers, absurd
//! step sizes and wrong communication points, serialized states intact and corrupted, calls
//! after errors and after fmi2FreeInstance) and the model predicts the status. Asserted for
//! every call:
//!
//! - nothing crashes or panics (a panic inside the FMU would come back as fmi2Fatal: refused);
//! - a call the standard forbids in the current state returns fmi2Error and logs an error
//!   line naming the function;
//! - every fmi2Error from a live instance with a logger comes with such a line; an fmi2OK
//!   comes with none;
//! - the statuses of allowed calls match the prediction: the instance keeps working through
//!   what the standard allows (after an error: getting values, fmi2SetFMUstate, fmi2Reset,
//!   fmi2FreeInstance, ...);
//! - values returned with fmi2OK are written and finite (never NaN), booleans are 0 or 1;
//! - the instance's memory (allocated through the master's allocateMemory) is given back.
//!
//! At the end of every sequence a live instance must still reset, initialize and step.
//!
//! Layout: `standard.rs` the state model; `values.rs` and `strategies.rs` the values and calls
//! a sequence is drawn from; `world.rs` the instances, the model's prediction and the checks;
//! `exec.rs` one call made and checked. FMU-state pointers are tracked by address, so a run's
//! exact mix of calls also depends on how the allocator reuses memory.
//!
//! Scale: `HPIS_ROBUST_CASES` sequences (default 256), seed `HPIS_ROBUST_SEED` (default a
//! fixed one, so CI is reproducible; `random` for a fresh one). The totals are printed and
//! written to `$CARGO_TARGET_TMPDIR/robust_sequences.txt`.

#[path = "../common/mod.rs"]
mod common;

use common::{Fmu, HPIS, Status, status};
use fmi2_export::{Causality, FmiType, Initial, Kind, Model, VarInfo, Variability};
use fmi2_test_master::sys::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2FMUstate, fmi2LastSuccessfulTime,
    fmi2ModelExchange,
};
use fmi2_test_master::{Sink, alloc};
use hpis::fmi::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::{Mutex, OnceLock};

mod exec;
mod standard;
mod strategies;
mod values;
mod world;

use standard::*;
use strategies::*;
use values::*;
use world::*;

fn run_sequence(
    init: bool,
    logging: bool,
    chaos: u8,
    calls: &[Element],
) -> Result<(), TestCaseError> {
    let (allocs, frees) = alloc::counts();
    {
        let mut w = World::new(logging);
        inc(&counts().sequences);
        if init {
            for c in [
                Call::Setup {
                    tol: None,
                    start: 0.0,
                    stop: None,
                },
                Call::Enter,
                Call::Exit,
            ] {
                w.exec(&c)?;
            }
        }
        for (roll, c, seed) in calls {
            if roll < &chaos {
                w.exec(c)?;
            } else {
                inc(&counts().guided);
                let g = w.guided(*seed);
                w.exec(&g)?;
            }
        }
        w.recover()?;
    }
    let (a, f) = alloc::counts();
    let (a, f) = (a - allocs, f - frees);
    prop_assert_eq!(
        a,
        f,
        "allocateMemory called {} times, freeMemory {} times",
        a,
        f
    );
    Ok(())
}

fn env_cases(default: u32) -> u32 {
    std::env::var("HPIS_ROBUST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn runner(cases: u32) -> (TestRunner, String) {
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let (runner, seed) = common::seeded_runner(20240215, config);
    (runner, seed.to_string())
}

#[test]
fn random_call_sequences_follow_the_standard() {
    starts();
    let cases = env_cases(256);
    let (mut runner, seed) = runner(cases);
    let t0 = std::time::Instant::now();
    let result = runner.run(&sequence(), |(init, logging, chaos, calls)| {
        // A watchdog: a hang fails the test with its sequence instead of stalling CI.
        let (tx, rx) = std::sync::mpsc::channel();
        let job = (init, logging, chaos, calls.clone());
        std::thread::spawn(move || {
            let (init, logging, chaos, calls) = job;
            let _ = tx.send(run_sequence(init, logging, chaos, &calls));
        });
        match rx.recv_timeout(std::time::Duration::from_secs(60)) {
            Ok(r) => r,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => Err(TestCaseError::fail(
                format!("the sequence panicked in the test's master: {calls:?}"),
            )),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(TestCaseError::fail(format!(
                "no answer within 60 s (a hang): {calls:?}"
            ))),
        }
    });
    let c = counts();
    let summary = format!(
        "robust_sequences: seed {seed}, {cases} cases: {} sequences run (with shrinking), {} calls \
         ({} forbidden by the state machine and refused, {} on freed instances, {} on bogus \
         components), {} OK / {} Error / {} Discard, {} with more than one permitted answer; \
         {} value reads checked finite, {} steps, {} FMU-state restores, {} deserializations \
         accepted, {} corrupted byte strings refused, {} instantiations, {} recoveries; {} of the calls were picked as a well-behaved master's; {:.1} s",
        c.sequences.load(Relaxed),
        c.calls.load(Relaxed),
        c.forbidden.load(Relaxed),
        c.dead_calls.load(Relaxed),
        c.bogus_calls.load(Relaxed),
        c.ok.load(Relaxed),
        c.error.load(Relaxed),
        c.discard.load(Relaxed),
        c.either.load(Relaxed),
        c.values_checked.load(Relaxed),
        c.steps_ok.load(Relaxed),
        c.restores_ok.load(Relaxed),
        c.deserialized_ok.load(Relaxed),
        c.corrupt_refused.load(Relaxed),
        c.instantiations.load(Relaxed),
        c.recoveries.load(Relaxed),
        c.guided.load(Relaxed),
        t0.elapsed().as_secs_f64()
    );
    println!("{summary}");
    for (k, n) in histogram().lock().unwrap().iter() {
        println!("  {k} {n}");
    }
    let _ = std::fs::write(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("robust_sequences.txt"),
        format!("{summary}\n"),
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// The values the sequences treat as safe really are: each alone, and the tunables also while
/// stepping, in every layout.
#[test]
fn vetted_values_keep_the_model_healthy() {
    let outputs: Vec<u32> = vars()
        .iter()
        .filter(|v| v.causality == Causality::Output && v.kind.fmi_type() == FmiType::Real)
        .map(|v| v.vr)
        .collect();
    let healthy = |f: &Fmu, what: &str| {
        assert_eq!(
            f.run(f_time(f), f_time(f) + 1.0, 0.05),
            Status::Ok,
            "{what}: {:?}",
            f.take_log()
        );
        let y = f
            .get_real(&outputs)
            .unwrap_or_else(|s| panic!("{what}: {s:?} {:?}", f.take_log()));
        assert!(y.iter().all(|x| x.is_finite()), "{what}: {y:?}");
    };
    for (road, layout) in [(1, 1), (1, 2), (1, 3), (2, 1), (2, 2), (2, 3)] {
        for v in vars() {
            let mut cases: Vec<Val> = Vec::new();
            match (v.kind.fmi_type(), starts().get(&v.vr)) {
                (FmiType::Real, Some(Val::R(s))) => {
                    cases.extend(real_alts(v.vr, *s).into_iter().map(Val::R))
                }
                (FmiType::Integer, Some(Val::I(_))) => {
                    cases.extend(int_alts(v.vr).into_iter().map(Val::I))
                }
                (FmiType::Boolean, Some(Val::B(b))) => cases.push(Val::B(1 - b)),
                _ => {}
            }
            for x in cases {
                let what = format!("road_source {road}, layout {layout}, {} = {x:?}", v.name);
                let f = HPIS.instance("vet");
                assert_eq!(
                    f.set_integer(&[vr::LAYOUT, vr::ROAD_SOURCE], &[layout, road]),
                    Status::Ok
                );
                assert_eq!(f.setup(0.0, None), Status::Ok);
                assert_eq!(f.enter(), Status::Ok);
                let s = match x {
                    Val::R(x) => f.set_real(&[v.vr], &[x]),
                    Val::I(x) => f.set_integer(&[v.vr], &[x]),
                    Val::B(x) => f.set_boolean(&[v.vr], &[x]),
                };
                assert_eq!(s, Status::Ok, "{what}: {:?}", f.take_log());
                assert_eq!(f.exit(), Status::Ok, "{what}: {:?}", f.take_log());
                healthy(&f, &what);
                if v.variability == Variability::Tunable || v.causality == Causality::Input {
                    let g = HPIS.instance("vet-stepping");
                    assert_eq!(
                        g.set_integer(&[vr::LAYOUT, vr::ROAD_SOURCE], &[layout, road]),
                        Status::Ok
                    );
                    g.init();
                    assert_eq!(g.run(0.0, 0.5, 0.05), Status::Ok);
                    let Val::R(x) = x else { unreachable!() };
                    assert_eq!(
                        g.set_real(&[v.vr], &[x]),
                        Status::Ok,
                        "{what} while stepping: {:?}",
                        g.take_log()
                    );
                    healthy(&g, &format!("{what} while stepping"));
                }
            }
        }
    }
}

/// The current time of an initialized test instance (via fmi2LastSuccessfulTime).
fn f_time(f: &Fmu) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(
        status(unsafe { fmi2GetRealStatus(f.c(), fmi2LastSuccessfulTime, &mut t) }),
        Status::Ok
    );
    t
}

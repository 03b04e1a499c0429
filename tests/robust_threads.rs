//! Instances on threads give bit-identical results to the same runs done one
//! after another: more configurations (layouts, roads, tracks, seeds, an external road with
//! input derivatives), more threads, lockstep interleaving, FMU-state save/restore and
//! serialization handed between threads, instances that move between threads, and instance
//! churn (instantiate/free, calls on bogus handles) in parallel with the runs. Each instance
//! logs every call (logCalls, logEvents) to its own sink, and no line may reach another's.

mod common;

use common::{Fmu, HPIS, Status, status};
use fmi2_export::{Causality, FmiType, Model};
use fmi2_test_master::Options;
use fmi2_test_master::sys::fmi2Component;
use hpis::fmi::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Barrier};

// ------------------------------------------------------------------ a logging master

/// An instance that logs every call (logCalls, logEvents) to its own sink. FMI allows an
/// instance to be called from any thread, one call at a time, so it may move.
struct Inst {
    f: Fmu,
}

impl Inst {
    fn new(name: &str) -> Inst {
        let options = Options {
            logging_on: true,
            ..Options::default()
        };
        let f = HPIS
            .instance_with(name, GUID, options)
            .unwrap_or_else(|log| panic!("{name} refused: {log:?}"));
        assert_eq!(
            f.set_debug_logging(true, &[c"logCalls", c"logEvents"]),
            Status::Ok
        );
        Inst { f }
    }

    fn c(&self) -> fmi2Component {
        self.f.c()
    }

    fn configure(&self, cfg: &Config) {
        let ints = [
            vr::LAYOUT,
            vr::ROAD_CLASS,
            vr::REAR_TRACK,
            vr::SEED,
            vr::ROAD_SOURCE,
        ];
        let vals = [
            cfg.layout,
            cfg.road_class,
            cfg.rear_track,
            cfg.seed,
            cfg.road_source,
        ];
        assert_eq!(self.f.set_integer(&ints, &vals), Status::Ok);
        let reals = [vr::SPEED, vr::C1, vr::B2];
        let vals = [cfg.speed, cfg.c1, cfg.b2];
        assert_eq!(self.f.set_real(&reals, &vals), Status::Ok);
        assert_eq!(self.f.setup(cfg.start, None), Status::Ok);
        assert_eq!(self.f.enter(), Status::Ok);
        assert_eq!(self.f.exit(), Status::Ok);
    }

    /// One communication step, with the external road's input (value and slope) first.
    fn step(&self, cfg: &Config, t: f64, h: f64) {
        if cfg.road_source == 2 {
            let (z, dz) = road(t);
            let r = [vr::ZR_FRONT, vr::ZR_REAR];
            assert_eq!(self.f.set_real(&r, &[z, 0.5 * z]), Status::Ok);
            assert_eq!(
                self.f
                    .set_real_input_derivatives(&r, &[1, 1], &[dz, 0.5 * dz]),
                Status::Ok
            );
        }
        assert_eq!(self.f.do_step(t, h, false), Status::Ok);
    }

    /// Every output (Real and Integer), as bits.
    fn outputs(&self) -> Vec<u64> {
        let (reals, ints) = output_vrs();
        let y = self.f.get_real(&reals).expect("fmi2GetReal");
        let k = self.f.get_integer(&ints).expect("fmi2GetInteger");
        y.iter()
            .map(|x| x.to_bits())
            .chain(k.iter().map(|k| *k as u64))
            .collect()
    }

    fn check_no_foreign_lines(&self) {
        let name = self.f.name().to_string_lossy();
        let foreign: Vec<String> = self
            .f
            .sink()
            .lines_where(|l| l.instance != name)
            .iter()
            .map(|l| format!("{}: {}", l.instance, l.message))
            .collect();
        assert!(
            foreign.is_empty(),
            "{name}: lines of other instances: {foreign:?}"
        );
        assert!(!self.f.sink().is_empty());
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        self.check_no_foreign_lines();
    }
}

fn output_vrs() -> (Vec<u32>, Vec<u32>) {
    let of = |t: FmiType| {
        <Hpis as Model>::variables()
            .iter()
            .filter(|v| v.causality == Causality::Output && v.kind.fmi_type() == t)
            .map(|v| v.vr)
            .collect::<Vec<_>>()
    };
    (of(FmiType::Real), of(FmiType::Integer))
}

/// The external road: a smooth bump train, with its slope.
fn road(t: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * 1.3;
    (0.03 * (w * t).sin().powi(2), 0.03 * w * (2.0 * w * t).sin())
}

#[derive(Clone, Debug)]
struct Config {
    layout: i32,
    road_class: i32,
    rear_track: i32,
    seed: i32,
    road_source: i32,
    speed: f64,
    c1: f64,
    b2: f64,
    start: f64,
    h: f64,
}

/// A varied set: each layout, roads A-C, every rear track, an external road with derivatives,
/// odd communication steps and start times.
fn configs(n: usize) -> Vec<Config> {
    (0..n)
        .map(|k| {
            let k32 = k as i32;
            Config {
                layout: 1 + k32 % 3,
                road_class: 1 + (k32 / 3) % 3,
                rear_track: 1 + (k32 / 2) % 3,
                seed: 1 + 7 * k32,
                road_source: if k % 5 == 4 { 2 } else { 1 },
                speed: [10.0, 15.0, 22.5, 7.0][k % 4],
                c1: [2930.5, 1000.0, 5000.0][k % 3],
                b2: [2940.0, 500.0][k % 2],
                start: [0.0, 1.25, -3.0][k % 3],
                h: [0.01, 0.0173, 0.05, 0.005][k % 4],
            }
        })
        .collect()
}

const SPAN: f64 = 3.0;

/// The whole run of one configuration, with a state taken half-way and restored at the end
/// (which must replay the second half bit for bit), and a serialization of it.
struct Run {
    end: Vec<u64>,
    replay: Vec<u64>,
    blob: Vec<u8>,
    mid: f64,
}

fn steps(cfg: &Config, from: f64, to: f64) -> Vec<(f64, f64)> {
    let n = ((to - from) / cfg.h).round() as usize;
    (0..n)
        .map(|i| {
            let t = from + i as f64 * cfg.h;
            let next = if i + 1 == n {
                to
            } else {
                from + (i + 1) as f64 * cfg.h
            };
            (t, next - t)
        })
        .collect()
}

fn run(cfg: &Config, name: &str, barrier: Option<&Barrier>) -> Run {
    let f = Inst::new(name);
    f.configure(cfg);
    let (t0, mid, t1) = (cfg.start, cfg.start + SPAN / 2.0, cfg.start + SPAN);
    for (t, h) in steps(cfg, t0, mid) {
        f.step(cfg, t, h);
        if let Some(b) = barrier {
            b.wait();
        }
    }
    let s = f.f.get_state();
    let blob = unsafe { f.f.serialize(s) };
    for (t, h) in steps(cfg, mid, t1) {
        f.step(cfg, t, h);
    }
    let end = f.outputs();
    assert_eq!(unsafe { f.f.set_state(s) }, Status::Ok);
    for (t, h) in steps(cfg, mid, t1) {
        f.step(cfg, t, h);
    }
    let replay = f.outputs();
    Run {
        end,
        replay,
        blob,
        mid,
    }
}

/// Continues a serialized state in a fresh instance (wherever it is called).
fn resume(cfg: &Config, blob: &[u8], mid: f64, name: &str) -> Vec<u64> {
    let g = Inst::new(name);
    let s = g.f.deserialize(blob).expect("fmi2DeSerializeFMUstate");
    assert_eq!(unsafe { g.f.set_state(s) }, Status::Ok);
    for (t, h) in steps(cfg, mid, cfg.start + SPAN) {
        g.step(cfg, t, h);
    }
    g.outputs()
}

fn sequential(cfgs: &[Config]) -> Vec<Vec<u64>> {
    cfgs.iter()
        .enumerate()
        .map(|(k, c)| {
            let r = run(c, &format!("seq{k}"), None);
            assert_eq!(r.end, r.replay, "{c:?}: the restored state did not replay");
            r.end
        })
        .collect()
}

#[test]
fn many_configurations_on_many_threads_match_sequential_runs() {
    for n in [2, 8, 16] {
        let cfgs = configs(n);
        let want = sequential(&cfgs);
        let got: Vec<Run> = std::thread::scope(|s| {
            let hs: Vec<_> = cfgs
                .iter()
                .enumerate()
                .map(|(k, c)| s.spawn(move || run(c, &format!("par{k}"), None)))
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (k, r) in got.iter().enumerate() {
            assert_eq!(r.end, want[k], "{n} threads, {:?}", cfgs[k]);
            assert_eq!(r.replay, want[k], "{n} threads, replay, {:?}", cfgs[k]);
        }
        // Distinct configurations give distinct runs (the comparison is not vacuous).
        assert_ne!(want[0], want[1]);
    }
}

/// All threads step in lockstep (a barrier after every communication step), so that their
/// calls interleave as finely as possible.
#[test]
fn lockstep_threads_match_sequential_runs() {
    let n = 6;
    // The same step count for all: one communication step size.
    let cfgs: Vec<Config> = configs(n)
        .into_iter()
        .map(|c| Config { h: 0.01, ..c })
        .collect();
    let want = sequential(&cfgs);
    let barrier = Barrier::new(n);
    let got: Vec<Vec<u64>> = std::thread::scope(|s| {
        let b = &barrier;
        let hs: Vec<_> = cfgs
            .iter()
            .enumerate()
            .map(|(k, c)| s.spawn(move || run(c, &format!("lock{k}"), Some(b)).end))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(got, want);
}

/// Serialized states handed to other threads (each resumes another thread's run), and
/// instances that are created on one thread, stepped on a second and freed on a third.
#[test]
fn states_and_instances_move_between_threads() {
    let n = 8;
    let cfgs = configs(n);
    let want = sequential(&cfgs);
    let runs: Vec<Run> = std::thread::scope(|s| {
        let hs: Vec<_> = cfgs
            .iter()
            .enumerate()
            .map(|(k, c)| s.spawn(move || run(c, &format!("save{k}"), None)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    // Thread k resumes the state of run (k + 1) % n.
    let resumed: Vec<Vec<u64>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..n)
            .map(|k| {
                let j = (k + 1) % n;
                let (c, r) = (&cfgs[j], &runs[j]);
                s.spawn(move || resume(c, &r.blob, r.mid, &format!("resume{k}")))
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for k in 0..n {
        assert_eq!(
            resumed[k],
            want[(k + 1) % n],
            "resumed state of run {}",
            (k + 1) % n
        );
    }
    // Moving instances: create here, step there, free elsewhere.
    let cfg = cfgs[2].clone();
    let inst = std::thread::spawn({
        let cfg = cfg.clone();
        move || {
            let f = Inst::new("mover");
            f.configure(&cfg);
            f
        }
    })
    .join()
    .unwrap();
    let (inst, out) = std::thread::spawn(move || {
        for (t, h) in steps(&cfg, cfg.start, cfg.start + SPAN) {
            inst.step(&cfg, t, h);
        }
        let o = inst.outputs();
        (inst, o)
    })
    .join()
    .unwrap();
    assert_eq!(out, want[2]);
    std::thread::spawn(move || drop(inst)).join().unwrap();
}

/// While runs go on, other threads instantiate and free instances as fast as they can, take
/// and free states, and call functions on freed and bogus handles.
#[test]
fn instance_churn_in_parallel_does_not_disturb_the_runs() {
    let n = 4;
    let cfgs = configs(n);
    let want = sequential(&cfgs);
    let stop = Arc::new(AtomicBool::new(false));
    let churned = Arc::new(AtomicU64::new(0));
    let got: Vec<Vec<u64>> = std::thread::scope(|s| {
        for w in 0..2 {
            let (stop, churned) = (stop.clone(), churned.clone());
            s.spawn(move || {
                let mut stale = Vec::new();
                while !stop.load(Ordering::Relaxed) {
                    let f = Inst::new(&format!("churn{w}"));
                    let mut st = f.f.get_state();
                    assert_eq!(unsafe { f.f.free_state(&mut st) }, Status::Ok);
                    stale.push(f.c());
                    drop(f);
                    for c in stale.iter().rev().take(4) {
                        assert_eq!(
                            status(unsafe { fmi2DoStep(*c, 0.0, 0.01, 0) }),
                            Status::Error
                        );
                        assert_eq!(status(unsafe { fmi2Reset(*c) }), Status::Error);
                    }
                    for bogus in [0usize, 1, 0xdead_beef, usize::MAX] {
                        assert_eq!(
                            status(unsafe { fmi2Terminate(bogus as fmi2Component) }),
                            Status::Error
                        );
                    }
                    churned.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
        // The runs start once the churn is going.
        let since = std::time::Instant::now();
        while churned.load(Ordering::Relaxed) < 20 && since.elapsed().as_secs() < 30 {
            std::thread::yield_now();
        }
        let hs: Vec<_> = cfgs
            .iter()
            .enumerate()
            .map(|(k, c)| s.spawn(move || run(c, &format!("busy{k}"), None).end))
            .collect();
        let got = hs.into_iter().map(|h| h.join().unwrap()).collect();
        stop.store(true, Ordering::Relaxed);
        got
    });
    assert_eq!(got, want);
    let c = churned.load(Ordering::Relaxed);
    println!("robust_threads: {c} instantiate/free cycles ran beside the {n} runs");
    assert!(c > 10, "the churn did not run: {c}");
}

//! Issue 4, part 4: instances on threads give bit-identical results to the same runs done one
//! after another: more configurations (layouts, roads, tracks, seeds, an external road with
//! input derivatives), more threads, lockstep interleaving, FMU-state save/restore and
//! serialization handed between threads, instances that move between threads, and instance
//! churn (instantiate/free, calls on bogus handles) in parallel with the runs. Each instance
//! logs every call (logCalls, logEvents) to its own sink, and no line may reach another's.

use hpis::binding::{GUID, Hpis, vr};
use hpis::fmi2::abi::*;
use hpis::fmi2::model::Model;
use hpis::fmi2::types::{
    CO_SIMULATION, CallbackFunctions, Component, FmuStatePtr, LoggerFn, Status,
};
use hpis::fmi2::vars::{Causality, FmiType};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Barrier, Mutex};

// ------------------------------------------------------------------ a logging master

/// One instance's log: its name, its lines, and lines that arrived with another name.
struct Sink {
    name: CString,
    lines: AtomicU64,
    foreign: Mutex<Vec<String>>,
}

/// The variadic logger, received as a non-variadic function (see tests/common/mod.rs: every
/// log call of this FMU passes exactly one variadic argument, which the x86-64 System V and
/// AArch64 ABIs place where a sixth pointer argument goes).
unsafe extern "C" fn log(
    env: *mut c_void,
    name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let sink = unsafe { &*(env as *const Sink) };
    assert_eq!(unsafe { CStr::from_ptr(format) }, c"%s");
    let name = unsafe { CStr::from_ptr(name) };
    sink.lines.fetch_add(1, Ordering::Relaxed);
    if name != sink.name.as_c_str() {
        let msg = unsafe { CStr::from_ptr(message) }.to_string_lossy();
        sink.foreign
            .lock()
            .unwrap()
            .push(format!("{}: {msg}", name.to_string_lossy()));
    }
}

unsafe extern "C" fn calloc_(n: usize, s: usize) -> *mut c_void {
    unsafe { libc::calloc(n, s) }
}
unsafe extern "C" fn free_(p: *mut c_void) {
    unsafe { libc::free(p) }
}

/// An instance with its sink. FMI allows an instance to be called from any thread, one call at
/// a time: `Send` so that it can move.
struct Inst {
    c: Component,
    sink: Box<Sink>,
}
unsafe impl Send for Inst {}

impl Inst {
    fn new(name: &str) -> Inst {
        let sink = Box::new(Sink {
            name: CString::new(name).unwrap(),
            lines: AtomicU64::new(0),
            foreign: Mutex::new(Vec::new()),
        });
        let cb = CallbackFunctions {
            logger: Some(unsafe { std::mem::transmute::<*const (), LoggerFn>(log as *const ()) }),
            allocate_memory: Some(calloc_),
            free_memory: Some(free_),
            step_finished: None,
            component_environment: &*sink as *const Sink as *mut c_void,
        };
        let guid = CString::new(GUID).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                sink.name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                1,
            )
        };
        assert!(!c.is_null());
        let cats = [c"logCalls".as_ptr(), c"logEvents".as_ptr()];
        assert_eq!(
            unsafe { fmi2SetDebugLogging(c, 1, 2, cats.as_ptr()) },
            Status::Ok
        );
        Inst { c, sink }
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
        assert_eq!(
            unsafe { fmi2SetInteger(self.c, ints.as_ptr(), 5, vals.as_ptr()) },
            Status::Ok
        );
        let reals = [vr::SPEED, vr::C1, vr::B2];
        let vals = [cfg.speed, cfg.c1, cfg.b2];
        assert_eq!(
            unsafe { fmi2SetReal(self.c, reals.as_ptr(), 3, vals.as_ptr()) },
            Status::Ok
        );
        assert_eq!(
            fmi2SetupExperiment(self.c, 0, 0.0, cfg.start, 0, 0.0),
            Status::Ok
        );
        assert_eq!(fmi2EnterInitializationMode(self.c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(self.c), Status::Ok);
    }

    /// One communication step, with the external road's input (value and slope) first.
    fn step(&self, cfg: &Config, t: f64, h: f64) {
        if cfg.road_source == 2 {
            let (z, dz) = road(t);
            let r = [vr::ZR_FRONT, vr::ZR_REAR];
            assert_eq!(
                unsafe { fmi2SetReal(self.c, r.as_ptr(), 2, [z, 0.5 * z].as_ptr()) },
                Status::Ok
            );
            assert_eq!(
                unsafe {
                    fmi2SetRealInputDerivatives(
                        self.c,
                        r.as_ptr(),
                        2,
                        [1, 1].as_ptr(),
                        [dz, 0.5 * dz].as_ptr(),
                    )
                },
                Status::Ok
            );
        }
        assert_eq!(fmi2DoStep(self.c, t, h, 0), Status::Ok);
    }

    /// Every output (Real and Integer), as bits.
    fn outputs(&self) -> Vec<u64> {
        let (reals, ints) = output_vrs();
        let mut y = vec![0.0; reals.len()];
        assert_eq!(
            unsafe { fmi2GetReal(self.c, reals.as_ptr(), reals.len(), y.as_mut_ptr()) },
            Status::Ok
        );
        let mut k = vec![0; ints.len()];
        assert_eq!(
            unsafe { fmi2GetInteger(self.c, ints.as_ptr(), ints.len(), k.as_mut_ptr()) },
            Status::Ok
        );
        y.iter()
            .map(|x| x.to_bits())
            .chain(k.iter().map(|k| *k as u64))
            .collect()
    }

    fn get_state(&self) -> FmuStatePtr {
        let mut s = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, Status::Ok);
        s
    }

    fn serialize(&self, s: FmuStatePtr) -> Vec<u8> {
        let mut n = 0;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) },
            Status::Ok
        );
        let mut b = vec![0u8; n];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, b.as_mut_ptr() as *mut c_char, n) },
            Status::Ok
        );
        b
    }

    fn deserialize(&self, b: &[u8]) -> FmuStatePtr {
        let mut s = std::ptr::null_mut();
        assert_eq!(
            unsafe {
                fmi2DeSerializeFMUstate(self.c, b.as_ptr() as *const c_char, b.len(), &mut s)
            },
            Status::Ok
        );
        s
    }

    fn check_no_foreign_lines(&self) {
        let f = self.sink.foreign.lock().unwrap();
        assert!(
            f.is_empty(),
            "{}: lines of other instances: {f:?}",
            self.sink.name.to_string_lossy()
        );
        assert!(self.sink.lines.load(Ordering::Relaxed) > 0);
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        self.check_no_foreign_lines();
        unsafe { fmi2FreeInstance(self.c) };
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
    let s = f.get_state();
    let blob = f.serialize(s);
    for (t, h) in steps(cfg, mid, t1) {
        f.step(cfg, t, h);
    }
    let end = f.outputs();
    assert_eq!(fmi2SetFMUstate(f.c, s), Status::Ok);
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
    let s = g.deserialize(blob);
    assert_eq!(fmi2SetFMUstate(g.c, s), Status::Ok);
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
                    let st = f.get_state();
                    let mut st2 = st;
                    assert_eq!(unsafe { fmi2FreeFMUstate(f.c, &mut st2) }, Status::Ok);
                    stale.push(f.c);
                    drop(f);
                    for c in stale.iter().rev().take(4) {
                        assert_eq!(fmi2DoStep(*c, 0.0, 0.01, 0), Status::Error);
                        assert_eq!(fmi2Reset(*c), Status::Error);
                    }
                    for bogus in [0usize, 1, 0xdead_beef, usize::MAX] {
                        assert_eq!(fmi2Terminate(bogus as Component), Status::Error);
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

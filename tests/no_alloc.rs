//! fmi2DoStep does no heap allocation in steady state, nor do fmi2SetReal and
//! fmi2SetRealInputDerivatives on the inputs a master sets before each step.
//!
//! A counting `#[global_allocator]` (it covers the FMU's Rust code: the test binary links the
//! crate) counts the allocations made on this thread while armed; the exported fmi2* functions
//! are called in-process as an importer would (the test master, see `common`), logging off.
//! Each case warms up past `t_settle` (the RMS accumulation starts there, a step is split at
//! it), then steps on. A failing case prints where the first allocations came from.

mod common;

use common::{HPIS, Status, rms};
use hpis::fmi::vr;
use std::alloc::{GlobalAlloc, Layout as AllocLayout, System};
use std::cell::{Cell, RefCell};

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static IN_HOOK: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
    static TRACES: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

/// How many allocations get a backtrace.
const TRACED: usize = 3;

impl Counting {
    fn note(size: usize) {
        let armed = ARMED.try_with(Cell::get).unwrap_or(false);
        if !armed || IN_HOOK.try_with(Cell::get).unwrap_or(true) {
            return;
        }
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        let _ = BYTES.try_with(|c| c.set(c.get() + size as u64));
        // Where from: a backtrace of the first few (its own allocations are not counted).
        let _ = IN_HOOK.try_with(|h| h.set(true));
        let _ = TRACES.try_with(|t| {
            if let Ok(mut t) = t.try_borrow_mut()
                && t.len() < TRACED
            {
                let bt = std::backtrace::Backtrace::force_capture();
                t.push(format!("allocation of {size} bytes:\n{bt}"));
            }
        });
        let _ = IN_HOOK.try_with(|h| h.set(false));
    }
}

// SAFETY: forwards to the system allocator; the bookkeeping touches only const-initialised
// thread-locals (no allocation, no destructor) and, re-entrancy-guarded, a backtrace.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: AllocLayout) -> *mut u8 {
        Self::note(layout.size());
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: AllocLayout) -> *mut u8 {
        Self::note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: AllocLayout, new_size: usize) -> *mut u8 {
        Self::note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: AllocLayout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread (and backtraces of the first few).
fn allocations_in(f: impl FnOnce()) -> (u64, u64, Vec<String>) {
    COUNT.with(|c| c.set(0));
    BYTES.with(|c| c.set(0));
    TRACES.with(|t| t.borrow_mut().clear());
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    (
        COUNT.with(Cell::get),
        BYTES.with(Cell::get),
        TRACES.with(|t| std::mem::take(&mut *t.borrow_mut())),
    )
}

struct Case {
    layout: i32,
    comm: f64,
    road_ds: Option<f64>,
    /// The stop time given to fmi2SetupExperiment: with one, the road is read from the
    /// process's shared sequence.
    stop: Option<f64>,
}

/// Sets one case up, steps to `t_warm`, then counts the allocations of `n` more steps.
fn count(case: &Case, t_warm: f64, n: usize) -> (u64, u64, Vec<String>) {
    let fmu = HPIS.instance("no_alloc");
    assert_eq!(fmu.set_integer(&[vr::LAYOUT], &[case.layout]), Status::Ok);
    if let Some(ds) = case.road_ds {
        assert_eq!(fmu.set_real(&[vr::ROAD_DS], &[ds]), Status::Ok);
    }
    assert_eq!(fmu.setup(0.0, case.stop), Status::Ok);
    assert_eq!(fmu.enter(), Status::Ok);
    assert_eq!(fmu.exit(), Status::Ok);
    assert_eq!(
        fmu.run(0.0, t_warm, case.comm),
        Status::Ok,
        "{:?}",
        fmu.take_log()
    );
    let h = case.comm;
    let mut t = t_warm;
    let mut status = Vec::with_capacity(n);
    let counted = allocations_in(|| {
        for k in 0..n {
            let next = t_warm + (k + 1) as f64 * h;
            status.push(fmu.step(t, next - t));
            t = next;
        }
    });
    assert!(
        status.iter().all(|s| *s == Status::Ok),
        "a step failed: {:?}",
        fmu.take_log()
    );
    // The run really went on: the RMS outputs are there.
    assert!(rms(&fmu).iter().all(|r| r.is_finite() && *r > 0.0));
    assert!(
        fmu.take_log().is_empty(),
        "logging is off: no line expected"
    );
    counted
}

fn check(cases: &[Case]) {
    let mut failures = Vec::new();
    for c in cases {
        let (n, bytes, traces) = count(c, 3.0, 500);
        if n > 0 {
            failures.push(format!(
                "layout {} at {} s communication steps{}{}: {n} allocations ({bytes} bytes) in 500 \
                 fmi2DoStep calls; the first ones:\n{}",
                c.layout,
                c.comm,
                c.road_ds
                    .map_or(String::new(), |d| format!(", road_ds {d}")),
                c.stop.map_or(String::new(), |s| format!(", stop time {s}")),
                traces.join("\n")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_counting_allocator_sees_allocations() {
    let (n, bytes, _) = allocations_in(|| {
        std::hint::black_box(vec![0u8; 100]);
    });
    assert_eq!(n, 1);
    assert_eq!(bytes, 100);
}

#[test]
fn the_counting_allocator_sees_the_fmus_own_allocations() {
    // fmi2ExitInitializationMode builds the simulation (its road buffer is a Vec): if this
    // count were 0, the allocator would not be watching the FMU's code.
    let fmu = HPIS.instance("no_alloc");
    assert_eq!(fmu.setup(0.0, None), Status::Ok);
    assert_eq!(fmu.enter(), Status::Ok);
    let (n, _, _) = allocations_in(|| {
        assert_eq!(fmu.exit(), Status::Ok);
    });
    assert!(n > 0, "no allocation seen in fmi2ExitInitializationMode");
}

#[test]
fn do_step_does_not_allocate_at_10_ms_steps() {
    check(&[
        // 1 ms: inside the 5 ms steps, from the step computed ahead.
        Case {
            layout: 3,
            comm: 0.001,
            road_ds: None,
            stop: None,
        },
        Case {
            layout: 1,
            comm: 0.01,
            road_ds: None,
            stop: None,
        },
        Case {
            layout: 2,
            comm: 0.01,
            road_ds: None,
            stop: None,
        },
        Case {
            layout: 3,
            comm: 0.01,
            road_ds: None,
            stop: None,
        },
        // The kernel's road (10 times as many samples per step).
        Case {
            layout: 3,
            comm: 0.01,
            road_ds: Some(0.0025),
            stop: None,
        },
        // The same with a stop time: the road comes from the shared sequence.
        Case {
            layout: 3,
            comm: 0.01,
            road_ds: Some(0.0025),
            stop: Some(8.0),
        },
        Case {
            layout: 2,
            comm: 0.01,
            road_ds: None,
            stop: Some(8.0),
        },
    ]);
}

#[test]
fn do_step_does_not_allocate_when_steps_split_the_internal_step() {
    // 1 ms communication steps against dt = 5 ms: every call ends inside an internal step.
    check(&[
        Case {
            layout: 1,
            comm: 0.001,
            road_ds: None,
            stop: None,
        },
        Case {
            layout: 2,
            comm: 0.001,
            road_ds: None,
            stop: None,
        },
        Case {
            layout: 3,
            comm: 0.001,
            road_ds: None,
            stop: None,
        },
    ]);
}

#[test]
fn a_master_passing_the_road_on_does_not_allocate() {
    // The external road at 1 ms against dt = 5 ms: before each step the inputs and their
    // slopes are set (fmi2SetReal, fmi2SetRealInputDerivatives), and each step is split.
    let mut failures = Vec::new();
    for layout in [1, 2, 3] {
        let fmu = HPIS.instance("no_alloc");
        assert_eq!(fmu.set_integer(&[vr::LAYOUT], &[layout]), Status::Ok);
        assert_eq!(fmu.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
        assert_eq!(fmu.setup(0.0, None), Status::Ok);
        assert_eq!(fmu.enter(), Status::Ok);
        assert_eq!(fmu.exit(), Status::Ok);
        let zr = [vr::ZR_FRONT, vr::ZR_REAR];
        let road = |t: f64| {
            let w = 2.0 * std::f64::consts::PI * 1.3;
            (
                [0.01 * (w * t).sin(), 0.01 * (w * (t - 0.36)).sin()],
                [0.01 * w * (w * t).cos(), 0.01 * w * (w * (t - 0.36)).cos()],
            )
        };
        let h = 0.001;
        let mut step = |k: usize| {
            let t = k as f64 * h;
            let (z, dz) = road(t);
            [
                fmu.set_real(&zr, &z),
                fmu.set_real_input_derivatives(&zr, &[1, 1], &dz),
                fmu.step(t, (k + 1) as f64 * h - t),
            ]
        };
        // Past t_settle (3 s), then 500 steps counted.
        let warm: Vec<[Status; 3]> = (0..3000).map(&mut step).collect();
        assert!(
            warm.iter().flatten().all(|s| *s == Status::Ok),
            "{:?}",
            fmu.take_log()
        );
        let mut statuses = Vec::with_capacity(500);
        let (n, bytes, traces) = allocations_in(|| {
            for k in 3000..3500 {
                statuses.push(step(k));
            }
        });
        assert!(
            statuses.iter().flatten().all(|s| *s == Status::Ok),
            "{:?}",
            fmu.take_log()
        );
        assert!(rms(&fmu).iter().all(|r| r.is_finite() && *r > 0.0));
        if n > 0 {
            failures.push(format!(
                "layout {layout}: {n} allocations ({bytes} bytes) in 500 steps with their inputs; \
                 the first ones:\n{}",
                traces.join("\n")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

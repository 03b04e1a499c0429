//! `hpis-bench`: the Rust half of `cargo xtask bench` (issue 5).
//!
//! It times, in CPU seconds (`clock_gettime(CLOCK_PROCESS_CPUTIME_ID)`, best of several
//! repetitions), the native model stepped through its Rust API (`hpis::Simulation`) and the
//! `.fmu` driven through its C ABI by the importer (`hpis_anneal::fmi`), and writes every
//! measurement, with its six RMS values, as JSON. `cargo xtask bench` turns that file, the C
//! kernel's output and the Python script's into BENCHMARKS.md.
//!
//! ```text
//! hpis-bench run --fmu target/bench/hpis.fmu --out target/bench/rust.json [--t 600] [--quick]
//!                [--scipy-t 20] [--threads-t 60]
//! hpis-bench profile [--layout S2] [--road default|kernel] [--dt 0.005] [--t 600]
//!                    [--fmu FILE [--comm 0.01]]
//! ```
//!
//! Roads: `default` is the FMU's own (class B, 10 m/s, `road_ds` = 2.5 cm); `kernel` is the
//! road of `shared/bench/hpis_ck.c` (`road_ds` = 2.5 mm, i.e. its 0.25 ms time grid at 10 m/s,
//! same generator and seed) with the kernel's `m3 = 2*A1*P0/g` and `J = m3*a*b`.

use hpis::{Inputs, Layout, Params, Simulation};
use hpis_anneal::fmi::{self, Fmu, Instance, SimSpec, Value};
use serde_json::{Value as Json, json};
use std::sync::{Arc, Barrier};
use std::time::Instant;

const RMS_NAMES: [&str; 6] = [
    "rms_body_acc",
    "rms_pitch_acc",
    "rms_sws_front",
    "rms_sws_rear",
    "rms_dtl_front",
    "rms_dtl_rear",
];

const LAYOUTS: [Layout; 3] = [Layout::S0, Layout::S1, Layout::S2];

type Rms = [f64; 6];

// ------------------------------------------------------------------------------- clocks

fn clock(id: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid out-pointer; both clock ids exist on Linux.
    unsafe { libc::clock_gettime(id, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU time of the whole process [s].
fn process_cpu() -> f64 {
    clock(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time of the calling thread [s].
fn thread_cpu() -> f64 {
    clock(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// Busy CPU seconds of the whole machine so far (/proc/stat), for the load of other processes.
fn machine_busy() -> f64 {
    let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let Some(line) = stat.lines().find(|l| l.starts_with("cpu ")) else {
        return 0.0;
    };
    // user nice system idle iowait irq softirq steal
    let busy: f64 = line
        .split_whitespace()
        .skip(1)
        .take(8)
        .enumerate()
        .filter(|(i, _)| *i != 3 && *i != 4)
        .filter_map(|(_, x)| x.parse::<f64>().ok())
        .sum();
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
    busy / hz
}

/// Measures how many cores other processes use while `f` runs.
struct LoadMeter {
    busy: f64,
    own: f64,
    wall: Instant,
}

impl LoadMeter {
    fn start() -> LoadMeter {
        LoadMeter {
            busy: machine_busy(),
            own: process_cpu(),
            wall: Instant::now(),
        }
    }

    /// Cores used by other processes since `start`.
    fn others(&self) -> f64 {
        let wall = self.wall.elapsed().as_secs_f64();
        if wall <= 0.0 {
            return 0.0;
        }
        (((machine_busy() - self.busy) - (process_cpu() - self.own)) / wall).max(0.0)
    }
}

// ------------------------------------------------------------------------------- set-up

#[derive(Clone, Copy, Debug, PartialEq)]
enum Road {
    Default,
    Kernel,
}

impl Road {
    fn name(self) -> &'static str {
        match self {
            Road::Default => "default",
            Road::Kernel => "kernel",
        }
    }
}

/// The kernel's sprung mass and pitch inertia (`hpis_ck.c`: m3 = F0*(a+b)/(g*b), J = m3*a*b).
fn kernel_mass(p: &Params) -> (f64, f64) {
    let m3 = p.A1 * p.P0 * (p.a + p.b) / (p.g * p.b);
    (m3, m3 * p.a * p.b)
}

fn params(layout: Layout, road: Road, dt: f64) -> Params {
    let mut p = Params {
        layout,
        dt,
        ..Params::default()
    };
    if road == Road::Kernel {
        p.road_ds = 0.0025;
        (p.m3, p.J) = kernel_mass(&p);
    }
    p
}

fn layout_name(l: Layout) -> &'static str {
    l.name()
}

fn parse_layout(s: &str) -> Result<Layout, String> {
    match s {
        "S0" => Ok(Layout::S0),
        "S1" => Ok(Layout::S1),
        "S2" => Ok(Layout::S2),
        _ => Err(format!("layout {s:?}: S0, S1 or S2")),
    }
}

// ------------------------------------------------------------------------------- one run

/// One native run from `Simulation::new` to the RMS values: (CPU s, RMS). Not inlined: the
/// profiles collect inside it only (`valgrind --toggle-collect=*native_once*`).
#[inline(never)]
fn native_once(layout: Layout, road: Road, dt: f64, t_end: f64) -> Result<(f64, Rms), String> {
    let p = params(layout, road, dt);
    let c0 = process_cpu();
    let mut sim = Simulation::new(p, 0.0, &Inputs::default()).map_err(|e| e.to_string())?;
    sim.advance(t_end, &mut |_| {}).map_err(|e| e.to_string())?;
    let rms = sim.rms().rms();
    let c = process_cpu() - c0;
    std::hint::black_box(&sim);
    Ok((c, rms))
}

/// Value references of what the benchmark sets and reads, resolved by name from the XML.
struct Refs {
    layout: u32,
    dt: u32,
    road_ds: u32,
    m3: u32,
    j: u32,
    rms: [u32; 6],
}

impl Refs {
    fn new(fmu: &Fmu) -> Result<Refs, String> {
        let vr = |n: &str| fmu.value_reference(n).map_err(|e| e.to_string());
        let mut rms = [0; 6];
        for (r, n) in rms.iter_mut().zip(RMS_NAMES) {
            *r = vr(n)?;
        }
        Ok(Refs {
            layout: vr("layout")?,
            dt: vr("dt")?,
            road_ds: vr("road_ds")?,
            m3: vr("m3")?,
            j: vr("J")?,
            rms,
        })
    }
}

/// Sets an instance up for one run (parameters, then initialization).
fn fmu_init(inst: &Instance, refs: &Refs, p: &Params, t_end: f64) -> Result<(), fmi::Error> {
    inst.set_integer(&[refs.layout], &[p.layout.value()])?;
    inst.set_real(
        &[refs.dt, refs.road_ds, refs.m3, refs.j],
        &[p.dt, p.road_ds, p.m3, p.J],
    )?;
    inst.setup_experiment(None, 0.0, Some(t_end))?;
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode()
}

/// Steps from 0 to `t_end` by `comm` (the last step shorter if needed), as a master does.
fn fmu_steps(inst: &Instance, comm: f64, t_end: f64) -> Result<u64, fmi::Error> {
    let n = (t_end / comm - 1e-9).ceil().max(0.0) as u64;
    let mut t = 0.0;
    for k in 0..n {
        let next = if k + 1 == n {
            t_end
        } else {
            (k + 1) as f64 * comm
        };
        inst.do_step(t, next - t)?;
        t = next;
    }
    Ok(n)
}

/// One run of the .fmu through the importer, from fmi2Instantiate to fmi2FreeInstance. Not
/// inlined: the profiles collect inside it only (`valgrind --toggle-collect=*fmu_once*`).
#[inline(never)]
fn fmu_once(
    fmu: &Arc<Fmu>,
    refs: &Refs,
    layout: Layout,
    road: Road,
    dt: f64,
    comm: f64,
    t_end: f64,
) -> Result<(f64, Rms), String> {
    let p = params(layout, road, dt);
    let err = |e: fmi::Error| e.to_string();
    let c0 = process_cpu();
    let inst = fmu.instantiate("bench", false).map_err(err)?;
    fmu_init(&inst, refs, &p, t_end).map_err(err)?;
    fmu_steps(&inst, comm, t_end).map_err(err)?;
    let mut rms = [0.0; 6];
    inst.get_real_into(&refs.rms, &mut rms).map_err(err)?;
    inst.terminate().map_err(err)?;
    drop(inst);
    Ok((process_cpu() - c0, rms))
}

// ------------------------------------------------------------------------------- records

/// Best of the repetitions; the RMS values must agree bit for bit between them.
struct Timed {
    cpu: Vec<f64>,
    rms: Rms,
}

impl Timed {
    fn best(&self) -> f64 {
        self.cpu.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

fn repeat(reps: usize, mut f: impl FnMut() -> Result<(f64, Rms), String>) -> Result<Timed, String> {
    let mut out = Timed {
        cpu: Vec::new(),
        rms: [0.0; 6],
    };
    for r in 0..reps.max(1) {
        let (c, rms) = f()?;
        if r > 0 && rms != out.rms {
            return Err(format!(
                "repetitions disagree: {rms:?} vs {:?} (the run is not deterministic)",
                out.rms
            ));
        }
        out.rms = rms;
        out.cpu.push(c);
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn record(
    section: &str,
    kind: &str,
    layout: Layout,
    road: Road,
    dt: f64,
    comm: Option<f64>,
    t_end: f64,
    r: &Result<Timed, String>,
) -> Json {
    let mut j = json!({
        "section": section,
        "kind": kind,
        "layout": layout_name(layout),
        "road": road.name(),
        "dt": dt,
        "comm": comm,
        "t_end": t_end,
    });
    match r {
        Ok(t) => {
            j["cpu"] = json!(t.best());
            j["cpu_all"] = json!(t.cpu);
            j["rms"] = json!(t.rms);
            j["rate"] = json!(t_end / t.best());
        }
        Err(e) => j["error"] = json!(e),
    }
    j
}

fn progress(j: &Json) {
    let f = |k: &str| j[k].as_f64().map_or("-".to_string(), |v| format!("{v}"));
    if let Some(e) = j["error"].as_str() {
        eprintln!(
            "  {:<9} {:<6} {} {:<7} dt={} comm={} T={}: {e}",
            j["section"].as_str().unwrap_or(""),
            j["kind"].as_str().unwrap_or(""),
            j["layout"].as_str().unwrap_or(""),
            j["road"].as_str().unwrap_or(""),
            f("dt"),
            f("comm"),
            f("t_end"),
        );
    } else {
        eprintln!(
            "  {:<9} {:<6} {} {:<7} dt={} comm={} T={}: {:.4} s CPU, {:.0} sim-s/CPU-s",
            j["section"].as_str().unwrap_or(""),
            j["kind"].as_str().unwrap_or(""),
            j["layout"].as_str().unwrap_or(""),
            j["road"].as_str().unwrap_or(""),
            f("dt"),
            f("comm"),
            f("t_end"),
            j["cpu"].as_f64().unwrap_or(f64::NAN),
            j["rate"].as_f64().unwrap_or(f64::NAN),
        );
    }
}

// ------------------------------------------------------------------------------- threads

/// One evaluation as the annealer's worker makes it: `fmi::run` on a reused instance
/// (fmi2Reset between runs), the four ISD parameters set, the six RMS values read by name.
fn evaluation_spec(t_end: f64, k: usize) -> SimSpec {
    // Slightly different candidates, as an optimiser would send.
    let s = 1.0 + 0.01 * (k % 7) as f64;
    SimSpec::new()
        .start(0.0)
        .stop(t_end)
        .step(0.01)
        .set("layout", Value::Integer(Layout::S2.value()))
        .set("b1", 2785.9 * s)
        .set("b2", 2940.0 * s)
        .set("c1", 2930.5 / s)
        .set("c2", 2800.0 / s)
        .outputs(RMS_NAMES)
}

struct ThreadRun {
    wall: f64,
    cpu_per_thread: Vec<f64>,
    evals_per_thread: usize,
}

fn fmu_evals_on_threads(
    fmu: &Arc<Fmu>,
    threads: usize,
    evals: usize,
    t_end: f64,
) -> Result<ThreadRun, String> {
    let barrier = Barrier::new(threads);
    let results: Vec<Result<(f64, f64, f64), String>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|i| {
                let fmu = Arc::clone(fmu);
                let barrier = &barrier;
                s.spawn(move || -> Result<(f64, f64, f64), String> {
                    let inst = fmu
                        .instantiate(&format!("worker{i}"), false)
                        .map_err(|e| e.to_string())?;
                    barrier.wait();
                    let (w0, c0) = (Instant::now(), thread_cpu());
                    for k in 0..evals {
                        if k > 0 {
                            inst.reset().map_err(|e| e.to_string())?;
                        }
                        let r = fmi::run(&inst, &evaluation_spec(t_end, k))
                            .map_err(|e| e.to_string())?;
                        std::hint::black_box(r);
                    }
                    let wall = w0.elapsed().as_secs_f64();
                    Ok((wall, thread_cpu() - c0, 0.0))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err("a worker panicked".into())))
            .collect()
    });
    let mut wall: f64 = 0.0;
    let mut cpus = Vec::new();
    for r in results {
        let (w, c, _) = r?;
        wall = wall.max(w);
        cpus.push(c);
    }
    Ok(ThreadRun {
        wall,
        cpu_per_thread: cpus,
        evals_per_thread: evals,
    })
}

fn native_evals_on_threads(threads: usize, evals: usize, t_end: f64) -> Result<ThreadRun, String> {
    let barrier = Barrier::new(threads);
    let results: Vec<Result<(f64, f64), String>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                let barrier = &barrier;
                s.spawn(move || -> Result<(f64, f64), String> {
                    barrier.wait();
                    let (w0, c0) = (Instant::now(), thread_cpu());
                    for _ in 0..evals {
                        let p = params(Layout::S2, Road::Default, 0.005);
                        let mut sim = Simulation::new(p, 0.0, &Inputs::default())
                            .map_err(|e| e.to_string())?;
                        sim.advance(t_end, &mut |_| {}).map_err(|e| e.to_string())?;
                        std::hint::black_box(sim.rms().rms());
                    }
                    Ok((w0.elapsed().as_secs_f64(), thread_cpu() - c0))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err("a worker panicked".into())))
            .collect()
    });
    let mut wall: f64 = 0.0;
    let mut cpus = Vec::new();
    for r in results {
        let (w, c) = r?;
        wall = wall.max(w);
        cpus.push(c);
    }
    Ok(ThreadRun {
        wall,
        cpu_per_thread: cpus,
        evals_per_thread: evals,
    })
}

fn thread_json(
    kind: &str,
    threads: usize,
    t_end: f64,
    r: &Result<ThreadRun, String>,
    others: f64,
) -> Json {
    let mut j = json!({"kind": kind, "threads": threads, "t_end": t_end, "others": others});
    match r {
        Ok(r) => {
            let evals = r.evals_per_thread * threads;
            j["cores_obtained"] = json!(r.cpu_per_thread.iter().sum::<f64>() / r.wall);
            j["evals"] = json!(evals);
            j["wall"] = json!(r.wall);
            j["cpu_per_thread"] = json!(r.cpu_per_thread);
            j["evals_per_wall_s"] = json!(evals as f64 / r.wall);
            j["sim_s_per_wall_s"] = json!(evals as f64 * t_end / r.wall);
        }
        Err(e) => j["error"] = json!(e),
    }
    j
}

// ------------------------------------------------------------------------------- main

struct Args {
    cmd: String,
    fmu: Option<String>,
    out: Option<String>,
    t: f64,
    quick: bool,
    scipy_t: f64,
    threads_t: f64,
    layout: Layout,
    road: Road,
    dt: f64,
    comm: f64,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut a = Args {
        cmd: it.next().unwrap_or_default(),
        fmu: None,
        out: None,
        t: 600.0,
        quick: false,
        scipy_t: 20.0,
        threads_t: 60.0,
        layout: Layout::S2,
        road: Road::Default,
        dt: 0.005,
        comm: 0.01,
    };
    while let Some(k) = it.next() {
        let mut val = || it.next().ok_or(format!("{k} needs a value"));
        let num = |s: String| s.parse::<f64>().map_err(|e| format!("{s}: {e}"));
        match k.as_str() {
            "--fmu" => a.fmu = Some(val()?),
            "--out" => a.out = Some(val()?),
            "--t" => a.t = num(val()?)?,
            "--scipy-t" => a.scipy_t = num(val()?)?,
            "--threads-t" => a.threads_t = num(val()?)?,
            "--dt" => a.dt = num(val()?)?,
            "--comm" => a.comm = num(val()?)?,
            "--layout" => a.layout = parse_layout(&val()?)?,
            "--road" => {
                a.road = match val()?.as_str() {
                    "default" => Road::Default,
                    "kernel" => Road::Kernel,
                    r => return Err(format!("road {r:?}: default or kernel")),
                }
            }
            "--quick" => a.quick = true,
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    Ok(a)
}

fn main() {
    let result = parse_args().and_then(|a| match a.cmd.as_str() {
        "run" => run(&a),
        "profile" => profile(&a),
        _ => Err(
            "usage: hpis-bench run --fmu FILE --out FILE [--t 600] [--quick] | \
                  hpis-bench profile [--layout S2] [--road default|kernel] [--dt 0.005] [--t 600] \
                  [--fmu FILE [--comm 0.01]]"
                .into(),
        ),
    });
    if let Err(e) = result {
        eprintln!("hpis-bench: {e}");
        std::process::exit(1);
    }
}

/// One run alone, for `valgrind --tool=callgrind`: the native model, or with `--fmu` the .fmu
/// through the importer at `--comm` communication steps.
fn profile(a: &Args) -> Result<(), String> {
    let (c, rms) = match a.fmu.as_deref() {
        Some(path) => {
            let fmu = Fmu::open(path).map_err(|e| e.to_string())?;
            let refs = Refs::new(&fmu)?;
            fmu_once(&fmu, &refs, a.layout, a.road, a.dt, a.comm, a.t)?
        }
        None => native_once(a.layout, a.road, a.dt, a.t)?,
    };
    println!(
        "{} {} dt={} T={}: {c:.4} s CPU, rms {rms:?}",
        layout_name(a.layout),
        a.road.name(),
        a.dt,
        a.t
    );
    Ok(())
}

fn run(a: &Args) -> Result<(), String> {
    let fmu_path = a.fmu.as_deref().ok_or("--fmu FILE is needed")?;
    let out = a.out.as_deref().ok_or("--out FILE is needed")?;
    let fmu = Fmu::open(fmu_path).map_err(|e| e.to_string())?;
    let refs = Refs::new(&fmu)?;
    let t = a.t;
    // Repetitions: cheap runs more often (best of), the finest steps fewer times.
    let reps = |dt: f64| -> usize {
        if a.quick {
            1
        } else if dt < 0.75e-3 {
            2
        } else {
            5
        }
    };
    // Native and 10 ms runs take 30-80 ms each: many repetitions, or machine noise (±10 %)
    // swamps the few per cent the target is about.
    let headline_reps = if a.quick { 1 } else { 15 };
    let headline_reps_1ms = if a.quick { 1 } else { 5 };
    let roads = [Road::Default, Road::Kernel];
    let mut runs: Vec<Json> = Vec::new();
    let started = Instant::now();

    // 1. Accuracy: the native model over the internal step dt (its finest is the reference).
    eprintln!("[1/6] native model over dt ({t} s simulated)");
    let dts = [0.25e-3, 0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3, 20e-3];
    for road in roads {
        for layout in LAYOUTS {
            for dt in dts {
                let r = repeat(reps(dt), || native_once(layout, road, dt, t));
                let j = record("sweep", "native", layout, road, dt, None, t, &r);
                progress(&j);
                runs.push(j);
            }
        }
    }

    // 2. Headline: native vs the .fmu through the importer at 1 ms and 10 ms communication
    //    steps, default dt, interleaved repetitions (machine noise hits all three alike).
    eprintln!("[2/6] native vs .fmu at the default dt, 1 ms and 10 ms communication steps");
    let dt0 = Params::default().dt;
    for road in roads {
        for layout in LAYOUTS {
            let mut nat = Ok(Timed {
                cpu: vec![],
                rms: [0.0; 6],
            });
            let mut f10 = Ok(Timed {
                cpu: vec![],
                rms: [0.0; 6],
            });
            let mut f1 = Ok(Timed {
                cpu: vec![],
                rms: [0.0; 6],
            });
            for rep in 0..headline_reps {
                let step = |acc: &mut Result<Timed, String>, r: Result<(f64, Rms), String>| {
                    if let Ok(timed) = acc {
                        match r {
                            Ok((c, rms)) => {
                                if !timed.cpu.is_empty() && rms != timed.rms {
                                    *acc = Err("repetitions disagree".into());
                                } else {
                                    timed.cpu.push(c);
                                    timed.rms = rms;
                                }
                            }
                            Err(e) => *acc = Err(e),
                        }
                    }
                };
                step(&mut nat, native_once(layout, road, dt0, t));
                step(&mut f10, fmu_once(&fmu, &refs, layout, road, dt0, 0.01, t));
                if rep < headline_reps_1ms {
                    step(&mut f1, fmu_once(&fmu, &refs, layout, road, dt0, 0.001, t));
                }
            }
            for (kind, comm, r) in [
                ("native", None, &nat),
                ("fmu", Some(0.01), &f10),
                ("fmu", Some(0.001), &f1),
            ] {
                let j = record("headline", kind, layout, road, dt0, comm, t, r);
                progress(&j);
                runs.push(j);
            }
        }
    }

    // 3. Accuracy through the .fmu: its dt parameter, 10 ms communication steps (or dt if
    //    larger, so that no internal step is split).
    eprintln!("[3/6] .fmu over its dt parameter");
    for road in roads {
        for layout in LAYOUTS {
            for dt in [1e-3, 2e-3, 5e-3, 10e-3, 20e-3] {
                let comm = if dt > 0.01 { dt } else { 0.01 };
                let r = repeat(reps(dt), || {
                    fmu_once(&fmu, &refs, layout, road, dt, comm, t)
                });
                let j = record("fmu_dt", "fmu", layout, road, dt, Some(comm), t, &r);
                progress(&j);
                runs.push(j);
            }
        }
    }

    // 4. Duration: S2 on the default road, default dt; native and .fmu (10 ms).
    eprintln!("[4/6] cost over the simulated duration");
    let durations: &[f64] = if a.quick {
        &[0.0, 1.0, 10.0, 60.0]
    } else {
        &[0.0, 1.0, 10.0, 60.0, 600.0, 3600.0]
    };
    for &d in durations {
        let n = if a.quick {
            1
        } else if d > 1000.0 {
            3
        } else {
            7
        };
        let r = repeat(n, || native_once(Layout::S2, Road::Default, dt0, d));
        let j = record(
            "duration",
            "native",
            Layout::S2,
            Road::Default,
            dt0,
            None,
            d,
            &r,
        );
        progress(&j);
        runs.push(j);
        let r = repeat(n, || {
            fmu_once(&fmu, &refs, Layout::S2, Road::Default, dt0, 0.01, d)
        });
        let j = record(
            "duration",
            "fmu",
            Layout::S2,
            Road::Default,
            dt0,
            Some(0.01),
            d,
            &r,
        );
        progress(&j);
        runs.push(j);
    }

    // 5. Threads: whole evaluations (as the annealer's workers run them) on 1 and 2 threads.
    eprintln!("[5/6] evaluations on 1 and 2 threads");
    let tt = a.threads_t;
    // Size the batch so that one thread works for about 2 s.
    let one = fmu_evals_on_threads(&fmu, 1, 1, tt)?;
    let evals = if a.quick {
        2
    } else {
        ((2.0 / one.wall).ceil() as usize).clamp(2, 400)
    };
    // Rounds until one ran on a quiet machine (other processes under 0.2 cores), 3 to 6.
    let mut threads = Vec::new();
    let rounds = if a.quick { 1 } else { 6 };
    let mut wait_budget = if a.quick { 0.0 } else { 60.0 };
    for round in 0..rounds {
        // Wall-clock scaling needs both cores: wait (within a budget) for other processes.
        while wait_budget > 0.0 {
            let m = LoadMeter::start();
            std::thread::sleep(std::time::Duration::from_secs(1));
            if m.others() < 0.15 {
                break;
            }
            eprintln!("  threads: other processes busy, waiting");
            std::thread::sleep(std::time::Duration::from_secs(2));
            wait_budget -= 3.0;
        }
        let mut worst: f64 = 0.0;
        for n in [1, 2] {
            let m = LoadMeter::start();
            let r = fmu_evals_on_threads(&fmu, n, evals, tt);
            let others = m.others();
            worst = worst.max(others);
            let mut j = thread_json("fmu", n, tt, &r, others);
            j["round"] = json!(round);
            eprintln!("  threads fmu    {n}: {j}");
            threads.push(j);
            let m = LoadMeter::start();
            let r = native_evals_on_threads(n, evals, tt);
            let others = m.others();
            worst = worst.max(others);
            let mut j = thread_json("native", n, tt, &r, others);
            j["round"] = json!(round);
            eprintln!("  threads native {n}: {j}");
            threads.push(j);
        }
        if round >= 2 && worst < 0.2 {
            break;
        }
    }

    // 6. The fine reference over the SciPy run's (shorter) duration, for the cross-check.
    eprintln!(
        "[6/6] fine references over the shorter durations (SciPy: {} s)",
        a.scipy_t
    );
    let mut fine_t = vec![a.scipy_t, 60.0];
    fine_t.retain(|x| (x - t).abs() > 1e-9);
    fine_t.dedup();
    for ft in fine_t {
        for layout in LAYOUTS {
            let r = repeat(1, || native_once(layout, Road::Default, 0.25e-3, ft));
            let j = record(
                "fine",
                "native",
                layout,
                Road::Default,
                0.25e-3,
                None,
                ft,
                &r,
            );
            progress(&j);
            runs.push(j);
        }
    }

    let doc = json!({
        "t_end": t,
        "quick": a.quick,
        "fmu": fmu_path,
        "default_dt": dt0,
        "runs": runs,
        "threads": threads,
        "wall_s": started.elapsed().as_secs_f64(),
    });
    std::fs::write(
        out,
        serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("{out}: {e}"))?;
    eprintln!("wrote {out} ({:.0} s)", started.elapsed().as_secs_f64());
    Ok(())
}

//! `cargo xtask calibrate`: the `paper` preset. The paper omits the
//! vehicle; this fits docs/MODEL.md §5's unknowns (and `Cp`, and the rear-track
//! mode) so that S0's six RMS values at 10 m/s on the study's class-B road
//! come as close to Table 3's S0 row as the model allows, with the
//! project's own optimiser (`hpis_anneal::anneal`, journal and all).
//!
//! Objective: `Σ_k ((RMS_k − target_k) / target_k)²` (relative squared
//! error), each rear-track mode (`delayed`, `same`) separately; the better
//! one is written to `presets/paper.toml`.
//!
//! It drives `hpis_anneal::anneal::anneal` with its own worker (on the
//! optimiser's `ReusedInstance`, through `sim::Runner`) instead of
//! `commands::optimize`, because the fit is parametrised physically: the
//! pitch inertia is tuned as the dynamic index `J/(m3·a·b)`, so its bounds
//! mean the same for any `a` and `b`, and candidates whose static strut
//! compression leaves ±5 cm (one gas charge `P0` for both struts: with
//! `a ≠ b` they settle at different heights) are rejected. The
//! optimiser's `target:` terms can do the rest, not these two.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;
use serde_json::json;

use fmi2_import::{Fmu, Value};
use hpis_anneal::anneal::{
    AnnealConfig, Evaluation, PolishConfig, Progress, RunControl, SearchBox, StartGrid, Worker,
    WorkerFailure, WorkerPool, anneal,
};
use hpis_anneal::journal::{Journal, JournalError};

use super::args::{self, CalibrateArgs};
use super::cases::Settings;
use super::preset::{self, Preset};
use super::progress::Bar;
use super::published::{INDICES, TABLE3_S0};
use super::sim::{self, Runner};
use super::template::Templates;

/// One calibrated quantity and its plausible range.
#[derive(Debug, Clone, Serialize)]
pub struct Dim {
    pub name: &'static str,
    pub lower: f64,
    pub upper: f64,
    pub unit: &'static str,
    pub why: &'static str,
}

/// The calibrated unknowns and their ranges (stated in STUDY.md and in the preset).
pub const DIMS: [Dim; 8] = [
    Dim {
        name: "a",
        lower: 1.3,
        upper: 2.3,
        unit: "m",
        why: "CG to front axle; wheelbase 2.6-4.6 m covers two-axle cranes, loaders and dump trucks",
    },
    Dim {
        name: "b",
        lower: 1.3,
        upper: 2.3,
        unit: "m",
        why: "CG to rear axle (same range; static strut compression kept within ±5 cm)",
    },
    Dim {
        name: "DI",
        lower: 0.6,
        upper: 1.4,
        unit: "1",
        why: "dynamic index J/(m3·a·b); road vehicles lie near 0.8-1.2",
    },
    Dim {
        name: "m1",
        lower: 300.0,
        upper: 1200.0,
        unit: "kg",
        why: "front unsprung mass of one side (axle half, wheel, tyre, hub) of a heavy vehicle",
    },
    Dim {
        name: "m2",
        lower: 300.0,
        upper: 1200.0,
        unit: "kg",
        why: "rear unsprung mass of one side",
    },
    Dim {
        name: "kt1",
        lower: 500e3,
        upper: 3.0e6,
        unit: "N/m",
        why: "radial stiffness of large off-road tyres (single to dual)",
    },
    Dim {
        name: "kt2",
        lower: 500e3,
        upper: 3.0e6,
        unit: "N/m",
        why: "rear tyre(s), same range",
    },
    Dim {
        name: "Cp",
        lower: 1000.0,
        upper: 60000.0,
        unit: "N·(s/m)^1.75",
        why: "orifice damping; 4 orifices of 10 mm length and 2-3.5 mm bore span about 4e3-6e4 (docs/MODEL.md §2)",
    },
];

/// The fixed text of the preset file's header.
const HEADER: Templates = Templates(include_str!("templates/calibration.md"));

/// Largest static strut compression (either sign) accepted [m].
pub const MAX_STATIC: f64 = 0.05;
pub const MODES: [&str; 2] = ["delayed", "same"];
/// Every rear-track mode (`--joint` fits `independent` too).
pub const ALL_MODES: [&str; 3] = ["delayed", "same", "independent"];

/// Extra outputs read with the six RMS values.
const EXTRA: [&str; 4] = [
    "x1_static",
    "x2_static",
    "tyre_liftoffs",
    "stop_engagements",
];

/// The objective: sum of squared relative errors against Table 3's S0 row.
pub fn misfit(rms: &[f64]) -> f64 {
    rms.iter()
        .zip(&TABLE3_S0)
        .map(|(v, t)| ((v - t) / t).powi(2))
        .sum()
}

/// The FMU settings of a calibration point `x` (in `DIMS` order).
pub fn vehicle(x: &[f64], m3: f64) -> Vec<(String, f64)> {
    let (a, b) = (x[0], x[1]);
    let di = x[2];
    vec![
        ("a".into(), a),
        ("b".into(), b),
        ("J".into(), di * m3 * a * b),
        ("m1".into(), x[3]),
        ("m2".into(), x[4]),
        ("kt1".into(), x[5]),
        ("kt2".into(), x[6]),
        ("Cp".into(), x[7]),
    ]
}

struct CalWorker {
    runner: Runner,
    base: Vec<(String, Value)>,
    m3: f64,
    stop: f64,
    step: f64,
}

impl Worker for CalWorker {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
        let mut values = self.base.clone();
        values.extend(
            vehicle(x, self.m3)
                .into_iter()
                .map(|(n, v)| (n, Value::Real(v))),
        );
        let spec = sim::spec(values, self.stop, self.step, Vec::new());
        match self.runner.rms(&spec, &EXTRA) {
            Err(e) => Ok(Evaluation::failed(e)),
            Ok((rms, extra)) => {
                if extra[0].abs() > MAX_STATIC || extra[1].abs() > MAX_STATIC {
                    return Ok(Evaluation::failed(format!(
                        "static strut compression {:.3} m / {:.3} m is outside ±{MAX_STATIC} m",
                        extra[0], extra[1]
                    )));
                }
                let mut terms = rms.clone();
                terms.extend(extra);
                Ok(Evaluation::with_terms(misfit(&rms), terms))
            }
        }
    }
}

/// What one rear-track mode's fit found.
#[derive(Debug, Clone, Serialize)]
pub struct ModeFit {
    pub rear_track: String,
    pub x: Vec<f64>,
    pub f: f64,
    pub rms: [f64; 6],
    /// Our / paper − 1 per index.
    pub residual: [f64; 6],
    pub x1_static: f64,
    pub x2_static: f64,
    pub tyre_liftoffs: f64,
    pub stop_engagements: f64,
    pub evaluations: usize,
    pub computed: usize,
    pub wall_seconds: f64,
    pub on_bounds: Vec<String>,
}

#[allow(clippy::too_many_arguments)]
fn fit_mode(
    fmu: &Arc<Fmu>,
    fingerprint: &str,
    s: &Settings,
    mode: &str,
    budget: usize,
    out: &Path,
    bar: &Bar,
    offset: u64,
) -> Result<ModeFit, String> {
    let started = Instant::now();
    let m3 = sim::real_start(fmu, "m3")?;
    let mut sets = s.fixed_sets(&Preset::fmu_defaults(), 10.0);
    sets.push("layout=S0".into());
    sets.push(format!("rear_track={mode}"));
    let base = sim::typed(fmu, &sets, "calibrate")?;
    let space = SearchBox::new(DIMS.iter().map(|d| (d.name, d.lower, d.upper)))
        .map_err(|e| e.to_string())?;
    // Two starts per dimension (the quarter points): 256 chains.
    let explicit: Vec<Option<Vec<f64>>> = DIMS
        .iter()
        .map(|d| {
            let w = d.upper - d.lower;
            Some(vec![d.lower + 0.25 * w, d.lower + 0.75 * w])
        })
        .collect();
    let config = fit_config(s.search_seed, budget, explicit);
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let identity = json!({
        "task": "hpis xtask calibrate",
        "fmu": { "guid": fmu.model_description().guid, "fingerprint": fingerprint },
        "fixed": sets,
        "parametrisation": DIMS.iter().map(|d| d.name).collect::<Vec<_>>(),
        "J": "DI*m3*a*b",
        "wheelbase": "free",
        "m3": m3,
        "max_static": MAX_STATIC,
        "targets": TABLE3_S0,
        "objective": "sum of squared relative errors",
        "simulation": { "stop": s.stop, "step": s.comm_step },
    });
    let mut journal = open_journal(out, &identity, bar)?;
    let workers = (0..s.threads)
        .map(|i| {
            Ok(CalWorker {
                runner: Runner::new(fmu, &format!("cal-{i}"))?,
                base: base.clone(),
                m3,
                stop: s.stop,
                step: s.comm_step,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let result = run_fit(
        &space,
        &config,
        workers,
        &mut journal,
        bar,
        (offset, budget),
        &format!("calibrate rear_track={mode}"),
        out,
    )?;
    let best = result.best.as_ref().expect("run_fit has a best point");
    let rms: [f64; 6] = best.terms[..6].try_into().map_err(|_| "bad terms")?;
    let on_bounds = DIMS
        .iter()
        .zip(&best.x)
        .filter(|(d, v)| **v <= d.lower || **v >= d.upper)
        .map(|(d, v)| format!("{} = {v}", d.name))
        .collect();
    Ok(ModeFit {
        rear_track: mode.into(),
        x: best.x.clone(),
        f: best.f,
        rms,
        residual: std::array::from_fn(|k| rms[k] / TABLE3_S0[k] - 1.0),
        x1_static: best.terms[6],
        x2_static: best.terms[7],
        tyre_liftoffs: best.terms[8],
        stop_engagements: best.terms[9],
        evaluations: result.counts.evaluations,
        computed: result.session.computed,
        wall_seconds: started.elapsed().as_secs_f64(),
        on_bounds,
    })
}

/// Round for the preset file (5 significant digits is far below what the fit resolves).
pub fn round5(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (4 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    s
}

/// The preset's values for a fit.
pub fn preset_values(fit: &ModeFit, m3: f64) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = vehicle(&fit.x, m3)
        .into_iter()
        .map(|(n, x)| (n, round5(x)))
        .collect();
    v.push(("rear_track".into(), fit.rear_track.clone()));
    v
}

fn residual_lines(fit: &ModeFit) -> Vec<String> {
    INDICES
        .iter()
        .enumerate()
        .map(|(k, i)| {
            format!(
                "  {:<10} {:>10} vs {:>8}  ({:+.1} %)",
                i.label,
                super::tables::sig4(fit.rms[k]),
                super::tables::sig4(TABLE3_S0[k]),
                100.0 * fit.residual[k]
            )
        })
        .collect()
}

/// `cargo xtask calibrate`.
pub fn run(a: &CalibrateArgs) -> Result<(), String> {
    if a.joint {
        return super::joint::run(a);
    }
    let started = Instant::now();
    let budget = a.budget;
    let dry = a.no_write;
    let s = Settings {
        threads: args::threads(a.threads),
        ..Settings::default()
    };
    let modes: Vec<String> = if a.modes.is_empty() {
        MODES.iter().map(|m| m.to_string()).collect()
    } else {
        a.modes.clone()
    };
    let fmu_path = args::fmu_path(&a.fmu)?;
    let fmu = Fmu::open(&fmu_path).map_err(|e| e.to_string())?;
    let fingerprint = super::fmu_fingerprint(&fmu_path)?;
    let m3 = sim::real_start(&fmu, "m3")?;
    let out = crate::root().join("results").join("calibration");
    let bar = Bar::new((budget * modes.len()) as u64, "evaluations");
    let mut fits = Vec::new();
    for (k, mode) in modes.iter().enumerate() {
        let fit = fit_mode(
            &fmu,
            &fingerprint,
            &s,
            mode,
            budget,
            &out.join(mode),
            &bar,
            (k * budget) as u64,
        )?;
        bar.println(&format!(
            "rear_track = {mode}: misfit {:.6} after {} evaluations ({} simulated) in {:.1} s",
            fit.f, fit.evaluations, fit.computed, fit.wall_seconds
        ));
        fits.push(fit);
    }
    bar.finish();
    let best = fits
        .iter()
        .min_by(|a, b| a.f.total_cmp(&b.f))
        .ok_or("no mode fitted")?
        .clone();
    let wall = started.elapsed().as_secs_f64();
    let mut report = String::new();
    for fit in &fits {
        let _ = writeln!(
            report,
            "rear_track = {} (misfit {:.6}):",
            fit.rear_track, fit.f
        );
        for l in residual_lines(fit) {
            let _ = writeln!(report, "{l}");
        }
        let vals: Vec<String> = preset_values(fit, m3)
            .iter()
            .map(|(n, v)| format!("{n} = {v}"))
            .collect();
        let _ = writeln!(report, "  {}", vals.join(", "));
        let _ = writeln!(
            report,
            "  static compression {:.4} m / {:.4} m; {} tyre lift-offs, {} stop engagements{}",
            fit.x1_static,
            fit.x2_static,
            fit.tyre_liftoffs,
            fit.stop_engagements,
            if fit.on_bounds.is_empty() {
                String::new()
            } else {
                format!("; on the range's edge: {}", fit.on_bounds.join(", "))
            }
        );
    }
    println!("{report}");
    println!(
        "kept rear_track = {}; calibration wall time {wall:.1} s",
        best.rear_track
    );
    if dry {
        return Ok(());
    }
    let dir = crate::root().join("presets");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut header: Vec<String> = HEADER
        .fill(
            "preset_header",
            &[
                ("road_class", s.road_class.clone()),
                ("stop", s.stop.to_string()),
                ("settle", s.settle.to_string()),
                ("road_seed", s.road_seed.to_string()),
                ("budget", budget.to_string()),
                ("wall", format!("{wall:.0}")),
                ("max_static_cm", (100.0 * MAX_STATIC).to_string()),
            ],
        )
        .lines()
        .map(str::to_owned)
        .collect();
    for d in &DIMS {
        header.push(format!(
            "  {} in [{}, {}] {}: {}",
            d.name, d.lower, d.upper, d.unit, d.why
        ));
    }
    header.push(String::new());
    for fit in &fits {
        header.push(format!(
            "rear_track = {}: misfit {:.6}{}",
            fit.rear_track,
            fit.f,
            if fit.rear_track == best.rear_track {
                " (kept)"
            } else {
                ""
            }
        ));
        header.extend(residual_lines(fit));
    }
    header.push(format!(
        "Kept: DI = {:.4}, static compression {:.4} m front / {:.4} m rear.",
        best.x[2], best.x1_static, best.x2_static
    ));
    let text = preset::render(&header, &preset_values(&best, m3));
    let path = dir.join("paper.toml");
    std::fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    let details = json!({
        "format": "hpis-calibration",
        "version": 1,
        "dims": DIMS,
        "max_static": MAX_STATIC,
        "targets": TABLE3_S0,
        "settings": s,
        "budget_per_mode": budget,
        "fits": fits,
        "kept": best.rear_track,
        "wall_seconds": wall,
    });
    let jpath = dir.join("paper.calibration.json");
    std::fs::write(
        &jpath,
        serde_json::to_string_pretty(&details).map_err(|e| e.to_string())? + "\n",
    )
    .map_err(|e| format!("{}: {e}", jpath.display()))?;
    println!("wrote {} and {}", path.display(), jpath.display());
    Ok(())
}

/// The annealer's settings of a calibration fit, from the given start points.
pub(super) fn fit_config(
    seed: u64,
    budget: usize,
    explicit: Vec<Option<Vec<f64>>>,
) -> AnnealConfig {
    AnnealConfig {
        seed,
        budget,
        // The misfit is O(0.01-1): start hot enough to accept most moves.
        initial_temperature: 1.0,
        chain_length: 1,
        starts: StartGrid {
            points_per_dimension: 2,
            explicit,
        },
        polish: PolishConfig {
            budget_fraction: 0.3,
            ..PolishConfig::default()
        },
        ..AnnealConfig::default()
    }
}

/// The journal at `out/journal.jsonl` for `identity`: one written for another FMU or other
/// settings is moved aside, with a warning.
pub(super) fn open_journal(
    out: &Path,
    identity: &serde_json::Value,
    bar: &Bar,
) -> Result<Journal, String> {
    let jpath = out.join("journal.jsonl");
    match Journal::open(&jpath, identity) {
        Err(JournalError::Mismatch { .. }) => {
            let aside = super::move_aside(&jpath)?;
            bar.println(&format!(
                "warning: {} was written for another FMU or settings; moved to {}",
                jpath.display(),
                aside.display()
            ));
            Journal::open(&jpath, identity)
        }
        other => other,
    }
    .map_err(|e| e.to_string())
}

/// One fit: the annealer over `workers`, its progress on `bar` (`label (phase) misfit = f`,
/// from `offset` of `budget`), `out/convergence.csv` written. The result has a best point.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_fit<W: Worker + Send>(
    space: &SearchBox,
    config: &AnnealConfig,
    workers: Vec<W>,
    journal: &mut Journal,
    bar: &Bar,
    (offset, budget): (u64, usize),
    label: &str,
    out: &Path,
) -> Result<hpis_anneal::anneal::AnnealResult, String> {
    let mut pool = WorkerPool::new(workers).map_err(|e| e.0)?;
    let progress = |p: &Progress| {
        bar.set(
            offset + p.evaluations.min(budget) as u64,
            &format!("{label} ({}) misfit = {:.5}", p.phase.name(), p.best_f),
        );
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let result = anneal(
        space,
        config,
        &mut pool,
        journal,
        RunControl {
            stop: &stop,
            progress: Some(&progress),
        },
    )
    .map_err(|e| e.to_string())?;
    std::fs::write(
        out.join("convergence.csv"),
        hpis_anneal::commands::convergence_csv(&result),
    )
    .map_err(|e| e.to_string())?;
    if result.best.is_none() {
        return Err("no calibration point succeeded".into());
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_preset_header_fills() {
        let h = HEADER.fill(
            "preset_header",
            &[
                ("road_class", "B".into()),
                ("stop", "120".into()),
                ("settle", "5".into()),
                ("road_seed", "1".into()),
                ("budget", "30000".into()),
                ("wall", "358".into()),
                ("max_static_cm", (100.0 * MAX_STATIC).to_string()),
            ],
        );
        assert!(!h.contains("{{"), "{h}");
        assert!(h.contains("within +-5 cm"), "{h}");
        assert_eq!(h.lines().count(), 4);
    }

    #[test]
    fn misfit_is_zero_at_the_targets() {
        assert_eq!(misfit(&TABLE3_S0), 0.0);
        let mut v = TABLE3_S0;
        v[0] *= 1.1;
        assert!((misfit(&v) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn vehicle_maps_the_dynamic_index() {
        let v = vehicle(
            &[1.8, 1.8, 1.0, 550.0, 650.0, 1.2e6, 1.2e6, 5000.0],
            10689.5,
        );
        let j = v.iter().find(|(n, _)| n == "J").unwrap().1;
        assert!((j - 10689.5 * 1.8 * 1.8).abs() < 1e-6);
        assert_eq!(round5(34634.02), "34634");
        assert_eq!(round5(1.23456789), "1.2346");
    }
}

//! `cargo xtask study-evidence`: how the objective's spread across road
//! realisations shrinks with the simulated length, and what the settling
//! time does, so the study's run length rests on measurements.
//!
//! For each length `T` and each of `--seeds` road seeds it simulates S0
//! and three representative candidates (the paper's Table 2 points for S1
//! and S2, and a corner of the box) and computes the study's objective
//! (sum of the six RMS ratios against S0 on the same road; the step
//! penalty is reported separately as the share of seeds that trigger it).
//! It also measures the cost of one evaluation.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use fmi2_import::{Fmu, Value};

use super::args::{self, EvidenceArgs};
use super::cases::Settings;
use super::preset::Preset;
use super::progress::Bar;
use super::published::{INDICES, TABLE2_S1, TABLE2_S2};
use super::sim::{self, Runner};
use super::template::Templates;

/// A representative candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Probe {
    pub name: String,
    pub layout: String,
    pub x: [f64; 4],
}

pub fn probes() -> Vec<Probe> {
    let corner = super::cases::TUNED.map(|t| t.upper);
    vec![
        Probe {
            name: "S1 @ paper Table 2".into(),
            layout: "S1".into(),
            x: TABLE2_S1,
        },
        Probe {
            name: "S2 @ paper Table 2".into(),
            layout: "S2".into(),
            x: TABLE2_S2,
        },
        Probe {
            name: format!("S2 @ corner ({})", corner.map(|v| v.to_string()).join(", ")),
            layout: "S2".into(),
            x: corner,
        },
    ]
}

/// Mean, sample standard deviation, min, max.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Stats {
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl Stats {
    pub fn of(v: &[f64]) -> Stats {
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = if v.len() > 1 {
            v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        Stats {
            mean,
            std: var.sqrt(),
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    pub fn range(&self) -> f64 {
        self.max - self.min
    }
}

/// The spread at one length (and settling time).
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub stop: f64,
    pub settle: f64,
    /// Coefficient of variation [%] of each S0 RMS value across seeds.
    pub s0_cv_pct: [f64; 6],
    /// Mean of each S0 RMS value across seeds.
    pub s0_mean: [f64; 6],
    /// Sum of ratios per probe.
    pub f: Vec<Stats>,
    /// Share of seeds where the probe is worse than S0 in some index.
    pub penalised_share: Vec<f64>,
    /// f(probe 2) - f(probe 3) on the same road (common random numbers).
    pub paired_diff: Stats,
    /// Per probe, the standard deviation across seeds of each ratio
    /// RMS_k / RMS_k(S0), in percentage points: the uncertainty of a
    /// Table 4 percentage that comes from the road realisation alone.
    pub ratio_std_pp: Vec<[f64; 6]>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Evidence {
    pub preset: String,
    pub speed: f64,
    pub seeds: Vec<u64>,
    pub probes: Vec<Probe>,
    pub rows: Vec<Row>,
    pub settle_rows: Vec<Row>,
    /// Simulated seconds per CPU second (the whole measurement's mean).
    pub sim_seconds_per_cpu_second: f64,
    pub wall_seconds: f64,
    pub threads: usize,
}

struct Job {
    stop: f64,
    settle: f64,
    seed: u64,
    /// None: S0.
    probe: Option<usize>,
}

fn row(
    stop: f64,
    settle: f64,
    seeds: &[u64],
    probes: &[Probe],
    rms: &dyn Fn(u64, Option<usize>) -> [f64; 6],
) -> Row {
    let mut s0_cv = [0.0; 6];
    let mut s0_mean = [0.0; 6];
    for k in 0..6 {
        let v: Vec<f64> = seeds.iter().map(|&s| rms(s, None)[k]).collect();
        let st = Stats::of(&v);
        s0_cv[k] = 100.0 * st.std / st.mean;
        s0_mean[k] = st.mean;
    }
    let ratio_sum = |seed: u64, p: usize| -> (f64, bool) {
        let b = rms(seed, None);
        let v = rms(seed, Some(p));
        let r: Vec<f64> = v.iter().zip(&b).map(|(v, b)| v / b).collect();
        (r.iter().sum(), r.iter().any(|&x| x > 1.0))
    };
    let mut f = Vec::new();
    let mut pen = Vec::new();
    let mut ratio_std_pp = Vec::new();
    for p in 0..probes.len() {
        let mut stds = [0.0; 6];
        for (k, sd) in stds.iter_mut().enumerate() {
            let r: Vec<f64> = seeds
                .iter()
                .map(|&s| 100.0 * rms(s, Some(p))[k] / rms(s, None)[k])
                .collect();
            *sd = Stats::of(&r).std;
        }
        ratio_std_pp.push(stds);
        let vals: Vec<(f64, bool)> = seeds.iter().map(|&s| ratio_sum(s, p)).collect();
        f.push(Stats::of(&vals.iter().map(|v| v.0).collect::<Vec<_>>()));
        pen.push(vals.iter().filter(|v| v.1).count() as f64 / seeds.len() as f64);
    }
    let diffs: Vec<f64> = seeds
        .iter()
        .map(|&s| ratio_sum(s, 1).0 - ratio_sum(s, 2).0)
        .collect();
    Row {
        stop,
        settle,
        s0_cv_pct: s0_cv,
        s0_mean,
        f,
        penalised_share: pen,
        paired_diff: Stats::of(&diffs),
        ratio_std_pp,
    }
}

/// Measure (see the module docs).
#[allow(clippy::too_many_arguments)]
pub fn measure(
    fmu: &Arc<Fmu>,
    preset: &Preset,
    base: &Settings,
    speed: f64,
    stops: &[f64],
    settles: &[f64],
    settle_stop: f64,
    seeds: &[u64],
) -> Result<Evidence, String> {
    let probes = probes();
    let mut jobs = Vec::new();
    let mut add = |stop: f64, settle: f64| {
        for &seed in seeds {
            jobs.push(Job {
                stop,
                settle,
                seed,
                probe: None,
            });
            for p in 0..probes.len() {
                jobs.push(Job {
                    stop,
                    settle,
                    seed,
                    probe: Some(p),
                });
            }
        }
    };
    for &t in stops {
        add(t, base.settle);
    }
    for &s in settles {
        if !(s == base.settle && stops.contains(&settle_stop)) {
            add(settle_stop, s);
        }
    }
    let total_sim: f64 = jobs.iter().map(|j| j.stop).sum();
    let bar = Bar::new(jobs.len() as u64, "runs");
    bar.set_message("study-evidence");
    let started = Instant::now();
    let cpu0 = cpu_seconds();
    let work = |runner: &mut Runner, j: &Job| -> Result<[f64; 6], String> {
        let mut s = base.clone();
        s.settle = j.settle;
        s.road_seed = j.seed;
        let sets = match j.probe {
            None => s.run_sets(preset, speed, "S0", None),
            Some(p) => s.run_sets(preset, speed, &probes[p].layout, Some(&probes[p].x)),
        };
        let values: Vec<(String, Value)> = sim::typed(fmu, &sets, "evidence")?;
        let spec = sim::spec(values, j.stop, base.comm_step, Vec::new());
        let (rms, _) = runner.rms(&spec, &[])?;
        Ok(rms.try_into().expect("six"))
    };
    let results = sim::parallel(fmu, base.threads, &jobs, &|runner, j| {
        let r = work(runner, j);
        bar.inc(1);
        r
    })?;
    bar.finish();
    let wall = started.elapsed().as_secs_f64();
    let cpu = (cpu_seconds() - cpu0).max(1e-9);
    let mut table: std::collections::HashMap<(u64, u64, u64, Option<usize>), [f64; 6]> =
        std::collections::HashMap::new();
    for (j, r) in jobs.iter().zip(results) {
        table.insert((j.stop.to_bits(), j.settle.to_bits(), j.seed, j.probe), r?);
    }
    let get = |stop: f64, settle: f64| {
        let table = &table;
        move |seed: u64, p: Option<usize>| table[&(stop.to_bits(), settle.to_bits(), seed, p)]
    };
    let rows = stops
        .iter()
        .map(|&t| row(t, base.settle, seeds, &probes, &get(t, base.settle)))
        .collect();
    let settle_rows = settles
        .iter()
        .map(|&s| row(settle_stop, s, seeds, &probes, &get(settle_stop, s)))
        .collect();
    Ok(Evidence {
        preset: preset.name.clone(),
        speed,
        seeds: seeds.to_vec(),
        probes,
        rows,
        settle_rows,
        sim_seconds_per_cpu_second: total_sim / cpu,
        wall_seconds: wall,
        threads: base.threads,
    })
}

/// CPU time of this process (user + system) [s].
pub fn cpu_seconds() -> f64 {
    let Ok(text) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command name (which is in parentheses).
    let Some(rest) = text.rsplit_once(')').map(|(_, r)| r) else {
        return 0.0;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15 (1-based) of the whole line:
    // indices 11 and 12 after the command name.
    (ticks(11) + ticks(12)) / 100.0
}

fn fmt(v: f64, digits: usize) -> String {
    format!("{v:.digits$}")
}

const TEXT: Templates = Templates(include_str!("templates/evidence.md"));

/// The evidence as Markdown tables.
pub fn markdown(e: &Evidence) -> String {
    let head = |first: &str| {
        let mut s = format!("| {first} | S0 RMS CV % (max of 6) |");
        for p in &e.probes {
            let _ = write!(s, " f: {} mean ± std [range] | penalised |", p.name);
        }
        let _ = writeln!(s, " paired f(2)−f(3) mean ± std |");
        let _ = write!(s, "|---|---|");
        for _ in &e.probes {
            let _ = write!(s, "---|---|");
        }
        let _ = writeln!(s, "---|");
        s
    };
    let line = |s: &mut String, first: String, r: &Row| {
        let cv = r.s0_cv_pct.iter().copied().fold(0.0, f64::max);
        let _ = write!(s, "| {first} | {} |", fmt(cv, 1));
        for (st, pen) in r.f.iter().zip(&r.penalised_share) {
            let _ = write!(
                s,
                " {} ± {} [{}] | {}% |",
                fmt(st.mean, 3),
                fmt(st.std, 3),
                fmt(st.range(), 3),
                fmt(100.0 * pen, 0)
            );
        }
        let _ = writeln!(
            s,
            " {} ± {} |",
            fmt(r.paired_diff.mean, 3),
            fmt(r.paired_diff.std, 3)
        );
    };
    let mut run_length = head("T [s]");
    for r in &e.rows {
        line(&mut run_length, fmt(r.stop, 0), r);
    }
    let settling = match e.settle_rows.first() {
        None => String::new(),
        Some(first) => {
            let mut table = head("t_settle [s]");
            for r in &e.settle_rows {
                line(&mut table, fmt(r.settle, 0), r);
            }
            TEXT.fill(
                "settling",
                &[("stop", first.stop.to_string()), ("table", table)],
            ) + "\n"
        }
    };
    // One row per run length, one column per index.
    let by_index = |value: &dyn Fn(&Row) -> [f64; 6]| {
        let mut s = String::from("| T [s] |");
        for i in INDICES {
            let _ = write!(s, " {} |", i.label);
        }
        let _ = writeln!(s, "\n|---|---|---|---|---|---|---|");
        for r in &e.rows {
            let _ = write!(s, "| {} |", fmt(r.stop, 0));
            for v in value(r) {
                let _ = write!(s, " {} |", fmt(v, 1));
            }
            let _ = writeln!(s);
        }
        s
    };
    let ratios: String = e
        .probes
        .iter()
        .enumerate()
        .map(|(p, probe)| {
            let table = by_index(&|r: &Row| r.ratio_std_pp[p]);
            TEXT.fill("ratio", &[("probe", probe.name.clone()), ("table", table)]) + "\n"
        })
        .collect();
    TEXT.fill(
        "page",
        &[
            ("preset", e.preset.clone()),
            ("speed", e.speed.to_string()),
            ("road_class", Settings::default().road_class),
            ("seeds", e.seeds.len().to_string()),
            ("first", e.seeds.first().unwrap_or(&0).to_string()),
            ("last", e.seeds.last().unwrap_or(&0).to_string()),
            (
                "settle",
                e.rows.first().map_or(0.0, |r| r.settle).to_string(),
            ),
            ("run_length", run_length),
            ("settling", settling),
            ("cv", by_index(&|r: &Row| r.s0_cv_pct)),
            ("ratios", ratios),
            ("cost", format!("{:.0}", e.sim_seconds_per_cpu_second)),
            ("threads", e.threads.to_string()),
            ("wall", format!("{:.1}", e.wall_seconds)),
        ],
    ) + "\n"
}

/// The speed of the budget check [m/s].
const BUDGET_SPEED: f64 = 10.0;

/// One case of the study at one budget.
#[derive(Debug, Clone, Serialize)]
pub struct BudgetRow {
    pub case: String,
    pub budget: usize,
    pub f: f64,
    pub x: [f64; 4],
    pub evaluations: usize,
    pub cpu_seconds: f64,
}

/// Optimise the 10 m/s cases at each budget (fresh folders under `out`).
pub fn budget_check(
    fmu_path: &Path,
    preset: &Preset,
    base: &Settings,
    budgets: &[usize],
    out: &Path,
) -> Result<Vec<BudgetRow>, String> {
    let mut rows = Vec::new();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let total: usize = budgets.iter().sum::<usize>() * 2;
    let bar = Bar::new(total as u64, "evaluations");
    let mut done = 0u64;
    for &budget in budgets {
        let mut s = base.clone();
        s.budget = budget;
        for layout in [super::published::Layout::S1, super::published::Layout::S2] {
            let case = super::cases::Case {
                layout,
                speed: BUDGET_SPEED,
            };
            let dir = out.join(format!("budget{budget}")).join(case.id());
            if dir.exists() {
                std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            let cpu0 = cpu_seconds();
            let progress = |p: &hpis_anneal::anneal::Progress| {
                bar.set(
                    done + p.evaluations.min(budget) as u64,
                    &format!("budget {budget} {}", case.id()),
                );
            };
            let c = super::cases::run_case(
                &case,
                fmu_path,
                preset,
                &s,
                &dir,
                &stop,
                &progress,
                &|m| bar.println(m),
            )?;
            done += budget as u64;
            rows.push(BudgetRow {
                case: case.id(),
                budget,
                f: c.f,
                x: c.x,
                evaluations: c.evaluations,
                cpu_seconds: cpu_seconds() - cpu0,
            });
        }
    }
    bar.finish();
    Ok(rows)
}

pub fn budget_markdown(preset: &str, rows: &[BudgetRow]) -> String {
    let rows: String = rows
        .iter()
        .map(|r| {
            format!(
                "| {} | {} | {} | {:.5} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |\n",
                r.case, r.budget, r.evaluations, r.f, r.x[0], r.x[1], r.x[2], r.x[3], r.cpu_seconds
            )
        })
        .collect();
    TEXT.fill(
        "budget",
        &[
            ("preset", preset.to_string()),
            ("speed", BUDGET_SPEED.to_string()),
            ("rows", rows),
        ],
    ) + "\n"
}

/// `cargo xtask study-evidence`.
pub fn run(a: &EvidenceArgs) -> Result<(), String> {
    let preset_name = a.preset.clone();
    let nseeds = a.seeds;
    let speed = a.speed;
    let budgets = (!a.budgets.is_empty()).then(|| a.budgets.clone());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| crate::root().join("results").join("evidence"));
    let settings = Settings {
        threads: args::threads(a.threads),
        ..Settings::default()
    };
    let fmu_path = args::fmu_path(&a.fmu)?;
    let fmu = Fmu::open(&fmu_path).map_err(|e| e.to_string())?;
    let presets = super::preset::load_all(&crate::root().join("presets"))?;
    let preset = presets
        .into_iter()
        .find(|p| p.name == preset_name)
        .ok_or_else(|| format!("no preset {preset_name:?} in presets/"))?;
    if let Some(budgets) = budgets {
        let rows = budget_check(
            &fmu_path,
            &preset,
            &settings,
            &budgets,
            &out.join("budget").join(&preset_name),
        )?;
        let md = budget_markdown(&preset_name, &rows);
        println!("{md}");
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        let p = out.join(format!("budget_{preset_name}.md"));
        std::fs::write(&p, &md).map_err(|e| format!("{}: {e}", p.display()))?;
        let p = out.join(format!("budget_{preset_name}.json"));
        std::fs::write(
            &p,
            serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())? + "\n",
        )
        .map_err(|e| format!("{}: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
        return Ok(());
    }
    let seeds: Vec<u64> = (1..=nseeds).collect();
    let stops = [10.0, 20.0, 30.0, 60.0, 120.0, 240.0, 480.0];
    let settles = [0.0, 2.0, 5.0, 10.0];
    let e = measure(
        &fmu,
        &preset,
        &settings,
        speed,
        &stops,
        &settles,
        settings.stop,
        &seeds,
    )?;
    let md = markdown(&e);
    println!("{md}");
    write(&out, &preset_name, speed, &e, &md)
}

fn write(out: &Path, preset: &str, speed: f64, e: &Evidence, md: &str) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let stem = format!("evidence_{preset}_{speed}");
    let json = serde_json::to_string_pretty(e).map_err(|e| e.to_string())? + "\n";
    for (name, text) in [
        (format!("{stem}.json"), json),
        (format!("{stem}.md"), md.to_owned()),
    ] {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// The evidence written for `preset` at 10 m/s, if any.
pub fn load(results: &Path, preset: &str) -> Option<String> {
    std::fs::read_to_string(
        results
            .join("evidence")
            .join(format!("evidence_{preset}_10.md")),
    )
    .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fake() -> Evidence {
        let probes = probes();
        let seeds = [1, 2, 3];
        // RMS grows with the probe index and wobbles with the seed.
        let rms = |seed: u64, p: Option<usize>| -> [f64; 6] {
            let k = 1.0 + p.map_or(0.0, |p| p as f64 + 1.0) + 0.01 * seed as f64;
            [k; 6]
        };
        let row_at = |stop: f64, settle: f64| row(stop, settle, &seeds, &probes, &rms);
        Evidence {
            preset: "fake".into(),
            speed: 10.0,
            seeds: seeds.to_vec(),
            probes: probes.clone(),
            rows: vec![row_at(10.0, 5.0), row_at(20.0, 5.0)],
            settle_rows: vec![row_at(20.0, 0.0)],
            sim_seconds_per_cpu_second: 1000.0,
            wall_seconds: 1.5,
            threads: 2,
        }
    }

    #[test]
    fn markdown_fills_every_caption_and_table() {
        let md = markdown(&fake());
        for needle in [
            "Preset `fake`, 10 m/s, class B, 3 road seeds (1..3)",
            "**Run length** (t_settle = 5 s):",
            "**Settling time** (T = 20 s):",
            "Spread of each ratio RMS/RMS(S0) across seeds at S2 @ corner (3000, 3000, 10000, 10000)",
            "Cost: 1000 simulated seconds per CPU second (2 threads, 1.5 s wall",
        ] {
            assert!(md.contains(needle), "missing {needle:?}:\n{md}");
        }
        assert!(!md.contains("{{"), "{md}");
        // Every probe is worse than S0 in every index on every seed.
        assert!(md.contains("| 100% |"), "{md}");
        let b = budget_markdown("fake", &[]);
        assert!(b.starts_with("Budget check, preset `fake`, 10 m/s"), "{b}");
    }
}

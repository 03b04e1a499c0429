//! The study's cases (S1 and S2 at each speed, against S0) as
//! `hpis_anneal::commands::optimize` requests, and what each one found.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use hpis_anneal::anneal::{AnnealConfig, PolishConfig, Progress, StopRule};
use hpis_anneal::commands::{Hooks, OptimizeRequest, StudyError, StudyOutcome, optimize};
use hpis_anneal::journal::JournalError;
use hpis_anneal::objective::{ObjectiveRequest, SimTimes};

use super::preset::Preset;
use super::published::{INDICES, Layout};

/// One tuned parameter: its range and the paper's start values.
#[derive(Debug, Clone, Copy)]
pub struct Tuned {
    pub name: &'static str,
    pub lower: f64,
    pub upper: f64,
    pub unit: &'static str,
    /// The paper's start grid, `X = [980 i, 980 j, 2800 p, 2800 q]` (81 starts).
    pub starts: [f64; 3],
}

/// The tuning box (docs/MODEL.md §3), in the order of `X = [b1, b2, c1, c2]`.
pub const TUNED: [Tuned; 4] = [
    Tuned {
        name: "b1",
        lower: 0.0,
        upper: 3000.0,
        unit: "kg",
        starts: [980.0, 1960.0, 2940.0],
    },
    Tuned {
        name: "b2",
        lower: 0.0,
        upper: 3000.0,
        unit: "kg",
        starts: [980.0, 1960.0, 2940.0],
    },
    Tuned {
        name: "c1",
        lower: 0.0,
        upper: 10000.0,
        unit: "N·s/m",
        starts: [2800.0, 5600.0, 8400.0],
    },
    Tuned {
        name: "c2",
        lower: 0.0,
        upper: 10000.0,
        unit: "N·s/m",
        starts: [2800.0, 5600.0, 8400.0],
    },
];

impl Tuned {
    /// `NAME=LO:HI`, as the optimiser's `--param` takes it.
    pub fn param(&self) -> String {
        format!("{}={}:{}", self.name, self.lower, self.upper)
    }

    /// `NAME=V1,V2,V3`, as the optimiser's `--start` takes it.
    pub fn start_list(&self) -> String {
        let v: Vec<String> = self.starts.iter().map(f64::to_string).collect();
        format!("{}={}", self.name, v.join(","))
    }
}

/// Every setting of a study run (the chosen defaults are documented in
/// STUDY.md and in each summary.md, with the evidence behind them).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Settings {
    /// Simulated seconds per evaluation.
    pub stop: f64,
    /// FMU parameter `t_settle`: the running RMS starts after it.
    pub settle: f64,
    /// Communication step of the optimisation runs (only final values are read).
    pub comm_step: f64,
    /// Road realisation (FMU parameter `seed`), the same for every run.
    pub road_seed: u64,
    pub road_class: String,
    /// Evaluations per case.
    pub budget: usize,
    /// Seed of the search's random streams.
    pub search_seed: u64,
    pub threads: usize,
    /// `step:200` (the paper's) or `graded:W`.
    pub penalty: String,
    /// Rounds of all chains per temperature stage.
    pub chain_length: usize,
    /// Share of the budget kept for the local search.
    pub polish_fraction: f64,
    /// The final local search stops below this step (fraction of each
    /// range): 1e-4 is 0.3 kg and 1 N·s/m, and moves f by under 1e-7 from
    /// the optimiser's default 1e-6 on the study's cases.
    pub polish_min_step: f64,
    /// The stop rule's patience (a share of the budget): annealing stops
    /// after `max(patience * budget, g)` evaluations without a gain, `g`
    /// the evaluation of the last one (`hpis-anneal optimize --patience`).
    pub patience: f64,
    /// Extra `NAME=VALUE` FMU settings on top of the preset's (`--set`).
    pub extra_sets: Vec<String>,
}

/// The chosen run length and settling time (see `study-evidence`).
pub const DEFAULT_STOP: f64 = 120.0;
pub const DEFAULT_SETTLE: f64 = 5.0;
pub const DEFAULT_BUDGET: usize = 1000;

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            stop: DEFAULT_STOP,
            settle: DEFAULT_SETTLE,
            comm_step: 1.0,
            road_seed: 1,
            road_class: "B".into(),
            budget: DEFAULT_BUDGET,
            search_seed: 1,
            threads: std::thread::available_parallelism().map_or(2, |n| n.get()),
            penalty: "step:200".into(),
            chain_length: 1,
            polish_fraction: 0.3,
            polish_min_step: 1e-4,
            patience: 0.15,
            extra_sets: Vec::new(),
        }
    }
}

impl Settings {
    /// A folder tag for the settings that change the objective's values or
    /// the search away from the defaults ("" for the defaults), so that
    /// results of different settings never share a journal.
    pub fn tag(&self) -> String {
        let d = Settings::default();
        let mut parts = Vec::new();
        if self.penalty != d.penalty {
            parts.push(self.penalty.replace(':', "-"));
        }
        if self.stop != d.stop {
            parts.push(format!("T{}", self.stop));
        }
        if self.settle != d.settle {
            parts.push(format!("settle{}", self.settle));
        }
        if self.road_seed != d.road_seed {
            parts.push(format!("road{}", self.road_seed));
        }
        if self.budget != d.budget {
            parts.push(format!("budget{}", self.budget));
        }
        if self.search_seed != d.search_seed {
            parts.push(format!("search{}", self.search_seed));
        }
        for set in &self.extra_sets {
            parts.push(set.replace('=', "-"));
        }
        parts.join("_")
    }

    /// The settings every run of a preset shares (road, times), as `NAME=VALUE`.
    pub fn fixed_sets(&self, preset: &Preset, speed: f64) -> Vec<String> {
        let mut sets: Vec<String> = preset
            .sets()
            .into_iter()
            .filter(|s| {
                let name = s.split('=').next().unwrap_or_default();
                !self
                    .extra_sets
                    .iter()
                    .any(|e| e.split('=').next() == Some(name))
            })
            .collect();
        sets.extend(self.extra_sets.iter().cloned());
        sets.extend([
            "road_source=internal".to_string(),
            format!("road_class={}", self.road_class),
            format!("seed={}", self.road_seed),
            format!("speed={speed}"),
            format!("t_settle={}", self.settle),
        ]);
        sets
    }

    /// The settings of one run: `fixed_sets`, the layout and, if given, `X`.
    pub fn run_sets(
        &self,
        preset: &Preset,
        speed: f64,
        layout: &str,
        x: Option<&[f64; 4]>,
    ) -> Vec<String> {
        let mut sets = self.fixed_sets(preset, speed);
        sets.push(format!("layout={layout}"));
        for (t, v) in TUNED.iter().zip(x.into_iter().flatten()) {
            sets.push(format!("{}={v}", t.name));
        }
        sets
    }
}

/// One optimisation: a layout at a speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    pub layout: Layout,
    pub speed: f64,
}

impl Case {
    pub fn all() -> Vec<Case> {
        let mut v = Vec::new();
        for layout in [Layout::S1, Layout::S2] {
            for speed in super::published::SPEEDS {
                v.push(Case { layout, speed });
            }
        }
        v
    }

    /// `S1_10`, ...
    pub fn id(&self) -> String {
        format!("{}_{}", self.layout.name(), self.speed)
    }

    /// The optimisation request of this case.
    pub fn request(
        &self,
        fmu: &Path,
        preset: &Preset,
        s: &Settings,
        out: PathBuf,
    ) -> OptimizeRequest {
        let sets = s.run_sets(preset, self.speed, self.layout.name(), None);
        let anneal = AnnealConfig {
            seed: s.search_seed,
            budget: s.budget,
            chain_length: s.chain_length,
            polish: PolishConfig {
                budget_fraction: s.polish_fraction,
                min_step: s.polish_min_step,
                ..PolishConfig::default()
            },
            stop: StopRule {
                patience: s.patience,
                ..StopRule::default()
            },
            ..AnnealConfig::default()
        };
        OptimizeRequest {
            fmu: fmu.to_path_buf(),
            objective: ObjectiveRequest {
                params: TUNED.iter().map(Tuned::param).collect(),
                sets,
                objectives: INDICES.iter().map(|i| format!("final:{}", i.rms)).collect(),
                baseline: vec!["layout=S0".into()],
                penalty: Some(s.penalty.clone()),
                times: SimTimes {
                    start: Some(0.0),
                    stop: Some(s.stop),
                    step: Some(s.comm_step),
                    settle: 0.0,
                },
            },
            starts: TUNED.iter().map(Tuned::start_list).collect(),
            anneal,
            threads: s.threads,
            journal: None,
            out,
        }
    }
}

/// What a case found (everything the tables, plots and summary need).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CaseResult {
    pub layout: String,
    pub speed: f64,
    /// Best `[b1, b2, c1, c2]`.
    pub x: [f64; 4],
    pub f: f64,
    /// The six RMS values at `x`.
    pub rms: [f64; 6],
    /// The six RMS values of S0 (the baseline run).
    pub s0: [f64; 6],
    /// Whether any index is worse than S0's at `x`.
    pub penalised: bool,
    /// Coordinates of `x` on a bound of the box.
    pub on_bounds: Vec<String>,
    pub evaluations: usize,
    pub cache_hits: usize,
    pub failed: usize,
    /// Simulated by this invocation / answered by the journal.
    pub computed: usize,
    pub from_journal: usize,
    pub wall_seconds: f64,
    /// `(evaluations, best f)` after each lookup.
    #[serde(skip)]
    pub convergence: Vec<(usize, f64)>,
    pub folder: PathBuf,
}

impl CaseResult {
    /// The sum of the six ratios (the objective without penalty).
    pub fn ratio_sum(&self) -> f64 {
        self.rms.iter().zip(&self.s0).map(|(v, b)| v / b).sum()
    }

    pub fn from_outcome(
        case: &Case,
        o: &StudyOutcome,
        folder: PathBuf,
        wall: f64,
    ) -> Result<CaseResult, String> {
        let best = o
            .result
            .best
            .as_ref()
            .ok_or_else(|| format!("case {}: no evaluation succeeded", case.id()))?;
        let baseline = o
            .baseline
            .as_ref()
            .ok_or_else(|| format!("case {}: no baseline", case.id()))?;
        let arr6 = |v: &[f64]| -> Result<[f64; 6], String> {
            v.try_into()
                .map_err(|_| format!("case {}: expected 6 terms, got {}", case.id(), v.len()))
        };
        let rms = arr6(&best.terms)?;
        let s0 = arr6(baseline)?;
        let x: [f64; 4] = best
            .x
            .as_slice()
            .try_into()
            .map_err(|_| format!("case {}: expected 4 parameters", case.id()))?;
        let on_bounds = TUNED
            .iter()
            .zip(x)
            .filter_map(|(t, v)| {
                if v <= t.lower {
                    Some(format!("{} = {} (lower bound)", t.name, t.lower))
                } else if v >= t.upper {
                    Some(format!("{} = {} (upper bound)", t.name, t.upper))
                } else {
                    None
                }
            })
            .collect();
        let r = &o.result;
        Ok(CaseResult {
            layout: case.layout.name().into(),
            speed: case.speed,
            x,
            f: best.f,
            rms,
            s0,
            penalised: rms.iter().zip(&s0).any(|(v, b)| v > b),
            on_bounds,
            evaluations: r.counts.evaluations,
            cache_hits: r.counts.cache_hits,
            failed: r.counts.failed,
            computed: o.report.computed,
            from_journal: o.report.from_journal,
            wall_seconds: wall,
            convergence: r
                .history
                .iter()
                .map(|h| (h.evaluations, h.best_f))
                .collect(),
            folder,
        })
    }
}

/// Run one case; a journal left by another FMU build or other settings is
/// moved aside (`journal.stale-N.jsonl`) and the case starts afresh.
#[allow(clippy::too_many_arguments)]
pub fn run_case(
    case: &Case,
    fmu: &Path,
    preset: &Preset,
    s: &Settings,
    folder: &Path,
    stop: &AtomicBool,
    progress: &dyn Fn(&Progress),
    warn: &dyn Fn(&str),
) -> Result<CaseResult, String> {
    let req = case.request(fmu, preset, s, folder.to_path_buf());
    let started = Instant::now();
    let hooks = Hooks {
        stop,
        progress: Some(progress),
        on_failure: None,
    };
    let outcome = match optimize(&req, hooks) {
        Err(StudyError::Journal(JournalError::Mismatch { path, differences })) => {
            let aside = super::move_aside(&path)?;
            warn(&format!(
                "case {}: the journal was written for another FMU build or other settings ({}); \
                 moved it to {} and starting afresh",
                case.id(),
                differences.first().map(String::as_str).unwrap_or("?"),
                aside.display()
            ));
            optimize(&req, hooks)
        }
        other => other,
    }
    .map_err(|e| format!("case {}: {e}", case.id()))?;
    CaseResult::from_outcome(
        case,
        &outcome,
        folder.to_path_buf(),
        started.elapsed().as_secs_f64(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_box_reads_as_the_optimiser_takes_it() {
        let params: Vec<String> = TUNED.iter().map(Tuned::param).collect();
        assert_eq!(
            params,
            ["b1=0:3000", "b2=0:3000", "c1=0:10000", "c2=0:10000"]
        );
        assert_eq!(TUNED[0].start_list(), "b1=980,1960,2940");
        assert_eq!(TUNED[3].start_list(), "c2=2800,5600,8400");
    }

    #[test]
    fn a_run_sets_the_road_then_the_layout_then_x() {
        let s = Settings::default();
        let p = Preset::fmu_defaults();
        let sets = s.run_sets(&p, 15.0, "S2", Some(&[1.0, 2.5, 3.0, 4.0]));
        assert!(sets.contains(&"speed=15".to_string()));
        assert_eq!(
            sets[sets.len() - 5..],
            ["layout=S2", "b1=1", "b2=2.5", "c1=3", "c2=4"]
        );
        assert_eq!(
            s.run_sets(&p, 10.0, "S0", None).last().unwrap(),
            "layout=S0"
        );
    }
}

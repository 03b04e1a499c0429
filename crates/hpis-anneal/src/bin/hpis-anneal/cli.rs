//! The command line (clap) and its translation into study requests.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use hpis_anneal::anneal::{
    AnnealConfig, EliteConfig, Improvements, Neighbourhood, PolishConfig, PruneConfig, StartGrid,
    StopRule,
};
use hpis_anneal::commands::{OptimizeRequest, SimulateRequest, StudyError};
use hpis_anneal::objective::{ObjectiveRequest, SimTimes};

const EXAMPLE: &str = "\
Example (the HPIS paper's study of the series layout S2 against S0):
  hpis-anneal optimize --fmu hpis.fmu \\
    --param b1=0:3000 --param b2=0:3000 --param c1=0:10000 --param c2=0:10000 \\
    --start b1=980,1960,2940 --start b2=980,1960,2940 \\
    --start c1=2800,5600,8400 --start c2=2800,5600,8400 \\
    --set layout=S2 --baseline layout=S0 --penalty step:200 \\
    --objective final:rms_body_acc --objective final:rms_pitch_acc \\
    --objective final:rms_sws_front --objective final:rms_sws_rear \\
    --objective final:rms_dtl_front --objective final:rms_dtl_rear \\
    --seed 1 --threads 2 --budget 20000 --out results/s2

Rerun the same command to resume an interrupted study (Ctrl-C, kill) from
its journal; a finished study is then answered from the journal at once.";

#[derive(Parser, Debug)]
#[command(
    name = "hpis-anneal",
    version,
    about = "Tune the parameters of any FMI 2.0 Co-Simulation FMU by improved simulated annealing"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Minimise an objective over a box of Real parameters.
    #[command(after_help = EXAMPLE)]
    Optimize(Box<OptimizeArgs>),
    /// Run the FMU once and print final values.
    Simulate(SimulateArgs),
}

#[derive(Args, Debug)]
pub struct OptimizeArgs {
    /// The FMU (FMI 2.0 Co-Simulation, with a binary for this platform: linux64 or win64).
    #[arg(long, value_name = "FILE")]
    pub fmu: PathBuf,
    /// A tuned Real parameter (or input) and its bounds; repeat per parameter.
    #[arg(long = "param", value_name = "NAME=LO:HI", required = true)]
    pub params: Vec<String>,
    /// A value fixed for every run (Real, Integer, Boolean, enumeration item, String).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
    /// An objective term: final:NAME, rms:NAME, target:NAME=V or target:rms:NAME=V,
    /// optionally with @WEIGHT; repeat to add terms.
    #[arg(long = "objective", value_name = "TERM", required = true)]
    pub objectives: Vec<String>,
    /// Overrides of a baseline run; the objective becomes sum w_k J_k/J_k(base) + penalty.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub baseline: Vec<String>,
    /// Penalty of the baseline mode [default with --baseline: step:200].
    #[arg(long, value_name = "step:P|graded:W|none")]
    pub penalty: Option<String>,
    /// Simulation start time (T), or multi-start values of a tuned parameter
    /// (NAME=V1,V2,...; repeat per parameter).
    #[arg(
        long = "start",
        value_name = "T|NAME=V1,V2,...",
        allow_hyphen_values = true
    )]
    pub start: Vec<String>,
    /// Simulation stop time [default: the FMU's DefaultExperiment].
    #[arg(long, allow_hyphen_values = true)]
    pub stop: Option<f64>,
    /// Communication step size [default: the FMU's DefaultExperiment].
    #[arg(long)]
    pub step: Option<f64>,
    /// Seconds after the start before rms: terms count.
    #[arg(long, default_value_t = 0.0)]
    pub settle: f64,

    #[arg(long, default_value_t = AnnealConfig::default().seed)]
    pub seed: u64,
    /// Worker threads, one FMU instance each [default: the number of cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Objective evaluations to spend (repeated points are free with memory).
    #[arg(long, default_value_t = AnnealConfig::default().budget)]
    pub budget: usize,
    /// The evaluation journal (resume, memory) [default: OUT/journal.jsonl].
    #[arg(long, value_name = "PATH")]
    pub journal: Option<PathBuf>,
    /// Output folder: result.json, convergence.csv, run.json, failures.log.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,

    /// Initial temperature.
    #[arg(long, default_value_t = AnnealConfig::default().initial_temperature)]
    pub t0: f64,
    /// Geometric cooling factor per temperature stage.
    #[arg(long, default_value_t = AnnealConfig::default().cooling_factor)]
    pub cooling: f64,
    /// A chain stops below this temperature.
    #[arg(long, default_value_t = AnnealConfig::default().min_temperature)]
    pub t_min: f64,
    /// Proposals per chain per temperature stage.
    #[arg(long, default_value_t = AnnealConfig::default().chain_length)]
    pub chain_length: usize,
    /// Move size (standard deviation) as a fraction of each range.
    #[arg(long, default_value_t = AnnealConfig::default().step_size)]
    pub step_size: f64,
    /// Which coordinates a move changes: one (chosen at random) or all.
    #[arg(long, value_enum, default_value_t = MoveArg::One)]
    pub moves: MoveArg,
    /// Target acceptance rate of adaptive cooling at the start ...
    #[arg(long, default_value_t = AnnealConfig::default().initial_acceptance)]
    pub initial_acceptance: f64,
    /// ... falling geometrically to this at the end of the annealing budget.
    #[arg(long, default_value_t = AnnealConfig::default().final_acceptance)]
    pub final_acceptance: f64,
    /// Start-grid values per dimension without --start NAME=... (cell centres).
    #[arg(long, default_value_t = StartGrid::default().points_per_dimension)]
    pub grid_points: usize,
    /// Share of the budget kept for the local search.
    #[arg(long, default_value_t = PolishConfig::default().budget_fraction)]
    pub polish_fraction: f64,
    /// Points polished by the local search.
    #[arg(long, default_value_t = PolishConfig::default().points)]
    pub polish_points: usize,
    /// First local-search step, as a fraction of each range.
    #[arg(long, default_value_t = PolishConfig::default().initial_step)]
    pub polish_step: f64,
    /// Local search stops below this step (fraction of each range).
    #[arg(long, default_value_t = PolishConfig::default().min_step)]
    pub polish_min_step: f64,
    /// Early local search: a compass search from the box's centre before the start points,
    /// then from this many of the best start points if they are better (0: neither).
    #[arg(long, default_value_t = PolishConfig::default().early_points)]
    pub early_points: usize,
    /// First step of the early local search (fraction of each range).
    #[arg(long, default_value_t = PolishConfig::default().early_step)]
    pub early_step: f64,
    /// The early local search stops below this step (fraction of each range).
    #[arg(long, default_value_t = PolishConfig::default().early_min_step)]
    pub early_min_step: f64,
    /// No compass search during annealing (by default one runs from each new best point
    /// annealing finds, and the chain that found it moves to where it ends).
    #[arg(long)]
    pub no_anneal_polish: bool,
    /// First step of the compass searches during annealing (fraction of each range).
    #[arg(long, default_value_t = PolishConfig::default().anneal_step)]
    pub anneal_polish_step: f64,
    /// They stop below this step (fraction of each range).
    #[arg(long, default_value_t = PolishConfig::default().anneal_min_step)]
    pub anneal_polish_min_step: f64,
    /// Evaluations one compass search during annealing may use.
    #[arg(long, default_value_t = PolishConfig::default().anneal_evaluations)]
    pub anneal_polish_evaluations: usize,
    /// Also every this many annealing evaluations, a compass search from the best chain's
    /// current point (0: only from new best points).
    #[arg(long, default_value_t = PolishConfig::default().anneal_period)]
    pub anneal_polish_period: usize,
    /// No pruning of the start chains (by default only the best --prune-keep go on after
    /// --prune-rounds annealing rounds).
    #[arg(long)]
    pub no_prune: bool,
    /// Chains kept by pruning.
    #[arg(long, default_value_t = PruneConfig::default().keep)]
    pub prune_keep: usize,
    /// Annealing rounds of every chain before pruning.
    #[arg(long, default_value_t = PruneConfig::default().rounds)]
    pub prune_rounds: usize,
    /// Stop rule: annealing stops after max(PATIENCE * budget, G) evaluations without a gain,
    /// G the evaluation of the last gain; the final local search then runs to convergence.
    #[arg(long, default_value_t = StopRule::default().patience)]
    pub patience: f64,
    /// A gain lowers the best f by more than this * max(1, |best f|).
    #[arg(long, default_value_t = StopRule::default().tolerance)]
    pub gain_tolerance: f64,
    /// Spend the whole budget (no stop rule); --budget is a hard cap either way.
    #[arg(long)]
    pub no_auto_stop: bool,
    /// Size of the elite archive.
    #[arg(long, default_value_t = EliteConfig::default().size)]
    pub elite: usize,
    /// Minimum distance between elite points (fraction of each range).
    #[arg(long, default_value_t = EliteConfig::default().separation)]
    pub elite_separation: f64,

    /// Plain geometric cooling (T <- cooling * T per stage).
    #[arg(long)]
    pub no_adaptive: bool,
    /// One chain from the centre of the box.
    #[arg(long)]
    pub no_multistart: bool,
    /// No local search after annealing.
    #[arg(long)]
    pub no_local_search: bool,
    /// No evaluation cache or elite archive (repeated points are charged).
    #[arg(long)]
    pub no_memory: bool,
    /// One worker.
    #[arg(long)]
    pub no_parallel: bool,
    /// Show progress even when stderr is not a terminal.
    #[arg(long)]
    pub progress: bool,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveArg {
    One,
    All,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[arg(long, value_name = "FILE")]
    pub fmu: PathBuf,
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
    /// Variables to print [default: every output].
    #[arg(long = "output", value_name = "NAME")]
    pub outputs: Vec<String>,
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<f64>,
    #[arg(long, allow_hyphen_values = true)]
    pub stop: Option<f64>,
    #[arg(long)]
    pub step: Option<f64>,
}

impl OptimizeArgs {
    /// The study request, or why the arguments cannot make one.
    pub fn request(&self) -> Result<OptimizeRequest, StudyError> {
        let mut start_time = None;
        let mut starts = Vec::new();
        for s in &self.start {
            if s.contains('=') {
                starts.push(s.clone());
            } else {
                let t: f64 = s.parse().map_err(|_| {
                    StudyError::Invalid(format!(
                        "--start {s:?}: give a start time (a number) or start values \
                         NAME=V1,V2,..."
                    ))
                })?;
                if start_time.replace(t).is_some() {
                    return Err(StudyError::Invalid("--start time is given twice".into()));
                }
            }
        }
        let threads = match self.threads {
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let anneal = AnnealConfig {
            seed: self.seed,
            budget: self.budget,
            initial_temperature: self.t0,
            cooling_factor: self.cooling,
            min_temperature: self.t_min,
            chain_length: self.chain_length,
            step_size: self.step_size,
            neighbourhood: match self.moves {
                MoveArg::One => Neighbourhood::One,
                MoveArg::All => Neighbourhood::All,
            },
            initial_acceptance: self.initial_acceptance,
            final_acceptance: self.final_acceptance,
            starts: StartGrid {
                points_per_dimension: self.grid_points,
                explicit: Vec::new(),
            },
            polish: PolishConfig {
                budget_fraction: self.polish_fraction,
                points: self.polish_points,
                initial_step: self.polish_step,
                min_step: self.polish_min_step,
                early_points: self.early_points,
                early_step: self.early_step,
                early_min_step: self.early_min_step,
                in_anneal: !self.no_anneal_polish,
                anneal_step: self.anneal_polish_step,
                anneal_min_step: self.anneal_polish_min_step,
                anneal_evaluations: self.anneal_polish_evaluations,
                anneal_period: self.anneal_polish_period,
            },
            stop: StopRule {
                enabled: !self.no_auto_stop,
                patience: self.patience,
                tolerance: self.gain_tolerance,
            },
            prune: PruneConfig {
                enabled: !self.no_prune,
                keep: self.prune_keep,
                rounds: self.prune_rounds,
            },
            elite: EliteConfig {
                size: self.elite,
                separation: self.elite_separation,
            },
            improvements: Improvements {
                adaptive: !self.no_adaptive,
                multistart: !self.no_multistart,
                local_search: !self.no_local_search,
                memory: !self.no_memory,
                parallel: !self.no_parallel,
            },
        };
        Ok(OptimizeRequest {
            fmu: self.fmu.clone(),
            objective: ObjectiveRequest {
                params: self.params.clone(),
                sets: self.sets.clone(),
                objectives: self.objectives.clone(),
                baseline: self.baseline.clone(),
                penalty: self.penalty.clone(),
                times: SimTimes {
                    start: start_time,
                    stop: self.stop,
                    step: self.step,
                    settle: self.settle,
                },
            },
            starts,
            anneal,
            threads,
            journal: self.journal.clone(),
            out: self.out.clone(),
        })
    }
}

impl SimulateArgs {
    pub fn request(&self) -> SimulateRequest {
        SimulateRequest {
            fmu: self.fmu.clone(),
            sets: self.sets.clone(),
            outputs: self.outputs.clone(),
            start: self.start,
            stop: self.stop,
            step: self.step,
        }
    }
}

//! The command lines of `study`, `calibrate` and `study-evidence`.

use std::path::PathBuf;

use clap::Args;

use hpis_anneal::objective::Penalty;

use super::cases::{DEFAULT_BUDGET, DEFAULT_SETTLE, DEFAULT_STOP, Settings};
use super::preset;

/// `cargo xtask study`.
#[derive(Debug, Args)]
#[command(
    after_help = "Non-default settings write results/<tag>/<preset>/ instead of \
                        results/<preset>/. A rerun takes every evaluation from the journals."
)]
pub struct StudyArgs {
    /// A preset of presets/ to run (repeatable; default: all).
    #[arg(long = "preset", value_name = "NAME")]
    pub presets: Vec<String>,
    #[command(flatten)]
    pub settings: SettingsArgs,
    /// Write the results here instead of results/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Delete the journals first (evaluate everything again).
    #[arg(long)]
    pub fresh: bool,
    /// Use this .fmu instead of building target/fmu/hpis.fmu.
    #[arg(long, value_name = "PATH")]
    pub fmu: Option<PathBuf>,
}

/// The study's settings that a command line may change.
#[derive(Debug, Args)]
pub struct SettingsArgs {
    /// The penalty of a candidate worse than S0 in any index: step:P, graded:W or none.
    #[arg(long, default_value = "step:200", value_parser = penalty)]
    pub penalty: String,
    /// Evaluations per case.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_BUDGET)]
    pub budget: usize,
    /// Simulated seconds per evaluation.
    #[arg(long, value_name = "T", default_value_t = DEFAULT_STOP)]
    pub stop: f64,
    /// Seconds before the running RMS starts (FMU parameter t_settle).
    #[arg(long, value_name = "S", default_value_t = DEFAULT_SETTLE)]
    pub settle: f64,
    /// Road realisation (FMU parameter seed), the same for every run.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub road_seed: u64,
    /// Seed of the search's random streams.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub search_seed: u64,
    /// An FMU setting on top of the preset's (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
    /// Worker threads, one FMU instance each (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

fn penalty(p: &str) -> Result<String, String> {
    Penalty::parse(p).map(|_| p.to_owned())
}

/// The default thread count, or `threads` (at least 1).
pub fn threads(threads: Option<usize>) -> usize {
    threads.map_or(Settings::default().threads, |t| t.max(1))
}

impl SettingsArgs {
    pub fn settings(&self) -> Result<Settings, String> {
        let mut s = Settings {
            penalty: self.penalty.clone(),
            budget: self.budget,
            stop: self.stop,
            settle: self.settle,
            road_seed: self.road_seed,
            search_seed: self.search_seed,
            threads: threads(self.threads),
            ..Settings::default()
        };
        for set in &self.sets {
            let name = set
                .split_once('=')
                .map(|(n, _)| n.trim())
                .unwrap_or_default();
            if name.is_empty() {
                return Err(format!("--set {set:?}: write NAME=VALUE"));
            }
            if preset::reserved().contains(&name) {
                return Err(format!("--set {set:?}: {name} is set by the study itself"));
            }
            s.extra_sets.push(set.clone());
        }
        if !(s.stop > s.settle && s.settle >= 0.0) {
            return Err(format!(
                "need 0 <= --settle < --stop, got settle {} and stop {}",
                s.settle, s.stop
            ));
        }
        Ok(s)
    }
}

/// `cargo xtask calibrate`: writes presets/paper.toml and presets/paper.calibration.json.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Evaluations per rear-track mode (with --joint: per hypothesis and seed).
    #[arg(long, value_name = "N", default_value_t = 30000)]
    pub budget: usize,
    /// A rear-track mode to fit (repeatable; default: delayed and same, with --joint all three).
    #[arg(long = "mode", value_name = "MODE", value_parser = super::calibrate::ALL_MODES)]
    pub modes: Vec<String>,
    /// Fit S0, S1 and S2 at Table 2's X to all of Table 3, per hypothesis; writes
    /// presets/paper_joint.toml and results/calibration/joint-T<stop>/.
    #[arg(long)]
    pub joint: bool,
    /// With --joint: simulated seconds per run (default: the study's 120).
    #[arg(long, value_name = "SECONDS")]
    pub stop: Option<f64>,
    /// With --joint: c_replaces_orifice value to fit (repeatable; default: both).
    #[arg(long = "replaces", value_name = "BOOL")]
    pub replaces: Vec<bool>,
    /// With --joint: a reading of Table 2's S1 c2 (repeatable; default: 316.1 and 7316.1).
    #[arg(long = "s1-c2", value_name = "N.s/m")]
    pub s1_c2: Vec<f64>,
    /// With --joint: a strut_model to fit (repeatable; default: both).
    #[arg(long = "strut", value_name = "MODEL", value_parser = super::joint::STRUT_MODELS)]
    pub struts: Vec<String>,
    /// With --joint: a search seed (repeatable; default: 1).
    #[arg(long = "seed", value_name = "N")]
    pub seeds: Vec<u64>,
    /// Report the fit without writing the preset.
    #[arg(long)]
    pub no_write: bool,
    /// Worker threads, one FMU instance each (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Use this .fmu instead of building target/fmu/hpis.fmu.
    #[arg(long, value_name = "PATH")]
    pub fmu: Option<PathBuf>,
}

/// `cargo xtask study-evidence`: writes results/evidence/.
#[derive(Debug, Args)]
pub struct EvidenceArgs {
    /// The preset to measure.
    #[arg(long, value_name = "NAME", default_value = preset::DEFAULT)]
    pub preset: String,
    /// Road seeds 1..=N.
    #[arg(long, value_name = "N", default_value_t = 20)]
    pub seeds: u64,
    /// Vehicle speed [m/s].
    #[arg(long, value_name = "V", default_value_t = 10.0)]
    pub speed: f64,
    /// Instead: optimise the 10 m/s cases once per budget (comma-separated).
    #[arg(long, value_name = "B1,B2,...", value_delimiter = ',')]
    pub budgets: Vec<usize>,
    /// Write here instead of results/evidence/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads, one FMU instance each (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Use this .fmu instead of building target/fmu/hpis.fmu.
    #[arg(long, value_name = "PATH")]
    pub fmu: Option<PathBuf>,
}

/// The `.fmu` to use: `given`, or the one `cargo xtask fmu` builds.
pub fn fmu_path(given: &Option<PathBuf>) -> Result<PathBuf, String> {
    match given {
        Some(p) if p.is_file() => Ok(p.clone()),
        Some(p) => Err(format!("--fmu {}: no such file", p.display())),
        None => crate::fmu::build(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct T {
        #[command(flatten)]
        s: StudyArgs,
    }

    #[test]
    fn reads_repeated_values_and_refuses_bad_ones() {
        let t = T::try_parse_from([
            "t",
            "--preset",
            "a",
            "--fresh",
            "--preset=b",
            "--budget",
            "7",
            "--set",
            "m1=600",
        ])
        .unwrap();
        assert_eq!(t.s.presets, ["a", "b"]);
        assert!(t.s.fresh);
        let s = t.s.settings.settings().unwrap();
        assert_eq!(
            (s.budget, s.extra_sets.clone()),
            (7, vec!["m1=600".to_string()])
        );
        assert_eq!(s.tag(), "budget7_m1-600");
        assert!(T::try_parse_from(["t", "--budget", "x"]).is_err());
        assert!(T::try_parse_from(["t", "--what"]).is_err());
        assert!(T::try_parse_from(["t", "--penalty", "cliff:3"]).is_err());
        let reserved = T::try_parse_from(["t", "--set", "b1=3"]).unwrap();
        assert!(reserved.s.settings.settings().is_err());
        let short = T::try_parse_from(["t", "--stop", "4", "--settle", "5"]).unwrap();
        assert!(short.s.settings.settings().is_err());
    }

    #[test]
    fn defaults_are_the_study_defaults() {
        let t = T::try_parse_from(["t"]).unwrap();
        let s = t.s.settings.settings().unwrap();
        assert_eq!(s, Settings::default());
        assert_eq!(s.tag(), "");
    }
}

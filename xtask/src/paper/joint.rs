//! `cargo xtask calibrate --joint`: one vehicle for all of Table 3. S0 at
//! its defaults, S1 at the paper's S1 X and S2 at its S2 X (Table 2) are
//! simulated per candidate, and the 18 RMS values are fitted to Table 3's
//! three rows (10 m/s, class B). The same fit is repeated per hypothesis
//! about the paper's model (`c_replaces_orifice`, rear track, the S1 c2
//! reading, `strut_model`) and per search seed: the misfits compare the
//! hypotheses, the seeds show whether the search finds the same minimum.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;
use serde_json::json;

use fmi2_import::{Fmu, Value};
use hpis_anneal::anneal::{Evaluation, SearchBox, Worker, WorkerFailure};

use super::args::{self, CalibrateArgs};
use super::calibrate::{DIMS, Dim, MAX_STATIC, fit_config, open_journal, run_fit, vehicle};
use super::cases::Settings;
use super::preset::{self, Preset};
use super::progress::Bar;
use super::published::{
    INDICES, TABLE2_S1, TABLE2_S1_ALT, TABLE2_S2, TABLE3_S0, TABLE3_S1, TABLE3_S2,
};
use super::sim::{self, Runner};
use super::template::Templates;

const TEXT: Templates = Templates(include_str!("templates/joint.md"));

/// The linear strut's damper in place of the orifice's `Cp`.
pub const C0_DIM: Dim = Dim {
    name: "c0",
    lower: 300.0,
    upper: 30000.0,
    unit: "N·s/m",
    why: "linear strut damping; 0.006-0.6 of the body's critical damping per strut (about 50 kN·s/m)",
};

pub const REAR_TRACKS: [&str; 3] = ["same", "delayed", "independent"];
pub const STRUT_MODELS: [&str; 2] = ["nonlinear", "linear"];
pub const S1_C2: [f64; 2] = [TABLE2_S1[3], TABLE2_S1_ALT[3]];

/// Table 3's three rows, in S0, S1, S2 order.
const TARGETS: [[f64; 6]; 3] = [TABLE3_S0, TABLE3_S1, TABLE3_S2];
const ROWS: [&str; 3] = ["S0", "S1", "S2"];

/// One hypothesis about the paper's model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hypothesis {
    pub c_replaces_orifice: bool,
    pub rear_track: String,
    pub s1_c2: f64,
    pub strut_model: String,
}

impl Hypothesis {
    /// A folder name.
    pub fn tag(&self) -> String {
        format!(
            "{}-{}-c2_{}-{}",
            if self.c_replaces_orifice {
                "replaces"
            } else {
                "adds"
            },
            self.rear_track,
            self.s1_c2,
            self.strut_model
        )
    }

    fn linear(&self) -> bool {
        self.strut_model == "linear"
    }

    /// The fitted quantities: `DIMS`, with `c0` for `Cp` when the strut is linear.
    pub fn dims(&self) -> Vec<Dim> {
        let mut d = DIMS.to_vec();
        if self.linear() {
            d[7] = C0_DIM;
        }
        d
    }

    fn s1_x(&self) -> [f64; 4] {
        [TABLE2_S1[0], TABLE2_S1[1], TABLE2_S1[2], self.s1_c2]
    }
}

/// Sum of squared relative errors over the 18 values (`rms[row][index]`).
pub fn misfit(rms: &[[f64; 6]; 3]) -> f64 {
    row_misfits(rms).iter().sum()
}

fn row_misfits(rms: &[[f64; 6]; 3]) -> [f64; 3] {
    std::array::from_fn(|r| {
        rms[r]
            .iter()
            .zip(&TARGETS[r])
            .map(|(v, t)| ((v - t) / t).powi(2))
            .sum()
    })
}

/// The FMU settings of a point `x` of `dims`: `vehicle`, with `c0` named for a linear strut.
fn settings(x: &[f64], m3: f64, linear: bool) -> Vec<(String, f64)> {
    let mut v = vehicle(x, m3);
    if linear {
        v[7].0 = "c0".into();
    }
    v
}

struct JointWorker {
    runner: Runner,
    /// Fixed settings of the S0, S1 and S2 runs.
    base: [Vec<(String, Value)>; 3],
    m3: f64,
    linear: bool,
    stop: f64,
    step: f64,
}

impl JointWorker {
    fn run(
        &mut self,
        row: usize,
        x: &[f64],
        extra: &[&str],
    ) -> Result<(Vec<f64>, Vec<f64>), String> {
        let mut values = self.base[row].clone();
        values.extend(
            settings(x, self.m3, self.linear)
                .into_iter()
                .map(|(n, v)| (n, Value::Real(v))),
        );
        self.runner
            .rms(&sim::spec(values, self.stop, self.step, Vec::new()), extra)
    }
}

impl Worker for JointWorker {
    fn evaluate(&mut self, x: &[f64]) -> Result<Evaluation, WorkerFailure> {
        let mut rms = [[0.0; 6]; 3];
        let mut terms = Vec::with_capacity(20);
        for row in 0..3 {
            let extra: &[&str] = if row == 0 {
                &["x1_static", "x2_static"]
            } else {
                &[]
            };
            match self.run(row, x, extra) {
                Err(e) => return Ok(Evaluation::failed(format!("{}: {e}", ROWS[row]))),
                Ok((r, more)) => {
                    if row == 0 && (more[0].abs() > MAX_STATIC || more[1].abs() > MAX_STATIC) {
                        return Ok(Evaluation::failed(format!(
                            "static strut compression {:.3} m / {:.3} m is outside ±{MAX_STATIC} m",
                            more[0], more[1]
                        )));
                    }
                    rms[row].copy_from_slice(&r);
                    terms.extend(r);
                    terms.extend(more);
                }
            }
        }
        Ok(Evaluation::with_terms(misfit(&rms), terms))
    }
}

/// What one fit (a hypothesis, a search seed) found.
#[derive(Debug, Clone, Serialize)]
pub struct JointFit {
    pub hypothesis: Hypothesis,
    pub seed: u64,
    pub dims: Vec<String>,
    pub x: Vec<f64>,
    pub f: f64,
    /// Per row (S0, S1, S2): the misfit, the RMS values, our / paper − 1.
    pub row_f: [f64; 3],
    pub rms: [[f64; 6]; 3],
    pub residual: [[f64; 6]; 3],
    pub x1_static: f64,
    pub x2_static: f64,
    pub evaluations: usize,
    pub computed: usize,
    pub wall_seconds: f64,
    pub on_bounds: Vec<String>,
}

#[allow(clippy::too_many_arguments)]
fn fit(
    fmu: &Arc<Fmu>,
    fingerprint: &str,
    s: &Settings,
    h: &Hypothesis,
    seed: u64,
    budget: usize,
    out: &Path,
    bar: &Bar,
    offset: u64,
) -> Result<JointFit, String> {
    let started = Instant::now();
    let m3 = sim::real_start(fmu, "m3")?;
    let dims = h.dims();
    let mut common = s.fixed_sets(&Preset::fmu_defaults(), 10.0);
    common.push(format!("rear_track={}", h.rear_track));
    common.push(format!("strut_model={}", h.strut_model));
    common.push(format!("c_replaces_orifice={}", h.c_replaces_orifice));
    let row_sets = |layout: &str, x: Option<[f64; 4]>| {
        let mut v = common.clone();
        v.push(format!("layout={layout}"));
        if let Some(x) = x {
            for (n, val) in ["b1", "b2", "c1", "c2"].iter().zip(x) {
                v.push(format!("{n}={val}"));
            }
        }
        v
    };
    let sets = [
        row_sets("S0", None),
        row_sets("S1", Some(h.s1_x())),
        row_sets("S2", Some(TABLE2_S2)),
    ];
    let base = [
        sim::typed(fmu, &sets[0], "calibrate")?,
        sim::typed(fmu, &sets[1], "calibrate")?,
        sim::typed(fmu, &sets[2], "calibrate")?,
    ];
    let space = SearchBox::new(dims.iter().map(|d| (d.name, d.lower, d.upper)))
        .map_err(|e| e.to_string())?;
    // 16 chains: the quarter points of the geometry and the damping (what the body modes
    // depend on most), the centre of the axle masses and tyres.
    let explicit: Vec<Option<Vec<f64>>> = dims
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let w = d.upper - d.lower;
            Some(if matches!(k, 0 | 1 | 2 | 7) {
                vec![d.lower + 0.25 * w, d.lower + 0.75 * w]
            } else {
                vec![d.lower + 0.5 * w]
            })
        })
        .collect();
    let config = fit_config(seed, budget, explicit);
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let identity = json!({
        "task": "hpis xtask calibrate --joint",
        "fmu": { "guid": fmu.model_description().guid, "fingerprint": fingerprint },
        "fixed": sets,
        "parametrisation": dims.iter().map(|d| d.name).collect::<Vec<_>>(),
        "bounds": dims.iter().map(|d| [d.lower, d.upper]).collect::<Vec<_>>(),
        "J": "DI*m3*a*b",
        "m3": m3,
        "max_static": MAX_STATIC,
        "targets": TARGETS,
        "objective": "sum of squared relative errors over Table 3",
        "simulation": { "stop": s.stop, "step": s.comm_step },
    });
    let mut journal = open_journal(out, &identity, bar)?;
    let workers = (0..s.threads)
        .map(|i| {
            Ok(JointWorker {
                runner: Runner::new(fmu, &format!("joint-{i}"))?,
                base: base.clone(),
                m3,
                linear: h.linear(),
                stop: s.stop,
                step: s.comm_step,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let tag = h.tag();
    let result = run_fit(
        &space,
        &config,
        workers,
        &mut journal,
        bar,
        (offset, budget),
        &format!("joint {tag} seed {seed}"),
        out,
    )?;
    let best = result.best.as_ref().expect("run_fit has a best point");
    // terms: S0's six and its two static compressions, S1's six, S2's six.
    let t = &best.terms;
    let rms: [[f64; 6]; 3] = [
        t[0..6].try_into().map_err(|_| "bad terms")?,
        t[8..14].try_into().map_err(|_| "bad terms")?,
        t[14..20].try_into().map_err(|_| "bad terms")?,
    ];
    let on_bounds = dims
        .iter()
        .zip(&best.x)
        .filter(|(d, v)| **v <= d.lower || **v >= d.upper)
        .map(|(d, v)| format!("{} = {v}", d.name))
        .collect();
    Ok(JointFit {
        hypothesis: h.clone(),
        seed,
        dims: dims.iter().map(|d| d.name.to_owned()).collect(),
        x: best.x.clone(),
        f: best.f,
        row_f: row_misfits(&rms),
        residual: std::array::from_fn(|r| std::array::from_fn(|k| rms[r][k] / TARGETS[r][k] - 1.0)),
        rms,
        x1_static: t[6],
        x2_static: t[7],
        evaluations: result.counts.evaluations,
        computed: result.session.computed,
        wall_seconds: started.elapsed().as_secs_f64(),
        on_bounds,
    })
}

fn pct(v: f64) -> String {
    format!("{:+.1}", 100.0 * v)
}

/// The Markdown table of every fit's misfit, one line per hypothesis, one column per seed.
fn misfit_table(hyps: &[Hypothesis], seeds: &[u64], fits: &[JointFit]) -> String {
    let mut s = String::from("| c_replaces_orifice | rear_track | S1 c2 | strut_model |");
    for seed in seeds {
        let _ = write!(s, " misfit, seed {seed} |");
    }
    s.push_str(" best: S0 / S1 / S2 rows |\n|---|---|---|---|");
    for _ in seeds {
        s.push_str("---|");
    }
    s.push_str("---|\n");
    for h in hyps {
        let _ = write!(
            s,
            "| {} | {} | {} | {} |",
            h.c_replaces_orifice, h.rear_track, h.s1_c2, h.strut_model
        );
        let mine: Vec<&JointFit> = fits.iter().filter(|f| &f.hypothesis == h).collect();
        for seed in seeds {
            match mine.iter().find(|f| f.seed == *seed) {
                Some(f) => {
                    let _ = write!(s, " {:.4} |", f.f);
                }
                None => s.push_str(" |"),
            }
        }
        match mine.iter().min_by(|a, b| a.f.total_cmp(&b.f)) {
            Some(b) => {
                let _ = writeln!(
                    s,
                    " {:.4} / {:.4} / {:.4} |",
                    b.row_f[0], b.row_f[1], b.row_f[2]
                );
            }
            None => s.push_str(" |\n"),
        }
    }
    s
}

/// Per-index residuals of one fit, one line per row of Table 3.
fn residual_table(f: &JointFit) -> String {
    let mut s = String::from("| row |");
    for i in &INDICES {
        let _ = write!(s, " {} [%] |", i.label);
    }
    s.push_str(" row misfit |\n|---|");
    for _ in &INDICES {
        s.push_str("---|");
    }
    s.push_str("---|\n");
    for (r, row) in ROWS.iter().enumerate() {
        let _ = write!(s, "| {row} |");
        for v in &f.residual[r] {
            let _ = write!(s, " {} |", pct(*v));
        }
        let _ = writeln!(s, " {:.4} |", f.row_f[r]);
    }
    s
}

fn point_line(f: &JointFit, m3: f64) -> String {
    settings(&f.x, m3, f.hypothesis.linear())
        .iter()
        .map(|(n, v)| format!("{n} = {}", super::tables::sig4(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `cargo xtask calibrate --joint`.
pub fn run(a: &CalibrateArgs) -> Result<(), String> {
    let started = Instant::now();
    let mut s = Settings {
        threads: args::threads(a.threads),
        ..Settings::default()
    };
    if let Some(stop) = a.stop {
        s.stop = stop;
    }
    let pick = |given: &[String], all: &[&str]| -> Vec<String> {
        if given.is_empty() {
            all.iter().map(|m| m.to_string()).collect()
        } else {
            given.to_vec()
        }
    };
    let replaces: Vec<bool> = if a.replaces.is_empty() {
        vec![false, true]
    } else {
        a.replaces.clone()
    };
    let c2s: Vec<f64> = if a.s1_c2.is_empty() {
        S1_C2.to_vec()
    } else {
        a.s1_c2.clone()
    };
    let seeds: Vec<u64> = if a.seeds.is_empty() {
        vec![1]
    } else {
        a.seeds.clone()
    };
    let mut hyps = Vec::new();
    for strut in pick(&a.struts, &STRUT_MODELS) {
        for rear in pick(&a.modes, &REAR_TRACKS) {
            for &r in &replaces {
                for &c2 in &c2s {
                    hyps.push(Hypothesis {
                        c_replaces_orifice: r,
                        rear_track: rear.clone(),
                        s1_c2: c2,
                        strut_model: strut.clone(),
                    });
                }
            }
        }
    }
    let fmu_path = args::fmu_path(&a.fmu)?;
    let fmu = Fmu::open(&fmu_path).map_err(|e| e.to_string())?;
    let fingerprint = super::fmu_fingerprint(&fmu_path)?;
    let m3 = sim::real_start(&fmu, "m3")?;
    let out = crate::root()
        .join("results")
        .join("calibration")
        .join(format!("joint-T{}", s.stop));
    let runs = hyps.len() * seeds.len();
    let bar = Bar::new((a.budget * runs) as u64, "evaluations");
    let mut fits = Vec::new();
    for h in &hyps {
        for &seed in &seeds {
            let f = fit(
                &fmu,
                &fingerprint,
                &s,
                h,
                seed,
                a.budget,
                &out.join(h.tag()).join(format!("seed-{seed}")),
                &bar,
                (fits.len() * a.budget) as u64,
            )?;
            bar.println(&format!(
                "{} seed {seed}: misfit {:.5} (S0 {:.4}, S1 {:.4}, S2 {:.4}) after {} evaluations ({} simulated) in {:.1} s",
                h.tag(),
                f.f,
                f.row_f[0],
                f.row_f[1],
                f.row_f[2],
                f.evaluations,
                f.computed,
                f.wall_seconds
            ));
            fits.push(f);
        }
    }
    bar.finish();
    let best = fits
        .iter()
        .min_by(|a, b| a.f.total_cmp(&b.f))
        .ok_or("nothing fitted")?
        .clone();
    let wall = started.elapsed().as_secs_f64();
    let mut dims_text = String::new();
    for d in DIMS.iter().chain([&C0_DIM]) {
        let _ = writeln!(
            dims_text,
            "| {} | {}–{} {} | {} |",
            d.name, d.lower, d.upper, d.unit, d.why
        );
    }
    let report = TEXT.fill(
        "report",
        &[
            ("stop", s.stop.to_string()),
            ("settle", s.settle.to_string()),
            ("road_seed", s.road_seed.to_string()),
            ("budget", a.budget.to_string()),
            ("fits", runs.to_string()),
            ("wall", format!("{wall:.0}")),
            ("threads", s.threads.to_string()),
            ("dims", dims_text.trim_end().to_owned()),
            (
                "misfits",
                misfit_table(&hyps, &seeds, &fits).trim_end().to_owned(),
            ),
            ("best", best.hypothesis.tag()),
            ("best_seed", best.seed.to_string()),
            ("best_f", format!("{:.5}", best.f)),
            ("residuals", residual_table(&best).trim_end().to_owned()),
            ("point", point_line(&best, m3)),
            (
                "statics",
                format!("{:.4} m / {:.4} m", best.x1_static, best.x2_static),
            ),
            (
                "on_bounds",
                if best.on_bounds.is_empty() {
                    "none".into()
                } else {
                    best.on_bounds.join(", ")
                },
            ),
        ],
    );
    println!("{report}");
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    std::fs::write(out.join("hypotheses.md"), report.clone() + "\n").map_err(|e| e.to_string())?;
    let details = json!({
        "format": "hpis-joint-calibration",
        "version": 1,
        "dims": DIMS,
        "c0_dim": C0_DIM,
        "max_static": MAX_STATIC,
        "targets": TARGETS,
        "paper_x": { "S1": TABLE2_S1, "S1_c2": c2s, "S2": TABLE2_S2 },
        "settings": s,
        "budget_per_fit": a.budget,
        "seeds": seeds,
        "fits": fits,
        "best": best.hypothesis,
        "wall_seconds": wall,
    });
    std::fs::write(
        out.join("hypotheses.json"),
        serde_json::to_string_pretty(&details).map_err(|e| e.to_string())? + "\n",
    )
    .map_err(|e| e.to_string())?;
    println!("wrote {}", out.join("hypotheses.md").display());
    if a.no_write {
        return Ok(());
    }
    let dir = crate::root().join("presets");
    let header: Vec<String> = TEXT
        .fill(
            "preset_header",
            &[
                ("stop", s.stop.to_string()),
                ("settle", s.settle.to_string()),
                ("budget", a.budget.to_string()),
                ("fits", runs.to_string()),
                ("best", best.hypothesis.tag()),
                ("best_f", format!("{:.5}", best.f)),
                ("s1_c2", best.hypothesis.s1_c2.to_string()),
                (
                    "rows",
                    format!(
                        "{:.4} / {:.4} / {:.4}",
                        best.row_f[0], best.row_f[1], best.row_f[2]
                    ),
                ),
            ],
        )
        .lines()
        .map(str::to_owned)
        .collect();
    let mut values: Vec<(String, String)> = settings(&best.x, m3, best.hypothesis.linear())
        .into_iter()
        .map(|(n, v)| (n, super::calibrate::round5(v)))
        .collect();
    values.push(("rear_track".into(), best.hypothesis.rear_track.clone()));
    values.push((
        "c_replaces_orifice".into(),
        best.hypothesis.c_replaces_orifice.to_string(),
    ));
    values.push(("strut_model".into(), best.hypothesis.strut_model.clone()));
    let path = dir.join("paper_joint.toml");
    std::fs::write(&path, preset::render(&header, &values))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let jpath = dir.join("paper_joint.calibration.json");
    std::fs::write(
        &jpath,
        serde_json::to_string_pretty(&details).map_err(|e| e.to_string())? + "\n",
    )
    .map_err(|e| format!("{}: {e}", jpath.display()))?;
    println!("wrote {} and {}", path.display(), jpath.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_joint_misfit_is_zero_at_table_3_and_counts_every_row() {
        assert_eq!(misfit(&TARGETS), 0.0);
        let mut v = TARGETS;
        v[1][1] *= 1.1;
        v[2][5] *= 0.9;
        let rows = row_misfits(&v);
        assert_eq!(rows[0], 0.0);
        assert!((rows[1] - 0.01).abs() < 1e-12 && (rows[2] - 0.01).abs() < 1e-12);
        assert!((misfit(&v) - 0.02).abs() < 1e-12);
    }

    #[test]
    fn a_linear_strut_fits_c0_in_place_of_cp() {
        let h = Hypothesis {
            c_replaces_orifice: false,
            rear_track: "same".into(),
            s1_c2: 316.1,
            strut_model: "linear".into(),
        };
        assert_eq!(h.dims()[7].name, "c0");
        let x = [1.8, 1.8, 1.0, 550.0, 650.0, 1.2e6, 1.2e6, 4000.0];
        assert_eq!(settings(&x, 10689.5, true)[7], ("c0".to_string(), 4000.0));
        assert_eq!(settings(&x, 10689.5, false)[7].0, "Cp");
        assert_eq!(h.s1_x()[3], 316.1);
        assert_eq!(h.tag(), "adds-same-c2_316.1-linear");
    }

    #[test]
    fn the_templates_fill() {
        for name in ["report", "preset_header"] {
            let t = TEXT.section(name);
            assert!(t.contains("{{"), "{name} has placeholders");
        }
    }
}

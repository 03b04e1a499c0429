//! `summary.md`: our numbers beside the paper's Tables 2-4, per index, with
//! a plain statement of where they agree, where they don't, and why.

use std::fmt::Write as _;

use super::cases::{CaseResult, NAMES};
use super::paper::{self, INDICES, Layout, SPEEDS};
use super::tables::{PresetResults, Tables, sig4};

fn pct(v: f64) -> String {
    format!("{v:+.1}")
}

/// `a` and `b` have the same sign (both better or both worse than S0);
/// changes within +-0.5 % count as "no change" and agree with either.
pub fn same_direction(a: f64, b: f64) -> bool {
    a.abs() < 0.5 || b.abs() < 0.5 || (a > 0.0) == (b > 0.0)
}

fn worse_list(c: &CaseResult) -> Vec<&'static str> {
    INDICES
        .iter()
        .zip(c.rms.iter().zip(&c.s0))
        .filter(|(_, (v, b))| v > b)
        .map(|(i, _)| i.label)
        .collect()
}

fn md_row(cells: &[String]) -> String {
    format!("| {} |\n", cells.join(" | "))
}

fn md_sep(n: usize) -> String {
    format!("|{}\n", "---|".repeat(n))
}

/// The S0 strut's orifice damping as an equivalent viscous damper at the
/// strut speeds of the 10 m/s run (front strut).
#[derive(Debug, Clone, Copy)]
pub struct Damping {
    pub cp: f64,
    /// RMS strut compression speed [m/s].
    pub v_rms: f64,
    /// `E[F v] / E[v^2]` for Gaussian `v`: `Cp * E|z|^2.75 * v_rms^0.75` [N s/m].
    pub c_eq: f64,
    /// Damping ratio of one corner's body mode, `c / (2 sqrt(k(0) * m3 / 2))`, for `c_eq` and
    /// for the box's largest ISD damper (10000 N s/m).
    pub zeta_strut: f64,
    pub zeta_c_max: f64,
}

impl Damping {
    /// `E|z|^p` for a standard normal `z`, `p = 2.75`.
    pub const GAUSS_MOMENT_275: f64 = 1.3952;

    pub fn new(cp: f64, v_rms: f64, k0: f64, m3: f64) -> Damping {
        let c_eq = cp * Self::GAUSS_MOMENT_275 * v_rms.powf(0.75);
        let crit = 2.0 * (k0 * m3 / 2.0).sqrt();
        Damping {
            cp,
            v_rms,
            c_eq,
            zeta_strut: c_eq / crit,
            zeta_c_max: 10000.0 / crit,
        }
    }
}

/// Extra context the summary can use.
pub struct Context<'a> {
    /// The run-length evidence (Markdown), if measured.
    pub evidence: Option<&'a str>,
    /// The strut's own damping at 10 m/s, if known.
    pub damping: Option<Damping>,
    /// Evaluations simulated in this session, and answered by the journal.
    pub computed: usize,
    pub from_journal: usize,
}

pub fn markdown(r: &PresetResults, t: &Tables, cx: &Context) -> String {
    let mut s = String::new();
    let st = &r.settings;
    let _ = writeln!(s, "# Study results: preset `{}`\n", r.preset);
    let _ = writeln!(
        s,
        "Huang et al. (2024), *Optimizing Hydro-Pneumatic Inerter Suspension ...*, WEVJ 15(2) 36: \
         our `hpis.fmu` and `hpis-anneal` beside the paper's Tables 2-4 and Figure 13. Written by \
         `cargo xtask study`; the numbers below are this folder's `table2.csv`, `table3.csv`, \
         `table4.csv` and `study.json`.\n"
    );
    let _ = writeln!(s, "## What was run\n");
    let _ = writeln!(
        s,
        "- Vehicle: preset `{}`: {}",
        r.preset, r.preset_description
    );
    if !r.preset_values.is_empty() {
        let vals: Vec<String> = r
            .preset_values
            .iter()
            .map(|(n, v)| format!("`{n} = {v}`"))
            .collect();
        let _ = writeln!(
            s,
            "  ({}; everything else the FMU's MODEL.md defaults).",
            vals.join(", ")
        );
    }
    let _ = writeln!(
        s,
        "- For S1 and S2 at {} m/s on a class-{} road: `X = [b1, b2, c1, c2]` in `b ∈ [0, 3000] kg`, \
         `c ∈ [0, 10000] N·s/m`, 81 starts `b ∈ {{980, 1960, 2940}}`, `c ∈ {{2800, 5600, 8400}}`; \
         objective `f = Σ_k RMS_k(X)/RMS_k(S0) + penalty` over the six indices, penalty `{}` (the \
         paper's: 200 if any index is worse than S0's).",
        SPEEDS.map(|v| v.to_string()).join(", "),
        st.road_class,
        st.penalty
    );
    let _ = writeln!(
        s,
        "- Every evaluation is one FMU run of T = {} s with the RMS counted from `t_settle` = {} s \
         (the FMU's own running RMS, read at the end), on road seed {} — the same realisation for \
         every candidate and for the S0 baseline (common random numbers).",
        st.stop, st.settle, st.road_seed
    );
    let evals: usize = r.cases.iter().map(|c| c.evaluations).sum();
    let _ = writeln!(
        s,
        "- Search: {} evaluations per case (search seed {}, {} rounds of all chains per temperature \
         stage, {:.0} % of the budget kept for the local search), {} threads; {} evaluations in all \
         ({} simulated in this session, {} answered by the journals). Wall time of this preset in \
         this session: {:.1} s.\n",
        st.budget,
        st.search_seed,
        st.chain_length,
        100.0 * st.polish_fraction,
        st.threads,
        evals,
        cx.computed,
        cx.from_journal,
        r.wall_seconds
    );

    // Table 2.
    let _ = writeln!(s, "## Table 2: optimised parameters\n");
    s.push_str(&md_row(
        &[
            "layout",
            "speed [m/s]",
            "source",
            "b1 [kg]",
            "b2 [kg]",
            "c1 [N·s/m]",
            "c2 [N·s/m]",
            "f",
            "Σ ratios",
            "notes",
        ]
        .map(String::from),
    ));
    s.push_str(&md_sep(10));
    for layout in [Layout::S1, Layout::S2] {
        for row in t.table2.iter().filter(|x| x.layout == layout.name()) {
            let mut notes = Vec::new();
            if row.penalised {
                notes.push("penalised".to_string());
            }
            if !row.on_bounds.is_empty() {
                notes.push(format!("on the box: {}", row.on_bounds.join(", ")));
            }
            let mut cells = vec![row.layout.clone(), row.speed.to_string(), "ours".into()];
            cells.extend(row.x.iter().map(|v| format!("{v:.1}")));
            cells.push(format!("{:.4}", row.f));
            cells.push(format!("{:.4}", row.sum_of_ratios));
            cells.push(notes.join("; "));
            s.push_str(&md_row(&cells));
        }
        if let Some(px) = paper::paper_x(layout) {
            let mut cells = vec![layout.name().to_string(), "(10)".into(), "paper".into()];
            cells.extend(px.iter().map(|v| format!("{v:.1}")));
            let p3 = paper::paper_rms(layout, 10.0).expect("10 m/s");
            let sum: f64 = p3.iter().zip(&paper::TABLE3_S0).map(|(v, b)| v / b).sum();
            let pen = p3.iter().zip(&paper::TABLE3_S0).any(|(v, b)| v > b);
            cells.push(if pen {
                format!("{:.4}", sum + 200.0)
            } else {
                format!("{sum:.4}")
            });
            cells.push(format!("{sum:.4}"));
            cells.push(if pen {
                "from Table 3: penalised under the paper's own objective".into()
            } else {
                "from Table 3".into()
            });
            s.push_str(&md_row(&cells));
        }
    }
    s.push('\n');

    // Table 3.
    let _ = writeln!(s, "## Table 3: RMS values\n");
    let mut h = vec!["speed [m/s]".to_string(), "layout".into(), "source".into()];
    h.extend(INDICES.iter().map(|i| format!("{} [{}]", i.label, i.unit)));
    s.push_str(&md_row(&h));
    s.push_str(&md_sep(h.len()));
    for row in &t.table3 {
        let mut cells = vec![row.speed.to_string(), row.layout.clone(), "ours".into()];
        cells.extend(row.ours.iter().map(|v| sig4(*v)));
        s.push_str(&md_row(&cells));
        if let Some(p) = row.paper {
            let mut cells = vec![String::new(), String::new(), "paper".into()];
            cells.extend(p.iter().map(|v| sig4(*v)));
            s.push_str(&md_row(&cells));
            let mut cells = vec![String::new(), String::new(), "ours / paper".into()];
            cells.extend(
                row.ours
                    .iter()
                    .zip(&p)
                    .map(|(a, b)| format!("{:.2}", a / b)),
            );
            s.push_str(&md_row(&cells));
        }
    }
    s.push('\n');

    // Table 4.
    let _ = writeln!(
        s,
        "## Table 4 and Figure 13: percent decrease against S0 (+ = better)\n\nThe paper's are \
         Table 4 at 10 m/s and its text about Figure 13 at 15 and 20 m/s. ✓: same direction \
         (both better or both worse, or either within ±0.5 %); ✗: opposite.\n"
    );
    let mut h = vec!["speed [m/s]".to_string(), "layout".into(), "source".into()];
    h.extend(INDICES.iter().map(|i| i.label.to_string()));
    s.push_str(&md_row(&h));
    s.push_str(&md_sep(h.len()));
    for row in &t.table4 {
        let mut cells = vec![row.speed.to_string(), row.layout.clone(), "ours".into()];
        cells.extend(row.ours.iter().zip(&row.paper).map(|(a, b)| {
            format!(
                "{} {}",
                pct(*a),
                if same_direction(*a, *b) { "✓" } else { "✗" }
            )
        }));
        s.push_str(&md_row(&cells));
        let mut cells = vec![String::new(), String::new(), "paper".into()];
        cells.extend(row.paper.iter().map(|v| pct(*v)));
        s.push_str(&md_row(&cells));
        if let Some(a) = row.ours_at_paper_x {
            let mut cells = vec![String::new(), String::new(), "ours at the paper's X".into()];
            cells.extend(a.iter().map(|v| pct(*v)));
            s.push_str(&md_row(&cells));
        }
    }
    s.push('\n');

    // Statements.
    let _ = writeln!(s, "## Where we agree with the paper, and where we don't\n");
    for line in statements(r, t, cx) {
        let _ = writeln!(s, "- {line}");
    }
    s.push('\n');
    let _ = writeln!(s, "## Why the numbers differ\n");
    for line in reasons(r, t) {
        let _ = writeln!(s, "- {line}");
    }
    s.push('\n');

    let _ = writeln!(s, "## Run length, settling time and budget\n");
    let _ = writeln!(
        s,
        "T = {} s and t_settle = {} s were chosen from `cargo xtask study-evidence` (below, or \
         STUDY.md): the spread of the objective across road seeds shrinks roughly as 1/√T \
         (the body modes near 0.7 Hz are lightly damped, so one realisation's RMS wanders \
         for tens of seconds); the settling time changes the means by much less than that \
         spread, since the car starts at rest in equilibrium on its road. With common random \
         numbers the search itself is deterministic: the spread is how far the reported \
         percentages would move on another realisation of the same road class, not noise \
         inside the search.\n",
        st.stop, st.settle
    );
    if let Some(e) = cx.evidence {
        s.push_str(e);
        s.push('\n');
    } else {
        let _ = writeln!(
            s,
            "(No evidence measured yet: run `cargo xtask study-evidence`.)\n"
        );
    }

    let _ = writeln!(s, "## Files\n");
    let _ = writeln!(
        s,
        "`table2.csv`, `table3.csv` (sources `ours`, `paper`, `ours_at_paper_x`), `table4.csv`, \
         `study.json`; per case `<layout>_<speed>/` with the optimiser's `result.json`, \
         `convergence.csv`, `run.json` and `journal.jsonl` (a rerun re-evaluates nothing); \
         `convergence_<case>.png`, `figure13_<speed>.png`, `timehistory_10.png` (+ `.csv`)."
    );
    s
}

/// Plain statements of agreement and disagreement, computed from the numbers.
pub fn statements(r: &PresetResults, t: &Tables, cx: &Context) -> Vec<String> {
    let mut out = Vec::new();
    // Direction of each index per layout.
    for layout in [Layout::S1, Layout::S2] {
        let rows: Vec<_> = t
            .table4
            .iter()
            .filter(|x| x.layout == layout.name())
            .collect();
        let total = rows.len() * 6;
        let agree: usize = rows
            .iter()
            .map(|x| {
                x.ours
                    .iter()
                    .zip(&x.paper)
                    .filter(|(a, b)| same_direction(**a, **b))
                    .count()
            })
            .sum();
        let max_diff = rows
            .iter()
            .flat_map(|x| x.ours.iter().zip(&x.paper).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        let mut worse_by_speed = Vec::new();
        for &speed in &SPEEDS {
            if let Some(c) = r.case(layout, speed) {
                let w = worse_list(c);
                worse_by_speed.push(format!(
                    "{speed} m/s: {}",
                    if w.is_empty() {
                        "none".to_string()
                    } else {
                        w.join(", ")
                    }
                ));
            }
        }
        let paper_worse: Vec<&str> = INDICES
            .iter()
            .zip(paper::paper_pct(layout, 0).expect("S1/S2"))
            .filter(|(_, p)| *p < 0.0)
            .map(|(i, _)| i.label)
            .collect();
        out.push(format!(
            "**{}**: the direction of the change (better or worse than S0) agrees in {agree} of \
             {total} index-speed pairs; the largest difference in a percentage is {max_diff:.1} \
             percentage points. Indices worse than S0 — paper: {}; ours: {}.",
            layout.name(),
            if paper_worse.is_empty() {
                "none".into()
            } else {
                paper_worse.join(", ")
            },
            worse_by_speed.join("; ")
        ));
    }
    // S2 improves everything?
    let s2_all = SPEEDS
        .iter()
        .filter_map(|&v| r.case(Layout::S2, v))
        .all(|c| worse_list(c).is_empty());
    out.push(if s2_all {
        "The paper's main claim holds in our model: the series layout S2 improves all six \
         indices against S0 at every speed."
            .into()
    } else {
        "The paper's main claim (S2 improves all six indices) does not hold at every speed in our \
         model: see the ✗ and the penalised rows above."
            .into()
    });
    // S1's paper row is penalised by its own objective.
    let paper_s1: f64 = paper::TABLE3_S1
        .iter()
        .zip(&paper::TABLE3_S0)
        .map(|(v, b)| v / b)
        .sum();
    let ours_s1: Vec<String> = SPEEDS
        .iter()
        .filter_map(|&v| r.case(Layout::S1, v))
        .map(|c| {
            format!(
                "{:.3}{} at {} m/s",
                c.f,
                if c.penalised { " (penalised)" } else { "" },
                c.speed
            )
        })
        .collect();
    out.push(format!(
        "The paper's S1 (Table 3) is worse than S0 in body and pitch acceleration, so under the \
         paper's own objective it scores Σ ratios + 200 = {:.3}: it is not the optimum of that \
         objective whenever any point of the box is nowhere worse than S0 (the paper itself \
         calls its S1 a sub-optimal solution). Our S1 optimum scores {}.",
        paper_s1 + 200.0,
        ours_s1.join(", ")
    ));
    // Our model at the paper's X.
    for layout in [Layout::S1, Layout::S2] {
        let parts: Vec<String> = SPEEDS
            .iter()
            .filter_map(|&v| {
                let a = r.at_paper(layout, v)?;
                let s0 = r.s0(v)?;
                let worse: Vec<&str> = INDICES
                    .iter()
                    .zip(a.rms.iter().zip(&s0))
                    .filter(|(_, (x, b))| x > b)
                    .map(|(i, _)| i.label)
                    .collect();
                let sum: f64 = a.rms.iter().zip(&s0).map(|(x, b)| x / b).sum();
                Some(format!(
                    "{v} m/s: Σ ratios {sum:.3}, worse than S0 in {}",
                    if worse.is_empty() {
                        "nothing".to_string()
                    } else {
                        worse.join(", ")
                    }
                ))
            })
            .collect();
        if !parts.is_empty() {
            out.push(format!(
                "Our model at the paper's Table 2 point for {}: {}.",
                layout.name(),
                parts.join("; ")
            ));
        }
    }
    // Damping at its maximum.
    let c_top = r
        .cases
        .iter()
        .filter(|c| c.x[2] >= 9999.0 || c.x[3] >= 9999.0)
        .count();
    if c_top > 0 {
        let range = |layout: &str| {
            let v: Vec<f64> = r
                .cases
                .iter()
                .filter(|c| c.layout == layout)
                .flat_map(|c| [c.x[0], c.x[1]])
                .collect();
            (
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(0.0, f64::max),
            )
        };
        let (s1_lo, s1_hi) = range("S1");
        let (s2_lo, s2_hi) = range("S2");
        let mut line = format!(
            "The optimiser adds as much damping as the box allows: c1 or c2 is at its upper \
             bound (10000 N·s/m) in {c_top} of {} cases. S1's inerters stay small (b = \
             {s1_lo:.0}-{s1_hi:.0} kg); S2's are large (b = {s2_lo:.0}-{s2_hi:.0} kg), and a \
             series b-c branch with b/c ≈ 0.3 s acts as a plain damper above c/(2πb) ≈ 0.5 Hz. \
             Both layouts thus turn the ISD into extra damping, and S1 and S2 end up close to \
             each other.",
            r.cases.len(),
        );
        if let Some(d) = cx.damping {
            let _ = write!(
                line,
                " The reason is the base strut: at 10 m/s its orifice (Cp = {:.0}) acts like a \
                 viscous damper of about {:.0} N·s/m (RMS strut speed {:.3} m/s), a damping ratio \
                 of about {:.2} on the body modes; 10000 N·s/m more raises it by {:.2}. The paper's \
                 optimised c (2800-7700 N·s/m) and modest gains suggest that its base strut was \
                 damped much more heavily than ours.",
                d.cp, d.c_eq, d.v_rms, d.zeta_strut, d.zeta_c_max
            );
        }
        out.push(line);
    }
    // Edge of the box.
    let edges: Vec<String> = r
        .cases
        .iter()
        .filter(|c| !c.on_bounds.is_empty())
        .map(|c| {
            format!(
                "{} at {} m/s ({})",
                c.layout,
                c.speed,
                c.on_bounds.join(", ")
            )
        })
        .collect();
    out.push(if edges.is_empty() {
        "No optimum sits on the edge of the box.".into()
    } else {
        format!(
            "Optima on the edge of the box (the box, not the physics, stops them): {}.",
            edges.join("; ")
        )
    });
    out.push(
        "The paper's S2 row (2785.9, 2940.0, 2930.5, 2800.0) lies next to the start-grid point \
         (2940, 2940, 2800, 2800), with b2 and c2 exactly on it: its search seems to have \
         barely left that start."
            .into(),
    );
    // Table 2 comparison.
    for layout in [Layout::S1, Layout::S2] {
        if let Some(c) = r.case(layout, 10.0) {
            let px = paper::paper_x(layout).expect("S1/S2");
            let parts: Vec<String> = (0..4)
                .map(|i| format!("{} {:.0} (paper {:.1})", NAMES[i], c.x[i], px[i]))
                .collect();
            out.push(format!(
                "Table 2, {} at 10 m/s: {}.",
                layout.name(),
                parts.join(", ")
            ));
        }
    }
    // Speed dependence.
    let mut ours_span: f64 = 0.0;
    let mut paper_span: f64 = 0.0;
    for layout in [Layout::S1, Layout::S2] {
        let rows: Vec<_> = t
            .table4
            .iter()
            .filter(|x| x.layout == layout.name())
            .collect();
        for k in 0..6 {
            let o: Vec<f64> = rows.iter().map(|x| x.ours[k]).collect();
            let p: Vec<f64> = rows.iter().map(|x| x.paper[k]).collect();
            let span = |v: &[f64]| {
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().copied().fold(f64::INFINITY, f64::min)
            };
            if o.len() > 1 {
                ours_span = ours_span.max(span(&o));
                paper_span = paper_span.max(span(&p));
            }
        }
    }
    out.push(format!(
        "Speed: the paper's percentages change by at most {paper_span:.1} percentage points from \
         10 to 20 m/s, ours by up to {ours_span:.1}. For a linear model on an ISO 8608 road every \
         RMS scales as √u and the ratios do not depend on speed at all; the paper's near-constant \
         percentages look like that. Ours move because the orifice damping `Cp·v·|v|^0.75` is \
         nonlinear (its equivalent viscous damping grows as v^0.75, so the base strut is better \
         damped at 20 m/s and the ISD has less to add) and because each speed is optimised \
         separately."
    ));
    // S0 against Table 3.
    if let Some(s0) = r.s0(10.0) {
        let parts: Vec<String> = INDICES
            .iter()
            .zip(s0.iter().zip(&paper::TABLE3_S0))
            .map(|(i, (a, b))| format!("{} {:+.0} %", i.label, 100.0 * (a / b - 1.0)))
            .collect();
        out.push(format!(
            "S0 at 10 m/s against Table 3's S0 row (our / paper − 1): {}.",
            parts.join(", ")
        ));
    }
    out
}

/// The reasons, with this preset's specifics.
pub fn reasons(r: &PresetResults, _t: &Tables) -> Vec<String> {
    let mut out = vec![
        "**The vehicle is unknown.** The paper gives the strut (Table 1) but no masses, inertia, \
         geometry or tyres. The `model_md` preset uses MODEL.md's assumed vehicle; the `paper` \
         preset calibrates those unknowns (within stated ranges) so that S0 at 10 m/s matches \
         Table 3's S0 row. Neither makes the paper's S1 and S2 rows follow: the optimum depends \
         on the whole vehicle, not only on S0's six numbers."
            .to_string(),
        "**The orifice damping.** The paper's Eq. 14 drops the orifice geometry (taken literally \
         it gives an undamped strut), so `Cp` is assumed (MODEL.md: 5000 N·(s/m)^1.75) or \
         calibrated. Either way the strut is lightly damped, and then any added damper improves \
         all six indices at once: that, not the inerter, is what our optima exploit, and it is \
         why our percentages are several times the paper's. A more heavily damped base would \
         leave the ISD less to gain."
            .into(),
        "**The rear track.** The paper does not say what road the rear wheel sees. With the \
         physical delay `τ = (a+b)/u` the pitch mode is excited strongly; with the same signal \
         at both axles only the vehicle's asymmetry excites it. The paper's small pitch \
         acceleration (0.0479 rad/s² beside 0.3945 m/s² of heave) points to the latter."
            .into(),
        "**One road realisation.** All runs share one realisation (seed and length above); on \
         another realisation of the same class-B road each percentage moves by a few percentage \
         points (see the evidence below), so differences of that size between us and the paper \
         are not meaningful."
            .into(),
        "**The step penalty.** With the paper's step penalty the best point is the best one that \
         is nowhere worse than S0, so indices end up just below S0 when improving them costs \
         others; the paper's S1 (worse in two indices) is not such a point. `--penalty graded:W` \
         gives the trade-off a slope instead."
            .into(),
        "**Table 2 as printed.** The text gives the bounds as `b ≤ 10000`, `c ≤ 3000`, \
         contradicting its own S1 row; we use `b ≤ 3000 kg`, `c ≤ 10000 N·s/m` (MODEL.md §7). \
         The S1 row's run \"7687.77316.1\" reads as c1 = 7687.7, c2 = 316.1 (MODEL.md) or as \
         c1 = 7687.7, c2 = 7316.1 (one decimal like every other entry); the \"ours at the \
         paper's X\" rows use the first reading."
            .into(),
        "**Our ISD damper adds to the orifice** (MODEL.md §3; `c_replaces_orifice` switches). If \
         the paper's `c` replaced the strut's damping, its S1/S2 would differ from ours for the \
         same X."
            .into(),
    ];
    if r.preset == "model_md" {
        out.push(
            "**This preset is not calibrated**: its S0 differs from the paper's Table 3 S0 row by \
             tens of percent in some indices (see the S0 line above), so its percentages are \
             those of another vehicle."
                .into(),
        );
    }
    out
}

/// The top-level `results/summary.md`: one line per preset and the wall time.
pub fn index(presets: &[(String, f64, String)], total_wall: f64, settings_line: &str) -> String {
    let mut s = String::from("# `cargo xtask study`\n\n");
    let _ = writeln!(s, "{settings_line}\n");
    let _ = writeln!(s, "| preset | wall [s] | summary |\n|---|---|---|");
    for (name, wall, summary) in presets {
        let _ = writeln!(
            s,
            "| `{name}` | {wall:.1} | [{name}/summary.md]({summary}) |"
        );
    }
    let _ = writeln!(s, "\nTotal wall time: {total_wall:.1} s.");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_a_fake_study() {
        let r = super::super::tables::tests::fake();
        let t = r.tables();
        let cx = Context {
            evidence: Some("EVIDENCE TABLE"),
            damping: Some(Damping::new(5000.0, 0.1, 116650.0, 10689.5)),
            computed: 600,
            from_journal: 0,
        };
        let md = markdown(&r, &t, &cx);
        for needle in [
            "## Table 2",
            "## Table 3",
            "## Table 4",
            "EVIDENCE TABLE",
            "ours / paper",
            "Optima on the edge of the box",
            "**S1**",
            "**S2**",
        ] {
            assert!(md.contains(needle), "missing {needle:?}");
        }
        // The fake's S2 equals the paper's Table 3 row: every direction agrees.
        assert!(md.contains("agrees in 18 of 18"), "{md}");
        // The fake's S1 is the paper's S1: also all 18.
        assert_eq!(md.matches("agrees in 18 of 18").count(), 2);
    }

    #[test]
    fn gaussian_moment() {
        // E|z|^p = 2^(p/2) Gamma((p+1)/2) / sqrt(pi); Gamma(1.875) = 0.953 446.
        let m = 2f64.powf(1.375) * 0.953_446 / std::f64::consts::PI.sqrt();
        assert!((m - Damping::GAUSS_MOMENT_275).abs() < 1e-3, "{m}");
    }

    #[test]
    fn directions() {
        assert!(same_direction(5.0, 3.0));
        assert!(same_direction(-5.0, -3.0));
        assert!(!same_direction(5.0, -3.0));
        assert!(same_direction(0.2, -3.0));
    }

    #[test]
    fn index_lists_presets() {
        let s = index(
            &[("paper".into(), 12.0, "paper/summary.md".into())],
            30.0,
            "x",
        );
        assert!(s.contains("[paper/summary.md](paper/summary.md)"));
        assert!(s.contains("30.0 s"));
    }
}

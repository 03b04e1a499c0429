//! `summary.md`: our numbers beside the paper's Tables 2-4, per index, with
//! the statements of where they agree and where they don't computed from
//! the numbers. The text is in `templates/summary.md` and
//! `templates/statements.md`; only numbers and lists are filled in here.

use super::cases::{CaseResult, TUNED, Tuned};
use super::preset;
use super::published::{self, INDICES, Layout, SPEEDS};
use super::tables::{PresetResults, Tables, sig4};
use super::template::Templates;

const PAGE: Templates = Templates(include_str!("templates/summary.md"));
const STATEMENTS: Templates = Templates(include_str!("templates/statements.md"));

/// Changes within this many percent count as "no change".
pub const NO_CHANGE_PCT: f64 = 0.5;

fn pct(v: f64) -> String {
    format!("{v:+.1}")
}

/// `a` and `b` have the same sign (both better or both worse than S0);
/// changes within `NO_CHANGE_PCT` count as "no change" and agree with either.
pub fn same_direction(a: f64, b: f64) -> bool {
    a.abs() < NO_CHANGE_PCT || b.abs() < NO_CHANGE_PCT || (a > 0.0) == (b > 0.0)
}

fn worse_list(c: &CaseResult) -> Vec<&'static str> {
    worse_than(&c.rms, &c.s0)
}

/// The labels of the indices where `v` is worse (larger) than `base`.
fn worse_than(v: &[f64; 6], base: &[f64; 6]) -> Vec<&'static str> {
    INDICES
        .iter()
        .zip(v.iter().zip(base))
        .filter(|(_, (v, b))| v > b)
        .map(|(i, _)| i.label)
        .collect()
}

/// `items` joined by ", ", or `none`.
fn list_or(items: &[&str], none: &str) -> String {
    if items.is_empty() {
        none.to_string()
    } else {
        items.join(", ")
    }
}

fn md_row(cells: &[String]) -> String {
    format!("| {} |\n", cells.join(" | "))
}

fn md_sep(n: usize) -> String {
    format!("|{}\n", "---|".repeat(n))
}

fn max_of(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(f64::NEG_INFINITY, f64::max)
}

fn min_of(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(f64::INFINITY, f64::min)
}

/// `lo-hi` with `digits` decimals, or one value if they print the same.
fn span(lo: f64, hi: f64, digits: usize) -> String {
    let (lo, hi) = (format!("{lo:.digits$}"), format!("{hi:.digits$}"));
    if lo == hi { lo } else { format!("{lo}-{hi}") }
}

/// The largest ISD damping the box allows [N s/m].
fn c_max() -> f64 {
    max_of(
        TUNED
            .iter()
            .filter(|t| t.name.starts_with('c'))
            .map(|t| t.upper),
    )
}

/// The box as `` `b1, b2 ∈ [0, 3000] kg`, ... `` (parameters with the same range grouped).
pub fn box_text() -> String {
    grouped(|t| format!("[{}, {}] {}", t.lower, t.upper, t.unit))
}

/// The start grid as `` `b1, b2 ∈ {980, 1960, 2940}`, ... ``.
fn starts_text() -> String {
    grouped(|t| {
        let v: Vec<String> = t.starts.iter().map(f64::to_string).collect();
        format!("{{{}}}", v.join(", "))
    })
}

fn grouped(what: impl Fn(&Tuned) -> String) -> String {
    let mut groups: Vec<(Vec<&str>, String)> = Vec::new();
    for t in &TUNED {
        let w = what(t);
        match groups.last_mut() {
            Some((names, last)) if *last == w => names.push(t.name),
            _ => groups.push((vec![t.name], w)),
        }
    }
    let parts: Vec<String> = groups
        .iter()
        .map(|(names, w)| format!("`{} ∈ {w}`", names.join(", ")))
        .collect();
    parts.join(", ")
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
    /// for the box's largest ISD damper.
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
            zeta_c_max: c_max() / crit,
        }
    }
}

/// Extra context the summary can use.
pub struct Context<'a> {
    /// The run-length evidence (Markdown), if measured.
    pub evidence: Option<&'a str>,
    /// The strut's own damping at 10 m/s, if known.
    pub damping: Option<Damping>,
    /// Evaluations simulated by this invocation, and answered by the journal.
    pub computed: usize,
    pub from_journal: usize,
}

pub fn markdown(r: &PresetResults, t: &Tables, cx: &Context) -> String {
    let st = &r.settings;
    let preset_values = if r.preset_values.is_empty() {
        String::new()
    } else {
        let vals: Vec<String> = r
            .preset_values
            .iter()
            .map(|(n, v)| format!("`{n} = {v}`"))
            .collect();
        PAGE.fill("preset_values", &[("values", vals.join(", "))])
    };
    let start_count: usize = TUNED.iter().map(|t| t.starts.len()).product();
    let evaluations: usize = r.cases.iter().map(|c| c.evaluations).sum();
    let bullets =
        |lines: Vec<String>| -> String { lines.iter().map(|l| format!("- {l}\n")).collect() };
    let evidence = match cx.evidence {
        Some(e) => e.to_string(),
        None => PAGE.fill("no_evidence", &[]) + "\n",
    };
    PAGE.fill(
        "page",
        &[
            ("preset", r.preset.clone()),
            ("description", r.preset_description.clone()),
            ("preset_values", preset_values),
            ("speeds", SPEEDS.map(|v| v.to_string()).join(", ")),
            ("road_class", st.road_class.clone()),
            ("box", box_text()),
            ("start_count", start_count.to_string()),
            ("starts", starts_text()),
            ("penalty", st.penalty.clone()),
            ("paper_penalty", published::PENALTY.to_string()),
            ("stop", st.stop.to_string()),
            ("settle", st.settle.to_string()),
            ("road_seed", st.road_seed.to_string()),
            ("budget", st.budget.to_string()),
            ("search_seed", st.search_seed.to_string()),
            ("chain_length", st.chain_length.to_string()),
            ("polish_pct", format!("{:.0}", 100.0 * st.polish_fraction)),
            ("patience", st.patience.to_string()),
            ("threads", st.threads.to_string()),
            ("evaluations", evaluations.to_string()),
            ("computed", cx.computed.to_string()),
            ("from_journal", cx.from_journal.to_string()),
            ("wall", format!("{:.1}", r.wall_seconds)),
            ("table2", table2(t)),
            ("table3", table3(t)),
            ("no_change", NO_CHANGE_PCT.to_string()),
            ("table4", table4(t)),
            ("statements", bullets(statements(r, t, cx))),
            ("reasons", reasons(r, t) + "\n"),
            ("evidence", evidence),
        ],
    ) + "\n"
}

fn table2(t: &Tables) -> String {
    let mut s = md_row(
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
    );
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
        if let Some(px) = published::paper_x(layout) {
            let mut cells = vec![layout.name().to_string(), "(10)".into(), "paper".into()];
            cells.extend(px.iter().map(|v| format!("{v:.1}")));
            let p3 = published::paper_rms(layout, 10.0).expect("10 m/s");
            let sum = ratio_sum(&p3, &published::TABLE3_S0);
            let pen = !worse_than(&p3, &published::TABLE3_S0).is_empty();
            cells.push(if pen {
                format!("{:.4}", sum + published::PENALTY)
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
    s
}

fn table3(t: &Tables) -> String {
    let mut h = vec!["speed [m/s]".to_string(), "layout".into(), "source".into()];
    h.extend(INDICES.iter().map(|i| format!("{} [{}]", i.label, i.unit)));
    let mut s = md_row(&h);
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
    s
}

fn table4(t: &Tables) -> String {
    let mut h = vec!["speed [m/s]".to_string(), "layout".into(), "source".into()];
    h.extend(INDICES.iter().map(|i| i.label.to_string()));
    let mut s = md_row(&h);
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
    s
}

fn ratio_sum(v: &[f64; 6], base: &[f64; 6]) -> f64 {
    v.iter().zip(base).map(|(v, b)| v / b).sum()
}

/// Mean |our percentage| over mean |the paper's| (Table 4, every row).
fn pct_ratio(t: &Tables) -> f64 {
    let mean = |f: &dyn Fn(&super::tables::Table4Row) -> [f64; 6]| {
        let v: Vec<f64> = t.table4.iter().flat_map(|r| f(r).map(f64::abs)).collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    mean(&|r| r.ours) / mean(&|r| r.paper)
}

/// Statements of agreement and disagreement, computed from the numbers.
pub fn statements(r: &PresetResults, t: &Tables, cx: &Context) -> Vec<String> {
    let mut out = Vec::new();
    // Direction of each index per layout.
    for layout in [Layout::S1, Layout::S2] {
        let rows: Vec<_> = t
            .table4
            .iter()
            .filter(|x| x.layout == layout.name())
            .collect();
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
        let ours_worse: Vec<String> = SPEEDS
            .iter()
            .filter_map(|&speed| {
                let c = r.case(layout, speed)?;
                Some(format!("{speed} m/s: {}", list_or(&worse_list(c), "none")))
            })
            .collect();
        let paper_worse: Vec<&str> = INDICES
            .iter()
            .zip(published::paper_pct(layout, 0).expect("S1/S2"))
            .filter(|(_, p)| *p < 0.0)
            .map(|(i, _)| i.label)
            .collect();
        out.push(STATEMENTS.fill(
            "direction",
            &[
                ("layout", layout.name().to_string()),
                ("agree", agree.to_string()),
                ("total", (rows.len() * INDICES.len()).to_string()),
                ("max_diff", format!("{max_diff:.1}")),
                ("paper_worse", list_or(&paper_worse, "none")),
                ("ours_worse", ours_worse.join("; ")),
            ],
        ));
    }
    // Does S2 improve everything?
    let s2_all = SPEEDS
        .iter()
        .filter_map(|&v| r.case(Layout::S2, v))
        .all(|c| worse_list(c).is_empty());
    out.push(STATEMENTS.fill(
        if s2_all {
            "s2_improves_all"
        } else {
            "s2_not_all"
        },
        &[],
    ));
    // The paper's S1 row under the paper's own objective.
    let paper_s1_worse = worse_than(&published::TABLE3_S1, &published::TABLE3_S0);
    if !paper_s1_worse.is_empty() {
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
        let score = ratio_sum(&published::TABLE3_S1, &published::TABLE3_S0) + published::PENALTY;
        out.push(STATEMENTS.fill(
            "paper_s1_penalised",
            &[
                ("worse", paper_s1_worse.join(" and ")),
                ("paper_penalty", published::PENALTY.to_string()),
                ("score", format!("{score:.3}")),
                ("ours", ours_s1.join(", ")),
            ],
        ));
    }
    // Our model at the paper's X.
    for layout in [Layout::S1, Layout::S2] {
        let parts: Vec<String> = SPEEDS
            .iter()
            .filter_map(|&v| {
                let a = r.at_paper(layout, v)?;
                let s0 = r.s0(v)?;
                Some(format!(
                    "{v} m/s: Σ ratios {:.3}, worse than S0 in {}",
                    ratio_sum(&a.rms, &s0),
                    list_or(&worse_than(&a.rms, &s0), "nothing")
                ))
            })
            .collect();
        if !parts.is_empty() {
            out.push(STATEMENTS.fill(
                "at_paper_x",
                &[
                    ("layout", layout.name().to_string()),
                    ("parts", parts.join("; ")),
                ],
            ));
        }
    }
    if let Some(line) = damping_statement(r, t, cx) {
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
        STATEMENTS.fill("no_edges", &[])
    } else {
        STATEMENTS.fill("edges", &[("list", edges.join("; "))])
    });
    if let Some(line) = paper_s2_start() {
        out.push(line);
    }
    // Table 2 comparison.
    for layout in [Layout::S1, Layout::S2] {
        if let Some(c) = r.case(layout, SPEEDS[0]) {
            let px = published::paper_x(layout).expect("S1/S2");
            let parts: Vec<String> = TUNED
                .iter()
                .zip(c.x.iter().zip(px))
                .map(|(t, (v, p))| format!("{} {v:.0} (paper {p:.1})", t.name))
                .collect();
            out.push(STATEMENTS.fill(
                "table2",
                &[
                    ("layout", layout.name().to_string()),
                    ("speed", SPEEDS[0].to_string()),
                    ("parts", parts.join(", ")),
                ],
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
        if rows.len() > 1 {
            for k in 0..INDICES.len() {
                let span = |v: Vec<f64>| max_of(v.iter().copied()) - min_of(v);
                ours_span = ours_span.max(span(rows.iter().map(|x| x.ours[k]).collect()));
                paper_span = paper_span.max(span(rows.iter().map(|x| x.paper[k]).collect()));
            }
        }
    }
    out.push(STATEMENTS.fill(
        "speed",
        &[
            ("paper_span", format!("{paper_span:.1}")),
            ("ours_span", format!("{ours_span:.1}")),
            ("v_lo", SPEEDS[0].to_string()),
            ("v_hi", SPEEDS[SPEEDS.len() - 1].to_string()),
        ],
    ));
    // S0 against Table 3.
    if let Some(s0) = r.s0(SPEEDS[0]) {
        let parts: Vec<String> = INDICES
            .iter()
            .zip(s0.iter().zip(&published::TABLE3_S0))
            .map(|(i, (a, b))| format!("{} {:+.0} %", i.label, 100.0 * (a / b - 1.0)))
            .collect();
        out.push(STATEMENTS.fill("s0", &[("parts", parts.join(", "))]));
    }
    out
}

/// Whether the optima put the ISD dampers at the top of the box, and what
/// that says about the base strut.
fn damping_statement(r: &PresetResults, t: &Tables, cx: &Context) -> Option<String> {
    let c_top = c_max();
    let at_bound = r
        .cases
        .iter()
        .filter(|c| c.x[2] >= c_top * 0.9999 || c.x[3] >= c_top * 0.9999)
        .count();
    if at_bound == 0 {
        return None;
    }
    let b_range = |layout: &str| {
        let v: Vec<f64> = r
            .cases
            .iter()
            .filter(|c| c.layout == layout)
            .flat_map(|c| [c.x[0], c.x[1]])
            .collect();
        span(min_of(v.iter().copied()), max_of(v), 0)
    };
    // The corner frequency c/(2 pi b) of each S2 branch.
    let corners: Vec<f64> = r
        .cases
        .iter()
        .filter(|c| c.layout == "S2")
        .flat_map(|c| [c.x[2] / c.x[0], c.x[3] / c.x[1]])
        .map(|w| w / (2.0 * std::f64::consts::PI))
        .collect();
    let f_gap = SPEEDS
        .iter()
        .filter_map(|&v| {
            let (a, b) = (r.case(Layout::S1, v)?.f, r.case(Layout::S2, v)?.f);
            Some(100.0 * (a - b).abs() / a.min(b))
        })
        .fold(0.0, f64::max);
    let mut line = STATEMENTS.fill(
        "damping_at_bound",
        &[
            ("c_max", c_top.to_string()),
            ("at_bound", at_bound.to_string()),
            ("cases", r.cases.len().to_string()),
            ("s1_b", b_range("S1")),
            ("s2_b", b_range("S2")),
            (
                "s2_corner",
                span(min_of(corners.iter().copied()), max_of(corners), 2),
            ),
            ("f_gap", format!("{f_gap:.1}")),
        ],
    );
    let ratio = pct_ratio(t);
    if let Some(d) = cx.damping
        && ratio > 1.0
    {
        let paper_c: Vec<f64> = [published::TABLE2_S1, published::TABLE2_S2]
            .iter()
            .flat_map(|x| [x[2], x[3]])
            .collect();
        line.push_str(&STATEMENTS.fill(
            "damping_of_the_strut",
            &[
                ("cp", format!("{:.0}", d.cp)),
                ("c_eq", format!("{:.0}", d.c_eq)),
                ("v_rms", format!("{:.3}", d.v_rms)),
                ("zeta_strut", format!("{:.2}", d.zeta_strut)),
                ("c_max", c_top.to_string()),
                ("zeta_c_max", format!("{:.2}", d.zeta_c_max)),
                (
                    "paper_c",
                    span(min_of(paper_c.iter().copied()), max_of(paper_c), 0),
                ),
                ("pct_ratio", format!("{ratio:.1}")),
            ],
        ));
    }
    Some(line)
}

/// The paper's S2 row against the nearest point of the start grid, if it
/// sits exactly on that point in some coordinate.
fn paper_s2_start() -> Option<String> {
    let x = published::TABLE2_S2;
    let nearest: Vec<f64> = TUNED
        .iter()
        .zip(x)
        .map(|(t, v)| {
            t.starts
                .iter()
                .copied()
                .min_by(|a, b| (a - v).abs().total_cmp(&(b - v).abs()))
                .unwrap_or(v)
        })
        .collect();
    let equal: Vec<&str> = TUNED
        .iter()
        .zip(x.iter().zip(&nearest))
        .filter(|(_, (v, s))| v == s)
        .map(|(t, _)| t.name)
        .collect();
    if equal.is_empty() {
        return None;
    }
    let show = |v: &[f64]| {
        let parts: Vec<String> = v.iter().map(|v| format!("{v:.1}")).collect();
        parts.join(", ")
    };
    let grid: Vec<String> = nearest.iter().map(f64::to_string).collect();
    Some(STATEMENTS.fill(
        "paper_s2_start",
        &[
            ("x", show(&x)),
            ("start", grid.join(", ")),
            ("equal", equal.join(" and ")),
        ],
    ))
}

/// The reasons the numbers differ (a Markdown list).
pub fn reasons(r: &PresetResults, t: &Tables) -> String {
    let [heave, pitch, ..] = published::TABLE3_S0;
    let mut s = STATEMENTS.fill(
        "reasons",
        &[
            ("default", preset::DEFAULT.to_string()),
            ("pct_ratio", format!("{:.1}", pct_ratio(t))),
            ("paper_pitch", pitch.to_string()),
            ("paper_heave", heave.to_string()),
            ("road_class", r.settings.road_class.clone()),
            ("box", box_text()),
        ],
    );
    if r.preset == preset::DEFAULT
        && let Some(s0) = r.s0(SPEEDS[0])
    {
        let max_dev = max_of(
            s0.iter()
                .zip(&published::TABLE3_S0)
                .map(|(a, b)| 100.0 * (a / b - 1.0).abs()),
        );
        s.push('\n');
        s.push_str(&STATEMENTS.fill("uncalibrated", &[("max_dev", format!("{max_dev:.0}"))]));
    }
    s
}

/// The top-level `results/summary.md`: one line per preset and the wall time.
pub fn index(
    presets: &[(String, f64, String)],
    total_wall: f64,
    s: &super::cases::Settings,
) -> String {
    let rows: String = presets
        .iter()
        .map(|(name, wall, summary)| {
            format!("| `{name}` | {wall:.1} | [{name}/summary.md]({summary}) |\n")
        })
        .collect();
    PAGE.fill(
        "index",
        &[
            ("stop", s.stop.to_string()),
            ("settle", s.settle.to_string()),
            ("road_seed", s.road_seed.to_string()),
            ("budget", s.budget.to_string()),
            ("penalty", s.penalty.clone()),
            ("threads", s.threads.to_string()),
            ("rows", rows),
            ("total", format!("{total_wall:.1}")),
        ],
    ) + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn context() -> Context<'static> {
        Context {
            evidence: Some("EVIDENCE TABLE"),
            damping: Some(Damping::new(5000.0, 0.1, 116650.0, 10689.5)),
            computed: 600,
            from_journal: 0,
        }
    }

    #[test]
    fn summary_of_a_fake_study() {
        let r = super::super::tables::tests::fake();
        let t = r.tables();
        let md = markdown(&r, &t, &context());
        for needle in [
            "## Table 2",
            "## Table 3",
            "## Table 4",
            "EVIDENCE TABLE",
            "ours / paper",
            "Optima on the edge of the box",
            "**S1**",
            "**S2**",
            "`b1, b2 ∈ [0, 3000] kg`, `c1, c2 ∈ [0, 10000] N·s/m`",
            "81 starts `b1, b2 ∈ {980, 1960, 2940}`",
            "with b2 and c2 exactly on it",
            "worse than S0 in body acc and pitch acc",
        ] {
            assert!(md.contains(needle), "missing {needle:?}");
        }
        assert!(!md.contains("{{"), "unfilled placeholder:\n{md}");
        assert!(!md.contains("<!--"), "a section marker leaked:\n{md}");
        // The fake's S2 equals the paper's Table 3 row: every direction agrees.
        assert!(md.contains("agrees in 18 of 18"), "{md}");
        // The fake's S1 is the paper's S1: also all 18.
        assert_eq!(md.matches("agrees in 18 of 18").count(), 2);
    }

    #[test]
    fn every_section_fills_for_the_default_preset_without_evidence() {
        let mut r = super::super::tables::tests::fake();
        r.preset = preset::DEFAULT.into();
        r.preset_values.clear();
        for c in &mut r.cases {
            c.x[2] = c_max();
        }
        let t = r.tables();
        let cx = Context {
            evidence: None,
            ..context()
        };
        let md = markdown(&r, &t, &cx);
        for needle in [
            "This preset is not calibrated",
            "No evidence measured yet",
            "upper bound (10000 N·s/m) in 6 of 6 cases",
        ] {
            assert!(md.contains(needle), "missing {needle:?}:\n{md}");
        }
        assert!(!md.contains("{{"), "unfilled placeholder:\n{md}");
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
            &super::super::cases::Settings::default(),
        );
        assert!(s.contains("[paper/summary.md](paper/summary.md)"));
        assert!(s.contains("30.0 s"));
        assert!(s.contains("penalty step:200"));
        assert!(!s.contains("{{"));
    }
}

//! The paper's Tables 2-4 from our results, beside the paper's: as text
//! (stdout), CSV and JSON.

use std::fmt::Write as _;

use serde::Serialize;

use super::cases::{CaseResult, Settings};
use super::published::{self, INDICES, Layout, SPEEDS, pct_decrease};

/// Our model evaluated at the paper's Table 2 point (same road, same S0).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct AtPaperX {
    pub layout: String,
    pub speed: f64,
    pub x: [f64; 4],
    pub rms: [f64; 6],
}

/// Everything one preset's study produced.
#[derive(Debug, Clone, Serialize)]
pub struct PresetResults {
    pub preset: String,
    pub preset_description: String,
    pub preset_values: Vec<(String, String)>,
    pub settings: Settings,
    pub cases: Vec<CaseResult>,
    pub at_paper_x: Vec<AtPaperX>,
    pub wall_seconds: f64,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table2Row {
    pub layout: String,
    pub speed: f64,
    pub x: [f64; 4],
    pub f: f64,
    pub sum_of_ratios: f64,
    pub penalised: bool,
    pub on_bounds: Vec<String>,
    pub paper_x: [f64; 4],
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table3Row {
    pub speed: f64,
    pub layout: String,
    pub ours: [f64; 6],
    pub paper: Option<[f64; 6]>,
    /// Our model at the paper's Table 2 point.
    pub ours_at_paper_x: Option<[f64; 6]>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table4Row {
    pub speed: f64,
    pub layout: String,
    /// Percent decrease against S0 (positive = better).
    pub ours: [f64; 6],
    pub paper: [f64; 6],
    pub ours_at_paper_x: Option<[f64; 6]>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Tables {
    pub table2: Vec<Table2Row>,
    pub table3: Vec<Table3Row>,
    pub table4: Vec<Table4Row>,
}

impl PresetResults {
    pub fn case(&self, layout: Layout, speed: f64) -> Option<&CaseResult> {
        self.cases
            .iter()
            .find(|c| c.layout == layout.name() && c.speed == speed)
    }

    pub fn at_paper(&self, layout: Layout, speed: f64) -> Option<&AtPaperX> {
        self.at_paper_x
            .iter()
            .find(|c| c.layout == layout.name() && c.speed == speed)
    }

    /// S0's RMS values at `speed` (the baseline of that speed's cases).
    pub fn s0(&self, speed: f64) -> Option<[f64; 6]> {
        self.cases.iter().find(|c| c.speed == speed).map(|c| c.s0)
    }

    pub fn tables(&self) -> Tables {
        let mut table2 = Vec::new();
        let mut table3 = Vec::new();
        let mut table4 = Vec::new();
        for layout in [Layout::S1, Layout::S2] {
            for &speed in &SPEEDS {
                if let Some(c) = self.case(layout, speed) {
                    table2.push(Table2Row {
                        layout: c.layout.clone(),
                        speed,
                        x: c.x,
                        f: c.f,
                        sum_of_ratios: c.ratio_sum(),
                        penalised: c.penalised,
                        on_bounds: c.on_bounds.clone(),
                        paper_x: published::paper_x(layout).expect("S1/S2"),
                    });
                }
            }
        }
        for (k, &speed) in SPEEDS.iter().enumerate() {
            let Some(s0) = self.s0(speed) else { continue };
            table3.push(Table3Row {
                speed,
                layout: "S0".into(),
                ours: s0,
                paper: published::paper_rms(Layout::S0, speed),
                ours_at_paper_x: None,
            });
            for layout in [Layout::S1, Layout::S2] {
                let Some(c) = self.case(layout, speed) else {
                    continue;
                };
                let at = self.at_paper(layout, speed).map(|a| a.rms);
                table3.push(Table3Row {
                    speed,
                    layout: c.layout.clone(),
                    ours: c.rms,
                    paper: published::paper_rms(layout, speed),
                    ours_at_paper_x: at,
                });
                let pct = |v: [f64; 6]| -> [f64; 6] {
                    std::array::from_fn(|i| pct_decrease(v[i], s0[i]))
                };
                table4.push(Table4Row {
                    speed,
                    layout: c.layout.clone(),
                    ours: pct(c.rms),
                    paper: published::paper_pct(layout, k).expect("S1/S2"),
                    ours_at_paper_x: at.map(pct),
                });
            }
        }
        Tables {
            table2,
            table3,
            table4,
        }
    }
}

/// A value with 4 significant digits (plain notation).
pub fn sig4(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (3 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

fn pct1(v: f64) -> String {
    format!("{v:+.1}")
}

/// A fixed-width text table.
pub fn text_table(header: &[String], rows: &[Vec<String>]) -> String {
    let n = header.len();
    let mut w: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate().take(n) {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, cells: &[String]| {
        for (i, c) in cells.iter().enumerate() {
            let pad = w[i] - c.chars().count();
            if i == 0 {
                let _ = write!(s, "{c}{}", " ".repeat(pad));
            } else {
                let _ = write!(s, "  {}{c}", " ".repeat(pad));
            }
        }
        s.push('\n');
    };
    line(&mut s, header);
    let total: usize = w.iter().sum::<usize>() + 2 * (n - 1);
    s.push_str(&"-".repeat(total));
    s.push('\n');
    for r in rows {
        line(&mut s, r);
    }
    s
}

fn idx_header(first: &[&str]) -> Vec<String> {
    first
        .iter()
        .map(|s| s.to_string())
        .chain(INDICES.iter().map(|i| format!("{} [{}]", i.label, i.unit)))
        .collect()
}

impl Tables {
    /// The three tables as text for stdout.
    pub fn text(&self) -> String {
        let mut s = String::new();
        s.push_str("Table 2: optimised X (ours per speed; the paper's one row per layout)\n");
        let header: Vec<String> = [
            "layout",
            "speed",
            "source",
            "b1 [kg]",
            "b2 [kg]",
            "c1 [N s/m]",
            "c2 [N s/m]",
            "f",
            "note",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut rows = Vec::new();
        for r in &self.table2 {
            let mut note = Vec::new();
            if r.penalised {
                note.push("penalised".to_string());
            }
            if !r.on_bounds.is_empty() {
                note.push(format!("on bound: {}", r.on_bounds.join(", ")));
            }
            let mut row = vec![r.layout.clone(), format!("{}", r.speed), "ours".into()];
            row.extend(r.x.iter().map(|v| format!("{v:.1}")));
            row.push(format!("{:.4}", r.f));
            row.push(note.join("; "));
            rows.push(row);
            if r.speed == SPEEDS[SPEEDS.len() - 1] {
                let mut p = vec![r.layout.clone(), "-".into(), "paper".into()];
                p.extend(r.paper_x.iter().map(|v| format!("{v:.1}")));
                p.push(String::new());
                p.push(String::new());
                rows.push(p);
            }
        }
        s.push_str(&text_table(&header, &rows));
        s.push_str("\nTable 3: RMS values (paper: 10 m/s only)\n");
        let mut rows = Vec::new();
        for r in &self.table3 {
            let mut row = vec![format!("{}", r.speed), r.layout.clone(), "ours".into()];
            row.extend(r.ours.iter().map(|v| sig4(*v)));
            rows.push(row);
            if let Some(p) = r.paper {
                let mut row = vec![String::new(), String::new(), "paper".into()];
                row.extend(p.iter().map(|v| sig4(*v)));
                rows.push(row);
            }
        }
        s.push_str(&text_table(
            &idx_header(&["speed", "layout", "source"]),
            &rows,
        ));
        s.push_str(
            "\nTable 4 / Figure 13: percent decrease against S0 (+ = better; paper: Table 4 at \
             10 m/s, its text at 15 and 20 m/s)\n",
        );
        let mut rows = Vec::new();
        for r in &self.table4 {
            let mut row = vec![format!("{}", r.speed), r.layout.clone(), "ours".into()];
            row.extend(r.ours.iter().map(|v| pct1(*v)));
            rows.push(row);
            let mut row = vec![String::new(), String::new(), "paper".into()];
            row.extend(r.paper.iter().map(|v| pct1(*v)));
            rows.push(row);
        }
        let h: Vec<String> = ["speed", "layout", "source"]
            .iter()
            .map(|s| s.to_string())
            .chain(INDICES.iter().map(|i| format!("{} %", i.label)))
            .collect();
        s.push_str(&text_table(&h, &rows));
        s
    }

    pub fn table2_csv(&self) -> String {
        let mut s = String::from(
            "layout,speed_mps,b1,b2,c1,c2,f,sum_of_ratios,penalised,on_bounds,paper_b1,paper_b2,paper_c1,paper_c2\n",
        );
        for r in &self.table2 {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},\"{}\",{},{},{},{}",
                r.layout,
                r.speed,
                r.x[0],
                r.x[1],
                r.x[2],
                r.x[3],
                r.f,
                r.sum_of_ratios,
                r.penalised,
                r.on_bounds.join("; "),
                r.paper_x[0],
                r.paper_x[1],
                r.paper_x[2],
                r.paper_x[3]
            );
        }
        s
    }

    fn indexed_csv(rows: &[(f64, &str, &str, [f64; 6])]) -> String {
        let mut s = String::from("speed_mps,layout,source");
        for i in INDICES {
            let _ = write!(s, ",{}", i.signal);
        }
        s.push('\n');
        for (speed, layout, source, v) in rows {
            let _ = write!(s, "{speed},{layout},{source}");
            for x in v {
                let _ = write!(s, ",{x}");
            }
            s.push('\n');
        }
        s
    }

    /// RMS values; `source` is `ours`, `paper` or `ours_at_paper_x`.
    pub fn table3_csv(&self) -> String {
        let mut rows = Vec::new();
        for r in &self.table3 {
            rows.push((r.speed, r.layout.as_str(), "ours", r.ours));
            if let Some(p) = r.paper {
                rows.push((r.speed, r.layout.as_str(), "paper", p));
            }
            if let Some(p) = r.ours_at_paper_x {
                rows.push((r.speed, r.layout.as_str(), "ours_at_paper_x", p));
            }
        }
        Self::indexed_csv(&rows)
    }

    /// Percent decreases against S0.
    pub fn table4_csv(&self) -> String {
        let mut rows = Vec::new();
        for r in &self.table4 {
            rows.push((r.speed, r.layout.as_str(), "ours", r.ours));
            rows.push((r.speed, r.layout.as_str(), "paper", r.paper));
            if let Some(p) = r.ours_at_paper_x {
                rows.push((r.speed, r.layout.as_str(), "ours_at_paper_x", p));
            }
        }
        Self::indexed_csv(&rows)
    }
}

/// `study.json`: the preset's results, its tables and the paper's numbers.
pub fn study_json(r: &PresetResults, t: &Tables) -> serde_json::Value {
    let units: serde_json::Map<String, serde_json::Value> = INDICES
        .iter()
        .map(|i| (i.signal.to_string(), serde_json::json!(i.unit)))
        .collect();
    serde_json::json!({
        "format": "hpis-study",
        "version": 1,
        "preset": {
            "name": r.preset,
            "description": r.preset_description,
            "values": r.preset_values.iter().map(|(n, v)| serde_json::json!({"name": n, "value": v})).collect::<Vec<_>>(),
        },
        "settings": r.settings,
        "indices": INDICES.iter().map(|i| i.signal).collect::<Vec<_>>(),
        "units": units,
        "cases": r.cases,
        "ours_at_paper_x": r.at_paper_x,
        "tables": t,
        "paper": {
            "table2": {"S1": published::TABLE2_S1, "S1_alternative_reading": published::TABLE2_S1_ALT, "S2": published::TABLE2_S2},
            "table3_10mps": {"S0": published::TABLE3_S0, "S1": published::TABLE3_S1, "S2": published::TABLE3_S2},
            "pct_decrease": {"speeds": SPEEDS, "S1": published::PCT_S1, "S2": published::PCT_S2},
        },
        "wall_seconds": r.wall_seconds,
    })
}

#[cfg(test)]
pub mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A tiny fake study: S0 = the paper's, S1/S2 = the paper's Table 3 rows scaled.
    pub fn fake() -> PresetResults {
        let mut cases = Vec::new();
        for layout in ["S1", "S2"] {
            for speed in SPEEDS {
                let rms = if layout == "S1" {
                    published::TABLE3_S1
                } else {
                    published::TABLE3_S2
                };
                cases.push(CaseResult {
                    layout: layout.into(),
                    speed,
                    x: if layout == "S1" {
                        [203.0, 212.4, 7687.7, 316.1]
                    } else {
                        [3000.0, 2940.0, 2930.5, 0.0]
                    },
                    f: if layout == "S1" { 205.3 } else { 5.1 },
                    rms,
                    s0: published::TABLE3_S0,
                    penalised: layout == "S1",
                    on_bounds: if layout == "S2" {
                        vec![
                            "b1 = 3000 (upper bound)".into(),
                            "c2 = 0 (lower bound)".into(),
                        ]
                    } else {
                        vec![]
                    },
                    evaluations: 100,
                    cache_hits: 3,
                    failed: 0,
                    computed: 100,
                    from_journal: 0,
                    wall_seconds: 0.5,
                    convergence: vec![(1, 250.0), (50, 6.0), (100, 5.1)],
                    folder: PathBuf::from("/tmp/x"),
                });
            }
        }
        PresetResults {
            preset: "fake".into(),
            preset_description: "a fake".into(),
            preset_values: vec![("m1".into(), "600".into())],
            settings: Settings::default(),
            cases,
            at_paper_x: vec![AtPaperX {
                layout: "S2".into(),
                speed: 10.0,
                x: published::TABLE2_S2,
                rms: published::TABLE3_S2,
            }],
            wall_seconds: 1.0,
        }
    }

    #[test]
    fn tables_from_a_fake_study() {
        let r = fake();
        let t = r.tables();
        assert_eq!(t.table2.len(), 6);
        assert_eq!(t.table3.len(), 9);
        assert_eq!(t.table4.len(), 6);
        // The fake's 10 m/s percentages are Table 3's, i.e. Table 4's within rounding.
        let s2 = t
            .table4
            .iter()
            .find(|r| r.layout == "S2" && r.speed == 10.0)
            .unwrap();
        for k in 0..6 {
            assert!((s2.ours[k] - s2.paper[k]).abs() < 0.5);
        }
        assert!(s2.ours_at_paper_x.is_some());
        let text = t.text();
        assert!(text.contains("Table 2") && text.contains("Table 3") && text.contains("Table 4"));
        assert!(text.contains("on bound: b1 = 3000 (upper bound)"));
        assert!(text.contains("0.3945"), "{text}");
    }

    #[test]
    fn csv_has_a_header_and_one_line_per_row() {
        let t = fake().tables();
        let c2 = t.table2_csv();
        assert_eq!(c2.lines().count(), 7);
        assert!(c2.starts_with("layout,speed_mps,b1"));
        let c3 = t.table3_csv();
        // 9 ours rows + 3 paper rows (10 m/s) + 1 at-paper-x row.
        assert_eq!(c3.lines().count(), 1 + 9 + 3 + 1);
        let header_cols = c3.lines().next().unwrap().split(',').count();
        assert!(c3.lines().all(|l| l.split(',').count() == header_cols));
        let c4 = t.table4_csv();
        assert_eq!(c4.lines().count(), 1 + 12 + 1);
    }

    #[test]
    fn study_json_round_trips() {
        let r = fake();
        let t = r.tables();
        let j = study_json(&r, &t);
        let text = serde_json::to_string(&j).unwrap();
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back["preset"]["name"], "fake");
        assert_eq!(back["cases"].as_array().unwrap().len(), 6);
        assert_eq!(back["tables"]["table4"].as_array().unwrap().len(), 6);
        assert_eq!(back["paper"]["table3_10mps"]["S0"][0], 0.3945);
    }

    #[test]
    fn sig4_formats() {
        assert_eq!(sig4(0.39451), "0.3945");
        assert_eq!(sig4(3634.81), "3635");
        assert_eq!(sig4(0.0172), "0.01720");
        assert_eq!(sig4(12.345), "12.35");
    }
}

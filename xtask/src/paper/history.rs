//! Figures 7-12: time histories of S0, S1 and S2 (at their optimised X)
//! at 10 m/s, recorded through the importer.

use std::fmt::Write as _;
use std::sync::Arc;

use fmi2_import::{Fmu, SimSpec};

use super::cases::Settings;
use super::preset::Preset;
use super::published::INDICES;
use super::sim;

/// Recorded signals: one series per layout, six columns each.
#[derive(Debug, Clone)]
pub struct History {
    pub speed: f64,
    pub time: Vec<f64>,
    /// `(label, columns)`; columns in `INDICES` order.
    pub curves: Vec<(String, Vec<Vec<f64>>)>,
}

pub const DURATION: f64 = 10.0;
pub const STEP: f64 = 0.005;

/// Record S0 and each `(label, layout, x)` over `DURATION` s.
pub fn record(
    fmu: &Arc<Fmu>,
    preset: &Preset,
    s: &Settings,
    speed: f64,
    layouts: &[(String, &str, Option<[f64; 4]>)],
) -> Result<History, String> {
    let mut time = Vec::new();
    let mut curves = Vec::new();
    for (label, layout, x) in layouts {
        let sets = s.run_sets(preset, speed, layout, x.as_ref());
        let values = sim::typed(fmu, &sets, "time history")?;
        let spec = SimSpec {
            record: true,
            ..sim::spec(
                values,
                DURATION,
                STEP,
                INDICES.iter().map(|i| i.signal.to_string()).collect(),
            )
        };
        let r = fmi2_import::simulate(fmu, &spec).map_err(|e| e.to_string())?;
        let series = r.series.ok_or("no recorded series")?;
        if time.is_empty() {
            time = series.time.clone();
        }
        curves.push((label.clone(), series.columns));
    }
    Ok(History {
        speed,
        time,
        curves,
    })
}

impl History {
    /// `t, <layout>_<index>...` CSV.
    pub fn csv(&self) -> String {
        let mut s = String::from("t");
        for (label, _) in &self.curves {
            for i in INDICES {
                let _ = write!(s, ",{label}_{}", i.signal);
            }
        }
        s.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            let _ = write!(s, "{t}");
            for (_, cols) in &self.curves {
                for c in cols {
                    let _ = write!(s, ",{}", c[k]);
                }
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_layout() {
        let h = History {
            speed: 10.0,
            time: vec![0.0, 0.01],
            curves: vec![
                ("S0".into(), vec![vec![1.0, 2.0]; 6]),
                ("S1".into(), vec![vec![3.0, 4.0]; 6]),
            ],
        };
        let c = h.csv();
        let lines: Vec<&str> = c.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].starts_with("t,S0_body_acc,S0_pitch_acc"));
        assert_eq!(lines[0].split(',').count(), 13);
        assert_eq!(lines[2].split(',').count(), 13);
    }
}

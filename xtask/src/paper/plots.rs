//! PNG plots (plotters, bitmap backend); their text needs the font of `crate::font`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::font::{font, text_available};

use super::cases::CaseResult;
use super::history::History;
use super::published::{INDICES, Layout};
use super::tables::PresetResults;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> String + '_ {
    move |e| format!("{}: {e:?}", path.display())
}

const S0_COLOUR: RGBColor = RGBColor(110, 110, 110);
const S1_COLOUR: RGBColor = RGBColor(31, 119, 180);
const S2_COLOUR: RGBColor = RGBColor(214, 39, 40);

fn colour(label: &str) -> RGBColor {
    if label.starts_with("S1") {
        S1_COLOUR
    } else if label.starts_with("S2") {
        S2_COLOUR
    } else {
        S0_COLOUR
    }
}

/// Three significant digits, plain.
fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (2 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Best objective value against evaluations: the whole history (log
/// scale) above, and a zoom on the last 5 % above the final value below.
pub fn convergence(path: &Path, title: &str, c: &CaseResult) -> Result<(), String> {
    let text = text_available();
    let pts: Vec<(f64, f64)> = c
        .convergence
        .iter()
        .filter(|(_, f)| f.is_finite() && *f > 0.0)
        .map(|&(e, f)| (e as f64, f))
        .collect();
    if pts.is_empty() {
        return Err(format!("{}: nothing to plot", path.display()));
    }
    let xmax = pts.iter().map(|p| p.0).fold(1.0, f64::max);
    let fmin = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let ymax = pts.iter().map(|p| p.1).fold(0.0, f64::max);
    let root = BitMapBackend::new(path, (900, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    let body: Area = if text {
        let (top, rest) = root.split_vertically(36);
        top.draw(&Text::new(title.to_string(), (20, 8), font(20)))
            .map_err(err(path))?;
        rest
    } else {
        root.clone()
    };
    let (upper, lower) = body.split_vertically((52).percent());
    let col = colour(&c.layout);
    // Whole history, on a log10 axis drawn as linear in log10(f) (plotters'
    // own log axis labels only powers of ten, none in a narrow range).
    {
        let logs: Vec<(f64, f64)> = pts.iter().map(|&(e, f)| (e, f.log10())).collect();
        let (lo, hi) = (fmin.log10() - 0.01, (ymax * 1.05).max(fmin * 1.1).log10());
        let mut b = ChartBuilder::on(&upper);
        b.margin(12).margin_right(30);
        if text {
            b.x_label_area_size(40).y_label_area_size(70);
        }
        let mut chart = b.build_cartesian_2d(0.0..xmax, lo..hi).map_err(err(path))?;
        {
            let mut mesh = chart.configure_mesh();
            mesh.x_max_light_lines(1).y_max_light_lines(1);
            if text {
                mesh.x_desc("evaluations")
                    .y_desc("best f (log scale)")
                    .label_style(font(14))
                    .x_label_formatter(&|v| format!("{v:.0}"))
                    .y_label_formatter(&|v| sig3(10f64.powf(*v)));
            }
            mesh.draw().map_err(err(path))?;
        }
        chart
            .draw_series(LineSeries::new(logs.iter().copied(), col.stroke_width(2)))
            .map_err(err(path))?;
        if text {
            chart
                .draw_series(std::iter::once(Text::new(
                    format!(
                        "final f = {:.5}{}",
                        fmin,
                        if c.penalised { " (penalised)" } else { "" }
                    ),
                    (xmax * 0.5, hi - 0.1 * (hi - lo)),
                    font(16),
                )))
                .map_err(err(path))?;
        }
    }
    // Zoom.
    {
        let (lo, hi) = (fmin - 0.002 * fmin.abs(), fmin * 1.05);
        let zoom: Vec<(f64, f64)> = pts.iter().map(|&(e, f)| (e, f.min(hi))).collect();
        let first = pts.iter().position(|p| p.1 < hi).unwrap_or(0);
        let x0 = pts[first].0;
        let mut b = ChartBuilder::on(&lower);
        b.margin(12).margin_right(30);
        if text {
            b.x_label_area_size(40).y_label_area_size(70);
        }
        let mut chart = b
            .build_cartesian_2d(x0..xmax.max(x0 + 1.0), lo..hi)
            .map_err(err(path))?;
        {
            let mut mesh = chart.configure_mesh();
            mesh.x_max_light_lines(1).y_max_light_lines(1);
            if text {
                mesh.x_desc("evaluations")
                    .y_desc("best f (zoom: final +5 %)")
                    .label_style(font(14))
                    .x_label_formatter(&|v| format!("{v:.0}"))
                    .y_label_formatter(&|v| format!("{v:.4}"));
            }
            mesh.draw().map_err(err(path))?;
        }
        chart
            .draw_series(LineSeries::new(
                zoom[first..].iter().copied(),
                col.stroke_width(2),
            ))
            .map_err(err(path))?;
    }
    root.present().map_err(err(path))
}

/// Figure 13 style: six groups (the indices), bars RMS/RMS(S0) of S0, S1
/// and S2, with the paper's ratios as black ticks.
pub fn figure13(path: &Path, r: &PresetResults, speed: f64, k: usize) -> Result<(), String> {
    let text = text_available();
    let s1 = r.case(Layout::S1, speed);
    let s2 = r.case(Layout::S2, speed);
    let Some(s0) = r.s0(speed) else {
        return Err(format!("{}: no S0 at {speed} m/s", path.display()));
    };
    let ratio = |c: Option<&CaseResult>| {
        c.map(|c| -> [f64; 6] { std::array::from_fn(|i| c.rms[i] / s0[i]) })
    };
    let (r1, r2) = (ratio(s1), ratio(s2));
    let p1 = super::published::paper_pct(Layout::S1, k).map(|p| p.map(|v| 1.0 - v / 100.0));
    let p2 = super::published::paper_pct(Layout::S2, k).map(|p| p.map(|v| 1.0 - v / 100.0));
    let mut ymax: f64 = 1.0;
    for v in [r1, r2, p1, p2].into_iter().flatten() {
        ymax = ymax.max(v.iter().copied().fold(0.0, f64::max));
    }
    let ymax = ymax * 1.12;
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    let mut b = ChartBuilder::on(&root);
    b.margin(15);
    if text {
        b.caption(
            format!(
                "RMS relative to S0 at {speed} m/s, class B (preset {})",
                r.preset
            ),
            font(20),
        )
        .x_label_area_size(50)
        .y_label_area_size(60);
    }
    let mut chart = b
        .build_cartesian_2d(0.0..6.0, 0.0..ymax)
        .map_err(err(path))?;
    {
        let mut mesh = chart.configure_mesh();
        mesh.disable_x_mesh().x_labels(0);
        if text {
            mesh.y_desc("RMS / RMS(S0)").label_style(font(14));
        }
        mesh.draw().map_err(err(path))?;
    }
    let w = 0.25;
    let series: [(&str, Option<[f64; 6]>, RGBColor); 3] = [
        ("S0", Some([1.0; 6]), S0_COLOUR),
        ("S1", r1, S1_COLOUR),
        ("S2", r2, S2_COLOUR),
    ];
    for (j, &(label, vals, col)) in series.iter().enumerate() {
        let Some(vals) = vals else { continue };
        let bars = (0..6).map(|i| {
            let x0 = i as f64 + 0.125 + j as f64 * w;
            Rectangle::new([(x0, 0.0), (x0 + w * 0.92, vals[i])], col.filled())
        });
        let drawn = chart.draw_series(bars).map_err(err(path))?;
        if text {
            drawn
                .label(label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], col.filled()));
        }
    }
    // The paper's ratios: a black tick across its bar.
    for (j, p) in [(1usize, p1), (2, p2)] {
        let Some(p) = p else { continue };
        let ticks = (0..6).map(move |i| {
            let x0 = i as f64 + 0.125 + j as f64 * w;
            PathElement::new(
                vec![(x0 - 0.02, p[i]), (x0 + w * 0.92 + 0.02, p[i])],
                BLACK.stroke_width(3),
            )
        });
        let drawn = chart.draw_series(ticks).map_err(err(path))?;
        if text && j == 1 {
            drawn.label("paper (Table 4 / text)").legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(3))
            });
        }
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 1.0), (6.0, 1.0)],
            BLACK.mix(0.4),
        )))
        .map_err(err(path))?;
    if text {
        for (i, idx) in INDICES.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
            let style = font(15).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ));
            root.draw(&Text::new(idx.label.to_string(), (px, py + 8), style))
                .map_err(err(path))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .label_font(font(14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err(path))?;
    }
    root.present().map_err(err(path))
}

/// Figures 7-12: six panels, three curves each.
pub fn time_history(path: &Path, h: &History, preset: &str) -> Result<(), String> {
    let text = text_available();
    let root = BitMapBackend::new(path, (1400, 1300)).into_drawing_area();
    root.fill(&WHITE).map_err(err(path))?;
    let body: Area = if text {
        let (top, rest) = root.split_vertically(40);
        top.draw(&Text::new(
            format!(
                "Time histories at {} m/s, class B (preset {preset}): S0, S1 and S2 at their optimised X",
                h.speed
            ),
            (20, 10),
            font(20),
        ))
        .map_err(err(path))?;
        rest
    } else {
        root.clone()
    };
    let panels = body.split_evenly((3, 2));
    let t0 = h.time.first().copied().unwrap_or(0.0);
    let t1 = h.time.last().copied().unwrap_or(1.0);
    for (k, (panel, idx)) in panels.iter().zip(INDICES.iter()).enumerate() {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (_, cols) in &h.curves {
            for v in &cols[k] {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            (lo, hi) = (-1.0, 1.0);
        }
        let pad = 0.05 * (hi - lo);
        let mut b = ChartBuilder::on(panel);
        b.margin(10);
        if text {
            b.caption(
                format!("{} [{}] (Figure {})", idx.label, idx.unit, 7 + k),
                font(17),
            )
            .x_label_area_size(35)
            .y_label_area_size(70);
        }
        let mut chart = b
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(err(path))?;
        {
            let mut mesh = chart.configure_mesh();
            if text {
                mesh.x_desc("t [s]").label_style(font(13));
                if idx.unit == "N" {
                    mesh.y_label_formatter(&|v| format!("{v:.0}"));
                }
            }
            mesh.draw().map_err(err(path))?;
        }
        for (label, cols) in &h.curves {
            let col = colour(label);
            let width = if label.starts_with("S0") { 1 } else { 2 };
            let drawn = chart
                .draw_series(LineSeries::new(
                    h.time.iter().copied().zip(cols[k].iter().copied()),
                    col.stroke_width(width),
                ))
                .map_err(err(path))?;
            if text {
                let label = label.clone();
                drawn.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(3))
                });
            }
        }
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .label_font(font(13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err(path))?;
        }
    }
    root.present().map_err(err(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_every_plot_of_a_fake_study() {
        let r = super::super::tables::tests::fake();
        let dir = std::env::temp_dir().join(format!("xtask-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = &r.cases[0];
        convergence(&dir.join("c.png"), "conv", c).unwrap();
        figure13(&dir.join("f13.png"), &r, 10.0, 0).unwrap();
        let h = History {
            speed: 10.0,
            time: (0..100).map(|i| i as f64 * 0.01).collect(),
            curves: ["S0", "S1", "S2"]
                .iter()
                .enumerate()
                .map(|(j, l)| {
                    (
                        l.to_string(),
                        (0..6)
                            .map(|k| {
                                (0..100)
                                    .map(|i| ((i + j * 7 + k) as f64 * 0.1).sin())
                                    .collect()
                            })
                            .collect(),
                    )
                })
                .collect(),
        };
        time_history(&dir.join("th.png"), &h, "fake").unwrap();
        for f in ["c.png", "f13.png", "th.png"] {
            let bytes = std::fs::read(dir.join(f)).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{f}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

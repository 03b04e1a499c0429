//! `model.png`, the FMU's icon (FMI 2.0, section 2.3) and the figure of its documentation: the
//! half-car on its road, with the three strut layouts beside it, drawn from code.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::font::{font, text_available};

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Drawn = Result<(), String>;

const INK: RGBColor = RGBColor(30, 30, 30);
const BODY: RGBColor = RGBColor(205, 220, 238);
const WHEEL: RGBColor = RGBColor(225, 225, 225);
const S1_COLOUR: RGBColor = RGBColor(31, 119, 180);
const S2_COLOUR: RGBColor = RGBColor(214, 39, 40);

/// Width and height of model.png in pixels.
pub const SIZE: (u32, u32) = (1200, 620);

/// Draws the sketch into `path` (a PNG).
pub fn png(path: &Path) -> Drawn {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (car, layouts) = root.split_horizontally(760);
    half_car(&car)?;
    for (i, (name, series, colour)) in [
        ("S0  traditional strut", None, INK),
        ("S1  inerter b ∥ damper c", Some(false), S1_COLOUR),
        ("S2  inerter b — damper c in series", Some(true), S2_COLOUR),
    ]
    .into_iter()
    .enumerate()
    {
        let y = 20 + 200 * i as i32;
        layout(&layouts, (10, y), name, series, colour)?;
    }
    root.present().map_err(e)
}

fn e<E: std::fmt::Debug>(err: E) -> String {
    format!("model.png: {err:?}")
}

fn line(a: &Area, pts: Vec<(i32, i32)>, width: u32) -> Drawn {
    a.draw(&PathElement::new(pts, INK.stroke_width(width)))
        .map_err(e)
}

fn text(a: &Area, s: &str, at: (i32, i32), size: u32) -> Drawn {
    if text_available() {
        a.draw(&Text::new(s.to_string(), at, font(size)))
            .map_err(e)?;
    }
    Ok(())
}

/// A coil spring along x = `x` from `top` down to `bottom`.
fn spring(a: &Area, x: i32, top: i32, bottom: i32, colour: RGBColor) -> Drawn {
    let lead = (bottom - top) / 6;
    let mut pts = vec![(x, top), (x, top + lead)];
    let coils = 6;
    let pitch = (bottom - top - 2 * lead) as f64 / coils as f64;
    for k in 0..coils {
        let y = top + lead + (pitch * (k as f64 + 0.5)) as i32;
        pts.push((x + if k % 2 == 0 { 12 } else { -12 }, y));
    }
    pts.extend([(x, bottom - lead), (x, bottom)]);
    a.draw(&PathElement::new(pts, colour.stroke_width(2)))
        .map_err(e)
}

/// A dashpot: a cylinder open at the top with a piston rod coming down into it.
fn dashpot(a: &Area, x: i32, top: i32, bottom: i32, colour: RGBColor) -> Drawn {
    let mid = (top + bottom) / 2;
    let style = colour.stroke_width(2);
    a.draw(&PathElement::new(vec![(x, top), (x, mid + 6)], style))
        .map_err(e)?;
    a.draw(&PathElement::new(
        vec![(x - 9, mid + 6), (x + 9, mid + 6)],
        style,
    ))
    .map_err(e)?;
    a.draw(&PathElement::new(
        vec![
            (x - 14, mid - 10),
            (x - 14, mid + 20),
            (x + 14, mid + 20),
            (x + 14, mid - 10),
        ],
        style,
    ))
    .map_err(e)?;
    a.draw(&PathElement::new(vec![(x, mid + 20), (x, bottom)], style))
        .map_err(e)
}

/// An inerter: a rod into a flywheel housing (the usual two-terminal symbol).
fn inerter(a: &Area, x: i32, top: i32, bottom: i32, colour: RGBColor) -> Drawn {
    let mid = (top + bottom) / 2;
    let style = colour.stroke_width(2);
    a.draw(&PathElement::new(vec![(x, top), (x, mid - 12)], style))
        .map_err(e)?;
    a.draw(&Rectangle::new(
        [(x - 16, mid - 12), (x + 16, mid + 12)],
        style,
    ))
    .map_err(e)?;
    a.draw(&PathElement::new(vec![(x - 16, mid), (x + 16, mid)], style))
        .map_err(e)?;
    a.draw(&PathElement::new(
        vec![(x - 6, mid - 12), (x - 6, mid + 12)],
        style,
    ))
    .map_err(e)?;
    a.draw(&PathElement::new(vec![(x, mid + 12), (x, bottom)], style))
        .map_err(e)
}

/// One strut between a plate at `top` and one at `bottom`: gas spring and orifice damper, plus
/// the ISD branch (none, parallel, or series).
fn strut(a: &Area, x: i32, top: i32, bottom: i32, series: Option<bool>, colour: RGBColor) -> Drawn {
    let half = if series.is_some() { 70 } else { 36 };
    line(a, vec![(x - half, top), (x + half, top)], 3)?;
    line(a, vec![(x - half, bottom), (x + half, bottom)], 3)?;
    let left = x - half + 12;
    spring(a, left, top, bottom, INK)?;
    dashpot(a, left + 36, top, bottom, INK)?;
    match series {
        None => {}
        Some(false) => {
            inerter(a, left + 72, top, bottom, colour)?;
            dashpot(a, left + 106, top, bottom, colour)?;
        }
        Some(true) => {
            let mid = (top + bottom) / 2;
            inerter(a, left + 86, top, mid, colour)?;
            dashpot(a, left + 86, mid, bottom, colour)?;
        }
    }
    Ok(())
}

fn layout(a: &Area, at: (i32, i32), name: &str, series: Option<bool>, colour: RGBColor) -> Drawn {
    text(a, name, (at.0 + 10, at.1), 20)?;
    strut(a, at.0 + 90, at.1 + 40, at.1 + 170, series, colour)?;
    let legend = match series {
        None => "gas spring + orifice damper",
        Some(_) => "strut + inerter-damper branch",
    };
    text(a, legend, (at.0 + 200, at.1 + 95), 16)
}

fn half_car(a: &Area) -> Drawn {
    let (rear, front) = (190, 570);
    // Road: a fixed pseudo-random profile (a sketch, not the model's road).
    let road: Vec<(i32, i32)> = (0..=38)
        .map(|k| {
            let x = 20 + 19 * k;
            let y = 565.0 + 6.0 * ((k as f64) * 1.7).sin() + 4.0 * ((k as f64) * 0.6).cos();
            (x, y as i32)
        })
        .collect();
    line(a, road, 2)?;
    text(
        a,
        "road zr_rear, zr_front (ISO 8608 or inputs)",
        (220, 585),
        16,
    )?;
    // Body m3, J.
    a.draw(&Rectangle::new([(120, 120), (640, 200)], BODY.filled()))
        .map_err(e)?;
    a.draw(&Rectangle::new(
        [(120, 120), (640, 200)],
        INK.stroke_width(2),
    ))
    .map_err(e)?;
    a.draw(&Circle::new((380, 160), 6, INK.filled()))
        .map_err(e)?;
    text(a, "body m3, pitch inertia J", (395, 135), 18)?;
    text(a, "heave z, pitch θ", (395, 165), 16)?;
    line(a, vec![(rear, 100), (380, 100)], 1)?;
    line(a, vec![(380, 100), (front, 100)], 1)?;
    text(a, "b", (280, 78), 18)?;
    text(a, "a", (470, 78), 18)?;
    text(a, "rear", (rear - 20, 40), 18)?;
    text(a, "front", (front - 24, 40), 18)?;
    for (x, mass, strut_name, tyre) in [
        (rear, "m2", "HPIS strut 2", "kt2"),
        (front, "m1", "HPIS strut 1", "kt1"),
    ] {
        // Unsprung mass, strut above it, tyre below it.
        strut(a, x, 200, 380, None, INK)?;
        text(a, strut_name, (x + 44, 280), 16)?;
        a.draw(&Circle::new((x, 435), 48, WHEEL.filled()))
            .map_err(e)?;
        a.draw(&Circle::new((x, 435), 48, INK.stroke_width(2)))
            .map_err(e)?;
        a.draw(&Rectangle::new(
            [(x - 30, 380), (x + 30, 420)],
            INK.stroke_width(2),
        ))
        .map_err(e)?;
        text(a, mass, (x - 12, 390), 18)?;
        spring(a, x, 420, 562, INK)?;
        text(a, tyre, (x + 20, 505), 16)?;
    }
    text(
        a,
        "hpis: half-car with hydro-pneumatic inerter suspension",
        (20, 8),
        20,
    )
}

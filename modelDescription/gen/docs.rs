//! documentation/index.html and the README's variable table, from the table and the notes.

use crate::table::{Start, Table, Var, real_text};
use quick_xml::escape::escape;
use serde::Deserialize;
use std::fmt::Write;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Notes {
    pub section: Vec<Section>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    pub title: String,
    pub body: String,
}

impl Notes {
    pub fn load(path: &str) -> Result<Notes, String> {
        let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
        toml::from_str(&text).map_err(|e| e.to_string())
    }
}

fn start_text(t: &Table, v: &Var) -> String {
    match t.start(v).expect("checked") {
        Some(Start::Real(x)) => real_text(x),
        Some(Start::Integer(i)) => i.to_string(),
        Some(Start::Enum(_, name)) => name,
        Some(Start::Boolean(b)) => b.to_string(),
        Some(Start::Str(s)) => format!("\"{s}\""),
        None => String::new(),
    }
}

fn range_text(t: &Table, v: &Var) -> String {
    if let Some(e) = &v.enum_name {
        return t.enums[e]
            .items
            .iter()
            .map(|i| i.name.as_str())
            .collect::<Vec<_>>()
            .join(", ");
    }
    let lo = t.min(v).map(real_text);
    let hi = t.max(v).map(real_text);
    match (v.positive, lo, hi) {
        (true, _, Some(h)) => format!("(0, {h}]"),
        (true, _, None) => "> 0".into(),
        (false, Some(l), Some(h)) => format!("[{l}, {h}]"),
        (false, Some(l), None) => format!(">= {l}"),
        (false, None, Some(h)) => format!("<= {h}"),
        (false, None, None) => String::new(),
    }
}

fn groups(t: &Table) -> Vec<(&str, Vec<&Var>)> {
    let mut g: Vec<(&str, Vec<&Var>)> = Vec::new();
    for v in &t.var {
        match g.iter_mut().find(|(name, _)| *name == v.group) {
            Some((_, list)) => list.push(v),
            None => g.push((&v.group, vec![v])),
        }
    }
    g
}

/// Inline markup of the notes: `code` spans only.
fn inline_html(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            write!(out, "<code>{}</code>", escape(part)).unwrap();
        } else {
            out += &escape(part);
        }
    }
    out
}

fn body_html(body: &str) -> String {
    let mut out = String::new();
    for para in body.trim().split("\n\n") {
        let lines: Vec<&str> = para.lines().map(str::trim).collect();
        if lines.iter().all(|l| l.starts_with("- ")) {
            out += "<ul>\n";
            for l in lines {
                writeln!(out, "<li>{}</li>", inline_html(&l[2..])).unwrap();
            }
            out += "</ul>\n";
        } else {
            writeln!(out, "<p>{}</p>", inline_html(&lines.join(" "))).unwrap();
        }
    }
    out
}

pub fn html(t: &Table, notes: &Notes, guid: &str) -> String {
    let m = &t.model;
    let mut h =
        String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    writeln!(
        h,
        "<title>{} {}</title>",
        escape(&m.name),
        escape(&m.version)
    )
    .unwrap();
    h += "<style>body{font-family:sans-serif;max-width:75em;margin:2em auto;padding:0 1em;line-height:1.4}\
table{border-collapse:collapse;width:100%;margin-bottom:1.5em}td,th{border:1px solid #bbb;padding:.25em .5em;text-align:left;vertical-align:top}\
th{background:#eee}code{background:#f4f4f4;padding:0 .2em}</style>\n</head>\n<body>\n";
    writeln!(
        h,
        "<h1>{} {}</h1>\n<p>{}</p>",
        escape(&m.name),
        escape(&m.version),
        escape(&m.description)
    )
    .unwrap();
    writeln!(h, "<p>FMI 2.0 Co-Simulation and Model Exchange, model identifier <code>{}</code>, GUID <code>{guid}</code>. Default experiment: {} s to {} s, step {} s.</p>",
        escape(&m.identifier), real_text(t.experiment.start), real_text(t.experiment.stop), real_text(t.experiment.step)).unwrap();
    h += "<figure><img src=\"../model.png\" alt=\"The half-car on its road, and the strut layouts S0, S1 and S2\" style=\"max-width:100%\"><figcaption>The half-car and the three strut layouts (<code>model.png</code> at the root of the FMU).</figcaption></figure>\n";
    h += "<h2>Contents</h2>\n<ul>\n";
    for s in &notes.section {
        writeln!(h, "<li>{}</li>", escape(&s.title)).unwrap();
    }
    h += "<li>Variables</li>\n</ul>\n";
    for s in &notes.section {
        writeln!(h, "<h2>{}</h2>\n{}", escape(&s.title), body_html(&s.body)).unwrap();
    }
    h += "<h2>Variables</h2>\n";
    for (group, vars) in groups(t) {
        writeln!(h, "<h3>{}</h3>\n<table>\n<tr><th>name</th><th>vr</th><th>type</th><th>causality / variability</th><th>unit</th><th>start</th><th>range</th><th>description</th></tr>", escape(group)).unwrap();
        for v in vars {
            let ty = v.enum_name.clone().unwrap_or(v.ty.clone());
            writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{} / {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                escape(&v.name),
                v.vr,
                escape(&ty),
                escape(&v.causality),
                escape(&v.variability),
                escape(v.unit.as_deref().unwrap_or("")),
                escape(start_text(t, v)),
                escape(range_text(t, v)),
                escape(&v.description)
            )
            .unwrap();
        }
        h += "</table>\n";
    }
    h += "<h2>Enumerations</h2>\n";
    for (name, e) in &t.enums {
        writeln!(
            h,
            "<h3>{}</h3>\n<p>{}</p>\n<table>\n<tr><th>item</th><th>value</th><th>meaning</th></tr>",
            escape(name),
            escape(&e.description)
        )
        .unwrap();
        for (i, it) in e.items.iter().enumerate() {
            writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>",
                escape(&it.name),
                i + 1,
                escape(&it.description)
            )
            .unwrap();
        }
        h += "</table>\n";
    }
    h += "<h2>Log categories</h2>\n<ul>\n";
    for (name, d) in &t.log_categories {
        writeln!(h, "<li><code>{}</code>: {}</li>", escape(name), escape(d)).unwrap();
    }
    h += "</ul>\n</body>\n</html>\n";
    h
}

/// The README's variable table (kept in step by `cargo xtask readme`; a test checks it).
pub fn markdown_table(t: &Table) -> String {
    let mut md = String::new();
    for (group, vars) in groups(t) {
        writeln!(md, "**{group}**\n").unwrap();
        md +=
            "| name | vr | type | causality / variability | unit | start | range | description |\n";
        md += "|---|---|---|---|---|---|---|---|\n";
        for v in vars {
            let ty = v.enum_name.clone().unwrap_or(v.ty.clone());
            writeln!(
                md,
                "| `{}` | {} | {} | {} / {} | {} | {} | {} | {} |",
                v.name,
                v.vr,
                ty,
                v.causality,
                v.variability,
                v.unit.as_deref().unwrap_or(""),
                start_text(t, v),
                range_text(t, v),
                v.description.replace('|', "\\|")
            )
            .unwrap();
        }
        md += "\n";
    }
    md
}

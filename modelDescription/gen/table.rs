//! The variable table: parsing and every consistency rule that can be checked before any code
//! exists (unique names and value references, legal FMI combinations, start values inside bounds).

use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    pub model: ModelInfo,
    pub experiment: Experiment,
    pub log_categories: BTreeMap<String, String>,
    pub units: BTreeMap<String, BTreeMap<String, i32>>,
    pub enums: BTreeMap<String, EnumDef>,
    pub var: Vec<Var>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelInfo {
    pub name: String,
    pub identifier: String,
    pub version: String,
    pub description: String,
    pub author: String,
    pub license: String,
    pub generation_tool: String,
    /// Model Exchange's event indicators (numberOfEventIndicators).
    pub event_indicators: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnumDef {
    pub description: String,
    pub items: Vec<EnumItem>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnumItem {
    pub name: String,
    pub description: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    #[serde(rename = "type")]
    pub ty: String,
    #[serde(rename = "enum")]
    pub enum_name: Option<String>,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    pub start: Option<toml::Value>,
    pub min: Option<toml::Value>,
    pub max: Option<toml::Value>,
    #[serde(default)]
    pub positive: bool,
    pub unit: Option<String>,
    /// For a state derivative: the name of its state.
    pub derivative: Option<String>,
    pub bind: String,
    pub group: String,
    pub description: String,
}

/// A start value, typed.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i64),
    /// 1-based enumeration value and item name.
    Enum(i64, String),
    Boolean(bool),
    Str(String),
}

impl Table {
    pub fn load(path: &str) -> Result<Table, String> {
        let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
        let table: Table = toml::from_str(&text).map_err(|e| e.to_string())?;
        table.check()?;
        Ok(table)
    }

    fn check(&self) -> Result<(), String> {
        let mut names = BTreeSet::new();
        let mut vrs = BTreeSet::new();
        let mut binds = BTreeSet::new();
        for v in &self.var {
            let at = |msg: String| format!("variable '{}': {msg}", v.name);
            if !names.insert(v.name.as_str()) {
                return Err(at("duplicate name".into()));
            }
            if !vrs.insert((self.fmi_type(v), v.vr)) {
                return Err(at(format!("duplicate value reference {}", v.vr)));
            }
            if v.bind != "const" && !binds.insert(v.bind.as_str()) {
                return Err(at(format!("bind '{}' used twice", v.bind)));
            }
            if !matches!(
                v.ty.as_str(),
                "Real" | "Integer" | "Boolean" | "String" | "Enumeration"
            ) {
                return Err(at(format!("unknown type '{}'", v.ty)));
            }
            if (v.ty == "Enumeration") != v.enum_name.is_some() {
                return Err(at("an Enumeration needs `enum`, and only it".into()));
            }
            if let Some(e) = &v.enum_name
                && !self.enums.contains_key(e)
            {
                return Err(at(format!("unknown enumeration '{e}'")));
            }
            if let Some(u) = &v.unit {
                if v.ty != "Real" {
                    return Err(at("only Real variables have units".into()));
                }
                if !self.units.contains_key(u) {
                    return Err(at(format!("unit '{u}' is not in [units]")));
                }
            }
            if v.positive && v.ty != "Real" {
                return Err(at("`positive` is for Real variables".into()));
            }
            let initial = self.initial(v);
            let combo = (
                v.causality.as_str(),
                v.variability.as_str(),
                initial.as_deref(),
            );
            let legal = matches!(
                combo,
                ("parameter", "fixed" | "tunable", Some("exact"))
                    | (
                        "calculatedParameter",
                        "fixed" | "tunable",
                        Some("calculated" | "approx")
                    )
                    | ("input", "discrete" | "continuous", None)
                    | ("output", "constant", Some("exact"))
                    | ("output", "discrete" | "continuous", Some(_))
                    | ("local", "constant", Some("exact"))
                    | ("local", "continuous", Some("calculated"))
            );
            if !legal {
                return Err(at(format!(
                    "illegal causality/variability/initial {combo:?}"
                )));
            }
            if v.ty != "Real" && v.variability == "continuous" {
                return Err(at("only Real variables can be continuous".into()));
            }
            let needs_start =
                v.causality == "input" || matches!(initial.as_deref(), Some("exact" | "approx"));
            match (needs_start, &v.start) {
                (true, None) => return Err(at("a start value is required".into())),
                (false, Some(_)) => return Err(at("a start value is not allowed".into())),
                _ => {}
            }
            let start = self.start(v)?;
            let (lo, hi) = (self.bound(v, &v.min)?, self.bound(v, &v.max)?);
            if let (Some(lo), Some(hi)) = (lo, hi)
                && lo > hi
            {
                return Err(at("min > max".into()));
            }
            let sv = match &start {
                Some(Start::Real(x)) => Some(*x),
                Some(Start::Integer(i)) | Some(Start::Enum(i, _)) => Some(*i as f64),
                _ => None,
            };
            if let Some(s) = sv {
                if lo.is_some_and(|lo| s < lo) || hi.is_some_and(|hi| s > hi) {
                    return Err(at(format!("start {s} outside [min, max]")));
                }
                if v.positive && s <= 0.0 {
                    return Err(at("start must be > 0 (positive)".into()));
                }
            }
        }
        self.check_states()?;
        for (name, e) in &self.enums {
            let mut seen = BTreeSet::new();
            for it in &e.items {
                if !seen.insert(it.name.as_str()) {
                    return Err(format!("enumeration {name}: duplicate item {}", it.name));
                }
            }
        }
        if !(self.experiment.step > 0.0
            && self.experiment.step < self.experiment.stop - self.experiment.start)
        {
            return Err("DefaultExperiment: need 0 < step < stop - start".into());
        }
        Ok(())
    }

    /// The continuous states: `x.0 .. x.(n-1)` in table order, Reals, each with exactly one
    /// derivative `dx.k` that names it.
    fn check_states(&self) -> Result<(), String> {
        let states = self.states();
        for (k, v) in states.iter().enumerate() {
            if v.bind != format!("x.{k}") || v.ty != "Real" || v.derivative.is_some() {
                return Err(format!(
                    "variable '{}': state {k} must be a Real bound to x.{k}, in order",
                    v.name
                ));
            }
        }
        let ders: Vec<&Var> = self
            .var
            .iter()
            .filter(|v| v.bind.starts_with("dx."))
            .collect();
        if ders.len() != states.len() {
            return Err(format!(
                "{} states but {} derivatives",
                states.len(),
                ders.len()
            ));
        }
        for (k, d) in ders.iter().enumerate() {
            let names_state = d.derivative.as_deref() == Some(states[k].name.as_str());
            if d.bind != format!("dx.{k}") || d.ty != "Real" || !names_state {
                return Err(format!(
                    "variable '{}': derivative {k} must be a Real bound to dx.{k} with \
                     derivative = \"{}\", in order",
                    d.name, states[k].name
                ));
            }
        }
        if let Some(v) = self
            .var
            .iter()
            .find(|v| v.derivative.is_some() && !v.bind.starts_with("dx."))
        {
            return Err(format!("variable '{}': only dx.N has `derivative`", v.name));
        }
        Ok(())
    }

    /// The continuous states, in order.
    pub fn states(&self) -> Vec<&Var> {
        self.var
            .iter()
            .filter(|v| v.bind.starts_with("x."))
            .collect()
    }

    /// The 1-based index (in modelDescription order) of the variable named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.var.iter().position(|v| v.name == name).map(|i| i + 1)
    }

    /// The FMI type element: Enumerations are accessed through the Integer functions, so they
    /// share the Integer value-reference space.
    pub fn fmi_type<'a>(&self, v: &'a Var) -> &'a str {
        if v.ty == "Enumeration" {
            "Integer"
        } else {
            v.ty.as_str()
        }
    }

    /// `initial`, with FMI 2.0's default for the causality/variability when the table omits it.
    pub fn initial(&self, v: &Var) -> Option<String> {
        if let Some(i) = &v.initial {
            return Some(i.clone());
        }
        match (v.causality.as_str(), v.variability.as_str()) {
            ("parameter", _) => Some("exact".into()),
            ("calculatedParameter", _) => Some("calculated".into()),
            ("input", _) => None,
            (_, "constant") => Some("exact".into()),
            _ => Some("calculated".into()),
        }
    }

    pub fn start(&self, v: &Var) -> Result<Option<Start>, String> {
        let Some(s) = &v.start else { return Ok(None) };
        let bad = || {
            format!(
                "variable '{}': start {s} does not fit type {}",
                v.name, v.ty
            )
        };
        Ok(Some(match v.ty.as_str() {
            "Real" => Start::Real(
                s.as_float()
                    .or_else(|| s.as_integer().map(|i| i as f64))
                    .ok_or_else(bad)?,
            ),
            "Integer" => Start::Integer(s.as_integer().ok_or_else(bad)?),
            "Boolean" => Start::Boolean(s.as_bool().ok_or_else(bad)?),
            "String" => Start::Str(s.as_str().ok_or_else(bad)?.to_string()),
            "Enumeration" => {
                let name = s.as_str().ok_or_else(bad)?;
                let items = &self.enums[v.enum_name.as_ref().expect("checked")].items;
                let pos = items.iter().position(|i| i.name == name).ok_or_else(bad)?;
                Start::Enum(pos as i64 + 1, name.to_string())
            }
            _ => return Err(bad()),
        }))
    }

    fn bound(&self, v: &Var, b: &Option<toml::Value>) -> Result<Option<f64>, String> {
        let Some(b) = b else { return Ok(None) };
        if !matches!(v.ty.as_str(), "Real" | "Integer") {
            return Err(format!(
                "variable '{}': min/max only for Real and Integer",
                v.name
            ));
        }
        b.as_float()
            .or_else(|| b.as_integer().map(|i| i as f64))
            .map(Some)
            .ok_or_else(|| format!("variable '{}': min/max must be numbers", v.name))
    }

    pub fn min(&self, v: &Var) -> Option<f64> {
        self.bound(v, &v.min).ok().flatten()
    }

    pub fn max(&self, v: &Var) -> Option<f64> {
        self.bound(v, &v.max).ok().flatten()
    }
}

/// Shortest text that reads back to the same f64 (Rust's `Display` guarantees the round trip).
pub fn real_text(x: f64) -> String {
    format!("{x}")
}

/// `delayed` -> `Delayed`, `S0` -> `S0`: enumeration items as Rust variant names.
pub fn variant_name(item: &str) -> String {
    let mut c = item.chars();
    match c.next() {
        Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
        None => String::new(),
    }
}

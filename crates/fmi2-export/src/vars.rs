//! What the adapter knows of each variable: the rows of the model's variable table.

#![forbid(unsafe_code)]

/// The FMI type of the get/set functions a variable is accessed through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiType {
    Real,
    Integer,
    Boolean,
    String,
}

impl FmiType {
    pub fn name(self) -> &'static str {
        match self {
            FmiType::Real => "Real",
            FmiType::Integer => "Integer",
            FmiType::Boolean => "Boolean",
            FmiType::String => "String",
        }
    }
}

/// The variable's type with its declared range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Real {
        min: f64,
        max: f64,
        positive: bool,
    },
    Integer {
        min: i32,
        max: i32,
    },
    /// Accessed as Integer, values 1..=items.len().
    Enumeration {
        items: &'static [&'static str],
    },
    Boolean,
    String,
}

impl Kind {
    pub fn fmi_type(&self) -> FmiType {
        match self {
            Kind::Real { .. } => FmiType::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => FmiType::Integer,
            Kind::Boolean => FmiType::Boolean,
            Kind::String => FmiType::String,
        }
    }

    pub fn type_name(&self) -> &'static str {
        match self {
            Kind::Enumeration { .. } => "Enumeration",
            k => k.fmi_type().name(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// One row of the variable table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VarInfo {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
}

impl VarInfo {
    /// Why a Real value is refused, if it is.
    pub fn check_real(&self, v: f64) -> Result<(), String> {
        let Kind::Real { min, max, positive } = self.kind else {
            return Err(format!("'{}' is not a Real", self.name));
        };
        if !v.is_finite() {
            return Err(format!(
                "{} = {v} refused: the value must be finite",
                self.name
            ));
        }
        // The numbers are formatted only for a refusal: a master sets inputs every step.
        if positive && v <= 0.0 {
            return Err(format!(
                "{} = {} refused: the value must be > 0",
                self.name,
                num(v)
            ));
        }
        if v < min || v > max {
            return Err(format!(
                "{} = {} refused: outside its range [{}, {}]",
                self.name,
                num(v),
                num(min),
                num(max)
            ));
        }
        Ok(())
    }

    /// Why an Integer (or Enumeration) value is refused, if it is.
    pub fn check_integer(&self, v: i32) -> Result<(), String> {
        match self.kind {
            Kind::Integer { min, max } if v < min || v > max => Err(format!(
                "{} = {v} refused: outside its range [{min}, {max}]",
                self.name
            )),
            Kind::Enumeration { items } if v < 1 || v as usize > items.len() => {
                let list: Vec<String> = items
                    .iter()
                    .enumerate()
                    .map(|(i, n)| format!("{}={n}", i + 1))
                    .collect();
                Err(format!(
                    "{} = {v} refused: not an item of its enumeration ({})",
                    self.name,
                    list.join(", ")
                ))
            }
            Kind::Integer { .. } | Kind::Enumeration { .. } => Ok(()),
            _ => Err(format!("'{}' is not an Integer", self.name)),
        }
    }
}

/// What may be set while stepping, as the fixed-parameter error names it, e.g.
/// "tunable are b1, b2; inputs u".
pub fn settable_while_stepping(vars: &[VarInfo]) -> String {
    let names = |keep: fn(&VarInfo) -> bool| {
        let names: Vec<&str> = vars.iter().filter(|v| keep(v)).map(|v| v.name).collect();
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    };
    let tunable =
        names(|v| v.causality == Causality::Parameter && v.variability == Variability::Tunable);
    let inputs = names(|v| v.causality == Causality::Input);
    format!("tunable are {tunable}; inputs {inputs}")
}

/// A number as a message shows it: plain in the usual range, in exponent form beyond it
/// (Rust's plain form of 1e300 has 301 digits).
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

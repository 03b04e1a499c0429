//! Reading `NAME=VALUE`, `NAME=LO:HI` and `NAME=V1,V2,...` against the
//! FMU's variables, with the checks that make them safe to apply.

use fmi2_import::{Causality, Fmu, ScalarVariable, Value, Variability, VariableType};

/// Split `NAME=REST`.
pub fn split_assignment<'a>(
    s: &'a str,
    what: &str,
    form: &str,
) -> Result<(&'a str, &'a str), String> {
    match s.split_once('=') {
        Some((name, rest)) if !name.trim().is_empty() => Ok((name.trim(), rest.trim())),
        _ => Err(format!("{what} {s:?}: write it as {form}")),
    }
}

/// The variable, or the FMU's "no variable named ..." with suggestions.
pub fn variable<'f>(fmu: &'f Fmu, name: &str) -> Result<&'f ScalarVariable, String> {
    fmu.variable(name).map_err(|e| e.to_string())
}

/// The causality as modelDescription.xml spells it.
pub fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// "a Real", "an Integer", ...
pub fn type_with_article(t: VariableType) -> String {
    match t {
        VariableType::Integer | VariableType::Enumeration => format!("an {t}"),
        _ => format!("a {t}"),
    }
}

/// Why `v` cannot be set before a run, if it cannot.
pub fn not_settable_reason(v: &ScalarVariable) -> Option<&'static str> {
    Some(match v.causality {
        Causality::Parameter | Causality::Input => {
            if v.variability == Variability::Constant {
                "it is a constant"
            } else {
                return None;
            }
        }
        Causality::Output => "it is an output (computed by the FMU)",
        Causality::Local => "it is a local variable (computed by the FMU)",
        Causality::CalculatedParameter => {
            "it is a calculated parameter (computed by the FMU from other parameters)"
        }
        Causality::Independent => "it is the independent variable (time)",
    })
}

/// Parse `text` as a value for `v` (Real, Integer, Boolean, an
/// enumeration item by name or value, or a String).
pub fn parse_value(v: &ScalarVariable, text: &str) -> Result<Value, String> {
    let bad = |kind: &str| format!("{:?} is {kind}; cannot read {text:?} as one", v.name);
    match v.var_type {
        VariableType::Real => {
            let x: f64 = text.parse().map_err(|_| bad("a Real"))?;
            if x.is_finite() {
                Ok(Value::Real(x))
            } else {
                Err(format!(
                    "{:?}: the value must be finite, got {text}",
                    v.name
                ))
            }
        }
        VariableType::Integer => text
            .parse()
            .map(Value::Integer)
            .map_err(|_| bad("an Integer")),
        VariableType::Boolean => match text {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            _ => Err(format!(
                "{:?} is a Boolean; write true or false, not {text:?}",
                v.name
            )),
        },
        VariableType::Enumeration => {
            let item = match text.parse::<i32>() {
                Ok(n) => v.enum_items.iter().find(|i| i.value == n),
                Err(_) => v.enum_item(text),
            };
            match item {
                Some(item) => Ok(Value::String(item.name.clone())),
                None => {
                    let items: Vec<String> = v
                        .enum_items
                        .iter()
                        .map(|i| format!("{} ({})", i.name, i.value))
                        .collect();
                    Err(format!(
                        "{:?} has no item {text:?}; its items are: {}",
                        v.name,
                        items.join(", ")
                    ))
                }
            }
        }
        VariableType::String => Ok(Value::String(text.to_owned())),
    }
}

/// A `NAME=VALUE` assignment, checked: the variable exists, can be set and
/// takes the value.
pub fn parse_setting(fmu: &Fmu, s: &str, what: &str) -> Result<(String, Value), String> {
    let (name, text) = split_assignment(s, what, "NAME=VALUE")?;
    let v = variable(fmu, name).map_err(|e| format!("{what} {s:?}: {e}"))?;
    if let Some(why) = not_settable_reason(v) {
        return Err(format!(
            "{what} {s:?}: {name:?} cannot be set: {why}; only parameters and inputs can be set"
        ));
    }
    let value = parse_value(v, text).map_err(|e| format!("{what} {s:?}: {e}"))?;
    Ok((v.name.clone(), value))
}

/// A tuned parameter `NAME=LO:HI`, checked: a settable Real whose declared
/// `min`/`max` contain the bounds.
pub fn parse_tuned(fmu: &Fmu, s: &str) -> Result<(String, f64, f64), String> {
    let (name, range) = split_assignment(s, "--param", "NAME=LO:HI")?;
    let v = variable(fmu, name).map_err(|e| format!("--param {s:?}: {e}"))?;
    if let Some(why) = not_settable_reason(v) {
        return Err(format!(
            "--param {s:?}: cannot tune {name:?}: {why}; only parameters and inputs can be tuned"
        ));
    }
    if v.var_type != VariableType::Real {
        return Err(format!(
            "--param {s:?}: cannot tune {name:?}: it is {}, and only Real variables can be \
             tuned (give it a fixed value with --set instead)",
            type_with_article(v.var_type)
        ));
    }
    let (lo, hi) = range
        .split_once(':')
        .ok_or_else(|| format!("--param {s:?}: write the bounds as NAME=LO:HI"))?;
    let number = |t: &str| -> Result<f64, String> {
        let x: f64 = t
            .trim()
            .parse()
            .map_err(|_| format!("--param {s:?}: {t:?} is not a number"))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("--param {s:?}: the bounds must be finite"))
        }
    };
    let (lo, hi) = (number(lo)?, number(hi)?);
    if lo > hi {
        return Err(format!(
            "--param {s:?}: the lower bound {lo} is above the upper bound {hi}"
        ));
    }
    if let Some(min) = v.min
        && lo < min
    {
        return Err(format!(
            "--param {s:?}: the lower bound {lo} is below {name:?}'s declared min {min}"
        ));
    }
    if let Some(max) = v.max
        && hi > max
    {
        return Err(format!(
            "--param {s:?}: the upper bound {hi} is above {name:?}'s declared max {max}"
        ));
    }
    Ok((v.name.clone(), lo, hi))
}

/// `NAME=V1,V2,...` start values of a tuned parameter.
pub fn parse_start_list(s: &str) -> Result<(String, Vec<f64>), String> {
    let (name, list) = split_assignment(s, "--start", "NAME=V1,V2,...")?;
    let values = list
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("--start {s:?}: {t:?} is not a finite number"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    Ok((name.to_owned(), values))
}

/// The value as it is recorded (an enumeration by item name).
pub fn value_json(v: &Value) -> serde_json::Value {
    match v {
        Value::Real(x) => serde_json::json!(x),
        Value::Integer(x) => serde_json::json!(x),
        Value::Boolean(x) => serde_json::json!(x),
        Value::String(x) => serde_json::json!(x),
    }
}

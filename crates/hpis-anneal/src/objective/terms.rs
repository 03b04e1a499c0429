//! Objective terms and penalties: their syntax, and how the terms' values
//! make the objective value.
//!
//! A term is `KIND:SPEC[@WEIGHT]`:
//!
//! | term | value `J` |
//! |---|---|
//! | `final:NAME` | the output's value at the stop time |
//! | `rms:NAME` | RMS of the output over the communication points after the settle time |
//! | `target:NAME=V` | `(final value - V)^2` |
//! | `target:rms:NAME=V` | `(RMS - V)^2` |
//!
//! The weight `w` defaults to 1. Without a baseline `f = sum_k w_k J_k`.
//! With one, `f = sum_k w_k J_k / J_k(base) + penalty`, where the penalty is
//! `step:P` (`P` if any `J_k > J_k(base)`; the paper's `step:200`),
//! `graded:W` (`W * sum_k max(0, J_k / J_k(base) - 1)`) or `none`.

use std::fmt;

/// How a term reads the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Statistic {
    /// The value at the stop time.
    Final,
    /// RMS over the communication points after the settle time.
    Rms,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub statistic: Statistic,
    pub output: String,
    /// `Some(v)`: the term is the squared error `(statistic - v)^2`.
    pub target: Option<f64>,
    pub weight: f64,
}

impl Term {
    /// Parse `KIND:SPEC[@WEIGHT]`.
    pub fn parse(s: &str) -> Result<Term, String> {
        let syntax = "write an objective term as final:NAME, rms:NAME, target:NAME=VALUE or \
                      target:rms:NAME=VALUE, optionally followed by @WEIGHT";
        let (body, weight) = match s.rsplit_once('@') {
            Some((body, w)) => {
                let weight: f64 = w
                    .trim()
                    .parse()
                    .map_err(|_| format!("objective term {s:?}: weight {w:?} is not a number"))?;
                if !(weight.is_finite() && weight > 0.0) {
                    return Err(format!(
                        "objective term {s:?}: the weight must be a positive number, got {w}"
                    ));
                }
                (body, weight)
            }
            None => (s, 1.0),
        };
        let (kind, spec) = body
            .split_once(':')
            .ok_or_else(|| format!("objective term {s:?} has no kind: {syntax}"))?;
        let nonempty = |name: &str| {
            if name.is_empty() {
                Err(format!("objective term {s:?} names no output: {syntax}"))
            } else {
                Ok(name.to_owned())
            }
        };
        let term = match kind {
            "final" | "rms" => Term {
                statistic: if kind == "final" {
                    Statistic::Final
                } else {
                    Statistic::Rms
                },
                output: nonempty(spec)?,
                target: None,
                weight,
            },
            "target" => {
                let (statistic, rest) = match spec.strip_prefix("rms:") {
                    Some(rest) => (Statistic::Rms, rest),
                    None => (
                        Statistic::Final,
                        spec.strip_prefix("final:").unwrap_or(spec),
                    ),
                };
                let (name, value) = rest.rsplit_once('=').ok_or_else(|| {
                    format!("objective term {s:?}: a target term needs NAME=VALUE")
                })?;
                let target: f64 = value.trim().parse().map_err(|_| {
                    format!("objective term {s:?}: target value {value:?} is not a number")
                })?;
                if !target.is_finite() {
                    return Err(format!("objective term {s:?}: the target must be finite"));
                }
                Term {
                    statistic,
                    output: nonempty(name)?,
                    target: Some(target),
                    weight,
                }
            }
            other => {
                return Err(format!(
                    "objective term {s:?}: unknown kind {other:?}; {syntax}"
                ));
            }
        };
        Ok(term)
    }

    /// The term's value from the statistic of its output.
    pub fn value(&self, statistic: f64) -> f64 {
        match self.target {
            Some(t) => (statistic - t).powi(2),
            None => statistic,
        }
    }
}

impl fmt::Display for Term {
    /// The canonical form (what the journal and the result record).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let stat = match self.statistic {
            Statistic::Final => "",
            Statistic::Rms => "rms:",
        };
        match self.target {
            Some(t) => write!(f, "target:{stat}{}={t}", self.output)?,
            None if self.statistic == Statistic::Final => write!(f, "final:{}", self.output)?,
            None => write!(f, "rms:{}", self.output)?,
        }
        if self.weight != 1.0 {
            write!(f, "@{}", self.weight)?;
        }
        Ok(())
    }
}

/// The penalty of the baseline mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Penalty {
    None,
    /// Added once if any term is worse than the baseline's.
    Step(f64),
    /// `W * sum_k max(0, ratio_k - 1)`.
    Graded(f64),
}

impl Penalty {
    pub fn parse(s: &str) -> Result<Penalty, String> {
        let syntax =
            "write the penalty as step:AMOUNT (the paper: step:200), graded:WEIGHT or none";
        if s == "none" {
            return Ok(Penalty::None);
        }
        let (kind, amount) = s
            .split_once(':')
            .ok_or_else(|| format!("penalty {s:?}: {syntax}"))?;
        let amount: f64 = amount
            .parse()
            .map_err(|_| format!("penalty {s:?}: {amount:?} is not a number"))?;
        if !(amount.is_finite() && amount >= 0.0) {
            return Err(format!("penalty {s:?}: the amount must be finite and >= 0"));
        }
        match kind {
            "step" => Ok(Penalty::Step(amount)),
            "graded" => Ok(Penalty::Graded(amount)),
            _ => Err(format!("penalty {s:?}: unknown kind {kind:?}; {syntax}")),
        }
    }

    /// The penalty for these term values against the baseline's.
    pub fn amount(&self, values: &[f64], baseline: &[f64]) -> f64 {
        match *self {
            Penalty::None => 0.0,
            Penalty::Step(p) => {
                if values.iter().zip(baseline).any(|(j, b)| j > b) {
                    p
                } else {
                    0.0
                }
            }
            Penalty::Graded(w) => {
                w * values
                    .iter()
                    .zip(baseline)
                    .map(|(j, b)| (j / b - 1.0).max(0.0))
                    .sum::<f64>()
            }
        }
    }
}

impl fmt::Display for Penalty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Penalty::None => write!(f, "none"),
            Penalty::Step(p) => write!(f, "step:{p}"),
            Penalty::Graded(w) => write!(f, "graded:{w}"),
        }
    }
}

/// The objective value of these term values: the weighted sum, or with a
/// baseline the weighted sum of ratios plus the penalty.
pub fn combine(terms: &[Term], values: &[f64], baseline: Option<&[f64]>, penalty: Penalty) -> f64 {
    match baseline {
        None => terms.iter().zip(values).map(|(t, j)| t.weight * j).sum(),
        Some(base) => {
            let ratios: f64 = terms
                .iter()
                .zip(values.iter().zip(base))
                .map(|(t, (j, b))| t.weight * j / b)
                .sum();
            ratios + penalty.amount(values, base)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_terms() {
        for s in [
            "final:rms_x",
            "rms:x",
            "target:rms_x=0.03",
            "target:rms:x=0.03@10",
            "final:a.b[1]@0.5",
        ] {
            assert_eq!(Term::parse(s).unwrap().to_string(), s);
        }
        let t = Term::parse("target:final:x=-1e-3").unwrap();
        assert_eq!((t.statistic, t.target), (Statistic::Final, Some(-1e-3)));
        assert!(Term::parse("rms_x").unwrap_err().contains("has no kind"));
        assert!(Term::parse("max:x").unwrap_err().contains("unknown kind"));
        assert!(Term::parse("rms:x@-1").unwrap_err().contains("positive"));
        assert!(Term::parse("target:x").unwrap_err().contains("NAME=VALUE"));
        assert!(Term::parse("rms:").unwrap_err().contains("names no output"));
    }

    #[test]
    fn combines_with_and_without_baseline() {
        let terms = [
            Term::parse("rms:a").unwrap(),
            Term::parse("rms:b@2").unwrap(),
        ];
        assert_eq!(combine(&terms, &[1.0, 3.0], None, Penalty::None), 7.0);
        let base = [2.0, 2.0];
        let step = Penalty::parse("step:200").unwrap();
        assert_eq!(combine(&terms, &[1.0, 1.0], Some(&base), step), 1.5);
        assert_eq!(combine(&terms, &[1.0, 3.0], Some(&base), step), 203.5);
        let graded = Penalty::parse("graded:10").unwrap();
        assert_eq!(combine(&terms, &[1.0, 3.0], Some(&base), graded), 3.5 + 5.0);
        assert!(Penalty::parse("cliff:3").is_err());
        assert_eq!(Penalty::parse("none").unwrap(), Penalty::None);
    }
}

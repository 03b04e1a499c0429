//! Faults and bad input, each with its exact behaviour.
//!
//! - Every parameter (generated from the variable table) with invalid values: those the table
//!   forbids (not finite, <= 0 where it must be > 0, outside [min, max], not an enumeration
//!   item, not 0/1) are refused by fmi2Set* with fmi2Error and a line naming the variable, the
//!   value and the reason; extreme values the table allows (1e-300 ... f64::MAX) have the
//!   outcome recorded in `GOLDEN` (accepted and simulated, or refused with a reason at
//!   fmi2ExitInitializationMode or fmi2DoStep); those that hung the stability check before
//!   BUG-1 was fixed also answer within a deadline
//!   (`regression_extreme_parameters_hang_the_stability_check`).
//! - Inputs NaN or infinite; inputs large enough to drive a strut into its stops (counted in
//!   `stop_engagements`, logged under logEvents) and, with `k_stop = 0`, into the gas law's
//!   singularity (fmi2Error naming the strut and the gas volume ratio; a state taken before
//!   still restores).
//! - A NULL logger, an allocateMemory that returns NULL or misaligned memory, a NULL (or
//!   meaningless) resource location, steps of 1e-12 s and 1e3 s, and the other absurd steps.
//!
//! `HPIS_ROBUST_GOLDEN=print` prints the outcome table instead of checking it.

mod common;

use common::{Fmu, HPIS, Status, rms, status};
use fmi2_export::{Causality, FmiType, Kind, Model, VarInfo};
use fmi2_test_master::sys::{fmi2CallbackFunctions, fmi2FMUstate, fmi2LastSuccessfulTime};
use fmi2_test_master::{Sink, alloc};
use hpis::fmi::*;
use std::ffi::{CString, c_void};
use std::time::Duration;

fn vars() -> &'static [VarInfo] {
    <Hpis as Model>::variables()
}

fn outputs() -> Vec<u32> {
    vars()
        .iter()
        .filter(|v| v.causality == Causality::Output && v.kind.fmi_type() == FmiType::Real)
        .map(|v| v.vr)
        .collect()
}

/// The message of the last error line, without its function prefix, numbers replaced by `#`
/// (so that the table does not depend on the last digits of a residual).
fn canon(log: &[String]) -> String {
    let Some(line) = log.iter().rev().find(|l| l.starts_with("[3] ")) else {
        return "(no error line)".into();
    };
    let msg = line.splitn(3, ": ").nth(2).unwrap_or(line);
    let mut out = String::new();
    let mut in_num = false;
    for ch in msg.chars() {
        let numeric = ch.is_ascii_digit() || (in_num && matches!(ch, '.' | 'e' | 'E' | '+' | '-'));
        if numeric {
            if !in_num {
                out.push('#');
            }
            in_num = true;
        } else {
            in_num = false;
            out.push(ch);
        }
    }
    let out = out.replace("-#", "#");
    out.chars()
        .take(90)
        .collect::<String>()
        .trim_end()
        .to_string()
}

#[derive(Clone, Copy, Debug)]
enum V {
    R(f64),
    I(i32),
}

impl std::fmt::Display for V {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            V::R(x) => write!(f, "{x:e}"),
            V::I(x) => write!(f, "{x}"),
        }
    }
}

/// Whether the table admits `x` for `v`.
fn table_ok(v: &VarInfo, x: V) -> bool {
    match (v.kind, x) {
        (Kind::Real { min, max, positive }, V::R(x)) => {
            x.is_finite() && (!positive || x > 0.0) && x >= min && x <= max
        }
        (Kind::Integer { min, max }, V::I(x)) => x >= min && x <= max,
        (Kind::Enumeration { items }, V::I(x)) => x >= 1 && x as usize <= items.len(),
        (Kind::Boolean, V::I(x)) => x == 0 || x == 1,
        _ => false,
    }
}

/// The values tried for each parameter: everything the table forbids at its edges, and
/// extremes it allows.
fn values(v: &VarInfo) -> Vec<V> {
    match v.kind {
        Kind::Real { min, max, positive } => {
            let mut x = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0];
            if positive {
                x.push(-f64::MIN_POSITIVE);
            }
            if min.is_finite() {
                x.extend([min - 1.0, next_down(min)]);
            }
            if max.is_finite() {
                x.extend([max + 1.0, next_up(max)]);
            }
            x.extend([5e-324, 1e-300, 1e-10, 1e10, 1e300, f64::MAX, -1e300]);
            x.into_iter().map(V::R).collect()
        }
        Kind::Integer { min, max } => {
            let mut x = vec![0, -1, i32::MIN, i32::MAX];
            if min > i32::MIN {
                x.push(min - 1);
            }
            if max < i32::MAX {
                x.push(max + 1);
            }
            x.sort();
            x.dedup();
            x.into_iter().map(V::I).collect()
        }
        Kind::Enumeration { items } => [0, -1, items.len() as i32 + 1, i32::MAX, i32::MIN]
            .into_iter()
            .map(V::I)
            .collect(),
        Kind::Boolean => [2, -1, i32::MAX].into_iter().map(V::I).collect(),
        Kind::String => vec![],
    }
}

fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        return f64::from_bits(1);
    }
    f64::from_bits(if x > 0.0 {
        x.to_bits() + 1
    } else {
        x.to_bits() - 1
    })
}

fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// Table-valid extreme values that made fmi2ExitInitializationMode spin forever (BUG-1, fixed):
/// the regression test runs them all under a deadline.
const HANGS: &[(&str, f64)] = &[
    ("c1", 1e300),
    ("c1", f64::MAX),
    ("c2", 1e300),
    ("c2", f64::MAX),
    ("J", 1e-300),
    ("J", 1e-10),
    ("J", f64::MAX),
    ("m1", 1e-300),
    ("m1", 1e-10),
    ("m2", 1e-300),
    ("m2", 1e-10),
    ("kt1", 1e300),
    ("kt1", f64::MAX),
    ("kt2", 1e300),
    ("kt2", f64::MAX),
    ("ct1", 1e300),
    ("ct1", f64::MAX),
    ("ct2", 1e300),
    ("ct2", f64::MAX),
    ("k_stop", 1e300),
    ("k_stop", f64::MAX),
    ("c_stop", 1e10),
    ("c_stop", 1e300),
    ("c_stop", f64::MAX),
];

/// Sets `v = x` on a fresh instance, then initializes and steps 0.5 s. The outcome, as text.
fn outcome(v: &'static VarInfo, x: V) -> String {
    let f = HPIS.instance("fault");
    let s = match x {
        V::R(x) => f.set_real(&[v.vr], &[x]),
        V::I(x) if v.kind.fmi_type() == FmiType::Boolean => f.set_boolean(&[v.vr], &[x]),
        V::I(x) => f.set_integer(&[v.vr], &[x]),
    };
    if s != Status::Ok {
        return format!("set {s:?}: {}", canon(&f.take_log()));
    }
    assert_eq!(f.setup(0.0, None), Status::Ok);
    assert_eq!(f.enter(), Status::Ok);
    let s = f.exit();
    if s != Status::Ok {
        return format!("exit {s:?}: {}", canon(&f.take_log()));
    }
    let s = f.step(0.0, 0.5);
    if s != Status::Ok {
        return format!("step {s:?}: {}", canon(&f.take_log()));
    }
    match f.get_real(&outputs()) {
        Ok(y) if y.iter().all(|y| y.is_finite()) => "simulates".into(),
        Ok(y) => format!("NON-FINITE OUTPUT {y:?}"),
        Err(s) => format!("outputs {s:?}: {}", canon(&f.take_log())),
    }
}

/// `outcome` under a watchdog.
fn outcome_within(v: &'static VarInfo, x: V, limit: Duration) -> String {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(outcome(v, x));
    });
    rx.recv_timeout(limit)
        .unwrap_or_else(|_| format!("HANG (no answer within {} s)", limit.as_secs()))
}

fn parameter_cases() -> Vec<(&'static VarInfo, V)> {
    vars()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .flat_map(|v| values(v).into_iter().map(move |x| (v, x)))
        .collect()
}

/// Outcomes of the table-valid extremes: `name = value => outcome`.
/// Generated with `HPIS_ROBUST_GOLDEN=print` and reviewed; ROBUSTNESS.md summarises it.
const GOLDEN: &str = "\
b1 = 0e0 => simulates
b1 = 5e-324 => simulates
b1 = 1e-300 => simulates
b1 = 1e-10 => simulates
b1 = 1e10 => simulates
b1 = 1e300 => simulates
b1 = 1.7976931348623157e308 => simulates
b2 = 0e0 => simulates
b2 = 5e-324 => simulates
b2 = 1e-300 => simulates
b2 = 1e-10 => simulates
b2 = 1e10 => simulates
b2 = 1e300 => simulates
b2 = 1.7976931348623157e308 => simulates
c1 = 0e0 => simulates
c1 = 5e-324 => simulates
c1 = 1e-300 => simulates
c1 = 1e-10 => simulates
c1 = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
c1 = 1e300 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
c1 = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
c2 = 0e0 => simulates
c2 = 5e-324 => simulates
c2 = 1e-300 => simulates
c2 = 1e-10 => simulates
c2 = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
c2 = 1e300 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
c2 = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
m3 = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
m3 = 1e-300 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
m3 = 1e-10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
m3 = 1e10 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
m3 = 1e300 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
m3 = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of inf N compresses its gas spring to
J = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
J = 1e-300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
J = 1e-10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
J = 1e10 => simulates
J = 1e300 => simulates
J = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
a = 5e-324 => exit Error: m# = #: the front strut's static load of # N compresses it to x = # m, beyond the jounce s
a = 1e-300 => exit Error: m# = #: the front strut's static load of # N compresses it to x = # m, beyond the jounce s
a = 1e-10 => exit Error: m# = #: the front strut's static load of # N compresses it to x = # m, beyond the jounce s
a = 1e10 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
a = 1e300 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
a = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
b = 5e-324 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
b = 1e-300 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
b = 1e-10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
b = 1e10 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
b = 1e300 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
b = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of inf N compresses its gas spring to
m1 = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
m1 = 1e-300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
m1 = 1e-10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
m1 = 1e10 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
m1 = 1e300 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
m1 = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
m2 = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
m2 = 1e-300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
m2 = 1e-10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
m2 = 1e10 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
m2 = 1e300 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
m2 = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
kt1 = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
kt1 = 1e-300 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
kt1 = 1e-10 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
kt1 = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
kt1 = 1e300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
kt1 = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
kt2 = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
kt2 = 1e-300 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
kt2 = 1e-10 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
kt2 = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
kt2 = 1e300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
kt2 = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
ct1 = 0e0 => simulates
ct1 = 5e-324 => simulates
ct1 = 1e-300 => simulates
ct1 = 1e-10 => simulates
ct1 = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
ct1 = 1e300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
ct1 = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
ct2 = 0e0 => simulates
ct2 = 5e-324 => simulates
ct2 = 1e-300 => simulates
ct2 = 1e-10 => simulates
ct2 = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
ct2 = 1e300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
ct2 = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
g = 0e0 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
g = 5e-324 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
g = 1e-300 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
g = 1e-10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
g = 1e10 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
g = 1e300 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
g = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of inf N compresses its gas spring to
A1 = 5e-324 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
A1 = 1e-300 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
A1 = 1e-10 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
A1 = 1e10 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
A1 = 1e300 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
A1 = 1.7976931348623157e308 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = -inf is already bel
A2 = 5e-324 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = -inf is already bel
A2 = 1e-300 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
A2 = 1e-10 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
A2 = 1e10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
A2 = 1e300 => exit Error: no static equilibrium: Newton's method did not converge (residual # N)
A2 = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
H0 = 5e-324 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = -inf is already bel
H0 = 1e-300 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
H0 = 1e-10 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
H0 = 1e10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
H0 = 1e300 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
H0 = 1.7976931348623157e308 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
P0 = 5e-324 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
P0 = 1e-300 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
P0 = 1e-10 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
P0 = 1e10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
P0 = 1e300 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
P0 = 1.7976931348623157e308 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
Cp = 0e0 => simulates
Cp = 5e-324 => simulates
Cp = 1e-300 => simulates
Cp = 1e-10 => simulates
Cp = 1e10 => step Error: at t = # s the front strut is compressed to x = # m: gas volume ratio # - kappa*x/H# = # i
Cp = 1e300 => step Error: at t = # s the state became NaN or infinite (the step diverged)
Cp = 1.7976931348623157e308 => step Error: at t = # s the state became NaN or infinite (the step diverged)
c0 = 5e-324 => simulates
c0 = 1e-300 => simulates
c0 = 1e-10 => simulates
rho = 5e-324 => simulates
rho = 1e-300 => simulates
rho = 1e-10 => simulates
rho = 1e10 => simulates
rho = 1e300 => simulates
rho = 1.7976931348623157e308 => simulates
nu = 5e-324 => simulates
nu = 1e-300 => simulates
nu = 1e-10 => simulates
nu = 1e10 => simulates
nu = 1e300 => simulates
nu = 1.7976931348623157e308 => simulates
orifice_D = 5e-324 => simulates
orifice_D = 1e-300 => simulates
orifice_D = 1e-10 => simulates
orifice_D = 1e10 => simulates
orifice_D = 1e300 => simulates
orifice_D = 1.7976931348623157e308 => simulates
orifice_L = 5e-324 => simulates
orifice_L = 1e-300 => simulates
orifice_L = 1e-10 => simulates
orifice_L = 1e10 => simulates
orifice_L = 1e300 => simulates
orifice_L = 1.7976931348623157e308 => simulates
x_jounce = 0e0 => simulates
x_jounce = -1e0 => exit Error: x_rebound = #: the rebound stop must lie below the jounce stop x_jounce = #
x_jounce = 5e-324 => simulates
x_jounce = 1e-300 => simulates
x_jounce = 1e-10 => simulates
x_jounce = 1e10 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
x_jounce = 1e300 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = # is already below
x_jounce = 1.7976931348623157e308 => exit Error: x_jounce = #: at the jounce stop the gas volume ratio # - kappa*x/H# = -inf is already bel
x_jounce = -1e300 => exit Error: x_rebound = #: the rebound stop must lie below the jounce stop x_jounce = #
x_rebound = 0e0 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
x_rebound = -1e0 => simulates
x_rebound = 5e-324 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
x_rebound = 1e-300 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
x_rebound = 1e-10 => exit Error: x_rebound = #: the front strut's static position x = # m lies on the rebound stop (the gas
x_rebound = 1e10 => exit Error: x_rebound = #: the rebound stop must lie below the jounce stop x_jounce = #
x_rebound = 1e300 => exit Error: x_rebound = #: the rebound stop must lie below the jounce stop x_jounce = #
x_rebound = 1.7976931348623157e308 => exit Error: x_rebound = #: the rebound stop must lie below the jounce stop x_jounce = #
x_rebound = -1e300 => simulates
k_stop = 0e0 => simulates
k_stop = 5e-324 => simulates
k_stop = 1e-300 => simulates
k_stop = 1e-10 => simulates
k_stop = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
k_stop = 1e300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
k_stop = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
c_stop = 0e0 => simulates
c_stop = 5e-324 => simulates
c_stop = 1e-300 => simulates
c_stop = 1e-10 => simulates
c_stop = 1e10 => exit Error: dt = #: too large for the integrator with these parameters: with the stops engaged (the st
c_stop = 1e300 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
c_stop = 1.7976931348623157e308 => exit Error: parameters: the linearised car is not finite with these values (a mass near #, or a stiffn
Gd_n0 = 0e0 => simulates
Gd_n0 = 5e-324 => simulates
Gd_n0 = 1e-300 => simulates
Gd_n0 = 1e-10 => simulates
Gd_n0 = 1e10 => simulates
Gd_n0 = 1e300 => simulates
Gd_n0 = 1.7976931348623157e308 => simulates
speed = 0e0 => simulates
speed = 5e-324 => simulates
speed = 1e-300 => simulates
speed = 1e-10 => simulates
seed = 0 => simulates
seed = 2147483647 => simulates
n00 = 5e-324 => exit Error: no static equilibrium: the front strut's static load of # N compresses its gas spring to i
n00 = 1e-300 => exit Error: no static equilibrium: the tangent stiffness is singular (a wheel off the ground?)
n00 = 1e-10 => simulates
n00 = 1e10 => simulates
n00 = 1e300 => simulates
n00 = 1.7976931348623157e308 => simulates
dt = 5e-324 => step Error: communicationStepSize = # s needs inf internal steps of dt = # s (at most # per call): spl
dt = 1e-300 => step Error: communicationStepSize = # s needs # internal steps of dt = # s (at most # per call): split
dt = 1e-10 => step Error: communicationStepSize = # s needs # internal steps of dt = # s (at most # per call): split
t_settle = 0e0 => simulates
t_settle = 5e-324 => simulates
t_settle = 1e-300 => simulates
t_settle = 1e-10 => simulates
t_settle = 1e10 => simulates
t_settle = 1e300 => simulates
t_settle = 1.7976931348623157e308 => simulates
";

#[test]
fn every_parameter_value_has_its_documented_outcome() {
    let print = std::env::var("HPIS_ROBUST_GOLDEN").is_ok_and(|v| v == "print");
    let golden: std::collections::HashMap<&str, &str> = GOLDEN
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .filter_map(|l| l.split_once(" => "))
        .collect();
    let mut failures = Vec::new();
    let (mut refused, mut valid) = (0, 0);
    for (v, x) in parameter_cases() {
        let key = format!("{} = {x}", v.name);
        if !table_ok(v, x) {
            // Refused at once, naming the variable, the value and the reason.
            refused += 1;
            let f = HPIS.instance("refuse");
            let s = match x {
                V::R(x) => f.set_real(&[v.vr], &[x]),
                V::I(x) if v.kind.fmi_type() == FmiType::Boolean => f.set_boolean(&[v.vr], &[x]),
                V::I(x) => f.set_integer(&[v.vr], &[x]),
            };
            let l = f.last_log();
            let why = match x {
                V::R(x) if !x.is_finite() => "finite",
                V::R(x) if x <= 0.0 && matches!(v.kind, Kind::Real { positive: true, .. }) => "> 0",
                _ if matches!(v.kind, Kind::Enumeration { .. }) => "enumeration",
                _ if v.kind == Kind::Boolean => "0 or 1",
                _ => "range",
            };
            if !(s == Status::Error
                && l.starts_with("[3] ")
                && l.contains("fmi2Set")
                && l.contains(v.name)
                && l.contains("refused")
                && l.contains(why))
            {
                failures.push(format!(
                    "{key}: {s:?} {l} (wanted a refusal saying '{why}')"
                ));
            }
            // And the refusal changed nothing: the instance recovers with its defaults.
            assert_eq!(status(unsafe { fmi2Reset(f.c()) }), Status::Ok);
            continue;
        }
        valid += 1;
        let got = outcome_within(v, x, Duration::from_secs(20));
        if print {
            println!("{key} => {got}");
            continue;
        }
        match golden.get(key.as_str()) {
            Some(want) if *want == got => {}
            Some(want) => failures.push(format!("{key}: got `{got}`, documented `{want}`")),
            None => failures.push(format!("{key}: `{got}` is not in the documented table")),
        }
    }
    println!(
        "robust_faults: {refused} table-invalid parameter values refused, {valid} table-valid \
         extremes checked against the table ({} of them hung before BUG-1's fix)",
        HANGS.len()
    );
    assert!(
        failures.is_empty(),
        "{} cases differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// BUG-1 (fixed): table-valid extreme values made the integrator's stability check (the
/// eigenvalues of the linearised step matrix) see NaN/inf, and nalgebra's eigenvalue iteration
/// never ended: fmi2ExitInitializationMode did not return. The same check runs in fmi2SetReal
/// of a tunable (c1, c2) while stepping.
#[test]
fn regression_extreme_parameters_hang_the_stability_check() {
    // All at once: each case on its own thread, one deadline.
    let mut pending = Vec::new();
    for (name, x) in HANGS {
        let v = vars().iter().find(|v| v.name == *name).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(outcome(v, V::R(*x)));
        });
        pending.push((format!("{name} = {x:e}"), rx));
    }
    // While stepping: a tunable.
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let f = HPIS.instance("tunable");
        f.init();
        let _ = tx.send(format!("{:?}", f.set_real(&[vr::C1], &[1e300])));
    });
    pending.push(("c1 = 1e300 set while stepping".into(), rx));
    let deadline = std::time::Instant::now() + Duration::from_secs(5);
    let hangs: Vec<String> = pending
        .into_iter()
        .filter(|(_, rx)| {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            rx.recv_timeout(left).is_err()
        })
        .map(|(what, _)| what)
        .collect();
    assert!(hangs.is_empty(), "no answer within 5 s: {hangs:?}");
}

// ------------------------------------------------------------------ inputs

fn set_input_derivatives(f: &Fmu, vrs: &[u32], d: &[f64]) -> Status {
    let order = vec![1; vrs.len()];
    status(unsafe {
        fmi2SetRealInputDerivatives(f.c(), vrs.as_ptr(), vrs.len(), order.as_ptr(), d.as_ptr())
    })
}

#[test]
fn non_finite_inputs_and_input_derivatives_are_refused_in_every_state() {
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for r in [vr::ZR_FRONT, vr::ZR_REAR] {
            for state in ["Instantiated", "InitializationMode", "StepComplete"] {
                let f = HPIS.instance("input");
                assert_eq!(f.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
                if state != "Instantiated" {
                    f.setup(0.0, None);
                    f.enter();
                }
                if state == "StepComplete" {
                    assert_eq!(f.exit(), Status::Ok);
                }
                assert_eq!(f.set_real(&[r], &[x]), Status::Error, "{state}: {r} = {x}");
                let l = f.last_log();
                assert!(l.contains("fmi2SetReal") && l.contains("finite"), "{l}");
                let g = HPIS.instance("derivative");
                assert_eq!(g.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
                if state != "Instantiated" {
                    g.setup(0.0, None);
                    g.enter();
                }
                if state == "StepComplete" {
                    assert_eq!(g.exit(), Status::Ok);
                }
                assert_eq!(set_input_derivatives(&g, &[r], &[x]), Status::Error);
                let l = g.last_log();
                assert!(
                    l.contains("fmi2SetRealInputDerivatives") && l.contains("finite"),
                    "{l}"
                );
            }
        }
    }
}

fn enable_events(f: &Fmu) {
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(
        status(unsafe { fmi2SetDebugLogging(f.c(), 1, 1, cats.as_ptr()) }),
        Status::Ok
    );
}

fn stop_engagements(f: &Fmu) -> i32 {
    f.get_integer(&[vr::STOP_ENGAGEMENTS]).unwrap()[0]
}

/// An external road step under the front wheel: 0.15 m drives the front strut past its jounce
/// stop (x_jounce = 0.12 m); the engagement is counted in `stop_engagements` and logged under
/// logEvents, and the outputs stay finite.
#[test]
fn a_big_road_step_drives_the_strut_into_its_stop_counted_and_logged() {
    let f = HPIS.instance("bump");
    enable_events(&f);
    assert_eq!(f.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
    f.init();
    assert_eq!(f.run(0.0, 0.5, 0.01), Status::Ok);
    assert_eq!(stop_engagements(&f), 0);
    f.take_log();
    assert_eq!(f.set_real(&[vr::ZR_FRONT], &[0.15]), Status::Ok);
    assert_eq!(f.run(0.5, 2.0, 0.01), Status::Ok, "{:?}", f.take_log());
    let n = stop_engagements(&f);
    assert!(n >= 1, "stop_engagements = {n}");
    let log = f.take_log();
    assert!(
        log.iter()
            .any(|l| l.contains("logEvents") && l.contains("front strut reached its jounce stop")),
        "{log:?}"
    );
    let y = f.get_real(&outputs()).unwrap();
    assert!(y.iter().all(|y| y.is_finite()), "{y:?}");
    // And a pothole: the rebound stop.
    let g = HPIS.instance("pothole");
    enable_events(&g);
    assert_eq!(g.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
    g.init();
    g.run(0.0, 0.5, 0.01);
    g.take_log();
    assert_eq!(g.set_real(&[vr::ZR_REAR], &[-0.3]), Status::Ok);
    assert_eq!(g.run(0.5, 2.0, 0.01), Status::Ok, "{:?}", g.take_log());
    assert!(stop_engagements(&g) >= 1);
    assert!(
        g.take_log()
            .iter()
            .any(|l| l.contains("rear strut reached its rebound stop"))
    );
}

/// Without stops (k_stop = 0), a 1 m road step compresses the front strut until the gas volume
/// ratio falls below gas_volume_min: fmi2DoStep returns fmi2Error naming the strut and the gas
/// volume ratio; a state taken before restores and the run continues.
#[test]
fn the_gas_singularity_is_an_error_naming_the_strut_and_a_state_taken_before_restores() {
    let f = HPIS.instance("singular");
    assert_eq!(f.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
    assert_eq!(f.set_real(&[vr::K_STOP], &[0.0]), Status::Ok);
    f.init();
    assert_eq!(f.run(0.0, 0.5, 0.01), Status::Ok);
    let before = f.get_state();
    let reference = f.get_real(&outputs()).unwrap();
    assert_eq!(f.set_real(&[vr::ZR_FRONT], &[1.0]), Status::Ok);
    let mut t = 0.5;
    let status = loop {
        let s = f.step(t, 0.01);
        if s != Status::Ok || t > 3.0 {
            break s;
        }
        t += 0.01;
    };
    assert_eq!(
        status,
        Status::Error,
        "the strut never reached the singularity"
    );
    let l = f.last_log();
    assert!(
        l.contains("fmi2DoStep") && l.contains("front strut") && l.contains("gas volume ratio"),
        "{l}"
    );
    // In Error: outputs are still readable (the last successful internal step), stepping is not.
    let y = f
        .get_real(&outputs())
        .expect("outputs readable after the error");
    assert!(y.iter().all(|y| y.is_finite()));
    assert_eq!(f.step(t, 0.01), Status::Error);
    // The state taken before restores, with its inputs: the run goes on.
    assert_eq!(
        common::status(unsafe { fmi2SetFMUstate(f.c(), before) }),
        Status::Ok,
        "{:?}",
        f.take_log()
    );
    assert_eq!(f.get_real(&outputs()).unwrap(), reference);
    assert_eq!(f.run(0.5, 1.5, 0.01), Status::Ok, "{:?}", f.take_log());
    let mut last = 0.0;
    assert_eq!(
        common::status(unsafe { fmi2GetRealStatus(f.c(), fmi2LastSuccessfulTime, &mut last) }),
        Status::Ok
    );
    assert!((last - 1.5).abs() < 1e-9, "{last}");
}

/// With the stops in place the same road step is survivable.
#[test]
fn with_its_stops_the_strut_survives_the_same_road_step() {
    let f = HPIS.instance("stops");
    assert_eq!(f.set_integer(&[vr::ROAD_SOURCE], &[2]), Status::Ok);
    f.init();
    f.run(0.0, 0.5, 0.01);
    assert_eq!(f.set_real(&[vr::ZR_FRONT], &[1.0]), Status::Ok);
    assert_eq!(f.run(0.5, 3.0, 0.01), Status::Ok, "{:?}", f.take_log());
    assert!(stop_engagements(&f) >= 1);
}

// ------------------------------------------------------------------ the master's callbacks

fn instantiate_with(cb: &fmi2CallbackFunctions, resource: Option<&CString>) -> *mut c_void {
    let guid = CString::new(GUID).unwrap();
    HPIS.instantiate_raw(
        Some(c"cb"),
        Some(&guid),
        resource.map(CString::as_c_str),
        Some(cb),
        false,
        true,
    )
}

#[test]
fn allocate_memory_returning_null_or_misaligned_memory_is_refused_cleanly() {
    let sink = Sink::new();
    let cb = fmi2CallbackFunctions {
        allocateMemory: Some(alloc::null),
        ..sink.callbacks()
    };
    assert!(instantiate_with(&cb, None).is_null());
    let l = sink.log().join("\n");
    assert!(
        l.contains("fmi2Instantiate") && l.contains("allocateMemory") && l.contains("NULL"),
        "{l}"
    );

    let sink = Sink::new();
    let cb = fmi2CallbackFunctions {
        allocateMemory: Some(alloc::misaligned),
        freeMemory: Some(alloc::free_misaligned),
        ..sink.callbacks()
    };
    assert!(instantiate_with(&cb, None).is_null());
    let l = sink.log().join("\n");
    assert!(l.contains("not aligned"), "{l}");
    assert_eq!(
        alloc::misaligned_frees(),
        1,
        "the misaligned block was not given back"
    );

    for (what, cb) in [
        (
            "allocateMemory",
            fmi2CallbackFunctions {
                allocateMemory: None,
                ..sink.callbacks()
            },
        ),
        (
            "freeMemory",
            fmi2CallbackFunctions {
                freeMemory: None,
                ..sink.callbacks()
            },
        ),
    ] {
        sink.clear();
        assert!(instantiate_with(&cb, None).is_null(), "{what} NULL");
        let l = sink.log().join("\n");
        assert!(
            l.contains("allocateMemory and freeMemory are required"),
            "{what}: {l}"
        );
    }
}

/// No logger: everything works, errors are refused silently, and the instance recovers.
#[test]
fn a_null_logger_changes_nothing_but_the_silence() {
    let sink = Sink::new();
    let cb = fmi2CallbackFunctions {
        logger: None,
        componentEnvironment: std::ptr::null_mut(),
        ..sink.callbacks()
    };
    let c = instantiate_with(&cb, None);
    assert!(!c.is_null());
    let cats = [c"logCalls".as_ptr(), c"logEvents".as_ptr()];
    assert_eq!(
        status(unsafe { fmi2SetDebugLogging(c, 1, 2, cats.as_ptr()) }),
        Status::Ok
    );
    assert_eq!(
        status(unsafe { fmi2DoStep(c, 0.0, 0.1, 1) }),
        Status::Error,
        "illegal in Instantiated"
    );
    assert_eq!(status(unsafe { fmi2Reset(c) }), Status::Ok);
    let m3 = [vr::M3];
    assert_eq!(
        status(unsafe { fmi2SetReal(c, m3.as_ptr(), 1, [-1.0].as_ptr()) }),
        Status::Error
    );
    assert_eq!(status(unsafe { fmi2Reset(c) }), Status::Ok);
    assert_eq!(
        status(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }),
        Status::Ok
    );
    assert_eq!(
        status(unsafe { fmi2EnterInitializationMode(c) }),
        Status::Ok
    );
    assert_eq!(status(unsafe { fmi2ExitInitializationMode(c) }), Status::Ok);
    let mut t = 0.0;
    for _ in 0..30 {
        assert_eq!(status(unsafe { fmi2DoStep(c, t, 0.1, 1) }), Status::Ok);
        t += 0.1;
    }
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(status(unsafe { fmi2GetFMUstate(c, &mut s) }), Status::Ok);
    assert_eq!(
        status(unsafe { fmi2DoStep(c, 99.0, 0.1, 1) }),
        Status::Error
    );
    assert_eq!(status(unsafe { fmi2SetFMUstate(c, s) }), Status::Ok);
    assert_eq!(status(unsafe { fmi2DoStep(c, t, 0.1, 1) }), Status::Ok);
    let out = outputs();
    let mut y = vec![f64::NAN; out.len()];
    assert_eq!(
        status(unsafe { fmi2GetReal(c, out.as_ptr(), out.len(), y.as_mut_ptr()) }),
        Status::Ok
    );
    assert!(y.iter().all(|y| y.is_finite()));
    unsafe { fmi2FreeInstance(c) };
    assert!(sink.is_empty());
}

/// libcosim passes a NULL resource location, fmpy a file:// URI; the FMU needs no resources.
#[test]
fn a_null_or_meaningless_resource_location_is_fine() {
    let sink = Sink::new();
    let cb = sink.callbacks();
    for r in [
        None,
        Some(CString::new("").unwrap()),
        Some(CString::new("file:///does/not/exist").unwrap()),
        Some(CString::new("not a URI at all %s %n").unwrap()),
    ] {
        let c = instantiate_with(&cb, r.as_ref());
        assert!(!c.is_null(), "{r:?}: {:?}", sink.log());
        assert_eq!(
            status(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }),
            Status::Ok
        );
        assert_eq!(
            status(unsafe { fmi2EnterInitializationMode(c) }),
            Status::Ok
        );
        assert_eq!(status(unsafe { fmi2ExitInitializationMode(c) }), Status::Ok);
        assert_eq!(status(unsafe { fmi2DoStep(c, 0.0, 0.1, 1) }), Status::Ok);
        unsafe { fmi2FreeInstance(c) };
    }
}

// ------------------------------------------------------------------ steps

#[test]
fn steps_of_1e_12_and_1e3_seconds() {
    // 1e-12 s: accepted; a thousand of them, then the run goes on and agrees with a plain run.
    let f = HPIS.instance("tiny");
    f.init();
    let mut t = 0.0;
    for _ in 0..1000 {
        assert_eq!(f.step(t, 1e-12), Status::Ok, "{:?}", f.take_log());
        t += 1e-12;
    }
    let y = f.get_real(&outputs()).unwrap();
    assert!(y.iter().all(|y| y.is_finite()));
    assert_eq!(f.step(t, 3.0 - t), Status::Ok);
    let plain = HPIS.instance("plain");
    plain.init();
    assert_eq!(plain.step(0.0, 3.0), Status::Ok);
    let (a, b) = (rms(&f), rms(&plain));
    assert!(common::max_rel(&a, &b) < 1e-6, "{a:?} vs {b:?}");

    // 1e3 s in one call: accepted, the same as a thousand 1 s steps.
    let big = HPIS.instance("big");
    big.init();
    assert_eq!(big.step(0.0, 1e3), Status::Ok, "{:?}", big.take_log());
    let many = HPIS.instance("many");
    many.init();
    assert_eq!(many.run(0.0, 1e3, 1.0), Status::Ok);
    let (a, b) = (rms(&big), rms(&many));
    assert!(common::max_rel(&a, &b) < 1e-9, "{a:?} vs {b:?}");
    let y = big.get_real(&outputs()).unwrap();
    assert!(y.iter().all(|y| y.is_finite()));
}

#[test]
fn absurd_step_sizes_and_communication_points_have_their_documented_errors() {
    let cases: &[(f64, f64, &str)] = &[
        (0.0, 0.0, "communicationStepSize = 0 refused"),
        (0.0, -0.01, "must be finite and > 0"),
        (0.0, f64::NAN, "must be finite and > 0"),
        (0.0, f64::INFINITY, "must be finite and > 0"),
        (0.0, f64::NEG_INFINITY, "must be finite and > 0"),
        (0.0, 1e300, "internal steps"),
        (1.0, 1e-300, "below the time resolution"),
        (0.5, 0.01, "currentCommunicationPoint = 0.5 refused"),
        (-0.1, 0.01, "currentCommunicationPoint"),
        (f64::NAN, 0.01, "currentCommunicationPoint = NaN"),
        (f64::INFINITY, 0.01, "currentCommunicationPoint = inf"),
    ];
    for &(t, h, why) in cases {
        let f = HPIS.instance("absurd");
        f.init();
        if t == 1.0 {
            assert_eq!(f.step(0.0, 1.0), Status::Ok);
        }
        assert_eq!(f.step(t, h), Status::Error, "t = {t}, h = {h}");
        let l = f.last_log();
        assert!(
            l.contains("fmi2DoStep") && l.contains(why),
            "t = {t}, h = {h}: {l}"
        );
        // After the error: only state restore, reset, free and reads.
        assert_eq!(
            f.step(if t.is_finite() { t } else { 0.0 }, 0.01),
            Status::Error
        );
        assert_eq!(status(unsafe { fmi2Reset(f.c()) }), Status::Ok);
    }
    // 1e-300 at t = 0 is representable: accepted.
    let f = HPIS.instance("subnormal");
    f.init();
    assert_eq!(f.step(0.0, 1e-300), Status::Ok);
    assert_eq!(f.step(1e-300, 0.01), Status::Ok);
    // Past a declared stop time.
    let f = HPIS.instance("stop");
    f.setup(0.0, Some(1.0));
    f.enter();
    f.exit();
    assert_eq!(f.step(0.0, 1e3), Status::Error);
    assert!(f.last_log().contains("passes stopTime"));
}

/// A tunable change that would make the integrator unstable is refused while stepping, with a
/// reason; the instance is then in Error and a state taken before restores it.
#[test]
fn a_tunable_that_destabilises_the_integrator_is_refused_while_stepping() {
    let f = HPIS.instance("tunable");
    f.init();
    f.run(0.0, 1.0, 0.1);
    let s = f.get_state();
    assert_eq!(f.set_real(&[vr::C1], &[1e6]), Status::Error);
    let l = f.last_log();
    assert!(l.contains("fmi2SetReal") && l.contains("dt"), "{l}");
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c(), s) }), Status::Ok);
    assert_eq!(f.get_real(&[vr::C1]).unwrap(), vec![2930.5]);
    assert_eq!(f.run(1.0, 2.0, 0.1), Status::Ok);
}

//! The variable table and the values drawn for it: start values, vetted alternatives that keep
//! the model healthy, absurd and table-invalid values.

use super::*;

pub(crate) fn vars() -> &'static [VarInfo] {
    <Hpis as Model>::variables()
}

pub(crate) fn var_of(ty: FmiType, r: u32) -> Option<&'static VarInfo> {
    vars().iter().find(|v| v.vr == r && v.kind.fmi_type() == ty)
}

/// Whether the table's range admits `x` for a Real variable.
pub(crate) fn table_real_ok(v: &VarInfo, x: f64) -> bool {
    match v.kind {
        Kind::Real { min, max, positive } => {
            x.is_finite() && (!positive || x > 0.0) && x >= min && x <= max
        }
        _ => false,
    }
}

pub(crate) fn table_int_ok(v: &VarInfo, x: i32) -> bool {
    match v.kind {
        Kind::Integer { min, max } => x >= min && x <= max,
        Kind::Enumeration { items } => x >= 1 && x as usize <= items.len(),
        _ => false,
    }
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Val {
    R(f64),
    I(i32),
    B(i32),
}

/// Start values, read through the API from a fresh instance in InitializationMode.
pub(crate) fn starts() -> &'static HashMap<u32, Val> {
    static S: OnceLock<HashMap<u32, Val>> = OnceLock::new();
    S.get_or_init(|| {
        let f = HPIS.instance("starts");
        assert_eq!(f.setup(0.0, None), Status::Ok);
        assert_eq!(f.enter(), Status::Ok);
        let mut m = HashMap::new();
        for v in vars() {
            if !matches!(v.causality, Causality::Parameter | Causality::Input) {
                continue;
            }
            let val = match v.kind.fmi_type() {
                FmiType::Real => Val::R(f.get_real(&[v.vr]).unwrap()[0]),
                FmiType::Integer => Val::I(f.get_integer(&[v.vr]).unwrap()[0]),
                FmiType::Boolean => {
                    let mut b = [7];
                    assert_eq!(
                        status(unsafe {
                            fmi2GetBoolean(f.c(), [v.vr].as_ptr(), 1, b.as_mut_ptr())
                        }),
                        Status::Ok
                    );
                    Val::B(b[0])
                }
                FmiType::String => continue,
            };
            m.insert(v.vr, val);
        }
        m
    })
}

/// Values other than the start value that keep the default vehicle healthy (checked by
/// `vetted_values_keep_the_model_healthy`).
pub(crate) fn real_alts(r: u32, start: f64) -> Vec<f64> {
    match r {
        vr::B1 | vr::B2 | vr::C1 | vr::C2 => vec![0.0, 0.5 * start, 2.0 * start],
        vr::SPEED => vec![0.0, 20.0],
        vr::T_SETTLE => vec![0.0, 0.5],
        vr::ZR_FRONT | vr::ZR_REAR => vec![0.0, 0.01, -0.01, 0.03],
        vr::G => vec![9.80665],
        vr::CT1 | vr::CT2 => vec![100.0],
        _ => vec![start],
    }
}

pub(crate) fn int_alts(r: u32) -> Vec<i32> {
    match r {
        vr::LAYOUT | vr::REAR_TRACK | vr::ROAD_CLASS => vec![1, 2, 3],
        vr::ROAD_SOURCE => vec![1, 2],
        vr::SEED => vec![0, 42, i32::MAX],
        vr::ORIFICE_N => vec![1, 4, 64],
        _ => vec![],
    }
}

pub(crate) const ABSURD: [f64; 6] = [1e300, -1e300, 1e-300, -1e-300, f64::MAX, f64::MIN_POSITIVE];

/// A Real value for variable `v` (if it is a Real), and whether it is vetted as physically safe.
pub(crate) fn real_value(v: Option<&VarInfo>, class: u8, idx: u8) -> (f64, bool) {
    let Some(v) = v.filter(|v| matches!(v.kind, Kind::Real { .. })) else {
        return (1.0, true);
    };
    let start = match starts().get(&v.vr) {
        Some(Val::R(x)) => *x,
        _ => 0.0,
    };
    match class % 4 {
        0 => (start, true),
        1 => {
            let a = real_alts(v.vr, start);
            (a[idx as usize % a.len()], true)
        }
        2 => (ABSURD[idx as usize % ABSURD.len()], false),
        _ => {
            let Kind::Real { min, max, positive } = v.kind else {
                unreachable!()
            };
            let mut bad = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN];
            if positive {
                bad.extend([0.0, -0.0, -1.0, -f64::MIN_POSITIVE]);
            }
            if min.is_finite() {
                bad.extend([min - 1.0, min - min.abs() * 1e-9 - 1e-300]);
            }
            if max.is_finite() {
                bad.extend([max + 1.0, max * 1.5]);
            }
            (bad[idx as usize % bad.len()], false)
        }
    }
}

pub(crate) fn int_value(v: Option<&VarInfo>, class: u8, idx: u8) -> (i32, bool) {
    let Some(v) = v.filter(|v| matches!(v.kind, Kind::Integer { .. } | Kind::Enumeration { .. }))
    else {
        return (1, true);
    };
    let start = match starts().get(&v.vr) {
        Some(Val::I(x)) => *x,
        _ => 0,
    };
    match class % 4 {
        0 => (start, true),
        1 => {
            let a = int_alts(v.vr);
            if a.is_empty() {
                (start, true)
            } else {
                (a[idx as usize % a.len()], true)
            }
        }
        _ => {
            let bad = [0, -1, i32::MIN, i32::MAX, 4, 9, 10, 65, 1000];
            let x = bad[idx as usize % bad.len()];
            let safe = x == start || int_alts(v.vr).contains(&x);
            (x, safe)
        }
    }
}

pub(crate) fn bool_value(v: Option<&VarInfo>, class: u8, idx: u8) -> (i32, bool) {
    let start = match v.and_then(|v| starts().get(&v.vr)) {
        Some(Val::B(x)) => *x,
        _ => 0,
    };
    match class % 4 {
        0 => (start, true),
        // The other value: Cp_from_orifice and c_replaces_orifice are vetted.
        1 => (1 - start, true),
        _ => {
            let bad = [2, -1, i32::MIN, i32::MAX, 0, 1];
            (bad[idx as usize % bad.len()], true)
        }
    }
}

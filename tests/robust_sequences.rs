//! Issue 4, part 1: random call sequences against the exported fmi2* functions, checked
//! against an independent model of FMI 2.0's Co-Simulation state machine.
//!
//! The model below is written from the standard (FMI 2.0.4, section 4.2.4: the state diagram
//! and the table of the functions that may be called in each state, with its footnotes on
//! which variables may be set where), not from `src/fmi2/instance.rs`. Each call's arguments
//! are drawn from valid and invalid choices (every value reference of every type, unknown
//! ones, NULL arrays with and without elements, bogus and freed component and FMU-state
//! pointers, absurd step sizes and wrong communication points, serialized states intact and
//! corrupted, calls after errors and after fmi2FreeInstance) and the model predicts the
//! status. Asserted for every call:
//!
//! - nothing crashes or panics (a panic inside the FMU would come back as fmi2Fatal: refused);
//! - a call the standard forbids in the current state returns fmi2Error and logs an error
//!   line naming the function;
//! - every fmi2Error from a live instance with a logger comes with such a line; an fmi2OK
//!   comes with none;
//! - the statuses of allowed calls match the prediction: the instance keeps working through
//!   what the standard allows (after an error: getting values, fmi2SetFMUstate, fmi2Reset,
//!   fmi2FreeInstance, ...);
//! - values returned with fmi2OK are written and finite (never NaN), booleans are 0 or 1;
//! - the instance's memory (allocated through the master's allocateMemory) is given back.
//!
//! At the end of every sequence a live instance must still reset, initialize and step.
//!
//! Scale: `HPIS_ROBUST_CASES` sequences (default 256), seed `HPIS_ROBUST_SEED` (default a
//! fixed one, so CI is reproducible; `random` for a fresh one). The totals are printed and
//! written to `$CARGO_TARGET_TMPDIR/robust_sequences.txt`.

mod common;

use hpis::binding::{GUID, Hpis, vr};
use hpis::fmi2::abi::*;
use hpis::fmi2::model::Model;
use hpis::fmi2::types::{
    CO_SIMULATION, CallbackFunctions, Component, FmuStatePtr, MODEL_EXCHANGE, Status,
};
use hpis::fmi2::vars::{Causality, FmiType, Initial, Kind, VarInfo, Variability};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::Cell;
use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::{Mutex, OnceLock};

// ------------------------------------------------------------------ the standard's state machine

/// The states of FMI 2.0 Co-Simulation (section 4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    /// "start, end": no instance.
    StartEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    #[allow(dead_code)]
    Fatal,
}

/// Whether FMI 2.0 allows `f` in state `s`: the table of section 4.2.4 (Co-Simulation).
fn std_allows(f: &str, s: St) -> bool {
    use St::*;
    // The columns in which each row has an "x".
    const LIFECYCLE: &[St] = &[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ];
    let ok: &[St] = match f {
        "fmi2Instantiate" => &[StartEnd],
        "fmi2SetDebugLogging" => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        "fmi2FreeInstance"
        | "fmi2Reset"
        | "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => LIFECYCLE,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[InitializationMode],
        "fmi2Terminate" => &[StepComplete, StepFailed],
        "fmi2GetReal"
        | "fmi2GetInteger"
        | "fmi2GetBoolean"
        | "fmi2GetString"
        | "fmi2GetDirectionalDerivative" => &[
            InitializationMode,
            StepComplete,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        "fmi2SetReal"
        | "fmi2SetInteger"
        | "fmi2SetBoolean"
        | "fmi2SetString"
        | "fmi2SetRealInputDerivatives" => &[Instantiated, InitializationMode, StepComplete],
        "fmi2GetRealOutputDerivatives" => {
            &[StepComplete, StepFailed, StepCanceled, Terminated, Error]
        }
        "fmi2DoStep" => &[StepComplete],
        "fmi2CancelStep" => &[StepInProgress],
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => &[StepComplete, StepInProgress, StepFailed, Terminated],
        other => panic!("no such function in the table: {other}"),
    };
    ok.contains(&s)
}

/// Whether variable `v` may be set in state `s` (footnotes of the table: Instantiated: variability
/// != constant and initial = exact or approx; InitializationMode: variability != constant and
/// initial = exact, or causality = input; StepComplete: tunable parameters and inputs).
/// `None`: the standard leaves it open (inputs, which have no `initial`, in Instantiated).
fn std_settable(v: &VarInfo, s: St) -> Option<bool> {
    let constant = v.variability == Variability::Constant;
    let input = v.causality == Causality::Input;
    match s {
        St::Instantiated => {
            if input {
                return None;
            }
            Some(!constant && matches!(v.initial, Some(Initial::Exact) | Some(Initial::Approx)))
        }
        St::InitializationMode => Some(!constant && (v.initial == Some(Initial::Exact) || input)),
        St::StepComplete => Some(
            (v.causality == Causality::Parameter && v.variability == Variability::Tunable) || input,
        ),
        _ => Some(false),
    }
}

// ------------------------------------------------------------------ the variable table

fn vars() -> &'static [VarInfo] {
    <Hpis as Model>::variables()
}

fn var_of(ty: FmiType, r: u32) -> Option<&'static VarInfo> {
    vars().iter().find(|v| v.vr == r && v.kind.fmi_type() == ty)
}

/// Whether the table's range admits `x` for a Real variable.
fn table_real_ok(v: &VarInfo, x: f64) -> bool {
    match v.kind {
        Kind::Real { min, max, positive } => {
            x.is_finite() && (!positive || x > 0.0) && x >= min && x <= max
        }
        _ => false,
    }
}

fn table_int_ok(v: &VarInfo, x: i32) -> bool {
    match v.kind {
        Kind::Integer { min, max } => x >= min && x <= max,
        Kind::Enumeration { items } => x >= 1 && x as usize <= items.len(),
        _ => false,
    }
}

#[derive(Clone, Copy, Debug)]
enum Val {
    R(f64),
    I(i32),
    B(i32),
}

/// Start values, read through the API from a fresh instance in InitializationMode.
fn starts() -> &'static HashMap<u32, Val> {
    static S: OnceLock<HashMap<u32, Val>> = OnceLock::new();
    S.get_or_init(|| {
        let f = common::Fmu::new("starts");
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
                        unsafe { fmi2GetBoolean(f.c, [v.vr].as_ptr(), 1, b.as_mut_ptr()) },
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
fn real_alts(r: u32, start: f64) -> Vec<f64> {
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

fn int_alts(r: u32) -> Vec<i32> {
    match r {
        vr::LAYOUT | vr::REAR_TRACK | vr::ROAD_CLASS => vec![1, 2, 3],
        vr::ROAD_SOURCE => vec![1, 2],
        vr::SEED => vec![0, 42, i32::MAX],
        vr::ORIFICE_N => vec![1, 4, 64],
        _ => vec![],
    }
}

/// The parameters that enter the integrator's stability check (the linearised step matrix).
/// Extreme values of these make fmi2ExitInitializationMode (and fmi2SetReal of c1, c2 while
/// stepping) spin forever in the eigenvalue iteration: BUG-1 in ROBUSTNESS.md, shown by
/// `robust_faults::bug_extreme_parameters_hang_the_stability_check`. The sequences keep extreme
/// values away from them unless `HPIS_ROBUST_KNOWN_BUGS=1`.
const STABILITY_INPUTS: [u32; 18] = [
    vr::B1,
    vr::B2,
    vr::C1,
    vr::C2,
    vr::M3,
    vr::J,
    vr::A,
    vr::B,
    vr::M1,
    vr::M2,
    vr::KT1,
    vr::KT2,
    vr::CT1,
    vr::CT2,
    vr::K_STOP,
    vr::C_STOP,
    vr::A1,
    vr::H0,
];

/// Whether to drive straight into the bugs ROBUSTNESS.md lists. They are fixed, so always;
/// `HPIS_ROBUST_STEER=1` restores the old steering around them (for bisecting a regression).
fn known_bugs() -> bool {
    std::env::var_os("HPIS_ROBUST_STEER").is_none_or(|v| v != "1")
}

const ABSURD: [f64; 6] = [1e300, -1e300, 1e-300, -1e-300, f64::MAX, f64::MIN_POSITIVE];

/// A Real value for variable `v` (if it is a Real), and whether it is vetted as physically safe.
fn real_value(v: Option<&VarInfo>, class: u8, idx: u8) -> (f64, bool) {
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
        2 if STABILITY_INPUTS.contains(&v.vr) && !known_bugs() => (start, true),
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

fn int_value(v: Option<&VarInfo>, class: u8, idx: u8) -> (i32, bool) {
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

fn bool_value(v: Option<&VarInfo>, class: u8, idx: u8) -> (i32, bool) {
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

// ------------------------------------------------------------------ the master's callbacks

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static FREES: Cell<u64> = const { Cell::new(0) };
}

unsafe extern "C" fn t_calloc(n: usize, s: usize) -> *mut c_void {
    ALLOCS.with(|c| c.set(c.get() + 1));
    unsafe { libc::calloc(n, s) }
}
unsafe extern "C" fn t_free(p: *mut c_void) {
    if !p.is_null() {
        FREES.with(|c| c.set(c.get() + 1));
    }
    unsafe { libc::free(p) }
}
unsafe extern "C" fn no_memory(_: usize, _: usize) -> *mut c_void {
    std::ptr::null_mut()
}

type Sink = Mutex<Vec<String>>;

// ------------------------------------------------------------------ the calls

#[derive(Clone, Copy, Debug)]
enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

/// A value reference, resolved against the call's type when the call is made.
#[derive(Clone, Copy, Debug)]
enum VrSel {
    /// A variable of the call's type (for setters: a parameter or an input of it).
    Typed(u16),
    /// Any variable of the table (often the wrong type).
    Any(u16),
    /// None of the table's value references.
    Unknown(u8),
}

fn resolve_vr(sel: VrSel, fty: FmiType, for_set: bool) -> u32 {
    match sel {
        VrSel::Typed(i) => {
            let c: Vec<u32> = vars()
                .iter()
                .filter(|v| v.kind.fmi_type() == fty)
                .filter(|v| {
                    !for_set || matches!(v.causality, Causality::Parameter | Causality::Input)
                })
                .map(|v| v.vr)
                .collect();
            if c.is_empty() {
                vars()[i as usize % vars().len()].vr
            } else {
                c[i as usize % c.len()]
            }
        }
        VrSel::Any(i) => vars()[i as usize % vars().len()].vr,
        VrSel::Unknown(i) => [0u32, 5, 99, 191, 9999, u32::MAX][i as usize % 6],
    }
}

#[derive(Clone, Copy, Debug)]
enum Arrays {
    Given,
    NullVr,
    NullValue,
}

#[derive(Clone, Debug)]
enum Cats {
    /// nCategories = 0, categories = NULL.
    All,
    /// A subset of the declared categories (bit mask).
    Some(u8),
    Unknown,
    NullEntry,
    NullArray,
}

/// An FMU-state pointer to pass.
#[derive(Clone, Copy, Debug)]
enum SRef {
    /// One this instance handed out (maybe freed since), by index.
    Own(u8),
    Null,
    Bogus(u8),
    /// A live state of the other instance.
    Foreign,
}

/// What `FMUstate*` points at for fmi2GetFMUstate / fmi2DeSerializeFMUstate / fmi2FreeFMUstate.
#[derive(Clone, Copy, Debug)]
enum Slot {
    /// `*FMUstate == NULL`.
    Fresh,
    Existing(SRef),
    /// `FMUstate` itself NULL.
    NullPtr,
}

#[derive(Clone, Copy, Debug)]
enum Buf {
    Exact,
    Bigger,
    Smaller,
    Null,
}

#[derive(Clone, Debug)]
enum Mutation {
    Truncate(u16),
    Flip(u16, u8),
    Append(Vec<u8>),
    Byte(u16, u8),
}

#[derive(Clone, Debug)]
enum BlobPick {
    Own(u8),
    Foreign,
    Mutated(u8, Mutation),
    Garbage(Vec<u8>),
    Empty,
    Null(usize),
}

#[derive(Clone, Copy, Debug)]
enum TPick {
    Exact,
    Off(f64),
}

#[derive(Clone, Copy, Debug)]
enum StatusFn {
    Status,
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Copy, Debug)]
enum CbPick {
    Normal,
    NullLogger,
    NullStruct,
    AllocNull,
    NoAllocFn,
    NoFreeFn,
}

#[derive(Clone, Debug)]
struct InstPick {
    name: u8,
    guid: u8,
    ty: c_int,
    resource: bool,
    cb: CbPick,
    logging: bool,
}

#[derive(Clone, Debug)]
enum Call {
    Setup {
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    Enter,
    Exit,
    Terminate,
    Reset,
    Logging {
        on: bool,
        cats: Cats,
    },
    Get {
        ty: Ty,
        vrs: Vec<VrSel>,
        arrays: Arrays,
    },
    Set {
        ty: Ty,
        items: Vec<(VrSel, u8, u8)>,
        arrays: Arrays,
    },
    GetState(Slot),
    SetState(SRef),
    FreeState(Slot),
    StateSize(SRef, bool),
    Serialize(SRef, Buf),
    Deserialize(BlobPick, Slot),
    DirDeriv,
    OutDeriv,
    InDeriv {
        items: Vec<(u32, i32, f64)>,
        arrays: Arrays,
    },
    Step {
        t: TPick,
        h: f64,
    },
    Cancel,
    Status {
        f: StatusFn,
        kind: c_int,
        null: bool,
    },
    Free,
    Reinstantiate(InstPick),
    /// A call on a component that is not a live instance.
    Bogus {
        which: u8,
        f: u8,
    },
}

// ------------------------------------------------------------------ strategies

fn vr_sel() -> impl Strategy<Value = VrSel> {
    prop_oneof![
        16 => any::<u16>().prop_map(VrSel::Typed),
        3 => any::<u16>().prop_map(VrSel::Any),
        1 => any::<u8>().prop_map(VrSel::Unknown),
    ]
}

fn vr_pick() -> impl Strategy<Value = u32> {
    let valid: Vec<u32> = vars().iter().map(|v| v.vr).collect();
    prop_oneof![
        9 => proptest::sample::select(valid),
        1 => proptest::sample::select(vec![0u32, 5, 99, 191, 9999, u32::MAX]),
    ]
}

fn ty() -> impl Strategy<Value = Ty> {
    prop_oneof![
        6 => Just(Ty::Real),
        2 => Just(Ty::Integer),
        1 => Just(Ty::Boolean),
        1 => Just(Ty::String),
    ]
}

fn arrays() -> impl Strategy<Value = Arrays> {
    prop_oneof![
        12 => Just(Arrays::Given),
        1 => Just(Arrays::NullVr),
        1 => Just(Arrays::NullValue),
    ]
}

fn sref() -> impl Strategy<Value = SRef> {
    prop_oneof![
        8 => any::<u8>().prop_map(SRef::Own),
        1 => Just(SRef::Null),
        1 => any::<u8>().prop_map(SRef::Bogus),
        1 => Just(SRef::Foreign),
    ]
}

fn slot() -> impl Strategy<Value = Slot> {
    prop_oneof![
        6 => Just(Slot::Fresh),
        3 => sref().prop_map(Slot::Existing),
        1 => Just(Slot::NullPtr),
    ]
}

fn blob() -> impl Strategy<Value = BlobPick> {
    let mutation = prop_oneof![
        any::<u16>().prop_map(Mutation::Truncate),
        (any::<u16>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        proptest::collection::vec(any::<u8>(), 1..5).prop_map(Mutation::Append),
        (any::<u16>(), any::<u8>()).prop_map(|(i, b)| Mutation::Byte(i, b)),
    ];
    prop_oneof![
        6 => any::<u8>().prop_map(BlobPick::Own),
        2 => Just(BlobPick::Foreign),
        4 => (any::<u8>(), mutation).prop_map(|(i, m)| BlobPick::Mutated(i, m)),
        1 => proptest::collection::vec(any::<u8>(), 0..64).prop_map(BlobPick::Garbage),
        1 => Just(BlobPick::Empty),
        1 => prop_oneof![Just(0usize), Just(16usize)].prop_map(BlobPick::Null),
    ]
}

const STEP_SIZES: [f64; 16] = [
    0.01,
    0.05,
    0.1,
    0.005,
    0.0173,
    1.0,
    0.0,
    -0.01,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e-300,
    1e300,
    1e-12,
    1e3,
    -1e300,
];

fn step() -> impl Strategy<Value = Call> {
    let h = prop_oneof![
        30 => proptest::sample::select(STEP_SIZES[..6].to_vec()),
        12 => proptest::sample::select(STEP_SIZES[6..14].to_vec()),
        1 => Just(1e3),
        1 => Just(-1e300),
    ];
    let t = prop_oneof![
        12 => Just(TPick::Exact),
        1 => proptest::sample::select(vec![0.5, -0.1, 1e-3, -1e-3, 10.0, f64::NAN, f64::INFINITY])
            .prop_map(TPick::Off),
    ];
    (t, h).prop_map(|(t, h)| Call::Step { t, h })
}

fn inst_pick() -> impl Strategy<Value = InstPick> {
    let cb = prop_oneof![
        8 => Just(CbPick::Normal),
        2 => Just(CbPick::NullLogger),
        1 => Just(CbPick::NullStruct),
        1 => Just(CbPick::AllocNull),
        1 => Just(CbPick::NoAllocFn),
        1 => Just(CbPick::NoFreeFn),
    ];
    (
        prop_oneof![10 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)],
        prop_oneof![10 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)],
        prop_oneof![10 => Just(CO_SIMULATION), 1 => Just(MODEL_EXCHANGE), 1 => Just(7)],
        any::<bool>(),
        cb,
        any::<bool>(),
    )
        .prop_map(|(name, guid, ty, resource, cb, logging)| InstPick {
            name,
            guid,
            ty,
            resource,
            cb,
            logging,
        })
}

fn call() -> impl Strategy<Value = Call> {
    let setup = (
        prop_oneof![4 => Just(None), 1 => proptest::sample::select(vec![1e-4, 0.0, -1.0, f64::NAN]).prop_map(Some)],
        proptest::sample::select(vec![0.0, 0.0, 1.5, -2.0, 1e6, f64::NAN, f64::INFINITY]),
        prop_oneof![3 => Just(None), 1 => proptest::sample::select(vec![1.0, 0.0, -1.0, 1e3, f64::NAN]).prop_map(Some)],
    )
        .prop_map(|(tol, start, stop)| Call::Setup { tol, start, stop });
    let cats = prop_oneof![
        3 => Just(Cats::All),
        3 => any::<u8>().prop_map(Cats::Some),
        1 => Just(Cats::Unknown),
        1 => Just(Cats::NullEntry),
        1 => Just(Cats::NullArray),
    ];
    let get = (ty(), proptest::collection::vec(vr_sel(), 0..6), arrays())
        .prop_map(|(ty, vrs, arrays)| Call::Get { ty, vrs, arrays });
    let set = (
        ty(),
        proptest::collection::vec(
            (
                vr_sel(),
                prop_oneof![10 => Just(0u8), 10 => Just(1u8), 1 => Just(2u8), 2 => Just(3u8)],
                any::<u8>(),
            ),
            0..4,
        ),
        arrays(),
    )
        .prop_map(|(ty, items, arrays)| Call::Set { ty, items, arrays });
    let in_deriv = (
        proptest::collection::vec(
            (
                prop_oneof![4 => proptest::sample::select(vec![vr::ZR_FRONT, vr::ZR_REAR]), 1 => vr_pick()],
                prop_oneof![6 => Just(1), 1 => proptest::sample::select(vec![0, 2, -1, i32::MAX])],
                proptest::sample::select(vec![0.0, 0.1, -0.2, f64::NAN, f64::INFINITY, 1e300]),
            ),
            0..3,
        ),
        arrays(),
    )
        .prop_map(|(items, arrays)| Call::InDeriv { items, arrays });
    let status = (
        proptest::sample::select(vec![
            StatusFn::Status,
            StatusFn::Real,
            StatusFn::Integer,
            StatusFn::Boolean,
            StatusFn::String,
        ]),
        prop_oneof![4 => 0..4, 1 => Just(-1), 1 => Just(99)],
        prop_oneof![6 => Just(false), 1 => Just(true)],
    )
        .prop_map(|(f, kind, null)| Call::Status { f, kind, null });
    let buf = proptest::sample::select(vec![
        Buf::Exact,
        Buf::Exact,
        Buf::Bigger,
        Buf::Smaller,
        Buf::Null,
    ]);
    prop_oneof![
        3 => setup,
        3 => Just(Call::Enter),
        3 => Just(Call::Exit),
        1 => Just(Call::Terminate),
        3 => Just(Call::Reset),
        1 => (any::<bool>(), cats).prop_map(|(on, cats)| Call::Logging { on, cats }),
        10 => get,
        10 => set,
        4 => slot().prop_map(Call::GetState),
        4 => sref().prop_map(Call::SetState),
        2 => slot().prop_map(Call::FreeState),
        1 => (sref(), prop_oneof![5 => Just(false), 1 => Just(true)]).prop_map(|(s, n)| Call::StateSize(s, n)),
        2 => (sref(), buf).prop_map(|(s, b)| Call::Serialize(s, b)),
        3 => (blob(), slot()).prop_map(|(b, s)| Call::Deserialize(b, s)),
        1 => Just(Call::DirDeriv),
        1 => Just(Call::OutDeriv),
        2 => in_deriv,
        22 => step(),
        1 => Just(Call::Cancel),
        2 => status,
        1 => Just(Call::Free),
        3 => inst_pick().prop_map(Call::Reinstantiate),
        1 => (any::<u8>(), any::<u8>()).prop_map(|(which, f)| Call::Bogus { which, f }),
    ]
}

/// One element of a sequence: a chaotic call, or a seed from which the executor picks a call
/// that is allowed and valid in the model's current state (a well-behaved master's call). The
/// sequence's chaos level (percent) decides which of the two is made.
type Element = (u8, Call, u32);

/// A sequence: usually after a valid initialization (so that the deep states are reached).
fn sequence() -> impl Strategy<Value = (bool, bool, u8, Vec<Element>)> {
    (
        prop_oneof![1 => Just(false), 2 => Just(true)],
        any::<bool>(),
        proptest::sample::select(vec![3u8, 10, 30, 100]),
        proptest::collection::vec((0u8..100, call(), any::<u32>()), 1..80),
    )
}

// ------------------------------------------------------------------ the model and the world

/// What the model knows about a snapshot.
#[derive(Clone, Copy, Debug)]
struct Info {
    st: St,
    time: f64,
    stop: Option<f64>,
    unknown: bool,
}

#[derive(Debug)]
struct Tracked {
    ptr: FmuStatePtr,
    live: bool,
}

const OK: u8 = 1;
const WARNING: u8 = 2;
const DISCARD: u8 = 4;
const ERROR: u8 = 8;

fn bit(s: Status) -> u8 {
    match s {
        Status::Ok => OK,
        Status::Warning => WARNING,
        Status::Discard => DISCARD,
        Status::Error => ERROR,
        Status::Fatal => 16,
        Status::Pending => 32,
    }
}

#[derive(Default, Debug)]
struct Counts {
    sequences: AtomicU64,
    calls: AtomicU64,
    forbidden: AtomicU64,
    dead_calls: AtomicU64,
    bogus_calls: AtomicU64,
    ok: AtomicU64,
    error: AtomicU64,
    discard: AtomicU64,
    either: AtomicU64,
    values_checked: AtomicU64,
    steps_ok: AtomicU64,
    restores_ok: AtomicU64,
    deserialized_ok: AtomicU64,
    corrupt_refused: AtomicU64,
    instantiations: AtomicU64,
    recoveries: AtomicU64,
    guided: AtomicU64,
    known_bug5: AtomicU64,
}

static COUNTS: OnceLock<Counts> = OnceLock::new();
fn counts() -> &'static Counts {
    COUNTS.get_or_init(Counts::default)
}
/// (function, state, status) -> calls, when `HPIS_ROBUST_STATS` is set.
fn histogram() -> &'static Mutex<std::collections::BTreeMap<String, u64>> {
    static H: OnceLock<Mutex<std::collections::BTreeMap<String, u64>>> = OnceLock::new();
    H.get_or_init(Default::default)
}

fn inc(c: &AtomicU64) {
    c.fetch_add(1, Relaxed);
}

/// The other instance, whose states and serialized bytes are "foreign" to the one under test.
struct Other {
    c: Component,
    _sink: Box<Sink>,
    state: FmuStatePtr,
    blob: Vec<u8>,
    info: Info,
}

struct World {
    c: Component,
    alive: bool,
    has_logger: bool,
    sink: Box<Sink>,
    st: St,
    time: f64,
    stop: Option<f64>,
    /// Set once a value was accepted that the vetting does not cover: from then on the physics
    /// may legitimately fail (ExitInitializationMode, DoStep, getting outputs), with a reason.
    unknown: bool,
    states: Vec<Tracked>,
    infos: HashMap<usize, Info>,
    blobs: Vec<(Vec<u8>, Info)>,
    stale: Vec<Component>,
    other: Other,
    trace: Vec<String>,
}

/// The declared log categories as C strings.
fn category_names() -> &'static [CString] {
    static C: OnceLock<Vec<CString>> = OnceLock::new();
    C.get_or_init(|| {
        <Hpis as Model>::LOG_CATEGORIES
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect()
    })
}

fn new_sink() -> Box<Sink> {
    Box::new(Mutex::new(Vec::new()))
}

fn callbacks(cb: CbPick, sink: &Sink) -> CallbackFunctions {
    let env = sink as *const Sink as *mut c_void;
    let mut f = CallbackFunctions {
        logger: Some(common::logger()),
        allocate_memory: Some(t_calloc),
        free_memory: Some(t_free),
        step_finished: None,
        component_environment: env,
    };
    match cb {
        CbPick::NullLogger => f.logger = None,
        CbPick::AllocNull => f.allocate_memory = Some(no_memory),
        CbPick::NoAllocFn => f.allocate_memory = None,
        CbPick::NoFreeFn => f.free_memory = None,
        CbPick::Normal | CbPick::NullStruct => {}
    }
    f
}

fn instantiate(p: &InstPick, sink: &Sink) -> Component {
    let name = match p.name {
        0 => Some(CString::new("robust").unwrap()),
        1 => None,
        _ => Some(CString::new("").unwrap()),
    };
    let guid = match p.guid {
        0 => Some(CString::new(GUID).unwrap()),
        1 => Some(CString::new("{00000000-0000-0000-0000-000000000000}").unwrap()),
        _ => None,
    };
    let res = c"file:///nonexistent/resources";
    let cb = callbacks(p.cb, sink);
    let cbp: *const CallbackFunctions = match p.cb {
        CbPick::NullStruct => std::ptr::null(),
        _ => &cb,
    };
    unsafe {
        fmi2Instantiate(
            name.as_ref().map_or(std::ptr::null(), |n| n.as_ptr()),
            p.ty,
            guid.as_ref().map_or(std::ptr::null(), |g| g.as_ptr()),
            if p.resource {
                res.as_ptr()
            } else {
                std::ptr::null()
            },
            cbp,
            p.logging as i32,
            p.logging as i32,
        )
    }
}

fn serialize(c: Component, s: FmuStatePtr) -> Vec<u8> {
    let mut n = 0usize;
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c, s, &mut n) },
        Status::Ok
    );
    let mut b = vec![0u8; n];
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut c_char, n) },
        Status::Ok
    );
    b
}

impl Other {
    fn new() -> Other {
        let sink = new_sink();
        let p = InstPick {
            name: 0,
            guid: 0,
            ty: CO_SIMULATION,
            resource: false,
            cb: CbPick::Normal,
            logging: false,
        };
        let c = instantiate(&p, &sink);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(c), Status::Ok);
        assert_eq!(fmi2DoStep(c, 0.0, 0.25, 1), Status::Ok);
        let mut state = std::ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(c, &mut state) }, Status::Ok);
        let blob = serialize(c, state);
        Other {
            c,
            _sink: sink,
            state,
            blob,
            info: Info {
                st: St::StepComplete,
                time: 0.25,
                stop: None,
                unknown: false,
            },
        }
    }
}

impl Drop for Other {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Bogus pointers: none of them can be a live component or one of our FMU states.
fn bogus_ptr(i: u8, local: *mut c_void) -> *mut c_void {
    match i % 7 {
        0 => std::ptr::null_mut(),
        1 => std::ptr::without_provenance_mut(1),
        2 => std::ptr::without_provenance_mut(0xdead_beef),
        3 => std::ptr::without_provenance_mut(usize::MAX),
        4 => std::ptr::without_provenance_mut(((1usize << 16) + 7) << 32),
        5 => std::ptr::without_provenance_mut(8),
        _ => local,
    }
}

macro_rules! ensure {
    ($w:expr, $cond:expr, $($fmt:tt)*) => {{
        let holds: bool = $cond;
        if !holds {
            return Err(TestCaseError::fail(format!(
                "{}\n  trace (last calls):\n    {}",
                format!($($fmt)*),
                $w.trace.iter().rev().take(12).rev().cloned().collect::<Vec<_>>().join("\n    ")
            )));
        }
    }};
}

impl World {
    fn new(logging: bool) -> World {
        let sink = new_sink();
        let p = InstPick {
            name: 0,
            guid: 0,
            ty: CO_SIMULATION,
            resource: logging,
            cb: CbPick::Normal,
            logging,
        };
        let c = instantiate(&p, &sink);
        assert!(!c.is_null());
        inc(&counts().instantiations);
        World {
            c,
            alive: true,
            has_logger: true,
            sink,
            st: St::Instantiated,
            time: 0.0,
            stop: None,
            unknown: false,
            states: Vec::new(),
            infos: HashMap::new(),
            blobs: Vec::new(),
            stale: Vec::new(),
            other: Other::new(),
            trace: Vec::new(),
        }
    }

    fn info(&self) -> Info {
        Info {
            st: self.st,
            time: self.time,
            stop: self.stop,
            unknown: self.unknown,
        }
    }

    fn restore(&mut self, i: Info) {
        self.st = i.st;
        self.time = i.time;
        self.stop = i.stop;
        self.unknown = i.unknown;
    }

    fn live(&self, p: FmuStatePtr) -> Option<Info> {
        if self.states.iter().any(|t| t.ptr == p && t.live) {
            self.infos.get(&(p as usize)).copied()
        } else {
            None
        }
    }

    fn add_state(&mut self, p: FmuStatePtr, i: Info) {
        self.states.retain(|t| t.ptr != p);
        self.states.push(Tracked { ptr: p, live: true });
        self.infos.insert(p as usize, i);
    }

    fn kill_state(&mut self, p: FmuStatePtr) {
        for t in &mut self.states {
            if t.ptr == p {
                t.live = false;
            }
        }
    }

    fn resolve(&self, r: SRef, local: *mut c_void) -> FmuStatePtr {
        match r {
            SRef::Own(i) if !self.states.is_empty() => {
                self.states[i as usize % self.states.len()].ptr
            }
            SRef::Own(_) | SRef::Null => std::ptr::null_mut(),
            SRef::Bogus(i) => bogus_ptr(i, local),
            SRef::Foreign => self.other.state,
        }
    }

    fn lines(&self) -> Vec<String> {
        std::mem::take(&mut *self.sink.lock().unwrap())
    }

    /// Checks one status against the expected set and the log, and counts.
    fn check(
        &mut self,
        f: &str,
        got: Status,
        expect: u8,
        allowed: bool,
    ) -> Result<(), TestCaseError> {
        let c = counts();
        inc(&c.calls);
        let lines = self.lines();
        ensure!(
            self,
            got != Status::Fatal && got != Status::Pending,
            "{f} returned {got:?} (a panic or an asynchronous step): log {lines:?}"
        );
        ensure!(
            self,
            bit(got) & expect != 0,
            "{f} returned {got:?}, the model expected {} (state {:?}, t = {}); log {lines:?}",
            describe(expect),
            self.st,
            self.time
        );
        if expect.count_ones() > 1 {
            inc(&c.either);
        }
        if std::env::var_os("HPIS_ROBUST_STATS").is_some() {
            let key = format!(
                "{f:<30} {:<20} {got:?}",
                format!("{:?}{}", self.st, if self.alive { "" } else { "(freed)" })
            );
            *histogram().lock().unwrap().entry(key).or_insert(0) += 1;
        }
        match got {
            Status::Ok => inc(&c.ok),
            Status::Error => inc(&c.error),
            Status::Discard => inc(&c.discard),
            _ => {}
        }
        if !self.alive {
            inc(&c.dead_calls);
            ensure!(
                self,
                lines.is_empty(),
                "{f} on a freed instance logged {lines:?}"
            );
            return Ok(());
        }
        if !allowed {
            inc(&c.forbidden);
        }
        if self.has_logger {
            let named = lines.iter().any(|l| l.starts_with("[3] ") && l.contains(f));
            if got == Status::Error {
                ensure!(
                    self,
                    named,
                    "{f} returned fmi2Error without an error line naming it: {lines:?}"
                );
            } else {
                ensure!(
                    self,
                    !lines
                        .iter()
                        .any(|l| l.starts_with("[3] ") || l.starts_with("[4] ")),
                    "{f} returned {got:?} but logged an error: {lines:?}"
                );
            }
        }
        if got == Status::Error {
            self.st = St::Error;
        }
        Ok(())
    }

    fn exec(&mut self, call: &Call) -> Result<(), TestCaseError> {
        self.trace
            .push(format!("{:?} @ {:?} t={}", call, self.st, self.time));
        let mut local = 0u64;
        let local = &mut local as *mut u64 as *mut c_void;
        let allowed = |w: &World, f: &str| w.alive && std_allows(f, w.st);
        match call {
            Call::Setup { tol, start, stop } => {
                const F: &str = "fmi2SetupExperiment";
                let stop_abs = stop.map(|d| start + d);
                let a = allowed(self, F);
                let valid = start.is_finite()
                    && stop_abs.is_none_or(|s| s.is_finite() && s >= *start)
                    && tol.is_none_or(|t| t.is_finite() && t > 0.0);
                let s = fmi2SetupExperiment(
                    self.c,
                    tol.is_some() as i32,
                    tol.unwrap_or(0.0),
                    *start,
                    stop_abs.is_some() as i32,
                    stop_abs.unwrap_or(0.0),
                );
                self.check(F, s, if a && valid { OK | WARNING } else { ERROR }, a)?;
                if s != Status::Error {
                    self.time = *start;
                    self.stop = stop_abs;
                }
            }
            Call::Enter => {
                const F: &str = "fmi2EnterInitializationMode";
                let a = allowed(self, F);
                let s = fmi2EnterInitializationMode(self.c);
                self.check(F, s, if a { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    self.st = St::InitializationMode;
                }
            }
            Call::Exit => {
                const F: &str = "fmi2ExitInitializationMode";
                let a = allowed(self, F);
                let s = fmi2ExitInitializationMode(self.c);
                let e = match (a, self.unknown) {
                    (false, _) => ERROR,
                    (true, false) => OK,
                    (true, true) => OK | ERROR,
                };
                self.check(F, s, e, a)?;
                if s == Status::Ok {
                    self.st = St::StepComplete;
                }
            }
            Call::Terminate => {
                const F: &str = "fmi2Terminate";
                let a = allowed(self, F);
                let s = fmi2Terminate(self.c);
                self.check(F, s, if a { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    self.st = St::Terminated;
                }
            }
            Call::Reset => {
                const F: &str = "fmi2Reset";
                let a = allowed(self, F);
                let s = fmi2Reset(self.c);
                self.check(F, s, if a { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    self.st = St::Instantiated;
                    self.time = 0.0;
                    self.stop = None;
                    self.unknown = false;
                }
            }
            Call::Logging { on, cats } => {
                const F: &str = "fmi2SetDebugLogging";
                let a = allowed(self, F);
                let names = category_names();
                let (ptrs, n, valid): (Vec<*const c_char>, usize, bool) = match cats {
                    Cats::All => (vec![], 0, true),
                    Cats::Some(m) => {
                        let p: Vec<*const c_char> = names
                            .iter()
                            .enumerate()
                            .filter(|(i, _)| m & (1 << i) != 0)
                            .map(|(_, c)| c.as_ptr())
                            .collect();
                        let n = p.len();
                        (p, n, true)
                    }
                    Cats::Unknown => (vec![c"logNoSuchThing".as_ptr()], 1, false),
                    Cats::NullEntry => (vec![names[0].as_ptr(), std::ptr::null()], 2, false),
                    Cats::NullArray => (vec![], 2, false),
                };
                let p = if matches!(cats, Cats::NullArray) || ptrs.is_empty() {
                    std::ptr::null()
                } else {
                    ptrs.as_ptr()
                };
                let s = unsafe { fmi2SetDebugLogging(self.c, *on as i32, n, p) };
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
            }
            Call::Get { ty, vrs, arrays } => self.get(*ty, vrs, *arrays)?,
            Call::Set { ty, items, arrays } => self.set(*ty, items, *arrays)?,
            Call::GetState(slot) => {
                const F: &str = "fmi2GetFMUstate";
                let a = allowed(self, F);
                let mut cell: FmuStatePtr = match slot {
                    Slot::Existing(r) => self.resolve(*r, local),
                    _ => std::ptr::null_mut(),
                };
                let before = cell;
                let target = self.live(before);
                let valid = match slot {
                    Slot::Fresh => true,
                    Slot::NullPtr => false,
                    Slot::Existing(_) => before.is_null() || target.is_some(),
                };
                let p: *mut FmuStatePtr = match slot {
                    Slot::NullPtr => std::ptr::null_mut(),
                    _ => &mut cell,
                };
                let s = unsafe { fmi2GetFMUstate(self.c, p) };
                let info = self.info();
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    ensure!(self, !cell.is_null(), "{F} returned OK and a NULL state");
                    if !before.is_null() {
                        ensure!(self, cell == before, "{F} moved an existing state");
                    }
                    self.add_state(cell, info);
                } else {
                    ensure!(self, cell == before, "{F} failed but changed *FMUstate");
                }
            }
            Call::SetState(r) => {
                const F: &str = "fmi2SetFMUstate";
                let a = allowed(self, F);
                let p = self.resolve(*r, local);
                let target = self.live(p);
                let s = fmi2SetFMUstate(self.c, p);
                self.check(F, s, if a && target.is_some() { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    inc(&counts().restores_ok);
                    self.restore(target.unwrap());
                }
            }
            Call::FreeState(slot) => {
                const F: &str = "fmi2FreeFMUstate";
                let a = allowed(self, F);
                let mut cell: FmuStatePtr = match slot {
                    Slot::Existing(r) => self.resolve(*r, local),
                    _ => std::ptr::null_mut(),
                };
                let before = cell;
                let valid = match slot {
                    Slot::Fresh => true,
                    Slot::NullPtr => false,
                    Slot::Existing(_) => before.is_null() || self.live(before).is_some(),
                };
                let p: *mut FmuStatePtr = match slot {
                    Slot::NullPtr => std::ptr::null_mut(),
                    _ => &mut cell,
                };
                let s = unsafe { fmi2FreeFMUstate(self.c, p) };
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    ensure!(
                        self,
                        cell.is_null(),
                        "{F} returned OK but left *FMUstate non-NULL"
                    );
                    self.kill_state(before);
                } else {
                    ensure!(self, cell == before, "{F} failed but changed *FMUstate");
                }
            }
            Call::StateSize(r, null) => {
                const F: &str = "fmi2SerializedFMUstateSize";
                let a = allowed(self, F);
                let p = self.resolve(*r, local);
                let valid = !null && self.live(p).is_some();
                let mut n = 0usize;
                let np: *mut usize = if *null { std::ptr::null_mut() } else { &mut n };
                let s = unsafe { fmi2SerializedFMUstateSize(self.c, p, np) };
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    ensure!(self, n > 16 && n < 1 << 24, "{F}: implausible size {n}");
                }
            }
            Call::Serialize(r, buf) => {
                const F: &str = "fmi2SerializeFMUstate";
                let a = allowed(self, F);
                let p = self.resolve(*r, local);
                let target = self.live(p);
                // The size, asked of a fresh instance so that this instance's state is untouched.
                let need = match target {
                    Some(_) if a => {
                        let mut n = 0usize;
                        let s = unsafe { fmi2SerializedFMUstateSize(self.c, p, &mut n) };
                        self.check("fmi2SerializedFMUstateSize", s, OK, true)?;
                        n
                    }
                    _ => 4096,
                };
                let size = match buf {
                    Buf::Exact | Buf::Null => need,
                    Buf::Bigger => need + 17,
                    Buf::Smaller => need.saturating_sub(1),
                };
                let mut bytes = vec![0u8; size.max(1)];
                let bp = if matches!(buf, Buf::Null) {
                    std::ptr::null_mut()
                } else {
                    bytes.as_mut_ptr() as *mut c_char
                };
                let valid = target.is_some() && !matches!(buf, Buf::Smaller | Buf::Null);
                let s = unsafe { fmi2SerializeFMUstate(self.c, p, bp, size) };
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    bytes.truncate(need);
                    if self.blobs.len() < 16 {
                        self.blobs.push((bytes, target.unwrap()));
                    } else {
                        let k = self.blobs.len() - 1;
                        self.blobs[k] = (bytes, target.unwrap());
                    }
                }
            }
            Call::Deserialize(b, slot) => self.deserialize(b, *slot, local)?,
            Call::DirDeriv => {
                const F: &str = "fmi2GetDirectionalDerivative";
                let a = allowed(self, F);
                let (u, k, dv) = ([vr::BODY_ACC], [vr::ZR_FRONT], [1.0]);
                let mut out = [0.0];
                let s = fmi2GetDirectionalDerivative(
                    self.c,
                    u.as_ptr(),
                    1,
                    k.as_ptr(),
                    1,
                    dv.as_ptr(),
                    out.as_mut_ptr(),
                );
                // providesDirectionalDerivative = false: an error even where the state allows it.
                self.check(F, s, ERROR, a)?;
            }
            Call::OutDeriv => {
                const F: &str = "fmi2GetRealOutputDerivatives";
                let a = allowed(self, F);
                let (v, o) = ([vr::BODY_ACC], [1]);
                let mut out = [0.0];
                let s = fmi2GetRealOutputDerivatives(
                    self.c,
                    v.as_ptr(),
                    1,
                    o.as_ptr(),
                    out.as_mut_ptr(),
                );
                // maxOutputDerivativeOrder = 0: an error even where the state allows it.
                self.check(F, s, ERROR, a)?;
            }
            Call::InDeriv { items, arrays } => {
                const F: &str = "fmi2SetRealInputDerivatives";
                let a = allowed(self, F);
                let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
                let ord: Vec<i32> = items.iter().map(|i| i.1).collect();
                let val: Vec<f64> = items.iter().map(|i| i.2).collect();
                let n = items.len();
                let null_ok = n == 0 || matches!(arrays, Arrays::Given);
                let valid = null_ok
                    && items.iter().all(|(r, o, x)| {
                        var_of(FmiType::Real, *r).is_some_and(|v| v.causality == Causality::Input)
                            && *o == 1
                            && x.is_finite()
                    });
                let vp = if matches!(arrays, Arrays::NullVr) {
                    std::ptr::null()
                } else {
                    vrs.as_ptr()
                };
                let xp = if matches!(arrays, Arrays::NullValue) {
                    std::ptr::null()
                } else {
                    val.as_ptr()
                };
                let s = unsafe { fmi2SetRealInputDerivatives(self.c, vp, n, ord.as_ptr(), xp) };
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
                if s == Status::Ok && items.iter().any(|i| i.2 != 0.0) {
                    // A ramp on the inputs: an external road can be driven anywhere by it.
                    self.unknown = true;
                }
            }
            Call::Step { t, h } => {
                const F: &str = "fmi2DoStep";
                let a = allowed(self, F);
                let tc = match t {
                    TPick::Exact => self.time,
                    TPick::Off(d) => self.time + d,
                };
                let t_end = tc + h;
                let mut e = if !a
                    || !h.is_finite()
                    || *h <= 0.0
                    || tc != self.time
                    || !tc.is_finite()
                    || t_end == tc
                    || *h >= 1e100
                {
                    ERROR
                } else {
                    match self.stop {
                        Some(stop) if (t_end - stop).abs() <= 1e-9 * (1.0 + stop.abs()) => {
                            OK | ERROR
                        }
                        Some(stop) if t_end > stop => ERROR,
                        _ => OK,
                    }
                };
                if e & OK != 0 && self.unknown {
                    e |= ERROR;
                }
                let s = fmi2DoStep(self.c, tc, *h, (h.to_bits() & 1) as i32);
                self.check(F, s, e, a)?;
                if s == Status::Ok {
                    inc(&counts().steps_ok);
                    self.time = t_end;
                    self.st = St::StepComplete;
                }
            }
            Call::Cancel => {
                const F: &str = "fmi2CancelStep";
                let a = allowed(self, F);
                let s = fmi2CancelStep(self.c);
                self.check(F, s, if a { OK } else { ERROR }, a)?;
            }
            Call::Status { f, kind, null } => self.status(*f, *kind, *null)?,
            Call::Free => {
                if self.alive {
                    let frees = FREES.with(Cell::get);
                    unsafe { fmi2FreeInstance(self.c) };
                    ensure!(
                        self,
                        FREES.with(Cell::get) == frees + 1,
                        "fmi2FreeInstance did not give the instance's memory back through freeMemory"
                    );
                    self.alive = false;
                    self.st = St::StartEnd;
                    self.stale.push(self.c);
                    for t in &mut self.states {
                        t.live = false;
                    }
                } else {
                    // A second free, or a free of a stale handle: ignored.
                    unsafe { fmi2FreeInstance(self.c) };
                }
                inc(&counts().calls);
                let lines = self.lines();
                ensure!(
                    self,
                    lines.iter().all(|l| !l.starts_with("[3]")),
                    "free logged {lines:?}"
                );
            }
            Call::Reinstantiate(p) => {
                if self.alive {
                    return Ok(());
                }
                const F: &str = "fmi2Instantiate";
                let sink = new_sink();
                let allocs = ALLOCS.with(Cell::get);
                let frees = FREES.with(Cell::get);
                let c = instantiate(p, &sink);
                inc(&counts().calls);
                let valid = p.name == 0
                    && p.guid == 0
                    && p.ty == CO_SIMULATION
                    && matches!(p.cb, CbPick::Normal | CbPick::NullLogger);
                let lines = std::mem::take(&mut *sink.lock().unwrap());
                ensure!(
                    self,
                    c.is_null() != valid,
                    "{F}({p:?}) returned {c:?}: {lines:?}"
                );
                if c.is_null() {
                    ensure!(
                        self,
                        ALLOCS.with(Cell::get) - allocs == FREES.with(Cell::get) - frees,
                        "a refused {F} kept memory"
                    );
                    if matches!(
                        p.cb,
                        CbPick::Normal | CbPick::AllocNull | CbPick::NoAllocFn | CbPick::NoFreeFn
                    ) {
                        ensure!(
                            self,
                            lines.iter().any(|l| l.starts_with("[3]") && l.contains(F)),
                            "a refused {F}({p:?}) did not say why: {lines:?}"
                        );
                    }
                    return Ok(());
                }
                inc(&counts().instantiations);
                ensure!(
                    self,
                    !self.stale.contains(&c),
                    "{F} handed out a stale handle again"
                );
                self.c = c;
                self.sink = sink;
                self.has_logger = matches!(p.cb, CbPick::Normal);
                self.alive = true;
                self.st = St::Instantiated;
                self.time = 0.0;
                self.stop = None;
                self.unknown = false;
            }
            Call::Bogus { which, f } => {
                inc(&counts().bogus_calls);
                inc(&counts().calls);
                let c = if *which % 4 == 0 && !self.stale.is_empty() {
                    self.stale[*which as usize % self.stale.len()]
                } else {
                    bogus_ptr(*which, local)
                };
                let mut out = [0.0];
                let mut st: FmuStatePtr = std::ptr::null_mut();
                let s = match f % 8 {
                    0 => fmi2DoStep(c, self.time, 0.01, 1),
                    1 => unsafe { fmi2GetReal(c, [vr::BODY_ACC].as_ptr(), 1, out.as_mut_ptr()) },
                    2 => unsafe { fmi2SetReal(c, [vr::C1].as_ptr(), 1, [1.0].as_ptr()) },
                    3 => fmi2Reset(c),
                    4 => unsafe { fmi2GetFMUstate(c, &mut st) },
                    5 => fmi2SetFMUstate(c, self.other.state),
                    6 => fmi2Terminate(c),
                    _ => {
                        unsafe { fmi2FreeInstance(c) };
                        Status::Error
                    }
                };
                ensure!(
                    self,
                    s == Status::Error,
                    "a call on bogus component {c:?} returned {s:?}"
                );
                ensure!(
                    self,
                    st.is_null(),
                    "fmi2GetFMUstate on a bogus component wrote a state"
                );
                let lines = self.lines();
                ensure!(
                    self,
                    lines.is_empty(),
                    "a call on a bogus component logged to a live instance: {lines:?}"
                );
            }
        }
        Ok(())
    }

    fn get(&mut self, ty: Ty, sel: &[VrSel], arrays: Arrays) -> Result<(), TestCaseError> {
        let (f, fty) = match ty {
            Ty::Real => ("fmi2GetReal", FmiType::Real),
            Ty::Integer => ("fmi2GetInteger", FmiType::Integer),
            Ty::Boolean => ("fmi2GetBoolean", FmiType::Boolean),
            Ty::String => ("fmi2GetString", FmiType::String),
        };
        let vrs: Vec<u32> = sel.iter().map(|s| resolve_vr(*s, fty, false)).collect();
        let vrs = &vrs[..];
        let a = self.alive && std_allows(f, self.st);
        let n = vrs.len();
        let null_ok = n == 0 || matches!(arrays, Arrays::Given);
        let found: Vec<Option<&VarInfo>> = vrs.iter().map(|r| var_of(fty, *r)).collect();
        let valid = null_ok && found.iter().all(Option::is_some);
        let computed = found.iter().flatten().any(|v| {
            matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            )
        });
        let mut e = if a && valid { OK } else { ERROR };
        if e == OK && self.unknown && computed {
            e |= ERROR;
        }
        let vp = if matches!(arrays, Arrays::NullVr) {
            std::ptr::null()
        } else {
            vrs.as_ptr()
        };
        macro_rules! call {
            ($fun:ident, $init:expr) => {{
                let mut out = vec![$init; n];
                let op = if matches!(arrays, Arrays::NullValue) {
                    std::ptr::null_mut()
                } else {
                    out.as_mut_ptr()
                };
                let s = unsafe { $fun(self.c, vp, n, op) };
                (s, out)
            }};
        }
        match ty {
            Ty::Real => {
                let (s, out) = call!(fmi2GetReal, f64::NAN);
                self.check(f, s, e, a)?;
                if s == Status::Ok {
                    inc(&counts().values_checked);
                    ensure!(
                        self,
                        out.iter().all(|x| x.is_finite()),
                        "{f}({vrs:?}) returned OK with {out:?}"
                    );
                }
            }
            Ty::Integer => {
                let (s, _) = call!(fmi2GetInteger, i32::MIN);
                self.check(f, s, e, a)?;
            }
            Ty::Boolean => {
                let (s, out) = call!(fmi2GetBoolean, 7);
                self.check(f, s, e, a)?;
                if s == Status::Ok {
                    ensure!(self, out.iter().all(|b| *b == 0 || *b == 1), "{f}: {out:?}");
                }
            }
            Ty::String => {
                let (s, out) = call!(fmi2GetString, std::ptr::null());
                self.check(f, s, e, a)?;
                if s == Status::Ok {
                    for p in out {
                        ensure!(self, !p.is_null(), "{f} returned OK and a NULL string");
                        let t = unsafe { CStr::from_ptr(p) };
                        ensure!(self, t.to_str().is_ok(), "{f}: not UTF-8");
                    }
                }
            }
        }
        Ok(())
    }

    fn set(
        &mut self,
        ty: Ty,
        sel: &[(VrSel, u8, u8)],
        arrays: Arrays,
    ) -> Result<(), TestCaseError> {
        let (f, fty) = match ty {
            Ty::Real => ("fmi2SetReal", FmiType::Real),
            Ty::Integer => ("fmi2SetInteger", FmiType::Integer),
            Ty::Boolean => ("fmi2SetBoolean", FmiType::Boolean),
            Ty::String => ("fmi2SetString", FmiType::String),
        };
        let items: Vec<(u32, u8, u8)> = sel
            .iter()
            .map(|(s, c, i)| (resolve_vr(*s, fty, true), *c, *i))
            .collect();
        let items = &items[..];
        let a = self.alive && std_allows(f, self.st);
        let n = items.len();
        let null_ok = n == 0 || matches!(arrays, Arrays::Given);
        let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
        let mut valid = null_ok;
        let mut open = false;
        let mut safe = true;
        let mut reals = Vec::new();
        let mut ints = Vec::new();
        for (r, class, idx) in items {
            let v = var_of(fty, *r);
            let ok_here = match v {
                None => Some(false),
                Some(v) => std_settable(v, self.st),
            };
            match ok_here {
                Some(false) => valid = false,
                None => open = true,
                Some(true) => {}
            }
            match ty {
                Ty::Real => {
                    let (x, s) = real_value(v, *class, *idx);
                    if v.is_some_and(|v| !table_real_ok(v, x)) {
                        valid = false;
                    }
                    safe &= s;
                    reals.push(x);
                }
                Ty::Integer => {
                    let (x, s) = int_value(v, *class, *idx);
                    if v.is_some_and(|v| !table_int_ok(v, x)) {
                        valid = false;
                    }
                    safe &= s;
                    ints.push(x);
                }
                Ty::Boolean => {
                    let (x, s) = bool_value(v, *class, *idx);
                    if x != 0 && x != 1 {
                        valid = false;
                    }
                    safe &= s;
                    ints.push(x);
                }
                // Every String of this FMU is a constant: refused by std_settable.
                Ty::String => {}
            }
        }
        let mut e = if a && valid { OK } else { ERROR };
        if e == OK && open {
            e |= ERROR;
        }
        if e & OK != 0 && self.unknown && self.st == St::StepComplete {
            // A tunable change re-checks the integrator's stability.
            e |= ERROR;
        }
        let vp = if matches!(arrays, Arrays::NullVr) {
            std::ptr::null()
        } else {
            vrs.as_ptr()
        };
        let nullv = matches!(arrays, Arrays::NullValue);
        let strings = [c"x".as_ptr(), std::ptr::null(), c"".as_ptr(), c"y".as_ptr()];
        let s = unsafe {
            match ty {
                Ty::Real => fmi2SetReal(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        reals.as_ptr()
                    },
                ),
                Ty::Integer => fmi2SetInteger(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        ints.as_ptr()
                    },
                ),
                Ty::Boolean => fmi2SetBoolean(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        ints.as_ptr()
                    },
                ),
                Ty::String => fmi2SetString(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        strings.as_ptr()
                    },
                ),
            }
        };
        self.check(f, s, e, a)?;
        if s == Status::Ok && !safe {
            self.unknown = true;
        }
        Ok(())
    }

    fn deserialize(
        &mut self,
        b: &BlobPick,
        slot: Slot,
        local: *mut c_void,
    ) -> Result<(), TestCaseError> {
        const F: &str = "fmi2DeSerializeFMUstate";
        let a = self.alive && std_allows(F, self.st);
        let own = |w: &World, i: u8| -> Option<(Vec<u8>, Info)> {
            (!w.blobs.is_empty()).then(|| w.blobs[i as usize % w.blobs.len()].clone())
        };
        let (bytes, info, null): (Vec<u8>, Option<Info>, Option<usize>) = match b {
            BlobPick::Own(i) => match own(self, *i) {
                Some((b, i)) => (b, Some(i), None),
                None => (self.other.blob.clone(), Some(self.other.info), None),
            },
            BlobPick::Foreign => (self.other.blob.clone(), Some(self.other.info), None),
            BlobPick::Mutated(i, m) => {
                let (mut b, _) =
                    own(self, *i).unwrap_or((self.other.blob.clone(), self.other.info));
                let n = b.len();
                match m {
                    Mutation::Truncate(k) => b.truncate(*k as usize % n),
                    Mutation::Flip(k, bitn) => b[*k as usize % n] ^= 1 << bitn,
                    Mutation::Append(x) => b.extend_from_slice(x),
                    Mutation::Byte(k, x) => {
                        let k = *k as usize % n;
                        b[k] = if b[k] == *x { x ^ 0x5a } else { *x };
                    }
                }
                (b, None, None)
            }
            BlobPick::Garbage(g) => (g.clone(), None, None),
            BlobPick::Empty => (vec![], None, None),
            BlobPick::Null(n) => (vec![], None, Some(*n)),
        };
        let mut cell: FmuStatePtr = match slot {
            Slot::Existing(r) => self.resolve(r, local),
            _ => std::ptr::null_mut(),
        };
        let before = cell;
        let slot_ok = match slot {
            Slot::Fresh => true,
            Slot::NullPtr => false,
            Slot::Existing(_) => before.is_null() || self.live(before).is_some(),
        };
        let valid = info.is_some() && slot_ok;
        let p: *mut FmuStatePtr = match slot {
            Slot::NullPtr => std::ptr::null_mut(),
            _ => &mut cell,
        };
        let (bp, size) = match null {
            Some(n) => (std::ptr::null(), n),
            None => (bytes.as_ptr() as *const c_char, bytes.len()),
        };
        let s = unsafe { fmi2DeSerializeFMUstate(self.c, bp, size, p) };
        let mut e = if a && valid { OK } else { ERROR };
        if e == OK && s == Status::Error && !known_bugs() {
            // BUG-5 in ROBUSTNESS.md: a state serialized shortly after startTime + t_settle can
            // carry a slightly negative running sum of squares, which the deserializer refuses
            // (`robust_deserialize::bug_own_state_just_after_t_settle_is_refused`).
            let bug5 = self
                .sink
                .lock()
                .unwrap()
                .iter()
                .any(|l| l.contains("the RMS accumulator is inconsistent"));
            if bug5 {
                inc(&counts().known_bug5);
                e |= ERROR;
            }
        }
        self.check(F, s, e, a)?;
        if s == Status::Ok {
            inc(&counts().deserialized_ok);
            ensure!(self, !cell.is_null(), "{F} returned OK and a NULL state");
            self.add_state(cell, info.unwrap());
        } else {
            if a && info.is_none() {
                inc(&counts().corrupt_refused);
            }
            ensure!(self, cell == before, "{F} failed but changed *FMUstate");
        }
        Ok(())
    }

    fn status(&mut self, which: StatusFn, kind: c_int, null: bool) -> Result<(), TestCaseError> {
        let f = match which {
            StatusFn::Status => "fmi2GetStatus",
            StatusFn::Real => "fmi2GetRealStatus",
            StatusFn::Integer => "fmi2GetIntegerStatus",
            StatusFn::Boolean => "fmi2GetBooleanStatus",
            StatusFn::String => "fmi2GetStringStatus",
        };
        let a = self.alive && std_allows(f, self.st);
        // The kinds each function is defined for (fmi2StatusKind: 0 DoStepStatus, 1 PendingStatus,
        // 2 LastSuccessfulTime, 3 Terminated). DoStepStatus and PendingStatus are only defined
        // after fmi2DoStep returned fmi2Pending, which this FMU (canRunAsynchronuously = false)
        // never does: the standard answers such a request with fmi2Discard ("the slave is not able
        // to return the required status information"); an fmi2Error is tolerated here and noted
        // in ROBUSTNESS.md. A kind the function does not take is an invalid argument.
        let answerable = match which {
            StatusFn::Real => kind == 2,
            StatusFn::Boolean => kind == 3,
            _ => false,
        };
        let e = if !a || null {
            ERROR
        } else if answerable {
            OK
        } else {
            DISCARD | ERROR
        };
        let mut rv = f64::NAN;
        let mut bv: i32 = 7;
        let mut sv = Status::Fatal;
        let mut iv: i32 = 0;
        let mut strv: *const c_char = std::ptr::null();
        let s = unsafe {
            match which {
                StatusFn::Status => fmi2GetStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut sv },
                ),
                StatusFn::Real => fmi2GetRealStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut rv },
                ),
                StatusFn::Integer => fmi2GetIntegerStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut iv },
                ),
                StatusFn::Boolean => fmi2GetBooleanStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut bv },
                ),
                StatusFn::String => fmi2GetStringStatus(
                    self.c,
                    kind,
                    if null {
                        std::ptr::null_mut()
                    } else {
                        &mut strv
                    },
                ),
            }
        };
        let _ = (iv, strv, sv);
        self.check(f, s, e, a)?;
        if s == Status::Ok {
            match which {
                StatusFn::Real => {
                    ensure!(self, rv.is_finite(), "{f}: {rv}");
                    if !self.unknown {
                        ensure!(
                            self,
                            (rv - self.time).abs() <= 1e-9 * (1.0 + self.time.abs()),
                            "{f}: last successful time {rv}, but the FMU is at t = {}",
                            self.time
                        );
                    }
                }
                StatusFn::Boolean => ensure!(self, bv == 0, "{f}(fmi2Terminated) = {bv}"),
                _ => {}
            }
        }
        Ok(())
    }

    /// A call that the standard allows in the model's state, with valid arguments.
    fn guided(&self, k: u32) -> Call {
        let pick = |n: u32| (k >> 8) % n.max(1);
        let idx = |r: u32| VrSel::Any(vars().iter().position(|v| v.vr == r).unwrap() as u16);
        let live: Vec<u8> = (0..self.states.len())
            .filter(|&i| self.states[i].live)
            .map(|i| i as u8)
            .collect();
        let own_live = || SRef::Own(live[pick(live.len() as u32) as usize]);
        let params: Vec<&VarInfo> = vars()
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .collect();
        let set_param = || {
            let v = params[pick(params.len() as u32) as usize];
            let ty = match v.kind.fmi_type() {
                FmiType::Real => Ty::Real,
                FmiType::Integer => Ty::Integer,
                FmiType::Boolean => Ty::Boolean,
                FmiType::String => Ty::String,
            };
            Call::Set {
                ty,
                items: vec![(idx(v.vr), (k >> 20) as u8 % 2, (k >> 24) as u8)],
                arrays: Arrays::Given,
            }
        };
        let tunables = [vr::B1, vr::B2, vr::C1, vr::C2, vr::ZR_FRONT, vr::ZR_REAR];
        let outputs = || Call::Get {
            ty: Ty::Real,
            vrs: (0..=(k >> 28) as u16)
                .map(|j| VrSel::Typed(((k >> 12) as u16).wrapping_add(j * 7)))
                .collect(),
            arrays: Arrays::Given,
        };
        if !self.alive {
            return Call::Reinstantiate(InstPick {
                name: 0,
                guid: 0,
                ty: CO_SIMULATION,
                resource: k & 1 == 0,
                cb: if k & 6 == 0 {
                    CbPick::NullLogger
                } else {
                    CbPick::Normal
                },
                logging: k & 8 == 0,
            });
        }
        let r = k % 100;
        match self.st {
            St::Instantiated => match r {
                0..=29 => Call::Setup {
                    tol: None,
                    start: [0.0, 1.5, -2.0][pick(3) as usize],
                    stop: if k & 0x100 == 0 { None } else { Some(1e3) },
                },
                30..=54 => set_param(),
                55..=84 => Call::Enter,
                85..=89 if !live.is_empty() => Call::SetState(own_live()),
                85..=94 => Call::GetState(Slot::Fresh),
                _ => Call::Logging {
                    on: k & 0x100 != 0,
                    cats: Cats::All,
                },
            },
            St::InitializationMode => match r {
                0..=19 => set_param(),
                20..=34 => outputs(),
                35..=89 => Call::Exit,
                _ => Call::GetState(Slot::Fresh),
            },
            St::StepComplete => match r {
                0..=49 => {
                    let h = [0.01, 0.05, 0.1, 0.005, 0.0173, 0.5][pick(6) as usize];
                    let h = match self.stop {
                        Some(stop) if self.time + h > stop => stop - self.time,
                        _ => h,
                    };
                    if h > 1e-9 {
                        Call::Step { t: TPick::Exact, h }
                    } else {
                        Call::Terminate
                    }
                }
                50..=59 => outputs(),
                60..=65 => Call::Set {
                    ty: Ty::Real,
                    items: vec![(idx(tunables[pick(6) as usize]), 1, (k >> 24) as u8)],
                    arrays: Arrays::Given,
                },
                66..=71 => Call::GetState(if live.is_empty() || k & 0x100 == 0 {
                    Slot::Fresh
                } else {
                    Slot::Existing(own_live())
                }),
                72..=77 if !live.is_empty() => Call::SetState(own_live()),
                78..=81 if !live.is_empty() => Call::Serialize(own_live(), Buf::Exact),
                82..=85 if !self.blobs.is_empty() => {
                    Call::Deserialize(BlobPick::Own(pick(256) as u8), Slot::Fresh)
                }
                86..=88 if live.len() > 2 => Call::FreeState(Slot::Existing(own_live())),
                89..=92 => Call::Status {
                    f: if k & 0x100 == 0 {
                        StatusFn::Real
                    } else {
                        StatusFn::Boolean
                    },
                    kind: if k & 0x100 == 0 { 2 } else { 3 },
                    null: false,
                },
                93..=94 => Call::InDeriv {
                    items: vec![(vr::ZR_FRONT, 1, 0.0)],
                    arrays: Arrays::Given,
                },
                95 => Call::Terminate,
                _ => outputs(),
            },
            St::Error | St::Terminated => match r {
                0..=49 if !live.is_empty() => Call::SetState(own_live()),
                0..=64 => Call::Reset,
                65..=84 => outputs(),
                85..=94 => Call::GetState(Slot::Fresh),
                _ => Call::Free,
            },
            _ => Call::Reset,
        }
    }

    /// After a sequence: a live instance must reset, initialize and step.
    fn recover(&mut self) -> Result<(), TestCaseError> {
        if !self.alive {
            return Ok(());
        }
        self.trace.push("-- recovery --".into());
        for c in [
            Call::Reset,
            Call::Setup {
                tol: None,
                start: 0.0,
                stop: None,
            },
            Call::Enter,
            Call::Exit,
            Call::Step {
                t: TPick::Exact,
                h: 0.05,
            },
            Call::Get {
                ty: Ty::Real,
                vrs: (0..vars().len())
                    .filter(|&i| {
                        vars()[i].causality == Causality::Output
                            && vars()[i].kind.fmi_type() == FmiType::Real
                    })
                    .map(|i| VrSel::Any(i as u16))
                    .collect(),
                arrays: Arrays::Given,
            },
        ] {
            self.exec(&c)?;
        }
        ensure!(
            self,
            self.st == St::StepComplete,
            "the instance did not recover: {:?}",
            self.st
        );
        inc(&counts().recoveries);
        Ok(())
    }
}

impl Drop for World {
    fn drop(&mut self) {
        if self.alive {
            unsafe { fmi2FreeInstance(self.c) };
        }
    }
}

fn describe(mask: u8) -> String {
    let mut v = Vec::new();
    for (b, n) in [
        (OK, "OK"),
        (WARNING, "Warning"),
        (DISCARD, "Discard"),
        (ERROR, "Error"),
    ] {
        if mask & b != 0 {
            v.push(n);
        }
    }
    v.join("|")
}

fn run_sequence(
    init: bool,
    logging: bool,
    chaos: u8,
    calls: &[Element],
) -> Result<(), TestCaseError> {
    let allocs = ALLOCS.with(Cell::get);
    let frees = FREES.with(Cell::get);
    {
        let mut w = World::new(logging);
        inc(&counts().sequences);
        if init {
            for c in [
                Call::Setup {
                    tol: None,
                    start: 0.0,
                    stop: None,
                },
                Call::Enter,
                Call::Exit,
            ] {
                w.exec(&c)?;
            }
        }
        for (roll, c, seed) in calls {
            if roll < &chaos {
                w.exec(c)?;
            } else {
                inc(&counts().guided);
                let g = w.guided(*seed);
                w.exec(&g)?;
            }
        }
        w.recover()?;
    }
    let (a, f) = (
        ALLOCS.with(Cell::get) - allocs,
        FREES.with(Cell::get) - frees,
    );
    prop_assert_eq!(
        a,
        f,
        "allocateMemory called {} times, freeMemory {} times",
        a,
        f
    );
    Ok(())
}

fn env_cases(default: u32) -> u32 {
    std::env::var("HPIS_ROBUST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn runner(cases: u32) -> (TestRunner, String) {
    let seed_text = std::env::var("HPIS_ROBUST_SEED").unwrap_or_else(|_| "20240215".into());
    let seed: u64 = if seed_text == "random" {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64
    } else {
        seed_text
            .parse()
            .expect("HPIS_ROBUST_SEED: a number or `random`")
    };
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    (
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes)),
        seed.to_string(),
    )
}

#[test]
fn random_call_sequences_follow_the_standard() {
    starts();
    let cases = env_cases(256);
    let (mut runner, seed) = runner(cases);
    let t0 = std::time::Instant::now();
    let result = runner.run(&sequence(), |(init, logging, chaos, calls)| {
        // A watchdog: a hang fails the test with its sequence instead of stalling CI.
        let (tx, rx) = std::sync::mpsc::channel();
        let job = (init, logging, chaos, calls.clone());
        std::thread::spawn(move || {
            let (init, logging, chaos, calls) = job;
            let _ = tx.send(run_sequence(init, logging, chaos, &calls));
        });
        match rx.recv_timeout(std::time::Duration::from_secs(60)) {
            Ok(r) => r,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => Err(TestCaseError::fail(
                format!("the sequence panicked in the test's master: {calls:?}"),
            )),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(TestCaseError::fail(format!(
                "no answer within 60 s (a hang): {calls:?}"
            ))),
        }
    });
    let c = counts();
    let summary = format!(
        "robust_sequences: seed {seed}, {cases} cases: {} sequences run (with shrinking), {} calls \
         ({} forbidden by the state machine and refused, {} on freed instances, {} on bogus \
         components), {} OK / {} Error / {} Discard, {} with more than one permitted answer; \
         {} value reads checked finite, {} steps, {} FMU-state restores, {} deserializations \
         accepted, {} corrupted byte strings refused, {} instantiations, {} recoveries; {} of the calls were picked as a well-behaved master's; known BUG-5 hit {} times; {:.1} s",
        c.sequences.load(Relaxed),
        c.calls.load(Relaxed),
        c.forbidden.load(Relaxed),
        c.dead_calls.load(Relaxed),
        c.bogus_calls.load(Relaxed),
        c.ok.load(Relaxed),
        c.error.load(Relaxed),
        c.discard.load(Relaxed),
        c.either.load(Relaxed),
        c.values_checked.load(Relaxed),
        c.steps_ok.load(Relaxed),
        c.restores_ok.load(Relaxed),
        c.deserialized_ok.load(Relaxed),
        c.corrupt_refused.load(Relaxed),
        c.instantiations.load(Relaxed),
        c.recoveries.load(Relaxed),
        c.guided.load(Relaxed),
        c.known_bug5.load(Relaxed),
        t0.elapsed().as_secs_f64()
    );
    println!("{summary}");
    for (k, n) in histogram().lock().unwrap().iter() {
        println!("  {k} {n}");
    }
    let _ = std::fs::write(
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("robust_sequences.txt"),
        format!("{summary}\n"),
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// The values the sequences treat as safe really are: each alone, and the tunables also while
/// stepping, in every layout.
#[test]
fn vetted_values_keep_the_model_healthy() {
    let outputs: Vec<u32> = vars()
        .iter()
        .filter(|v| v.causality == Causality::Output && v.kind.fmi_type() == FmiType::Real)
        .map(|v| v.vr)
        .collect();
    let healthy = |f: &common::Fmu, what: &str| {
        assert_eq!(
            f.run(f_time(f), f_time(f) + 1.0, 0.05),
            Status::Ok,
            "{what}: {:?}",
            f.take_log()
        );
        let y = f
            .get_real(&outputs)
            .unwrap_or_else(|s| panic!("{what}: {s:?} {:?}", f.take_log()));
        assert!(y.iter().all(|x| x.is_finite()), "{what}: {y:?}");
    };
    for (road, layout) in [(1, 1), (1, 2), (1, 3), (2, 1), (2, 2), (2, 3)] {
        for v in vars() {
            let mut cases: Vec<Val> = Vec::new();
            match (v.kind.fmi_type(), starts().get(&v.vr)) {
                (FmiType::Real, Some(Val::R(s))) => {
                    cases.extend(real_alts(v.vr, *s).into_iter().map(Val::R))
                }
                (FmiType::Integer, Some(Val::I(_))) => {
                    cases.extend(int_alts(v.vr).into_iter().map(Val::I))
                }
                (FmiType::Boolean, Some(Val::B(b))) => cases.push(Val::B(1 - b)),
                _ => {}
            }
            for x in cases {
                let what = format!("road_source {road}, layout {layout}, {} = {x:?}", v.name);
                let f = common::Fmu::new("vet");
                assert_eq!(
                    f.set_integer(&[vr::LAYOUT, vr::ROAD_SOURCE], &[layout, road]),
                    Status::Ok
                );
                assert_eq!(f.setup(0.0, None), Status::Ok);
                assert_eq!(f.enter(), Status::Ok);
                let s = match x {
                    Val::R(x) => f.set_real(&[v.vr], &[x]),
                    Val::I(x) => f.set_integer(&[v.vr], &[x]),
                    Val::B(x) => f.set_boolean(&[v.vr], &[x]),
                };
                assert_eq!(s, Status::Ok, "{what}: {:?}", f.take_log());
                assert_eq!(f.exit(), Status::Ok, "{what}: {:?}", f.take_log());
                healthy(&f, &what);
                if v.variability == Variability::Tunable || v.causality == Causality::Input {
                    let g = common::Fmu::new("vet-stepping");
                    assert_eq!(
                        g.set_integer(&[vr::LAYOUT, vr::ROAD_SOURCE], &[layout, road]),
                        Status::Ok
                    );
                    g.init();
                    assert_eq!(g.run(0.0, 0.5, 0.05), Status::Ok);
                    let Val::R(x) = x else { unreachable!() };
                    assert_eq!(
                        g.set_real(&[v.vr], &[x]),
                        Status::Ok,
                        "{what} while stepping: {:?}",
                        g.take_log()
                    );
                    healthy(&g, &format!("{what} while stepping"));
                }
            }
        }
    }
}

/// The current time of an initialized test instance (via fmi2LastSuccessfulTime).
fn f_time(f: &common::Fmu) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, hpis::fmi2::types::LAST_SUCCESSFUL_TIME, &mut t) },
        Status::Ok
    );
    t
}

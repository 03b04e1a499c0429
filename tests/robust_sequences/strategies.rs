//! The calls a sequence is made of, and the proptest strategies that draw them: every
//! function with valid and invalid arguments.

use super::*;

#[derive(Clone, Copy, Debug)]
pub(crate) enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

/// A value reference, resolved against the call's type when the call is made.
#[derive(Clone, Copy, Debug)]
pub(crate) enum VrSel {
    /// A variable of the call's type (for setters: a parameter or an input of it).
    Typed(u16),
    /// Any variable of the table (often the wrong type).
    Any(u16),
    /// None of the table's value references.
    Unknown(u8),
}

pub(crate) fn resolve_vr(sel: VrSel, fty: FmiType, for_set: bool) -> u32 {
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
pub(crate) enum Arrays {
    Given,
    NullVr,
    NullValue,
}

#[derive(Clone, Debug)]
pub(crate) enum Cats {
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
pub(crate) enum SRef {
    /// One this instance handed out (maybe freed since), by index.
    Own(u8),
    Null,
    Bogus(u8),
    /// A live state of the other instance.
    Foreign,
}

/// What `FMUstate*` points at for fmi2GetFMUstate / fmi2DeSerializeFMUstate / fmi2FreeFMUstate.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Slot {
    /// `*FMUstate == NULL`.
    Fresh,
    Existing(SRef),
    /// `FMUstate` itself NULL.
    NullPtr,
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Buf {
    Exact,
    Bigger,
    Smaller,
    Null,
}

#[derive(Clone, Debug)]
pub(crate) enum Mutation {
    Truncate(u16),
    Flip(u16, u8),
    Append(Vec<u8>),
    Byte(u16, u8),
}

#[derive(Clone, Debug)]
pub(crate) enum BlobPick {
    Own(u8),
    Foreign,
    Mutated(u8, Mutation),
    Garbage(Vec<u8>),
    Empty,
    Null(usize),
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum TPick {
    Exact,
    Off(f64),
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum StatusFn {
    Status,
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum CbPick {
    Normal,
    NullLogger,
    NullStruct,
    AllocNull,
    NoAllocFn,
    NoFreeFn,
}

#[derive(Clone, Debug)]
pub(crate) struct InstPick {
    pub(crate) name: u8,
    pub(crate) guid: u8,
    pub(crate) ty: c_int,
    pub(crate) resource: bool,
    pub(crate) cb: CbPick,
    pub(crate) logging: bool,
}

#[derive(Clone, Debug)]
pub(crate) enum Call {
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

pub(crate) fn vr_sel() -> impl Strategy<Value = VrSel> {
    prop_oneof![
        16 => any::<u16>().prop_map(VrSel::Typed),
        3 => any::<u16>().prop_map(VrSel::Any),
        1 => any::<u8>().prop_map(VrSel::Unknown),
    ]
}

pub(crate) fn vr_pick() -> impl Strategy<Value = u32> {
    let valid: Vec<u32> = vars().iter().map(|v| v.vr).collect();
    prop_oneof![
        9 => proptest::sample::select(valid),
        1 => proptest::sample::select(vec![0u32, 5, 99, 191, 9999, u32::MAX]),
    ]
}

pub(crate) fn ty() -> impl Strategy<Value = Ty> {
    prop_oneof![
        6 => Just(Ty::Real),
        2 => Just(Ty::Integer),
        1 => Just(Ty::Boolean),
        1 => Just(Ty::String),
    ]
}

pub(crate) fn arrays() -> impl Strategy<Value = Arrays> {
    prop_oneof![
        12 => Just(Arrays::Given),
        1 => Just(Arrays::NullVr),
        1 => Just(Arrays::NullValue),
    ]
}

pub(crate) fn sref() -> impl Strategy<Value = SRef> {
    prop_oneof![
        8 => any::<u8>().prop_map(SRef::Own),
        1 => Just(SRef::Null),
        1 => any::<u8>().prop_map(SRef::Bogus),
        1 => Just(SRef::Foreign),
    ]
}

pub(crate) fn slot() -> impl Strategy<Value = Slot> {
    prop_oneof![
        6 => Just(Slot::Fresh),
        3 => sref().prop_map(Slot::Existing),
        1 => Just(Slot::NullPtr),
    ]
}

pub(crate) fn blob() -> impl Strategy<Value = BlobPick> {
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

pub(crate) const STEP_SIZES: [f64; 16] = [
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

pub(crate) fn step() -> impl Strategy<Value = Call> {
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

pub(crate) fn inst_pick() -> impl Strategy<Value = InstPick> {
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
        prop_oneof![10 => Just(fmi2CoSimulation), 1 => Just(fmi2ModelExchange), 1 => Just(7)],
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

pub(crate) fn call() -> impl Strategy<Value = Call> {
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
pub(crate) type Element = (u8, Call, u32);

/// A sequence: usually after a valid initialization (so that the deep states are reached).
pub(crate) fn sequence() -> impl Strategy<Value = (bool, bool, u8, Vec<Element>)> {
    (
        prop_oneof![1 => Just(false), 2 => Just(true)],
        any::<bool>(),
        proptest::sample::select(vec![3u8, 10, 30, 100]),
        proptest::collection::vec((0u8..100, call(), any::<u32>()), 1..80),
    )
}

//! Random call sequences on Model Exchange instances of the FMU, checked against the
//! standard's Model Exchange state table (FMI 2.0.4, section 3.2.3), written here from the
//! standard, not from the adapter: every call answers as the standard says for its state and
//! arguments, a refused call is logged naming its function, nothing returns NaN, nothing is
//! fatal. Seeded by `HPIS_ROBUST_SEED` like the Co-Simulation sequences.

mod common;

use common::{MeInstance, seeded_runner};
use fmi2_test_master::sys;
use fmi2_test_master::{Status, status};
use hpis::fmi::{FUNCTIONS, ME_FUNCTIONS, vr};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError};

const NX: usize = hpis::sim::continuous::STATES;
const NZ: usize = hpis::sim::continuous::EVENT_INDICATORS;

/// The states of FMI 2.0 Model Exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
}

/// Whether the standard's Model Exchange table allows `f` in state `s`.
fn std_allows(f: &str, s: St) -> bool {
    use St::*;
    const ANY: &[St] = &[
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    const VALUES: &[St] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
        Error,
    ];
    let ok: &[St] = match f {
        "fmi2Reset" | "fmi2GetFMUstate" | "fmi2SetFMUstate" => ANY,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[InitializationMode],
        "fmi2Terminate" | "fmi2EnterEventMode" => &[EventMode, ContinuousTimeMode],
        "fmi2GetReal" | "fmi2GetContinuousStates" | "fmi2GetEventIndicators" => VALUES,
        "fmi2SetReal" => &[
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
        ],
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => &[EventMode],
        "fmi2CompletedIntegratorStep" | "fmi2SetContinuousStates" => &[ContinuousTimeMode],
        "fmi2SetTime" => &[EventMode, ContinuousTimeMode],
        "fmi2GetDerivatives" => &[EventMode, ContinuousTimeMode, Terminated, Error],
        "fmi2GetNominalsOfContinuousStates" => &[
            Instantiated,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ],
        // Co-Simulation only: never on a Model Exchange instance.
        "fmi2DoStep" => &[],
        other => panic!("not in the table: {other}"),
    };
    ok.contains(&s)
}

#[derive(Clone, Debug)]
enum Op {
    Setup,
    EnterInit,
    ExitInit,
    EnterEvent,
    NewDiscrete,
    EnterContinuous,
    SetTime(f64),
    /// The last states read, each moved by `noise` times its nominal; wrong length or a NaN.
    SetStates {
        noise: f64,
        short: bool,
        nan: bool,
    },
    GetStates,
    GetDerivatives {
        short: bool,
    },
    GetIndicators,
    GetNominals,
    Completed,
    GetOutputs,
    /// `b1`, a tunable parameter.
    SetTunable(f64),
    /// `zr_front`, a continuous input.
    SetInput(f64),
    /// `m3`, a fixed parameter.
    SetFixed(f64),
    DoStep,
    GetState,
    SetState(usize),
    Terminate,
    Reset,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        1 => Just(Op::Setup),
        1 => Just(Op::EnterInit),
        3 => Just(Op::ExitInit),
        3 => Just(Op::EnterEvent),
        3 => Just(Op::NewDiscrete),
        3 => Just(Op::EnterContinuous),
        4 => prop_oneof![0.0..5.0f64, -1.0..0.0f64, Just(f64::NAN)].prop_map(Op::SetTime),
        4 => (0.0..1e-3f64, prop::bool::weighted(0.1), prop::bool::weighted(0.1))
            .prop_map(|(noise, short, nan)| Op::SetStates { noise, short, nan }),
        3 => Just(Op::GetStates),
        4 => prop::bool::weighted(0.1).prop_map(|short| Op::GetDerivatives { short }),
        2 => Just(Op::GetIndicators),
        1 => Just(Op::GetNominals),
        3 => Just(Op::Completed),
        2 => Just(Op::GetOutputs),
        1 => prop_oneof![0.0..3000.0f64, Just(f64::NAN), Just(-5.0)].prop_map(Op::SetTunable),
        1 => (-0.05..0.05f64).prop_map(Op::SetInput),
        1 => (10000.0..11000.0f64).prop_map(Op::SetFixed),
        1 => Just(Op::DoStep),
        1 => Just(Op::GetState),
        1 => (0..4usize).prop_map(Op::SetState),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
    ]
}

/// One instance under test and the standard's view of it.
struct World {
    me: MeInstance,
    c: sys::fmi2Component,
    st: St,
    x: [f64; NX],
    nominal: [f64; NX],
    snapshots: Vec<(sys::fmi2FMUstate, St)>,
}

impl Drop for World {
    fn drop(&mut self) {
        for (s, _) in &mut self.snapshots {
            unsafe { (FUNCTIONS.fmi2FreeFMUstate)(self.c, s) };
        }
    }
}

fn finite(what: &str, v: &[f64]) -> Result<(), TestCaseError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(TestCaseError::fail(format!(
            "{what}[{i}] = {} with OK",
            v[i]
        ))),
    }
}

impl World {
    fn new() -> World {
        let me = MeInstance::new(c"me-sequence");
        World {
            c: me.c,
            me,
            st: St::Instantiated,
            x: [0.0; NX],
            nominal: [1.0; NX],
            snapshots: Vec::new(),
        }
    }

    /// The call `f` answered `got` where the standard expects `ok` (OK) or not (Error); `None`:
    /// the standard leaves it open. Tracks the state an answer leaves.
    fn check(&mut self, f: &str, ok: Option<bool>, got: i32) -> Result<bool, TestCaseError> {
        let got = status(got);
        let log = self.me.sink.take_log();
        if got == Status::Fatal {
            return Err(TestCaseError::fail(format!("{f}: Fatal {log:?}")));
        }
        let expected = ok.map(|ok| if ok { Status::Ok } else { Status::Error });
        if expected.is_some_and(|e| e != got) {
            return Err(TestCaseError::fail(format!(
                "{f} in {:?}: {got:?}, the standard says {expected:?}; log {log:?}",
                self.st
            )));
        }
        match got {
            Status::Ok => Ok(true),
            Status::Error => {
                if !log.iter().any(|l| l.contains(f)) {
                    return Err(TestCaseError::fail(format!(
                        "{f} refused without naming itself: {log:?}"
                    )));
                }
                self.st = St::Error;
                Ok(false)
            }
            other => Err(TestCaseError::fail(format!("{f}: {other:?}"))),
        }
    }

    fn exec(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let (c, st) = (self.c, self.st);
        let allows = |f| std_allows(f, st);
        unsafe {
            match op {
                Op::Setup => {
                    let s = (FUNCTIONS.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 1, 20.0);
                    self.check(
                        "fmi2SetupExperiment",
                        Some(allows("fmi2SetupExperiment")),
                        s,
                    )?;
                }
                Op::EnterInit => {
                    let f = "fmi2EnterInitializationMode";
                    if self.check(
                        f,
                        Some(allows(f)),
                        (FUNCTIONS.fmi2EnterInitializationMode)(c),
                    )? {
                        self.st = St::InitializationMode;
                    }
                }
                Op::ExitInit => {
                    let f = "fmi2ExitInitializationMode";
                    if self.check(
                        f,
                        Some(allows(f)),
                        (FUNCTIONS.fmi2ExitInitializationMode)(c),
                    )? {
                        self.st = St::EventMode;
                    }
                }
                Op::EnterEvent => {
                    let f = "fmi2EnterEventMode";
                    if self.check(f, Some(allows(f)), (ME_FUNCTIONS.fmi2EnterEventMode)(c))? {
                        self.st = St::EventMode;
                    }
                }
                Op::NewDiscrete => {
                    let mut info = sys::fmi2EventInfo::default();
                    let s = (ME_FUNCTIONS.fmi2NewDiscreteStates)(c, &mut info);
                    let f = "fmi2NewDiscreteStates";
                    if self.check(f, Some(allows(f)), s)? && info.nextEventTimeDefined != 0 {
                        let t = info.nextEventTime;
                        prop_assert!(t.is_finite(), "next event time {t}");
                    }
                }
                Op::EnterContinuous => {
                    let f = "fmi2EnterContinuousTimeMode";
                    let s = (ME_FUNCTIONS.fmi2EnterContinuousTimeMode)(c);
                    if self.check(f, Some(allows(f)), s)? {
                        self.st = St::ContinuousTimeMode;
                    }
                }
                Op::SetTime(t) => {
                    let f = "fmi2SetTime";
                    let valid = t.is_finite() && *t >= 0.0;
                    self.check(
                        f,
                        Some(allows(f) && valid),
                        (ME_FUNCTIONS.fmi2SetTime)(c, *t),
                    )?;
                }
                Op::SetStates { noise, short, nan } => {
                    let mut x = self.x;
                    for (i, (v, n)) in x.iter_mut().zip(&self.nominal).enumerate() {
                        *v += noise * n * if i % 2 == 0 { 1.0 } else { -1.0 };
                    }
                    if *nan {
                        x[NX / 2] = f64::NAN;
                    }
                    let n = if *short { NX - 1 } else { NX };
                    let f = "fmi2SetContinuousStates";
                    let s = (ME_FUNCTIONS.fmi2SetContinuousStates)(c, x.as_ptr(), n);
                    self.check(f, Some(allows(f) && !short && !nan), s)?;
                }
                Op::GetStates => {
                    let mut x = [f64::NAN; NX];
                    let f = "fmi2GetContinuousStates";
                    let s = (ME_FUNCTIONS.fmi2GetContinuousStates)(c, x.as_mut_ptr(), NX);
                    if self.check(f, Some(allows(f)), s)? {
                        finite("x", &x)?;
                        self.x = x;
                    }
                }
                Op::GetDerivatives { short } => {
                    let mut dx = [f64::NAN; NX];
                    let n = if *short { NX - 1 } else { NX };
                    let f = "fmi2GetDerivatives";
                    let s = (ME_FUNCTIONS.fmi2GetDerivatives)(c, dx.as_mut_ptr(), n);
                    if self.check(f, Some(allows(f) && !short), s)? {
                        finite("dx", &dx)?;
                    }
                }
                Op::GetIndicators => {
                    let mut z = [f64::NAN; NZ];
                    let f = "fmi2GetEventIndicators";
                    let s = (ME_FUNCTIONS.fmi2GetEventIndicators)(c, z.as_mut_ptr(), NZ);
                    if self.check(f, Some(allows(f)), s)? {
                        finite("z", &z)?;
                    }
                }
                Op::GetNominals => {
                    let mut n = [f64::NAN; NX];
                    let f = "fmi2GetNominalsOfContinuousStates";
                    let s = (ME_FUNCTIONS.fmi2GetNominalsOfContinuousStates)(c, n.as_mut_ptr(), NX);
                    if self.check(f, Some(allows(f)), s)? {
                        prop_assert!(n.iter().all(|v| v.is_finite() && *v > 0.0), "{n:?}");
                        self.nominal = n;
                    }
                }
                Op::Completed => {
                    let (mut enter, mut term) = (0, 0);
                    let f = "fmi2CompletedIntegratorStep";
                    let s = (ME_FUNCTIONS.fmi2CompletedIntegratorStep)(c, 1, &mut enter, &mut term);
                    self.check(f, Some(allows(f)), s)?;
                }
                Op::GetOutputs => {
                    let vrs = [vr::BODY_ACC, vr::RMS_BODY_ACC, vr::RMS_DTL_FRONT, vr::Z3];
                    let mut v = [f64::NAN; 4];
                    let s = (FUNCTIONS.fmi2GetReal)(c, vrs.as_ptr(), 4, v.as_mut_ptr());
                    if self.check("fmi2GetReal", Some(allows("fmi2GetReal")), s)? {
                        finite("outputs", &v)?;
                    }
                }
                Op::SetTunable(v) => {
                    // A tunable parameter: not in continuous-time mode (inputs only there).
                    let settable = allows("fmi2SetReal") && st != St::ContinuousTimeMode;
                    let s = (FUNCTIONS.fmi2SetReal)(c, &vr::B1, 1, v);
                    self.check("fmi2SetReal", Some(settable && *v >= 0.0), s)?;
                }
                Op::SetInput(v) => {
                    // The standard leaves inputs open in Instantiated (they have no `initial`).
                    let ok = (st != St::Instantiated).then(|| allows("fmi2SetReal"));
                    let s = (FUNCTIONS.fmi2SetReal)(c, &vr::ZR_FRONT, 1, v);
                    self.check("fmi2SetReal", ok, s)?;
                }
                Op::SetFixed(v) => {
                    let settable = matches!(st, St::Instantiated | St::InitializationMode);
                    let s = (FUNCTIONS.fmi2SetReal)(c, &vr::M3, 1, v);
                    self.check("fmi2SetReal", Some(settable), s)?;
                }
                Op::DoStep => {
                    let s = (FUNCTIONS.fmi2DoStep)(c, 0.0, 0.01, 1);
                    self.check("fmi2DoStep", Some(false), s)?;
                }
                Op::GetState => {
                    let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
                    let f = "fmi2GetFMUstate";
                    if self.check(f, Some(allows(f)), (FUNCTIONS.fmi2GetFMUstate)(c, &mut s))? {
                        self.snapshots.push((s, st));
                    }
                }
                Op::SetState(i) => {
                    if let Some(&(s, at)) = self.snapshots.get(*i) {
                        let f = "fmi2SetFMUstate";
                        if self.check(f, Some(allows(f)), (FUNCTIONS.fmi2SetFMUstate)(c, s))? {
                            self.st = at;
                        }
                    }
                }
                Op::Terminate => {
                    let f = "fmi2Terminate";
                    if self.check(f, Some(allows(f)), (FUNCTIONS.fmi2Terminate)(c))? {
                        self.st = St::Terminated;
                    }
                }
                Op::Reset => {
                    let f = "fmi2Reset";
                    if self.check(f, Some(allows(f)), (FUNCTIONS.fmi2Reset)(c))? {
                        self.st = St::Instantiated;
                    }
                }
            }
        }
        Ok(())
    }
}

/// The usual path first (set up, initialise, into continuous time), then random calls: most
/// sequences reach the modes that matter.
fn sequence() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(op(), 1..60).prop_map(|mut ops| {
        let head = [
            Op::Setup,
            Op::EnterInit,
            Op::ExitInit,
            Op::NewDiscrete,
            Op::EnterContinuous,
            Op::GetNominals,
            Op::GetStates,
        ];
        ops.splice(0..0, head);
        ops
    })
}

#[test]
fn model_exchange_call_sequences_follow_the_standard() {
    let cases = std::env::var("HPIS_ROBUST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    let (mut runner, seed) = seeded_runner(
        0x4d45_5345_5153,
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
    );
    let result = runner.run(&sequence(), |ops| {
        let mut w = World::new();
        for op in &ops {
            w.exec(op)?;
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("seed {seed}: {e}");
    }
}

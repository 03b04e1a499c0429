//! The adapter drives a model other than HPIS: a one-state model `x' = k (u - x)`, exported with
//! `export_fmi2!(Tiny, model_exchange)` into this test binary and called through `FUNCTIONS`
//! and `ME_FUNCTIONS` as an in-process master, in Co-Simulation and in Model Exchange.

use fmi2_export::sys::{self, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Status};
use fmi2_export::{
    Causality, ContinuousModel, EventInfo, Failure, FmiType, Initial, Kind, Model, Phase, VarInfo,
    Variability,
};
use serde::{Deserialize, Serialize};
use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;

#[derive(Clone, Serialize, Deserialize)]
pub struct Tiny {
    k: f64,
    x0: f64,
    u: f64,
    x: f64,
    t: f64,
    /// do_step panics: a model bug, to see it become fmi2Fatal.
    fault: bool,
    /// Model Exchange: crossings of x = 1/2 handled at events (event indicator x - 1/2).
    crossings: u32,
    above: bool,
}

const ANY: Kind = Kind::Real {
    min: f64::NEG_INFINITY,
    max: f64::INFINITY,
    positive: false,
};

static VARIABLES: [VarInfo; 5] = [
    var(
        "k",
        0,
        Kind::Real {
            min: 0.0,
            max: 1e3,
            positive: true,
        },
        Causality::Parameter,
        Variability::Tunable,
    ),
    var("x0", 1, ANY, Causality::Parameter, Variability::Fixed),
    var("u", 2, ANY, Causality::Input, Variability::Continuous),
    var("x", 3, ANY, Causality::Output, Variability::Continuous),
    var(
        "fault",
        4,
        Kind::Boolean,
        Causality::Parameter,
        Variability::Fixed,
    ),
];

const fn var(
    name: &'static str,
    vr: u32,
    kind: Kind,
    causality: Causality,
    variability: Variability,
) -> VarInfo {
    let initial = match causality {
        Causality::Input => None,
        _ => Some(Initial::Exact),
    };
    VarInfo {
        name,
        vr,
        kind,
        causality,
        variability,
        initial,
    }
}

impl Model for Tiny {
    const GUID: &'static str = "{tiny-1}";
    const MODEL_IDENTIFIER: &'static str = "tiny";
    const STATE_MAGIC: [u8; 8] = *b"TINY-FMU";
    const LOG_CATEGORIES: &'static [&'static str] = &["logStatusError", "logStatusFatal"];
    const MODEL_EXCHANGE: bool = true;

    fn variables() -> &'static [VarInfo] {
        &VARIABLES
    }
    fn index_of(ty: FmiType, vr: u32) -> Option<usize> {
        VARIABLES
            .iter()
            .position(|v| v.vr == vr && v.kind.fmi_type() == ty)
    }
    fn new() -> Self {
        Tiny {
            k: 2.0,
            x0: 0.0,
            u: 0.0,
            x: 0.0,
            t: 0.0,
            fault: false,
            crossings: 0,
            above: false,
        }
    }
    fn get_real(&mut self, vr: u32, _: Phase) -> Result<f64, Failure> {
        Ok([self.k, self.x0, self.u, self.x][vr as usize])
    }
    fn get_integer(&mut self, vr: u32, _: Phase) -> Result<i32, Failure> {
        Err(format!("no Integer {vr}"))
    }
    fn get_boolean(&mut self, _: u32, _: Phase) -> Result<bool, Failure> {
        Ok(self.fault)
    }
    fn get_string(&mut self, vr: u32) -> Result<&'static str, Failure> {
        Err(format!("no String {vr}"))
    }
    fn set_real(&mut self, vr: u32, v: f64, _: Phase) -> Result<(), Failure> {
        match vr {
            0 => self.k = v,
            1 => (self.x0, self.x) = (v, v),
            _ => self.u = v,
        }
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, _: i32, _: Phase) -> Result<(), Failure> {
        Err(format!("no Integer {vr}"))
    }
    fn set_boolean(&mut self, _: u32, v: bool, _: Phase) -> Result<(), Failure> {
        self.fault = v;
        Ok(())
    }
    fn set_input_derivative(&mut self, _: u32, _: i32, _: f64, _: Phase) -> Result<(), Failure> {
        Err("input derivatives are not supported".into())
    }
    fn setup_experiment(&mut self, _: Option<f64>, start: f64, _: Option<f64>) {
        self.t = start;
    }
    fn exit_initialization(&mut self) -> Result<(), Failure> {
        Ok(())
    }
    fn do_step(
        &mut self,
        _: f64,
        h: f64,
        _: Option<&mut dyn FnMut(String)>,
    ) -> Result<(), Failure> {
        assert!(!self.fault, "deliberate fault");
        self.x = self.u + (self.x - self.u) * (-self.k * h).exp();
        self.t += h;
        Ok(())
    }
    fn last_successful_time(&self) -> f64 {
        self.t
    }
    fn restored(&mut self, time: f64) -> Result<(), Failure> {
        (self.t == time)
            .then_some(())
            .ok_or_else(|| "time mismatch".into())
    }
}

impl ContinuousModel for Tiny {
    const STATES: usize = 1;
    const EVENT_INDICATORS: usize = 1;

    fn set_time(&mut self, t: f64) -> Result<(), Failure> {
        self.t = t;
        Ok(())
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Failure> {
        self.x = x[0];
        Ok(())
    }
    fn continuous_states(&mut self, x: &mut [f64]) -> Result<(), Failure> {
        x[0] = self.x;
        Ok(())
    }
    fn nominals(&self, x: &mut [f64]) {
        x[0] = 1.0;
    }
    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), Failure> {
        assert!(!self.fault, "deliberate fault");
        dx[0] = self.k * (self.u - self.x);
        Ok(())
    }
    fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), Failure> {
        z[0] = self.x - 0.5;
        Ok(())
    }
    fn new_discrete_states(
        &mut self,
        _on_event: Option<&mut dyn FnMut(String)>,
    ) -> Result<EventInfo, Failure> {
        let above = self.x > 0.5;
        if above != self.above {
            self.crossings += 1;
            self.above = above;
        }
        Ok(EventInfo::default())
    }
    fn completed_integrator_step(&mut self) -> Result<bool, Failure> {
        Ok((self.x > 0.5) != self.above)
    }
}

fmi2_export::export_fmi2!(Tiny, model_exchange);

// ------------------------------------------------------------------------ a minimal master

/// Collects log lines; `EnvHeader` first, as the formatting logger requires.
#[repr(C)]
struct Sink {
    header: sys::logger::EnvHeader,
    lines: Mutex<Vec<String>>,
}

unsafe extern "C" fn forward(
    env: *mut c_void,
    _: *const c_char,
    _: fmi2Status,
    _: *const c_char,
    msg: *const c_char,
) {
    let sink = unsafe { &*(env as *const Sink) };
    let msg = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    sink.lines.lock().unwrap().push(msg);
}
unsafe extern "C" fn calloc(n: usize, size: usize) -> *mut c_void {
    unsafe { libc::calloc(n, size) }
}
unsafe extern "C" fn free(p: *mut c_void) {
    unsafe { libc::free(p) }
}

struct Fmu {
    c: fmi2Component,
    sink: Box<Sink>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Fmu {
    fn new() -> Fmu {
        Fmu::instantiate(sys::fmi2CoSimulation)
    }
    fn instantiate(kind: sys::fmi2Type) -> Fmu {
        let sink = Box::new(Sink {
            header: sys::logger::EnvHeader { forward },
            lines: Mutex::new(Vec::new()),
        });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(sys::logger::formatting_logger()),
            allocateMemory: Some(calloc),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: &*sink as *const Sink as *mut c_void,
        });
        let c = unsafe {
            (FUNCTIONS.fmi2Instantiate)(
                c"t".as_ptr(),
                kind,
                c"{tiny-1}".as_ptr(),
                std::ptr::null(),
                &*callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        Fmu {
            c,
            sink,
            _callbacks: callbacks,
        }
    }
    fn set(&self, vr: u32, v: f64) -> fmi2Status {
        unsafe { (FUNCTIONS.fmi2SetReal)(self.c, &vr, 1, &v) }
    }
    fn get(&self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(
            unsafe { (FUNCTIONS.fmi2GetReal)(self.c, &vr, 1, &mut v) },
            sys::fmi2OK
        );
        v
    }
    fn start(&self) {
        unsafe {
            assert_eq!(
                (FUNCTIONS.fmi2SetupExperiment)(self.c, 0, 0.0, 0.0, 0, 0.0),
                sys::fmi2OK
            );
            assert_eq!((FUNCTIONS.fmi2EnterInitializationMode)(self.c), sys::fmi2OK);
            assert_eq!((FUNCTIONS.fmi2ExitInitializationMode)(self.c), sys::fmi2OK);
        }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (FUNCTIONS.fmi2DoStep)(self.c, t, h, 0) }
    }
    fn last_log(&self) -> String {
        self.sink
            .lines
            .lock()
            .unwrap()
            .last()
            .cloned()
            .unwrap_or_default()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { (FUNCTIONS.fmi2FreeInstance)(self.c) };
    }
}

#[test]
fn steps_and_gets_values_and_refuses_setting_a_fixed_parameter_while_stepping() {
    let f = Fmu::new();
    assert_eq!(f.set(1, 1.0), sys::fmi2OK);
    assert_eq!(f.set(2, 3.0), sys::fmi2OK);
    f.start();
    assert_eq!(f.step(0.0, 0.5), sys::fmi2OK);
    assert_eq!(f.get(3), 3.0 + (1.0 - 3.0) * (-2.0f64 * 0.5).exp());
    assert_eq!(f.set(0, 4.0), sys::fmi2OK, "k is tunable");
    assert_eq!(f.set(1, 2.0), sys::fmi2Error, "x0 is fixed");
    assert!(
        f.last_log().ends_with("(tunable are k; inputs u)"),
        "{}",
        f.last_log()
    );
}

#[test]
fn a_serialized_state_restores_the_exact_trajectory() {
    let f = Fmu::new();
    f.set(2, 1.0);
    f.start();
    assert_eq!(f.step(0.0, 0.25), sys::fmi2OK);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!((FUNCTIONS.fmi2GetFMUstate)(f.c, &mut s), sys::fmi2OK);
        assert_eq!(
            (FUNCTIONS.fmi2SerializedFMUstateSize)(f.c, s, &mut size),
            sys::fmi2OK
        );
    }
    let mut bytes = vec![0 as c_char; size];
    unsafe {
        assert_eq!(
            (FUNCTIONS.fmi2SerializeFMUstate)(f.c, s, bytes.as_mut_ptr(), size),
            sys::fmi2OK
        )
    };
    assert_eq!(
        bytes[..8].iter().map(|&b| b as u8).collect::<Vec<_>>(),
        b"TINY-FMU"
    );
    f.step(0.25, 0.25);
    let x = f.get(3);
    let mut back: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            (FUNCTIONS.fmi2DeSerializeFMUstate)(f.c, bytes.as_ptr(), size, &mut back),
            sys::fmi2OK
        );
        assert_eq!((FUNCTIONS.fmi2SetFMUstate)(f.c, back), sys::fmi2OK);
    }
    assert_eq!(f.step(0.25, 0.25), sys::fmi2OK, "back at t = 0.25");
    assert_eq!(f.get(3).to_bits(), x.to_bits());
    bytes[0] = b'X' as c_char;
    unsafe {
        assert_eq!(
            (FUNCTIONS.fmi2DeSerializeFMUstate)(f.c, bytes.as_ptr(), size, &mut back),
            sys::fmi2Error
        )
    };
    assert!(
        f.last_log().contains("not an FMU state of tiny"),
        "{}",
        f.last_log()
    );
}

#[test]
fn an_illegal_call_is_refused_and_a_panic_becomes_fatal() {
    let f = Fmu::new();
    assert_eq!(f.step(0.0, 0.1), sys::fmi2Error);
    assert!(
        f.last_log()
            .contains("fmi2DoStep is not allowed in state Instantiated"),
        "{}",
        f.last_log()
    );
    let g = Fmu::new();
    assert_eq!(
        unsafe { (FUNCTIONS.fmi2SetBoolean)(g.c, &4, 1, &1) },
        sys::fmi2OK
    );
    g.start();
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let s = g.step(0.0, 0.1);
    std::panic::set_hook(hook);
    assert_eq!(s, sys::fmi2Fatal);
    assert!(
        g.last_log().contains("internal error (deliberate fault)"),
        "{}",
        g.last_log()
    );
    assert_eq!(
        unsafe { (FUNCTIONS.fmi2Reset)(g.c) },
        sys::fmi2Error,
        "only fmi2FreeInstance is left"
    );
}

// ------------------------------------------------------------------------ Model Exchange

/// A Model Exchange instance, initialized, in ContinuousTimeMode.
fn in_continuous_time() -> Fmu {
    let f = Fmu::instantiate(sys::fmi2ModelExchange);
    f.start();
    assert_eq!(
        unsafe { (ME_FUNCTIONS.fmi2EnterContinuousTimeMode)(f.c) },
        sys::fmi2OK
    );
    f
}

fn derivatives(f: &Fmu) -> (fmi2Status, f64) {
    let mut dx = f64::NAN;
    let s = unsafe { (ME_FUNCTIONS.fmi2GetDerivatives)(f.c, &mut dx, 1) };
    (s, dx)
}

/// Explicit Euler through the C functions, as an importer's integrator would, with event
/// handling at each completed step.
#[test]
fn model_exchange_integrates_and_handles_events() {
    let f = Fmu::instantiate(sys::fmi2ModelExchange);
    assert_eq!(f.set(2, 1.0), sys::fmi2OK);
    f.start();
    let mut info = sys::fmi2EventInfo::default();
    unsafe {
        assert_eq!(
            (ME_FUNCTIONS.fmi2NewDiscreteStates)(f.c, &mut info),
            sys::fmi2OK
        );
        assert_eq!(info.newDiscreteStatesNeeded, 0);
        assert_eq!(info.nextEventTimeDefined, 0);
        assert_eq!((ME_FUNCTIONS.fmi2EnterContinuousTimeMode)(f.c), sys::fmi2OK);
    }
    let (h, n) = (1e-3, 1000);
    let mut x = 0.0;
    let mut events = 0;
    for k in 0..n {
        let (s, dx) = derivatives(&f);
        assert_eq!(s, sys::fmi2OK);
        assert_eq!(dx, 2.0 * (1.0 - x));
        x += h * dx;
        let t = (k + 1) as f64 * h;
        let (mut enter, mut terminate) = (0, 0);
        unsafe {
            assert_eq!((ME_FUNCTIONS.fmi2SetTime)(f.c, t), sys::fmi2OK);
            assert_eq!(
                (ME_FUNCTIONS.fmi2SetContinuousStates)(f.c, &x, 1),
                sys::fmi2OK
            );
            assert_eq!(
                (ME_FUNCTIONS.fmi2CompletedIntegratorStep)(f.c, 1, &mut enter, &mut terminate),
                sys::fmi2OK
            );
            if enter != 0 {
                events += 1;
                assert_eq!((ME_FUNCTIONS.fmi2EnterEventMode)(f.c), sys::fmi2OK);
                assert_eq!(
                    (ME_FUNCTIONS.fmi2NewDiscreteStates)(f.c, &mut info),
                    sys::fmi2OK
                );
                assert_eq!((ME_FUNCTIONS.fmi2EnterContinuousTimeMode)(f.c), sys::fmi2OK);
            }
        }
        assert_eq!(terminate, 0);
    }
    // x(1) of Euler with h = 1e-3 against the exact 1 - exp(-2): first order.
    assert!(
        (f.get(3) - (1.0 - (-2.0f64).exp())).abs() < 2e-3,
        "{}",
        f.get(3)
    );
    assert_eq!(f.get(3), x);
    assert_eq!(events, 1, "x crosses 1/2 once");
    let mut z = f64::NAN;
    let mut xs = f64::NAN;
    unsafe {
        assert_eq!(
            (ME_FUNCTIONS.fmi2GetEventIndicators)(f.c, &mut z, 1),
            sys::fmi2OK
        );
        assert_eq!(
            (ME_FUNCTIONS.fmi2GetContinuousStates)(f.c, &mut xs, 1),
            sys::fmi2OK
        );
        assert_eq!((FUNCTIONS.fmi2Terminate)(f.c), sys::fmi2OK);
    }
    assert_eq!(z, x - 0.5);
    assert_eq!(xs, x);
}

#[test]
fn model_exchange_refuses_what_the_standard_does_not_allow() {
    let f = Fmu::instantiate(sys::fmi2ModelExchange);
    f.start();
    let mut x = 0.25;
    unsafe {
        // EventMode: no continuous states yet, no Co-Simulation step.
        assert_eq!(
            (ME_FUNCTIONS.fmi2SetContinuousStates)(f.c, &x, 1),
            sys::fmi2Error
        );
        assert!(
            f.last_log()
                .contains("fmi2SetContinuousStates is not allowed in state EventMode"),
            "{}",
            f.last_log()
        );
    }
    let f = Fmu::instantiate(sys::fmi2ModelExchange);
    f.start();
    assert_eq!(f.step(0.0, 0.1), sys::fmi2Error);
    assert!(
        f.last_log().contains(
            "fmi2DoStep is a Co-Simulation function, and this instance was instantiated for Model Exchange"
        ),
        "{}",
        f.last_log()
    );
    let f = in_continuous_time();
    unsafe {
        assert_eq!(
            (ME_FUNCTIONS.fmi2SetContinuousStates)(f.c, &x, 2),
            sys::fmi2Error
        );
        assert!(
            f.last_log().contains("nx = 2 refused: this model has 1"),
            "{}",
            f.last_log()
        );
    }
    let f = in_continuous_time();
    unsafe {
        x = f64::NAN;
        assert_eq!(
            (ME_FUNCTIONS.fmi2SetContinuousStates)(f.c, &x, 1),
            sys::fmi2Error
        );
        assert!(
            f.last_log().contains("x[0] = NaN refused"),
            "{}",
            f.last_log()
        );
    }
    let f = in_continuous_time();
    assert_eq!(f.set(2, 0.5), sys::fmi2OK, "u is a continuous-time input");
    assert_eq!(
        f.set(0, 3.0),
        sys::fmi2Error,
        "k is tunable, but only in EventMode"
    );
    assert!(
        f.last_log().contains("set it in EventMode"),
        "{}",
        f.last_log()
    );
    unsafe {
        assert_eq!(
            (ME_FUNCTIONS.fmi2SetContinuousStates)(f.c, std::ptr::null(), 1),
            sys::fmi2Error
        );
    }
    assert!(f.last_log().contains("x is NULL"), "{}", f.last_log());

    // A Co-Simulation instance has no Model Exchange functions.
    let cs = Fmu::new();
    cs.start();
    let (s, _) = derivatives(&cs);
    assert_eq!(s, sys::fmi2Error);
    assert!(
        cs.last_log().contains("fmi2GetDerivatives is a Model Exchange function, and this instance was instantiated for Co-Simulation"),
        "{}",
        cs.last_log()
    );
}

/// The serialized FMU state of `f` now.
fn serialized(f: &Fmu) -> Vec<c_char> {
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!((FUNCTIONS.fmi2GetFMUstate)(f.c, &mut s), sys::fmi2OK);
        assert_eq!(
            (FUNCTIONS.fmi2SerializedFMUstateSize)(f.c, s, &mut size),
            sys::fmi2OK
        );
    }
    let mut bytes = vec![0 as c_char; size];
    unsafe {
        assert_eq!(
            (FUNCTIONS.fmi2SerializeFMUstate)(f.c, s, bytes.as_mut_ptr(), size),
            sys::fmi2OK
        );
    }
    bytes
}

/// A state of one interface is refused by an instance of the other when it is deserialized,
/// so that every state fmi2DeSerializeFMUstate accepts can be set.
#[test]
fn a_state_of_the_other_interface_is_refused() {
    let cs = Fmu::new();
    cs.start();
    let me = in_continuous_time();
    for (bytes, to, taken) in [
        (
            serialized(&cs),
            &me,
            "taken in StepComplete by a Co-Simulation instance, and this one is a Model Exchange instance",
        ),
        (
            serialized(&me),
            &cs,
            "taken in ContinuousTimeMode by a Model Exchange instance, and this one is a Co-Simulation instance",
        ),
    ] {
        let mut back: fmi2FMUstate = std::ptr::null_mut();
        let status = unsafe {
            (FUNCTIONS.fmi2DeSerializeFMUstate)(to.c, bytes.as_ptr(), bytes.len(), &mut back)
        };
        assert_eq!(status, sys::fmi2Error);
        assert!(back.is_null());
        assert!(to.last_log().contains(taken), "{}", to.last_log());
    }
}

#[test]
fn model_exchange_turns_a_panic_into_fatal() {
    let f = Fmu::instantiate(sys::fmi2ModelExchange);
    assert_eq!(
        unsafe { (FUNCTIONS.fmi2SetBoolean)(f.c, &4, 1, &1) },
        sys::fmi2OK
    );
    f.start();
    unsafe { assert_eq!((ME_FUNCTIONS.fmi2EnterContinuousTimeMode)(f.c), sys::fmi2OK) };
    let (s, _) = derivatives(&f);
    assert_eq!(s, sys::fmi2Fatal);
    assert!(
        f.last_log().contains("deliberate fault"),
        "{}",
        f.last_log()
    );
}

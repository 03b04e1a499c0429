//! The world a sequence runs in: the instance under test, the other instance whose states are
//! foreign to it, the model's prediction (state, time, FMU states handed out), the checks of
//! each status against the log, and the counts.

use super::*;

/// What the model knows about a snapshot.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Info {
    pub(crate) st: St,
    pub(crate) time: f64,
    pub(crate) stop: Option<f64>,
    pub(crate) unknown: bool,
}

#[derive(Debug)]
pub(crate) struct Tracked {
    pub(crate) ptr: fmi2FMUstate,
    pub(crate) live: bool,
}

pub(crate) const OK: u8 = 1;
pub(crate) const WARNING: u8 = 2;
pub(crate) const DISCARD: u8 = 4;
pub(crate) const ERROR: u8 = 8;

pub(crate) fn bit(s: Status) -> u8 {
    match s {
        Status::Ok => OK,
        Status::Warning => WARNING,
        Status::Discard => DISCARD,
        Status::Error => ERROR,
        Status::Fatal => 16,
        Status::Pending => 32,
    }
}

/// A set of statuses, as text.
pub(crate) fn describe(mask: u8) -> String {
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

#[derive(Default, Debug)]
pub(crate) struct Counts {
    pub(crate) sequences: AtomicU64,
    pub(crate) calls: AtomicU64,
    pub(crate) forbidden: AtomicU64,
    pub(crate) dead_calls: AtomicU64,
    pub(crate) bogus_calls: AtomicU64,
    pub(crate) ok: AtomicU64,
    pub(crate) error: AtomicU64,
    pub(crate) discard: AtomicU64,
    pub(crate) either: AtomicU64,
    pub(crate) values_checked: AtomicU64,
    pub(crate) steps_ok: AtomicU64,
    pub(crate) restores_ok: AtomicU64,
    pub(crate) deserialized_ok: AtomicU64,
    pub(crate) corrupt_refused: AtomicU64,
    pub(crate) instantiations: AtomicU64,
    pub(crate) recoveries: AtomicU64,
    pub(crate) guided: AtomicU64,
}

pub(crate) static COUNTS: OnceLock<Counts> = OnceLock::new();
pub(crate) fn counts() -> &'static Counts {
    COUNTS.get_or_init(Counts::default)
}
/// (function, state, status) -> calls, when `HPIS_ROBUST_STATS` is set.
pub(crate) fn histogram() -> &'static Mutex<std::collections::BTreeMap<String, u64>> {
    static H: OnceLock<Mutex<std::collections::BTreeMap<String, u64>>> = OnceLock::new();
    H.get_or_init(Default::default)
}

pub(crate) fn inc(c: &AtomicU64) {
    c.fetch_add(1, Relaxed);
}

/// The other instance, whose states and serialized bytes are "foreign" to the one under test.
pub(crate) struct Other {
    pub(crate) c: fmi2Component,
    pub(crate) _sink: Box<Sink>,
    pub(crate) state: fmi2FMUstate,
    pub(crate) blob: Vec<u8>,
    pub(crate) info: Info,
}

pub(crate) struct World {
    pub(crate) c: fmi2Component,
    pub(crate) alive: bool,
    pub(crate) has_logger: bool,
    pub(crate) sink: Box<Sink>,
    pub(crate) st: St,
    pub(crate) time: f64,
    pub(crate) stop: Option<f64>,
    /// Set once a value was accepted that the vetting does not cover: from then on the physics
    /// may legitimately fail (ExitInitializationMode, DoStep, getting outputs), with a reason.
    pub(crate) unknown: bool,
    pub(crate) states: Vec<Tracked>,
    pub(crate) infos: HashMap<usize, Info>,
    pub(crate) blobs: Vec<(Vec<u8>, Info)>,
    pub(crate) stale: Vec<fmi2Component>,
    pub(crate) other: Other,
    pub(crate) trace: Vec<String>,
}

/// The declared log categories as C strings.
pub(crate) fn category_names() -> &'static [CString] {
    static C: OnceLock<Vec<CString>> = OnceLock::new();
    C.get_or_init(|| {
        <Hpis as Model>::LOG_CATEGORIES
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect()
    })
}

pub(crate) fn callbacks(cb: CbPick, sink: &Sink) -> fmi2CallbackFunctions {
    // calloc/free counted per thread (`alloc::counts`): the instance's memory must come back.
    let mut f = sink.callbacks();
    match cb {
        CbPick::NullLogger => f.logger = None,
        CbPick::AllocNull => f.allocateMemory = Some(alloc::null),
        CbPick::NoAllocFn => f.allocateMemory = None,
        CbPick::NoFreeFn => f.freeMemory = None,
        CbPick::Normal | CbPick::NullStruct => {}
    }
    f
}

pub(crate) fn instantiate(p: &InstPick, sink: &Sink) -> fmi2Component {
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
    let cb = match p.cb {
        CbPick::NullStruct => None,
        _ => Some(&cb),
    };
    HPIS.instantiate_raw_as(
        name.as_deref(),
        p.ty,
        guid.as_deref(),
        p.resource.then_some(res),
        cb,
        p.logging,
        p.logging,
    )
}

pub(crate) fn serialize(c: fmi2Component, s: fmi2FMUstate) -> Vec<u8> {
    let mut n = 0usize;
    assert_eq!(
        status(unsafe { fmi2SerializedFMUstateSize(c, s, &mut n) }),
        Status::Ok
    );
    let mut b = vec![0u8; n];
    assert_eq!(
        status(unsafe { fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut c_char, n) }),
        Status::Ok
    );
    b
}

impl Other {
    fn new() -> Other {
        let sink = Sink::new();
        let p = InstPick {
            name: 0,
            guid: 0,
            ty: fmi2CoSimulation,
            resource: false,
            cb: CbPick::Normal,
            logging: false,
        };
        let c = instantiate(&p, &sink);
        assert!(!c.is_null());
        assert_eq!(
            status(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }),
            Status::Ok
        );
        assert_eq!(
            status(unsafe { fmi2EnterInitializationMode(c) }),
            Status::Ok
        );
        assert_eq!(status(unsafe { fmi2ExitInitializationMode(c) }), Status::Ok);
        assert_eq!(status(unsafe { fmi2DoStep(c, 0.0, 0.25, 1) }), Status::Ok);
        let mut state = std::ptr::null_mut();
        assert_eq!(
            status(unsafe { fmi2GetFMUstate(c, &mut state) }),
            Status::Ok
        );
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
pub(crate) fn bogus_ptr(i: u8, local: *mut c_void) -> *mut c_void {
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
pub(crate) use ensure;

impl World {
    pub(crate) fn new(logging: bool) -> World {
        let sink = Sink::new();
        let p = InstPick {
            name: 0,
            guid: 0,
            ty: fmi2CoSimulation,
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

    pub(crate) fn info(&self) -> Info {
        Info {
            st: self.st,
            time: self.time,
            stop: self.stop,
            unknown: self.unknown,
        }
    }

    pub(crate) fn restore(&mut self, i: Info) {
        self.st = i.st;
        self.time = i.time;
        self.stop = i.stop;
        self.unknown = i.unknown;
    }

    pub(crate) fn live(&self, p: fmi2FMUstate) -> Option<Info> {
        if self.states.iter().any(|t| t.ptr == p && t.live) {
            self.infos.get(&(p as usize)).copied()
        } else {
            None
        }
    }

    pub(crate) fn add_state(&mut self, p: fmi2FMUstate, i: Info) {
        self.states.retain(|t| t.ptr != p);
        self.states.push(Tracked { ptr: p, live: true });
        self.infos.insert(p as usize, i);
    }

    pub(crate) fn kill_state(&mut self, p: fmi2FMUstate) {
        for t in &mut self.states {
            if t.ptr == p {
                t.live = false;
            }
        }
    }

    pub(crate) fn resolve(&self, r: SRef, local: *mut c_void) -> fmi2FMUstate {
        match r {
            SRef::Own(i) if !self.states.is_empty() => {
                self.states[i as usize % self.states.len()].ptr
            }
            SRef::Own(_) | SRef::Null => std::ptr::null_mut(),
            SRef::Bogus(i) => bogus_ptr(i, local),
            SRef::Foreign => self.other.state,
        }
    }

    pub(crate) fn lines(&self) -> Vec<String> {
        self.sink.take_log()
    }

    /// Checks one status against the expected set and the log, and counts.
    pub(crate) fn check(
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
    /// A call that the standard allows in the model's state, with valid arguments.
    pub(crate) fn guided(&self, k: u32) -> Call {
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
                ty: fmi2CoSimulation,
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
    pub(crate) fn recover(&mut self) -> Result<(), TestCaseError> {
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

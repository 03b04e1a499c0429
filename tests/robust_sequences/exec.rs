//! Executing one call against the world: the call is made with the arguments its pick names,
//! and its status is checked against what the state model predicts.

use super::*;

impl World {
    pub(crate) fn exec(&mut self, call: &Call) -> Result<(), TestCaseError> {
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
                let s = status(unsafe {
                    fmi2SetupExperiment(
                        self.c,
                        tol.is_some() as i32,
                        tol.unwrap_or(0.0),
                        *start,
                        stop_abs.is_some() as i32,
                        stop_abs.unwrap_or(0.0),
                    )
                });
                self.check(F, s, if a && valid { OK | WARNING } else { ERROR }, a)?;
                if s != Status::Error {
                    self.time = *start;
                    self.stop = stop_abs;
                }
            }
            Call::Enter => {
                const F: &str = "fmi2EnterInitializationMode";
                let a = allowed(self, F);
                let s = status(unsafe { fmi2EnterInitializationMode(self.c) });
                self.check(F, s, if a { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    self.st = St::InitializationMode;
                }
            }
            Call::Exit => {
                const F: &str = "fmi2ExitInitializationMode";
                let a = allowed(self, F);
                let s = status(unsafe { fmi2ExitInitializationMode(self.c) });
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
                let s = status(unsafe { fmi2Terminate(self.c) });
                self.check(F, s, if a { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    self.st = St::Terminated;
                }
            }
            Call::Reset => {
                const F: &str = "fmi2Reset";
                let a = allowed(self, F);
                let s = status(unsafe { fmi2Reset(self.c) });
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
                let s = status(unsafe { fmi2SetDebugLogging(self.c, *on as i32, n, p) });
                self.check(F, s, if a && valid { OK } else { ERROR }, a)?;
            }
            Call::Get { ty, vrs, arrays } => self.get(*ty, vrs, *arrays)?,
            Call::Set { ty, items, arrays } => self.set(*ty, items, *arrays)?,
            Call::GetState(slot) => {
                const F: &str = "fmi2GetFMUstate";
                let a = allowed(self, F);
                let mut cell: fmi2FMUstate = match slot {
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
                let p: *mut fmi2FMUstate = match slot {
                    Slot::NullPtr => std::ptr::null_mut(),
                    _ => &mut cell,
                };
                let s = status(unsafe { fmi2GetFMUstate(self.c, p) });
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
                let s = status(unsafe { fmi2SetFMUstate(self.c, p) });
                self.check(F, s, if a && target.is_some() { OK } else { ERROR }, a)?;
                if s == Status::Ok {
                    inc(&counts().restores_ok);
                    self.restore(target.unwrap());
                }
            }
            Call::FreeState(slot) => {
                const F: &str = "fmi2FreeFMUstate";
                let a = allowed(self, F);
                let mut cell: fmi2FMUstate = match slot {
                    Slot::Existing(r) => self.resolve(*r, local),
                    _ => std::ptr::null_mut(),
                };
                let before = cell;
                let valid = match slot {
                    Slot::Fresh => true,
                    Slot::NullPtr => false,
                    Slot::Existing(_) => before.is_null() || self.live(before).is_some(),
                };
                let p: *mut fmi2FMUstate = match slot {
                    Slot::NullPtr => std::ptr::null_mut(),
                    _ => &mut cell,
                };
                let s = status(unsafe { fmi2FreeFMUstate(self.c, p) });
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
                let s = status(unsafe { fmi2SerializedFMUstateSize(self.c, p, np) });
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
                        let s = status(unsafe { fmi2SerializedFMUstateSize(self.c, p, &mut n) });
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
                let s = status(unsafe { fmi2SerializeFMUstate(self.c, p, bp, size) });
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
                let s = status(unsafe {
                    fmi2GetDirectionalDerivative(
                        self.c,
                        u.as_ptr(),
                        1,
                        k.as_ptr(),
                        1,
                        dv.as_ptr(),
                        out.as_mut_ptr(),
                    )
                });
                // providesDirectionalDerivative = false: an error even where the state allows it.
                self.check(F, s, ERROR, a)?;
            }
            Call::OutDeriv => {
                const F: &str = "fmi2GetRealOutputDerivatives";
                let a = allowed(self, F);
                let (v, o) = ([vr::BODY_ACC], [1]);
                let mut out = [0.0];
                let s = status(unsafe {
                    fmi2GetRealOutputDerivatives(
                        self.c,
                        v.as_ptr(),
                        1,
                        o.as_ptr(),
                        out.as_mut_ptr(),
                    )
                });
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
                let s =
                    status(unsafe { fmi2SetRealInputDerivatives(self.c, vp, n, ord.as_ptr(), xp) });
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
                let s = status(unsafe { fmi2DoStep(self.c, tc, *h, (h.to_bits() & 1) as i32) });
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
                let s = status(unsafe { fmi2CancelStep(self.c) });
                self.check(F, s, if a { OK } else { ERROR }, a)?;
            }
            Call::Status { f, kind, null } => self.status(*f, *kind, *null)?,
            Call::Free => {
                if self.alive {
                    let frees = alloc::counts().1;
                    unsafe { fmi2FreeInstance(self.c) };
                    ensure!(
                        self,
                        alloc::counts().1 == frees + 1,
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
                let sink = Sink::new();
                let allocs = alloc::counts().0;
                let frees = alloc::counts().1;
                let c = instantiate(p, &sink);
                inc(&counts().calls);
                let valid = p.name == 0
                    && p.guid == 0
                    && p.ty == fmi2CoSimulation
                    && matches!(p.cb, CbPick::Normal | CbPick::NullLogger);
                let lines = sink.take_log();
                ensure!(
                    self,
                    c.is_null() != valid,
                    "{F}({p:?}) returned {c:?}: {lines:?}"
                );
                if c.is_null() {
                    ensure!(
                        self,
                        alloc::counts().0 - allocs == alloc::counts().1 - frees,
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
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                let s = match f % 8 {
                    0 => status(unsafe { fmi2DoStep(c, self.time, 0.01, 1) }),
                    1 => status(unsafe {
                        fmi2GetReal(c, [vr::BODY_ACC].as_ptr(), 1, out.as_mut_ptr())
                    }),
                    2 => status(unsafe { fmi2SetReal(c, [vr::C1].as_ptr(), 1, [1.0].as_ptr()) }),
                    3 => status(unsafe { fmi2Reset(c) }),
                    4 => status(unsafe { fmi2GetFMUstate(c, &mut st) }),
                    5 => status(unsafe { fmi2SetFMUstate(c, self.other.state) }),
                    6 => status(unsafe { fmi2Terminate(c) }),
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

    pub(crate) fn get(
        &mut self,
        ty: Ty,
        sel: &[VrSel],
        arrays: Arrays,
    ) -> Result<(), TestCaseError> {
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
        // Outputs, calculated parameters and the continuous states need the simulation.
        let computed = found.iter().flatten().any(|v| {
            matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            ) || (v.causality == Causality::Local && v.variability == Variability::Continuous)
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
                let s = status(unsafe { $fun(self.c, vp, n, op) });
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

    pub(crate) fn set(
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
                Ty::Real => status(fmi2SetReal(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        reals.as_ptr()
                    },
                )),
                Ty::Integer => status(fmi2SetInteger(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        ints.as_ptr()
                    },
                )),
                Ty::Boolean => status(fmi2SetBoolean(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        ints.as_ptr()
                    },
                )),
                Ty::String => status(fmi2SetString(
                    self.c,
                    vp,
                    n,
                    if nullv {
                        std::ptr::null()
                    } else {
                        strings.as_ptr()
                    },
                )),
            }
        };
        self.check(f, s, e, a)?;
        if s == Status::Ok && !safe {
            self.unknown = true;
        }
        Ok(())
    }

    pub(crate) fn deserialize(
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
        let mut cell: fmi2FMUstate = match slot {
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
        let p: *mut fmi2FMUstate = match slot {
            Slot::NullPtr => std::ptr::null_mut(),
            _ => &mut cell,
        };
        let (bp, size) = match null {
            Some(n) => (std::ptr::null(), n),
            None => (bytes.as_ptr() as *const c_char, bytes.len()),
        };
        let s = status(unsafe { fmi2DeSerializeFMUstate(self.c, bp, size, p) });
        let e = if a && valid { OK } else { ERROR };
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

    pub(crate) fn status(
        &mut self,
        which: StatusFn,
        kind: c_int,
        null: bool,
    ) -> Result<(), TestCaseError> {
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
        let mut sv = fmi2_test_master::sys::fmi2Fatal;
        let mut iv: i32 = 0;
        let mut strv: *const c_char = std::ptr::null();
        let s = unsafe {
            match which {
                StatusFn::Status => status(fmi2GetStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut sv },
                )),
                StatusFn::Real => status(fmi2GetRealStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut rv },
                )),
                StatusFn::Integer => status(fmi2GetIntegerStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut iv },
                )),
                StatusFn::Boolean => status(fmi2GetBooleanStatus(
                    self.c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut bv },
                )),
                StatusFn::String => status(fmi2GetStringStatus(
                    self.c,
                    kind,
                    if null {
                        std::ptr::null_mut()
                    } else {
                        &mut strv
                    },
                )),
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
}

//! The exported fmi2* functions: the only place raw pointers are touched.
//!
//! Every function unpacks and checks its pointers, finds its instance through the registry
//! (never dereferencing an unknown `fmi2Component`), and runs inside `catch_unwind`: a panic
//! becomes fmi2Fatal with a log line and never unwinds into the master.

use super::instance::{Instance, allowed};
use super::model::Model;
use super::registry;
use super::state::Snapshot;
use super::types::{
    Boolean, Byte, CO_SIMULATION, CallbackFunctions, Component, FALSE, FmiString, FmuStatePtr,
    FreeFn, Integer, LAST_SUCCESSFUL_TIME, Real, Status, TERMINATED, ValueReference,
};
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

type M = crate::binding::Hpis;
type Inst = Instance<M>;

/// What the registry points at: the instance and how to give its memory back.
struct Block {
    free_memory: FreeFn,
    inst: Inst,
}

fn panic_text(e: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic".to_string()
    }
}

/// Runs `f` on the live instance behind `c`; an unknown `c` gets fmi2Error (there is nobody
/// to log to), a panic gets fmi2Fatal.
fn with(c: Component, function: &'static str, f: impl FnOnce(&mut Inst) -> Status) -> Status {
    let Some(p) = registry::lookup(c) else {
        return Status::Error;
    };
    // SAFETY: the registry only holds pointers to live Blocks written by fmi2Instantiate, and
    // FMI forbids concurrent calls on one instance, so this is the only reference.
    let inst = unsafe { &mut (*(p as *mut Block)).inst };
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(e) => inst.fatal(function, &panic_text(&*e)),
    }
}

/// `n` elements at `p`: `None` for a NULL or misaligned pointer with `n > 0`.
///
/// # Safety
/// A non-NULL `p` must point to `n` readable elements (the FMI contract).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return None;
    }
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice`], writable.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return None;
    }
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// A non-NULL `s` must be NUL-terminated.
unsafe fn c_str<'a>(s: FmiString) -> Option<&'a CStr> {
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) })
}

fn null_arg(inst: &mut Inst, function: &str, what: &str, n: usize) -> Status {
    inst.error(
        function,
        &format!("{what} is NULL (or misaligned) but {n} values were announced"),
    )
}

// ---------------------------------------------------------------------------- platform

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

// ---------------------------------------------------------------------------- lifecycle

/// # Safety
/// FMI 2.0 contract: string arguments NULL or NUL-terminated, `functions` NULL or valid for
/// the instance's lifetime.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: FmiString,
    fmu_type: c_int,
    fmu_guid: FmiString,
    _fmu_resource_location: FmiString,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    let result = catch_unwind(AssertUnwindSafe(|| unsafe {
        instantiate(instance_name, fmu_type, fmu_guid, functions, logging_on)
    }));
    result.unwrap_or(std::ptr::null_mut())
}

unsafe fn instantiate(
    instance_name: FmiString,
    fmu_type: c_int,
    fmu_guid: FmiString,
    functions: *const CallbackFunctions,
    logging_on: Boolean,
) -> Component {
    // Without callbacks there is nobody to tell why.
    if functions.is_null() || !functions.is_aligned() {
        return std::ptr::null_mut();
    }
    let cb = unsafe { &*functions };
    let name = match unsafe { c_str(instance_name) } {
        Some(n) if !n.is_empty() => n.to_owned(),
        _ => {
            let early = super::instance::Logger::new(cb.logger, cb.component_environment, c"hpis");
            early.log(
                Status::Error,
                c"logStatusError",
                "fmi2Instantiate: instanceName is NULL or empty",
            );
            return std::ptr::null_mut();
        }
    };
    let log = super::instance::Logger::new(cb.logger, cb.component_environment, &name);
    let refuse = |msg: String| {
        log.log(
            Status::Error,
            c"logStatusError",
            &format!("fmi2Instantiate: {msg}"),
        );
        std::ptr::null_mut()
    };
    if fmu_type != CO_SIMULATION {
        return refuse(format!(
            "fmuType = {fmu_type} refused: this FMU implements Co-Simulation (fmi2CoSimulation = 1) only"
        ));
    }
    match unsafe { c_str(fmu_guid) } {
        Some(g) if g.to_bytes() == M::GUID.as_bytes() => {}
        Some(g) => {
            return refuse(format!(
                "GUID {} does not match this binary's {}: modelDescription.xml and the binary come \
                 from different builds",
                g.to_string_lossy(),
                M::GUID
            ));
        }
        None => return refuse("fmuGUID is NULL".into()),
    }
    let (Some(alloc), Some(free)) = (cb.allocate_memory, cb.free_memory) else {
        return refuse("the callbacks allocateMemory and freeMemory are required (FMI 2.0)".into());
    };
    let size = size_of::<Block>();
    let p = unsafe { alloc(1, size) } as *mut Block;
    if p.is_null() {
        return refuse(format!(
            "allocateMemory(1, {size}) returned NULL: out of memory"
        ));
    }
    if !p.is_aligned() {
        unsafe { free(p as *mut c_void) };
        return refuse(format!(
            "allocateMemory returned memory not aligned to {} bytes",
            align_of::<Block>()
        ));
    }
    let inst = Inst::new(
        name,
        cb.logger,
        cb.component_environment,
        logging_on != FALSE,
    );
    // SAFETY: p is non-NULL, aligned and large enough for a Block.
    unsafe {
        p.write(Block {
            free_memory: free,
            inst,
        })
    };
    match registry::insert(p as *mut c_void) {
        Some(handle) => handle,
        None => {
            unsafe {
                std::ptr::drop_in_place(p);
                free(p as *mut c_void);
            }
            refuse(format!(
                "too many live instances (at most {})",
                registry::CAPACITY
            ))
        }
    }
}

/// # Safety
/// `c` from fmi2Instantiate (anything else is ignored).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    let Some(p) = registry::remove(c) else { return };
    let p = p as *mut Block;
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
        let free = (*p).free_memory;
        for s in (*p).inst.snapshots.drain() {
            drop(Box::from_raw(s as *mut Snapshot<M>));
        }
        std::ptr::drop_in_place(p);
        free(p as *mut c_void);
    }));
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    tolerance_defined: Boolean,
    tolerance: Real,
    start_time: Real,
    stop_time_defined: Boolean,
    stop_time: Real,
) -> Status {
    with(c, "fmi2SetupExperiment", |i| {
        i.log_call(|| {
            format!("fmi2SetupExperiment(toleranceDefined={tolerance_defined}, tolerance={tolerance}, startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time})")
        });
        let tol = (tolerance_defined != FALSE).then_some(tolerance);
        let stop = (stop_time_defined != FALSE).then_some(stop_time);
        i.setup_experiment(tol, start_time, stop)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    with(c, "fmi2EnterInitializationMode", |i| {
        i.log_call(|| "fmi2EnterInitializationMode()".into());
        i.enter_initialization_mode()
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    with(c, "fmi2ExitInitializationMode", |i| {
        i.log_call(|| "fmi2ExitInitializationMode()".into());
        i.exit_initialization_mode()
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: Component) -> Status {
    with(c, "fmi2Terminate", |i| {
        i.log_call(|| "fmi2Terminate()".into());
        i.terminate()
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: Component) -> Status {
    with(c, "fmi2Reset", |i| {
        i.log_call(|| "fmi2Reset()".into());
        i.reset()
    })
}

/// # Safety
/// FMI 2.0 contract for `categories`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Component,
    logging_on: Boolean,
    n: usize,
    categories: *const FmiString,
) -> Status {
    const F: &str = "fmi2SetDebugLogging";
    with(c, F, |i| {
        let Some(raw) = (unsafe { slice(categories, n) }) else {
            return null_arg(i, F, "categories[]", n);
        };
        let mut names = Vec::with_capacity(n);
        for s in raw {
            match unsafe { c_str(*s) } {
                Some(s) => names.push(s),
                None => return i.error(F, "a category name is NULL"),
            }
        }
        i.set_debug_logging(logging_on != FALSE, &names)
    })
}

// ---------------------------------------------------------------------------- values

macro_rules! getter {
    ($fname:ident, $ty:ty, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(
            c: Component,
            vr: *const ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> Status {
            const F: &str = stringify!($fname);
            with(c, F, |i| {
                let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
                    return null_arg(i, F, "vr[]", nvr);
                };
                let Some(out) = (unsafe { slice_mut(value, nvr) }) else {
                    return null_arg(i, F, "value[]", nvr);
                };
                let s = i.$method(vrs, out);
                i.log_call(|| format!("{F}(vr={vrs:?}) -> {out:?}"));
                s
            })
        }
    };
}

getter!(fmi2GetReal, Real, get_real);
getter!(fmi2GetInteger, Integer, get_integer);
getter!(fmi2GetBoolean, Boolean, get_boolean);

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut FmiString,
) -> Status {
    const F: &str = "fmi2GetString";
    with(c, F, |i| {
        let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
            return null_arg(i, F, "vr[]", nvr);
        };
        let Some(out) = (unsafe { slice_mut(value, nvr) }) else {
            return null_arg(i, F, "value[]", nvr);
        };
        match i.get_string(vrs) {
            Ok(strings) => {
                for (o, s) in out.iter_mut().zip(strings) {
                    *o = s.as_ptr();
                }
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

macro_rules! setter {
    ($fname:ident, $ty:ty, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(
            c: Component,
            vr: *const ValueReference,
            nvr: usize,
            value: *const $ty,
        ) -> Status {
            const F: &str = stringify!($fname);
            with(c, F, |i| {
                let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
                    return null_arg(i, F, "vr[]", nvr);
                };
                let Some(vals) = (unsafe { slice(value, nvr) }) else {
                    return null_arg(i, F, "value[]", nvr);
                };
                i.log_call(|| format!("{F}(vr={vrs:?}, value={vals:?})"));
                i.$method(vrs, vals)
            })
        }
    };
}

setter!(fmi2SetReal, Real, set_real);
setter!(fmi2SetInteger, Integer, set_integer);
setter!(fmi2SetBoolean, Boolean, set_boolean);

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *const FmiString,
) -> Status {
    const F: &str = "fmi2SetString";
    with(c, F, |i| {
        let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
            return null_arg(i, F, "vr[]", nvr);
        };
        if unsafe { slice(value, nvr) }.is_none() {
            return null_arg(i, F, "value[]", nvr);
        }
        i.set_string(vrs)
    })
}

// ---------------------------------------------------------------------------- FMU state

/// The snapshot behind `s`, if `s` is one this instance handed out and has not freed.
fn own_snapshot<'a>(i: &Inst, s: FmuStatePtr) -> Option<&'a mut Snapshot<M>> {
    if s.is_null() || !i.snapshots.contains(&(s as usize)) {
        return None;
    }
    // SAFETY: registered addresses are live Boxes of this instance.
    Some(unsafe { &mut *(s as *mut Snapshot<M>) })
}

fn store(i: &mut Inst, function: &str, slot: &mut FmuStatePtr, snap: Snapshot<M>) -> Status {
    if slot.is_null() {
        let b = Box::into_raw(Box::new(snap));
        i.snapshots.insert(b as usize);
        *slot = b as FmuStatePtr;
        return Status::Ok;
    }
    match own_snapshot(i, *slot) {
        Some(existing) => {
            *existing = snap;
            Status::Ok
        }
        None => i.error(
            function,
            "*FMUstate is neither NULL nor a state of this instance",
        ),
    }
}

/// # Safety
/// `state` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut FmuStatePtr) -> Status {
    const F: &str = "fmi2GetFMUstate";
    with(c, F, |i| {
        i.log_call(|| "fmi2GetFMUstate()".into());
        if state.is_null() || !state.is_aligned() {
            return i.error(F, "FMUstate is NULL");
        }
        let snap = match i.snapshot(F) {
            Ok(s) => s,
            Err(s) => return s,
        };
        store(i, F, unsafe { &mut *state }, snap)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(c: Component, state: FmuStatePtr) -> Status {
    const F: &str = "fmi2SetFMUstate";
    with(c, F, |i| {
        i.log_call(|| "fmi2SetFMUstate()".into());
        match own_snapshot(i, state) {
            Some(snap) => {
                let snap = snap.clone();
                i.restore(&snap)
            }
            None => i.error(
                F,
                "FMUstate is not a state of this instance (NULL, freed, or foreign)",
            ),
        }
    })
}

/// # Safety
/// `state` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut FmuStatePtr) -> Status {
    const F: &str = "fmi2FreeFMUstate";
    with(c, F, |i| {
        i.log_call(|| "fmi2FreeFMUstate()".into());
        if let Err(s) = i.check(F, allowed::FMU_STATE) {
            return s;
        }
        if state.is_null() || !state.is_aligned() {
            return i.error(F, "FMUstate is NULL");
        }
        let slot = unsafe { &mut *state };
        if slot.is_null() {
            return Status::Ok;
        }
        if !i.snapshots.remove(&(*slot as usize)) {
            return i.error(
                F,
                "*FMUstate is not a state of this instance (already freed, or foreign)",
            );
        }
        drop(unsafe { Box::from_raw(*slot as *mut Snapshot<M>) });
        *slot = std::ptr::null_mut();
        Status::Ok
    })
}

/// # Safety
/// `size` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    state: FmuStatePtr,
    size: *mut usize,
) -> Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    with(c, F, |i| {
        if size.is_null() || !size.is_aligned() {
            return i.error(F, "size is NULL");
        }
        let Some(snap) = own_snapshot(i, state) else {
            return i.error(F, "FMUstate is not a state of this instance");
        };
        let snap = snap.clone();
        match i.serialize(&snap) {
            Ok(bytes) => {
                unsafe { *size = bytes.len() };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// # Safety
/// `bytes` holds `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    state: FmuStatePtr,
    bytes: *mut Byte,
    size: usize,
) -> Status {
    const F: &str = "fmi2SerializeFMUstate";
    with(c, F, |i| {
        let Some(snap) = own_snapshot(i, state) else {
            return i.error(F, "FMUstate is not a state of this instance");
        };
        let snap = snap.clone();
        let data = match i.serialize(&snap) {
            Ok(d) => d,
            Err(s) => return s,
        };
        if size < data.len() {
            return i.error(
                F,
                &format!(
                    "the buffer holds {size} bytes; the state needs {}",
                    data.len()
                ),
            );
        }
        let Some(out) = (unsafe { slice_mut(bytes as *mut u8, data.len()) }) else {
            return null_arg(i, F, "serializedState[]", size);
        };
        out.copy_from_slice(&data);
        Status::Ok
    })
}

/// # Safety
/// `bytes` holds `size` readable bytes; `state` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    bytes: *const Byte,
    size: usize,
    state: *mut FmuStatePtr,
) -> Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    with(c, F, |i| {
        if state.is_null() || !state.is_aligned() {
            return i.error(F, "FMUstate is NULL");
        }
        let Some(data) = (unsafe { slice(bytes as *const u8, size) }) else {
            return null_arg(i, F, "serializedState[]", size);
        };
        match i.deserialize(data) {
            Ok(snap) => store(i, F, unsafe { &mut *state }, snap),
            Err(s) => s,
        }
    })
}

// ---------------------------------------------------------------------------- derivatives

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _unknown: *const ValueReference,
    _n_unknown: usize,
    _known: *const ValueReference,
    _n_known: usize,
    _dv_known: *const Real,
    _dv_unknown: *mut Real,
) -> Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    with(c, F, |i| {
        if let Err(s) = i.check(F, allowed::DIRECTIONAL_DERIVATIVE) {
            return s;
        }
        i.error(
            F,
            "not provided: the modelDescription declares providesDirectionalDerivative = false",
        )
    })
}

/// # Safety
/// FMI 2.0 contract: the arrays hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    order: *const Integer,
    value: *const Real,
) -> Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    with(c, F, |i| {
        let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
            return null_arg(i, F, "vr[]", nvr);
        };
        let Some(orders) = (unsafe { slice(order, nvr) }) else {
            return null_arg(i, F, "order[]", nvr);
        };
        let Some(vals) = (unsafe { slice(value, nvr) }) else {
            return null_arg(i, F, "value[]", nvr);
        };
        i.log_call(|| format!("{F}(vr={vrs:?}, order={orders:?}, value={vals:?})"));
        i.set_real_input_derivatives(vrs, orders, vals)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _nvr: usize,
    _order: *const Integer,
    _value: *mut Real,
) -> Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    with(c, F, |i| {
        if let Err(s) = i.check(F, allowed::GET_OUTPUT_DERIVATIVES) {
            return s;
        }
        i.error(
            F,
            "not provided: the modelDescription declares maxOutputDerivativeOrder = 0",
        )
    })
}

// ---------------------------------------------------------------------------- stepping

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(
    c: Component,
    current_communication_point: Real,
    communication_step_size: Real,
    _no_set_fmu_state_prior_to_current_point: Boolean,
) -> Status {
    with(c, "fmi2DoStep", |i| {
        i.log_call(|| {
            format!("fmi2DoStep(t={current_communication_point}, h={communication_step_size})")
        });
        i.do_step(current_communication_point, communication_step_size)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: Component) -> Status {
    const F: &str = "fmi2CancelStep";
    with(c, F, |i| match i.check(F, allowed::CANCEL_STEP) {
        Ok(()) => Status::Ok,
        Err(s) => s,
    })
}

/// # Safety
/// `value` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: Component, kind: c_int, value: *mut Status) -> Status {
    const F: &str = "fmi2GetStatus";
    with(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        i.discard(F, &format!("status kind {kind} is not available: fmi2DoStepStatus is only defined after fmi2DoStep returned fmi2Pending, which this FMU never does"))
    })
}

/// # Safety
/// `value` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, value: *mut Real) -> Status {
    const F: &str = "fmi2GetRealStatus";
    with(c, F, |i| {
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        match i.last_successful_time() {
            Ok(_) if kind != LAST_SUCCESSFUL_TIME => i.discard(
                F,
                &format!("status kind {kind} is not available: fmi2LastSuccessfulTime (2) is the only Real status"),
            ),
            Ok(t) => {
                unsafe { *value = t };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// # Safety
/// `value` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Component,
    kind: c_int,
    value: *mut Integer,
) -> Status {
    const F: &str = "fmi2GetIntegerStatus";
    with(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        i.discard(
            F,
            &format!("status kind {kind} is not available: FMI 2.0 defines no Integer status"),
        )
    })
}

/// # Safety
/// `value` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Component,
    kind: c_int,
    value: *mut Boolean,
) -> Status {
    const F: &str = "fmi2GetBooleanStatus";
    with(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        if kind != TERMINATED {
            return i.discard(
                F,
                &format!("status kind {kind} is not available: fmi2Terminated (3) is the only Boolean status"),
            );
        }
        // This FMU never asks the master to end the simulation.
        unsafe { *value = FALSE };
        Status::Ok
    })
}

/// # Safety
/// `value` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Component,
    kind: c_int,
    value: *mut FmiString,
) -> Status {
    const F: &str = "fmi2GetStringStatus";
    with(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        i.discard(F, &format!("status kind {kind} is not available: fmi2PendingStatus is only defined while a step is pending, which never happens here"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::types::CallbackFunctions;

    unsafe extern "C" fn calloc_(n: usize, s: usize) -> *mut c_void {
        unsafe { libc::calloc(n, s) }
    }
    unsafe extern "C" fn free_(p: *mut c_void) {
        unsafe { libc::free(p) }
    }

    #[test]
    fn a_panic_inside_a_call_becomes_fatal_and_never_unwinds_into_the_master() {
        let cb = CallbackFunctions {
            logger: None,
            allocate_memory: Some(calloc_),
            free_memory: Some(free_),
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        };
        let guid = std::ffi::CString::new(M::GUID).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                c"p".as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let s = with(c, "fmi2Test", |_| panic!("deliberate"));
        std::panic::set_hook(prev);
        assert_eq!(s, Status::Fatal);
        // Fatal: everything but fmi2FreeInstance is refused.
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Error);
        assert_eq!(fmi2Reset(c), Status::Error);
        unsafe { fmi2FreeInstance(c) };
        assert_eq!(fmi2Reset(c), Status::Error, "freed");
    }
}

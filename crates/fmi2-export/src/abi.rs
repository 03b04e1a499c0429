//! The FMI 2.0 C API, generic over the [`Model`]: one function per `fmi2*` function, with the
//! C function's arguments and result. [`export_fmi2!`](crate::export_fmi2) exports them under
//! the C names; this is the only place raw pointers are touched.
//!
//! Every function unpacks and checks its pointers, finds its instance through the registry
//! (never dereferencing an unknown `fmi2Component`, nor one of another model), and runs inside
//! `catch_unwind`: a panic becomes fmi2Fatal with a log line and never unwinds into the master.
//!
//! # Safety
//! Each function's contract is the C function's (FMI 2.0): a pointer argument is NULL or valid
//! for what it announces (`n` elements, a NUL-terminated string, a writable slot), and calls
//! on one instance are not concurrent. Handles and FMU states need no trust: unknown ones are
//! refused.

#![allow(clippy::missing_safety_doc)]

pub(crate) mod callbacks;
pub mod exchange;
mod export;

use crate::instance::{Instance, Interface, allowed};
use crate::model::Model;
use crate::registry;
use crate::state::Snapshot;
use crate::sys::{
    Status, fmi2Boolean, fmi2Byte, fmi2CallbackFreeMemory, fmi2CallbackFunctions, fmi2CoSimulation,
    fmi2Component, fmi2Error, fmi2FMUstate, fmi2False, fmi2Integer, fmi2LastSuccessfulTime,
    fmi2ModelExchange, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, fmi2Terminated, fmi2Type,
    fmi2ValueReference,
};
use callbacks::Logger;
use std::any::TypeId;
use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// What the registry points at: the instance and how to give its memory back.
#[repr(C)]
struct Block<M: Model> {
    /// First, at the same offset for every model, so that a handle of another model's instance
    /// (the registry is the process's) is told apart before its type is assumed.
    model: TypeId,
    free_memory: fmi2CallbackFreeMemory,
    inst: Instance<M>,
}

/// The live `Block<M>` behind a handle.
fn block<M: Model>(c: fmi2Component) -> Option<*mut Block<M>> {
    let p = registry::lookup(c)?;
    // SAFETY: the registry only holds pointers to live Blocks, which are repr(C) and begin
    // with their model's TypeId.
    let model = unsafe { *(p as *const TypeId) };
    (model == TypeId::of::<M>()).then_some(p as *mut Block<M>)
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
fn with<M: Model>(
    c: fmi2Component,
    function: &'static str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> fmi2Status {
    let Some(p) = block::<M>(c) else {
        return fmi2Error;
    };
    // SAFETY: a live Block written by `instantiate`, and FMI forbids concurrent calls on one
    // instance, so this is the only reference.
    let inst = unsafe { &mut (*p).inst };
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(e) => inst.fatal(function, &panic_text(&*e)),
    }
    .raw()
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
unsafe fn c_str<'a>(s: fmi2String) -> Option<&'a CStr> {
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) })
}

fn null_arg<M: Model>(inst: &mut Instance<M>, function: &str, what: &str, n: usize) -> Status {
    inst.error(
        function,
        &format!("{what} is NULL (or misaligned) but {n} values were announced"),
    )
}

// ---------------------------------------------------------------------------- platform

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

// ---------------------------------------------------------------------------- lifecycle

/// # Safety
/// String arguments NULL or NUL-terminated; `functions` NULL or valid until
/// fmi2FreeInstance.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| unsafe {
        instantiate_::<M>(instance_name, fmu_type, fmu_guid, functions, logging_on)
    }));
    result.unwrap_or(std::ptr::null_mut())
}

unsafe fn instantiate_<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    // Without callbacks there is nobody to tell why.
    if functions.is_null() || !functions.is_aligned() {
        return std::ptr::null_mut();
    }
    let cb = unsafe { &*functions };
    // SAFETY: the master's callbacks, valid until fmi2FreeInstance (FMI 2.0).
    let log = unsafe { Logger::new(cb.logger, cb.componentEnvironment) };
    let name = match unsafe { c_str(instance_name) } {
        Some(n) if !n.is_empty() => n.to_owned(),
        _ => {
            let fmu = CString::new(M::MODEL_IDENTIFIER).unwrap_or_default();
            log.log(
                &fmu,
                Status::Error,
                c"logStatusError",
                "fmi2Instantiate: instanceName is NULL or empty",
            );
            return std::ptr::null_mut();
        }
    };
    let refuse = |msg: String| {
        log.log(
            &name,
            Status::Error,
            c"logStatusError",
            &format!("fmi2Instantiate: {msg}"),
        );
        std::ptr::null_mut()
    };
    let interface = match fmu_type {
        t if t == fmi2CoSimulation => Interface::CoSimulation,
        t if t == fmi2ModelExchange && M::MODEL_EXCHANGE => Interface::ModelExchange,
        t if t == fmi2ModelExchange => {
            return refuse(format!(
                "fmuType = {t} (fmi2ModelExchange) refused: this FMU implements Co-Simulation \
                 (fmi2CoSimulation = 1) only"
            ));
        }
        t => {
            return refuse(format!(
                "fmuType = {t} refused: it must be fmi2ModelExchange (0) or fmi2CoSimulation (1)"
            ));
        }
    };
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
    let (Some(alloc), Some(free)) = (cb.allocateMemory, cb.freeMemory) else {
        return refuse("the callbacks allocateMemory and freeMemory are required (FMI 2.0)".into());
    };
    let size = size_of::<Block<M>>();
    let p = unsafe { alloc(1, size) } as *mut Block<M>;
    if p.is_null() {
        return refuse(format!(
            "allocateMemory(1, {size}) returned NULL: out of memory"
        ));
    }
    if !p.is_aligned() {
        unsafe { free(p as *mut c_void) };
        return refuse(format!(
            "allocateMemory returned memory not aligned to {} bytes",
            align_of::<Block<M>>()
        ));
    }
    let inst = Instance::<M>::new(name.clone(), log, logging_on != fmi2False, interface);
    // SAFETY: p is non-NULL, aligned and large enough for a Block.
    unsafe {
        p.write(Block {
            model: TypeId::of::<M>(),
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
/// None: a handle that is not a live instance of `M` is ignored.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if block::<M>(c).is_none() {
        return;
    }
    let Some(p) = registry::remove(c) else { return };
    let p = p as *mut Block<M>;
    let _ = catch_unwind(AssertUnwindSafe(|| unsafe {
        let free = (*p).free_memory;
        for s in (*p).inst.snapshots.drain() {
            drop(Box::from_raw(s as *mut Snapshot<M>));
        }
        std::ptr::drop_in_place(p);
        free(p as *mut c_void);
    }));
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with::<M>(c, "fmi2SetupExperiment", |i| {
        i.log_call(|| {
            format!("fmi2SetupExperiment(toleranceDefined={tolerance_defined}, tolerance={tolerance}, startTime={start_time}, stopTimeDefined={stop_time_defined}, stopTime={stop_time})")
        });
        let tol = (tolerance_defined != fmi2False).then_some(tolerance);
        let stop = (stop_time_defined != fmi2False).then_some(stop_time);
        i.setup_experiment(tol, start_time, stop)
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2EnterInitializationMode", |i| {
        i.log_call(|| "fmi2EnterInitializationMode()".into());
        i.enter_initialization_mode()
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2ExitInitializationMode", |i| {
        i.log_call(|| "fmi2ExitInitializationMode()".into());
        i.exit_initialization_mode()
    })
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2Terminate", |i| {
        i.log_call(|| "fmi2Terminate()".into());
        i.terminate()
    })
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2Reset", |i| {
        i.log_call(|| "fmi2Reset()".into());
        i.reset()
    })
}

/// # Safety
/// FMI 2.0 contract for `categories`.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetDebugLogging";
    with::<M>(c, F, |i| {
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
        i.set_debug_logging(logging_on != fmi2False, &names)
    })
}

// ---------------------------------------------------------------------------- values

macro_rules! getter {
    ($fname:ident, $cname:literal, $ty:ty) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        pub unsafe fn $fname<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> fmi2Status {
            const F: &str = $cname;
            with::<M>(c, F, |i| {
                let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
                    return null_arg(i, F, "vr[]", nvr);
                };
                let Some(out) = (unsafe { slice_mut(value, nvr) }) else {
                    return null_arg(i, F, "value[]", nvr);
                };
                let s = i.$fname(vrs, out);
                i.log_call(|| format!("{F}(vr={vrs:?}) -> {out:?}"));
                s
            })
        }
    };
}

getter!(get_real, "fmi2GetReal", fmi2Real);
getter!(get_integer, "fmi2GetInteger", fmi2Integer);
getter!(get_boolean, "fmi2GetBoolean", fmi2Boolean);

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetString";
    with::<M>(c, F, |i| {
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
    ($fname:ident, $cname:literal, $ty:ty) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        pub unsafe fn $fname<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $ty,
        ) -> fmi2Status {
            const F: &str = $cname;
            with::<M>(c, F, |i| {
                let Some(vrs) = (unsafe { slice(vr, nvr) }) else {
                    return null_arg(i, F, "vr[]", nvr);
                };
                let Some(vals) = (unsafe { slice(value, nvr) }) else {
                    return null_arg(i, F, "value[]", nvr);
                };
                i.log_call(|| format!("{F}(vr={vrs:?}, value={vals:?})"));
                i.$fname(vrs, vals)
            })
        }
    };
}

setter!(set_real, "fmi2SetReal", fmi2Real);
setter!(set_integer, "fmi2SetInteger", fmi2Integer);
setter!(set_boolean, "fmi2SetBoolean", fmi2Boolean);

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetString";
    with::<M>(c, F, |i| {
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
fn own_snapshot<'a, M: Model>(i: &Instance<M>, s: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    if s.is_null() || !i.snapshots.contains(&(s as usize)) {
        return None;
    }
    // SAFETY: registered addresses are live Boxes of this instance.
    Some(unsafe { &mut *(s as *mut Snapshot<M>) })
}

fn store<M: Model>(
    i: &mut Instance<M>,
    function: &str,
    slot: &mut fmi2FMUstate,
    snap: Snapshot<M>,
) -> Status {
    if slot.is_null() {
        let b = Box::into_raw(Box::new(snap));
        i.snapshots.insert(b as usize);
        *slot = b as fmi2FMUstate;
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
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    with::<M>(c, F, |i| {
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

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    with::<M>(c, F, |i| {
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
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    with::<M>(c, F, |i| {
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
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    with::<M>(c, F, |i| {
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
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    with::<M>(c, F, |i| {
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
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    with::<M>(c, F, |i| {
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

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    with::<M>(c, F, |i| {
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
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    with::<M>(c, F, |i| {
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

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    with::<M>(c, F, |i| {
        if let Err(s) = i.check_in(F, Interface::CoSimulation, allowed::GET_OUTPUT_DERIVATIVES) {
            return s;
        }
        i.error(
            F,
            "not provided: the modelDescription declares maxOutputDerivativeOrder = 0",
        )
    })
}

// ---------------------------------------------------------------------------- stepping

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    with::<M>(c, "fmi2DoStep", |i| {
        i.log_call(|| {
            format!("fmi2DoStep(t={current_communication_point}, h={communication_step_size})")
        });
        i.do_step(current_communication_point, communication_step_size)
    })
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    const F: &str = "fmi2CancelStep";
    with::<M>(c, F, |i| {
        match i.check_in(F, Interface::CoSimulation, allowed::CANCEL_STEP) {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    })
}

/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    const F: &str = "fmi2GetStatus";
    with::<M>(c, F, |i| {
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
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealStatus";
    with::<M>(c, F, |i| {
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        match i.last_successful_time() {
            Ok(_) if kind != fmi2LastSuccessfulTime => i.discard(
                F,
                &format!("status kind {kind} is not available: fmi2LastSuccessfulTime (2) is the only fmi2Real status"),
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
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    const F: &str = "fmi2GetIntegerStatus";
    with::<M>(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        i.discard(
            F,
            &format!("status kind {kind} is not available: FMI 2.0 defines no fmi2Integer status"),
        )
    })
}

/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2GetBooleanStatus";
    with::<M>(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        if kind != fmi2Terminated {
            return i.discard(
                F,
                &format!("status kind {kind} is not available: fmi2Terminated (3) is the only fmi2Boolean status"),
            );
        }
        // This FMU never asks the master to end the simulation.
        unsafe { *value = fmi2False };
        Status::Ok
    })
}

/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2GetStringStatus";
    with::<M>(c, F, |i| {
        if let Err(s) = i.check_status_call(F) {
            return s;
        }
        if value.is_null() || !value.is_aligned() {
            return i.error(F, "value is NULL");
        }
        i.discard(F, &format!("status kind {kind} is not available: fmi2PendingStatus is only defined while a step is pending, which never happens here"))
    })
}

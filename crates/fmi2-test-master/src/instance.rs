//! One FMU instance with its own log sink, and typed calls of the `fmi2*` functions.

use crate::{Master, Options, Sink, c_string, status};
use fmi2_sys::{
    Fmi2Functions, Status, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2StatusKind,
    fmi2ValueReference,
};
use std::ffi::{CStr, CString, c_char};

/// An instance; frees itself on drop. FMI lets an instance be called from any thread, one call
/// at a time, so it may move between threads.
pub struct Instance {
    master: Master,
    c: fmi2Component,
    name: CString,
    sink: Box<Sink>,
    // The FMU may keep the pointer to its callbacks until it is freed.
    _callbacks: Box<fmi2CallbackFunctions>,
}

// SAFETY: the component is only called through `&self`/`&mut self`, so one call at a time, and
// FMI 2.0 allows those calls from any thread.
unsafe impl Send for Instance {}

type Vr = fmi2ValueReference;

impl Instance {
    pub(crate) fn new(
        master: Master,
        name: &str,
        guid: &str,
        options: Options,
    ) -> Result<Instance, Vec<String>> {
        let sink = Sink::new();
        let (allocate, free) = options.allocator.functions();
        let callbacks = Box::new(fmi2CallbackFunctions {
            allocateMemory: Some(allocate),
            freeMemory: Some(free),
            ..sink.callbacks()
        });
        let name = c_string(name);
        let c = master.instantiate_raw(
            Some(&name),
            Some(&c_string(guid)),
            options.resource_location,
            Some(&*callbacks),
            options.visible,
            options.logging_on,
        );
        if c.is_null() {
            return Err(sink.take_log());
        }
        Ok(Instance {
            master,
            c,
            name,
            sink,
            _callbacks: callbacks,
        })
    }

    /// The raw component handle, for calls the typed helpers do not make.
    pub fn c(&self) -> fmi2Component {
        self.c
    }

    pub fn fns(&self) -> &'static Fmi2Functions {
        self.master.fns()
    }

    pub fn master(&self) -> Master {
        self.master
    }

    /// The instance name given to fmi2Instantiate.
    pub fn name(&self) -> &CStr {
        &self.name
    }

    pub fn sink(&self) -> &Sink {
        &self.sink
    }

    /// The lines logged so far as `[status] category: message`, removed from the sink.
    pub fn take_log(&self) -> Vec<String> {
        self.sink.take_log()
    }

    /// The last line logged (empty if none), left in the sink.
    pub fn last_log(&self) -> String {
        self.sink.last_log()
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&CStr]) -> Status {
        let cats: Vec<*const c_char> = categories.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `cats` holds `len` valid C strings.
        status(unsafe {
            (self.fns().fmi2SetDebugLogging)(self.c, on as i32, cats.len(), cats.as_ptr())
        })
    }

    /// fmi2SetupExperiment without tolerance, with a stop time if given.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> Status {
        // SAFETY: plain values.
        status(unsafe {
            (self.fns().fmi2SetupExperiment)(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        })
    }

    pub fn enter(&self) -> Status {
        // SAFETY: plain call on our component.
        status(unsafe { (self.fns().fmi2EnterInitializationMode)(self.c) })
    }

    pub fn exit(&self) -> Status {
        // SAFETY: plain call on our component.
        status(unsafe { (self.fns().fmi2ExitInitializationMode)(self.c) })
    }

    /// setup(0) + enter + exit, each asserted fmi2OK.
    pub fn init(&self) {
        assert_eq!(self.setup(0.0, None), Status::Ok, "{:?}", self.take_log());
        assert_eq!(self.enter(), Status::Ok, "{:?}", self.take_log());
        assert_eq!(self.exit(), Status::Ok, "{:?}", self.take_log());
    }

    pub fn terminate(&self) -> Status {
        // SAFETY: plain call on our component.
        status(unsafe { (self.fns().fmi2Terminate)(self.c) })
    }

    pub fn reset(&self) -> Status {
        // SAFETY: plain call on our component.
        status(unsafe { (self.fns().fmi2Reset)(self.c) })
    }

    pub fn set_real(&self, vrs: &[Vr], values: &[f64]) -> Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        status(unsafe {
            (self.fns().fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    pub fn set_integer(&self, vrs: &[Vr], values: &[i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        status(unsafe {
            (self.fns().fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    pub fn set_boolean(&self, vrs: &[Vr], values: &[i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        status(unsafe {
            (self.fns().fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    /// fmi2SetRealInputDerivatives with one order per value reference.
    pub fn set_real_input_derivatives(&self, vrs: &[Vr], orders: &[i32], values: &[f64]) -> Status {
        assert!(orders.len() == vrs.len() && values.len() == vrs.len());
        // SAFETY: the three arrays hold `vrs.len()` elements.
        status(unsafe {
            (self.fns().fmi2SetRealInputDerivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_ptr(),
            )
        })
    }

    /// The values with fmi2OK; the status otherwise.
    pub fn get_real(&self, vrs: &[Vr]) -> Result<Vec<f64>, Status> {
        let (s, y) = self.get_real_raw(vrs);
        if s == Status::Ok { Ok(y) } else { Err(s) }
    }

    /// The status and whatever the FMU wrote over NaN-filled values.
    pub fn get_real_raw(&self, vrs: &[Vr]) -> (Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.fns().fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (status(s), out)
    }

    pub fn get_integer(&self, vrs: &[Vr]) -> Result<Vec<i32>, Status> {
        let mut out = vec![0; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        match status(unsafe {
            (self.fns().fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }) {
            Status::Ok => Ok(out),
            s => Err(s),
        }
    }

    pub fn get_boolean(&self, vrs: &[Vr]) -> Result<Vec<i32>, Status> {
        let mut out = vec![0; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        match status(unsafe {
            (self.fns().fmi2GetBoolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }) {
            Status::Ok => Ok(out),
            s => Err(s),
        }
    }

    /// One communication step with noSetFMUStatePriorToCurrentPoint = true.
    pub fn step(&self, t: f64, h: f64) -> Status {
        self.do_step(t, h, true)
    }

    pub fn do_step(&self, t: f64, h: f64, no_set_state_prior: bool) -> Status {
        // SAFETY: plain values.
        status(unsafe { (self.fns().fmi2DoStep)(self.c, t, h, no_set_state_prior as i32) })
    }

    /// Steps from `t0` to `t1` with communication step `h` (the last one shorter if needed);
    /// the first status other than fmi2OK ends it.
    pub fn run(&self, t0: f64, t1: f64, h: f64) -> Status {
        let n = ((t1 - t0) / h - 1e-9).ceil() as usize;
        let mut t = t0;
        for k in 0..n {
            let next = if k + 1 == n {
                t1
            } else {
                t0 + (k + 1) as f64 * h
            };
            let s = self.step(t, next - t);
            if s != Status::Ok {
                return s;
            }
            t = next;
        }
        Status::Ok
    }

    /// fmi2GetRealStatus of `kind`.
    pub fn get_real_status(&self, kind: fmi2StatusKind) -> Result<f64, Status> {
        let mut x = f64::NAN;
        // SAFETY: `x` is a valid out-pointer.
        match status(unsafe { (self.fns().fmi2GetRealStatus)(self.c, kind, &mut x) }) {
            Status::Ok => Ok(x),
            s => Err(s),
        }
    }

    /// fmi2GetFMUstate into a new state; asserted fmi2OK.
    pub fn get_state(&self) -> fmi2FMUstate {
        self.try_get_state()
            .unwrap_or_else(|s| panic!("fmi2GetFMUstate: {s:?}: {:?}", self.take_log()))
    }

    pub fn try_get_state(&self) -> Result<fmi2FMUstate, Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `s` is a valid out-pointer.
        match status(unsafe { (self.fns().fmi2GetFMUstate)(self.c, &mut s) }) {
            Status::Ok => Ok(s),
            st => Err(st),
        }
    }

    /// # Safety
    /// `s` is a live state of this FMU (from [`Instance::get_state`] or
    /// [`Instance::deserialize`] of any of its instances), or the FMU validates state pointers.
    pub unsafe fn set_state(&self, s: fmi2FMUstate) -> Status {
        // SAFETY: as the caller promises.
        status(unsafe { (self.fns().fmi2SetFMUstate)(self.c, s) })
    }

    /// fmi2FreeFMUstate; the FMU sets `*s` to NULL.
    ///
    /// # Safety
    /// As [`Instance::set_state`].
    pub unsafe fn free_state(&self, s: &mut fmi2FMUstate) -> Status {
        // SAFETY: `s` is a valid in/out pointer; `*s` as the caller promises.
        status(unsafe { (self.fns().fmi2FreeFMUstate)(self.c, s) })
    }

    /// The serialized bytes of `s`; each call asserted fmi2OK.
    ///
    /// # Safety
    /// As [`Instance::set_state`].
    pub unsafe fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        // SAFETY: as the caller promises.
        unsafe { self.try_serialize(s) }
            .unwrap_or_else(|st| panic!("serializing: {st:?}: {:?}", self.take_log()))
    }

    /// # Safety
    /// As [`Instance::set_state`].
    pub unsafe fn try_serialize(&self, s: fmi2FMUstate) -> Result<Vec<u8>, Status> {
        let mut n = 0usize;
        // SAFETY: `n` is a valid out-pointer; `s` as the caller promises.
        let st = status(unsafe { (self.fns().fmi2SerializedFMUstateSize)(self.c, s, &mut n) });
        if st != Status::Ok {
            return Err(st);
        }
        let mut bytes = vec![0u8; n];
        // SAFETY: `bytes` holds `n` bytes.
        let st = status(unsafe {
            (self.fns().fmi2SerializeFMUstate)(self.c, s, bytes.as_mut_ptr() as *mut c_char, n)
        });
        if st != Status::Ok {
            return Err(st);
        }
        Ok(bytes)
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` holds `len` bytes; `s` is a valid out-pointer.
        match status(unsafe {
            (self.fns().fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut s,
            )
        }) {
            Status::Ok => Ok(s),
            st => Err(st),
        }
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: our component, freed once; the sink and callbacks outlive the call.
        unsafe { (self.fns().fmi2FreeInstance)(self.c) };
    }
}

//! [`Instance`]: one FMU instance (`fmi2Component`) with a safe API.
//!
//! Status policy: `fmi2OK` and `fmi2Warning` are success (a warning's log
//! lines stay in the instance's log, see [`Instance::drain_log`]);
//! `fmi2Discard`, `fmi2Error`, `fmi2Fatal`, `fmi2Pending` and out-of-range
//! values ([`StatusCode::OutOfRange`], a broken FMU) become
//! [`Error::CallFailed`] carrying the log lines the FMU emitted during that
//! call. After `fmi2Fatal` no further call is made to any instance of the FMU
//! (not even `fmi2FreeInstance`, as the standard demands).

use std::ffi::{CString, c_char, c_void};
use std::ptr::NonNull;
use std::sync::Arc;

use fmi2_sys::{
    Fmi2Functions, Status, fmi2Boolean, fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component,
    fmi2False, fmi2Status, fmi2String, fmi2True,
};

use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::raw::{LogLine, LogSink, StatusCode, StatusKind, callback_functions, string_or_empty};

/// A Co-Simulation instance. `Send` (move it to a worker thread) but not
/// `Sync`: FMI allows no concurrent calls on one instance. All methods take
/// `&self` so that an [`FmuState`](crate::FmuState) can borrow the
/// instance while it is being stepped. Dropping it calls `fmi2FreeInstance`.
///
/// ```compile_fail,E0277
/// fn shared_between_threads<T: Sync>() {}
/// shared_between_threads::<fmi2_import::Instance>();
/// ```
///
/// A state snapshot cannot outlive its instance:
///
/// ```compile_fail,E0505
/// # fn f(fmu: std::sync::Arc<fmi2_import::Fmu>) -> fmi2_import::Result<()> {
/// let inst = fmu.instantiate("a", false)?;
/// let state = inst.get_state()?;
/// drop(inst);
/// drop(state);
/// # Ok(()) }
/// ```
pub struct Instance {
    component: NonNull<c_void>,
    fmu: Arc<Fmu>,
    name: String,
    /// Owned (from `Box::into_raw`); the FMU holds a pointer to it until
    /// `fmi2FreeInstance`.
    callbacks: NonNull<fmi2CallbackFunctions>,
    /// `componentEnvironment`: the FMU's log lines for this instance.
    sink: Arc<LogSink>,
}

// SAFETY: an instance may be used from any thread, one thread at a time
// (FMI 2.0 puts no thread affinity on instances). `Instance` is not `Sync`,
// so `&Instance` (and hence every FMU call on it) stays on one thread.
unsafe impl Send for Instance {}

fn fmi_bool(b: bool) -> fmi2Boolean {
    if b { fmi2True } else { fmi2False }
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}

fn c_string(s: &str) -> Result<CString> {
    CString::new(s).map_err(|_| Error::NulInString(s.to_owned()))
}

impl Instance {
    /// `fmi2Instantiate` as Co-Simulation with `visible = false`. A NULL
    /// result gives [`Error::InstantiateFailed`] with the FMU's log lines
    /// (for example a GUID mismatch).
    pub fn new(fmu: Arc<Fmu>, name: &str, logging_on: bool) -> Result<Instance> {
        if fmu.is_fatal() {
            return Err(Error::FmuFatal {
                function: "fmi2Instantiate",
            });
        }
        let c_name = c_string(name)?;
        let guid = c_string(&fmu.model_description().guid)?;
        let uri = c_string(&fmu.resource_uri())?;
        let sink = Arc::new(LogSink::new());
        let callbacks = Box::new(callback_functions(&sink));
        let callbacks = NonNull::from(Box::leak(callbacks));
        // SAFETY: all strings are NUL-terminated and outlive the call (the
        // FMU must copy what it keeps); `callbacks` and the sink it points to
        // stay alive until after fmi2FreeInstance (see Drop).
        let component = unsafe {
            (fmu.library().functions().fmi2Instantiate)(
                c_name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                callbacks.as_ptr(),
                fmi2False,
                fmi_bool(logging_on),
            )
        };
        match NonNull::new(component) {
            Some(component) => Ok(Instance {
                component,
                fmu,
                name: name.to_owned(),
                callbacks,
                sink,
            }),
            None => {
                // SAFETY: from Box::leak above; the FMU refused the instance
                // and keeps no pointer to the callbacks.
                drop(unsafe { Box::from_raw(callbacks.as_ptr()) });
                Err(Error::InstantiateFailed {
                    instance: name.to_owned(),
                    log: sink.drain(),
                })
            }
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// Take the log lines collected so far (at most
    /// [`MAX_LOG_LINES`](crate::MAX_LOG_LINES) are kept).
    pub fn drain_log(&self) -> Vec<LogLine> {
        self.sink.drain()
    }

    /// Run one FMI call and turn its status into a `Result`.
    pub(crate) fn call(
        &self,
        function: &'static str,
        f: impl FnOnce(&Fmi2Functions, fmi2Component) -> fmi2Status,
    ) -> Result<StatusCode> {
        if self.fmu.is_fatal() {
            return Err(Error::FmuFatal { function });
        }
        let mark = self.sink.mark();
        let status =
            StatusCode::from_raw(f(self.fmu.library().functions(), self.component.as_ptr()));
        if status.is_success() {
            return Ok(status);
        }
        if status == Status::Fatal {
            self.fmu.set_fatal();
        }
        Err(Error::CallFailed {
            function,
            status,
            instance: self.name.clone(),
            log: self.sink.since(mark),
        })
    }

    /// `fmi2SetDebugLogging`. An empty `categories` means all categories.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Result<()> {
        let owned = categories
            .iter()
            .map(|c| c_string(c))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        self.call("fmi2SetDebugLogging", |f, c| {
            // SAFETY: ptrs holds ptrs.len() valid C strings.
            unsafe { (f.fmi2SetDebugLogging)(c, fmi_bool(on), ptrs.len(), ptrs.as_ptr()) }
        })?;
        Ok(())
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        self.call("fmi2SetupExperiment", |f, c| {
            // SAFETY: plain values.
            unsafe {
                (f.fmi2SetupExperiment)(
                    c,
                    fmi_bool(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    start_time,
                    fmi_bool(stop_time.is_some()),
                    stop_time.unwrap_or(0.0),
                )
            }
        })?;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&self) -> Result<()> {
        // SAFETY (all component-only calls below): `c` is this live instance.
        self.call("fmi2EnterInitializationMode", |f, c| unsafe {
            (f.fmi2EnterInitializationMode)(c)
        })?;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Result<()> {
        self.call("fmi2ExitInitializationMode", |f, c| unsafe {
            (f.fmi2ExitInitializationMode)(c)
        })?;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> Result<()> {
        self.call("fmi2Terminate", |f, c| unsafe { (f.fmi2Terminate)(c) })?;
        Ok(())
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> Result<()> {
        self.call("fmi2Reset", |f, c| unsafe { (f.fmi2Reset)(c) })?;
        Ok(())
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    pub fn do_step(&self, t: f64, h: f64) -> Result<()> {
        self.do_step_with(t, h, true)
    }

    /// `fmi2DoStep` with an explicit `noSetFMUStatePriorToCurrentPoint`.
    pub fn do_step_with(&self, t: f64, h: f64, no_set_prior: bool) -> Result<()> {
        self.call("fmi2DoStep", |f, c| {
            // SAFETY: plain values.
            unsafe { (f.fmi2DoStep)(c, t, h, fmi_bool(no_set_prior)) }
        })?;
        Ok(())
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&self) -> Result<()> {
        self.call("fmi2CancelStep", |f, c| unsafe { (f.fmi2CancelStep)(c) })?;
        Ok(())
    }

    // ---- value access by value reference --------------------------------

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; vrs.len()];
        self.get_real_into(vrs, &mut out)?;
        Ok(out)
    }

    /// `fmi2GetReal` into a caller's buffer (`out.len() == vrs.len()`).
    pub fn get_real_into(&self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        check_len("fmi2GetReal", vrs.len(), out.len())?;
        self.call("fmi2GetReal", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2GetReal)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
        })?;
        Ok(())
    }

    /// `fmi2GetInteger` (also for Enumeration variables).
    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>> {
        let mut out = vec![0; vrs.len()];
        self.call("fmi2GetInteger", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2GetInteger)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
        })?;
        Ok(out)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32]) -> Result<Vec<bool>> {
        let mut out: Vec<fmi2Boolean> = vec![fmi2False; vrs.len()];
        self.call("fmi2GetBoolean", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2GetBoolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
        })?;
        Ok(out.into_iter().map(|b| b != fmi2False).collect())
    }

    /// `fmi2GetString` (the FMU's strings are copied at once; NULL gives "").
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut out: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        self.call("fmi2GetString", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2GetString)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
        })?;
        // SAFETY: the FMU returned NULL or C strings valid until its next call.
        Ok(out
            .into_iter()
            .map(|p| unsafe { string_or_empty(p) })
            .collect())
    }

    /// `fmi2SetReal`.
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Result<()> {
        check_len("fmi2SetReal", vrs.len(), values.len())?;
        self.call("fmi2SetReal", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        })?;
        Ok(())
    }

    /// `fmi2SetInteger` (also for Enumeration variables).
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Result<()> {
        check_len("fmi2SetInteger", vrs.len(), values.len())?;
        self.call("fmi2SetInteger", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2SetInteger)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        })?;
        Ok(())
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> Result<()> {
        check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| fmi_bool(b)).collect();
        self.call("fmi2SetBoolean", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements.
            unsafe { (f.fmi2SetBoolean)(c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) }
        })?;
        Ok(())
    }

    /// `fmi2SetString`.
    pub fn set_string<S: AsRef<str>>(&self, vrs: &[u32], values: &[S]) -> Result<()> {
        check_len("fmi2SetString", vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|s| c_string(s.as_ref()))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        self.call("fmi2SetString", |f, c| {
            // SAFETY: both buffers hold vrs.len() elements; strings outlive the call.
            unsafe { (f.fmi2SetString)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
        })?;
        Ok(())
    }

    // ---- derivatives ------------------------------------------------------

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J * dv_known`.
    /// Requires `providesDirectionalDerivative`.
    pub fn get_directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
    ) -> Result<Vec<f64>> {
        if !self
            .fmu
            .model_description()
            .co_simulation
            .provides_directional_derivative
        {
            return Err(Error::NotSupported {
                capability: "providesDirectionalDerivative",
            });
        }
        check_len("fmi2GetDirectionalDerivative", knowns.len(), dv_known.len())?;
        let mut out = vec![0.0; unknowns.len()];
        self.call("fmi2GetDirectionalDerivative", |f, c| {
            // SAFETY: every buffer has the length passed with it.
            unsafe {
                (f.fmi2GetDirectionalDerivative)(
                    c,
                    unknowns.as_ptr(),
                    unknowns.len(),
                    knowns.as_ptr(),
                    knowns.len(),
                    dv_known.as_ptr(),
                    out.as_mut_ptr(),
                )
            }
        })?;
        Ok(out)
    }

    /// `fmi2SetRealInputDerivatives`. Requires `canInterpolateInputs`.
    pub fn set_real_input_derivatives(
        &self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<()> {
        if !self
            .fmu
            .model_description()
            .co_simulation
            .can_interpolate_inputs
        {
            return Err(Error::NotSupported {
                capability: "canInterpolateInputs",
            });
        }
        check_len("fmi2SetRealInputDerivatives", vrs.len(), orders.len())?;
        check_len("fmi2SetRealInputDerivatives", vrs.len(), values.len())?;
        self.call("fmi2SetRealInputDerivatives", |f, c| {
            // SAFETY: all buffers hold vrs.len() elements.
            unsafe {
                (f.fmi2SetRealInputDerivatives)(
                    c,
                    vrs.as_ptr(),
                    vrs.len(),
                    orders.as_ptr(),
                    values.as_ptr(),
                )
            }
        })?;
        Ok(())
    }

    /// `fmi2GetRealOutputDerivatives`. Requires `maxOutputDerivativeOrder >= 1`.
    pub fn get_real_output_derivatives(&self, vrs: &[u32], orders: &[i32]) -> Result<Vec<f64>> {
        if self
            .fmu
            .model_description()
            .co_simulation
            .max_output_derivative_order
            == 0
        {
            return Err(Error::NotSupported {
                capability: "maxOutputDerivativeOrder >= 1",
            });
        }
        check_len("fmi2GetRealOutputDerivatives", vrs.len(), orders.len())?;
        let mut out = vec![0.0; vrs.len()];
        self.call("fmi2GetRealOutputDerivatives", |f, c| {
            // SAFETY: all buffers hold vrs.len() elements.
            unsafe {
                (f.fmi2GetRealOutputDerivatives)(
                    c,
                    vrs.as_ptr(),
                    vrs.len(),
                    orders.as_ptr(),
                    out.as_mut_ptr(),
                )
            }
        })?;
        Ok(out)
    }

    // ---- status queries ---------------------------------------------------

    /// `fmi2GetStatus`.
    pub fn get_status(&self, kind: StatusKind) -> Result<StatusCode> {
        let mut v: fmi2Status = 0;
        self.call("fmi2GetStatus", |f, c| {
            // SAFETY: v is a valid out-pointer.
            unsafe { (f.fmi2GetStatus)(c, kind.raw(), &mut v) }
        })?;
        Ok(StatusCode::from_raw(v))
    }

    /// `fmi2GetRealStatus` (e.g. `StatusKind::LastSuccessfulTime`).
    pub fn get_real_status(&self, kind: StatusKind) -> Result<f64> {
        let mut v = 0.0;
        self.call("fmi2GetRealStatus", |f, c| {
            // SAFETY: v is a valid out-pointer.
            unsafe { (f.fmi2GetRealStatus)(c, kind.raw(), &mut v) }
        })?;
        Ok(v)
    }

    /// `fmi2GetIntegerStatus`.
    pub fn get_integer_status(&self, kind: StatusKind) -> Result<i32> {
        let mut v = 0;
        self.call("fmi2GetIntegerStatus", |f, c| {
            // SAFETY: v is a valid out-pointer.
            unsafe { (f.fmi2GetIntegerStatus)(c, kind.raw(), &mut v) }
        })?;
        Ok(v)
    }

    /// `fmi2GetBooleanStatus` (e.g. `StatusKind::Terminated`).
    pub fn get_boolean_status(&self, kind: StatusKind) -> Result<bool> {
        let mut v = fmi2False;
        self.call("fmi2GetBooleanStatus", |f, c| {
            // SAFETY: v is a valid out-pointer.
            unsafe { (f.fmi2GetBooleanStatus)(c, kind.raw(), &mut v) }
        })?;
        Ok(v != fmi2False)
    }

    /// `fmi2GetStringStatus`.
    pub fn get_string_status(&self, kind: StatusKind) -> Result<String> {
        let mut v: fmi2String = std::ptr::null();
        self.call("fmi2GetStringStatus", |f, c| {
            // SAFETY: v is a valid out-pointer.
            unsafe { (f.fmi2GetStringStatus)(c, kind.raw(), &mut v) }
        })?;
        // SAFETY: NULL or a C string owned by the FMU, copied at once.
        Ok(unsafe { string_or_empty(v) })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.fmu.is_fatal() {
            // SAFETY: the component is live and freed exactly once here; no
            // FmuState can outlive the instance (it borrows it).
            unsafe { (self.fmu.library().functions().fmi2FreeInstance)(self.component.as_ptr()) };
        }
        // SAFETY: from Box::leak in `new`; after fmi2FreeInstance the FMU no
        // longer uses it. (After fmi2Fatal the FMU is never called again.)
        drop(unsafe { Box::from_raw(self.callbacks.as_ptr()) });
    }
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("model", &self.fmu.model_description().model_name)
            .finish_non_exhaustive()
    }
}

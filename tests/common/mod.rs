//! A minimal FMI master in Rust for the tests: it calls the exported fmi2* functions of the
//! crate exactly as a C importer would, and collects each instance's log lines.
#![allow(dead_code)]

use hpis::binding::{GUID, vr};
use hpis::fmi2::abi::*;
use hpis::fmi2::types::{
    CO_SIMULATION, CallbackFunctions, Component, FmuStatePtr, LoggerFn, Status,
};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::Mutex;

/// The variadic logger, received as a non-variadic function: every log call of this FMU
/// passes exactly one variadic argument (the message for `"%s"`), and on the x86-64 System V
/// and AArch64 Linux ABIs that lands where a sixth pointer argument would.
unsafe extern "C" fn collect(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let sink = unsafe { &*(env as *const Mutex<Vec<String>>) };
    let fmt = unsafe { CStr::from_ptr(format) }.to_string_lossy();
    assert_eq!(fmt, "%s", "the FMU must log with a literal %s format");
    let cat = unsafe { CStr::from_ptr(category) }.to_string_lossy();
    let msg = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    sink.lock()
        .unwrap()
        .push(format!("[{status}] {cat}: {msg}"));
}

pub fn logger() -> LoggerFn {
    // SAFETY: see `collect`.
    unsafe { std::mem::transmute::<*const (), LoggerFn>(collect as *const ()) }
}

unsafe extern "C" fn calloc_(n: usize, size: usize) -> *mut c_void {
    unsafe { libc::calloc(n, size) }
}
unsafe extern "C" fn free_(p: *mut c_void) {
    unsafe { libc::free(p) }
}

/// One instance with its own log sink; frees itself on drop.
pub struct Fmu {
    pub c: Component,
    pub log: Box<Mutex<Vec<String>>>,
    pub callbacks: Box<CallbackFunctions>,
}

impl Fmu {
    pub fn new(name: &str) -> Fmu {
        Fmu::with_guid(name, GUID).expect("instantiates")
    }

    pub fn with_guid(name: &str, guid: &str) -> Result<Fmu, Vec<String>> {
        let log = Box::new(Mutex::new(Vec::new()));
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(logger()),
            allocate_memory: Some(calloc_),
            free_memory: Some(free_),
            step_finished: None,
            component_environment: &*log as *const _ as *mut c_void,
        });
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err(log.into_inner().unwrap());
        }
        Ok(Fmu { c, log, callbacks })
    }

    pub fn take_log(&self) -> Vec<String> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    pub fn last_log(&self) -> String {
        self.log.lock().unwrap().last().cloned().unwrap_or_default()
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> Status {
        fmi2SetupExperiment(
            self.c,
            0,
            0.0,
            start,
            stop.is_some() as i32,
            stop.unwrap_or(0.0),
        )
    }

    pub fn enter(&self) -> Status {
        fmi2EnterInitializationMode(self.c)
    }

    pub fn exit(&self) -> Status {
        fmi2ExitInitializationMode(self.c)
    }

    /// setup(0) + enter + exit.
    pub fn init(&self) {
        assert_eq!(self.setup(0.0, None), Status::Ok, "{:?}", self.take_log());
        assert_eq!(self.enter(), Status::Ok, "{:?}", self.take_log());
        assert_eq!(self.exit(), Status::Ok, "{:?}", self.take_log());
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> Status {
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> Status {
        unsafe { fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> Status {
        unsafe { fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, Status> {
        let mut out = vec![0.0; vrs.len()];
        match unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) } {
            Status::Ok => Ok(out),
            s => Err(s),
        }
    }

    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>, Status> {
        let mut out = vec![0; vrs.len()];
        match unsafe { fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) } {
            Status::Ok => Ok(out),
            s => Err(s),
        }
    }

    pub fn step(&self, t: f64, h: f64) -> Status {
        fmi2DoStep(self.c, t, h, 1)
    }

    /// Steps from `t0` to `t1` with communication step `h` (the last one shorter if needed).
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

    pub fn rms(&self) -> Vec<f64> {
        self.get_real(&RMS).expect("RMS outputs")
    }

    pub fn get_state(&self) -> FmuStatePtr {
        let mut s: FmuStatePtr = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi2GetFMUstate(self.c, &mut s) },
            Status::Ok,
            "{:?}",
            self.take_log()
        );
        s
    }

    pub fn serialize(&self, s: FmuStatePtr) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) },
            Status::Ok
        );
        let mut bytes = vec![0u8; n];
        assert_eq!(
            unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut c_char, n) },
            Status::Ok
        );
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuStatePtr, Status> {
        let mut s: FmuStatePtr = std::ptr::null_mut();
        match unsafe {
            fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s)
        } {
            Status::Ok => Ok(s),
            st => Err(st),
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// The six running-RMS outputs.
pub const RMS: [u32; 6] = [
    vr::RMS_BODY_ACC,
    vr::RMS_PITCH_ACC,
    vr::RMS_SWS_FRONT,
    vr::RMS_SWS_REAR,
    vr::RMS_DTL_FRONT,
    vr::RMS_DTL_REAR,
];

/// Largest relative difference of two vectors.
pub fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

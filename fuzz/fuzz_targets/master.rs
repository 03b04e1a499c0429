//! A minimal FMI master for the fuzz targets: the exported fmi2* functions called in-process,
//! with a logger that keeps each instance's lines.
#![allow(dead_code)]

use hpis::binding::{GUID, Hpis};
use hpis::fmi2::abi::*;
use hpis::fmi2::model::Model;
use hpis::fmi2::types::{
    CO_SIMULATION, CallbackFunctions, Component, FmuStatePtr, LoggerFn, Status,
};
use hpis::fmi2::vars::{Causality, FmiType};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::Mutex;

pub type Lines = Mutex<Vec<(i32, String)>>;

/// The variadic logger received as a non-variadic function: the FMU passes exactly one
/// variadic argument (the message for "%s"), which lands where a sixth pointer argument would
/// on x86-64 System V and AArch64 Linux.
unsafe extern "C" fn log(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let lines = unsafe { &*(env as *const Lines) };
    assert_eq!(
        unsafe { CStr::from_ptr(format) },
        c"%s",
        "a format other than %s"
    );
    let msg = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    lines.lock().unwrap().push((status, msg));
}

unsafe extern "C" fn calloc_(n: usize, s: usize) -> *mut c_void {
    unsafe { libc_calloc(n, s) }
}
unsafe extern "C" fn free_(p: *mut c_void) {
    unsafe { libc_free(p) }
}
unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, s: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

pub struct Inst {
    pub c: Component,
    pub lines: Box<Lines>,
}

impl Inst {
    pub fn new() -> Inst {
        let lines: Box<Lines> = Box::new(Mutex::new(Vec::new()));
        let cb = CallbackFunctions {
            logger: Some(unsafe { std::mem::transmute::<*const (), LoggerFn>(log as *const ()) }),
            allocate_memory: Some(calloc_),
            free_memory: Some(free_),
            step_finished: None,
            component_environment: &*lines as *const Lines as *mut c_void,
        };
        let guid = CString::new(GUID).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                c"fuzz".as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        Inst { c, lines }
    }

    pub fn take(&self) -> Vec<(i32, String)> {
        std::mem::take(&mut *self.lines.lock().unwrap())
    }

    /// After an fmi2Error: an error line naming `function` must have been logged.
    pub fn assert_reason(&self, function: &str) {
        let lines = self.take();
        assert!(
            lines.iter().any(|(s, m)| *s == Status::Error as i32
                && m.contains(function)
                && m.len() > function.len() + 20),
            "{function} returned fmi2Error without a reason naming it: {lines:?}"
        );
    }

    /// Checks a status: never fmi2Fatal (a panic inside the FMU) or anything but OK/Error,
    /// except fmi2Discard from a status query the FMU cannot answer (with its reason logged).
    pub fn expect(&self, function: &str, s: Status) -> bool {
        match s {
            Status::Ok | Status::Warning => {
                self.take();
                true
            }
            Status::Discard if function.ends_with("Status") => {
                let lines = self.take();
                assert!(
                    lines.iter().any(|(s, m)| *s == Status::Discard as i32 && m.contains(function)),
                    "{function} returned fmi2Discard without a reason: {lines:?}"
                );
                false
            }
            Status::Error => {
                self.assert_reason(function);
                false
            }
            other => panic!("{function} returned {other:?}: {:?}", self.take()),
        }
    }

    pub fn init(&self) {
        assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(self.c), Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(self.c), Status::Ok);
    }

    pub fn get_real(&self, vrs: &[u32]) -> (Status, Vec<f64>) {
        let mut y = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()) };
        (s, y)
    }

    /// Reads values: fmi2OK with finite values, or fmi2Error with a reason.
    pub fn read(&self, vrs: &[u32]) -> bool {
        let (s, y) = self.get_real(vrs);
        if self.expect("fmi2GetReal", s) {
            assert!(
                y.iter().all(|y| y.is_finite()),
                "fmi2GetReal returned OK with {y:?}"
            );
            true
        } else {
            false
        }
    }

    pub fn get_state(&self) -> Option<FmuStatePtr> {
        let mut s = std::ptr::null_mut();
        let st = unsafe { fmi2GetFMUstate(self.c, &mut s) };
        self.expect("fmi2GetFMUstate", st).then_some(s)
    }

    pub fn serialize(&self, s: FmuStatePtr) -> Option<Vec<u8>> {
        let mut n = 0usize;
        let st = unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) };
        if !self.expect("fmi2SerializedFMUstateSize", st) {
            return None;
        }
        let mut b = vec![0u8; n];
        let st = unsafe { fmi2SerializeFMUstate(self.c, s, b.as_mut_ptr() as *mut c_char, n) };
        self.expect("fmi2SerializeFMUstate", st).then_some(b)
    }

    /// Deserializes: `Some(state)` if accepted, `None` if refused with a reason.
    pub fn deserialize(&self, b: &[u8]) -> Option<FmuStatePtr> {
        let mut s: FmuStatePtr = std::ptr::null_mut();
        let st = unsafe {
            fmi2DeSerializeFMUstate(self.c, b.as_ptr() as *const c_char, b.len(), &mut s)
        };
        if self.expect("fmi2DeSerializeFMUstate", st) {
            assert!(
                !s.is_null(),
                "fmi2DeSerializeFMUstate returned OK and a NULL state"
            );
            Some(s)
        } else {
            assert!(
                s.is_null(),
                "a refused fmi2DeSerializeFMUstate wrote a state"
            );
            None
        }
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// A well-formed envelope (this binary's GUID, lengths, CRC-32) around a payload.
pub fn wrap(payload: &[u8]) -> Vec<u8> {
    let mut out = b"HPIS-FMU".to_vec();
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&(GUID.len() as u16).to_le_bytes());
    out.extend_from_slice(GUID.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The payload inside a well-formed envelope.
pub fn payload(bytes: &[u8]) -> Option<&[u8]> {
    let g = u16::from_le_bytes(bytes.get(12..14)?.try_into().ok()?) as usize;
    let h = 8 + 4 + 2 + g + 8;
    let n = u64::from_le_bytes(bytes.get(h - 8..h)?.try_into().ok()?) as usize;
    bytes.get(h..h.checked_add(n)?)
}

fn vrs_of(keep: impl Fn(Causality) -> bool) -> Vec<u32> {
    <Hpis as Model>::variables()
        .iter()
        .filter(|v| keep(v.causality) && v.kind.fmi_type() == FmiType::Real)
        .map(|v| v.vr)
        .collect()
}

pub fn outputs() -> Vec<u32> {
    vrs_of(|c| matches!(c, Causality::Output | Causality::CalculatedParameter))
}

pub fn real_parameters() -> Vec<u32> {
    vrs_of(|c| c == Causality::Parameter)
}

/// `HPIS_FUZZ_KNOWN_BUGS=1`: do not steer around the known bugs (ROBUSTNESS.md).
pub fn known_bugs() -> bool {
    // The bugs are fixed: drive into them unless HPIS_FUZZ_STEER=1 (for bisecting).
    std::env::var_os("HPIS_FUZZ_STEER").is_none_or(|v| v != "1")
}

/// Real parameters more than 1e6 times larger or smaller than their start values (BUG-1:
/// such values can hang the stability check). Read without building a simulation.
pub fn extreme_parameters(f: &Inst) -> bool {
    let fresh = Inst::new();
    assert_eq!(
        fmi2SetupExperiment(fresh.c, 0, 0.0, 0.0, 0, 0.0),
        Status::Ok
    );
    assert_eq!(fmi2EnterInitializationMode(fresh.c), Status::Ok);
    let p = real_parameters();
    let (s, x) = f.get_real(&p);
    f.take();
    let (_, x0) = fresh.get_real(&p);
    s == Status::Ok
        && x.iter().zip(&x0).any(|(x, s0)| {
            x.abs() > 1e6 * s0.abs().max(1.0) || (*x != 0.0 && x.abs() < 1e-6 * s0.abs())
        })
}

/// BUG-6: a raw state whose payload-length field is so large that the decoder's header
/// arithmetic overflows (a panic in overflow-checked builds such as this one).
pub fn overflowing_length(bytes: &[u8]) -> bool {
    let Some(g) = bytes
        .get(12..14)
        .map(|b| u16::from_le_bytes([b[0], b[1]]) as u64)
    else {
        return false;
    };
    let at = 8 + 4 + 2 + g;
    let Some(len) = bytes
        .get(at as usize..at as usize + 8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
    else {
        return false;
    };
    len.checked_add(at + 8 + 4).is_none()
}

//! The hpis FMU under the in-process test master (`crates/fmi2-test-master`) for the fuzz
//! targets, with the checks they make of every status: an fmi2Error or fmi2Discard comes with
//! a reason naming the function.
#![allow(dead_code)]

use fmi2_export::{Causality, FmiType, Model};
pub use fmi2_test_master::status;
pub use fmi2_test_master::sys::{fmi2Component, fmi2FMUstate};
use fmi2_test_master::{Instance, Master, Status};
use hpis::fmi::*;
use std::ffi::c_char;

pub const HPIS: Master = Master::new(&FUNCTIONS, GUID);

/// One instance and its raw handle.
pub struct Inst {
    pub c: fmi2Component,
    f: Instance,
}

impl Inst {
    pub fn new() -> Inst {
        let f = HPIS.instance("fuzz");
        Inst { c: f.c(), f }
    }

    /// The lines logged since the last call, as `(status, message)`.
    pub fn take(&self) -> Vec<(i32, String)> {
        self.f
            .sink()
            .take_lines()
            .into_iter()
            .map(|l| (l.status, l.message))
            .collect()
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
                    lines
                        .iter()
                        .any(|(s, m)| *s == Status::Discard as i32 && m.contains(function)),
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
        assert_eq!(
            status(unsafe { fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) }),
            Status::Ok
        );
        assert_eq!(
            status(unsafe { fmi2EnterInitializationMode(self.c) }),
            Status::Ok
        );
        assert_eq!(
            status(unsafe { fmi2ExitInitializationMode(self.c) }),
            Status::Ok
        );
    }

    pub fn get_real(&self, vrs: &[u32]) -> (Status, Vec<f64>) {
        let mut y = vec![f64::NAN; vrs.len()];
        let s = status(unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), y.as_mut_ptr()) });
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

    pub fn get_state(&self) -> Option<fmi2FMUstate> {
        let mut s = std::ptr::null_mut();
        let st = status(unsafe { fmi2GetFMUstate(self.c, &mut s) });
        self.expect("fmi2GetFMUstate", st).then_some(s)
    }

    pub fn serialize(&self, s: fmi2FMUstate) -> Option<Vec<u8>> {
        let mut n = 0usize;
        let st = status(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) });
        if !self.expect("fmi2SerializedFMUstateSize", st) {
            return None;
        }
        let mut b = vec![0u8; n];
        let st =
            status(unsafe { fmi2SerializeFMUstate(self.c, s, b.as_mut_ptr() as *mut c_char, n) });
        self.expect("fmi2SerializeFMUstate", st).then_some(b)
    }

    /// Deserializes: `Some(state)` if accepted, `None` if refused with a reason.
    pub fn deserialize(&self, b: &[u8]) -> Option<fmi2FMUstate> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = status(unsafe {
            fmi2DeSerializeFMUstate(self.c, b.as_ptr() as *const c_char, b.len(), &mut s)
        });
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

/// The state format version the FMU writes and reads.
const FORMAT: u32 = 2;

/// A well-formed envelope (this binary's GUID, format version, lengths, CRC-32) around a
/// payload.
pub fn wrap(payload: &[u8]) -> Vec<u8> {
    let mut out = b"HPIS-FMU".to_vec();
    out.extend_from_slice(&FORMAT.to_le_bytes());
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

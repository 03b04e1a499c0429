//! Call sequences from bytes: each byte picks a call, the next bytes its arguments (value
//! references, values, step sizes, communication points, FMU-state slots, bogus handles).
//! Asserted: never a panic or fmi2Fatal; every fmi2Error comes with a reason naming the
//! function; values read with fmi2OK are finite; calls on freed or bogus handles are refused.
#![no_main]

mod master;

use fmi2_export::Model;
use fmi2_test_master::Status;
use fmi2_test_master::sys::{fmi2LastSuccessfulTime, fmi2Terminated};
use hpis::fmi::*;
use libfuzzer_sys::fuzz_target;
use master::*;
use std::ffi::c_char;

const REALS: [f64; 16] = [
    0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e3,
    1e-3,
    0.01,
    0.1,
    0.03,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e300,
    1e-300,
    5e-324,
];
const STEPS: [f64; 12] = [
    0.01,
    0.05,
    0.1,
    0.005,
    0.0173,
    1.0,
    0.0,
    -0.01,
    f64::NAN,
    1e-12,
    1e300,
    1e-300,
];
struct Bytes<'a>(&'a [u8]);
impl Bytes<'_> {
    fn next(&mut self) -> Option<u8> {
        let (b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(*b)
    }
    fn vr(&mut self) -> u32 {
        let vars = <Hpis as Model>::variables();
        match self.next().unwrap_or(0) {
            250..=255 => 9999,
            k => vars[k as usize % vars.len()].vr,
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let mut f = Inst::new();
    let mut time = 0.0;
    let mut states: Vec<fmi2FMUstate> = Vec::new();
    let mut blobs: Vec<Vec<u8>> = Vec::new();
    let mut freed: Vec<fmi2Component> = Vec::new();
    while let Some(op) = b.next() {
        match op % 20 {
            0 => {
                let start = [0.0, 1.5, -2.0, f64::NAN][b.next().unwrap_or(0) as usize % 4];
                if f.expect(
                    "fmi2SetupExperiment",
                    status(unsafe { fmi2SetupExperiment(f.c, 0, 0.0, start, 0, 0.0) }),
                ) {
                    time = start;
                }
            }
            1 => {
                f.expect(
                    "fmi2EnterInitializationMode",
                    status(unsafe { fmi2EnterInitializationMode(f.c) }),
                );
            }
            2 => {
                f.expect(
                    "fmi2ExitInitializationMode",
                    status(unsafe { fmi2ExitInitializationMode(f.c) }),
                );
            }
            3 => {
                if f.expect("fmi2Reset", status(unsafe { fmi2Reset(f.c) })) {
                    time = 0.0;
                }
            }
            4 | 5 => {
                let h = STEPS[b.next().unwrap_or(0) as usize % STEPS.len()];
                let t = if b.next().unwrap_or(0) % 8 == 0 {
                    time + 0.5
                } else {
                    time
                };
                if f.expect("fmi2DoStep", status(unsafe { fmi2DoStep(f.c, t, h, 0) })) {
                    time = t + h;
                }
            }
            6 | 7 => {
                let r = [b.vr(), b.vr()];
                let (s, y) = f.get_real(&r);
                if f.expect("fmi2GetReal", s) {
                    assert!(y.iter().all(|y| y.is_finite()), "{r:?}: {y:?}");
                }
            }
            8 | 9 => {
                let r = b.vr();
                let x = REALS[b.next().unwrap_or(0) as usize % REALS.len()];
                f.expect(
                    "fmi2SetReal",
                    status(unsafe { fmi2SetReal(f.c, [r].as_ptr(), 1, [x].as_ptr()) }),
                );
            }
            10 => {
                let r = b.vr();
                let x = [0, 1, 2, 3, -1, 9, 64, i32::MAX][b.next().unwrap_or(0) as usize % 8];
                f.expect(
                    "fmi2SetInteger",
                    status(unsafe { fmi2SetInteger(f.c, [r].as_ptr(), 1, [x].as_ptr()) }),
                );
            }
            11 => {
                let r = b.vr();
                let x = [0, 1, 2][b.next().unwrap_or(0) as usize % 3];
                f.expect(
                    "fmi2SetBoolean",
                    status(unsafe { fmi2SetBoolean(f.c, [r].as_ptr(), 1, [x].as_ptr()) }),
                );
            }
            12 => {
                if let Some(s) = f.get_state() {
                    states.push(s);
                }
            }
            13 => {
                let k = b.next().unwrap_or(0) as usize;
                let s = match states.get(k % states.len().max(1)) {
                    Some(s) if !k.is_multiple_of(7) => *s,
                    _ => 0xdead_beef as fmi2FMUstate,
                };
                f.expect(
                    "fmi2SetFMUstate",
                    status(unsafe { fmi2SetFMUstate(f.c, s) }),
                );
            }
            14 => {
                let k = b.next().unwrap_or(0) as usize;
                if !states.is_empty() {
                    let mut s = states.swap_remove(k % states.len());
                    f.expect(
                        "fmi2FreeFMUstate",
                        status(unsafe { fmi2FreeFMUstate(f.c, &mut s) }),
                    );
                }
            }
            15 => {
                let k = b.next().unwrap_or(0) as usize;
                if let Some(s) = states.get(k % states.len().max(1)).copied()
                    && let Some(bytes) = f.serialize(s)
                {
                    blobs.push(bytes);
                }
            }
            16 => {
                let k = b.next().unwrap_or(0) as usize;
                if let Some(bytes) = blobs.get(k % blobs.len().max(1)).cloned() {
                    let mut bytes = bytes;
                    if k.is_multiple_of(3) {
                        let n = bytes.len();
                        bytes[k % n] ^= 1;
                    }
                    if let Some(s) = f.deserialize(&bytes) {
                        states.push(s);
                    }
                }
            }
            17 => {
                let kind = b.next().unwrap_or(0) as i32 % 5;
                let (mut x, mut y) = (f64::NAN, 7);
                let s = status(unsafe { fmi2GetRealStatus(f.c, kind, &mut x) });
                if f.expect("fmi2GetRealStatus", s) {
                    assert!(x.is_finite());
                }
                let s = status(unsafe { fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut y) });
                f.expect("fmi2GetBooleanStatus", s);
                let _ = fmi2LastSuccessfulTime;
            }
            18 => {
                let x = REALS[b.next().unwrap_or(0) as usize % REALS.len()];
                let r = [vr::ZR_FRONT];
                let s = status(unsafe {
                    fmi2SetRealInputDerivatives(f.c, r.as_ptr(), 1, [1].as_ptr(), [x].as_ptr())
                });
                f.expect("fmi2SetRealInputDerivatives", s);
            }
            _ => {
                // Free and start over; the freed handle must be refused from then on.
                freed.push(f.c);
                f = Inst::new();
                states.clear();
                time = 0.0;
                for c in &freed {
                    assert_eq!(
                        status(unsafe { fmi2DoStep(*c, 0.0, 0.01, 0) }),
                        Status::Error
                    );
                    let mut s = std::ptr::null_mut();
                    assert_eq!(
                        status(unsafe { fmi2GetFMUstate(*c, &mut s) }),
                        Status::Error
                    );
                    assert!(s.is_null());
                }
                let _ = std::ptr::null::<c_char>();
            }
        }
    }
});

//! As `deserialize`, and an accepted state must then behave: its outputs finite or refused with
//! a reason, and three 0.01 s steps from its time each OK (finite outputs) or refused with a
//! reason. Steers around BUG-1 (extreme parameters) and BUG-2 (a time that disagrees with the
//! simulation's) unless HPIS_FUZZ_KNOWN_BUGS=1; BUG-3 and BUG-4 (road fields) cannot be seen
//! from outside, and this target finds them (ROBUSTNESS.md).
#![no_main]

mod master;

use hpis::fmi2::abi::*;
use hpis::fmi2::types::{LAST_SUCCESSFUL_TIME, Status};
use libfuzzer_sys::fuzz_target;
use master::*;

fuzz_target!(|data: &[u8]| {
    let (mode, rest) = data.split_first().unwrap_or((&0, &[]));
    let bytes = if mode & 1 == 1 {
        wrap(rest)
    } else {
        rest.to_vec()
    };
    if !known_bugs() && overflowing_length(&bytes) {
        return;
    }
    let f = Inst::new();
    let Some(s) = f.deserialize(&bytes) else {
        return;
    };
    assert_eq!(fmi2SetFMUstate(f.c, s), Status::Ok);
    if !known_bugs() && extreme_parameters(&f) {
        return;
    }
    assert_eq!(fmi2SetFMUstate(f.c, s), Status::Ok);
    f.read(&outputs());
    // The instance time: the payload's second field (after the one-byte FSM state).
    let Some(t) = payload(&bytes)
        .and_then(|p| p.get(1..9))
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
    else {
        return;
    };
    assert_eq!(fmi2SetFMUstate(f.c, s), Status::Ok);
    let mut last = f64::NAN;
    let st = unsafe { fmi2GetRealStatus(f.c, LAST_SUCCESSFUL_TIME, &mut last) };
    f.take();
    if !known_bugs() && (st != Status::Ok || (last - t).abs() > 1.0) {
        return;
    }
    assert_eq!(fmi2SetFMUstate(f.c, s), Status::Ok);
    let mut t = t;
    for _ in 0..3 {
        if !f.expect("fmi2DoStep", fmi2DoStep(f.c, t, 0.01, 0)) {
            break;
        }
        t += 0.01;
        f.read(&outputs());
    }
});

//! As `deserialize`, and an accepted state must then behave: its outputs finite or refused with
//! a reason, and three 0.01 s steps from its time each OK (finite outputs) or refused with a
//! reason.
#![no_main]

mod master;

use fmi2_test_master::Status;
use hpis::fmi::*;
use libfuzzer_sys::fuzz_target;
use master::*;

fuzz_target!(|data: &[u8]| {
    let (mode, rest) = data.split_first().unwrap_or((&0, &[]));
    let bytes = if mode & 1 == 1 {
        wrap(rest)
    } else {
        rest.to_vec()
    };
    let f = Inst::new();
    let Some(s) = f.deserialize(&bytes) else {
        return;
    };
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c, s) }), Status::Ok);
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c, s) }), Status::Ok);
    f.read(&outputs());
    // The instance time: the payload's second field (after the one-byte FSM state).
    let Some(t) = payload(&bytes)
        .and_then(|p| p.get(1..9))
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
    else {
        return;
    };
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c, s) }), Status::Ok);
    let mut t = t;
    for _ in 0..3 {
        if !f.expect("fmi2DoStep", status(unsafe { fmi2DoStep(f.c, t, 0.01, 0) })) {
            break;
        }
        t += 0.01;
        f.read(&outputs());
    }
});

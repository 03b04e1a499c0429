//! fmi2DeSerializeFMUstate on arbitrary bytes. The first byte chooses the form: even, the rest
//! raw; odd, the rest as a payload in a well-formed envelope (right GUID, lengths and CRC-32),
//! so that the fuzzer reaches the payload decoder and the model's checks.
//!
//! Asserted: never a panic (libFuzzer aborts on any, caught or not) or fmi2Fatal; a refusal
//! comes with a reason naming the function; an accepted state is restorable, its parameters
//! readable, and its own serialization is accepted again.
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
    assert_eq!(
        status(unsafe { fmi2SetFMUstate(f.c, s) }),
        Status::Ok,
        "{:?}",
        f.take()
    );
    f.read(&real_parameters());
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c, s) }), Status::Ok);
    let again = f.serialize(s).expect("an accepted state serializes");
    let g = Inst::new();
    assert!(
        g.deserialize(&again).is_some(),
        "its own serialization is refused"
    );
});

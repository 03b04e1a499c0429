//! The master driving a real FMU (hpis) through its function table: lifecycle, values, steps,
//! log lines with the instance's name, FMU states, and the broken allocators.

use fmi2_test_master::sys::fmi2LastSuccessfulTime;
use fmi2_test_master::{Master, Options, Status, alloc};
use hpis::fmi::{FUNCTIONS, GUID, vr};

const FMU: Master = Master::new(&FUNCTIONS, GUID);

#[test]
fn an_instance_runs_and_logs_into_its_own_sink() {
    let options = Options {
        logging_on: true,
        ..Options::default()
    };
    let f = FMU
        .instance_with("one", GUID, options)
        .expect("instantiates");
    assert_eq!(f.set_debug_logging(true, &[c"logCalls"]), Status::Ok);
    f.init();
    assert_eq!(f.run(0.0, 0.5, 0.1), Status::Ok);
    assert_eq!(f.get_real_status(fmi2LastSuccessfulTime), Ok(0.5));
    let lines = f.sink().take_lines();
    assert!(
        lines.iter().any(|l| l.message.contains("fmi2DoStep")),
        "{lines:?}"
    );
    assert!(
        lines
            .iter()
            .all(|l| l.instance == "one" && l.category == "logCalls")
    );
    // An illegal call: fmi2Error, and a formatted error line.
    assert_eq!(f.enter(), Status::Error);
    assert!(f.last_log().starts_with("[3] "), "{}", f.last_log());
}

#[test]
fn values_and_states_round_trip() {
    let f = FMU.instance("values");
    assert_eq!(f.set_real(&[vr::SPEED], &[12.5]), Status::Ok);
    f.init();
    assert_eq!(f.get_real(&[vr::SPEED]), Ok(vec![12.5]));
    assert_eq!(f.run(0.0, 0.3, 0.1), Status::Ok);
    let s = f.get_state();
    // SAFETY: `s` is a live state of this instance.
    let bytes = unsafe { f.serialize(s) };
    let y = f.get_real(&[vr::BODY_ACC]).expect("an output");
    assert_eq!(f.run(0.3, 0.6, 0.1), Status::Ok);
    let g = FMU.instance("restored");
    let t = g.deserialize(&bytes).expect("its own state");
    // SAFETY: `t` is a live state of `g`.
    assert_eq!(unsafe { g.set_state(t) }, Status::Ok);
    assert_eq!(g.get_real(&[vr::BODY_ACC]), Ok(y));
    // An unknown value reference: refused (and the instance is in Error from then on).
    assert_eq!(g.get_real(&[9999]), Err(Status::Error));
    assert_eq!(g.reset(), Status::Ok);
}

#[test]
fn a_wrong_guid_and_broken_allocators_are_refused() {
    let log = FMU
        .try_instance("x", "{not the guid}")
        .err()
        .expect("refused");
    assert!(log.iter().any(|l| l.contains("GUID")), "{log:?}");
    let null = Options {
        allocator: alloc::Allocator::Null,
        ..Options::default()
    };
    assert!(FMU.instance_with("oom", GUID, null).is_err());
    let misaligned = Options {
        allocator: alloc::Allocator::Misaligned,
        ..Options::default()
    };
    assert!(FMU.instance_with("odd", GUID, misaligned).is_err());
    assert_eq!(alloc::misaligned_frees(), 1);
}

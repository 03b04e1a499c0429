//! The C ABI as a master sees it: lifecycle, the state machine, value checks, FMU state,
//! independence of instances, and the accuracy promises that involve communication steps.

mod common;

use common::{Fmu, HPIS, RMS, Status, max_rel, rms, status};
use fmi2_test_master::sys::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2FMUstate, fmi2LastSuccessfulTime, fmi2Terminated,
};
use fmi2_test_master::{Sink, alloc};
use hpis::fmi::*;
use std::ffi::{CStr, c_char, c_void};

#[test]
fn platform_and_version() {
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) },
        c"default"
    );
    assert_eq!(unsafe { CStr::from_ptr(fmi2GetVersion()) }, c"2.0");
}

#[test]
fn default_run_gives_finite_outputs_and_rms() {
    let f = HPIS.instance("default");
    f.init();
    assert_eq!(f.run(0.0, 10.0, 0.01), Status::Ok, "{:?}", f.take_log());
    let rms = rms(&f);
    assert!(rms.iter().all(|r| r.is_finite() && *r > 0.0), "{rms:?}");
    // Static quantities with the default vehicle: x = 0 is (nearly) the static position.
    let xs = f
        .get_real(&[vr::X1_STATIC, vr::X2_STATIC, vr::FT1_STATIC])
        .unwrap();
    assert!(xs[0].abs() < 1e-6 && xs[1].abs() < 1e-6, "{xs:?}");
    let w1 = 10689.5 * 9.81 / 2.0 + 550.0 * 9.81;
    assert!((xs[2] - w1).abs() < 1e-6 * w1);
    assert_eq!(status(unsafe { fmi2Terminate(f.c()) }), Status::Ok);
}

#[test]
fn wrong_guid_and_wrong_type_are_refused_with_a_reason() {
    let log = HPIS
        .try_instance("x", "{00000000-0000-0000-0000-000000000000}")
        .err()
        .expect("refused");
    assert!(
        log.iter().any(|l| l.contains("GUID") && l.contains(GUID)),
        "{log:?}"
    );

    let sink = Sink::new();
    let cb = sink.callbacks();
    let guid = std::ffi::CString::new(GUID).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            c"neither".as_ptr(),
            7,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(
        sink.take_log()
            .iter()
            .any(|l| l.contains("fmuType = 7 refused"))
    );
    // NULL callbacks: refused, and nothing to log to.
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn allocator_returning_null_and_null_logger_are_handled() {
    let sink = Sink::new();
    let guid = std::ffi::CString::new(GUID).unwrap();
    let cb = fmi2CallbackFunctions {
        allocateMemory: Some(alloc::null),
        ..sink.callbacks()
    };
    let c = unsafe {
        fmi2Instantiate(
            c"oom".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            1,
        )
    };
    assert!(c.is_null());
    assert!(
        sink.take_log()
            .iter()
            .any(|l| l.contains("allocateMemory") && l.contains("NULL"))
    );

    // No logger at all: works, and errors are simply not reported.
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: Some(alloc::calloc),
        freeMemory: Some(alloc::free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let c = unsafe {
        fmi2Instantiate(
            c"quiet".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            1,
        )
    };
    assert!(!c.is_null());
    assert_eq!(status(unsafe { fmi2DoStep(c, 0.0, 0.1, 1) }), Status::Error);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn illegal_call_sequences_are_refused_naming_function_and_state() {
    let f = HPIS.instance("seq");
    assert_eq!(f.step(0.0, 0.01), Status::Error);
    let l = f.last_log();
    assert!(
        l.contains("fmi2DoStep") && l.contains("Instantiated"),
        "{l}"
    );
    // Now in Error: only diagnostics, state restore, reset and free.
    assert_eq!(f.setup(0.0, None), Status::Error);
    assert!(f.last_log().contains("state Error"), "{}", f.last_log());
    assert_eq!(status(unsafe { fmi2Reset(f.c()) }), Status::Ok);
    f.init();
    assert_eq!(
        status(unsafe { fmi2ExitInitializationMode(f.c()) }),
        Status::Error
    );
    assert!(f.last_log().contains("StepComplete"));
}

#[test]
fn after_an_error_reset_gives_a_fresh_instance() {
    let f = HPIS.instance("reset");
    f.init();
    f.run(0.0, 1.0, 0.1);
    let a = rms(&f);
    assert_eq!(f.step(5.0, 0.1), Status::Error);
    assert_eq!(status(unsafe { fmi2Reset(f.c()) }), Status::Ok);
    f.init();
    f.run(0.0, 1.0, 0.1);
    assert_eq!(rms(&f), a);
}

#[test]
fn bad_values_are_refused_naming_the_variable_value_and_reason() {
    let cases: &[(u32, f64, &str)] = &[
        (vr::M3, -1.0, "> 0"),
        (vr::M3, 0.0, "> 0"),
        (vr::B1, -5.0, "range"),
        (vr::KT1, f64::NAN, "finite"),
        (vr::R, 2.0, "range"),
        (vr::DT, f64::INFINITY, "finite"),
    ];
    for &(r, v, why) in cases {
        let f = HPIS.instance("bad");
        assert_eq!(f.set_real(&[r], &[v]), Status::Error, "vr {r} = {v}");
        let l = f.last_log();
        assert!(
            l.contains("refused") && l.contains(why),
            "vr {r} = {v}: {l}"
        );
    }
    let f = HPIS.instance("enum");
    assert_eq!(f.set_integer(&[vr::LAYOUT], &[7]), Status::Error);
    assert!(
        f.last_log().contains("layout") && f.last_log().contains("S2"),
        "{}",
        f.last_log()
    );
    let f = HPIS.instance("bool");
    assert_eq!(f.set_boolean(&[vr::TYRE_ONE_SIDED], &[2]), Status::Error);
    let f = HPIS.instance("type");
    assert_eq!(f.set_real(&[vr::LAYOUT], &[1.0]), Status::Error);
    assert!(f.last_log().contains("Integer"), "{}", f.last_log());
    let f = HPIS.instance("unknown");
    assert_eq!(f.set_real(&[9999], &[1.0]), Status::Error);
    assert!(f.last_log().contains("9999"));
}

#[test]
fn a_refused_array_changes_nothing() {
    let f = HPIS.instance("atomic");
    // c1 valid, then an invalid m3: neither is applied.
    assert_eq!(
        f.set_real(&[vr::C1, vr::M3], &[1234.0, -1.0]),
        Status::Error
    );
    assert_eq!(status(unsafe { fmi2Reset(f.c()) }), Status::Ok);
    f.init();
    assert_eq!(f.get_real(&[vr::C1]).unwrap(), vec![2930.5]);
}

#[test]
fn inconsistent_parameters_fail_at_initialization_with_the_reason() {
    // A heavy body: the static position is beyond the jounce stop.
    let f = HPIS.instance("heavy");
    assert_eq!(f.set_real(&[vr::M3], &[30000.0]), Status::Ok);
    assert_eq!(f.setup(0.0, None), Status::Ok);
    assert_eq!(f.enter(), Status::Ok);
    assert_eq!(f.exit(), Status::Error);
    let l = f.last_log();
    assert!(l.contains("m3") && l.contains("jounce"), "{l}");
    // Too large a step for the stiffest mode.
    let f = HPIS.instance("dt");
    assert_eq!(f.set_real(&[vr::DT], &[0.05]), Status::Ok);
    f.setup(0.0, None);
    f.enter();
    assert_eq!(f.exit(), Status::Error);
    assert!(
        f.last_log().contains("dt = 0.05") && f.last_log().contains("stable up to dt"),
        "{}",
        f.last_log()
    );
}

#[test]
fn fixed_parameters_cannot_change_while_stepping_but_tunables_can() {
    let f = HPIS.instance("tune");
    f.init();
    assert_eq!(f.set_real(&[vr::M3], &[9000.0]), Status::Error);
    assert!(f.last_log().contains("fixed parameter"), "{}", f.last_log());
    let f = HPIS.instance("tune2");
    f.init();
    assert_eq!(f.set_real(&[vr::C1, vr::B2], &[5000.0, 100.0]), Status::Ok);
    assert_eq!(f.get_real(&[vr::C1, vr::B2]).unwrap(), vec![5000.0, 100.0]);
    assert_eq!(f.set_real(&[vr::RMS_BODY_ACC], &[1.0]), Status::Error);
    assert!(f.last_log().contains("output"));
}

#[test]
fn a_tunable_change_takes_effect_from_that_step_on() {
    // Reference: c1 changed at t = 2 s. Same run until 2 s, different after.
    let a = HPIS.instance("a");
    let b = HPIS.instance("b");
    a.init();
    b.init();
    a.run(0.0, 2.0, 0.01);
    b.run(0.0, 2.0, 0.01);
    let probe = [vr::BODY_ACC, vr::SWS_FRONT, vr::ISD_FORCE_FRONT];
    assert_eq!(a.get_real(&probe).unwrap(), b.get_real(&probe).unwrap());
    assert_eq!(b.set_real(&[vr::C1], &[8000.0]), Status::Ok);
    a.run(2.0, 4.0, 0.01);
    b.run(2.0, 4.0, 0.01);
    assert_ne!(a.get_real(&probe).unwrap(), b.get_real(&probe).unwrap());
    // And equals an instance that had c1 = 8000 restored from a state at 2 s.
    let c = HPIS.instance("c");
    c.init();
    c.run(0.0, 2.0, 0.01);
    c.set_real(&[vr::C1], &[8000.0]);
    c.run(2.0, 4.0, 0.01);
    assert_eq!(b.get_real(&probe).unwrap(), c.get_real(&probe).unwrap());
}

#[test]
fn fmu_state_restores_exactly_and_serializes() {
    let f = HPIS.instance("state");
    f.init();
    f.run(0.0, 3.0, 0.01);
    let s = f.get_state();
    f.run(3.0, 6.0, 0.01);
    let first = rms(&f);
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c(), s) }), Status::Ok);
    f.run(3.0, 6.0, 0.01);
    assert_eq!(rms(&f), first, "restored state must continue bit for bit");

    // Serialize, deserialize in another instance, continue: the same numbers.
    let bytes = unsafe { f.serialize(s) };
    let g = HPIS.instance("other");
    let t = g.deserialize(&bytes).expect("deserializes");
    assert_eq!(status(unsafe { fmi2SetFMUstate(g.c(), t) }), Status::Ok);
    g.run(3.0, 6.0, 0.01);
    assert_eq!(rms(&g), first);

    // Truncated, flipped, foreign bytes: refused with a reason.
    let h = HPIS.instance("h");
    assert!(h.deserialize(&bytes[..bytes.len() - 1]).is_err());
    assert!(
        h.last_log().contains("truncated") || h.last_log().contains("announces"),
        "{}",
        h.last_log()
    );
    let h = HPIS.instance("h2");
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x10;
    assert!(h.deserialize(&flipped).is_err());
    assert!(h.last_log().contains("checksum"), "{}", h.last_log());
    let h = HPIS.instance("h3");
    assert!(h.deserialize(b"not a state at all, just bytes").is_err());
    let h = HPIS.instance("h4");
    assert!(h.deserialize(&[]).is_err());

    // A pointer that is not one of ours is refused, not dereferenced.
    let k = HPIS.instance("k");
    let mut bogus = 0xdead_beef_usize as fmi2FMUstate;
    assert_eq!(
        status(unsafe { fmi2SetFMUstate(k.c(), bogus) }),
        Status::Error
    );
    let k = HPIS.instance("k2");
    assert_eq!(
        status(unsafe { fmi2FreeFMUstate(k.c(), &mut bogus) }),
        Status::Error
    );
    let mut s = s;
    assert_eq!(
        status(unsafe { fmi2FreeFMUstate(f.c(), &mut s) }),
        Status::Ok
    );
    assert!(s.is_null());
}

#[test]
fn state_taken_before_a_failing_step_recovers_the_run() {
    let f = HPIS.instance("recover");
    f.init();
    f.run(0.0, 1.0, 0.1);
    let s = f.get_state();
    assert_eq!(f.step(1.0, -1.0), Status::Error);
    assert_eq!(
        f.step(1.0, 0.1),
        Status::Error,
        "in Error, DoStep is refused"
    );
    assert_eq!(status(unsafe { fmi2SetFMUstate(f.c(), s) }), Status::Ok);
    assert_eq!(f.step(1.0, 0.1), Status::Ok, "{:?}", f.take_log());
}

#[test]
fn calls_on_freed_or_bogus_components_are_refused_without_crashing() {
    let f = HPIS.instance("freed");
    let c = f.c();
    drop(f);
    assert_eq!(status(unsafe { fmi2DoStep(c, 0.0, 0.1, 1) }), Status::Error);
    assert_eq!(status(unsafe { fmi2Reset(c) }), Status::Error);
    unsafe { fmi2FreeInstance(c) };
    for bogus in [
        std::ptr::null_mut(),
        8 as *mut c_void,
        usize::MAX as *mut c_void,
    ] {
        assert_eq!(status(unsafe { fmi2Terminate(bogus) }), Status::Error);
        unsafe { fmi2FreeInstance(bogus) };
    }
}

#[test]
fn null_arrays_are_refused() {
    let f = HPIS.instance("null");
    f.init();
    let mut out = [0.0];
    assert_eq!(
        status(unsafe { fmi2GetReal(f.c(), std::ptr::null(), 1, out.as_mut_ptr()) }),
        Status::Error
    );
    assert!(f.last_log().contains("vr[]"));
    let f = HPIS.instance("null2");
    f.init();
    assert_eq!(
        status(unsafe { fmi2GetReal(f.c(), [vr::BODY_ACC].as_ptr(), 1, std::ptr::null_mut()) }),
        Status::Error
    );
    // nvr = 0 with NULL arrays is fine.
    let f = HPIS.instance("null3");
    f.init();
    assert_eq!(
        status(unsafe { fmi2GetReal(f.c(), std::ptr::null(), 0, std::ptr::null_mut()) }),
        Status::Ok
    );
}

#[test]
fn step_arguments_are_checked() {
    let f = HPIS.instance("args");
    f.init();
    assert_eq!(f.step(0.5, 0.1), Status::Error);
    assert!(
        f.last_log().contains("currentCommunicationPoint"),
        "{}",
        f.last_log()
    );
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let g = HPIS.instance("h");
        g.init();
        assert_eq!(g.step(0.0, h), Status::Error, "h = {h}");
        assert!(g.last_log().contains("communicationStepSize"));
    }
    let g = HPIS.instance("stop");
    assert_eq!(g.setup(0.0, Some(1.0)), Status::Ok);
    g.enter();
    g.exit();
    assert_eq!(g.step(0.0, 2.0), Status::Error);
    assert!(g.last_log().contains("stopTime"));
    // Tiny and huge steps are legal.
    let g = HPIS.instance("tiny");
    g.init();
    assert_eq!(g.step(0.0, 1e-12), Status::Ok, "{:?}", g.take_log());
    assert_eq!(
        g.step(1e-12, 0.005 - 1e-12),
        Status::Ok,
        "{:?}",
        g.take_log()
    );
    let g = HPIS.instance("huge");
    g.init();
    assert_eq!(g.step(0.0, 1e3), Status::Ok, "{:?}", g.take_log());
}

#[test]
fn status_queries() {
    let f = HPIS.instance("status");
    f.init();
    f.run(0.0, 0.5, 0.1);
    let mut t = 0.0;
    assert_eq!(
        status(unsafe { fmi2GetRealStatus(f.c(), fmi2LastSuccessfulTime, &mut t) }),
        Status::Ok
    );
    assert!((t - 0.5).abs() < 1e-12);
    let mut b = 1;
    assert_eq!(
        status(unsafe { fmi2GetBooleanStatus(f.c(), fmi2Terminated, &mut b) }),
        Status::Ok
    );
    assert_eq!(b, 0);
    let mut s = fmi2_test_master::sys::fmi2OK;
    // A status the FMU cannot give is fmi2Discard, and the instance carries on.
    assert_eq!(
        status(unsafe { fmi2GetStatus(f.c(), 0, &mut s) }),
        Status::Discard
    );
    assert!(f.last_log().contains("Pending"));
    assert_eq!(f.step(0.5, 0.1), Status::Ok);
    let g = HPIS.instance("dd");
    g.init();
    assert_eq!(
        status(unsafe {
            fmi2GetDirectionalDerivative(
                g.c(),
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        }),
        Status::Error
    );
    assert!(g.last_log().contains("providesDirectionalDerivative"));
    let g = HPIS.instance("cancel");
    g.init();
    assert_eq!(status(unsafe { fmi2CancelStep(g.c()) }), Status::Error);
}

#[test]
fn debug_logging_categories_are_honoured() {
    let f = HPIS.instance("log");
    let cats = [c"logCalls".as_ptr()];
    assert_eq!(
        status(unsafe { fmi2SetDebugLogging(f.c(), 1, 1, cats.as_ptr()) }),
        Status::Ok
    );
    f.init();
    assert!(
        f.take_log()
            .iter()
            .any(|l| l.contains("fmi2ExitInitializationMode()"))
    );
    let bad = [c"logNoSuchThing".as_ptr()];
    assert_eq!(
        status(unsafe { fmi2SetDebugLogging(f.c(), 1, 1, bad.as_ptr()) }),
        Status::Error
    );
    assert!(f.last_log().contains("logNoSuchThing") && f.last_log().contains("logEvents"));
    // Off: no call logging.
    let g = HPIS.instance("quiet");
    g.init();
    g.run(0.0, 0.1, 0.01);
    assert!(g.take_log().is_empty());
}

#[test]
fn strings_and_constants() {
    let f = HPIS.instance("str");
    f.init();
    let mut p: *const c_char = std::ptr::null();
    assert_eq!(
        status(unsafe { fmi2GetString(f.c(), [vr::MODEL_VERSION].as_ptr(), 1, &mut p) }),
        Status::Ok
    );
    assert_eq!(
        unsafe { CStr::from_ptr(p) }.to_str().unwrap(),
        env!("CARGO_PKG_VERSION")
    );
    let v = [c"9".as_ptr()];
    assert_eq!(
        status(unsafe { fmi2SetString(f.c(), [vr::MODEL_VERSION].as_ptr(), 1, v.as_ptr()) }),
        Status::Error
    );
    assert!(f.last_log().contains("cannot be set"), "{}", f.last_log());
}

#[test]
fn instances_on_threads_agree_with_sequential_runs() {
    let run = |seed: i32| {
        let f = HPIS.instance("thread");
        f.set_integer(&[vr::SEED], &[seed]);
        f.init();
        f.run(0.0, 5.0, 0.05);
        rms(&f)
    };
    let sequential: Vec<Vec<f64>> = (1..=4).map(run).collect();
    let parallel: Vec<Vec<f64>> = std::thread::scope(|s| {
        (1..=4)
            .map(|k| s.spawn(move || run(k)))
            .collect::<Vec<_>>()
            .into_iter()
            .map(|h| h.join().unwrap())
            .collect()
    });
    assert_eq!(sequential, parallel);
    assert_ne!(sequential[0], sequential[1], "seeds give different roads");
}

/// The accuracy promise for communication steps: over a 60 s class-B run the RMS
/// outputs with 1 ms and 100 ms communication steps differ by less than 0.5 %.
#[test]
fn rms_does_not_depend_on_the_communication_step() {
    let run = |h: f64| {
        let f = HPIS.instance("comm");
        f.init();
        assert_eq!(f.run(0.0, 60.0, h), Status::Ok);
        rms(&f)
    };
    let (fine, coarse, odd) = (run(0.001), run(0.1), run(0.0173));
    let d = max_rel(&fine, &coarse);
    assert!(d < 0.005, "1 ms vs 100 ms: {d}");
    // 100 ms is a multiple of dt: the same grid, the same numbers to round-off.
    assert!(max_rel(&run(0.01), &coarse) < 1e-12);
    assert!(max_rel(&odd, &coarse) < 0.005);
}

#[test]
fn internal_step_refinement_changes_rms_by_less_than_half_a_percent() {
    let run = |dt: f64| {
        let f = HPIS.instance("dt");
        f.set_real(&[vr::DT], &[dt]);
        f.init();
        assert_eq!(f.run(0.0, 60.0, 0.1), Status::Ok);
        rms(&f)
    };
    let coarse = run(0.005);
    let fine = run(0.0005);
    let d = max_rel(&coarse, &fine);
    assert!(d < 0.005, "dt 5 ms vs 0.5 ms: {d} ({coarse:?} vs {fine:?})");
    let _ = RMS;
}

#[test]
fn stops_and_lift_offs_are_counted_and_logged_as_events() {
    let f = HPIS.instance("events");
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(
        status(unsafe { fmi2SetDebugLogging(f.c(), 1, 1, cats.as_ptr()) }),
        Status::Ok
    );
    f.set_integer(&[vr::ROAD_SOURCE], &[2]);
    f.init();
    f.run(0.0, 0.5, 0.01);
    assert_eq!(
        f.get_integer(&[vr::STOP_ENGAGEMENTS, vr::TYRE_LIFTOFFS])
            .unwrap(),
        vec![0, 0]
    );
    // A 15 cm step up under the front wheel: the strut hits its jounce stop. Then the road
    // drops back: the wheel leaves it.
    assert_eq!(f.set_real(&[vr::ZR_FRONT], &[0.15]), Status::Ok);
    assert_eq!(f.run(0.5, 2.0, 0.01), Status::Ok, "{:?}", f.take_log());
    assert_eq!(f.set_real(&[vr::ZR_FRONT], &[0.0]), Status::Ok);
    assert_eq!(f.run(2.0, 3.0, 0.01), Status::Ok, "{:?}", f.take_log());
    let counts = f
        .get_integer(&[vr::STOP_ENGAGEMENTS, vr::TYRE_LIFTOFFS])
        .unwrap();
    assert!(counts[0] >= 1 && counts[1] >= 1, "{counts:?}");
    let log = f.take_log();
    assert!(
        log.iter()
            .any(|l| l.contains("logEvents") && l.contains("front strut reached its jounce stop")),
        "{log:?}"
    );
    assert!(log.iter().any(|l| l.contains("lifted off")), "{log:?}");
}

#[test]
fn a_strut_driven_into_its_gas_singularity_stops_with_an_error_and_a_state_to_go_back_to() {
    // No stops and no damping: nothing keeps the strut from its singularity but the gas.
    let f = HPIS.instance("singular");
    f.set_integer(&[vr::ROAD_SOURCE, vr::LAYOUT], &[2, 1]);
    f.set_real(&[vr::K_STOP, vr::C_STOP, vr::CP], &[0.0, 0.0, 0.0]);
    f.init();
    f.run(0.0, 0.5, 0.01);
    let before = f.get_state();
    f.set_real(&[vr::ZR_FRONT], &[0.6]);
    assert_eq!(f.run(0.5, 2.0, 0.01), Status::Error);
    let l = f.last_log();
    assert!(
        l.contains("front strut") && l.contains("gas volume ratio") && l.contains("gas_volume_min"),
        "{l}"
    );
    // Diagnostics still work, and the state taken before the failing step restores.
    assert!(f.get_real(&[vr::SWS_FRONT]).is_ok());
    assert_eq!(
        status(unsafe { fmi2SetFMUstate(f.c(), before) }),
        Status::Ok
    );
    assert_eq!(f.run(0.5, 1.0, 0.01), Status::Ok, "{:?}", f.take_log());
}

#[test]
fn input_derivatives_ramp_the_road_within_a_step() {
    // A ramp given by value + slope at 0.1 s steps must match the same ramp fed by value at
    // 1 ms steps (to the ramp's discretisation), and beat holding the value.
    let ramp = |t: f64| 0.02 * t;
    let run = |h: f64, slopes: bool| {
        let f = HPIS.instance("ramp");
        f.set_integer(&[vr::ROAD_SOURCE], &[2]);
        f.init();
        let n = (2.0 / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            f.set_real(&[vr::ZR_FRONT, vr::ZR_REAR], &[ramp(t), ramp(t)]);
            if slopes {
                let order = [1, 1];
                let v = [0.02, 0.02];
                let r = status(unsafe {
                    fmi2SetRealInputDerivatives(
                        f.c(),
                        [vr::ZR_FRONT, vr::ZR_REAR].as_ptr(),
                        2,
                        order.as_ptr(),
                        v.as_ptr(),
                    )
                });
                assert_eq!(r, Status::Ok, "{:?}", f.take_log());
            }
            assert_eq!(f.step(t, h), Status::Ok);
        }
        f.get_real(&[vr::SWS_FRONT, vr::BODY_HEAVE]).unwrap()
    };
    let fine = run(0.001, false);
    let ramped = run(0.1, true);
    let held = run(0.1, false);
    let err = |a: &[f64]| (a[1] - fine[1]).abs();
    assert!(
        err(&ramped) < 1e-3 * fine[1].abs(),
        "{ramped:?} vs {fine:?}"
    );
    assert!(
        err(&ramped) * 20.0 < err(&held),
        "ramped {} held {}",
        err(&ramped),
        err(&held)
    );
    // Order 2 is refused: the FMU interpolates linearly.
    let f = HPIS.instance("order");
    f.init();
    let r = status(unsafe {
        fmi2SetRealInputDerivatives(
            f.c(),
            [vr::ZR_FRONT].as_ptr(),
            1,
            [2].as_ptr(),
            [1.0].as_ptr(),
        )
    });
    assert_eq!(r, Status::Error);
    assert!(f.last_log().contains("order 2"));
}

/// With a stop time the road is read from the process's shared sequence (`road_cache`), and a
/// second run on the same road does not generate it at all: neither may change a result, bit for
/// bit, against an instance that generates its own road, and a state serialized while reading
/// the shared road continues exactly in an instance that generates its own.
#[test]
fn a_shared_road_changes_no_result_and_no_state() {
    let vrs: Vec<u32> = (100..106).chain(110..116).chain(120..132).collect();
    let outputs = |fmu: &Fmu| {
        let v = fmu.get_real(&vrs).unwrap();
        v.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    let run = |stop: Option<f64>, track: i32| {
        let fmu = HPIS.instance("shared-road");
        assert_eq!(fmu.set_real(&[vr::ROAD_DS], &[0.0025]), Status::Ok);
        assert_eq!(fmu.set_integer(&[vr::REAR_TRACK], &[track]), Status::Ok);
        assert_eq!(fmu.setup(0.0, stop), Status::Ok);
        assert_eq!(fmu.enter(), Status::Ok);
        assert_eq!(fmu.exit(), Status::Ok);
        assert_eq!(fmu.run(0.0, 3.7, 0.01), Status::Ok, "{:?}", fmu.take_log());
        let s = fmu.get_state();
        let bytes = unsafe { fmu.serialize(s) };
        assert_eq!(fmu.run(3.7, 6.0, 0.01), Status::Ok, "{:?}", fmu.take_log());
        (bytes, outputs(&fmu))
    };
    for track in [1, 2, 3] {
        let own = run(None, track);
        let first = run(Some(6.0), track);
        let second = run(Some(6.0), track);
        assert!(first.0 == second.0, "track {track}: states differ");
        assert_eq!(own.1, first.1, "track {track}");
        assert_eq!(own.1, second.1, "track {track}");
        let restored = HPIS.instance("restored");
        let s = restored.deserialize(&first.0).expect("its own state");
        assert_eq!(
            status(unsafe { fmi2SetFMUstate(restored.c(), s) }),
            Status::Ok
        );
        assert_eq!(restored.run(3.7, 6.0, 0.01), Status::Ok);
        assert_eq!(own.1, outputs(&restored), "track {track}: restored");
    }
}

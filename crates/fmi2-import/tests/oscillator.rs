//! End-to-end tests of the importer against the C fixture FMU.

mod common;

use std::sync::Arc;

use common::*;
use fmi2_import::{
    Causality, Error, Fmu, Initial, Instance, SimSpec, SimpleTypeKind, Status, StatusKind, Value,
    Variability, VariableType, simulate,
};

fn open() -> Arc<Fmu> {
    Fmu::open(oscillator_fmu()).expect("open the fixture FMU")
}

/// Instantiate, set up and initialise with defaults.
fn initialised(fmu: &Arc<Fmu>, name: &str) -> Instance {
    let inst = fmu.instantiate(name, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst
}

fn step_n(inst: &Instance, t0: f64, h: f64, n: usize, out: &[u32]) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            inst.do_step(t0 + i as f64 * h, h).unwrap();
            inst.get_real(out).unwrap()
        })
        .collect()
}

#[test]
fn reads_the_model_description() {
    let fmu = open();
    let md = fmu.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "oscillator");
    assert_eq!(md.guid, "{5f1c7b2e-8a4d-4c3b-9e6f-0a1b2c3d4e5f}");
    let cs = &md.co_simulation;
    assert_eq!(cs.model_identifier, "oscillator");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_get_and_set_fmu_state);
    assert!(cs.can_serialize_fmu_state);
    assert!(!cs.provides_directional_derivative);
    assert!(!cs.can_interpolate_inputs);
    assert!(!md.has_model_exchange);
    let de = md.default_experiment;
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size, de.tolerance),
        (Some(0.0), Some(20.0), Some(0.01), Some(1e-6))
    );
    let cats: Vec<_> = md.log_categories.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(cats, ["logEvents", "logStatusError"]);
    assert!(md.units.iter().any(|u| u == "N.s/m"));
    assert_eq!(md.units.len(), 9);

    let forcing_type = md.simple_type("Forcing").unwrap();
    match &forcing_type.kind {
        SimpleTypeKind::Enumeration { items, .. } => {
            let v: Vec<_> = items.iter().map(|i| (i.name.as_str(), i.value)).collect();
            assert_eq!(v, [("off", 1), ("sine", 2), ("cosine", 3)]);
        }
        other => panic!("Forcing is {other:?}"),
    }

    assert_eq!(md.variables.len(), 17);
    let c = fmu.variable("c").unwrap();
    assert_eq!(c.value_reference, 2);
    assert_eq!(c.causality, Causality::Parameter);
    assert_eq!(c.variability, Variability::Tunable);
    assert_eq!(c.initial, Some(Initial::Exact));
    assert_eq!(c.var_type, VariableType::Real);
    assert_eq!(c.start, Some(Value::Real(0.4)));
    assert_eq!(c.min, Some(0.0));
    assert_eq!(c.unit.as_deref(), Some("N.s/m"));

    // Unit inherited from the declared type.
    let x = fmu.variable("x").unwrap();
    assert_eq!(x.causality, Causality::Output);
    assert_eq!(x.declared_type.as_deref(), Some("Position"));
    assert_eq!(x.unit.as_deref(), Some("m"));
    assert_eq!(x.start, None);

    let forcing = fmu.variable("forcing").unwrap();
    assert_eq!(forcing.var_type, VariableType::Enumeration);
    assert_eq!(forcing.start, Some(Value::Integer(2)));
    assert_eq!(forcing.enum_item("cosine").map(|i| i.value), Some(3));
    assert_eq!(forcing.enum_item_name(1), Some("off"));

    assert_eq!(
        fmu.variable("include_input").unwrap().start,
        Some(Value::Boolean(true))
    );
    assert_eq!(
        fmu.variable("label").unwrap().start,
        Some(Value::String("oscillator".into()))
    );
    assert_eq!(
        fmu.variable("n_steps").unwrap().variability,
        Variability::Discrete
    );
    assert_eq!(fmu.version(), "2.0");
    assert_eq!(fmu.types_platform(), "default");
    assert!(fmu.unpacked_dir().join("modelDescription.xml").is_file());
}

#[test]
fn steady_state_amplitude_matches_analytic() {
    let fmu = open();
    let x_amp = steady_amplitude(M, K, C, A, F);
    let r = simulate(
        &fmu,
        &SimSpec::new()
            .stop(200.0)
            .step(0.01)
            .outputs(["x", "rms_x", "n_steps"])
            .record(true),
    )
    .unwrap();
    assert_eq!(r.final_time, 200.0);
    assert_eq!(r.steps, 20_000);
    assert_eq!(r.value("n_steps"), Some(&Value::Integer(200_000)));

    // Amplitude over the last 10 s (2 m / c = 5 s: the transient is gone).
    let t = r.time().unwrap();
    let x = r.column("x").unwrap();
    assert_eq!(t.len(), 20_001);
    let late: Vec<f64> = t
        .iter()
        .zip(x)
        .filter(|(t, _)| **t >= 190.0)
        .map(|(_, x)| *x)
        .collect();
    let amp = late.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(
        (amp - x_amp).abs() / x_amp < 2e-3,
        "amplitude {amp} vs analytic {x_amp}"
    );
    let rms_late = (late.iter().map(|x| x * x).sum::<f64>() / late.len() as f64).sqrt();
    assert!(
        (rms_late - x_amp / 2f64.sqrt()).abs() / x_amp < 3e-3,
        "late rms {rms_late} vs {}",
        x_amp / 2f64.sqrt()
    );
    // rms_x is averaged from t = 0, so the transient biases it (~2m/(cT)).
    let rms = r.real("rms_x").unwrap();
    assert!(
        (rms - x_amp / 2f64.sqrt()).abs() / (x_amp / 2f64.sqrt()) < 0.02,
        "rms_x {rms} vs steady {}",
        x_amp / 2f64.sqrt()
    );
}

#[test]
fn tuned_parameters_follow_the_analytic_curve() {
    let fmu = open();
    for (c, f) in [(0.8, 0.5), (1.5, 1.0), (0.6, 1.3)] {
        let r = simulate(
            &fmu,
            &SimSpec::new()
                .stop(60.0)
                .step(0.01)
                .set("c", c)
                .set("f", f)
                .set("forcing", "cosine")
                .output("x")
                .record(true),
        )
        .unwrap();
        let x_amp = steady_amplitude(M, K, c, A, f);
        let (t, x) = (r.time().unwrap(), r.column("x").unwrap());
        let amp = t
            .iter()
            .zip(x)
            .filter(|(t, _)| **t >= 50.0)
            .fold(0.0f64, |m, (_, x)| m.max(x.abs()));
        assert!(
            (amp - x_amp).abs() / x_amp < 5e-3,
            "c={c} f={f}: amplitude {amp} vs {x_amp}"
        );
    }
}

#[test]
fn free_response_matches_analytic() {
    let fmu = open();
    let r = simulate(
        &fmu,
        &SimSpec::new()
            .stop(3.0)
            .step(0.1)
            .set("forcing", "off")
            .set("x0", 1.0)
            .output("x")
            .output("forcing")
            .record(true),
    )
    .unwrap();
    assert_eq!(r.value("forcing"), Some(&Value::Integer(1)));
    let wn = (K / M).sqrt();
    let zeta = C / (2.0 * (K * M).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for (t, x) in r.time().unwrap().iter().zip(r.column("x").unwrap()) {
        let exact = (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        assert!((x - exact).abs() < 1e-9, "t={t}: {x} vs {exact}");
    }
}

#[test]
fn last_step_is_shorter_when_stop_is_not_a_multiple_of_h() {
    let fmu = open();
    let r = simulate(
        &fmu,
        &SimSpec::new()
            .stop(1.0035)
            .step(0.25)
            .output("n_steps")
            .record(true),
    )
    .unwrap();
    assert_eq!(r.final_time, 1.0035);
    assert_eq!(r.steps, 5);
    assert_eq!(r.time().unwrap(), [0.0, 0.25, 0.5, 0.75, 1.0, 1.0035]);
    // 4 steps of 250 sub-steps (step = 1 ms) and one of ceil(3.5) = 4.
    assert_eq!(r.value("n_steps"), Some(&Value::Integer(4 * 250 + 4)));
    let inst_log = r.log;
    assert!(inst_log.is_empty(), "{inst_log:?}");
}

#[test]
fn input_is_applied() {
    let fmu = open();
    // Constant force only: x -> F / k.
    let r = simulate(
        &fmu,
        &SimSpec::new()
            .stop(40.0)
            .step(0.05)
            .set("forcing", "off")
            .set("F_in", 2.0)
            .set("c", 3.0)
            .outputs(["x", "a"]),
    )
    .unwrap();
    assert!((r.real("x").unwrap() - 2.0 / K).abs() < 1e-9);
    assert!(r.real("a").unwrap().abs() < 1e-6);
    // Same with include_input = false: stays at rest.
    let r = simulate(
        &fmu,
        &SimSpec::new()
            .stop(1.0)
            .step(0.05)
            .set("forcing", "off")
            .set("F_in", 2.0)
            .set("include_input", false)
            .output("x"),
    )
    .unwrap();
    assert_eq!(r.real("x"), Some(0.0));
}

#[test]
fn by_name_access_with_type_checks() {
    let fmu = open();
    let inst = fmu.instantiate("byname", false).unwrap();
    inst.setup_experiment(Some(1e-6), 0.0, Some(1.0)).unwrap();
    inst.set_enum_by_name("forcing", "cosine").unwrap();
    inst.set_string_by_name("label", "hello").unwrap();
    inst.set_boolean_by_name("include_input", false).unwrap();
    inst.set_value("c", 0.7).unwrap();
    inst.enter_initialization_mode().unwrap();
    assert_eq!(inst.get_integer_by_name("forcing").unwrap(), 3);
    assert_eq!(
        inst.get_enum_by_name("forcing").unwrap().as_deref(),
        Some("cosine")
    );
    assert_eq!(inst.get_string_by_name("label").unwrap(), "hello");
    assert!(!inst.get_boolean_by_name("include_input").unwrap());
    assert_eq!(inst.get_value("c").unwrap(), Value::Real(0.7));
    inst.set_integer_by_name("forcing", 2).unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(inst.get_value("forcing").unwrap(), Value::Integer(2));
    assert_eq!(inst.get_value("n_steps").unwrap(), Value::Integer(0));

    match inst.get_integer_by_name("x") {
        Err(Error::WrongType {
            actual: VariableType::Real,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match inst.set_value("c", 1) {
        Err(Error::WrongType { requested, .. }) => assert_eq!(requested, "Integer"),
        other => panic!("{other:?}"),
    }
    match inst.set_enum_by_name("forcing", "square") {
        Err(e @ Error::UnknownEnumItem { .. }) => {
            assert!(e.to_string().contains("sine (2)"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    match inst.get_real_by_name("rms") {
        Err(e @ Error::UnknownVariable { .. }) => {
            assert!(e.to_string().contains("did you mean \"rms_x\""), "{e}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn fmu_errors_carry_the_fmu_log() {
    let fmu = open();
    let inst = fmu.instantiate("errs", false).unwrap();
    // Stepping before initialisation: the FMU's state machine refuses.
    let e = inst.do_step(0.0, 0.1).unwrap_err();
    match &e {
        Error::CallFailed {
            function, status, ..
        } => {
            assert_eq!(*function, "fmi2DoStep");
            assert_eq!(*status, Status::Error);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(e.log().len(), 1);
    assert!(
        e.log()[0]
            .message
            .contains("illegal call in state instantiated")
    );
    assert_eq!(e.log()[0].category, "logStatusError");
    assert_eq!(e.log()[0].instance, "errs");
    assert!(
        e.to_string().contains("fmi2DoStep returned fmi2Error"),
        "{e}"
    );
    assert!(e.to_string().contains("illegal call"), "{e}");

    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    // Only the lines of the failing call are attached.
    let e = inst.set_real_by_name("c", -1.0).unwrap_err();
    assert_eq!(e.status(), Some(Status::Error.into()));
    assert_eq!(e.log().len(), 1, "{:?}", e.log());
    assert!(e.log()[0].message.contains("c must be >= 0, got -1"));
    // Fixed parameters cannot be changed after initialisation.
    let e = inst.set_real_by_name("m", 2.0).unwrap_err();
    assert!(e.log()[0].message.contains("'m' cannot be set"), "{e}");
    // An unknown log category.
    let e = inst.set_debug_logging(true, &["logNope"]).unwrap_err();
    assert!(e.log()[0].message.contains("logNope"), "{e}");
    // Wrong time.
    let e = inst.do_step(5.0, 0.1).unwrap_err();
    assert!(e.log()[0].message.contains("does not match"), "{e}");
    // The lines also stay in the instance log.
    assert_eq!(inst.drain_log().len(), 5);
    assert!(inst.drain_log().is_empty());

    // Capabilities declared false are refused before calling the FMU.
    assert!(matches!(
        inst.get_directional_derivative(&[9], &[8], &[1.0]),
        Err(Error::NotSupported {
            capability: "providesDirectionalDerivative"
        })
    ));
    assert!(matches!(
        inst.get_real_output_derivatives(&[9], &[1]),
        Err(Error::NotSupported { .. })
    ));
    assert!(matches!(
        inst.set_real(&[1, 2], &[1.0]),
        Err(Error::LengthMismatch { .. })
    ));
    // Unsupported status kinds are FMU errors with a log line.
    let e = inst.get_status(StatusKind::DoStepStatus).unwrap_err();
    assert!(e.log()[0].message.contains("not supported"), "{e}");
    let e = inst.cancel_step().unwrap_err();
    assert!(e.log()[0].message.contains("fmi2CancelStep"), "{e}");
}

#[test]
fn status_queries() {
    let fmu = open();
    let inst = initialised(&fmu, "status");
    inst.do_step(0.0, 0.5).unwrap();
    assert_eq!(
        inst.get_real_status(StatusKind::LastSuccessfulTime)
            .unwrap(),
        0.5
    );
    assert!(!inst.get_boolean_status(StatusKind::Terminated).unwrap());
    inst.terminate().unwrap();
}

#[test]
fn logging_captures_formatted_and_long_messages() {
    let fmu = open();
    let inst = fmu.instantiate("logger", true).unwrap();
    // 1000 bytes including printf directives: they must arrive verbatim.
    let label: String = "%s%d%n-".repeat(143)[..1000].to_owned();
    inst.set_string_by_name("label", &label).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let log = inst.drain_log();
    let first = &log[0];
    assert_eq!(first.instance, "logger");
    assert_eq!(first.status, Status::Ok);
    assert!(
        first
            .message
            .starts_with("fmi2Instantiate: resources at file:///")
    );
    let exit = log
        .iter()
        .find(|l| l.message.starts_with("fmi2ExitInitializationMode"))
        .expect("exit line");
    // Formatted by the importer's vsnprintf from the FMU's variadic call.
    assert!(
        exit.message
            .contains("m=1 k=39.4784 c=0.4 A=1 f=0.8 step=0.001 x0=0 v0=0 forcing=2 label=%s%d%n-"),
        "{}",
        exit.message
    );
    assert!(exit.message.ends_with(&label));
    assert!(exit.message.len() > 1000);

    // Logging off: events stop, errors still come.
    inst.set_debug_logging(false, &[]).unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    inst.get_state().unwrap();
    assert!(inst.drain_log().is_empty());
    inst.set_debug_logging(true, &["logEvents"]).unwrap();
    let _s = inst.get_state().unwrap();
    assert_eq!(inst.drain_log().len(), 2);
}

#[test]
fn state_get_set_and_serialize_round_trip() {
    let fmu = open();
    let inst = initialised(&fmu, "state");
    let out = [
        fmu.value_reference("x").unwrap(),
        fmu.value_reference("v").unwrap(),
        fmu.value_reference("rms_x").unwrap(),
    ];
    let h = 0.01;
    step_n(&inst, 0.0, h, 100, &out);
    inst.set_real_by_name("F_in", 0.3).unwrap();
    let snapshot = inst.get_state().unwrap();
    let bytes = inst.serialize_state(&snapshot).unwrap();
    assert!(!bytes.is_empty());

    let reference = step_n(&inst, 1.0, h, 200, &out);

    // Restore the in-memory state.
    inst.set_state(&snapshot).unwrap();
    assert_eq!(inst.get_real_by_name("F_in").unwrap(), 0.3);
    assert_eq!(step_n(&inst, 1.0, h, 200, &out), reference);

    // Restore from the serialized bytes.
    let restored = inst.deserialize_state(&bytes).unwrap();
    inst.set_state(&restored).unwrap();
    assert_eq!(step_n(&inst, 1.0, h, 200, &out), reference);

    // update_state overwrites a snapshot in place.
    let mut moving = inst.get_state().unwrap();
    inst.set_state(&snapshot).unwrap();
    inst.update_state(&mut moving).unwrap();
    assert_eq!(step_n(&inst, 1.0, h, 200, &out), reference);
    drop(moving);
    restored.free().unwrap();

    // The serialized state also works in a second instance.
    let other = fmu.instantiate("state-2", false).unwrap();
    let s2 = other.deserialize_state(&bytes).unwrap();
    other.set_state(&s2).unwrap();
    assert_eq!(step_n(&other, 1.0, h, 200, &out), reference);
    // ...but a snapshot object stays with its own instance.
    assert!(matches!(inst.set_state(&s2), Err(Error::ForeignState)));

    // Garbage bytes: the FMU refuses with a log line.
    let e = inst.deserialize_state(&bytes[..10]).unwrap_err();
    assert!(e.log()[0].message.contains("expected"), "{e}");
}

#[test]
fn reset_and_rerun_gives_the_same_result() {
    let fmu = open();
    let inst = fmu.instantiate("rerun", false).unwrap();
    let spec = SimSpec::new()
        .stop(5.0)
        .step(0.05)
        .set("c", 0.9)
        .output("x");
    let a = fmi2_import::run(&inst, &spec).unwrap();
    inst.reset().unwrap();
    let b = fmi2_import::run(&inst, &spec).unwrap();
    assert_eq!(a.final_values, b.final_values);
    let fresh = simulate(&fmu, &spec).unwrap();
    assert_eq!(a.final_values, fresh.final_values);
}

#[test]
fn two_instances_on_two_threads_agree() {
    let fmu = open();
    let spec = SimSpec::new()
        .stop(30.0)
        .step(0.01)
        .set("c", 0.55)
        .outputs(["x", "v", "rms_x"])
        .record(true);
    let handles: Vec<_> = (0..2)
        .map(|i| {
            let fmu = Arc::clone(&fmu);
            let spec = spec.clone().name(format!("thread-{i}"));
            std::thread::spawn(move || simulate(&fmu, &spec).unwrap())
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(results[0].final_values, results[1].final_values);
    assert_eq!(results[0].series, results[1].series);

    // An instance moved to another thread keeps working.
    let inst = initialised(&fmu, "moved");
    let x = std::thread::spawn(move || {
        inst.do_step(0.0, 1.0).unwrap();
        inst.get_real_by_name("x").unwrap()
    })
    .join()
    .unwrap();
    assert!(x.is_finite());
}

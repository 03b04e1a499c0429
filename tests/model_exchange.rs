//! The simulation's Model Exchange face (`hpis::sim::continuous`), through the native API:
//! equilibrium, the time event at `t_settle`, event indicators at the stops, discrete counters,
//! FMU-state round trips, and the refusals. Integration by real importers is tested against the
//! built `.fmu` in `fmu-tests/test_model_exchange.py`.

mod common;

use hpis::sim::continuous::{EVENT_INDICATORS, STATES};
use hpis::{Inputs, Layout, Params, RoadSource, Simulation, StrutModel};

const STRUTS: [StrutModel; 2] = [StrutModel::Nonlinear, StrutModel::Linear];

fn me_sim(p: Params) -> Simulation {
    let mut sim = Simulation::new(p, 0.0, &Inputs::default()).expect("valid parameters");
    sim.begin_continuous().expect("an ODE");
    sim
}

/// Classic RK4 through the continuous face, with the event iteration at every time event and
/// wherever the FMU asks for one; returns the number of event iterations.
fn rk4(sim: &mut Simulation, t_end: f64, h: f64) -> usize {
    let mut next_event = sim.update_discrete(&mut |_| {}).unwrap().next_event_time;
    let mut events = 0;
    let mut t = sim.time();
    let mut k = 0u64;
    let f = |sim: &mut Simulation, t: f64, x: &[f64; STATES]| {
        sim.set_time(t).unwrap();
        sim.set_continuous_states(x).unwrap();
        sim.derivatives().unwrap()
    };
    while t < t_end - 1e-12 {
        let mut t1 = ((k + 1) as f64 * h).min(t_end);
        if let Some(te) = next_event.filter(|&te| te < t1 - 1e-12) {
            t1 = te;
        }
        let dt = t1 - t;
        let x = sim.continuous_states();
        let add = |a: &[f64; STATES], b: &[f64; STATES], s: f64| -> [f64; STATES] {
            std::array::from_fn(|i| a[i] + s * b[i])
        };
        let k1 = f(sim, t, &x);
        let k2 = f(sim, t + dt / 2.0, &add(&x, &k1, dt / 2.0));
        let k3 = f(sim, t + dt / 2.0, &add(&x, &k2, dt / 2.0));
        let k4 = f(sim, t1, &add(&x, &k3, dt));
        let x1: [f64; STATES] =
            std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        sim.set_time(t1).unwrap();
        sim.set_continuous_states(&x1).unwrap();
        if ((k + 1) as f64 * h - t1).abs() < 1e-12 {
            k += 1;
        }
        t = t1;
        let time_event = next_event.is_some_and(|te| t >= te - 1e-12);
        if sim.needs_event().unwrap() || time_event {
            events += 1;
            next_event = sim.update_discrete(&mut |_| {}).unwrap().next_event_time;
        }
    }
    events
}

#[test]
fn the_static_equilibrium_has_zero_derivatives_on_a_flat_road() {
    for (layout, strut_model) in [Layout::S0, Layout::S1, Layout::S2]
        .into_iter()
        .flat_map(|l| STRUTS.map(|m| (l, m)))
    {
        let p = Params {
            layout,
            strut_model,
            road_source: RoadSource::External,
            ..Params::default()
        };
        let mut sim = me_sim(p.clone());
        let dx = sim.derivatives().unwrap();
        // Accelerations against g and the static tyre load (~6e4 N / 550 kg ~ 100 m/s^2).
        for (i, d) in dx.iter().enumerate() {
            assert!(d.abs() < 1e-9, "{layout:?} {strut_model:?}: der {i} = {d}");
        }
    }
}

#[test]
fn the_rms_integrals_start_at_the_time_event_and_grow_by_the_squared_indices() {
    let p = Params {
        layout: Layout::S2,
        t_settle: 0.5,
        ..Params::default()
    };
    let mut sim = me_sim(p);
    let first = sim.update_discrete(&mut |_| {}).unwrap();
    assert_eq!(first.next_event_time, Some(0.5));
    sim.set_time(0.3).unwrap();
    let dx = sim.derivatives().unwrap();
    assert!(dx[10..].iter().all(|&d| d == 0.0), "{dx:?}");
    // At the time event the integrals switch on; no further time event.
    sim.set_time(0.5).unwrap();
    assert!(sim.needs_event().unwrap());
    let at = sim.update_discrete(&mut |_| {}).unwrap();
    assert_eq!(at.next_event_time, None);
    sim.set_time(0.7).unwrap();
    let out = sim.outputs().unwrap();
    let dx = sim.derivatives().unwrap();
    let y = [
        out.body_acc,
        out.pitch_acc,
        out.sws_front,
        out.sws_rear,
        out.dtl_front,
        out.dtl_rear,
    ];
    for j in 0..6 {
        assert_eq!(dx[10 + j], y[j] * y[j], "index {j}");
    }
    // rms = sqrt(integral / (t - t_settle)).
    let mut x = sim.continuous_states();
    x[14] = 4.0 * 0.2;
    sim.set_continuous_states(&x).unwrap();
    assert!((sim.outputs().unwrap().rms_dtl_front - 2.0).abs() < 1e-12);
}

#[test]
fn rk4_through_the_continuous_face_agrees_with_the_stepping_solver() {
    // The same right-hand side two ways: the fixed-step solver at dt = 0.25 ms (exact road
    // integrals, exponential S2 branch) and plain RK4 over fmi2GetDerivatives at 1 ms; both
    // strut models (the linear one has the same stops and so the same events).
    for (layout, strut_model) in [Layout::S0, Layout::S1, Layout::S2]
        .into_iter()
        .flat_map(|l| STRUTS.map(|m| (l, m)))
    {
        let p = Params {
            layout,
            strut_model,
            ..Params::default()
        };
        let mut cs = Simulation::new(
            Params {
                dt: 0.00025,
                ..p.clone()
            },
            0.0,
            &Inputs::default(),
        )
        .unwrap();
        cs.advance(8.0, &mut |_| {}).unwrap();
        let mut me = me_sim(p);
        let events = rk4(&mut me, 8.0, 1e-3);
        assert!(events >= 1);
        let (a, b) = (cs.rms().rms(), me.rms().rms());
        for j in 0..6 {
            let rel = b[j] / a[j] - 1.0;
            assert!(
                rel.abs() < 1e-3,
                "{layout:?} {strut_model:?} index {j}: {rel:+.2e}"
            );
        }
    }
}

#[test]
fn the_stops_have_event_indicators_and_the_counters_change_only_in_event_mode() {
    let p = Params {
        layout: Layout::S0,
        road_source: RoadSource::External,
        ..Params::default()
    };
    let x_jounce = p.x_jounce;
    let mut sim = me_sim(p);
    sim.update_discrete(&mut |_| {}).unwrap();
    let z0 = sim.event_indicators().unwrap();
    assert_eq!(z0.len(), EVENT_INDICATORS);
    // Static: inside both stops, the tyres loaded.
    assert!(
        z0[0] < 0.0 && z0[2] > 0.0 && z0[8] > 0.0 && z0[9] > 0.0,
        "{z0:?}"
    );
    // Lower the body into the front jounce stop: x = -z3 + a*theta + zu1 (a = b = 1.8 m, so
    // the rear strut compresses as much and engages too).
    let mut x = sim.continuous_states();
    let static_x = -x[0] + 1.8 * x[1] + x[2];
    x[0] -= x_jounce - static_x + 0.01;
    sim.set_continuous_states(&x).unwrap();
    let z = sim.event_indicators().unwrap();
    assert!(
        z[0] > 0.0 && z[4] > 0.0,
        "the jounce indicators did not change sign: {z:?}"
    );
    // At rest the engaged stop pushes (its force's zero lies below), the tyres do not move.
    assert!(z[1] > 0.0 && z[5] > 0.0, "{z:?}");
    assert_eq!((z[8], z[9]), (z0[8], z0[9]));
    let before = sim.outputs().unwrap().stop_engagements;
    assert_eq!(before, 0, "counted outside event mode");
    assert!(sim.needs_event().unwrap());
    let mut seen = Vec::new();
    sim.update_discrete(&mut |e| seen.push(e)).unwrap();
    assert_eq!(sim.outputs().unwrap().stop_engagements, 2);
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert!(!sim.needs_event().unwrap());
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    let p = Params {
        layout: Layout::S2,
        ..Params::default()
    };
    let mut a = me_sim(p);
    rk4(&mut a, 3.0, 1e-3);
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut b: Simulation = postcard::from_bytes(&bytes).unwrap();
    b.rebuild().unwrap();
    assert!(b.is_continuous());
    for sim in [&mut a, &mut b] {
        sim.set_time(3.1).unwrap();
    }
    assert_eq!(a.derivatives().unwrap(), b.derivatives().unwrap());
    assert_eq!(a.event_indicators().unwrap(), b.event_indicators().unwrap());
    assert_eq!(a.outputs().unwrap(), b.outputs().unwrap());
}

#[test]
fn the_continuous_face_refuses_what_it_cannot_do() {
    let mut sim = me_sim(Params::default());
    let e = sim.advance(1.0, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("Model Exchange"), "{e}");
    let e = sim.set_time(-1.0).unwrap_err().to_string();
    assert!(e.contains("time = -1") && e.contains("start time"), "{e}");
    let mut x = sim.continuous_states();
    x[5] = f64::NAN;
    let e = sim.set_continuous_states(&x).unwrap_err().to_string();
    assert!(e.contains("pitch rate"), "{e}");
    // Past the longest built-in road Model Exchange keeps: an error with the reach, not a
    // silently wrong road.
    let e = {
        sim.set_time(1e7).unwrap();
        sim.derivatives().unwrap_err().to_string()
    };
    assert!(e.contains("reaches t = ") && e.contains("road_ds"), "{e}");
}

#[test]
fn tyre_damping_on_an_external_road_is_refused_not_approximated() {
    let p = Params {
        road_source: RoadSource::External,
        ct2: 500.0,
        ..Params::default()
    };
    let mut sim = Simulation::new(p.clone(), 0.0, &Inputs::default()).unwrap();
    let e = sim.begin_continuous().unwrap_err().to_string();
    assert!(
        e.starts_with("ct2 = 500") && e.contains("Model Exchange"),
        "{e}"
    );
    // On the built-in road the rate is known: accepted.
    let p = Params {
        road_source: RoadSource::Internal,
        ..p
    };
    let mut sim = Simulation::new(p, 0.0, &Inputs::default()).unwrap();
    sim.begin_continuous().unwrap();
}

#[test]
fn a_tunable_that_moves_the_s2_branch_force_says_so() {
    let p = Params {
        layout: Layout::S2,
        ..Params::default()
    };
    let mut sim = me_sim(p.clone());
    rk4(&mut sim, 2.5, 1e-3);
    let u = sim.continuous_states()[8];
    assert!(u != 0.0);
    sim.set_isd([p.b1, p.b2], [2.0 * p.c1, p.c2]).unwrap();
    assert_eq!(sim.continuous_states()[8], 2.0 * u);
    let update = sim.update_discrete(&mut |_| {}).unwrap();
    assert!(update.states_changed);
    assert!(!sim.update_discrete(&mut |_| {}).unwrap().states_changed);
}

/// The same face through the exported C functions: the adapter's checks in front of this
/// model (the adapter's own tests use a one-state model).
mod c_abi {
    use super::common::MeInstance as Me;
    use fmi2_test_master::sys;
    use fmi2_test_master::{Status, status};
    use hpis::fmi::{FUNCTIONS, ME_FUNCTIONS, vr};

    const NX: usize = hpis::sim::continuous::STATES;

    /// An instance for Model Exchange, initialized, in event mode.
    fn me(reals: &[(u32, f64)]) -> Me {
        let me = Me::new(c"me");
        let c = me.c;
        unsafe {
            assert_eq!((FUNCTIONS.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 1, 20.0), 0);
            assert_eq!((FUNCTIONS.fmi2EnterInitializationMode)(c), 0);
            for (r, v) in reals {
                assert_eq!((FUNCTIONS.fmi2SetReal)(c, r, 1, v), 0);
            }
            assert_eq!((FUNCTIONS.fmi2ExitInitializationMode)(c), 0);
        }
        me
    }

    fn last(me: &Me) -> String {
        me.sink.take_log().join("\n")
    }

    /// Into continuous-time mode, with the states there.
    fn continuous(m: &Me) -> [f64; NX] {
        let mut x = [0.0; NX];
        unsafe {
            let mut info = sys::fmi2EventInfo::default();
            assert_eq!((ME_FUNCTIONS.fmi2NewDiscreteStates)(m.c, &mut info), 0);
            assert_eq!((ME_FUNCTIONS.fmi2EnterContinuousTimeMode)(m.c), 0);
            assert_eq!(
                (ME_FUNCTIONS.fmi2GetContinuousStates)(m.c, x.as_mut_ptr(), NX),
                0
            );
        }
        x
    }

    /// Each refusal on a fresh instance (an fmi2Error leaves the instance in the Error state).
    #[test]
    fn the_c_functions_check_before_the_model_computes() {
        let mut dx = [0.0; NX];
        unsafe {
            // A Co-Simulation function on a Model Exchange instance.
            let m = me(&[]);
            let s = status((FUNCTIONS.fmi2DoStep)(m.c, 0.0, 0.01, 1));
            assert_eq!(s, Status::Error);
            assert!(last(&m).contains("Model Exchange"));
            // Wrong length, NULL array.
            let m = me(&[]);
            let s = status((ME_FUNCTIONS.fmi2GetDerivatives)(
                m.c,
                dx.as_mut_ptr(),
                NX - 1,
            ));
            assert_eq!(s, Status::Error);
            assert!(last(&m).contains(&format!("this model has {NX}")));
            let m = me(&[]);
            let s = status((ME_FUNCTIONS.fmi2GetDerivatives)(
                m.c,
                std::ptr::null_mut(),
                NX,
            ));
            assert_eq!(s, Status::Error);
            // States are set in continuous-time mode only.
            let m = me(&[]);
            let x = [0.0; NX];
            let s = status((ME_FUNCTIONS.fmi2SetContinuousStates)(m.c, x.as_ptr(), NX));
            assert_eq!(s, Status::Error);
            assert!(last(&m).contains("fmi2SetContinuousStates"));
            // Only continuous inputs may change in continuous-time mode.
            let m = me(&[]);
            continuous(&m);
            let s = (FUNCTIONS.fmi2SetReal)(m.c, &vr::B1, 1, &100.0);
            assert_eq!(status(s), Status::Error);
            assert!(last(&m).contains("ContinuousTimeMode"));
        }
    }

    #[test]
    fn a_model_failure_names_the_strut_and_nan_never_comes_out() {
        let mut dx = [f64::NAN; NX];
        unsafe {
            let m = me(&[]);
            let x = continuous(&m);
            assert_eq!(
                (ME_FUNCTIONS.fmi2GetDerivatives)(m.c, dx.as_mut_ptr(), NX),
                0
            );
            assert!(dx.iter().all(|d| d.is_finite()));
            // A NaN state is refused, naming its index.
            let mut bad = x;
            bad[3] = f64::NAN;
            let s = (ME_FUNCTIONS.fmi2SetContinuousStates)(m.c, bad.as_ptr(), NX);
            assert_eq!(status(s), Status::Error);
            let log = last(&m);
            assert!(log.contains("x[3] = NaN"), "{log}");
            // A body dropped 0.6 m onto its struts: the gas law's guard, named.
            let m = me(&[]);
            let mut x = continuous(&m);
            x[0] -= 0.6;
            assert_eq!(
                (ME_FUNCTIONS.fmi2SetContinuousStates)(m.c, x.as_ptr(), NX),
                0
            );
            let s = (ME_FUNCTIONS.fmi2GetDerivatives)(m.c, dx.as_mut_ptr(), NX);
            assert_eq!(status(s), Status::Error);
            let log = last(&m);
            assert!(
                log.contains("strut") && log.contains("gas_volume_min"),
                "{log}"
            );
        }
    }

    #[test]
    fn the_nominals_and_the_time_event_reach_the_importer() {
        let m = me(&[(vr::T_SETTLE, 0.75)]);
        let mut n = [0.0; NX];
        unsafe {
            assert_eq!(
                (ME_FUNCTIONS.fmi2GetNominalsOfContinuousStates)(m.c, n.as_mut_ptr(), NX),
                0
            );
            assert!(n.iter().all(|v| *v > 0.0 && v.is_finite()), "{n:?}");
            let mut info = sys::fmi2EventInfo::default();
            assert_eq!((ME_FUNCTIONS.fmi2NewDiscreteStates)(m.c, &mut info), 0);
            assert_eq!((info.nextEventTimeDefined, info.nextEventTime), (1, 0.75));
        }
    }
}

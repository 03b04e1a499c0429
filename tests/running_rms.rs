//! The running RMS outputs at every instant, not only at the end: each internal step adds a
//! non-negative amount to every integral of a square, and at every communication point the RMS
//! agrees with the RMS of a finely stepped run's own signal.

use hpis::{Inputs, Layout, Outputs, Params, RoadSource, Simulation};

const LAYOUTS: [Layout; 3] = [Layout::S0, Layout::S1, Layout::S2];
const NAMES: [&str; 6] = [
    "body_acc",
    "pitch_acc",
    "sws_front",
    "sws_rear",
    "dtl_front",
    "dtl_rear",
];

fn indices(o: &Outputs) -> [f64; 6] {
    [
        o.body_acc,
        o.pitch_acc,
        o.sws_front,
        o.sws_rear,
        o.dtl_front,
        o.dtl_rear,
    ]
}

fn rms(o: &Outputs) -> [f64; 6] {
    [
        o.rms_body_acc,
        o.rms_pitch_acc,
        o.rms_sws_front,
        o.rms_sws_rear,
        o.rms_dtl_front,
        o.rms_dtl_rear,
    ]
}

/// An external road: a sum of incommensurate sines plus a class-B-sized roughness at 1 ms,
/// the rear wheel 0.36 s behind (1.8 + 1.8 m at 10 m/s).
fn external_road(t: f64) -> [f64; 2] {
    let z = |t: f64| {
        0.004 * (2.0 * std::f64::consts::PI * 1.3 * t).sin()
            + 0.002 * (2.0 * std::f64::consts::PI * 4.7 * t + 0.4).sin()
            + 0.0008 * (2.0 * std::f64::consts::PI * 17.0 * t + 1.1).sin()
            + 0.0003 * (2.0 * std::f64::consts::PI * 61.0 * t + 2.3).sin()
    };
    [z(t), z(t - 0.36)]
}

#[derive(Clone, Copy, Debug)]
enum Road {
    /// The built-in road, at this speed [m/s].
    Internal(f64),
    /// External, held over each communication step.
    Held,
    /// External, ramped over each communication step to the next value.
    Ramped,
}

fn sim(layout: Layout, road: Road, dt: f64) -> Simulation {
    let p = Params {
        layout,
        dt,
        speed: match road {
            Road::Internal(speed) => speed,
            _ => Params::default().speed,
        },
        road_source: match road {
            Road::Internal(_) => RoadSource::Internal,
            _ => RoadSource::External,
        },
        ..Params::default()
    };
    let z = external_road(0.0);
    let inputs = Inputs {
        zr_front: z[0],
        zr_rear: z[1],
    };
    Simulation::new(p, 0.0, &inputs).expect("valid parameters")
}

/// Sets the external road for the communication step `[t0, t0 + comm]`: held at its value at
/// `t0`, or ramped to its value at the step's end.
fn feed(s: &mut Simulation, road: Road, t0: f64, comm: f64) {
    match road {
        Road::Internal(_) => {}
        Road::Held => s.set_road_input(external_road(t0), [0.0; 2]).unwrap(),
        Road::Ramped => {
            let (a, b) = (external_road(t0), external_road(t0 + comm));
            s.set_road_input(a, [(b[0] - a[0]) / comm, (b[1] - a[1]) / comm])
                .unwrap();
        }
    }
}

/// Runs to `t_end` in communication steps of `comm`, calling `at(t, sim)` at each point.
fn run(
    layout: Layout,
    road: Road,
    dt: f64,
    comm: f64,
    t_end: f64,
    mut at: impl FnMut(f64, &mut Simulation),
) {
    let mut s = sim(layout, road, dt);
    let n = (t_end / comm).round() as usize;
    for k in 0..n {
        let (t0, t1) = (k as f64 * comm, (k + 1) as f64 * comm);
        feed(&mut s, road, t0, comm);
        s.advance(t1, &mut |_| {}).unwrap();
        at(t1, &mut s);
    }
}

#[test]
fn no_internal_step_lowers_an_integral_of_a_square() {
    for layout in LAYOUTS {
        for road in [
            Road::Internal(10.0),
            Road::Internal(20.0),
            Road::Held,
            Road::Ramped,
        ] {
            // 1 ms communication steps cut every 5 ms step: full and partial steps both.
            let comm = match road {
                Road::Internal(_) => 0.005,
                _ => 0.001,
            };
            let mut last = [0.0; 6];
            let mut decreases = [0usize; 6];
            run(layout, road, 0.005, comm, 20.0, |_, s| {
                let now = s.rms().integrals();
                for j in 0..6 {
                    if now[j] < last[j] {
                        decreases[j] += 1;
                    }
                }
                last = now;
            });
            assert_eq!(
                decreases, [0; 6],
                "{layout:?} on the {road:?} road: steps that lowered the integral of the square of \
                 {NAMES:?}"
            );
        }
    }
}

/// The RMS at each communication point of a run at `dt`, against the RMS of the signal of a
/// run at 0.25 ms (the trapezoid of its squares at every fine step), from 0.5 s after
/// `t_settle` on.
fn compare_with_fine_signal(
    layout: Layout,
    road: Road,
    comm: f64,
    t_end: f64,
) -> ([f64; 6], [f64; 6]) {
    let t_settle = Params::default().t_settle;
    let fine_dt = 0.25e-3;
    // The fine run's own RMS of its signal, at every fine step.
    let mut fine = Vec::new();
    let (mut sum, mut prev, mut started) = ([0.0; 6], [0.0; 6], false);
    let fine_comm = match road {
        Road::Internal(_) => fine_dt,
        // The same external road: the same ramps (or holds) per coarse communication step,
        // subdivided.
        _ => comm,
    };
    let sub = match road {
        Road::Internal(_) => 1,
        _ => (comm / fine_dt).round() as usize,
    };
    let mut s = sim(layout, road, fine_dt);
    let n = (t_end / fine_comm).round() as usize;
    for k in 0..n {
        let (t0, t1) = (k as f64 * fine_comm, (k + 1) as f64 * fine_comm);
        feed(&mut s, road, t0, comm);
        for m in 0..sub {
            let t = if sub == 1 {
                t1
            } else {
                t0 + (m + 1) as f64 * fine_dt
            };
            s.advance(t, &mut |_| {}).unwrap();
            let y = indices(&s.outputs().unwrap());
            if t > t_settle + 1e-9 {
                if started {
                    for j in 0..6 {
                        sum[j] += 0.5 * fine_dt * (prev[j] * prev[j] + y[j] * y[j]);
                    }
                }
                fine.push((t, sum.map(|x| (x / (t - t_settle)).sqrt())));
            }
            if (t - t_settle).abs() < 1e-9 {
                started = true;
            }
            prev = y;
        }
    }
    let reference = |t: f64| {
        let i = fine.partition_point(|(tf, _)| *tf < t - 1e-9);
        let (tf, r) = fine[i];
        assert!((tf - t).abs() < 1e-9, "no fine point at {t}");
        r
    };
    let (mut worst, mut last) = ([0.0f64; 6], [0.0; 6]);
    run(layout, road, 0.005, comm, t_end, |t, s| {
        if t < t_settle + 0.5 - 1e-9 {
            return;
        }
        let (got, want) = (rms(&s.outputs().unwrap()), reference(t));
        for j in 0..6 {
            let e = (got[j] - want[j]) / want[j];
            worst[j] = worst[j].max(e.abs());
            last[j] = e;
        }
    });
    (worst, last)
}

fn check(layout: Layout, road: Road, comm: f64) {
    let (worst, last) = compare_with_fine_signal(layout, road, comm, 20.0);
    let pct = |v: [f64; 6]| v.map(|e| format!("{:+.3}", 100.0 * e)).join(" ");
    eprintln!(
        "{layout:?} {road:?} {comm}: worst % [{}], at 20 s % [{}]",
        pct(worst),
        pct(last)
    );
    for j in 0..6 {
        assert!(
            worst[j] < 0.01 && last[j].abs() < 0.0025,
            "{layout:?}, {road:?} road, {comm} s steps: rms_{} is off the fine run's signal by up to \
             {:.3} % (at 20 s: {:+.3} %)",
            NAMES[j],
            100.0 * worst[j],
            100.0 * last[j]
        );
    }
}

#[test]
fn every_rms_follows_the_fine_signal_at_every_point_on_the_internal_road() {
    for layout in LAYOUTS {
        for speed in [10.0, 20.0] {
            check(layout, Road::Internal(speed), 0.005);
            check(layout, Road::Internal(speed), 0.0125);
            // Communication points inside the 5 ms steps: served by the dense output.
            check(layout, Road::Internal(speed), 0.001);
        }
    }
}

#[test]
fn every_rms_follows_the_fine_signal_at_every_point_on_a_ramped_external_road() {
    for layout in LAYOUTS {
        check(layout, Road::Ramped, 0.001);
    }
}

#[test]
fn every_rms_follows_the_fine_signal_at_every_point_on_a_held_external_road() {
    for layout in LAYOUTS {
        check(layout, Road::Held, 0.001);
    }
}

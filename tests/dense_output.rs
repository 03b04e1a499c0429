//! Communication points inside an internal step on the built-in road (docs/MODEL.md §9.6): the
//! step is taken whole and the caller's time is served from its dense output, so the
//! trajectory does not depend on the communication step, an FMU state taken inside a step
//! continues bit for bit, and a change of a tunable there takes effect at that time.

use hpis::{Inputs, Layout, Params, Simulation};

fn sim(layout: Layout) -> Simulation {
    let p = Params {
        layout,
        ..Params::default()
    };
    Simulation::new(p, 0.0, &Inputs::default()).unwrap()
}

/// Advances by `comm` to `t_end`, calling `at` at every point.
fn run(s: &mut Simulation, comm: f64, t_end: f64, mut at: impl FnMut(f64, &mut Simulation)) {
    let n = (t_end / comm).round() as u64;
    for k in 1..=n {
        let t = k as f64 * comm;
        s.advance(t, &mut |_| {}).unwrap();
        at(t, s);
    }
}

#[test]
fn the_trajectory_does_not_depend_on_the_communication_step() {
    for layout in [Layout::S0, Layout::S1, Layout::S2] {
        // Every 10 ms, from runs at 10 ms, 1 ms and 0.7 ms (which never meets the grid).
        let mut coarse = Vec::new();
        run(&mut sim(layout), 0.01, 6.0, |_, s| {
            coarse.push(s.outputs().unwrap())
        });
        for comm in [0.001, 0.0007] {
            let mut s = sim(layout);
            let mut k = 0;
            run(&mut s, comm, 6.0, |t, s| {
                // Read at every point, as a master that plots: reading changes nothing.
                let out = s.outputs().unwrap();
                let on_coarse = ((t / 0.01).round() * 0.01 - t).abs() < 1e-9;
                if on_coarse && comm == 0.001 {
                    assert_eq!(out, coarse[k], "{layout:?} at t = {t}");
                    k += 1;
                }
            });
            s.advance(6.0, &mut |_| {}).unwrap();
            assert_eq!(
                s.outputs().unwrap(),
                *coarse.last().unwrap(),
                "{layout:?}, {comm} s steps, at 6 s"
            );
        }
    }
}

#[test]
fn an_fmu_state_inside_a_step_continues_bit_for_bit() {
    let mut a = sim(Layout::S2);
    a.advance(3.0021, &mut |_| {}).unwrap();
    assert!(a.grid_time() < a.time(), "not inside a step");
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut b: Simulation = postcard::from_bytes(&bytes).unwrap();
    b.rebuild().unwrap();
    assert_eq!(a.outputs().unwrap(), b.outputs().unwrap());
    for s in [&mut a, &mut b] {
        run(s, 0.0013, 1.3, |_, _| {});
        s.advance(3.0021 + 1.3, &mut |_| {}).unwrap();
    }
    assert_eq!(a.outputs().unwrap(), b.outputs().unwrap());
    assert_eq!(a.state(), b.state());
}

#[test]
fn a_tunable_set_inside_a_step_takes_effect_there_and_a_refused_one_changes_nothing() {
    let p = Params::default();
    let (mut a, mut b) = (sim(Layout::S2), sim(Layout::S2));
    for s in [&mut a, &mut b] {
        s.advance(2.5031, &mut |_| {}).unwrap();
    }
    // Refused: b's trajectory must stay a's.
    assert!(b.set_isd([-1.0, p.b2], [p.c1, p.c2]).is_err());
    for s in [&mut a, &mut b] {
        s.advance(4.0, &mut |_| {}).unwrap();
    }
    assert_eq!(a.outputs().unwrap(), b.outputs().unwrap());
    // Accepted inside a step: the state is brought to that time first.
    let mut c = sim(Layout::S2);
    c.advance(2.5031, &mut |_| {}).unwrap();
    c.set_isd([p.b1, p.b2], [2.0 * p.c1, p.c2]).unwrap();
    assert_eq!(c.grid_time(), 2.5031);
    assert_eq!(c.time(), 2.5031);
    c.advance(4.0, &mut |_| {}).unwrap();
    assert_ne!(c.outputs().unwrap(), a.outputs().unwrap());
}

#[test]
fn inside_a_step_the_outputs_follow_a_fine_run() {
    // Against dt = 0.25 ms read at the same 1 ms points: the dense output adds little to the
    // 5 ms grid's own error (measured: 1.7e-4 of each signal's range at most, S2 body_acc).
    for layout in [Layout::S0, Layout::S1, Layout::S2] {
        let mut fine = Simulation::new(
            Params {
                layout,
                dt: 0.00025,
                ..Params::default()
            },
            0.0,
            &Inputs::default(),
        )
        .unwrap();
        let mut s = sim(layout);
        let (mut worst, mut lo, mut hi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        let n = 4000;
        for k in 1..=n {
            let t = k as f64 * 0.001;
            fine.advance(t, &mut |_| {}).unwrap();
            s.advance(t, &mut |_| {}).unwrap();
            let (f, d) = (fine.outputs().unwrap(), s.outputs().unwrap());
            worst = worst.max((f.body_acc - d.body_acc).abs());
            lo = lo.min(f.body_acc);
            hi = hi.max(f.body_acc);
        }
        let rel = worst / (hi - lo);
        assert!(
            rel < 1e-3,
            "{layout:?}: body_acc off by {rel:.2e} of its range"
        );
    }
}

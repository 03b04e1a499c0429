//! Physics against physics: closed-form equilibria, the linearised eigenfrequencies of
//! docs/MODEL.md §5, the S2 limits of §3, energy conservation without damping, and
//! stability and accuracy over the whole tuning box.

use hpis::model::halfcar::{NY, Vehicle};
use hpis::model::road::RoadSample;
use hpis::{Inputs, Layout, Params, RoadSource, Simulation};
use nalgebra::DMatrix;

const G: f64 = 9.81;

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

fn external() -> Params {
    Params {
        road_source: RoadSource::External,
        ..Params::default()
    }
}

fn rms_of(p: Params, t_end: f64) -> [f64; 6] {
    let mut s = Simulation::new(p, 0.0, &Inputs::default()).expect("valid parameters");
    s.advance(t_end, &mut |_| {}).expect("runs");
    s.rms().rms()
}

/// Closed form: each strut carries its share of the body's weight, `A1*P0*w^-r = F`, so
/// `x = (H0/kappa) * (1 - (A1*P0/F)^(1/r))`; each tyre carries strut load plus axle weight.
fn closed_form(p: &Params) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let kappa = p.A1 / p.A2;
    let f = [p.m3 * G * p.b / (p.a + p.b), p.m3 * G * p.a / (p.a + p.b)];
    let x = f.map(|f| p.H0 / kappa * (1.0 - (p.A1 * p.P0 / f).powf(1.0 / p.r)));
    let k = x.map(|x| p.A1 * p.P0 * kappa * p.r / p.H0 * (1.0 - kappa * x / p.H0).powf(-p.r - 1.0));
    let w = [f[0] + p.m1 * G, f[1] + p.m2 * G];
    (x, k, w)
}

#[test]
fn static_equilibrium_matches_the_closed_form_nominal_and_loaded() {
    for (load, a) in [(1.0, 1.8), (1.3, 1.8), (0.85, 1.8), (1.15, 1.6)] {
        let p = Params {
            m3: 10689.5 * load,
            a,
            ..external()
        };
        let s = Simulation::new(p.clone(), 0.0, &Inputs::default()).unwrap();
        let (x, k, w) = closed_form(&p);
        let st = s.statics();
        for (got, want) in [(st.x1_static, x[0]), (st.x2_static, x[1])] {
            assert!(
                (got - want).abs() < 1e-10,
                "load {load}, a {a}: x {got} vs {want}"
            );
        }
        for (got, want) in [
            (st.k1_static, k[0]),
            (st.k2_static, k[1]),
            (st.Ft1_static, w[0]),
            (st.Ft2_static, w[1]),
        ] {
            assert!(
                (got / want - 1.0).abs() < 1e-9,
                "load {load}, a {a}: {got} vs {want}"
            );
        }
        // The state itself: axles sit on deflected tyres, the body on the compressed struts.
        let y = s.state();
        let zu = [-w[0] / p.kt1, -w[1] / p.kt2];
        assert!((y[2] - zu[0]).abs() < 1e-10 && (y[3] - zu[1]).abs() < 1e-10);
        let zs = [zu[0] - x[0], zu[1] - x[1]];
        let theta = (zs[1] - zs[0]) / (p.a + p.b);
        assert!((y[1] - theta).abs() < 1e-10 && (y[0] - (zs[0] + p.a * theta)).abs() < 1e-10);
    }
}

#[test]
fn the_stiffness_follows_the_load() {
    // +30 % load: stiffer gas spring, by (F1/F0)^((r+1)/r) since k ~ w^(-r-1) and F ~ w^-r.
    let p0 = external();
    let p1 = Params {
        m3: 1.3 * p0.m3,
        ..external()
    };
    let k0 = Simulation::new(p0, 0.0, &Inputs::default())
        .unwrap()
        .statics()
        .k1_static;
    let k1 = Simulation::new(p1, 0.0, &Inputs::default())
        .unwrap()
        .statics()
        .k1_static;
    let expect = 1.3f64.powf((1.2 + 1.0) / 1.2);
    assert!(
        (k1 / k0 / expect - 1.0).abs() < 1e-9,
        "{} vs {expect}",
        k1 / k0
    );
}

#[test]
fn at_rest_nothing_moves() {
    for layout in [Layout::S0, Layout::S1, Layout::S2] {
        for inputs in [
            Inputs::default(),
            Inputs {
                zr_front: 0.05,
                zr_rear: -0.03,
            },
        ] {
            let p = Params {
                layout,
                m3: 12_000.0,
                ..external()
            };
            let mut s = Simulation::new(p, 0.0, &inputs).unwrap();
            let y0 = *s.state();
            s.advance(10.0, &mut |_| {}).unwrap();
            let out = s.outputs().unwrap();
            assert!(
                out.body_acc.abs() < 1e-9 && out.pitch_acc.abs() < 1e-9,
                "{layout:?}: {out:?}"
            );
            assert!(out.sws_front.abs() < 1e-12 && out.dtl_rear.abs() < 1e-6);
            // Positions to a picometre; the S2 branch forces (N) to a micronewton.
            for (i, (a, b)) in y0.iter().zip(s.state()).enumerate() {
                let tol = if i < 8 { 1e-12 } else { 1e-6 };
                assert!(
                    (a - b).abs() < tol,
                    "{layout:?}: state {i} drifted from equilibrium: {a} -> {b}"
                );
            }
            // On a tilted road the whole car tilts, the struts do not.
            let tilt = (inputs.zr_rear - inputs.zr_front) / 3.6;
            assert!(
                (out.body_pitch - tilt).abs() < 1e-12,
                "{} vs {tilt}",
                out.body_pitch
            );
        }
    }
}

/// Undamped eigenfrequencies of the implemented right-hand side, linearised by central
/// differences about the static equilibrium.
fn eigenfrequencies(p: &Params) -> Vec<f64> {
    let p = Params {
        Cp: 0.0,
        c1: 0.0,
        c2: 0.0,
        ct1: 0.0,
        ct2: 0.0,
        ..p.clone()
    };
    let sim = Simulation::new(p.clone(), 0.0, &Inputs::default()).unwrap();
    let veh = Vehicle::new(&p);
    let y0 = *sim.state();
    let road = RoadSample::default();
    let mut a = DMatrix::<f64>::zeros(8, 8);
    for j in 0..8 {
        let h = if j < 4 { 1e-7 } else { 1e-6 };
        let (mut yp, mut ym) = (y0, y0);
        yp[j] += h;
        ym[j] -= h;
        let (mut dp, mut dm) = ([0.0; NY], [0.0; NY]);
        veh.eval_any(&yp, &road, &mut dp).unwrap();
        veh.eval_any(&ym, &road, &mut dm).unwrap();
        for i in 0..8 {
            a[(i, j)] = (dp[i] - dm[i]) / (2.0 * h);
        }
    }
    let mut f: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| l.im / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// The same frequencies from the linear model written out by hand: `M q'' + K q = 0` with
/// `K = G^T diag(k_static) G + E^T diag(kt) E`, `k_static` from the closed form, `M = M0`
/// (+ `G^T B G` in S1).
fn linear_model_frequencies(p: &Params) -> Vec<f64> {
    let (_, k, _) = closed_form(p);
    let g = DMatrix::from_row_slice(2, 4, &[-1.0, p.a, 1.0, 0.0, -1.0, -p.b, 0.0, 1.0]);
    let mut kk =
        g.transpose() * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(k.to_vec())) * &g;
    kk[(2, 2)] += p.kt1;
    kk[(3, 3)] += p.kt2;
    let mut m = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![p.m3, p.J, p.m1, p.m2]));
    if p.layout == Layout::S1 {
        m += g.transpose()
            * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![p.b1, p.b2]))
            * &g;
    }
    let mut f: Vec<f64> = (m.try_inverse().unwrap() * kk)
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re.sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

#[test]
fn linearised_eigenfrequencies_match_the_specification_and_the_linear_model() {
    let nominal = Params {
        layout: Layout::S0,
        ..external()
    };
    let f = eigenfrequencies(&nominal);
    assert_eq!(f.len(), 4, "{f:?}");
    // docs/MODEL.md §5: body ~0.71 Hz (heave and pitch), wheel hop ~7.2 Hz rear, ~7.8 Hz front.
    for (got, want) in f.iter().zip([0.71, 0.71, 7.2, 7.8]) {
        assert!((got / want - 1.0).abs() < 0.01, "{f:?}");
    }
    let heavy = Params {
        m3: 1.3 * 10689.5,
        J: 1.3 * 34634.0,
        ..nominal.clone()
    };
    let s1 = Params {
        layout: Layout::S1,
        ..external()
    };
    for p in [&nominal, &heavy, &s1] {
        let (got, want) = (eigenfrequencies(p), linear_model_frequencies(p));
        assert!(
            max_rel(&got, &want) < 1e-5,
            "{:?}: {got:?} vs {want:?}",
            p.layout
        );
    }
    // A heavier body rides on a stiffer gas spring: its frequency rises (it would fall on a
    // linear spring), and S1's inerters slow every mode.
    assert!(eigenfrequencies(&heavy)[0] > f[0]);
    assert!(eigenfrequencies(&s1).iter().zip(&f).all(|(a, b)| a < b));
}

#[test]
fn s2_with_no_inertance_or_no_damping_is_exactly_s0() {
    let s0 = rms_of(
        Params {
            layout: Layout::S0,
            ..Params::default()
        },
        20.0,
    );
    for (b, c) in [(0.0, 3000.0), (2000.0, 0.0), (0.0, 0.0)] {
        let s2 = rms_of(
            Params {
                layout: Layout::S2,
                b1: b,
                b2: b,
                c1: c,
                c2: c,
                ..Params::default()
            },
            20.0,
        );
        assert_eq!(s2, s0, "b = {b}, c = {c}");
    }
}

#[test]
fn s2_converges_to_its_limits() {
    let t = 20.0;
    // b -> 0 (a stiff branch, c/b = 1e7 1/s at dt = 5 ms): S0, stable and accurate.
    let s0 = rms_of(
        Params {
            layout: Layout::S0,
            ..Params::default()
        },
        t,
    );
    let tiny = rms_of(
        Params {
            b1: 1e-3,
            b2: 1e-3,
            c1: 1e4,
            c2: 1e4,
            ..Params::default()
        },
        t,
    );
    assert!(max_rel(&tiny, &s0) < 1e-4, "{}", max_rel(&tiny, &s0));
    // b -> infinity: the inerter stands still, the damper acts alone: S1 with b = 0.
    let s1_damper = rms_of(
        Params {
            layout: Layout::S1,
            b1: 0.0,
            b2: 0.0,
            ..Params::default()
        },
        t,
    );
    let huge = rms_of(
        Params {
            b1: 1e9,
            b2: 1e9,
            ..Params::default()
        },
        t,
    );
    assert!(
        max_rel(&huge, &s1_damper) < 1e-4,
        "{}",
        max_rel(&huge, &s1_damper)
    );
    // c -> infinity: the damper locks, the inerter acts alone: S1 with c = 0. The gap shrinks
    // like b*omega/c: tenfold per decade of c (tiny steps: c/m1 is explicit).
    let base = Params {
        b1: 500.0,
        b2: 500.0,
        dt: 1e-6,
        t_settle: 0.5,
        ..Params::default()
    };
    let s1_inerter = rms_of(
        Params {
            layout: Layout::S1,
            c1: 0.0,
            c2: 0.0,
            ..base.clone()
        },
        1.5,
    );
    let gap = |c: f64| {
        max_rel(
            &rms_of(
                Params {
                    c1: c,
                    c2: c,
                    ..base.clone()
                },
                1.5,
            ),
            &s1_inerter,
        )
    };
    let (g1, g2) = (gap(1e6), gap(1e7));
    assert!(
        g2 < 0.02 && g1 / g2 > 7.0,
        "gaps {g1} (c = 1e6), {g2} (c = 1e7)"
    );
}

#[test]
fn the_whole_tuning_box_is_stable_and_accurate() {
    for layout in [Layout::S1, Layout::S2] {
        for b in [0.0, 1.0, 30.0, 300.0, 3000.0] {
            for c in [0.0, 10.0, 1000.0, 10_000.0] {
                let p = Params {
                    layout,
                    b1: b,
                    b2: b,
                    c1: c,
                    c2: c,
                    ..Params::default()
                };
                let coarse = rms_of(p.clone(), 20.0);
                let fine = rms_of(
                    Params {
                        dt: p.dt / 10.0,
                        ..p
                    },
                    20.0,
                );
                let d = max_rel(&coarse, &fine);
                assert!(d < 0.005, "{layout:?} b = {b}, c = {c}: {d}");
            }
        }
    }
}

/// Total mechanical energy: kinetic (with the inerters' in S1), gas-spring, tyre, gravity.
fn energy(p: &Params, y: &[f64; NY], zr: [f64; 2]) -> f64 {
    let kappa = p.A1 / p.A2;
    let x = [-y[0] + p.a * y[1] + y[2], -y[0] - p.b * y[1] + y[3]];
    let v = [-y[4] + p.a * y[5] + y[6], -y[4] - p.b * y[5] + y[7]];
    // V_gas(x) = int_0^x A1 P0 (1 - kappa s/H0)^-r ds.
    let gas = |x: f64| {
        p.A1 * p.P0 * p.H0 / (kappa * (p.r - 1.0))
            * ((1.0 - kappa * x / p.H0).powf(1.0 - p.r) - 1.0)
    };
    let mut e =
        0.5 * (p.m3 * y[4] * y[4] + p.J * y[5] * y[5] + p.m1 * y[6] * y[6] + p.m2 * y[7] * y[7]);
    if p.layout == Layout::S1 {
        e += 0.5 * (p.b1 * v[0] * v[0] + p.b2 * v[1] * v[1]);
    }
    e += gas(x[0]) + gas(x[1]);
    e += 0.5 * p.kt1 * (zr[0] - y[2]).powi(2) + 0.5 * p.kt2 * (zr[1] - y[3]).powi(2);
    e += G * (p.m3 * y[0] + p.m1 * y[2] + p.m2 * y[3]);
    e
}

#[test]
fn without_damping_energy_is_conserved_to_fourth_order() {
    for layout in [Layout::S0, Layout::S1] {
        let drift = |dt: f64| {
            let p = Params {
                layout,
                Cp: 0.0,
                c1: 0.0,
                c2: 0.0,
                b1: 400.0,
                b2: 300.0,
                c_stop: 0.0,
                tyre_one_sided: false,
                dt,
                ..external()
            };
            let mut s = Simulation::new(p.clone(), 0.0, &Inputs::default()).unwrap();
            // A road step under the front wheel sets the car oscillating (not reaching a stop).
            let zr = [0.015, 0.0];
            s.set_road_input(zr, [0.0; 2]).unwrap();
            let e0 = energy(&p, s.state(), zr);
            let mut worst: f64 = 0.0;
            for k in 1..=100 {
                s.advance(k as f64 * 0.1, &mut |_| {}).unwrap();
                worst = worst.max((energy(&p, s.state(), zr) - e0).abs());
            }
            let swing = 0.5 * p.kt1 * zr[0] * zr[0];
            assert_eq!(s.rms().time(), 8.0, "RMS window");
            worst / swing
        };
        let (d1, d2) = (drift(0.004), drift(0.002));
        assert!(
            d1 < 5e-3,
            "{layout:?}: energy drift {d1} of the input energy"
        );
        // RK4 loses ~(omega h)^6/144 of a mode's energy per step: halving dt cuts the drift
        // over a fixed time ~32x.
        assert!(d1 / d2 > 20.0, "{layout:?}: drift {d1} -> {d2}");
    }
}

#[test]
fn damping_only_ever_removes_energy() {
    let p = Params {
        layout: Layout::S2,
        ..external()
    };
    let mut s = Simulation::new(p.clone(), 0.0, &Inputs::default()).unwrap();
    let zr = [0.03, 0.0];
    s.set_road_input(zr, [0.0; 2]).unwrap();
    let mut prev = energy(&p, s.state(), zr);
    let swing = 0.5 * p.kt1 * zr[0] * zr[0];
    for k in 1..=50 {
        s.advance(k as f64 * 0.2, &mut |_| {}).unwrap();
        // The S2 branch stores kinetic energy in its inerter (b s^2 / 2, s = x' - u/c).
        let y = s.state();
        let v = [-y[4] + p.a * y[5] + y[6], -y[4] - p.b * y[5] + y[7]];
        let sdot = [v[0] - y[8] / p.c1, v[1] - y[9] / p.c2];
        let e = energy(&p, y, zr) + 0.5 * (p.b1 * sdot[0] * sdot[0] + p.b2 * sdot[1] * sdot[1]);
        assert!(
            e <= prev + 1e-4 * swing,
            "energy rose at t = {}: {prev} -> {e}",
            k as f64 * 0.2
        );
        prev = e;
    }
}

/// The exact stationary covariance of `dx = A x dt + B dW`: the Lyapunov equation
/// `A P + P A^T + B B^T = 0`, solved as its Kronecker form in states scaled by a first
/// solution's standard deviations (metres, newtons and radians differ by 1e7).
fn lyapunov(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let solve = |a: &DMatrix<f64>, q: &DMatrix<f64>| {
        let id = DMatrix::<f64>::identity(n, n);
        let k = id.kronecker(a) + a.kronecker(&id);
        let rhs = -nalgebra::DVector::from_column_slice(q.as_slice());
        let p = k
            .lu()
            .solve(&rhs)
            .expect("A is stable: no eigenvalue pair sums to 0");
        DMatrix::from_column_slice(n, n, p.as_slice())
    };
    let p0 = solve(a, &(b * b.transpose()));
    let sc = nalgebra::DVector::from_fn(n, |i, _| p0[(i, i)].abs().sqrt().max(1e-300));
    let s = DMatrix::from_diagonal(&sc);
    let si = DMatrix::from_diagonal(&sc.map(|v| 1.0 / v));
    let bs = &si * b;
    let ps = solve(&(&si * a * &s), &(&bs * bs.transpose()));
    let p = &s * ps * &s;
    (&p + p.transpose()) * 0.5
}

/// The six indices' exact stationary RMS of the linear strut (`strut_model = linear`, bilateral
/// tyres, no stop reached), written out from docs/MODEL.md: about static,
/// `M q'' = -G^T (K G q + C G q' + u) + E^T Kt (zr - E q)` with `K = diag(k_static)` from the
/// closed form, `C` the linear dampers (`c0`, plus `c` in S1), S1's inerters in `M`, S2's
/// branch `u' = c x'' - (c/b) u`; the road ISO's filtered white noise in time,
/// `zr' = -alpha zr + beta w`, one state for `rear_track = same`, two for `independent`.
fn linear_theory_rms(p: &Params) -> [f64; 6] {
    let (_, k, _) = closed_form(p);
    let same = p.rear_track == hpis::RearTrack::Same;
    let nr = if same { 1 } else { 2 };
    let s2 = p.layout == Layout::S2;
    let nu = if s2 { 2 } else { 0 };
    let n = 8 + nu + nr;
    let (iu, ir) = (8, 8 + nu);
    let g = DMatrix::from_row_slice(2, 4, &[-1.0, p.a, 1.0, 0.0, -1.0, -p.b, 0.0, 1.0]);
    let e = DMatrix::from_row_slice(2, 4, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let diag = |v: [f64; 2]| DMatrix::from_diagonal(&nalgebra::DVector::from_vec(v.to_vec()));
    let c_isd = [p.c1, p.c2];
    let c_strut = if p.layout != Layout::S0 && p.c_replaces_orifice {
        [0.0; 2]
    } else {
        [p.c0; 2]
    };
    let c_par = if p.layout == Layout::S1 {
        [c_strut[0] + c_isd[0], c_strut[1] + c_isd[1]]
    } else {
        c_strut
    };
    let kt = diag([p.kt1, p.kt2]);
    let mut m = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![p.m3, p.J, p.m1, p.m2]));
    if p.layout == Layout::S1 {
        m += g.transpose() * diag([p.b1, p.b2]) * &g;
    }
    let minv = m.try_inverse().unwrap();
    // zr = R r: both wheels on one road state, or one each.
    let rsel = if same {
        DMatrix::from_element(2, 1, 1.0)
    } else {
        DMatrix::identity(2, 2)
    };
    let gd = match p.road_class {
        hpis::RoadClass::A => 16e-6,
        hpis::RoadClass::B => 64e-6,
        hpis::RoadClass::C => 256e-6,
        _ => panic!("the test uses classes A-C"),
    };
    let (n0, u) = (0.1, p.speed);
    let alpha = 2.0 * std::f64::consts::PI * p.n00 * u;
    let beta = 2f64.sqrt() * std::f64::consts::PI * n0 * (gd * u).sqrt();
    // Generalised force Q = Qx x (linear in the state).
    let mut qx = DMatrix::<f64>::zeros(4, n);
    qx.view_mut((0, 0), (4, 4))
        .copy_from(&(-(g.transpose() * diag(k) * &g) - e.transpose() * &kt * &e));
    qx.view_mut((0, 4), (4, 4))
        .copy_from(&(-(g.transpose() * diag(c_par) * &g)));
    if s2 {
        qx.view_mut((0, iu), (4, 2)).copy_from(&(-g.transpose()));
    }
    qx.view_mut((0, ir), (4, nr))
        .copy_from(&(e.transpose() * &kt * &rsel));
    let qdd = &minv * qx;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, nr);
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
    }
    a.view_mut((4, 0), (4, n)).copy_from(&qdd);
    if s2 {
        let xdd = &g * &qdd;
        for i in 0..2 {
            for j in 0..n {
                a[(iu + i, j)] = c_isd[i] * xdd[(i, j)];
            }
            a[(iu + i, iu + i)] -= c_isd[i] / [p.b1, p.b2][i];
        }
    }
    for r in 0..nr {
        a[(ir + r, ir + r)] = -alpha;
        b[(ir + r, r)] = beta;
    }
    let pcov = lyapunov(&a, &b);
    // Indices as rows of C: accelerations, working spaces, kt*(zu - zr).
    let mut c = DMatrix::<f64>::zeros(6, n);
    c.view_mut((0, 0), (2, n)).copy_from(&qdd.rows(0, 2));
    c.view_mut((2, 0), (2, 4)).copy_from(&g);
    c.view_mut((4, 0), (2, 4)).copy_from(&(&kt * &e));
    c.view_mut((4, ir), (2, nr)).copy_from(&(-(&kt * &rsel)));
    let var = &c * pcov * c.transpose();
    std::array::from_fn(|j| var[(j, j)].sqrt())
}

#[test]
fn the_linear_strut_has_the_exact_stationary_rms_of_linear_theory() {
    // Bilateral tyres and no stop reached: the whole car is linear. Long runs over many road
    // seeds estimate the stationary RMS; their spread gives the standard error.
    let cases = [
        (Layout::S0, hpis::RearTrack::Same, 6000.0, false),
        (Layout::S1, hpis::RearTrack::Independent, 3000.0, false),
        (Layout::S2, hpis::RearTrack::Same, 2000.0, true),
    ];
    for (layout, rear_track, c0, replaces) in cases {
        let p = Params {
            layout,
            strut_model: hpis::StrutModel::Linear,
            c0,
            c_replaces_orifice: replaces,
            tyre_one_sided: false,
            rear_track,
            road_class: hpis::RoadClass::B,
            road_ds: 0.005,
            speed: 10.0,
            t_settle: 20.0,
            ..Params::default()
        };
        let theory = linear_theory_rms(&p);
        let seeds = 1..=32u32;
        let runs: Vec<[f64; 6]> = seeds
            .clone()
            .map(|seed| {
                let mut s = Simulation::new(
                    Params {
                        seed: seed as i32,
                        ..p.clone()
                    },
                    0.0,
                    &Inputs::default(),
                )
                .unwrap();
                s.advance(1020.0, &mut |_| {}).unwrap();
                assert_eq!(
                    s.outputs().unwrap().stop_engagements,
                    0,
                    "{layout:?}: a stop"
                );
                s.rms().rms()
            })
            .collect();
        let ns = runs.len() as f64;
        for j in 0..6 {
            let ms: Vec<f64> = runs.iter().map(|r| r[j] * r[j]).collect();
            let mean_ms = ms.iter().sum::<f64>() / ns;
            let rms: Vec<f64> = runs.iter().map(|r| r[j]).collect();
            let mean = rms.iter().sum::<f64>() / ns;
            let sd = (rms.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (ns - 1.0)).sqrt();
            let se = sd / ns.sqrt() / mean;
            let rel = mean_ms.sqrt() / theory[j] - 1.0;
            eprintln!(
                "{layout:?} {j}: {:+.3} % (se {:.3} %)",
                100.0 * rel,
                100.0 * se
            );
            // 4 standard errors, plus 0.3 % for the sampled piecewise-linear road and dt.
            assert!(
                rel.abs() < 4.0 * se + 0.003,
                "{layout:?} index {j}: {} vs theory {} ({:+.3} %, se {:.3} %)",
                mean_ms.sqrt(),
                theory[j],
                100.0 * rel,
                100.0 * se
            );
            assert!(
                se < 0.01,
                "{layout:?} index {j}: se {se} too loose to mean anything"
            );
        }
    }
}

/// The nonlinear strut (the default) is what it was: the native simulation reproduces the
/// golden result, written by the FMU before the linear strut existed, bit for bit.
#[test]
fn the_nonlinear_strut_reproduces_the_golden_result_bit_for_bit() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu-tests/golden/hpis_ref.csv"),
    )
    .unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let p = Params {
        strut_model: hpis::StrutModel::Nonlinear,
        ..Params::default()
    };
    assert_eq!(p, Params::default(), "nonlinear is the default");
    let mut s = Simulation::new(p, 0.0, &Inputs::default()).unwrap();
    let mut rows = 0;
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        s.advance(v[0], &mut |_| {}).unwrap();
        let o = s.outputs().unwrap();
        let got = [
            ("body_acc", o.body_acc),
            ("pitch_acc", o.pitch_acc),
            ("sws_front", o.sws_front),
            ("sws_rear", o.sws_rear),
            ("dtl_front", o.dtl_front),
            ("dtl_rear", o.dtl_rear),
            ("rms_body_acc", o.rms_body_acc),
            ("rms_pitch_acc", o.rms_pitch_acc),
            ("rms_sws_front", o.rms_sws_front),
            ("rms_sws_rear", o.rms_sws_rear),
            ("rms_dtl_front", o.rms_dtl_front),
            ("rms_dtl_rear", o.rms_dtl_rear),
            ("strut_force_front", o.strut_force_front),
            ("strut_force_rear", o.strut_force_rear),
        ];
        for (name, g) in got {
            assert_eq!(g, v[col(name)], "t = {}: {name}", v[0]);
        }
        rows += 1;
    }
    assert_eq!(rows, 201);
}

/// A linear car's percentages do not depend on speed: above the road's cut-off `n00` its input
/// is white in velocity with an intensity proportional to speed, so every index's variance
/// scales alike. With the linear strut the FMU's long runs give the same percentages at 10, 15
/// and 20 m/s within their statistical error, and the exact theory moves by under 1 point.
#[test]
fn the_linear_struts_percentages_do_not_depend_on_speed() {
    let base = Params {
        strut_model: hpis::StrutModel::Linear,
        tyre_one_sided: false,
        rear_track: hpis::RearTrack::Same,
        road_ds: 0.005,
        t_settle: 20.0,
        ..Params::default()
    };
    // S2 at the paper's Table 2 point against S0.
    let s2 = Params {
        layout: Layout::S2,
        b1: 2785.9,
        b2: 2940.0,
        c1: 2930.5,
        c2: 2800.0,
        ..base.clone()
    };
    let s0 = Params {
        layout: Layout::S0,
        ..base
    };
    let mut theory_pct = Vec::new();
    for speed in [10.0, 15.0, 20.0] {
        let at = |p: &Params| Params { speed, ..p.clone() };
        let (t0, t2) = (linear_theory_rms(&at(&s0)), linear_theory_rms(&at(&s2)));
        let theory: [f64; 6] = std::array::from_fn(|j| 100.0 * (1.0 - t2[j] / t0[j]));
        // Paired runs (the same road for S0 and S2): the spread of the per-seed percentage.
        let runs: Vec<[f64; 6]> = (1..=16)
            .map(|seed| {
                let run = |p: &Params| rms_of(Params { seed, ..at(p) }, 520.0);
                let (r0, r2) = (run(&s0), run(&s2));
                std::array::from_fn(|j| 100.0 * (1.0 - r2[j] / r0[j]))
            })
            .collect();
        for j in 0..6 {
            let n = runs.len() as f64;
            let mean = runs.iter().map(|r| r[j]).sum::<f64>() / n;
            let sd = (runs.iter().map(|r| (r[j] - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let se = sd / n.sqrt();
            eprintln!(
                "{speed} m/s index {j}: FMU {mean:+.2} % (se {se:.2}), theory {:+.2} %",
                theory[j]
            );
            assert!(
                (mean - theory[j]).abs() < 4.0 * se + 0.3,
                "{speed} m/s index {j}: {mean} vs {}",
                theory[j]
            );
        }
        theory_pct.push(theory);
    }
    for j in 0..6 {
        let (lo, hi) = theory_pct
            .iter()
            .map(|t| t[j])
            .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        assert!(hi - lo < 1.0, "index {j}: {lo} to {hi} points over speed");
    }
}

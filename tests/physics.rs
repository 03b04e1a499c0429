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

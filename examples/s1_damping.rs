//! Does S1 at the paper's Table 2 point worsen body acceleration when the base strut is damped
//! heavily enough? (STUDY.md, "What would have to be true of the paper's model".) The
//! `paper_joint` vehicle with the linear strut, the ISD damper adding to `c0`, for a range of
//! `c0`: S1/S0 of each index on the study's road (class B, 10 m/s, seed 1, 120 s, t_settle 5 s).
//!
//! `cargo run --release --example s1_damping`

use hpis::{Inputs, Layout, Params, RearTrack, Simulation, StrutModel};

fn rms(p: Params) -> [f64; 6] {
    let mut s = Simulation::new(p, 0.0, &Inputs::default()).expect("valid parameters");
    s.share_road(120.0);
    s.advance(120.0, &mut |_| {}).expect("runs");
    s.rms().rms()
}

fn main() {
    // presets/paper_joint.toml's vehicle.
    let vehicle = Params {
        a: 1.6706,
        b: 1.5044,
        J: 16119.0,
        m1: 300.0,
        m2: 300.0,
        kt1: 1391339.0,
        kt2: 1125503.0,
        rear_track: RearTrack::Same,
        strut_model: StrutModel::Linear,
        t_settle: 5.0,
        seed: 1,
        speed: 10.0,
        ..Params::default()
    };
    println!(
        "c0 [N.s/m] | S0 body acc | S0 SWS front | S1/S0: body acc, pitch acc, SWS front, SWS rear, DTL front, DTL rear"
    );
    for c0 in [2000.0, 5000.0, 10000.0, 20000.0, 40000.0] {
        let s0 = rms(Params {
            layout: Layout::S0,
            c0,
            ..vehicle.clone()
        });
        let s1 = rms(Params {
            layout: Layout::S1,
            c0,
            b1: 203.0,
            b2: 212.4,
            c1: 7687.7,
            c2: 316.1,
            ..vehicle.clone()
        });
        let ratio: Vec<String> = (0..6).map(|k| format!("{:.3}", s1[k] / s0[k])).collect();
        println!("{c0} | {:.4} | {:.5} | {}", s0[0], s0[2], ratio.join(", "));
    }
}

//! Step-refinement study: the six RMS values of a run at several internal steps.
//! `cargo run --release --example refine -- [T=60] [layout S0|S1|S2] [dt_ms,...]`

use hpis::{Inputs, Layout, Params, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let t_end: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let layout = match args.get(2).map(String::as_str) {
        Some("S0") => Layout::S0,
        Some("S1") => Layout::S1,
        _ => Layout::S2,
    };
    let dts: Vec<f64> = args
        .get(3)
        .map(|s| {
            s.split(',')
                .filter_map(|x| x.parse::<f64>().ok())
                .map(|x| x * 1e-3)
                .collect()
        })
        .unwrap_or(vec![0.25e-3, 0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3]);
    let mut reference: Option<[f64; 6]> = None;
    for dt in dts {
        let p = Params {
            layout,
            dt,
            ..Params::default()
        };
        let mut sim = Simulation::new(p, 0.0, &Inputs::default()).expect("valid parameters");
        let t0 = std::time::Instant::now();
        sim.advance(t_end, &mut |_| {}).expect("simulation runs");
        let cpu = t0.elapsed().as_secs_f64();
        let rms = sim.rms().rms();
        let r = *reference.get_or_insert(rms);
        let err = rms
            .iter()
            .zip(&r)
            .map(|(a, b)| (a / b - 1.0).abs())
            .fold(0.0, f64::max);
        println!(
            "dt {:7.3} ms  {:10.0} sim-s/s  maxrel {:9.2e}  rms {:?}",
            dt * 1e3,
            t_end / cpu,
            err,
            rms
        );
    }
}

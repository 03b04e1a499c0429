//! One internal step per layout through the native API: `Simulation::advance` by `dt`
//! (default 5 ms, class-B road at 10 m/s), in steady state (past `t_settle`, RMS accumulating).
//!
//! `cargo bench --bench step`

use criterion::{Criterion, criterion_group, criterion_main};
use hpis::{Inputs, Layout, Params, Simulation};
use std::hint::black_box;

fn one_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("internal step (Simulation::advance by dt)");
    for layout in [Layout::S0, Layout::S1, Layout::S2] {
        for (road, road_ds) in [("default road", 0.025), ("kernel road", 0.0025)] {
            let p = Params {
                layout,
                road_ds,
                ..Params::default()
            };
            let dt = p.dt;
            let mut sim = Simulation::new(p, 0.0, &Inputs::default()).expect("valid parameters");
            // Warm up past t_settle; afterwards every call is exactly one grid step.
            let mut k: u64 = (3.0 / dt).round() as u64;
            sim.advance(k as f64 * dt, &mut |_| {}).expect("runs");
            group.bench_function(
                format!("{} {road}, dt = {} ms", layout.name(), dt * 1e3),
                |b| {
                    b.iter(|| {
                        k += 1;
                        sim.advance(black_box(k as f64 * dt), &mut |_| {})
                            .expect("runs");
                    })
                },
            );
            black_box(sim.rms().rms());
        }
    }
    group.finish();
}

criterion_group!(benches, one_step);
criterion_main!(benches);

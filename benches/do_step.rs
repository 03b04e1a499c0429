//! fmi2DoStep at 10 ms communication steps through the exported functions, in-process (as an
//! importer calls them: the test master, `crates/fmi2-test-master`), per layout, default
//! parameters, logging off, in steady state.
//!
//! `cargo bench --bench do_step`

#[path = "../tests/common/mod.rs"]
mod common;

use common::{HPIS, Status, rms};
use criterion::{Criterion, criterion_group, criterion_main};
use hpis::fmi::vr;
use std::hint::black_box;

fn do_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("fmi2DoStep, 10 ms");
    let h = 0.01;
    for (name, layout) in [("S0", 1), ("S1", 2), ("S2", 3)] {
        for (road, road_ds) in [("default road", 0.025), ("kernel road", 0.0025)] {
            let fmu = HPIS.instance("bench");
            assert_eq!(fmu.set_integer(&[vr::LAYOUT], &[layout]), Status::Ok);
            assert_eq!(fmu.set_real(&[vr::ROAD_DS], &[road_ds]), Status::Ok);
            fmu.init();
            let mut k: u64 = 300;
            assert_eq!(fmu.run(0.0, k as f64 * h, h), Status::Ok);
            group.bench_function(format!("{name} {road}"), |b| {
                b.iter(|| {
                    let t = k as f64 * h;
                    k += 1;
                    let s = fmu.step(black_box(t), k as f64 * h - t);
                    debug_assert_eq!(s, Status::Ok);
                    black_box(s)
                })
            });
            assert!(rms(&fmu).iter().all(|r| r.is_finite()));
        }
    }
    group.finish();
}

criterion_group!(benches, do_step);
criterion_main!(benches);

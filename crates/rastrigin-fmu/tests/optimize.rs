//! `hpis-anneal`'s optimiser, with the command line's defaults, finds the global minimum of the
//! Rastrigin FMU (this crate's cdylib, packed here with its modelDescription.xml) for several
//! search seeds. A multimodal problem with a known answer: a change to the optimiser that stops
//! it escaping local minima fails here.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use hpis_anneal::anneal::AnnealConfig;
use hpis_anneal::commands::{Hooks, OptimizeRequest, optimize};
use hpis_anneal::objective::ObjectiveRequest;
use rastrigin_fmu::{BOX, MINIMUM, SCALE, rastrigin};

/// The budget at which every seed below succeeds (measured, PEERS.md: at 10 000 half of ten
/// seeds end in a neighbouring basin, at 30 000 all ten find the minimum).
const BUDGET: usize = 30_000;
/// Success: f within this of the global minimum's 0 (the next-lowest local minimum is ~0.5).
const TOLERANCE: f64 = 1e-3;

/// `target/<profile>/deps/librastrigin_fmu.so`: for an integration test cargo builds the
/// library with all its crate types, the cdylib beside the test binary.
fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let so = exe.parent().unwrap().join("librastrigin_fmu.so");
    assert!(so.is_file(), "no cdylib at {}", so.display());
    so
}

fn fmu() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rastrigin");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rastrigin.fmu");
    let xml =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("modelDescription.xml")).unwrap();
    let so = std::fs::read(library()).unwrap();
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default().unix_permissions(0o755);
    for (name, bytes) in [
        ("modelDescription.xml", &xml),
        ("binaries/linux64/rastrigin.so", &so),
    ] {
        zip.start_file(name, opts).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

#[test]
fn the_optimiser_finds_the_global_minimum_for_every_seed() {
    let fmu = fmu();
    let params: Vec<String> = ["x1", "x2", "x3", "x4"]
        .iter()
        .zip(BOX)
        .map(|(n, (lo, hi))| format!("{n}={lo}:{hi}"))
        .collect();
    let stop = AtomicBool::new(false);
    for seed in 1..=5 {
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("rastrigin/seed{seed}"));
        let _ = std::fs::remove_dir_all(&out);
        let req = OptimizeRequest {
            fmu: fmu.clone(),
            objective: ObjectiveRequest {
                params: params.clone(),
                objectives: vec!["final:f".into()],
                ..ObjectiveRequest::default()
            },
            starts: Vec::new(),
            anneal: AnnealConfig {
                budget: BUDGET,
                seed,
                ..AnnealConfig::default()
            },
            threads: 1,
            journal: None,
            out,
        };
        let hooks = Hooks {
            stop: &stop,
            progress: None,
            on_failure: None,
        };
        let o = optimize(&req, hooks).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let best = o.result.best.as_ref().unwrap();
        let x: [f64; 4] = best.x.clone().try_into().unwrap();
        eprintln!(
            "seed {seed}: f = {:.3e} after {} evaluations at {x:?}",
            best.f, o.result.counts.evaluations
        );
        // The FMU's f is the model's function, and the optimiser reached its global minimum's basin.
        assert_eq!(best.f, rastrigin(&x), "seed {seed}");
        assert!(best.f < TOLERANCE, "seed {seed}: f = {} at {x:?}", best.f);
        for i in 0..4 {
            assert!(
                (x[i] - MINIMUM[i]).abs() < 0.01 * SCALE[i],
                "seed {seed}: x{} = {}",
                i + 1,
                x[i]
            );
        }
    }
}

//! `cargo xtask golden`: writes the golden result `fmu-tests/golden/hpis_ref.csv`, the FMU's
//! default experiment with every output sampled every 0.1 s, as the FMI reference FMUs ship
//! their `*_ref.csv` (see `fmu-tests/golden/README.md`). A physics change then shows as a diff
//! of that file; `fmu-tests/test_golden.py` checks the built .fmu against it.

use fmi2_import::{Causality, Fmu, SimSpec, VariableType};
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

/// The golden file, relative to the repository root.
pub const CSV: &str = "fmu-tests/golden/hpis_ref.csv";

/// Sampling interval of the golden file [s]: a whole number of the experiment's steps.
const SAMPLE: f64 = 0.1;

/// Builds the .fmu, runs its default experiment and writes [`CSV`].
pub fn run() -> Result<(), String> {
    let fmu_path = crate::fmu::build()?;
    let fmu = Fmu::open(&fmu_path).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
    let csv = reference(&fmu)?;
    let out = crate::root().join(CSV);
    write(&out, &csv)?;
    println!("{}", out.display());
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The golden CSV of `fmu`: a `time` column, then every output in model-description order,
/// at every communication point of the default experiment that falls on a multiple of
/// [`SAMPLE`]. Reals in shortest round-trip form (`{:e}`: parsing gives back the same bits),
/// integers as integers.
pub fn reference(fmu: &Arc<Fmu>) -> Result<String, String> {
    let md = fmu.model_description();
    let outputs: Vec<_> = md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    let h = md
        .default_experiment
        .step_size
        .ok_or("the model description has no DefaultExperiment stepSize")?;
    let every = (SAMPLE / h).round();
    if !(every >= 1.0 && (every * h - SAMPLE).abs() <= 1e-12 * SAMPLE) {
        return Err(format!(
            "the experiment's step {h} s does not divide the {SAMPLE} s sampling"
        ));
    }
    // Start, stop and step from the DefaultExperiment (the importer's fallback).
    let spec = SimSpec::new()
        .name("golden")
        .outputs(outputs.iter().map(|v| v.name.clone()))
        .record(true);
    let result = fmi2_import::simulate(fmu, &spec).map_err(|e| e.to_string())?;
    let series = result.series.ok_or("the run recorded no series")?;

    let mut csv = String::from("time");
    for v in &outputs {
        csv.push(',');
        csv.push_str(&v.name);
    }
    csv.push('\n');
    for (row, t) in series.time.iter().enumerate().step_by(every as usize) {
        write!(csv, "{t}").map_err(|e| e.to_string())?;
        for (v, column) in outputs.iter().zip(&series.columns) {
            let x = column[row];
            match v.var_type {
                VariableType::Real => write!(csv, ",{x:e}"),
                // Integers, enumerations and booleans are recorded exactly as whole f64s.
                _ => write!(csv, ",{x}"),
            }
            .map_err(|e| e.to_string())?;
        }
        csv.push('\n');
    }
    Ok(csv)
}

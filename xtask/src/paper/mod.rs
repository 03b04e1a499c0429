//! The paper's experiment as project tasks (STUDY.md):
//!
//! - `cargo xtask study`: builds the `.fmu` if stale, then for every preset
//!   (`presets/*.toml`; `default` = the FMU's own start values) optimises
//!   S1 and S2 at 10, 15 and 20 m/s against S0 through
//!   `hpis_anneal::commands::optimize`, and writes Tables 2-4 (text, CSV,
//!   JSON), PNG plots and `summary.md` under `results/<preset>/`.
//! - `cargo xtask calibrate`: the `paper` preset (vehicle unknowns fitted
//!   so that S0 at 10 m/s matches Table 3's S0 row).
//! - `cargo xtask study-evidence`: the run-length evidence.
//!
//! Layout: `args` (command lines), `cases` (requests, one case's result),
//! `tables`, `plots`, `history` (time histories), `summary` (with its
//! Markdown in `templates/`), `preset`, `calibrate`, `evidence`,
//! `published` (the paper's numbers), `sim` (plain FMU runs).

mod args;
mod calibrate;
mod cases;
mod evidence;
mod history;
mod joint;
mod plots;
mod preset;
mod progress;
pub(crate) mod published;
mod sim;
mod summary;
mod tables;
mod template;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use fmi2_import::Fmu;

pub use args::{CalibrateArgs, EvidenceArgs, StudyArgs};
use cases::{Case, CaseResult, Settings};
use preset::Preset;
use progress::Bar;
use published::{Layout, SPEEDS};
use tables::{AtPaperX, PresetResults};

static STOP: AtomicBool = AtomicBool::new(false);

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Check a preset's values against the FMU (names, types, ranges).
fn check_preset(fmu: &Fmu, p: &Preset) -> Result<(), String> {
    sim::typed(fmu, &p.sets(), &format!("preset {}", p.name)).map(|_| ())
}

/// A fingerprint of the model binary inside the `.fmu` (FNV-1a, 64 bit).
/// The FMU's GUID comes from its variable table, so it does not change when
/// only the physics does; the journals must not outlive such a change.
pub fn fmu_fingerprint(fmu_path: &Path) -> Result<String, String> {
    use std::io::Read;
    let file = std::fs::File::open(fmu_path).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut names = Vec::new();
    for name in zip.file_names() {
        let name = name.map_err(|e| format!("{}: {e}", fmu_path.display()))?;
        if name.starts_with("binaries/") || name == "modelDescription.xml" {
            names.push(name.into_owned());
        }
    }
    names.sort();
    let mut buf = Vec::new();
    for name in names {
        buf.clear();
        zip.by_name(&name)
            .map_err(|e| format!("{}: {name}: {e}", fmu_path.display()))?
            .read_to_end(&mut buf)
            .map_err(|e| format!("{}: {name}: {e}", fmu_path.display()))?;
        for b in name.as_bytes().iter().chain(&buf) {
            hash ^= u64::from(*b);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    }
    Ok(format!("{hash:016x}"))
}

/// Move `journal` (`DIR/journal.jsonl`) to the first free
/// `DIR/journal.stale-N.jsonl`, and say where.
pub fn move_aside(journal: &Path) -> Result<std::path::PathBuf, String> {
    let dir = journal.parent().unwrap_or(Path::new("."));
    let aside = (1..)
        .map(|n| dir.join(format!("journal.stale-{n}.jsonl")))
        .find(|p| !p.exists())
        .expect("some N is free");
    std::fs::rename(journal, &aside).map_err(|e| format!("{}: {e}", journal.display()))?;
    Ok(aside)
}

/// Move every case journal under `folder` aside if the FMU binary changed
/// since they were written (the stamp file `fmu-fingerprint.txt`).
fn retire_stale_journals(folder: &Path, fingerprint: &str, bar: &Bar) -> Result<(), String> {
    let stamp = folder.join("fmu-fingerprint.txt");
    let old = std::fs::read_to_string(&stamp).ok();
    if old.as_deref().map(str::trim) == Some(fingerprint) {
        return Ok(());
    }
    if old.is_some() {
        let mut moved = 0;
        for case in Case::all() {
            let j = folder.join(case.id()).join("journal.jsonl");
            if j.exists() {
                move_aside(&j)?;
                moved += 1;
            }
        }
        if moved > 0 {
            bar.println(&format!(
                "warning: {}: the FMU binary changed since its journals were written; moved {moved} \
                 journal(s) aside and evaluating afresh",
                folder.display()
            ));
        }
    }
    write(&stamp, &format!("{fingerprint}\n"))
}

/// A Real parameter's value: the preset's, else the FMU's start value.
fn real_param(fmu: &Fmu, p: &Preset, name: &str) -> Option<f64> {
    match p.values.iter().find(|(n, _)| n == name) {
        Some((_, v)) => v.parse().ok(),
        None => sim::real_start(fmu, name).ok(),
    }
}

/// The S0 strut's equivalent viscous damping, from the recorded S0 front
/// strut compression (first curve of the time history).
fn strut_damping(fmu: &Fmu, p: &Preset, h: &history::History) -> Option<summary::Damping> {
    let sws = h.curves.first()?.1.get(2)?;
    let dt = h.time.get(1)? - h.time.first()?;
    let v: Vec<f64> = sws.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
    let v_rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let cp = real_param(fmu, p, "Cp")?;
    let (a1, a2, h0, p0, r) = (
        real_param(fmu, p, "A1")?,
        real_param(fmu, p, "A2")?,
        real_param(fmu, p, "H0")?,
        real_param(fmu, p, "P0")?,
        real_param(fmu, p, "r")?,
    );
    let k0 = a1 * p0 * (a1 / a2) * r / h0;
    let m3 = real_param(fmu, p, "m3")?;
    Some(summary::Damping::new(cp, v_rms, k0, m3))
}

/// `cargo xtask study-evidence`.
pub fn evidence(a: &EvidenceArgs) -> Result<(), String> {
    evidence::run(a)
}

/// `cargo xtask calibrate`.
pub fn calibrate(a: &CalibrateArgs) -> Result<(), String> {
    calibrate::run(a)
}

/// `cargo xtask study`.
pub fn run(a: &StudyArgs) -> Result<(), String> {
    let started = Instant::now();
    let wanted = &a.presets;
    let settings = a.settings.settings()?;
    let out = a.out.clone();
    let fresh = a.fresh;

    let fmu_path = args::fmu_path(&a.fmu)?;
    let fmu = Fmu::open(&fmu_path).map_err(|e| e.to_string())?;
    let mut presets = preset::load_all(&crate::root().join("presets"))?;
    if !wanted.is_empty() {
        for w in wanted {
            if !presets.iter().any(|p| &p.name == w) {
                let names: Vec<&str> = presets.iter().map(|p| p.name.as_str()).collect();
                return Err(format!("no preset {w:?} (presets: {})", names.join(", ")));
            }
        }
        presets.retain(|p| wanted.contains(&p.name));
    }
    for p in &presets {
        let mut q = p.clone();
        q.values.retain(|(n, _)| {
            !settings
                .extra_sets
                .iter()
                .any(|e| e.split('=').next() == Some(n.as_str()))
        });
        for e in &settings.extra_sets {
            if let Some((n, v)) = e.split_once('=') {
                q.values.push((n.trim().to_owned(), v.trim().to_owned()));
            }
        }
        check_preset(&fmu, &q)?;
    }
    let tag = settings.tag();
    let root = out.unwrap_or_else(|| {
        let r = crate::root().join("results");
        if tag.is_empty() { r } else { r.join(&tag) }
    });
    std::fs::create_dir_all(&root).map_err(|e| format!("{}: {e}", root.display()))?;
    if let Some(problem) = crate::font::font_problem() {
        eprintln!("warning: {problem}");
    }

    let fingerprint = fmu_fingerprint(&fmu_path)?;
    let cases = Case::all();
    let per_preset = (cases.len() * settings.budget) as u64;
    let bar = Bar::new(per_preset * presets.len() as u64, "evaluations");
    let mut index = Vec::new();
    let mut all_text = String::new();
    for (n, p) in presets.iter().enumerate() {
        let t0 = Instant::now();
        let folder = root.join(&p.name);
        let offset = n as u64 * per_preset;
        std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
        retire_stale_journals(&folder, &fingerprint, &bar)?;
        let r = run_preset(&fmu, &fmu_path, p, &settings, &folder, fresh, &bar, offset)?;
        let wall = t0.elapsed().as_secs_f64();
        let text = format!(
            "=== preset {} ({}) ===\n\n{}",
            p.name,
            p.description,
            r.tables().text()
        );
        all_text.push_str(&text);
        all_text.push('\n');
        index.push((p.name.clone(), wall, format!("{}/summary.md", p.name)));
    }
    bar.finish();
    let total = started.elapsed().as_secs_f64();
    println!("{all_text}");
    write(
        &root.join("summary.md"),
        &summary::index(&index, total, &settings),
    )?;
    println!("results: {}", root.display());
    println!("wall time: {total:.1} s (FMU check and build included)");
    Ok(())
}

/// Optimise every case of one preset and write its folder.
#[allow(clippy::too_many_arguments)]
fn run_preset(
    fmu: &Arc<Fmu>,
    fmu_path: &Path,
    p: &Preset,
    s: &Settings,
    folder: &Path,
    fresh: bool,
    bar: &Bar,
    offset: u64,
) -> Result<PresetResults, String> {
    let started = Instant::now();
    std::fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut results: Vec<CaseResult> = Vec::new();
    let (mut computed, mut from_journal) = (0usize, 0usize);
    for (k, case) in Case::all().iter().enumerate() {
        let dir = folder.join(case.id());
        if fresh && dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        let base = offset + (k * s.budget) as u64;
        let label = format!("{} {} {} m/s", p.name, case.layout.name(), case.speed);
        bar.set(base, &label);
        let progress = |pr: &hpis_anneal::anneal::Progress| {
            bar.set(
                base + pr.evaluations.min(s.budget) as u64,
                &format!("{label} ({}) best f = {:.4}", pr.phase.name(), pr.best_f),
            );
        };
        let warn = |m: &str| bar.println(&format!("warning: {m}"));
        let c = cases::run_case(case, fmu_path, p, s, &dir, &STOP, &progress, &warn)?;
        computed += c.computed;
        from_journal += c.from_journal;
        bar.println(&format!(
            "{label}: f = {:.4}{} at b1 = {:.1}, b2 = {:.1}, c1 = {:.1}, c2 = {:.1}; {} evaluations \
             ({} simulated, {} from the journal) in {:.1} s",
            c.f,
            if c.penalised { " (penalised)" } else { "" },
            c.x[0],
            c.x[1],
            c.x[2],
            c.x[3],
            c.evaluations,
            c.computed,
            c.from_journal,
            c.wall_seconds
        ));
        results.push(c);
    }
    bar.set_message(&format!("{}: the paper's X, time histories, plots", p.name));

    // Our model at the paper's Table 2 points (same road, same S0).
    let mut jobs = Vec::new();
    for layout in [Layout::S1, Layout::S2] {
        for &speed in &SPEEDS {
            jobs.push((layout, speed, published::paper_x(layout).expect("S1/S2")));
        }
    }
    let work =
        |runner: &mut sim::Runner, j: &(Layout, f64, [f64; 4])| -> Result<AtPaperX, String> {
            let sets = s.run_sets(p, j.1, j.0.name(), Some(&j.2));
            let values = sim::typed(fmu, &sets, "paper X")?;
            let (rms, _) = runner.rms(&sim::spec(values, s.stop, s.comm_step, Vec::new()), &[])?;
            Ok(AtPaperX {
                layout: j.0.name().into(),
                speed: j.1,
                x: j.2,
                rms: rms.try_into().expect("six"),
            })
        };
    let at_paper_x = sim::parallel(fmu, s.threads, &jobs, &work)?
        .into_iter()
        .collect::<Result<Vec<_>, String>>()?;

    let mut r = PresetResults {
        preset: p.name.clone(),
        preset_description: p.description.clone(),
        preset_values: p.values.clone(),
        settings: s.clone(),
        cases: results,
        at_paper_x,
        wall_seconds: 0.0,
    };

    // Time histories at 10 m/s.
    let speed = SPEEDS[0];
    let x1 = r.case(Layout::S1, speed).map(|c| c.x);
    let x2 = r.case(Layout::S2, speed).map(|c| c.x);
    let layouts = vec![
        ("S0".to_string(), "S0", None),
        ("S1 (optimised)".to_string(), "S1", x1),
        ("S2 (optimised)".to_string(), "S2", x2),
    ];
    let h = history::record(fmu, p, s, speed, &layouts)?;
    write(&folder.join("timehistory_10.csv"), &h.csv())?;

    // Plots.
    let mut plot_errors = Vec::new();
    for c in &r.cases {
        let path = folder.join(format!("convergence_{}_{}.png", c.layout, c.speed));
        let title = format!("{}: {} at {} m/s, best f", p.name, c.layout, c.speed);
        if let Err(e) = plots::convergence(&path, &title, c) {
            plot_errors.push(e);
        }
    }
    for (k, &speed) in SPEEDS.iter().enumerate() {
        let path = folder.join(format!("figure13_{speed}.png"));
        if let Err(e) = plots::figure13(&path, &r, speed, k) {
            plot_errors.push(e);
        }
    }
    if let Err(e) = plots::time_history(&folder.join("timehistory_10.png"), &h, &p.name) {
        plot_errors.push(e);
    }
    for e in &plot_errors {
        bar.println(&format!("warning: plot: {e}"));
    }

    r.wall_seconds = started.elapsed().as_secs_f64();
    let t = r.tables();
    write(&folder.join("table2.csv"), &t.table2_csv())?;
    write(&folder.join("table3.csv"), &t.table3_csv())?;
    write(&folder.join("table4.csv"), &t.table4_csv())?;
    let json =
        serde_json::to_string_pretty(&tables::study_json(&r, &t)).map_err(|e| e.to_string())?;
    write(&folder.join("study.json"), &(json + "\n"))?;
    let results_root = crate::root().join("results");
    let ev =
        evidence::load(&results_root, &p.name).or_else(|| evidence::load(&results_root, "default"));
    let damping = strut_damping(fmu, p, &h);
    let md = summary::markdown(
        &r,
        &t,
        &summary::Context {
            evidence: ev.as_deref(),
            damping,
            computed,
            from_journal,
        },
    );
    write(&folder.join("summary.md"), &md)?;
    Ok(r)
}

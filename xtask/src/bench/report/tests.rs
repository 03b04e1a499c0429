use super::super::kernel::Kernel;
use super::super::results::{Results, runs_of};
use super::super::targets::targets;
use super::{Profiling, Report, fill, render, unfilled};
use serde_json::json;

/// A kernel's output: variants 0 and 5 at 0.25 and 5 ms.
const KERNEL_TXT: &str = "\
# HPIS S2 RK4 kernel: T=60 s, road gen 0.0050 s CPU for 240000 samples (20.8 ns/sample)
## variant 0: gas pow, damp pow (baseline)   (cpu_s = best of 3)
   h_ms     steps      cpu_s    simS/cpuS  ns/step | r0 r1 r2 r3 r4 r5 |    maxrel
  0.250   240000    0.08000        750.0    333.3 | 1.0 2.0 3.0 4.0 5.0 6.0 |  0.00e+00 idx0
  5.000    12000    0.00400      15000.0    333.3 | 1.001 2.0 3.0 4.0 5.0 6.0 |  1.00e-03 idx0
## variant 5: gas table+poly, damp sqrt   (cpu_s = best of 3)
   h_ms     steps      cpu_s    simS/cpuS  ns/step | r0 r1 r2 r3 r4 r5 |    maxrel
  0.250   240000    0.04000       1500.0    166.7 | 1.0 2.0 3.0 4.0 5.0 6.0 |  0.00e+00 idx0
  5.000    12000    0.00200      30000.0    166.7 | 1.001 2.0 3.0 4.0 5.0 6.0 |  1.00e-03 idx0
## summary
RMS v0 h_ms=0.250 1.0 2.0 3.0 4.0 5.0 6.0
";

/// Runs of `hpis-bench`: S2 on both roads, native at 0.25 and 5 ms, the .fmu at 5 ms taking
/// `fmu_cpu` CPU seconds (the native run takes 0.010).
fn results(kernel: Option<Kernel>, fmu_cpu: f64) -> Results {
    let mut runs = Vec::new();
    for road in ["default", "kernel"] {
        for (section, dt, cpu) in [("sweep", 0.25e-3, 0.2), ("headline", 0.005, 0.010)] {
            runs.push(
                json!({"section": section, "kind": "native", "layout": "S2", "road": road,
                "dt": dt, "t_end": 60.0, "cpu": cpu, "rms": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}),
            );
        }
        runs.push(
            json!({"section": "headline", "kind": "fmu", "layout": "S2", "road": road,
            "dt": 0.005, "comm": 0.01, "t_end": 60.0, "cpu": fmu_cpu,
            "rms": [1.001, 2.0, 3.0, 4.0, 5.0, 6.0]}),
        );
    }
    for mode in ["shared", "own"] {
        runs.push(
            json!({"section": "road_mode", "kind": "fmu", "layout": "S2", "road": "kernel",
            "road_mode": mode, "dt": 0.005, "comm": 0.01, "t_end": 60.0, "cpu": fmu_cpu,
            "rms": [1.001, 2.0, 3.0, 4.0, 5.0, 6.0]}),
        );
    }
    Results {
        rust: runs_of(&json!({ "runs": runs })),
        python: Vec::new(),
        threads: Vec::new(),
        kernel,
        py_versions: Vec::new(),
        t: 60.0,
        default_dt: 0.005,
        headline_reps: Some(3),
    }
}

fn rendered(res: &Results) -> String {
    let tg = targets(res);
    render(&Report {
        quick: true,
        res,
        tg: &tg,
        machine: &[],
        builds: &[],
        phases: &[],
        hot: &[],
        profiling: Profiling::NotNeeded,
        criterion: None,
        wall: 1.0,
    })
}

#[test]
fn fill_replaces_every_placeholder_and_finds_those_left() {
    assert_eq!(
        fill(
            "{a} and {b_2}, {a}",
            &[("a", "1".into()), ("b_2", "2".into())]
        ),
        "1 and 2, 1"
    );
    assert_eq!(unfilled("x {left} y"), Some("{left}"));
    // Shell parameters and braces that hold no identifier are text.
    assert_eq!(unfilled("\"${HPIS_CK_SRC:-x}\" {} { a }"), None);
}

#[test]
fn every_template_is_filled() {
    for md in [
        rendered(&results(None, 0.0102)),
        rendered(&results(Some(Kernel::parse(KERNEL_TXT, 60.0)), 0.0102)),
    ] {
        assert_eq!(unfilled(&md), None, "{md}");
        assert!(md.starts_with("# Benchmarks\n"));
        for section in [
            "## Machine",
            "## Targets",
            "## 1.",
            "## 7.",
            "## Observations",
        ] {
            assert!(md.contains(section), "{section} missing");
        }
    }
}

#[test]
fn without_a_kernel_its_rows_are_left_out_and_said_so() {
    let md = rendered(&results(None, 0.0102));
    assert!(md.contains("was not measured"));
    assert!(!md.contains("| (3)/(1)"));
    assert!(!md.contains("C kernel v"));
    assert!(!md.contains("hpis_ck {"));
    assert!(!md.contains("Kernel alone"));
    let with = rendered(&results(Some(Kernel::parse(KERNEL_TXT, 60.0)), 0.0102));
    assert!(!with.contains("was not measured"));
    assert!(with.contains("| (3)/(1) ≥ 0.5"));
    assert!(with.contains("(1) C kernel v5 (gas table+poly, damp sqrt), h = 5 ms"));
    assert!(with.contains("Kernel alone"));
}

#[test]
fn verdicts_follow_the_numbers() {
    // The .fmu at 0.0102 s against the native 0.010 s: 0.98 of its rate, met.
    let met = rendered(&results(None, 0.0102));
    let row = |md: &str| {
        md.lines()
            .find(|l| l.starts_with("| (3)/(2)") && l.contains("S2, default road"))
            .map(String::from)
            .unwrap_or_default()
    };
    assert!(row(&met).ends_with("| 0.980 | **met** |"), "{}", row(&met));
    // At 0.0110 s: 0.909, missed.
    let missed = rendered(&results(None, 0.0110));
    assert!(
        row(&missed).ends_with("| 0.909 | **missed** |"),
        "{}",
        row(&missed)
    );
    // The communication step was not varied: no claim about it.
    assert!(!met.contains("The communication step"));
}

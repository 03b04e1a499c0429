//! `hpis-anneal` refuses bad requests with exit code 2 and a message that
//! says what is wrong (and what would be right), before simulating.

// The oscillator fixture, built as the importer's own tests build it.
#[path = "../../fmi2-import/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::*;

fn out_dir(name: &str) -> PathBuf {
    let d = work_dir().join("cli-errors").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn optimize(out: &Path, extra: &[&str]) -> Output {
    let fmu = oscillator_fmu();
    let mut args: Vec<&str> = vec!["optimize", "--fmu", fmu.to_str().unwrap()];
    args.extend([
        "--budget",
        "12",
        "--stop",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    args.extend(extra);
    Command::new(env!("CARGO_BIN_EXE_hpis-anneal"))
        .args(&args)
        .output()
        .unwrap()
}

/// Exit code 2, the message on stderr, nothing written.
fn refused(name: &str, extra: &[&str], needles: &[&str]) -> String {
    let out = out_dir(name);
    let o = optimize(&out, extra);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "{name}: expected {n:?} in:\n{stderr}");
    }
    assert!(!out.join("result.json").exists());
    stderr
}

#[test]
fn unknown_parameter_with_a_suggestion() {
    refused(
        "unknown-param",
        &["--param", "cc=0:1", "--objective", "final:rms_x"],
        &[r#"no variable named "cc" in the FMU; did you mean "c""#],
    );
}

#[test]
fn parameter_that_is_not_a_real() {
    refused(
        "enum-param",
        &["--param", "forcing=1:3", "--objective", "final:rms_x"],
        &[
            r#"cannot tune "forcing": it is an Enumeration, and only Real variables can be tuned"#,
            "--set",
        ],
    );
}

#[test]
fn parameter_that_cannot_be_set() {
    refused(
        "output-param",
        &["--param", "x=0:1", "--objective", "final:rms_x"],
        &[
            r#"cannot tune "x": it is an output (computed by the FMU)"#,
            "only parameters and inputs can be tuned",
        ],
    );
}

#[test]
fn inverted_bounds() {
    refused(
        "inverted",
        &["--param", "c=2:1", "--objective", "final:rms_x"],
        &["the lower bound 2 is above the upper bound 1"],
    );
}

#[test]
fn bounds_outside_the_declared_range() {
    refused(
        "below-min",
        &["--param", "c=-1:1", "--objective", "final:rms_x"],
        &[r#"the lower bound -1 is below "c"'s declared min 0"#],
    );
}

#[test]
fn objective_naming_a_non_output() {
    refused(
        "non-output",
        &["--param", "c=0:1", "--objective", "final:k"],
        &[
            r#""k" is not an output (its causality is parameter)"#,
            "the FMU's outputs are: x, v, a, rms_x, n_steps",
        ],
    );
}

#[test]
fn objective_naming_an_unknown_output() {
    refused(
        "unknown-output",
        &["--param", "c=0:1", "--objective", "rms:rms"],
        &[r#"no variable named "rms""#, r#"did you mean "rms_x""#],
    );
}

#[test]
fn malformed_objective_term() {
    refused(
        "bad-term",
        &["--param", "c=0:1", "--objective", "rms_x"],
        &["has no kind", "final:NAME, rms:NAME, target:NAME=VALUE"],
    );
}

#[test]
fn bad_fixed_values() {
    refused(
        "bad-enum",
        &[
            "--param",
            "c=0:1",
            "--objective",
            "final:rms_x",
            "--set",
            "forcing=square",
        ],
        &[r#"has no item "square"; its items are: off (1), sine (2), cosine (3)"#],
    );
    refused(
        "set-output",
        &[
            "--param",
            "c=0:1",
            "--objective",
            "final:rms_x",
            "--set",
            "n_steps=3",
        ],
        &[r#""n_steps" cannot be set: it is an output"#],
    );
    refused(
        "tuned-and-fixed",
        &[
            "--param",
            "c=0:1",
            "--objective",
            "final:rms_x",
            "--set",
            "c=0.5",
        ],
        &[r#""c" is both tuned (--param) and fixed (--set)"#],
    );
    refused(
        "bad-real",
        &[
            "--param",
            "c=0:1",
            "--objective",
            "final:rms_x",
            "--set",
            "k=stiff",
        ],
        &[r#""k" is a Real; cannot read "stiff" as one"#],
    );
}

#[test]
fn penalty_without_baseline() {
    refused(
        "penalty-alone",
        &[
            "--param",
            "c=0:1",
            "--objective",
            "final:rms_x",
            "--penalty",
            "step:200",
        ],
        &["--penalty needs --baseline"],
    );
}

#[test]
fn start_values_outside_the_bounds() {
    refused(
        "start-outside",
        &[
            "--param",
            "c=0:1",
            "--objective",
            "final:rms_x",
            "--start",
            "c=0.5,2",
        ],
        &[r#"start value 2 of "c" is outside its bounds [0, 1]"#],
    );
}

#[test]
fn missing_fmu() {
    let out = out_dir("missing-fmu");
    let o = Command::new(env!("CARGO_BIN_EXE_hpis-anneal"))
        .args([
            "optimize",
            "--fmu",
            "/nonexistent/model.fmu",
            "--param",
            "c=0:1",
        ])
        .args(["--objective", "final:rms_x", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
}

#[test]
fn a_journal_of_another_fmu_or_other_settings_is_refused() {
    let out = out_dir("journal-mismatch");
    let base = ["--param", "c=0.1:1", "--objective", "final:rms_x"];
    let o = optimize(&out, &base);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let journal = out.join("journal.jsonl");

    // Other fixed settings.
    let mut other = base.to_vec();
    other.extend(["--set", "A=2"]);
    let o = optimize(&out, &other);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("was written for a different study"),
        "{stderr}"
    );
    assert!(
        stderr.contains("fixed.A: the journal has nothing, this study has 2.0"),
        "{stderr}"
    );
    // Another simulation length.
    let o = Command::new(env!("CARGO_BIN_EXE_hpis-anneal"))
        .args(["optimize", "--fmu", oscillator_fmu().to_str().unwrap()])
        .args(base)
        .args([
            "--budget",
            "12",
            "--stop",
            "3",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("simulation.stop_time: the journal has 2.0, this study has 3.0"),
        "{stderr}"
    );

    // Another FMU (its GUID), as if the journal came from another build.
    let text = std::fs::read_to_string(&journal).unwrap();
    let guid = "{5f1c7b2e-8a4d-4c3b-9e6f-0a1b2c3d4e5f}";
    assert!(text.contains(guid));
    std::fs::write(
        &journal,
        text.replacen(guid, "{00000000-0000-0000-0000-000000000000}", 1),
    )
    .unwrap();
    let o = optimize(&out, &base);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            r#"fmu.guid: the journal has "{{00000000-0000-0000-0000-000000000000}}", this study has "{guid}""#
        )),
        "{stderr}"
    );
    // The journal was left as it was.
    assert!(
        std::fs::read_to_string(&journal)
            .unwrap()
            .contains("00000000-0000")
    );
}

#[test]
fn simulate_refuses_unknown_names() {
    let o = Command::new(env!("CARGO_BIN_EXE_hpis-anneal"))
        .args(["simulate", "--fmu", oscillator_fmu().to_str().unwrap()])
        .args(["--output", "rmsx"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains(r#"did you mean "rms_x""#), "{stderr}");
}

//! The evaluation journal: exact round trips, a kill-damaged last line,
//! damage elsewhere, and refusal of another study's journal.

use std::io::Write;
use std::path::PathBuf;

use hpis_anneal::anneal::{Evaluation, EvaluationStore, key_of};
use hpis_anneal::journal::{Journal, JournalError};
use serde_json::json;

fn path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("journal");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn identity() -> serde_json::Value {
    json!({ "fmu": { "guid": "{abc}" }, "simulation": { "stop_time": 20.0 } })
}

const AWKWARD: [f64; 9] = [
    1.0 / 3.0,
    0.1 + 0.2,
    1e-300,
    5e-324,
    -0.0,
    f64::MAX,
    f64::MIN_POSITIVE,
    2940.000000000001,
    -123456.789e-17,
];

#[test]
fn values_come_back_bit_for_bit() {
    let p = path("exact.jsonl");
    {
        let mut j = Journal::open(&p, &identity()).unwrap();
        for (i, &x) in AWKWARD.iter().enumerate() {
            let e = Evaluation::with_terms(AWKWARD[(i + 1) % 9], vec![x, -x, x * 0.7]);
            j.record(&[x, x / 7.0], &e).unwrap();
        }
        j.record(
            &[9.0, 9.0],
            &Evaluation::failed("fmi2DoStep returned Error\n  [log] diverged"),
        )
        .unwrap();
    }
    let j = Journal::open(&p, &identity()).unwrap();
    assert_eq!(j.replayed(), 10);
    for (i, &x) in AWKWARD.iter().enumerate() {
        let e = j.lookup(&key_of(&[x, x / 7.0])).unwrap();
        assert_eq!(e.f.to_bits(), AWKWARD[(i + 1) % 9].to_bits());
        let bits: Vec<u64> = e.terms.iter().map(|t| t.to_bits()).collect();
        let want: Vec<u64> = [x, -x, x * 0.7].iter().map(|t| t.to_bits()).collect();
        assert_eq!(bits, want);
    }
    // -0.0 and 0.0 are different points.
    assert!(j.lookup(&key_of(&[0.0, 0.0])).is_none());
    let failed = j.lookup(&key_of(&[9.0, 9.0])).unwrap();
    assert_eq!(failed.f, f64::INFINITY);
    assert!(failed.failure.unwrap().contains("diverged"));
}

#[test]
fn a_last_line_cut_by_a_kill_is_dropped_and_appending_goes_on() {
    let p = path("cut.jsonl");
    {
        let mut j = Journal::open(&p, &identity()).unwrap();
        for i in 0..3 {
            j.record(&[f64::from(i)], &Evaluation::value(f64::from(i) * 2.0))
                .unwrap();
        }
    }
    let mut f = std::fs::OpenOptions::new().append(true).open(&p).unwrap();
    f.write_all(br#"{"x":[7.0],"f":1"#).unwrap();
    drop(f);
    {
        let mut j = Journal::open(&p, &identity()).unwrap();
        assert_eq!(j.replayed(), 3);
        assert!(j.repaired_tail());
        assert!(j.lookup(&key_of(&[7.0])).is_none());
        j.record(&[8.0], &Evaluation::value(16.0)).unwrap();
    }
    let j = Journal::open(&p, &identity()).unwrap();
    assert_eq!(j.replayed(), 4);
    assert!(!j.repaired_tail());
    assert_eq!(j.lookup(&key_of(&[8.0])).unwrap().f, 16.0);
    let text = std::fs::read_to_string(&p).unwrap();
    assert_eq!(text.lines().count(), 5);
    assert!(text.ends_with('\n'));
}

#[test]
fn damage_before_the_last_line_is_an_error_with_its_line_number() {
    let p = path("damaged.jsonl");
    {
        let mut j = Journal::open(&p, &identity()).unwrap();
        j.record(&[1.0], &Evaluation::value(1.0)).unwrap();
        j.record(&[2.0], &Evaluation::value(2.0)).unwrap();
    }
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, text.replacen("[1.0]", "[1.0", 1)).unwrap();
    let e = Journal::open(&p, &identity()).unwrap_err();
    assert!(matches!(e, JournalError::Corrupt { line: 2, .. }), "{e:?}");
    assert!(e.to_string().contains("line 2"), "{e}");
}

#[test]
fn another_studys_journal_is_refused_with_the_differences() {
    let p = path("mismatch.jsonl");
    Journal::open(&p, &identity()).unwrap();
    let other = json!({ "fmu": { "guid": "{xyz}" }, "simulation": { "stop_time": 10.0 } });
    let e = Journal::open(&p, &other).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, JournalError::Mismatch { .. }), "{e:?}");
    assert!(
        msg.contains(r#"fmu.guid: the journal has "{abc}", this study has "{xyz}""#),
        "{msg}"
    );
    assert!(
        msg.contains("simulation.stop_time: the journal has 20.0, this study has 10.0"),
        "{msg}"
    );
    assert!(msg.contains("another --journal"), "{msg}");
}

#[test]
fn a_file_that_is_not_a_journal_is_refused() {
    let p = path("not-a-journal.jsonl");
    std::fs::write(&p, "time,x\n0,1\n").unwrap();
    let e = Journal::open(&p, &identity()).unwrap_err();
    assert!(matches!(e, JournalError::NotAJournal { .. }), "{e:?}");
}

#[test]
fn named_evaluations_are_kept_apart_from_points() {
    let p = path("named.jsonl");
    {
        let mut j = Journal::open(&p, &identity()).unwrap();
        j.record_named("baseline", &Evaluation::with_terms(6.0, vec![0.4, 0.05]))
            .unwrap();
    }
    let j = Journal::open(&p, &identity()).unwrap();
    assert_eq!(j.named("baseline").unwrap().terms, [0.4, 0.05]);
    assert!(j.is_empty());
}

#[test]
fn a_journal_in_use_is_refused_until_it_is_closed() {
    let p = path("locked.jsonl");
    let mut first = Journal::open(&p, &identity()).unwrap();
    first
        .record_point(
            &[1.0],
            &Evaluation {
                f: 2.0,
                terms: vec![],
                failure: None,
            },
        )
        .unwrap();
    let e = Journal::open(&p, &identity()).unwrap_err();
    assert!(matches!(e, JournalError::Locked { .. }), "{e:?}");
    assert!(e.to_string().contains("in use by another process"), "{e}");
    drop(first);
    let again = Journal::open(&p, &identity()).unwrap();
    assert_eq!(again.replayed(), 1);
}

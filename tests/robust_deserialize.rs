//! fmi2DeSerializeFMUstate fed arbitrary byte strings and mutations of real
//! serialized states.
//!
//! The serialized format (the adapter's `state` module, `crates/fmi2-export`): `HPIS-FMU` magic, u32 format version, u16 GUID
//! length + GUID, u64 payload length + payload (postcard), CRC-32 of everything before.
//!
//! - Mutations that leave the checksum and length fields as they are (truncation, bit flips,
//!   byte edits, insertions, deletions, appended bytes, edited length/version/magic fields)
//!   must be refused: fmi2Error with a reason naming the function.
//! - Arbitrary byte strings, raw or wrapped in a valid header and checksum, and real payloads
//!   edited and then re-checksummed ("valid checksum, nonsense payload") must be refused with a
//!   reason, or accepted; an accepted state must then behave: fmi2SetFMUstate takes it, getting
//!   outputs and stepping either succeed with finite values or fail with fmi2Error and a
//!   reason, nothing panics (fmi2Fatal), nothing hangs (a watchdog bounds each check), and its
//!   own serialization is accepted again.
//!
//! Scale: `HPIS_ROBUST_CASES` (default 256 per test), seed `HPIS_ROBUST_SEED` (default fixed,
//! `random` for a fresh one). Totals are printed and written to
//! `$CARGO_TARGET_TMPDIR/robust_deserialize.txt`.

mod common;

use common::{Fmu, HPIS, Status, status};
use fmi2_export::{Causality, FmiType, Model};
use fmi2_test_master::sys::{fmi2FMUstate, fmi2LastSuccessfulTime};
use hpis::fmi::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::ffi::c_char;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Duration;

// ------------------------------------------------------------------ the format, independently

const MAGIC: &[u8; 8] = b"HPIS-FMU";
/// The format version the FMU writes (and the only one it reads).
const FORMAT: u32 = 2;

/// Header length before the payload: magic, version, GUID length, GUID, payload length.
fn header_len(guid_len: usize) -> usize {
    8 + 4 + 2 + guid_len + 8
}

/// The payload of a well-formed state.
fn payload(state: &[u8]) -> &[u8] {
    let g = u16::from_le_bytes([state[12], state[13]]) as usize;
    let h = header_len(g);
    let n = u64::from_le_bytes(state[h - 8..h].try_into().unwrap()) as usize;
    &state[h..h + n]
}

/// A well-formed envelope (this binary's GUID, right lengths, right checksum) around `payload`.
fn wrap(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(GUID.len() as u16).to_le_bytes());
    out.extend_from_slice(GUID.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Re-computes the checksum of `bytes` in place (the last four bytes).
fn rechecksum(bytes: &mut [u8]) {
    let n = bytes.len();
    if n >= 4 {
        let crc = crc32fast::hash(&bytes[..n - 4]);
        bytes[n - 4..].copy_from_slice(&crc.to_le_bytes());
    }
}

// ------------------------------------------------------------------ real states

/// Real serialized states from many situations: each layout, road, FSM state, stop time.
fn pool() -> &'static [(String, Vec<u8>)] {
    static P: OnceLock<Vec<(String, Vec<u8>)>> = OnceLock::new();
    P.get_or_init(|| {
        let mut p = Vec::new();
        let mut take = |name: &str, f: &Fmu| {
            let s = f.get_state();
            p.push((name.to_string(), unsafe { f.serialize(s) }));
        };
        let f = HPIS.instance("instantiated");
        take("instantiated", &f);
        let f = HPIS.instance("init");
        f.setup(0.0, None);
        f.enter();
        take("initialization-mode", &f);
        for layout in 1..=3 {
            let f = HPIS.instance("run");
            f.set_integer(&[vr::LAYOUT], &[layout]);
            f.init();
            take(&format!("layout{layout}-t0"), &f);
            assert_eq!(f.run(0.0, 2.5, 0.01), Status::Ok);
            take(&format!("layout{layout}-t2.5"), &f);
        }
        let f = HPIS.instance("independent");
        f.set_integer(&[vr::REAR_TRACK, vr::SEED], &[3, 77]);
        f.init();
        f.run(0.0, 1.0, 0.05);
        take("independent-track", &f);
        let f = HPIS.instance("external");
        f.set_integer(&[vr::ROAD_SOURCE], &[2]);
        f.init();
        f.set_real(&[vr::ZR_FRONT, vr::ZR_REAR], &[0.01, -0.005]);
        let d = [0.02, 0.0];
        status(unsafe {
            fmi2SetRealInputDerivatives(
                f.c(),
                [vr::ZR_FRONT, vr::ZR_REAR].as_ptr(),
                2,
                [1, 1].as_ptr(),
                d.as_ptr(),
            )
        });
        f.run(0.0, 1.0, 0.1);
        take("external-road-ramp", &f);
        let f = HPIS.instance("stop");
        f.setup(-1.0, Some(4.0));
        f.enter();
        f.exit();
        f.run(-1.0, 0.5, 0.1);
        take("stop-time", &f);
        let f = HPIS.instance("terminated");
        f.init();
        f.run(0.0, 1.0, 0.1);
        status(unsafe { fmi2Terminate(f.c()) });
        take("terminated", &f);
        let f = HPIS.instance("error");
        f.init();
        f.run(0.0, 1.0, 0.1);
        f.step(7.0, 0.1);
        take("error", &f);
        p
    })
}

// ------------------------------------------------------------------ counting

#[derive(Default)]
struct Counts {
    strings: AtomicU64,
    bytes: AtomicU64,
    refused: AtomicU64,
    accepted: AtomicU64,
    stepped_ok: AtomicU64,
    step_refused: AtomicU64,
    outputs_ok: AtomicU64,
    outputs_refused: AtomicU64,
}

fn counts() -> &'static Counts {
    static C: OnceLock<Counts> = OnceLock::new();
    C.get_or_init(Counts::default)
}

// ------------------------------------------------------------------ the checks

/// Raw pointers that cross to the watchdog's worker thread: FMI allows an instance to be used
/// from any thread as long as calls are not concurrent, and the caller waits for the worker.
struct Send_<T>(T);
unsafe impl<T> Send for Send_<T> {}

fn real_outputs() -> Vec<u32> {
    <Hpis as Model>::variables()
        .iter()
        .filter(|v| {
            matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            ) && v.kind.fmi_type() == FmiType::Real
        })
        .map(|v| v.vr)
        .collect()
}

/// The error line of the last failing call must name `function` and give a reason.
fn reason(f: &Fmu, function: &str) -> Result<String, String> {
    let log = f.take_log();
    match log
        .iter()
        .rev()
        .find(|l| l.starts_with("[3] ") && l.contains(function))
    {
        Some(l) if l.len() > function.len() + 30 => Ok(l.clone()),
        _ => Err(format!(
            "{function} failed without a reason naming it: {log:?}"
        )),
    }
}

/// Deserializes `bytes`; `Ok(Some(state))` if accepted, `Ok(None)` if refused with a reason.
fn deserialize(f: &Fmu, bytes: &[u8]) -> Result<Option<fmi2FMUstate>, String> {
    let c = counts();
    c.strings.fetch_add(1, Relaxed);
    c.bytes.fetch_add(bytes.len() as u64, Relaxed);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let st = status(unsafe {
        fmi2DeSerializeFMUstate(f.c(), bytes.as_ptr() as *const c_char, bytes.len(), &mut s)
    });
    match st {
        Status::Ok if !s.is_null() => {
            c.accepted.fetch_add(1, Relaxed);
            Ok(Some(s))
        }
        Status::Error if s.is_null() => {
            c.refused.fetch_add(1, Relaxed);
            reason(f, "fmi2DeSerializeFMUstate")?;
            Ok(None)
        }
        other => Err(format!(
            "fmi2DeSerializeFMUstate returned {other:?} with state {s:?}: {:?}",
            f.take_log()
        )),
    }
}

/// What an accepted state must do: be restorable, give finite outputs or a reason, step or
/// refuse with a reason, and serialize into bytes that are accepted again.
fn behave(f: &Fmu, s: fmi2FMUstate, t: Option<f64>) -> Result<(), String> {
    let c = counts();
    let restore = || -> Result<(), String> {
        match status(unsafe { fmi2SetFMUstate(f.c(), s) }) {
            Status::Ok => Ok(()),
            o => Err(format!(
                "fmi2SetFMUstate of an accepted state returned {o:?}: {:?}",
                f.take_log()
            )),
        }
    };
    let outputs = real_outputs();
    let read = || -> Result<(), String> {
        match f.get_real(&outputs) {
            Ok(y) => {
                c.outputs_ok.fetch_add(1, Relaxed);
                match y.iter().position(|x| !x.is_finite()) {
                    Some(i) => Err(format!("output {} = {} after OK", outputs[i], y[i])),
                    None => Ok(()),
                }
            }
            Err(Status::Error) => {
                c.outputs_refused.fetch_add(1, Relaxed);
                reason(f, "fmi2GetReal").map(drop)
            }
            Err(o) => Err(format!("fmi2GetReal returned {o:?}: {:?}", f.take_log())),
        }
    };
    restore()?;
    read()?;
    restore()?;
    let mut last = f64::NAN;
    status(unsafe { fmi2GetRealStatus(f.c(), fmi2LastSuccessfulTime, &mut last) });
    f.take_log();
    restore()?;
    if let Some(mut t) = t {
        for _ in 0..3 {
            match f.step(t, 0.01) {
                Status::Ok => {
                    c.stepped_ok.fetch_add(1, Relaxed);
                    t += 0.01;
                    read()?;
                }
                Status::Error => {
                    c.step_refused.fetch_add(1, Relaxed);
                    reason(f, "fmi2DoStep")?;
                    break;
                }
                o => return Err(format!("fmi2DoStep returned {o:?}: {:?}", f.take_log())),
            }
        }
    }
    // Its own serialization round-trips.
    restore()?;
    let mut n = 0usize;
    if status(unsafe { fmi2SerializedFMUstateSize(f.c(), s, &mut n) }) != Status::Ok {
        return Err(format!(
            "an accepted state does not serialize: {:?}",
            f.take_log()
        ));
    }
    let again = unsafe { f.serialize(s) };
    let g = HPIS.instance("again");
    match deserialize(&g, &again)? {
        Some(_) => Ok(()),
        None => Err(format!(
            "the serialization of an accepted state is refused: {:?}",
            g.take_log()
        )),
    }
}

/// The instance time recorded in a payload (its second field, after the one-byte FSM state).
fn payload_time(p: &[u8]) -> Option<f64> {
    p.get(1..9)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .filter(|t| t.is_finite())
}

/// Deserializes and, if accepted, checks behaviour; all under a watchdog.
fn check_bytes(bytes: Vec<u8>, must_refuse: bool) -> Result<(), TestCaseError> {
    let time = (bytes.len() > header_len(GUID.len()) + 4)
        .then(|| {
            let h = header_len(GUID.len());
            payload_time(&bytes[h..bytes.len() - 4])
        })
        .flatten();
    let (tx, rx) = std::sync::mpsc::channel();
    let job = Send_(bytes.clone());
    std::thread::spawn(move || {
        let job = job;
        let f = HPIS.instance("fuzz");
        let r = match deserialize(&f, &job.0) {
            Err(e) => Err(e),
            Ok(None) => Ok(false),
            Ok(Some(s)) => behave(&f, s, time).map(|()| true),
        };
        let _ = tx.send(r);
    });
    match rx.recv_timeout(Duration::from_secs(10)) {
        Ok(Ok(accepted)) => {
            prop_assert!(
                !(must_refuse && accepted),
                "a corrupted state was accepted: {}",
                hex(&bytes)
            );
            Ok(())
        }
        Ok(Err(e)) => Err(TestCaseError::fail(format!(
            "{e}\n  bytes: {}",
            hex(&bytes)
        ))),
        Err(_) => Err(TestCaseError::fail(format!(
            "no answer within 10 s (a hang?): bytes {}",
            hex(&bytes)
        ))),
    }
}

fn hex(b: &[u8]) -> String {
    if b.len() > 512 {
        return format!("{} bytes, starting {:02x?}", b.len(), &b[..64]);
    }
    b.iter().map(|x| format!("{x:02x}")).collect()
}

// ------------------------------------------------------------------ strategies

#[derive(Clone, Debug)]
enum Edit {
    Truncate(usize),
    Flip(usize, u8),
    Byte(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Append(Vec<u8>),
    /// An f64 written over eight bytes.
    Real(usize, f64),
}

const SPECIAL: [f64; 12] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e300,
    -1e300,
    1e10,
    -1e10,
    -1.0,
    0.0,
    -0.0,
    5e-324,
    1e6,
];

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 0u8..8).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Byte(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        proptest::collection::vec(any::<u8>(), 1..16).prop_map(Edit::Append),
        (any::<usize>(), proptest::sample::select(SPECIAL.to_vec()))
            .prop_map(|(i, x)| Edit::Real(i, x)),
    ]
}

/// Applies an edit; `true` if the bytes changed.
fn apply(b: &mut Vec<u8>, e: &Edit) -> bool {
    let n = b.len();
    if n == 0 {
        return false;
    }
    let before = b.clone();
    match e {
        Edit::Truncate(k) => b.truncate(k % n),
        Edit::Flip(i, bit) => b[i % n] ^= 1 << bit,
        Edit::Byte(i, x) => b[i % n] = *x,
        Edit::Insert(i, x) => b.insert(i % (n + 1), *x),
        Edit::Delete(i) => {
            b.remove(i % n);
        }
        Edit::Append(x) => b.extend_from_slice(x),
        Edit::Real(i, x) => {
            if n >= 8 {
                let i = i % (n - 7);
                b[i..i + 8].copy_from_slice(&x.to_le_bytes());
            }
        }
    }
    *b != before
}

/// Edits of the header's fields (version, GUID length, payload length, magic).
#[derive(Clone, Debug)]
enum HeaderEdit {
    Version(u32),
    GuidLen(u16),
    PayloadLen(u64),
    PayloadLenDelta(i8),
    Magic(u8, u8),
}

fn header_edit() -> impl Strategy<Value = HeaderEdit> {
    prop_oneof![
        any::<u32>().prop_map(HeaderEdit::Version),
        any::<u16>().prop_map(HeaderEdit::GuidLen),
        any::<u64>().prop_map(HeaderEdit::PayloadLen),
        any::<i8>().prop_map(HeaderEdit::PayloadLenDelta),
        (0u8..8, any::<u8>()).prop_map(|(i, b)| HeaderEdit::Magic(i, b)),
    ]
}

fn apply_header(b: &mut [u8], e: &HeaderEdit) -> bool {
    let before = b.to_vec();
    let g = GUID.len();
    let pl = header_len(g) - 8;
    match e {
        HeaderEdit::Version(v) => b[8..12].copy_from_slice(&v.to_le_bytes()),
        HeaderEdit::GuidLen(v) => b[12..14].copy_from_slice(&v.to_le_bytes()),
        HeaderEdit::PayloadLen(v) => b[pl..pl + 8].copy_from_slice(&v.to_le_bytes()),
        HeaderEdit::PayloadLenDelta(d) => {
            let v = u64::from_le_bytes(b[pl..pl + 8].try_into().unwrap());
            b[pl..pl + 8].copy_from_slice(&v.wrapping_add(*d as i64 as u64).to_le_bytes())
        }
        HeaderEdit::Magic(i, x) => b[*i as usize] = *x,
    }
    b != before.as_slice()
}

// ------------------------------------------------------------------ runners

fn runner(default_cases: u32) -> TestRunner {
    let cases = std::env::var("HPIS_ROBUST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default_cases);
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    common::seeded_runner(20240216, config).0
}

fn report(name: &str) {
    let c = counts();
    let s = format!(
        "robust_deserialize ({name}, cumulative in this binary): {} byte strings, {} bytes; \
         {} refused with a reason, {} accepted; of the accepted: {} steps OK, {} steps refused \
         with a reason, {} output reads OK, {} refused with a reason",
        c.strings.load(Relaxed),
        c.bytes.load(Relaxed),
        c.refused.load(Relaxed),
        c.accepted.load(Relaxed),
        c.stepped_ok.load(Relaxed),
        c.step_refused.load(Relaxed),
        c.outputs_ok.load(Relaxed),
        c.outputs_refused.load(Relaxed),
    );
    println!("{s}");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("robust_deserialize.txt");
    let mut old = std::fs::read_to_string(&path).unwrap_or_default();
    old.push_str(&s);
    old.push('\n');
    let _ = std::fs::write(path, old);
}

/// Every real state is accepted and behaves (the reference point of the mutations).
#[test]
fn real_states_are_accepted_and_behave() {
    for (name, b) in pool() {
        let r = check_bytes(b.clone(), false);
        assert!(r.is_ok(), "{name}: {r:?}");
        let f = HPIS.instance("real");
        assert!(deserialize(&f, b).unwrap().is_some(), "{name} refused");
    }
}

#[test]
fn mutations_of_real_states_are_refused_with_a_reason() {
    let strategy = (
        0..pool().len(),
        prop_oneof![
            3 => proptest::collection::vec(edit(), 1..4).prop_map(Ok),
            1 => header_edit().prop_map(Err),
        ],
    );
    let result = runner(256).run(&strategy, |(i, edits)| {
        let mut b = pool()[i].1.clone();
        let changed = match &edits {
            Ok(edits) => edits.iter().fold(false, |c, e| apply(&mut b, e) | c),
            Err(h) => apply_header(&mut b, h),
        };
        if b == pool()[i].1 || !changed {
            return Ok(());
        }
        check_bytes(b, true)
    });
    report("mutations, checksum kept");
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn rechecksummed_nonsense_is_refused_or_behaves() {
    let strategy = (
        0..pool().len(),
        proptest::collection::vec(edit(), 1..5),
        any::<bool>(),
    );
    let result = runner(256).run(&strategy, |(i, edits, whole)| {
        let real = &pool()[i].1;
        let b = if whole {
            // Edit anywhere, then fix only the checksum.
            let mut b = real.clone();
            for e in &edits {
                apply(&mut b, e);
            }
            rechecksum(&mut b);
            b
        } else {
            // Edit the payload, then rebuild a valid envelope (lengths and checksum).
            let mut p = payload(real).to_vec();
            for e in &edits {
                apply(&mut p, e);
            }
            wrap(&p)
        };
        check_bytes(b, false)
    });
    report("re-checksummed edits");
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn arbitrary_byte_strings_are_refused_or_behave() {
    let strategy = prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..4096),
        proptest::collection::vec(any::<u8>(), 0..512).prop_map(|mut v| {
            let mut b = MAGIC.to_vec();
            b.append(&mut v);
            b
        }),
        proptest::collection::vec(any::<u8>(), 0..3500).prop_map(|v| wrap(&v)),
    ];
    let result = runner(256).run(&strategy, |b| check_bytes(b, false));
    report("arbitrary bytes");
    if let Err(e) = result {
        panic!("{e}");
    }
}

// ------------------------------------------------------------------ regressions of fixed bugs

/// The real state at t = 2.5 s (S2, internal road) and its payload.
fn state_at_2_5() -> (Vec<u8>, Vec<u8>) {
    let b = pool()
        .iter()
        .find(|(n, _)| n == "layout3-t2.5")
        .unwrap()
        .1
        .clone();
    let p = payload(&b).to_vec();
    (b, p)
}

/// The offset of the road's sample rate (400 1/s) in a payload: `p0` is the f64 before it.
fn rate_offset(p: &[u8]) -> usize {
    let rate = 400f64.to_le_bytes();
    (0..p.len() - 8)
        .rev()
        .find(|&i| p[i..i + 8] == rate)
        .unwrap()
}

/// A crafted state must be refused, or step 0.01 s within 10 s with OK or fmi2Error (never
/// fmi2Fatal, never a hang).
fn crafted_must_be_refused_or_step(payload: Vec<u8>, t: f64) {
    let bytes = wrap(&payload);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let f = HPIS.instance("crafted");
        let r = match f.deserialize(&bytes) {
            Err(_) => "refused".to_string(),
            Ok(s) => {
                assert_eq!(status(unsafe { fmi2SetFMUstate(f.c(), s) }), Status::Ok);
                let st = f.step(t, 0.01);
                format!("step {st:?}: {:?}", f.take_log())
            }
        };
        let _ = tx.send(r);
    });
    match rx.recv_timeout(Duration::from_secs(10)) {
        Ok(r) => assert!(!r.contains("Fatal"), "{r}"),
        Err(_) => panic!("fmi2DoStep(t = {t}, h = 0.01) gave no answer within 10 s"),
    }
}

/// BUG-2 (fixed): the instance's time was not checked against its simulation's: a state
/// claiming t = 1e6 s while its simulation was at 2.5 s was accepted, and the next 0.01 s step
/// integrated a million seconds (2e8 internal steps).
#[test]
fn regression_crafted_state_time_far_from_its_simulation_runs_away() {
    let (_, mut p) = state_at_2_5();
    p[1..9].copy_from_slice(&1e6f64.to_le_bytes());
    crafted_must_be_refused_or_step(p, 1e6);
}

/// BUG-3 (fixed): the internal road's position was not bounded: `p0 = 1e12` (or a sample rate
/// of 1e9) made the next step generate ~1e12 road samples; `p0 = 1e30` overflowed an index (a
/// panic, fmi2Fatal, in builds with overflow checks).
#[test]
fn regression_crafted_state_road_position_hangs_or_panics() {
    for x in [1e12f64, 1e30] {
        let (_, mut p) = state_at_2_5();
        let r = rate_offset(&p);
        p[r - 8..r].copy_from_slice(&x.to_le_bytes());
        crafted_must_be_refused_or_step(p, 2.5);
    }
    let (_, mut p) = state_at_2_5();
    let r = rate_offset(&p);
    p[r..r + 8].copy_from_slice(&1e9f64.to_le_bytes());
    crafted_must_be_refused_or_step(p, 2.5);
}

/// BUG-4 (fixed): a road position behind the ring buffer's window (`p0 = -5`), or a ring shrunk
/// to one sample, read evicted samples: a debug assertion (fmi2Fatal) in builds with debug
/// assertions, silently wrong road heights in release builds.
#[test]
fn regression_crafted_state_road_window_reads_evicted_samples() {
    let (_, mut p) = state_at_2_5();
    let r = rate_offset(&p);
    p[r - 8..r].copy_from_slice(&(-5f64).to_le_bytes());
    crafted_must_be_refused_or_step(p, 2.5);
    // The ring (512 samples, varint length 0x80 0x04) ends with the rear-profile tag and the
    // track tag before p0.
    let (_, p) = state_at_2_5();
    let end = r - 8 - 2;
    let start = end - 512 * 8;
    assert_eq!(&p[start - 2..start], &[0x80, 0x04]);
    let mut q = p[..start - 2].to_vec();
    q.push(1);
    q.extend_from_slice(&p[start..start + 8]);
    q.extend_from_slice(&p[end..]);
    crafted_must_be_refused_or_step(q, 2.5);
}

/// BUG-5 (fixed): the FMU refused its own state: serialized shortly after startTime + t_settle
/// (here at t = 2.01 s with the defaults, S2), the running sum of squares of a tyre-load index
/// could be slightly negative (the exact road-integral correction), and fmi2DeSerializeFMUstate
/// refused it ("the RMS accumulator is inconsistent"). S1 too (t = 2.02 s with 5 ms steps);
/// in-memory fmi2SetFMUstate was not affected.
#[test]
fn regression_own_state_just_after_t_settle_is_refused() {
    let f = HPIS.instance("settle");
    f.init();
    assert_eq!(f.run(0.0, 2.01, 0.01), Status::Ok);
    let s = f.get_state();
    let bytes = unsafe { f.serialize(s) };
    let g = HPIS.instance("restore");
    let r = g.deserialize(&bytes);
    assert!(r.is_ok(), "refused: {}", g.last_log());
}

/// BUG-1 (fixed) through the deserializer: fmi2DeSerializeFMUstate rebuilds the simulation,
/// and with it runs the integrator's stability check, on the state's parameters. A state whose
/// two copies of the parameters agree on an extreme but table-valid value (c_stop = 1e10) made
/// fmi2DeSerializeFMUstate itself spin forever.
#[test]
fn regression_crafted_state_with_extreme_parameters_hangs_the_deserializer() {
    let (_, mut p) = state_at_2_5();
    let c_stop = 20000f64.to_le_bytes();
    let at: Vec<usize> = (0..p.len() - 8)
        .filter(|&i| p[i..i + 8] == c_stop)
        .collect();
    assert_eq!(at.len(), 2, "c_stop appears in both parameter copies");
    for i in at {
        p[i..i + 8].copy_from_slice(&1e10f64.to_le_bytes());
    }
    let bytes = wrap(&p);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let f = HPIS.instance("crafted");
        let _ = tx.send(f.deserialize(&bytes).is_ok());
    });
    assert!(
        rx.recv_timeout(Duration::from_secs(10)).is_ok(),
        "fmi2DeSerializeFMUstate gave no answer within 10 s"
    );
}

/// Writes the cargo-fuzz seed corpus (fuzz/corpus/deserialize/seed-*) from real states: each
/// raw (first byte 0) and as a payload for the fuzz target's envelope (first byte 1).
/// `cargo test --test robust_deserialize write_fuzz_seeds -- --ignored`
#[test]
#[ignore = "writes fuzz/corpus/deserialize/seed-*; run by hand when the state format changes"]
fn write_fuzz_seeds() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus/deserialize");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, b) in pool() {
        if !matches!(
            name.as_str(),
            "instantiated"
                | "layout1-t2.5"
                | "layout3-t2.5"
                | "external-road-ramp"
                | "error"
                | "stop-time"
        ) {
            continue;
        }
        let mut raw = vec![0u8];
        raw.extend_from_slice(b);
        std::fs::write(dir.join(format!("seed-raw-{name}")), raw).unwrap();
        let mut p = vec![1u8];
        p.extend_from_slice(payload(b));
        std::fs::write(dir.join(format!("seed-payload-{name}")), p).unwrap();
    }
    std::fs::write(dir.join("seed-junk"), b"\x00HPIS-FMU\x01\x00\x00\x00").unwrap();
}

/// BUG-6 (found by cargo fuzz, fixed): a payload-length field near u64::MAX overflowed the
/// header arithmetic (`at + len + 4` in the state decoder): a panic (fmi2Fatal) in builds with
/// overflow checks (this test suite, fuzzing); release builds wrapped and refused the state.
#[test]
fn regression_payload_length_near_u64_max_overflows_the_decoder() {
    let (b, _) = state_at_2_5();
    let mut b = b;
    let at = header_len(GUID.len()) - 8;
    b[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    let f = HPIS.instance("overflow");
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let st = status(unsafe {
        fmi2DeSerializeFMUstate(f.c(), b.as_ptr() as *const c_char, b.len(), &mut s)
    });
    assert_eq!(st, Status::Error, "{:?}", f.take_log());
}

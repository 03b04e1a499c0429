//! The hpis FMU under the in-process test master (`crates/fmi2-test-master`): what is specific
//! to this model.
// Each test binary uses a different part of it.
#![allow(dead_code, unused_imports)]

pub use fmi2_test_master::{Instance as Fmu, Master, Status, status};
use hpis::fmi::{FUNCTIONS, GUID, vr};

/// The FMU, driven through its own function table.
pub const HPIS: Master = Master::new(&FUNCTIONS, GUID);

/// The six running-RMS outputs.
pub const RMS: [u32; 6] = [
    vr::RMS_BODY_ACC,
    vr::RMS_PITCH_ACC,
    vr::RMS_SWS_FRONT,
    vr::RMS_SWS_REAR,
    vr::RMS_DTL_FRONT,
    vr::RMS_DTL_REAR,
];

/// The six RMS values of an instance.
pub fn rms(f: &Fmu) -> Vec<f64> {
    f.get_real(&RMS).expect("RMS outputs")
}

/// Largest relative difference of two vectors.
pub fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

/// A proptest runner seeded from `HPIS_ROBUST_SEED` (a number, or `random`; else
/// `default_seed`), so that any failing run can be repeated exactly; and the seed it used.
pub fn seeded_runner(
    default_seed: u64,
    config: proptest::test_runner::Config,
) -> (proptest::test_runner::TestRunner, u64) {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    let seed: u64 = match std::env::var("HPIS_ROBUST_SEED") {
        Ok(s) if s == "random" => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64,
        Ok(s) => s.parse().expect("HPIS_ROBUST_SEED: a number or `random`"),
        Err(_) => default_seed,
    };
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &bytes);
    (TestRunner::new_with_rng(config, rng), seed)
}

/// A Model Exchange instance of the FMU, logging to its own sink; freed on drop. The test
/// master's `Instance` is for Co-Simulation.
pub struct MeInstance {
    pub c: fmi2_test_master::sys::fmi2Component,
    pub sink: Box<fmi2_test_master::Sink>,
    // The FMU may keep the pointers of its callbacks until it is freed.
    _callbacks: Box<fmi2_test_master::sys::fmi2CallbackFunctions>,
}

impl MeInstance {
    pub fn new(name: &std::ffi::CStr) -> MeInstance {
        let sink = fmi2_test_master::Sink::new();
        let callbacks = Box::new(sink.callbacks());
        let guid = std::ffi::CString::new(GUID).unwrap();
        let c = Master::new(&FUNCTIONS, GUID).instantiate_raw_as(
            Some(name),
            fmi2_test_master::sys::fmi2ModelExchange,
            Some(&guid),
            None,
            Some(&callbacks),
            false,
            false,
        );
        assert!(!c.is_null(), "{:?}", sink.take_log());
        MeInstance {
            c,
            sink,
            _callbacks: callbacks,
        }
    }
}

impl Drop for MeInstance {
    fn drop(&mut self) {
        unsafe { (FUNCTIONS.fmi2FreeInstance)(self.c) };
    }
}

//! FMU state snapshots and their serialized form.
//!
//! Layout of a serialized state (little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic: the model's [`Model::STATE_MAGIC`] |
//! | 4 | format version |
//! | 2 + n | length and bytes of the GUID of the FMU that wrote it |
//! | 8 + m | length and bytes of the payload (postcard encoding of [`Snapshot`]) |
//! | 4 | CRC-32 of everything before |
//!
//! So a truncated, corrupted, foreign or future byte string is refused with a reason, and
//! what decodes is checked again by the model before it is used.

#![forbid(unsafe_code)]

use crate::model::Model;
use serde::{Deserialize, Serialize};

/// The version of the layout above (the model's payload is covered by its GUID).
pub const FORMAT: u32 = 2;

/// Where in FMI's state machine a snapshot was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FsmState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
    /// Model Exchange: between fmi2ExitInitializationMode (or fmi2EnterEventMode) and
    /// fmi2EnterContinuousTimeMode.
    EventMode,
    /// Model Exchange: the importer's integrator owns time and the continuous states.
    ContinuousTimeMode,
}

impl FsmState {
    pub fn bit(self) -> u16 {
        1 << (self as u16)
    }

    pub fn name(self) -> &'static str {
        match self {
            FsmState::Instantiated => "Instantiated",
            FsmState::InitializationMode => "InitializationMode",
            FsmState::StepComplete => "StepComplete",
            FsmState::StepFailed => "StepFailed",
            FsmState::StepCanceled => "StepCanceled",
            FsmState::Terminated => "Terminated",
            FsmState::Error => "Error",
            FsmState::Fatal => "Fatal",
            FsmState::EventMode => "EventMode",
            FsmState::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }
}

/// Everything an instance needs to continue exactly where it was.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "M: Model")]
pub struct Snapshot<M: Model> {
    pub fsm: FsmState,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub model: M,
}

pub fn encode<M: Model>(s: &Snapshot<M>) -> Result<Vec<u8>, String> {
    let payload =
        postcard::to_stdvec(s).map_err(|e| format!("the FMU state does not encode: {e}"))?;
    let guid = M::GUID.as_bytes();
    let mut out = Vec::with_capacity(8 + 4 + 2 + guid.len() + 8 + payload.len() + 4);
    out.extend_from_slice(&M::STATE_MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Reads a serialized state, refusing anything this binary did not write for this FMU.
pub fn decode<M: Model>(bytes: &[u8]) -> Result<Snapshot<M>, String> {
    let n = bytes.len();
    let mut r = Reader { bytes, at: 0 };
    let magic = r
        .take(8)
        .ok_or_else(|| format!("{n} bytes are too few for an FMU state"))?;
    if magic != M::STATE_MAGIC {
        return Err(format!(
            "the bytes are not an FMU state of {} (wrong magic number)",
            M::MODEL_IDENTIFIER
        ));
    }
    let format = u32::from_le_bytes(r.array().ok_or("truncated in its header")?);
    if format != FORMAT {
        return Err(format!(
            "state format version {format}; this binary reads version {FORMAT}"
        ));
    }
    let guid_len = u16::from_le_bytes(r.array().ok_or("truncated in its header")?) as usize;
    let guid = r.take(guid_len).ok_or("truncated in its GUID")?;
    if guid != M::GUID.as_bytes() {
        return Err(format!(
            "the state was written by a different FMU (GUID {}; this is {})",
            String::from_utf8_lossy(guid),
            M::GUID
        ));
    }
    let len = u64::from_le_bytes(r.array().ok_or("truncated in its header")?);
    let expected = (r.at as u64)
        .checked_add(len)
        .and_then(|e| e.checked_add(4));
    if expected != Some(n as u64) {
        let expected = expected.map_or("more than 2^64".to_string(), |e| e.to_string());
        return Err(format!(
            "the state is {n} bytes but its header announces {expected} (truncated or padded)"
        ));
    }
    let payload = r.take(len as usize).ok_or("truncated in its payload")?;
    let crc = u32::from_le_bytes(r.array().ok_or("truncated in its checksum")?);
    if crc32fast::hash(&bytes[..n - 4]) != crc {
        return Err("the state's checksum does not match: the bytes are corrupted".into());
    }
    let (snap, rest): (Snapshot<M>, &[u8]) = postcard::take_from_bytes(payload)
        .map_err(|e| format!("the state's payload does not decode: {e}"))?;
    if !rest.is_empty() {
        return Err("the state's payload has trailing bytes".into());
    }
    Ok(snap)
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, k: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(k)?;
        let s = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(s)
    }

    fn array<const K: usize>(&mut self) -> Option<[u8; K]> {
        self.take(K).map(|s| s.try_into().expect("length checked"))
    }
}

//! FMU state snapshots (`fmi2GetFMUstate` and friends).

use std::ffi::c_void;
use std::ptr::NonNull;

use fmi2_sys::{fmi2Byte, fmi2FMUstate};

use crate::error::{Error, Result};
use crate::instance::Instance;

/// A snapshot of an instance's state, owned by the FMU. It borrows its
/// instance and frees itself with `fmi2FreeFMUstate` when dropped (errors of
/// that call are ignored; use [`FmuState::free`] to see them).
pub struct FmuState<'i> {
    raw: NonNull<c_void>,
    instance: &'i Instance,
}

impl std::fmt::Debug for FmuState<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuState")
            .field("instance", &self.instance.name())
            .finish_non_exhaustive()
    }
}

impl FmuState<'_> {
    /// Free now, reporting the FMU's status.
    pub fn free(self) -> Result<()> {
        let r = self.free_inner();
        std::mem::forget(self);
        r
    }

    fn free_inner(&self) -> Result<()> {
        let mut p: fmi2FMUstate = self.raw.as_ptr();
        self.instance.call("fmi2FreeFMUstate", |f, c| {
            // SAFETY: p is a state this instance returned and not yet freed.
            unsafe { (f.fmi2FreeFMUstate)(c, &mut p) }
        })?;
        Ok(())
    }
}

impl Drop for FmuState<'_> {
    fn drop(&mut self) {
        let _ = self.free_inner();
    }
}

fn nonnull_state(
    p: fmi2FMUstate,
    function: &'static str,
    instance: &Instance,
) -> Result<NonNull<c_void>> {
    NonNull::new(p).ok_or_else(|| Error::FmuMisbehaved {
        function,
        instance: instance.name().to_owned(),
        message: "returned fmi2OK but a NULL FMU state".into(),
    })
}

impl Instance {
    fn require_get_set(&self) -> Result<()> {
        if self
            .fmu()
            .model_description()
            .co_simulation
            .can_get_and_set_fmu_state
        {
            Ok(())
        } else {
            Err(Error::NotSupported {
                capability: "canGetAndSetFMUstate",
            })
        }
    }

    fn require_serialize(&self) -> Result<()> {
        self.require_get_set()?;
        if self
            .fmu()
            .model_description()
            .co_simulation
            .can_serialize_fmu_state
        {
            Ok(())
        } else {
            Err(Error::NotSupported {
                capability: "canSerializeFMUstate",
            })
        }
    }

    fn check_owner(&self, state: &FmuState<'_>) -> Result<()> {
        if std::ptr::eq(state.instance, self) {
            Ok(())
        } else {
            Err(Error::ForeignState)
        }
    }

    /// `fmi2GetFMUstate` into a new snapshot.
    pub fn get_state(&self) -> Result<FmuState<'_>> {
        self.require_get_set()?;
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        self.call("fmi2GetFMUstate", |f, c| {
            // SAFETY: *p == NULL asks the FMU for a new state.
            unsafe { (f.fmi2GetFMUstate)(c, &mut p) }
        })?;
        Ok(FmuState {
            raw: nonnull_state(p, "fmi2GetFMUstate", self)?,
            instance: self,
        })
    }

    /// `fmi2GetFMUstate` overwriting an existing snapshot of this instance.
    pub fn update_state(&self, state: &mut FmuState<'_>) -> Result<()> {
        self.require_get_set()?;
        self.check_owner(state)?;
        let mut p: fmi2FMUstate = state.raw.as_ptr();
        self.call("fmi2GetFMUstate", |f, c| {
            // SAFETY: p is a live state of this instance, to be updated.
            unsafe { (f.fmi2GetFMUstate)(c, &mut p) }
        })?;
        state.raw = nonnull_state(p, "fmi2GetFMUstate", self)?;
        Ok(())
    }

    /// `fmi2SetFMUstate`: restore a snapshot of this instance.
    pub fn set_state(&self, state: &FmuState<'_>) -> Result<()> {
        self.require_get_set()?;
        self.check_owner(state)?;
        self.call("fmi2SetFMUstate", |f, c| {
            // SAFETY: a live state of this instance.
            unsafe { (f.fmi2SetFMUstate)(c, state.raw.as_ptr()) }
        })?;
        Ok(())
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_state(&self, state: &FmuState<'_>) -> Result<Vec<u8>> {
        self.require_serialize()?;
        self.check_owner(state)?;
        let mut size = 0usize;
        self.call("fmi2SerializedFMUstateSize", |f, c| {
            // SAFETY: a live state of this instance; size is a valid out-pointer.
            unsafe { (f.fmi2SerializedFMUstateSize)(c, state.raw.as_ptr(), &mut size) }
        })?;
        let mut buf = vec![0u8; size];
        self.call("fmi2SerializeFMUstate", |f, c| {
            // SAFETY: buf holds `size` bytes.
            unsafe {
                (f.fmi2SerializeFMUstate)(
                    c,
                    state.raw.as_ptr(),
                    buf.as_mut_ptr().cast::<fmi2Byte>(),
                    buf.len(),
                )
            }
        })?;
        Ok(buf)
    }

    /// `fmi2DeSerializeFMUstate` into a new snapshot of this instance. The
    /// bytes may come from another instance of the same FMU.
    pub fn deserialize_state(&self, bytes: &[u8]) -> Result<FmuState<'_>> {
        self.require_serialize()?;
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        self.call("fmi2DeSerializeFMUstate", |f, c| {
            // SAFETY: bytes holds bytes.len() bytes; *p == NULL asks for a new state.
            unsafe {
                (f.fmi2DeSerializeFMUstate)(
                    c,
                    bytes.as_ptr().cast::<fmi2Byte>(),
                    bytes.len(),
                    &mut p,
                )
            }
        })?;
        Ok(FmuState {
            raw: nonnull_state(p, "fmi2DeSerializeFMUstate", self)?,
            instance: self,
        })
    }
}

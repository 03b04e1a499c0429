//! Live instances, looked up by handle: a master's `fmi2Component` is never dereferenced
//! before it is known to be one of ours, so a NULL, stale (freed) or foreign pointer gets
//! fmi2Error instead of undefined behaviour.
//!
//! A handle packs a slot index and that slot's generation: freeing bumps the generation, so
//! an old handle stops matching even when its slot is reused. Lookups are two atomic loads;
//! only instantiate and free take the lock.

#![forbid(unsafe_code)]

use std::ffi::c_void;
use std::sync::Mutex;
use std::sync::atomic::{AtomicPtr, AtomicU32, Ordering};

/// At most this many instances live at once in one process.
pub const CAPACITY: usize = 1 << 16;

struct Slot {
    ptr: AtomicPtr<c_void>,
    generation: AtomicU32,
}

static SLOTS: [Slot; CAPACITY] = [const {
    Slot {
        ptr: AtomicPtr::new(std::ptr::null_mut()),
        generation: AtomicU32::new(0),
    }
}; CAPACITY];

struct FreeList {
    free: Vec<u32>,
    next_unused: u32,
}

static FREE: Mutex<FreeList> = Mutex::new(FreeList {
    free: Vec::new(),
    next_unused: 0,
});

fn split(handle: *mut c_void) -> Option<(usize, u32)> {
    let h = handle as usize as u64;
    let slot = (h >> 32).checked_sub(1)? as usize;
    (slot < CAPACITY).then_some((slot, h as u32))
}

/// Registers an instance; `None` when every slot is taken.
pub fn insert(ptr: *mut c_void) -> Option<*mut c_void> {
    let mut fl = FREE.lock().unwrap_or_else(|e| e.into_inner());
    let slot = match fl.free.pop() {
        Some(s) => s,
        None if (fl.next_unused as usize) < CAPACITY => {
            fl.next_unused += 1;
            fl.next_unused - 1
        }
        None => return None,
    };
    let s = &SLOTS[slot as usize];
    // Generation 0 is never handed out, so a zeroed handle can never match.
    let generation = s.generation.load(Ordering::Relaxed).wrapping_add(1).max(1);
    s.ptr.store(ptr, Ordering::Release);
    s.generation.store(generation, Ordering::Release);
    Some((((slot as u64 + 1) << 32) | generation as u64) as usize as *mut c_void)
}

/// The instance behind a handle, if the handle is live.
#[inline]
pub fn lookup(handle: *mut c_void) -> Option<*mut c_void> {
    let (slot, generation) = split(handle)?;
    let s = &SLOTS[slot];
    if generation == 0 || s.generation.load(Ordering::Acquire) != generation {
        return None;
    }
    let p = s.ptr.load(Ordering::Acquire);
    // Re-check: the slot must not have been freed and reused between the two loads.
    if s.generation.load(Ordering::Acquire) != generation {
        return None;
    }
    (!p.is_null()).then_some(p)
}

/// Unregisters a live handle, returning its instance.
pub fn remove(handle: *mut c_void) -> Option<*mut c_void> {
    let mut fl = FREE.lock().unwrap_or_else(|e| e.into_inner());
    let p = lookup(handle)?;
    let (slot, generation) = split(handle)?;
    let s = &SLOTS[slot];
    s.generation
        .store(generation.wrapping_add(1), Ordering::Release);
    s.ptr.store(std::ptr::null_mut(), Ordering::Release);
    fl.free.push(slot as u32);
    Some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handles_are_refused_after_free_even_when_the_slot_is_reused() {
        let mut a = 1u8;
        let mut b = 2u8;
        let pa = &mut a as *mut u8 as *mut c_void;
        let pb = &mut b as *mut u8 as *mut c_void;
        let ha = insert(pa).unwrap();
        assert_eq!(lookup(ha), Some(pa));
        assert_eq!(remove(ha), Some(pa));
        assert_eq!(lookup(ha), None);
        assert_eq!(remove(ha), None);
        let hb = insert(pb).unwrap();
        assert_ne!(ha, hb);
        assert_eq!(lookup(ha), None);
        assert_eq!(lookup(hb), Some(pb));
        remove(hb);
    }

    #[test]
    fn garbage_handles_are_refused() {
        for h in [0usize, 1, 0xdead_beef, usize::MAX, (CAPACITY + 7) << 32] {
            assert_eq!(lookup(h as *mut c_void), None);
        }
    }
}

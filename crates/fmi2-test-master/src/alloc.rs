//! `allocateMemory`/`freeMemory` callbacks: the C library's, and broken ones for fault tests.
//! Counts and the misaligned allocator's bookkeeping are per thread, so tests on parallel
//! threads do not see each other's.

use fmi2_sys::{fmi2CallbackAllocateMemory, fmi2CallbackFreeMemory};
use std::cell::Cell;
use std::ffi::c_void;

/// Which allocator an instance gets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Allocator {
    /// `calloc`/`free`, counted ([`counts`]).
    #[default]
    Libc,
    /// `allocateMemory` always returns NULL.
    Null,
    /// Memory one byte off its alignment ([`misaligned_frees`]).
    Misaligned,
}

impl Allocator {
    pub fn functions(self) -> (fmi2CallbackAllocateMemory, fmi2CallbackFreeMemory) {
        match self {
            Allocator::Libc => (calloc, free),
            Allocator::Null => (null, free),
            Allocator::Misaligned => (misaligned, free_misaligned),
        }
    }
}

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
    static FREES: Cell<u64> = const { Cell::new(0) };
    /// The last misaligned block handed out, and how often it was given back.
    static MISALIGNED: Cell<(usize, usize)> = const { Cell::new((0, 0)) };
}

/// `(allocations, frees of non-NULL pointers)` through [`calloc`]/[`free`] on this thread.
pub fn counts() -> (u64, u64) {
    (ALLOCS.with(Cell::get), FREES.with(Cell::get))
}

/// # Safety
/// Any arguments; `unsafe` as the `allocateMemory` type.
pub unsafe extern "C" fn calloc(n: usize, size: usize) -> *mut c_void {
    ALLOCS.with(|c| c.set(c.get() + 1));
    // SAFETY: calloc accepts any sizes.
    unsafe { libc::calloc(n, size) }
}

/// # Safety
/// `p` is NULL or from [`calloc`], not yet freed.
pub unsafe extern "C" fn free(p: *mut c_void) {
    if !p.is_null() {
        FREES.with(|c| c.set(c.get() + 1));
    }
    // SAFETY: the FMU gives back only what `calloc` returned (or NULL).
    unsafe { libc::free(p) }
}

/// # Safety
/// Any arguments; `unsafe` as the `allocateMemory` type.
pub unsafe extern "C" fn null(_: usize, _: usize) -> *mut c_void {
    std::ptr::null_mut()
}

/// Returns memory one byte off its alignment, and remembers it.
///
/// # Safety
/// Any arguments; `unsafe` as the `allocateMemory` type.
pub unsafe extern "C" fn misaligned(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc accepts any sizes; 16 spare bytes hold the offset block.
    let p = unsafe { libc::calloc(1, n.saturating_mul(size).saturating_add(16)) } as *mut u8;
    if p.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: within the block just allocated.
    let q = unsafe { p.add(1) };
    MISALIGNED.with(|m| m.set((q as usize, 0)));
    q as *mut c_void
}

/// Frees what [`misaligned`] returned; panics on any other pointer.
///
/// # Safety
/// `p` is the last block [`misaligned`] returned on this thread (checked), not yet freed.
pub unsafe extern "C" fn free_misaligned(p: *mut c_void) {
    MISALIGNED.with(|m| {
        let (q, n) = m.get();
        assert_eq!(
            p as usize, q,
            "freeMemory got a pointer allocateMemory never returned"
        );
        m.set((q, n + 1));
    });
    // SAFETY: `p` is one byte into a block from calloc (checked above).
    unsafe { libc::free((p as *mut u8).sub(1) as *mut c_void) }
}

/// How many times the last misaligned block of this thread was given back.
pub fn misaligned_frees() -> usize {
    MISALIGNED.with(|m| m.get().1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_allocators_do_what_they_say() {
        let (a0, f0) = counts();
        let p = unsafe { calloc(4, 8) };
        assert!(!p.is_null() && (p as usize).is_multiple_of(8));
        unsafe { free(p) };
        unsafe { free(std::ptr::null_mut()) };
        assert_eq!(counts(), (a0 + 1, f0 + 1));

        assert!(unsafe { null(4, 8) }.is_null());

        let q = unsafe { misaligned(4, 8) };
        assert_eq!(q as usize % 2, 1);
        unsafe { free_misaligned(q) };
        assert_eq!(misaligned_frees(), 1);
    }
}

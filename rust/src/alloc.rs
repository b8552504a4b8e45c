//! Allocation that reports failure instead of aborting the process.
//!
//! `vec![x; n]` and `Vec::with_capacity` abort on allocation failure (and panic on
//! capacity overflow); the buffers whose size a caller chooses (batch outputs, grid
//! tables, voxel counters) are allocated here so that failure becomes an
//! [`Error::OutOfMemory`] (a `MemoryLimitError` in Python).

use crate::error::{Error, Result};
use std::alloc::Layout;

/// Types whose all-zero bit pattern is the value zero.
///
/// # Safety
/// Implementors must be plain data for which all-zero bytes are a valid value.
pub unsafe trait Zeroable: Copy {}
// SAFETY: all-zero bits are 0 for these integer and float types.
unsafe impl Zeroable for f64 {}
// SAFETY: as above.
unsafe impl Zeroable for u32 {}
// SAFETY: as above.
unsafe impl Zeroable for u64 {}

/// `vec![0; len]` (calloc's lazily faulted zero pages), or `None` when the
/// allocation fails or its size overflows.
pub fn try_zeroed<T: Zeroable>(len: usize) -> Option<Vec<T>> {
    if len == 0 || std::mem::size_of::<T>() == 0 {
        return Some(Vec::new());
    }
    let layout = Layout::array::<T>(len).ok()?;
    // SAFETY: `layout` has a non-zero size.
    let ptr = unsafe { std::alloc::alloc_zeroed(layout) }.cast::<T>();
    if ptr.is_null() {
        return None;
    }
    // SAFETY: `ptr` was allocated by the global allocator with the layout of
    // `[T; len]`, and zeroed memory is a valid `T` (`Zeroable`).
    Some(unsafe { Vec::from_raw_parts(ptr, len, len) })
}

/// `vec![value; len]`, or [`Error::OutOfMemory`] naming `what`.
pub fn try_filled<T: Clone>(len: usize, value: T, what: &str) -> Result<Vec<T>> {
    let mut v = try_with_capacity(len, what)?;
    v.resize(len, value);
    Ok(v)
}

/// `Vec::with_capacity(len)`, or [`Error::OutOfMemory`] naming `what`.
pub fn try_with_capacity<T>(len: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| out_of_memory::<T>(len, what))?;
    Ok(v)
}

/// [`try_zeroed`] with the error of [`try_filled`].
pub fn try_zeroed_or<T: Zeroable>(len: usize, what: &str) -> Result<Vec<T>> {
    try_zeroed(len).ok_or_else(|| out_of_memory::<T>(len, what))
}

fn out_of_memory<T>(len: usize, what: &str) -> Error {
    Error::OutOfMemory {
        what: what.to_string(),
        bytes: len as f64 * std::mem::size_of::<T>() as f64,
    }
}

/// Asks Linux to back the 2 MiB-aligned part of `v` with transparent huge pages
/// (a hint: no effect on contents; ignored where unsupported). For buffers that
/// take random accesses over megabytes (the manipulability maps' voxel cells),
/// where 4 KiB pages cost a TLB miss an access and a page fault per 4 KiB.
pub(crate) fn advise_huge_pages<T>(v: &mut [T]) {
    #[cfg(target_os = "linux")]
    {
        use std::ffi::{c_int, c_void};
        extern "C" {
            fn madvise(addr: *mut c_void, len: usize, advice: c_int) -> c_int;
        }
        const MADV_HUGEPAGE: c_int = 14;
        const HUGE: usize = 2 << 20;
        let start = v.as_mut_ptr() as usize;
        let (a, b) = (
            start.next_multiple_of(HUGE),
            (start + size_of_val(v)) / HUGE * HUGE,
        );
        if a < b {
            // SAFETY: `[a, b)` lies within `v`'s allocation, which we own, and is
            // page aligned; MADV_HUGEPAGE changes how pages are backed, never
            // their contents (zero pages stay zero). The result is a hint's
            // status and is ignored.
            unsafe {
                madvise(a as *mut c_void, b - a, MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_and_filled() {
        assert_eq!(try_zeroed::<f64>(3), Some(vec![0.0; 3]));
        assert_eq!(try_zeroed::<u32>(0), Some(vec![]));
        assert_eq!(try_filled(2, 7u8, "x").unwrap(), vec![7, 7]);
    }

    #[test]
    fn impossible_sizes_are_errors() {
        assert_eq!(try_zeroed::<f64>(usize::MAX / 4), None);
        let e = try_filled(usize::MAX / 2, 0u64, "the table").unwrap_err();
        assert!(e.to_string().contains("the table"), "{e}");
    }
}

//! A global allocator that asks for transparent huge pages on large
//! allocations. A realization's arrays (particles, event state, cells,
//! calendar) are read at random, so at N = 10^6 nearly every access misses
//! the TLB as well as the cache; backed by 2 MiB pages instead of 4 KiB ones
//! they run 1.3x faster (3D, phi = 0.2, measured with `sweep bench`, see the
//! README). Debian and many clusters set transparent huge pages to
//! `madvise`, so a process gets them only where it asks: this allocator
//! forwards everything to the system allocator and, for blocks of 4 MiB or
//! more, marks their 2 MiB-aligned interior `MADV_HUGEPAGE` before anything
//! touches it. Where the kernel says no (THP disabled, not Linux), nothing
//! changes.
//!
//! The workspace denies `unsafe` code; this module is the one exception: a
//! `GlobalAlloc` is an unsafe trait, and `madvise` an unsafe call. Neither
//! the forwarding nor the advice can change what any allocation holds.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator with huge-page advice for large blocks.
pub struct HugePageAlloc;

const HUGE_PAGE: usize = 2 << 20;
/// Smallest block advised: smaller ones would rarely contain a whole
/// aligned huge page.
pub const THRESHOLD: usize = 2 * HUGE_PAGE;

/// The part of `[ptr, ptr + size)` made of whole, aligned huge pages.
pub fn aligned_interior(ptr: usize, size: usize) -> Option<(usize, usize)> {
    let start = ptr.checked_add(HUGE_PAGE - 1)? & !(HUGE_PAGE - 1);
    let end = ptr.checked_add(size)? & !(HUGE_PAGE - 1);
    (end > start).then_some((start, end - start))
}

#[cfg(target_os = "linux")]
fn advise(ptr: *mut u8, size: usize) {
    if let Some((start, len)) = aligned_interior(ptr as usize, size) {
        // SAFETY: [start, start + len) lies inside a block the caller just
        // obtained from the system allocator; MADV_HUGEPAGE only changes how
        // the kernel backs those pages, never their contents. Errors (THP
        // off) are ignored: the block stays as it was.
        let _ = unsafe {
            rustix::mm::madvise(
                start as *mut std::ffi::c_void,
                len,
                rustix::mm::Advice::LinuxHugepage,
            )
        };
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_ptr: *mut u8, _size: usize) {}

// SAFETY: every method forwards to `System` with the caller's arguments and
// returns its result unchanged; `advise` never touches the memory.
unsafe impl GlobalAlloc for HugePageAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() && layout.size() >= THRESHOLD {
            advise(p, layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() && layout.size() >= THRESHOLD {
            advise(p, layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() && new_size >= THRESHOLD {
            advise(p, new_size);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_is_whole_aligned_pages_inside_the_block() {
        assert_eq!(aligned_interior(0, HUGE_PAGE), Some((0, HUGE_PAGE)));
        // A block starting 16 bytes past a boundary loses its first page.
        let (s, l) = aligned_interior(HUGE_PAGE + 16, 3 * HUGE_PAGE).unwrap();
        assert_eq!((s, l), (2 * HUGE_PAGE, 2 * HUGE_PAGE));
        assert!(s >= HUGE_PAGE + 16 && s + l <= 4 * HUGE_PAGE + 16);
        assert_eq!(aligned_interior(16, HUGE_PAGE), None);
        assert_eq!(aligned_interior(usize::MAX - 10, 100), None);
    }
}

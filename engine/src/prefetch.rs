//! Software prefetch: a hint that a cache line will be read soon, so that
//! its miss overlaps other work instead of stalling the load that needs it.
//! The event loop uses it to fetch the records and cell heads of the events
//! it will handle next (see `Edmd::prefetch_upcoming`).
//!
//! The engine's only `unsafe`: `_mm_prefetch` is a `#[target_feature]`
//! function, which Rust only lets safe code call from a function compiled
//! with that feature. It is a pure hint: it never faults (not even on an
//! invalid address), reads nothing into the program and writes nothing, and
//! SSE is part of the x86_64 baseline. On other architectures it is a no-op.
#![allow(unsafe_code)]

/// Asks for the cache lines holding `s[i]`; an `i` out of range asks for the
/// last element instead (a clamp, not a branch: callers pass indices that
/// are often a "none" marker, and whether they are is a coin flip).
#[inline(always)]
pub fn prefetch<T>(s: &[T], i: usize) {
    // The clamp through a mask: LLVM turns a `min` here into a branch.
    let last = s.len().wrapping_sub(1);
    let inside = usize::from(i <= last).wrapping_neg();
    let k = (i & inside) | (last & !inside);
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = s.get(k) {
        // SAFETY: a prefetch has no architectural effect and cannot fault;
        // `x` is a valid reference in any case, and SSE is baseline on x86_64.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let start = (x as *const T).cast::<i8>();
            _mm_prefetch::<_MM_HINT_T0>(start);
            if std::mem::size_of::<T>() > 8 && std::mem::size_of::<T>() % 64 != 0 {
                // A record not aligned to a line may end on the next one.
                _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(std::mem::size_of::<T>() - 1));
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, k);
}

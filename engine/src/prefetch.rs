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

/// How many times the L2 cache the state must be for the hints to pay.
/// Measured side by side on an AMD EPYC (Zen 4, 1 MiB L2 per core), 3D
/// elastic, phi = 0.2: with the hints 0.84-1.05x at 1.4 MB of state
/// (N = 10^4), 1.14-1.76x at 1.8 MB (1.3 x 10^4), 1.3-2.0x from 2.8 MB
/// (2 x 10^4) to 5.6 MB (4 x 10^4); 2D 1.0x at 1 MB, 1.25x at 2 MB. On an
/// earlier host (4 MiB L2) fixed thresholds of 50 000 particles (7 MB)
/// for the prefetches and 25 000 (3.5 MB) for the touch were measured best.
const STATE_PER_L2: f64 = 1.5;

/// Whether asking for memory ahead pays for `state_bytes` of dynamical
/// state: only where it outgrows the L2 cache. Below, the state stays in
/// it and the hints only cost instructions. A hint changes no result, so
/// the choice may differ between machines.
pub fn hints_pay(state_bytes: usize) -> bool {
    state_bytes as f64 >= STATE_PER_L2 * l2_cache_bytes() as f64
}

/// Bytes of one core's level-2 data cache, read once from Linux's sysfs;
/// 1 MiB (the L2 of many current server cores) where it is not there.
pub fn l2_cache_bytes() -> usize {
    static L2: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *L2.get_or_init(|| sysfs_l2_bytes().unwrap_or(1 << 20))
}

fn sysfs_l2_bytes() -> Option<usize> {
    let dir = std::path::Path::new("/sys/devices/system/cpu/cpu0/cache");
    (0..16).find_map(|k| {
        let index = dir.join(format!("index{k}"));
        let read = |f: &str| std::fs::read_to_string(index.join(f)).ok();
        let level = read("level")?;
        let kind = read("type")?;
        if level.trim() != "2" || kind.trim() == "Instruction" {
            return None;
        }
        cache_size_bytes(&read("size")?)
    })
}

/// A sysfs cache size such as "1024K" or "2M" in bytes.
fn cache_size_bytes(text: &str) -> Option<usize> {
    let t = text.trim();
    let (digits, unit) = match t.char_indices().find(|(_, c)| !c.is_ascii_digit()) {
        Some((at, _)) => t.split_at(at),
        None => (t, ""),
    };
    let scale = match unit {
        "" => 1,
        "K" => 1 << 10,
        "M" => 1 << 20,
        "G" => 1 << 30,
        _ => return None,
    };
    digits
        .parse::<usize>()
        .ok()?
        .checked_mul(scale)
        .filter(|&b| b > 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sysfs_sizes_are_read_with_their_unit() {
        assert_eq!(cache_size_bytes("1024K\n"), Some(1 << 20));
        assert_eq!(cache_size_bytes("2M"), Some(2 << 20));
        assert_eq!(cache_size_bytes("512"), Some(512));
        assert_eq!(cache_size_bytes("0K"), None);
        assert_eq!(cache_size_bytes("12 KiB"), None);
        assert_eq!(cache_size_bytes(""), None);
    }

    #[test]
    fn hints_pay_only_beyond_the_l2_cache() {
        let l2 = l2_cache_bytes();
        assert!(l2 >= 1 << 10);
        assert!(!hints_pay(l2));
        assert!(hints_pay(2 * l2));
    }
}

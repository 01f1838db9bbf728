//! Provenance: which code, on which host, when. Tool version and git commit
//! (with a dirty flag) are captured at build time by `build.rs`; host and
//! times are read at run time (/proc, the system clock, and the CPU clocks
//! through rustix's safe `clock_gettime`).

use std::time::{SystemTime, UNIX_EPOCH};

/// `sweep` crate version.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");
/// Git commit of the build, or "unknown".
pub const GIT_COMMIT: &str = env!("SWEEP_GIT_COMMIT");
/// "true" if tracked files differed from the commit at build time ("unknown" outside git).
pub const GIT_DIRTY: &str = env!("SWEEP_GIT_DIRTY");

/// `sweep 0.1.0 (abc123def, dirty)`: one line for logs and `--version`.
pub fn tool_description() -> String {
    let short = &GIT_COMMIT[..GIT_COMMIT.len().min(12)];
    let dirty = if GIT_DIRTY == "true" { ", dirty" } else { "" };
    format!("sweep {TOOL_VERSION} ({short}{dirty})")
}

/// The host name (from /proc, falling back to $HOSTNAME, then "unknown"),
/// read once per process.
pub fn host() -> String {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_else(|| "unknown".into())
    })
    .clone()
}

/// Seconds since the Unix epoch.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// UTC time as RFC 3339 (`2026-12-13T09:30:00Z`) from Unix seconds.
pub fn rfc3339(unix: f64) -> String {
    let secs = unix.floor() as i64;
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Civil-from-days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// CPU time (user + system) the calling thread has used, in seconds.
pub fn thread_cpu_seconds() -> f64 {
    seconds(rustix::time::clock_gettime(
        rustix::time::ClockId::ThreadCPUTime,
    ))
}

/// CPU time (user + system) of the whole process so far (all threads, from
/// the start of the process: loading, planning, writing included), in seconds.
pub fn process_cpu_seconds() -> f64 {
    seconds(rustix::time::clock_gettime(
        rustix::time::ClockId::ProcessCPUTime,
    ))
}

fn seconds(t: rustix::time::Timespec) -> f64 {
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// Peak resident set size of this process in bytes (VmHWM), if known.
pub fn peak_rss_bytes() -> Option<u64> {
    proc_status_bytes("VmHWM:")
}

/// Current resident set size in bytes (VmRSS), if known.
pub fn rss_bytes() -> Option<u64> {
    proc_status_bytes("VmRSS:")
}

fn proc_status_bytes(key: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_known_dates() {
        assert_eq!(rfc3339(0.0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339(951_782_400.0), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339(1_798_018_496.5), "2026-12-23T09:34:56Z");
    }

    #[test]
    fn cpu_clocks_advance() {
        let (t, p) = (thread_cpu_seconds(), process_cpu_seconds());
        let mut x = 0u64;
        for i in 0..2_000_000u64 {
            x = x.wrapping_mul(31).wrapping_add(i);
        }
        assert!(x != 1);
        assert!(thread_cpu_seconds() > t && process_cpu_seconds() > p && p >= t);
    }

    #[test]
    fn rss_is_read() {
        assert!(peak_rss_bytes().unwrap() > 0);
    }
}

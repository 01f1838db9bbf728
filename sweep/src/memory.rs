//! Memory: what one job of a plan needs (the engine's estimate,
//! `SceneSpec::estimated_bytes`, calibrated on measured peaks) against what
//! this machine can give, decided before anything runs.
//!
//! * Available memory is the smallest of `MemAvailable` in `/proc/meminfo`
//!   and the room left under a cgroup v2 limit (`memory.max` minus
//!   `memory.current`, e.g. a Slurm allocation), or exactly the value of the
//!   environment variable `SWEEP_MEMORY` (`24G`, `512M`, bytes) when set.
//! * A plan with a job that cannot fit is refused (`sweep check` and
//!   `sweep run`), naming the point, N, the memory needed and available.
//! * A plan whose jobs fit one by one but not all at once runs fewer jobs in
//!   parallel than `--jobs` asks (`sweep run` says so).

use crate::plan::Plan;
use engine::spec::human_bytes;

/// Memory this process may use, and where the number came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Available {
    pub bytes: f64,
    pub source: String,
    /// `SWEEP_MEMORY` in the unit it was written in (`20 GiB` for `20G`).
    pub written: Option<String>,
}

impl Available {
    /// The amount for messages: `23.8 GB`, or with `SWEEP_MEMORY` the
    /// value as written, then in the unit of the estimates (`20 GiB = 21.5
    /// GB`: `20G` was shown as "21.5 GB" alone, which reads as a wrong
    /// number; found by a user audit).
    pub fn amount(&self) -> String {
        match &self.written {
            Some(w) => format!("{w} = {}", human_bytes(self.bytes)),
            None => human_bytes(self.bytes),
        }
    }
}

/// `SWEEP_MEMORY` as [`parse_size`] reads it, in its own unit: `24 GiB`,
/// `512 MiB`, `100000 bytes`.
pub fn size_as_written(s: &str) -> Option<String> {
    parse_size(s)?;
    Some(match split_size(s)? {
        (num, Some((name, _))) => format!("{} {name}", num.trim()),
        (num, None) => format!("{num} bytes"),
    })
}

/// The suffixes of a size: binary multiples, with their names.
const SIZE_UNITS: [(char, &str, i32); 4] = [
    ('K', "KiB", 1),
    ('M', "MiB", 2),
    ('G', "GiB", 3),
    ('T', "TiB", 4),
];

/// `s` trimmed as its number and its unit (name and multiple), if it has
/// one; None for an unknown suffix. Read by [`parse_size`] and
/// [`size_as_written`] alike.
fn split_size(s: &str) -> Option<(&str, Option<(&'static str, f64)>)> {
    let t = s.trim();
    match t.char_indices().last()? {
        (i, c) if c.is_ascii_alphabetic() => {
            let &(_, name, power) = SIZE_UNITS
                .iter()
                .find(|(u, _, _)| *u == c.to_ascii_uppercase())?;
            Some((&t[..i], Some((name, 1024f64.powi(power)))))
        }
        _ => Some((t, None)),
    }
}

/// Parses `24G`, `512M`, `1.5T`, `100000` (bytes; binary multiples:
/// G = 2^30 bytes, so `24G` is 24 GiB = 25.8 GB).
pub fn parse_size(s: &str) -> Option<f64> {
    let (num, unit) = split_size(s)?;
    let x: f64 = num.trim().parse().ok()?;
    (x.is_finite() && x > 0.0).then_some(x * unit.map_or(1.0, |u| u.1))
}

fn read_trimmed(path: &str) -> Option<String> {
    std::fs::read_to_string(path)
        .ok()
        .map(|s| s.trim().to_string())
}

/// The memory available to a job here, if it can be found out.
pub fn available() -> Result<Option<Available>, String> {
    if let Ok(v) = std::env::var("SWEEP_MEMORY") {
        return match parse_size(&v) {
            Some(bytes) => Ok(Some(Available {
                bytes,
                source: "SWEEP_MEMORY".into(),
                written: size_as_written(&v),
            })),
            None => Err(format!(
                "SWEEP_MEMORY = {v:?}: give the memory sweep may use, e.g. 24G, 512M or a number of bytes"
            )),
        };
    }
    let mut best: Option<Available> = None;
    if let Some(info) = read_trimmed("/proc/meminfo") {
        if let Some(kb) = info
            .lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|r| r.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        {
            best = Some(Available {
                bytes: kb * 1024.0,
                source: "MemAvailable in /proc/meminfo".into(),
                written: None,
            });
        }
    }
    // cgroup v2: the limit of this process's group, less what it already uses.
    let group = read_trimmed("/proc/self/cgroup").and_then(|c| {
        c.lines()
            .find_map(|l| l.strip_prefix("0::").map(str::to_string))
    });
    if let Some(g) = group {
        let dir = format!("/sys/fs/cgroup{}", g.trim_end_matches('/'));
        let limit = read_trimmed(&format!("{dir}/memory.max")).and_then(|s| s.parse::<f64>().ok());
        let used = read_trimmed(&format!("{dir}/memory.current"))
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(0.0);
        if let Some(limit) = limit {
            let room = (limit - used).max(0.0);
            if best.as_ref().is_none_or(|b| room < b.bytes) {
                best = Some(Available {
                    bytes: room,
                    source: format!("the cgroup limit {dir}/memory.max less memory.current"),
                    written: None,
                });
            }
        }
    }
    Ok(best)
}

/// The memory decision for a plan.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Estimated peak bytes of one job of each point (plan order).
    pub per_point: Vec<f64>,
    pub largest: f64,
    pub available: Option<Available>,
}

impl Budget {
    pub fn of(plan: &Plan, available: Option<Available>) -> Budget {
        let per_point: Vec<f64> = plan
            .points
            .iter()
            .map(|p| p.spec.estimated_bytes())
            .collect();
        let largest = per_point.iter().copied().fold(0.0, f64::max);
        Budget {
            per_point,
            largest,
            available,
        }
    }

    /// Every point whose single job cannot fit, as one message per point
    /// (empty when all fit or nothing is known about the machine).
    pub fn problems(&self, plan: &Plan) -> Vec<String> {
        let Some(a) = &self.available else {
            return vec![];
        };
        plan.points
            .iter()
            .zip(&self.per_point)
            .filter(|(_, b)| **b > a.bytes)
            .map(|(p, b)| {
                let varying = plan.varying_keys();
                let label = p.label(if varying.is_empty() {
                    &["L", "phi"]
                } else {
                    &varying
                });
                format!(
                    "point {} ({label}): N = {:.3e} particles need about {} per job (the engine's \
                     estimate, about {:.0} bytes per particle), but only {} is available ({}); \
                     lower L or phi, or run on a machine with more memory",
                    p.id,
                    p.n_particles as f64,
                    human_bytes(*b),
                    *b / (p.n_particles.max(1) as f64),
                    a.amount(),
                    a.source
                )
            })
            .collect()
    }

    /// How many jobs fit in memory at once (at least 1, at most `wanted`).
    pub fn parallel(&self, wanted: usize) -> usize {
        match &self.available {
            Some(a) if self.largest > 0.0 => {
                (self.at_once(a.bytes) as usize).clamp(1, wanted.max(1))
            }
            _ => wanted.max(1),
        }
    }

    /// How many of the largest jobs fit in `bytes` together. Every job's
    /// estimate includes the process's own baseline
    /// (`engine::spec::memory::BASELINE`), but the jobs run as threads of
    /// one process, so it is counted once (until session 13 it was counted
    /// per job: jobs of 25 kB ran one at a time under `SWEEP_MEMORY=100M`).
    fn at_once(&self, bytes: f64) -> f64 {
        let baseline = engine::spec::memory::BASELINE.min(self.largest);
        let per_job = (self.largest - baseline).max(1.0);
        ((bytes - baseline) / per_job).floor().max(0.0)
    }

    /// One line for `sweep check`.
    pub fn describe(&self) -> String {
        let avail = match &self.available {
            Some(a) => {
                let n = self.at_once(a.bytes);
                format!(
                    "{} available ({}): up to {n} such {} at once",
                    a.amount(),
                    a.source,
                    if n == 1.0 { "job" } else { "jobs" }
                )
            }
            None => "available memory unknown".into(),
        };
        format!(
            "memory: the largest job needs about {}; {avail}",
            human_bytes(self.largest)
        )
    }
}

/// The budget of `plan` on this machine, or the refusal naming every job
/// that cannot fit.
pub fn check(plan: &Plan) -> Result<Budget, String> {
    let b = Budget::of(plan, available()?);
    let p = b.problems(plan);
    if p.is_empty() {
        Ok(b)
    } else {
        Err(format!(
            "not enough memory; nothing was run\n  - {}",
            p.join("\n  - ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("2G"), Some(2.0 * 1024f64.powi(3)));
        assert_eq!(parse_size("512m"), Some(512.0 * 1024f64.powi(2)));
        assert_eq!(parse_size("1000"), Some(1000.0));
        assert_eq!(parse_size("x"), None);
        assert_eq!(parse_size("-1G"), None);
        assert_eq!(parse_size("12Q"), None);
    }

    /// Jobs share one process: its baseline is counted once, not per job.
    #[test]
    fn jobs_at_once_count_the_process_baseline_once() {
        let baseline = engine::spec::memory::BASELINE;
        let budget = |available: f64| Budget {
            per_point: vec![baseline + 1e6],
            largest: baseline + 1e6,
            available: Some(Available {
                bytes: available,
                source: "test".into(),
                written: None,
            }),
        };
        // 100 MB: the baseline and 36 jobs of 1 MB, not one job of 65 MB.
        assert_eq!(budget(100e6).parallel(64), 36);
        assert_eq!(budget(100e6).parallel(8), 8);
        assert!(
            budget(100e6).describe().contains("up to 36 such jobs"),
            "{}",
            budget(100e6).describe()
        );
        // Room for one job only (or less: still one, as before).
        assert_eq!(budget(baseline + 1.5e6).parallel(8), 1);
        assert_eq!(budget(baseline).parallel(8), 1);
    }

    /// A user audit: `SWEEP_MEMORY=20G` (20 GiB) was shown as "21.5 GB"
    /// alone; and "up to 1 such jobs".
    #[test]
    fn sweep_memory_is_shown_as_written() {
        assert_eq!(size_as_written("20G").as_deref(), Some("20 GiB"));
        assert_eq!(size_as_written(" 1.5t ").as_deref(), Some("1.5 TiB"));
        assert_eq!(size_as_written("512M").as_deref(), Some("512 MiB"));
        assert_eq!(size_as_written("100000").as_deref(), Some("100000 bytes"));
        assert_eq!(size_as_written("12Q"), None);
        let a = Available {
            bytes: parse_size("20G").unwrap(),
            source: "SWEEP_MEMORY".into(),
            written: size_as_written("20G"),
        };
        assert_eq!(a.amount(), "20 GiB = 21.5 GB");
        let one = Budget {
            per_point: vec![14.9e9],
            largest: 14.9e9,
            available: Some(a),
        };
        let d = one.describe();
        assert!(
            d.ends_with("20 GiB = 21.5 GB available (SWEEP_MEMORY): up to 1 such job at once"),
            "{d}"
        );
    }

    #[test]
    fn this_machine_reports_some_memory() {
        if std::env::var_os("SWEEP_MEMORY").is_none() {
            let a = available().unwrap().expect("MemAvailable on Linux");
            assert!(a.bytes > 1e6, "{a:?}");
        }
    }
}

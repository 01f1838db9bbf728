//! `sweep status DIR`: what is done and left, and error against run time.
//!
//! For every point: finished/planned realizations, failures, CPU seconds
//! spent, and the relative standard error (stderr / |mean|) of each
//! observable at a few sample times (a quarter, half, three quarters of the
//! log-spaced grid and the last time). With `--target-error e` it also
//! prints the number of seeds needed so that every shown relative error
//! reaches e, assuming stderr ~ 1/sqrt(n): n_needed = ceil(n (err/e)^2).
//!
//! Reads only: safe while a run is going (it sees the jobs finished so far).

use crate::manifest::Manifest;
use crate::plan::Plan;
use crate::store::{mean_stderr_count, SweepDir};
use serde::Serialize;
use std::collections::BTreeSet;

#[derive(Clone, Debug, Serialize)]
pub struct ObsError {
    pub observable: String,
    /// (time, relative standard error); `None` when undefined (mean 0, n < 2).
    pub rel_err: Vec<(f64, Option<f64>)>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PointStatus {
    pub id: String,
    /// The parameters that differ between points, `k=v` (all if one point).
    pub label: String,
    pub finished: usize,
    pub planned: usize,
    pub failed: usize,
    pub cpu_seconds: f64,
    /// Measured: mean CPU seconds per finished realization x realizations left.
    pub cpu_seconds_left: Option<f64>,
    pub collisions: u64,
    pub errors: Vec<ObsError>,
    /// Seeds needed in total for the target error (if asked and defined).
    pub seeds_needed: Option<u64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct StatusReport {
    pub name: String,
    pub dir: String,
    pub finished: usize,
    pub planned: usize,
    pub failed: usize,
    /// Unfinished realizations with a checkpoint (they continue from it).
    pub checkpointed: usize,
    pub cpu_seconds: f64,
    /// Estimated CPU seconds for the unfinished realizations of points with
    /// at least one finished realization (others unknown).
    pub cpu_seconds_left: f64,
    /// Points with unfinished realizations but none finished (no measured cost yet).
    pub points_without_estimate: usize,
    pub ensemble_exists: bool,
    pub target_error: Option<f64>,
    pub points: Vec<PointStatus>,
    pub failures: Vec<String>,
}

/// Sample indices shown in the table.
fn shown_indices(n_t: usize) -> Vec<usize> {
    if n_t < 2 {
        return vec![];
    }
    let last = n_t - 1;
    let mut v: Vec<usize> = [0.25, 0.5, 0.75, 1.0]
        .iter()
        .map(|f| ((last as f64 * f).round() as usize).max(1))
        .collect();
    v.dedup();
    v
}

pub fn status(dir: &SweepDir, target: Option<f64>) -> Result<StatusReport, String> {
    let text = std::fs::read_to_string(dir.manifest_copy()).map_err(|e| {
        format!(
            "{}: {e} (is {} a sweep directory?)",
            dir.manifest_copy().display(),
            dir.root.display()
        )
    })?;
    let m = Manifest::from_json(&text)
        .map_err(|e| format!("{}: {e}", dir.manifest_copy().display()))?;
    let plan = Plan::new(&m).map_err(|e| e.to_string())?;
    let scan = dir.scan(&plan, false);
    let finished: BTreeSet<usize> = scan.finished.iter().copied().collect();

    // Parameters that vary between points label the rows.
    let varying = plan.varying_keys();
    let all: Vec<&str> = plan.points[0]
        .params
        .iter()
        .map(|(k, _)| *k)
        .filter(|k| *k != "scene")
        .collect();

    let mut points = vec![];
    for (pi, p) in plan.points.iter().enumerate() {
        let jobs: Vec<usize> = (0..plan.jobs.len())
            .filter(|&k| plan.jobs[k].point == pi)
            .collect();
        let mut recs = vec![];
        for &k in &jobs {
            if finished.contains(&k) {
                let j = &plan.jobs[k];
                if let Ok(r) =
                    crate::store::job::read_verified(&dir.job_file(&j.id), &j.id, &p.params_json)
                {
                    recs.push(r);
                }
            }
        }
        recs.sort_by_key(|r| r.seed);
        let label = p.label(if varying.is_empty() { &all } else { &varying });
        let mut errors = vec![];
        let mut needed: Option<u64> = None;
        if let Some(first) = recs.iter().max_by_key(|r| r.time.len()) {
            let idx = shown_indices(first.time.len());
            for (name, _) in &first.series {
                let rows: Vec<&[f64]> = recs
                    .iter()
                    .filter_map(|r| {
                        r.series
                            .iter()
                            .find(|(n, _)| n == name)
                            .map(|(_, v)| v.as_slice())
                    })
                    .collect();
                let (mean, se, count) = mean_stderr_count(&rows);
                let rel: Vec<(f64, Option<f64>)> = idx
                    .iter()
                    .map(|&i| {
                        let e = (i < mean.len()
                            && count[i] >= 2
                            && mean[i] != 0.0
                            && mean[i].is_finite())
                        .then(|| se[i] / mean[i].abs());
                        (first.time[i], e)
                    })
                    .collect();
                if let Some(t) = target {
                    for (_, e) in &rel {
                        if let Some(e) = e {
                            let n = ((recs.len() as f64) * (e / t).powi(2)).ceil().max(2.0) as u64;
                            needed = Some(needed.map_or(n, |m| m.max(n)));
                        }
                    }
                }
                errors.push(ObsError {
                    observable: name.clone(),
                    rel_err: rel,
                });
            }
        }
        points.push(PointStatus {
            id: p.id.clone(),
            label,
            finished: recs.len(),
            planned: jobs.len(),
            failed: jobs.iter().filter(|k| scan.failed.contains_key(k)).count(),
            cpu_seconds: recs.iter().map(|r| r.wall_seconds).sum(),
            cpu_seconds_left: (!recs.is_empty()).then(|| {
                recs.iter().map(|r| r.wall_seconds).sum::<f64>() / recs.len() as f64
                    * (jobs.len() - recs.len()) as f64
            }),
            collisions: recs.iter().map(|r| r.collisions).sum(),
            errors,
            seeds_needed: needed,
        });
    }
    Ok(StatusReport {
        name: plan.name.clone(),
        dir: dir.root.display().to_string(),
        finished: points.iter().map(|p| p.finished).sum(),
        planned: plan.jobs.len(),
        failed: scan.failed.len(),
        checkpointed: scan.checkpointed.len(),
        cpu_seconds: points.iter().map(|p| p.cpu_seconds).sum(),
        cpu_seconds_left: points.iter().filter_map(|p| p.cpu_seconds_left).sum(),
        points_without_estimate: points
            .iter()
            .filter(|p| p.cpu_seconds_left.is_none())
            .count(),
        ensemble_exists: dir.ensemble(&plan.name).exists(),
        target_error: target,
        points,
        failures: scan.failed.values().take(10).cloned().collect(),
    })
}

fn fmt_err(e: Option<f64>) -> String {
    match e {
        Some(e) => format!("{:.2}%", 100.0 * e),
        None => "-".into(),
    }
}

/// The human-readable table.
pub fn render(r: &StatusReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "sweep `{}` in {}: {}/{} realizations done, {} left{}, {} failed; CPU {} spent{}; ensemble file {}",
        r.name,
        r.dir,
        r.finished,
        r.planned,
        r.planned - r.finished,
        if r.checkpointed > 0 {
            format!(" ({} with a checkpoint)", r.checkpointed)
        } else {
            String::new()
        },
        r.failed,
        crate::cost::human_seconds(r.cpu_seconds),
        if r.finished < r.planned {
            format!(
                ", about {} CPU left{}",
                crate::cost::human_seconds(r.cpu_seconds_left),
                if r.points_without_estimate > 0 {
                    format!(" (+ {} points not started, cost unknown)", r.points_without_estimate)
                } else {
                    String::new()
                }
            )
        } else {
            String::new()
        },
        if r.ensemble_exists { "written" } else { "not yet written" }
    );
    for p in &r.points {
        let _ = writeln!(
            s,
            "\npoint {}  {}\n  done {}/{}{}  CPU {}  ({:.3e} collisions)",
            p.id,
            p.label,
            p.finished,
            p.planned,
            if p.failed > 0 {
                format!(", {} failed", p.failed)
            } else {
                String::new()
            },
            crate::cost::human_seconds(p.cpu_seconds),
            p.collisions as f64
        );
        if let Some(first) = p.errors.first() {
            let head: Vec<String> = first
                .rel_err
                .iter()
                .map(|(t, _)| format!("t={t:<10.4e}"))
                .collect();
            // As wide as the longest name, plus a space (explosions have
            // `collisions_per_active_per_R`, 27 characters).
            let w = p
                .errors
                .iter()
                .map(|o| o.observable.len() + 1)
                .fold(26, usize::max);
            let _ = writeln!(s, "  {:<w$}{}", "relative stderr", head.join("  "));
            for o in &p.errors {
                let cells: Vec<String> = o
                    .rel_err
                    .iter()
                    .map(|(_, e)| format!("{:<12}", fmt_err(*e)))
                    .collect();
                let _ = writeln!(s, "  {:<w$}{}", o.observable, cells.join("  "));
            }
        }
        if let Some(t) = r.target_error {
            match p.seeds_needed {
                Some(n) => {
                    let more = n.saturating_sub(p.finished as u64);
                    let _ = writeln!(
                        s,
                        "  target {:.2}%: about {n} seeds in total ({more} more)",
                        100.0 * t
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "  target {:.2}%: needs at least 2 finished realizations to estimate",
                        100.0 * t
                    );
                }
            }
        }
    }
    if !r.failures.is_empty() {
        let _ = writeln!(
            s,
            "\nfailures (rerun `sweep run` to retry; fix the parameters if they fail again):"
        );
        for f in &r.failures {
            let _ = writeln!(s, "  {f}");
        }
    }
    s
}

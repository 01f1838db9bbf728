//! `sweep status DIR`: what is done and left, and error against run time.
//!
//! For every point: finished/planned realizations, failures, job time
//! spent (each realization's wall time in the engine, summed: what a
//! cluster charges per core, and its CPU time on an unloaded core; on a
//! machine shared with other work it exceeds the CPU time), and the
//! relative standard error (stderr / |mean|) of each
//! observable at a few sample times (a quarter, half, three quarters of the
//! log-spaced grid and the last time). With `--target-error e` it also
//! prints the number of seeds needed so that the relative error of one
//! observable (`--observable`, default `T` where stored, else `R`) reaches e
//! at every shown time, assuming stderr ~ 1/sqrt(n):
//! n_needed = ceil(n (err/e)^2). One observable, not all: those that sit
//! near zero (a2, the kurtosis of an explosion) have huge relative errors
//! and would ask for tens of thousands of seeds.
//!
//! It also says whether the ensemble file holds every finished realization
//! (it does not after `run --no-assemble`, shards or failed jobs of an
//! extended sweep), and [`stale_warning`] lets the analysis commands say so.
//!
//! Reads only: safe while a run is going (it sees the jobs finished so far).

use crate::manifest::Manifest;
use crate::plan::Plan;
use crate::store::dir::Lock;
use crate::store::{ensemble_seeds, mean_stderr_count, SweepDir};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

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
    /// Job time (engine wall time summed over realizations; the key keeps
    /// its old name): core time on a cluster, more than the CPU time on a
    /// loaded machine.
    pub cpu_seconds: f64,
    /// Measured: mean job time per finished realization x realizations left.
    pub cpu_seconds_left: Option<f64>,
    /// For a point with none finished: the engine's work estimate (kinetic
    /// theory, `sweep check`'s) x realizations left, at the job time per
    /// unit of estimated work the sweep's finished jobs took.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_seconds_left_estimated: Option<f64>,
    pub collisions: u64,
    pub errors: Vec<ObsError>,
    /// Seeds needed in total for the target error (if asked and defined).
    pub seeds_needed: Option<u64>,
    /// Finished realizations whose series end before t_max, by reason.
    pub stopped_early: Vec<crate::run::StoppedEarly>,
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
    /// Job time spent (see [`PointStatus::cpu_seconds`]).
    pub cpu_seconds: f64,
    /// Estimated job time for the unfinished realizations of points with
    /// at least one finished realization (others unknown).
    pub cpu_seconds_left: f64,
    /// Points with unfinished realizations but none finished (no measured cost yet).
    pub points_without_estimate: usize,
    /// Their job time left by the work estimate, calibrated on the finished
    /// jobs ([`PointStatus::cpu_seconds_left_estimated`]); `None` when no
    /// job has finished.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_seconds_left_estimated: Option<f64>,
    pub ensemble_exists: bool,
    /// Realizations the ensemble file holds (`None`: no file, or unreadable).
    pub ensemble_realizations: Option<usize>,
    /// Of those, the jobs of this manifest (an edited manifest's file can
    /// hold only other points' or seeds').
    pub ensemble_of_manifest: Option<usize>,
    /// The sweep processes holding this directory's locks now, as their
    /// lock files name them (see `SweepDir::users`).
    pub in_use_by: Vec<String>,
    /// Finished realizations (job files) the ensemble file lacks (0 without a file).
    pub ensemble_missing: usize,
    /// Whether the ensemble file holds every finished realization (false
    /// also when it cannot be read; `None`: no file).
    pub ensemble_up_to_date: Option<bool>,
    /// Why the file could not be read, if it could not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ensemble_error: Option<String>,
    /// The command that brings the ensemble file up to date, when it is not.
    pub ensemble_update: Option<String>,
    /// Why `sweep run` would refuse the manifest in this directory, if it
    /// would (a manifest given with `--out` that drops results or names
    /// another sweep).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
    pub target_error: Option<f64>,
    /// The observable the seeds for the target error are estimated for.
    pub target_observable: Option<String>,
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

/// Observables tried in turn for the target error when `--observable` is
/// not given: the temperature of free cooling and aggregation, the radius of
/// an explosion.
pub const DEFAULT_TARGET_OBSERVABLES: [&str; 2] = ["T", "R"];

/// How an ensemble file compares with the finished job files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnsembleCheck {
    /// Realizations the file holds.
    pub held: usize,
    /// Of those, jobs of the plan.
    pub of_plan: usize,
    /// Finished realizations of the plan the file lacks.
    pub missing: usize,
}

/// Compares the seeds `held` per point id (from [`ensemble_seeds`]) with the
/// finished jobs (indices into `plan.jobs`).
pub fn compare_ensemble(
    plan: &Plan,
    finished: &[usize],
    held: &BTreeMap<String, Vec<u64>>,
) -> EnsembleCheck {
    // Whether the file holds job `j`'s realization.
    let holds = |j: &crate::plan::Job| {
        held.get(&plan.points[j.point].id)
            .is_some_and(|seeds| seeds.binary_search(&j.seed).is_ok())
    };
    let missing = finished.iter().filter(|&&k| !holds(&plan.jobs[k])).count();
    let of_plan = plan.jobs.iter().filter(|j| holds(j)).count();
    EnsembleCheck {
        held: held.values().map(Vec::len).sum(),
        of_plan,
        missing,
    }
}

/// A path as a shell word (quoted when it holds anything unusual).
fn shell_word(p: &Path) -> String {
    let t = p.display().to_string();
    if !t.is_empty()
        && t.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@".contains(c))
    {
        t
    } else {
        format!("'{}'", t.replace('\'', "'\\''"))
    }
}

/// The command that brings the ensemble file of `dir` up to date:
/// `sweep assemble` once every job is finished (it refuses otherwise), else
/// `sweep run`, which runs the rest and then assembles.
fn update_command(dir: &SweepDir, manifest: &Path, all_finished: bool) -> String {
    format!(
        "sweep {} {} --out {}",
        if all_finished { "assemble" } else { "run" },
        shell_word(manifest),
        shell_word(&dir.root)
    )
}

/// For `fit`, `plot`, `bck`, `collapse`, `export`: when `file` is the
/// ensemble file `DIR/<name>.h5` of a sweep directory (per
/// `DIR/manifest.json`) and `DIR/jobs/` holds finished realizations the file
/// lacks, a warning saying so and how to update it. Cheap: it plans the
/// manifest, lists `DIR/jobs/` and reads only the seeds of the file (job
/// files are written complete or not at all, so their presence is enough).
/// `None` when the file is up to date or is not a sweep directory's
/// ensemble (copied or renamed files are not guessed at).
pub fn stale_warning(file: &Path) -> Option<String> {
    let dir = SweepDir::new(file.parent()?);
    let text = std::fs::read_to_string(dir.manifest_copy()).ok()?;
    let plan = Plan::new(&Manifest::from_json(&text).ok()?).ok()?;
    if dir.ensemble(&plan.name).file_name() != file.file_name() {
        return None;
    }
    let held = ensemble_seeds(file).ok()?;
    let finished = dir.jobs_present(&plan);
    let c = compare_ensemble(&plan, &finished, &held);
    (c.missing > 0).then(|| {
        format!(
            "warning: {} is out of date: it holds {} realizations, but {} more have finished in {} \
             (`sweep status {}`); update it with `{}`",
            file.display(),
            c.held,
            c.missing,
            dir.jobs().display(),
            shell_word(&dir.root),
            update_command(&dir, &dir.manifest_copy(), finished.len() == plan.jobs.len())
        )
    })
}

/// [`stale_warning`], printed on stderr: what the analysis commands call
/// before they read `file`.
pub fn warn_if_stale(file: &Path) {
    if let Some(w) = stale_warning(file) {
        crate::errln!("{w}");
    }
}

/// What is done and left in `dir` of the plan of `manifest` (its path and
/// text: `sweep status MANIFEST --out DIR`, e.g. an extended manifest
/// before it runs), or of the copy the last run left (`DIR/manifest.json`,
/// `sweep status DIR`). Until session 13 a given manifest only located the
/// directory, and its copy was planned instead (a review's extension to 80
/// jobs showed "36/36 done").
pub fn status(
    dir: &SweepDir,
    manifest: Option<(&Path, &str)>,
    target: Option<f64>,
    observable: Option<&str>,
) -> Result<StatusReport, String> {
    let copy = dir.manifest_copy();
    let (path, text) = match manifest {
        Some((path, text)) => (path.to_path_buf(), text.to_string()),
        None => (
            copy.clone(),
            std::fs::read_to_string(&copy).map_err(|e| {
                format!(
                    "{}: {e} (is {} a sweep directory?)",
                    copy.display(),
                    dir.root.display()
                )
            })?,
        ),
    };
    let m = Manifest::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let plan = Plan::new(&m).map_err(|e| e.to_string())?;
    // A manifest that `sweep run` would refuse here (another sweep, points
    // or seeds with results dropped, a manifest.json no sweep wrote): said,
    // not counted against.
    // (For the directory's own copy only where it has no sweep.json: its
    // ensemble file may then block a run.) As before the lock: an unreadable
    // file is not a refusal here (it is reported below anyway).
    let check = dir
        .check_manifest_copy(&plan, &text)
        .and_then(|()| dir.check_compatible(&plan, Lock::NotYet));
    let refused = match (manifest, check) {
        (Some(_), Err(e)) => Some(e.to_string()),
        (None, Err(e)) if !dir.record().exists() => Some(e.to_string()),
        _ => None,
    };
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
                errors.push(ObsError {
                    observable: name.clone(),
                    rel_err: rel,
                });
            }
        }
        let mut early = crate::run::EarlyStops::default();
        for r in &recs {
            early.add(&r.stop, r.time.len());
        }
        let stopped_early = early.reports(pi, p.spec.grid().times().len()).collect();
        // An empty sum of f64 is -0.0: start from +0.0.
        let cpu: f64 = recs.iter().fold(0.0, |a, r| a + r.wall_seconds);
        points.push(PointStatus {
            id: p.id.clone(),
            label,
            finished: recs.len(),
            planned: jobs.len(),
            failed: jobs.iter().filter(|k| scan.failed.contains_key(k)).count(),
            cpu_seconds: cpu,
            cpu_seconds_left: (!recs.is_empty())
                .then(|| cpu / recs.len() as f64 * (jobs.len() - recs.len()) as f64),
            cpu_seconds_left_estimated: None,
            collisions: recs.iter().map(|r| r.collisions).sum(),
            errors,
            seeds_needed: None,
            stopped_early,
        });
    }

    // Points not started: the work estimate, at the job time per unit of
    // estimated work of the finished jobs (a review found "about 1.5 s
    // left (+ 8 points ..., cost unknown)" where 10 s were left).
    let work: Vec<f64> = plan
        .points
        .iter()
        .map(|p| crate::cost::expected_work(&p.spec))
        .collect();
    let estimated_done: f64 = points
        .iter()
        .zip(&work)
        .map(|(p, w)| w * p.finished as f64)
        .sum();
    let spent: f64 = points.iter().fold(0.0, |a, p| a + p.cpu_seconds);
    let per_work = (estimated_done > 0.0 && spent > 0.0).then(|| spent / estimated_done);
    if let Some(per_work) = per_work {
        for (p, w) in points.iter_mut().zip(&work) {
            if p.cpu_seconds_left.is_none() && p.planned > p.finished {
                p.cpu_seconds_left_estimated = Some(per_work * w * (p.planned - p.finished) as f64);
            }
        }
    }

    // The observable of the target error: as asked, else T, else R, else
    // the first one stored.
    let stored: Vec<&str> = {
        let mut v: Vec<&str> = vec![];
        for p in &points {
            for o in &p.errors {
                if !v.contains(&o.observable.as_str()) {
                    v.push(&o.observable);
                }
            }
        }
        v
    };
    let target_observable: Option<String> = match observable {
        Some(name) => {
            if !stored.is_empty() && !stored.contains(&name) {
                return Err(format!(
                    "--observable {name}: no finished realization of this sweep has it; they have: {}",
                    stored.join(", ")
                ));
            }
            Some(name.to_string())
        }
        None => DEFAULT_TARGET_OBSERVABLES
            .iter()
            .find(|n| stored.contains(n))
            .or(stored.first())
            .map(|n| n.to_string()),
    };
    if let (Some(t), Some(name)) = (target, &target_observable) {
        for p in &mut points {
            let n_r = p.finished;
            let Some(o) = p.errors.iter().find(|o| &o.observable == name) else {
                continue;
            };
            p.seeds_needed = o
                .rel_err
                .iter()
                .filter_map(|(_, e)| *e)
                .map(|e| ((n_r as f64) * (e / t).powi(2)).ceil().max(2.0) as u64)
                .max();
        }
    }

    let all_finished = scan.finished.len() == plan.jobs.len();
    let ens_path = dir.ensemble(&plan.name);
    let ensemble_exists = ens_path.exists();
    let (mut realizations, mut missing, mut up_to_date, mut ens_error) = (None, 0, None, None);
    let mut of_manifest = None;
    if ensemble_exists {
        match ensemble_seeds(&ens_path) {
            Ok(held) => {
                let c = compare_ensemble(&plan, &scan.finished, &held);
                realizations = Some(c.held);
                of_manifest = Some(c.of_plan);
                missing = c.missing;
                up_to_date = Some(c.missing == 0);
            }
            Err(e) => {
                up_to_date = Some(false);
                ens_error = Some(e.to_string());
            }
        }
    }
    Ok(StatusReport {
        name: plan.name.clone(),
        dir: dir.root.display().to_string(),
        finished: points.iter().map(|p| p.finished).sum(),
        planned: plan.jobs.len(),
        failed: scan.failed.len(),
        checkpointed: scan.checkpointed.len(),
        cpu_seconds: points.iter().fold(0.0, |a, p| a + p.cpu_seconds),
        cpu_seconds_left: points
            .iter()
            .filter_map(|p| p.cpu_seconds_left)
            .fold(0.0, |a, x| a + x),
        points_without_estimate: points
            .iter()
            .filter(|p| p.cpu_seconds_left.is_none())
            .count(),
        cpu_seconds_left_estimated: per_work.map(|_| {
            points
                .iter()
                .filter_map(|p| p.cpu_seconds_left_estimated)
                .fold(0.0, |a, x| a + x)
        }),
        ensemble_exists,
        ensemble_realizations: realizations,
        ensemble_of_manifest: of_manifest,
        in_use_by: dir.users(),
        ensemble_missing: missing,
        // Also with no file once every job is finished (shards, or
        // `--no-assemble`): `sweep assemble` writes it (an audit found the
        // command said only for a file out of date).
        ensemble_update: ((up_to_date == Some(false)
            || (!ensemble_exists && all_finished && !plan.jobs.is_empty()))
            && refused.is_none())
        .then(|| update_command(dir, &path, all_finished)),
        refused,
        ensemble_up_to_date: up_to_date,
        ensemble_error: ens_error,
        target_error: target,
        target_observable: target.and(target_observable),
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
        "sweep `{}` in {}: {}/{} realizations done, {} left{}, {} failed; job time {} spent{}; ensemble file {}",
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
        if r.finished < r.planned && r.points_without_estimate == r.points.len() {
            // Nothing finished anywhere: "about 0 s left (+ ...)" misread
            // (and no finished job to scale the work estimate by).
            ", job time left unknown until a realization finishes (`sweep check MANIFEST` \
             estimates it)"
                .to_string()
        } else if r.finished < r.planned {
            format!(
                ", about {} job time left{}",
                crate::cost::human_seconds(r.cpu_seconds_left),
                if r.points_without_estimate > 0 {
                    // Found by a review: a point whose every job had failed
                    // was called "not started".
                    let failed = r
                        .points
                        .iter()
                        .filter(|p| p.cpu_seconds_left.is_none() && p.failed > 0)
                        .count();
                    format!(
                        " (+ {} point{} with no finished realization{}, {})",
                        r.points_without_estimate,
                        if r.points_without_estimate == 1 { "" } else { "s" },
                        if failed > 0 {
                            format!(", {failed} of them with failed jobs")
                        } else {
                            String::new()
                        },
                        match r.cpu_seconds_left_estimated {
                            Some(e) if e > 0.0 => format!(
                                "about {} more by the work estimate of `sweep check`, scaled to \
                                 the finished jobs' time",
                                crate::cost::human_seconds(e)
                            ),
                            _ => "cost unknown".to_string(),
                        }
                    )
                } else {
                    String::new()
                }
            )
        } else {
            String::new()
        },
        match (r.ensemble_up_to_date, &r.ensemble_error) {
            (None, _) => "not yet written".to_string(),
            (Some(true), _) => match (r.ensemble_realizations, r.ensemble_of_manifest) {
                (Some(held), Some(ours)) if ours < held => format!(
                    "written, holding {held} realizations, {} of them not jobs of this manifest \
                     (other points or seeds: was the manifest changed?)",
                    held - ours
                ),
                _ => "written".to_string(),
            },
            (Some(false), Some(e)) => format!("unreadable ({e})"),
            (Some(false), None) => format!(
                "OUT OF DATE: it holds {} realizations and lacks {} finished ones",
                r.ensemble_realizations.unwrap_or(0),
                r.ensemble_missing
            ),
        }
    );
    for user in &r.in_use_by {
        let _ = writeln!(s, "  in use now by {user}");
    }
    if let Some(why) = &r.refused {
        let why = why.replace('\n', "\n    ");
        let _ = writeln!(s, "  `sweep run` would refuse this manifest here: {why}");
    }
    if let Some(cmd) = &r.ensemble_update {
        let _ = writeln!(
            s,
            "  update the ensemble file with `{cmd}`{}",
            if r.finished < r.planned {
                " (it runs the unfinished jobs, then assembles; `sweep assemble` needs every job finished)"
            } else {
                ""
            }
        );
    }
    if let (Some(t), Some(o)) = (r.target_error, &r.target_observable) {
        let _ = writeln!(
            s,
            "  target error {:.2}% of {o} at every time shown (choose with --observable)",
            100.0 * t
        );
    }
    for p in &r.points {
        let _ = writeln!(
            s,
            "\npoint {}  {}\n  done {}/{}{}  job time {}  ({:.3e} collisions)",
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
        for e in &p.stopped_early {
            let _ = writeln!(s, "  {}", e.describe());
        }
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
            let obs = r.target_observable.as_deref().unwrap_or("-");
            let stored = p.errors.iter().any(|o| o.observable == obs);
            match p.seeds_needed {
                Some(n) => {
                    let more = n.saturating_sub(p.finished as u64);
                    let _ = writeln!(
                        s,
                        "  target {:.2}% of {obs}: about {n} seeds in total ({more} more)",
                        100.0 * t
                    );
                }
                None if p.finished >= 2 && !stored => {
                    let _ = writeln!(
                        s,
                        "  target {:.2}% of {obs}: this point does not store {obs}",
                        100.0 * t
                    );
                }
                None if p.finished >= 2 => {
                    let _ = writeln!(
                        s,
                        "  target {:.2}% of {obs}: relative error undefined at every time shown (mean 0, or fewer than 2 realizations reach it)",
                        100.0 * t
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "  target {:.2}% of {obs}: needs at least 2 finished realizations to estimate",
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

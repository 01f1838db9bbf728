//! Executing a plan: lock the directory, skip verified finished jobs, run
//! the rest on a rayon pool, persist each result as it completes, then
//! assemble the ensemble file.
//!
//! Threads: `--jobs N` rayon workers each pull the next job (largest expected
//! cost first) and run the engine; ONE writer thread receives finished
//! results over an unbounded channel, so workers never wait on the disk,
//! writes each job file atomically (kill -9 loses at most the running
//! jobs), and drives the progress display. The ensemble is assembled from the
//! job files in plan order, seeds ascending, so it is identical for any
//! `--jobs`, any interruption and any sharding.
//!
//! `--shard i/n` runs the jobs at positions `k` of the full job list with
//! `k % n == i - 1` that are not finished, and never assembles (the Slurm
//! pattern: an array of shards, then one `sweep assemble`).

use crate::cost::{expected_collisions, scheduling_weight};
use crate::plan::{shard_of, Job, Plan};
use crate::progress::{Counters, EtaModel, JobProgress, Reporter};
use crate::provenance;
use crate::store::dir::{DirError, SweepDir};
use crate::store::{write_ensemble, JobRecord};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Which shard of a sharded run this process is: `index` in 1..=count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("--shard {s:?}: expected i/n with 1 <= i <= n, e.g. 3/8");
        let (a, b) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = a.trim().parse().map_err(|_| bad())?;
        let count: usize = b.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads (>= 1).
    pub jobs: usize,
    /// Discard existing results first.
    pub fresh: bool,
    pub shard: Option<Shard>,
    /// Assemble the ensemble at the end (never for shards).
    pub assemble: bool,
    /// Plain log lines even on a terminal.
    pub plain_progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            fresh: false,
            shard: None,
            assemble: true,
            plain_progress: false,
        }
    }
}

/// What a run did.
#[derive(Debug, Default)]
pub struct RunSummary {
    pub planned: usize,
    pub already_finished: usize,
    pub ran: usize,
    /// (job id, message) of jobs that failed in this run.
    pub failed: Vec<(String, String)>,
    /// Jobs of the plan still unfinished after this run (other shards, failures).
    pub unfinished: usize,
    pub ensemble: Option<PathBuf>,
    pub collisions: u64,
    pub cpu_seconds: f64,
    pub wall_seconds: f64,
    /// Worker threads used.
    pub workers: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Dir(#[from] DirError),
    #[error("could not start {0} worker threads: {1}")]
    Pool(usize, String),
    #[error("{0}")]
    Assemble(String),
}

/// Runs one job in the calling thread. Engine errors and panics become
/// `Err(message)`; the second value is the wall time spent in the engine.
pub fn run_job(plan: &Plan, job: &Job, counters: &Counters) -> (Result<JobRecord, String>, f64) {
    let t0 = Instant::now();
    let r = run_job_inner(plan, job, counters);
    (r, t0.elapsed().as_secs_f64())
}

fn run_job_inner(plan: &Plan, job: &Job, counters: &Counters) -> Result<JobRecord, String> {
    let p = &plan.points[job.point];
    let started = provenance::unix_now();
    let t0 = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| {
        engine::run(&p.spec, job.engine_seed, &JobProgress(counters))
    }));
    let wall = t0.elapsed().as_secs_f64();
    let real = match result {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Err(e.to_string()),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            return Err(format!("engine panicked: {msg}"));
        }
    };
    let rec = JobRecord {
        job_id: job.id.clone(),
        point_id: p.id.clone(),
        params_json: p.params_json.clone(),
        seed: job.seed,
        engine_seed: job.engine_seed,
        tool: provenance::tool_description(),
        git_commit: provenance::GIT_COMMIT.into(),
        host: provenance::host(),
        started,
        wall_seconds: wall,
        time: real.time,
        series: real
            .series
            .into_iter()
            .map(|s| (s.name, s.values))
            .collect(),
        histograms: real
            .histograms
            .into_iter()
            .map(|h| (h.name, h.edges, h.values))
            .collect(),
        n_particles: real.n_particles as u64,
        collisions: real.collisions,
        events: real.events,
        initial_collision_time: real.initial_collision_time,
        stop: format!("{:?}", real.stop),
        notes: real.notes,
        snapshots: real
            .snapshots
            .into_iter()
            .map(|sn| {
                (
                    sn.time,
                    sn.dim as u64,
                    sn.positions,
                    sn.active.into_iter().map(u8::from).collect(),
                )
            })
            .collect(),
    };
    rec.check_shapes()
        .map_err(|e| format!("engine output inconsistent: {e}"))?;
    Ok(rec)
}

enum Msg {
    Done {
        job: usize,
        result: Result<JobRecord, String>,
        seconds: f64,
    },
}

/// Runs `plan` into `dir`. The manifest must already be validated.
pub fn run(
    plan: &Plan,
    manifest_text: &str,
    dir: &SweepDir,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let t_start = Instant::now();
    let timing = std::env::var_os("SWEEP_TIMING").is_some();
    let phase = |what: &str| {
        if timing {
            eprintln!("timing: {what} at {:.4} s", t_start.elapsed().as_secs_f64());
        }
    };
    // Read-only checks first: a refused run touches nothing.
    if !opts.fresh {
        dir.check_compatible(plan)?;
    }
    dir.create()?;
    let _lock = match opts.shard {
        Some(s) => dir.lock_shard("sweep run --shard", s.index, s.count)?,
        None => dir.lock_exclusive("sweep run")?,
    };
    if opts.fresh {
        if opts.shard.is_some() {
            return Err(RunError::Assemble(
                "--fresh cannot be combined with --shard (shards share one directory)".into(),
            ));
        }
        dir.discard(Some(&plan.name))?;
    } else {
        dir.check_compatible(plan)?; // again, now that we hold the lock
    }
    phase("locked");
    dir.write_record(plan, manifest_text)?;
    phase("record written");
    // Shards of one array run concurrently: only a full run may sweep away
    // temporary files, which may belong to another shard's job in flight.
    let scan = dir.scan(plan, opts.shard.is_none());
    phase("scanned");
    for w in &scan.warnings {
        eprintln!("warning: {w}");
    }
    let mut todo: Vec<usize> = scan
        .todo
        .iter()
        .copied()
        .filter(|&k| {
            opts.shard
                .is_none_or(|s| shard_of(k, s.count) == s.index - 1)
        })
        .collect();
    // Longest first, so fewer workers idle at the end: by the cost the point
    // would have without cooling (kinetic-theory estimates of cooling gases
    // miss clustering, which can raise the real count 50-fold), then by the
    // expected collisions. Ties keep plan order (the sort is stable).
    let cost: Vec<f64> = plan
        .points
        .iter()
        .map(|p| expected_collisions(&p.spec))
        .collect();
    let weight: Vec<f64> = plan
        .points
        .iter()
        .map(|p| scheduling_weight(&p.spec))
        .collect();
    todo.sort_by(|&a, &b| {
        let (pa, pb) = (plan.jobs[a].point, plan.jobs[b].point);
        let by = |v: &[f64]| {
            v[pb]
                .partial_cmp(&v[pa])
                .unwrap_or(std::cmp::Ordering::Equal)
        };
        by(&weight).then(by(&cost))
    });

    let mut summary = RunSummary {
        planned: plan.jobs.len(),
        already_finished: scan.finished.len(),
        ..Default::default()
    };
    let workers = opts.jobs.max(1).min(todo.len().max(1));
    let counters = Counters::default();
    if !todo.is_empty() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers)
            .thread_name(|i| format!("sweep-worker-{i}"))
            .build()
            .map_err(|e| RunError::Pool(workers, e.to_string()))?;
        let (tx, rx) = mpsc::channel::<Msg>();
        let next = AtomicUsize::new(0);
        let mut left = vec![0; plan.points.len()];
        for &k in &todo {
            left[plan.jobs[k].point] += 1;
        }
        let eta = EtaModel::new(cost.clone(), left, workers);
        let mut reporter = Reporter::new(todo.len(), eta, opts.plain_progress);
        let counters_ref = &counters;
        let (ran, failed, cpu, save_err) = std::thread::scope(|scope| {
            let writer = scope.spawn(move || {
                let mut ran = 0;
                let mut failed = vec![];
                let mut cpu = 0.0;
                let mut save_err: Option<DirError> = None;
                loop {
                    match rx.recv_timeout(Duration::from_millis(500)) {
                        Ok(Msg::Done {
                            job,
                            result,
                            seconds,
                        }) => {
                            let j = &plan.jobs[job];
                            cpu += seconds;
                            match result {
                                Ok(rec) => {
                                    if let Err(e) = dir.save_job(&rec) {
                                        save_err.get_or_insert(e);
                                    }
                                    ran += 1;
                                }
                                Err(msg) => {
                                    let p = &plan.points[j.point];
                                    let text = format!(
                                        "job {} ({} seed {}): {msg}",
                                        j.id, p.params_json, j.seed
                                    );
                                    reporter.println(&format!("error: {text}"));
                                    let _ = dir.save_failure(j, &text);
                                    failed.push((j.id.clone(), msg));
                                }
                            }
                            reporter.job_done(counters_ref, j.point, seconds);
                        }
                        Err(mpsc::RecvTimeoutError::Timeout) => reporter.tick(counters_ref),
                        Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    }
                }
                reporter.finish();
                (ran, failed, cpu, save_err)
            });
            pool.scope(|s| {
                for _ in 0..workers {
                    let tx = tx.clone();
                    let (next, todo, counters) = (&next, &todo, &counters);
                    s.spawn(move |_| loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&k) = todo.get(i) else { break };
                        let (result, seconds) = run_job(plan, &plan.jobs[k], counters);
                        if tx
                            .send(Msg::Done {
                                job: k,
                                result,
                                seconds,
                            })
                            .is_err()
                        {
                            break;
                        }
                    });
                }
            });
            drop(tx);
            writer.join().expect("writer thread")
        });
        if let Some(e) = save_err {
            return Err(e.into());
        }
        summary.ran = ran;
        summary.failed = failed;
        summary.cpu_seconds = cpu;
    }
    summary.collisions = counters.collisions.load(Ordering::Relaxed);
    let finished_now = summary.already_finished + summary.ran;
    summary.unfinished = plan.jobs.len() - finished_now;

    phase("jobs done");
    if opts.assemble && opts.shard.is_none() && summary.unfinished == 0 {
        summary.ensemble = Some(assemble_locked(plan, manifest_text, dir)?);
        phase("assembled");
    }
    summary.wall_seconds = t_start.elapsed().as_secs_f64();
    summary.workers = workers;
    Ok(summary)
}

/// Assembles `DIR/<name>.h5` from the job files (caller holds the lock).
fn assemble_locked(plan: &Plan, manifest_text: &str, dir: &SweepDir) -> Result<PathBuf, RunError> {
    let records = dir.load_all(plan).map_err(|missing| {
        RunError::Assemble(format!(
            "{} of {} jobs are not finished (e.g. {}); run `sweep run` (or the remaining shards) first",
            missing.len(),
            plan.jobs.len(),
            missing.iter().take(3).cloned().collect::<Vec<_>>().join(", ")
        ))
    })?;
    let path = dir.ensemble(&plan.name);
    write_ensemble(&path, plan, manifest_text, &records)
        .map_err(|e| RunError::Assemble(e.to_string()))?;
    Ok(path)
}

/// `sweep assemble`: builds the ensemble from finished job files (e.g. after
/// a sharded run). Refuses if any job is unfinished.
pub fn assemble(plan: &Plan, manifest_text: &str, dir: &SweepDir) -> Result<PathBuf, RunError> {
    dir.check_compatible(plan)?;
    let _lock = dir.lock_exclusive("sweep assemble")?;
    dir.write_record(plan, manifest_text)?;
    assemble_locked(plan, manifest_text, dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parses() {
        assert_eq!(
            "2/5".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 5 }
        );
        assert!("0/5".parse::<Shard>().is_err());
        assert!("6/5".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
    }
}

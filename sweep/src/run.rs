//! Executing a plan: lock the directory, skip verified finished jobs, run
//! the rest on a rayon pool, persist each result as it completes, then
//! assemble the ensemble file.
//!
//! Threads: `--jobs N` rayon workers each pull the next job (largest expected
//! cost first) and run the engine; ONE writer thread receives finished
//! results over an unbounded channel, so workers never wait on the disk,
//! writes each job file atomically (kill -9 loses at most the running jobs
//! and the last 10 ms of results: the writer drains the channel in batches),
//! and drives the progress display. A job file that cannot be written (a
//! full disk, a quota) stops the run at once: the writer sets
//! [`Counters::cancel`], workers take no new job and the engine stops the
//! running ones; what was saved stays, and a rerun resumes from it (the
//! run refuses a directory it cannot write in before any work, too). The
//! ensemble is assembled from the job files (or this run's records, kept in
//! memory) in plan order, seeds ascending, so it is identical for any
//! `--jobs`, any interruption and any sharding.
//!
//! **Overhead.** The summary reports the time outside the engine two ways:
//! the share of the process's CPU time (from its start: loading, planning,
//! hashing, scanning, writing, assembly) not spent by workers inside
//! `engine::run_resumable`, per-thread CPU clocks, unaffected by other load;
//! and the share of `workers x wall time` not spent in the engine, which
//! also counts waiting (serial phases, the last jobs, a loaded machine).
//!
//! `--shard i/n` runs the jobs at positions `k` of the full job list with
//! `k % n == i - 1` that are not finished, and never assembles (the Slurm
//! pattern: an array of shards, then one `sweep assemble`).
//!
//! **Checkpoints.** With `--checkpoint-every T` each worker offers its job's
//! engine a [`CheckpointSink`] that takes a checkpoint at the first safe
//! point after T of wall time since the job (or its last checkpoint)
//! started, and writes it itself to `DIR/checkpoints/<job-id>.ckpt`
//! (atomically; other workers go on). A job that finds a valid checkpoint
//! continues from it, whether or not this run checkpoints; one that does
//! not verify is discarded with a log line and the job starts again.

use crate::cost::{expected_work, scheduling_weight};
use crate::errln;
use crate::plan::{shard_of, Job, Plan};
use crate::progress::{Counters, EtaModel, JobProgress, Reporter};
use crate::provenance;
use crate::store::checkpoint::JobCheckpoint;
use crate::store::dir::{DirError, JobLeftovers, Lock, ManifestCopy, SweepDir};
use crate::store::job::NewFiles;
use crate::store::{write_ensemble, JobRecord};
use engine::{Checkpoint, CheckpointSink, EngineError};
use std::collections::{BTreeMap, HashMap, HashSet};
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

/// A wall-time interval written `30s`, `10m`, `2h` or `1d` (decimals allowed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallTime(pub Duration);

impl std::str::FromStr for WallTime {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            format!(
                "{s:?}: expected a wall time such as 30s, 10m, 2h or 1d (0s: at every safe point)"
            )
        };
        let t = s.trim();
        let split = t.find(|c: char| c.is_ascii_alphabetic()).ok_or_else(bad)?;
        let (num, unit) = t.split_at(split);
        let x: f64 = num.trim().parse().map_err(|_| bad())?;
        let scale = match unit {
            "s" => 1.0,
            "m" | "min" => 60.0,
            "h" => 3600.0,
            "d" => 86_400.0,
            _ => return Err(bad()),
        };
        Duration::try_from_secs_f64(x * scale)
            .map(WallTime)
            .map_err(|_| bad())
    }
}

impl std::fmt::Display for WallTime {
    /// In seconds, parseable again (`sweep slurm` passes it to the tasks).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}s", self.0.as_secs_f64())
    }
}

/// Where the worker count of a run without `--jobs` comes from: the first
/// of `RAYON_NUM_THREADS` (rayon's own variable; `0` means "choose
/// automatically", as in rayon, and falls through), `SLURM_CPUS_PER_TASK`
/// (the CPUs Slurm allocated to the task) and the cores this process may
/// run on ([`std::thread::available_parallelism`]: affinity masks and
/// cgroup quotas included). `--jobs` wins over all, and then neither
/// variable is read. Results do not depend on the count (only the speed).
pub const WORKER_VARIABLES: [&str; 2] = ["RAYON_NUM_THREADS", "SLURM_CPUS_PER_TASK"];

/// The default worker count and where it came from (a name of
/// [`WORKER_VARIABLES`], or [`FROM_CORES`]); `Err` names a variable whose value
/// is not a whole number of at least 1, with the value and the remedy.
pub fn default_workers() -> Result<(usize, &'static str), String> {
    default_workers_from(|name| std::env::var_os(name))
}

/// [`default_workers`] with the environment given as a lookup.
pub fn default_workers_from(
    var: impl Fn(&str) -> Option<std::ffi::OsString>,
) -> Result<(usize, &'static str), String> {
    for name in WORKER_VARIABLES {
        let Some(raw) = var(name) else { continue };
        let text = raw.to_string_lossy();
        let value = text.trim();
        if value.is_empty() {
            // `VAR=` in a job script or a shell: unset, as for rayon.
            continue;
        }
        match value.parse::<usize>() {
            Ok(0) if name == "RAYON_NUM_THREADS" => continue,
            Ok(n) if n >= 1 => return Ok((n, name)),
            _ => {
                return Err(format!(
                    "{name} = {text:?}: the worker threads of a run without --jobs must be a whole number \
                     of at least 1{}; set it so, unset it, or give --jobs N",
                    if name == "RAYON_NUM_THREADS" {
                        " (0: choose automatically)"
                    } else {
                        ""
                    }
                ))
            }
        }
    }
    Ok((cores(), FROM_CORES))
}

/// What [`default_workers`] says the count came from when no variable set
/// it: the cores of [`cores`].
pub const FROM_CORES: &str = "cores";

/// The cores this process may run on ([`std::thread::available_parallelism`]:
/// affinity masks and cgroup quotas included; 1 if unknown).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads (>= 1; default: [`default_workers`], or the cores
    /// where a variable is unusable: the binary refuses that first).
    pub jobs: usize,
    /// Discard existing results first.
    pub fresh: bool,
    pub shard: Option<Shard>,
    /// Assemble the ensemble at the end (never for shards).
    pub assemble: bool,
    /// Plain log lines even on a terminal.
    pub plain_progress: bool,
    /// Take a checkpoint of a running job at most this often (wall time).
    pub checkpoint_every: Option<Duration>,
    /// When the process started working on the run (before reading the
    /// manifest), for the overhead accounting; None: when `run` is called.
    pub started: Option<Instant>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            jobs: default_workers().map_or_else(|_| cores(), |(n, _)| n),
            fresh: false,
            shard: None,
            assemble: true,
            plain_progress: false,
            checkpoint_every: None,
            started: None,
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
    /// Wall seconds of the jobs in the engine (checkpoint writing excluded).
    pub cpu_seconds: f64,
    /// CPU seconds of the workers' threads in the engine (same exclusion).
    pub engine_cpu_seconds: f64,
    /// CPU seconds of the whole process when the run ended (all threads,
    /// from process start: loading, planning, writing, assembly included).
    pub process_cpu_seconds: f64,
    /// Wall seconds workers spent writing checkpoints (not in `cpu_seconds`).
    pub checkpoint_seconds: f64,
    /// Checkpoints written.
    pub checkpoints: u64,
    /// Jobs that continued from a checkpoint.
    pub resumed: usize,
    /// Wall seconds from `RunOptions::started` to the end of the run.
    pub wall_seconds: f64,
    /// Worker threads used.
    pub workers: usize,
    /// Realizations of this run whose series end before t_max, by point
    /// and reason (a point keeps only the samples all its seeds reached).
    pub stopped_early: Vec<StoppedEarly>,
}

/// Realizations of one point that ended before t_max for one reason.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct StoppedEarly {
    /// Index into `Plan::points`.
    pub point: usize,
    /// The engine's `StopReason` (`FrontReachedBoundary`, ...).
    pub stop: String,
    pub realizations: usize,
    /// Fewest and most samples those realizations reached.
    pub samples: (usize, usize),
    /// Samples of the point's time grid.
    pub of: usize,
}

impl StoppedEarly {
    /// "3 realizations ended early (FrontReachedBoundary): ...", with what
    /// it means for the point's series and the remedy.
    pub fn describe(&self) -> String {
        let (lo, hi) = self.samples;
        let at = if lo == hi {
            format!("sample {lo}")
        } else {
            format!("samples {lo}-{hi}")
        };
        let remedy = match self.stop.as_str() {
            "FrontReachedBoundary" => {
                "the front reached the periodic boundary; raise L or lower t_max"
            }
            "AggregateSpansBox" => "an aggregate grew to half the box; raise L or lower t_max",
            "CollisionLimit" => "max_collisions was reached; raise it or lower t_max",
            _ => "see the file's notes",
        };
        format!(
            "{} realization{} ended early ({}): the series end at {at} of the {} (t = 0 included), and the \
             point keeps only the samples every seed reached ({remedy})",
            self.realizations,
            if self.realizations == 1 { "" } else { "s" },
            self.stop,
            self.of
        )
    }
}

/// Stops after which a realization's series are shorter than the grid
/// (`SingleParticle` repeats its final state to t_max: complete).
fn ends_early(stop: &str) -> bool {
    !matches!(stop, "Completed" | "SingleParticle")
}

/// The realizations of one point that ended early, counted by reason with
/// the fewest and most samples they reached (for `run` and `status`).
#[derive(Debug, Default)]
pub struct EarlyStops(BTreeMap<String, (usize, usize, usize)>);

impl EarlyStops {
    /// Counts a realization that stopped with `stop` after `samples`
    /// samples, if that is early.
    pub fn add(&mut self, stop: &str, samples: usize) {
        if ends_early(stop) {
            let e = self
                .0
                .entry(stop.to_string())
                .or_insert((0, samples, samples));
            *e = (e.0 + 1, e.1.min(samples), e.2.max(samples));
        }
    }

    /// One report per reason for the point at `point` of a plan, whose
    /// grid has `of` samples.
    pub fn reports(self, point: usize, of: usize) -> impl Iterator<Item = StoppedEarly> {
        self.0
            .into_iter()
            .map(move |(stop, (realizations, lo, hi))| StoppedEarly {
                point,
                stop,
                realizations,
                samples: (lo, hi),
                of,
            })
    }
}

impl RunSummary {
    /// Share of the process's CPU time spent outside the engine: start-up,
    /// planning, hashing, scanning, writing job files, progress, assembly
    /// (`1 - engine_cpu_seconds / process_cpu_seconds`). Robust to other
    /// load on the machine.
    pub fn cpu_outside_engine(&self) -> f64 {
        outside(self.engine_cpu_seconds, self.process_cpu_seconds)
    }

    /// Share of the workers' wall time not spent in the engine
    /// (`1 - cpu_seconds / (workers x wall_seconds)`): the CPU outside it,
    /// plus waiting (serial phases, the last jobs, other processes' load).
    pub fn wall_outside_engine(&self) -> f64 {
        outside(self.cpu_seconds, self.workers as f64 * self.wall_seconds)
    }
}

fn outside(engine: f64, total: f64) -> f64 {
    if total > 0.0 {
        (1.0 - engine / total).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Dir(#[from] DirError),
    #[error("could not start {0} worker threads: {1}")]
    Pool(usize, String),
    #[error("{0}")]
    Assemble(String),
    /// A job file could not be written, so the run stopped: what was saved
    /// and lost, and that a rerun resumes.
    #[error("{0}")]
    Saving(String),
}

/// What running one job in this process produced.
pub struct JobOutcome {
    pub result: Result<JobRecord, String>,
    /// Wall and thread CPU seconds in the engine (checkpoint writing excluded).
    pub engine_seconds: f64,
    pub engine_cpu_seconds: f64,
    /// Wall seconds spent writing checkpoints, and how many were written.
    pub checkpoint_seconds: f64,
    pub checkpoints: u64,
    /// Whether the job continued from a checkpoint.
    pub resumed: bool,
}

/// Where and how often a job checkpoints; `log` takes lines for the user.
pub struct Checkpointing<'a> {
    pub dir: &'a SweepDir,
    pub every: Option<Duration>,
    /// Ids of the jobs that had a checkpoint file when the run started
    /// (the others are not looked up).
    pub existing: &'a HashSet<String>,
    pub log: &'a dyn Fn(String),
}

/// Writes a job's checkpoints once `every` has passed since the segment
/// started or the last checkpoint was written.
struct FileSink<'a> {
    cfg: &'a Checkpointing<'a>,
    job: &'a Job,
    params_json: &'a str,
    /// When the first segment started (Unix seconds) and the wall time of
    /// the earlier segments (up to their last checkpoints).
    started: f64,
    prior_wall: f64,
    /// This process's segment number (1 unless resumed).
    segment: u64,
    segment_start: Instant,
    /// When the segment started or the last checkpoint was written.
    last: Instant,
    /// Wall and thread CPU seconds spent writing checkpoints, and how many
    /// were written.
    seconds: f64,
    cpu_seconds: f64,
    written: u64,
    /// A write failed (said once).
    failed: bool,
}

impl CheckpointSink for FileSink<'_> {
    fn due(&mut self) -> bool {
        self.cfg.every.is_some_and(|d| self.last.elapsed() >= d)
    }

    fn save(&mut self, checkpoint: Checkpoint) {
        let (t0, cpu0) = (Instant::now(), provenance::thread_cpu_seconds());
        let c = JobCheckpoint {
            job_id: self.job.id.clone(),
            params_json: self.params_json.to_string(),
            engine_seed: self.job.engine_seed,
            tool: provenance::tool_description(),
            git_commit: provenance::GIT_COMMIT.into(),
            started: self.started,
            wall_seconds: self.prior_wall + self.segment_start.elapsed().as_secs_f64(),
            segment: self.segment,
            engine: checkpoint.into_bytes(),
        };
        match self.cfg.dir.save_checkpoint(&c) {
            Ok(()) => self.written += 1,
            Err(e) if !self.failed => {
                self.failed = true;
                (self.cfg.log)(format!(
                    "warning: job {}: could not write its checkpoint ({:#}); it goes on without",
                    self.job.id,
                    anyhow::Error::from(e)
                ));
            }
            Err(_) => {}
        }
        self.last = Instant::now();
        self.seconds += t0.elapsed().as_secs_f64();
        self.cpu_seconds += provenance::thread_cpu_seconds() - cpu0;
    }
}

/// The checkpoint a job continues from, if it has a valid one; an invalid
/// one is removed with a log line.
fn resume_point(
    plan: &Plan,
    job: &Job,
    cfg: &Checkpointing,
) -> Option<(JobCheckpoint, Checkpoint)> {
    if !cfg.existing.contains(&job.id) {
        return None;
    }
    let p = &plan.points[job.point];
    let checked = cfg
        .dir
        .load_checkpoint(job, &p.params_json)?
        .and_then(|mut c| {
            let engine =
                Checkpoint::from_bytes(std::mem::take(&mut c.engine)).map_err(|e| e.to_string())?;
            if !engine.belongs_to(&p.spec, job.engine_seed) {
                return Err("taken by a run of other parameters or another seed".into());
            }
            Ok((c, engine))
        });
    match checked {
        Ok((c, engine)) => {
            if c.git_commit != provenance::GIT_COMMIT {
                (cfg.log)(format!(
                    "warning: the checkpoint of job {} was written by another build ({}); results \
                     from different builds may differ",
                    job.id, c.tool
                ));
            }
            (cfg.log)(format!(
                "job {} continues from its checkpoint at t = {:.6e} of {} (segment {})",
                job.id,
                engine.time(),
                p.spec.grid().t_max,
                c.segment + 1
            ));
            Some((c, engine))
        }
        Err(why) => {
            discard_checkpoint(cfg, job, &why);
            None
        }
    }
}

fn discard_checkpoint(cfg: &Checkpointing, job: &Job, why: &str) {
    (cfg.log)(format!(
        "checkpoint {} discarded ({why}); job {} starts again from t = 0",
        cfg.dir.checkpoint_file(&job.id).display(),
        job.id
    ));
    cfg.dir.remove_checkpoint(&job.id);
}

/// Why a job produced no record.
enum JobError {
    /// The checkpoint verified but the engine could not restore it.
    Checkpoint(String),
    Failed(String),
}

/// Runs one job in the calling thread, from its checkpoint if it has a
/// valid one. Engine errors and panics become `Err(message)`.
pub fn run_job(plan: &Plan, job: &Job, counters: &Counters, cfg: &Checkpointing) -> JobOutcome {
    let mut resume = resume_point(plan, job, cfg);
    loop {
        // The engine takes its checkpoint (and frees it once restored).
        let (prior, checkpoint) = resume.take().unzip();
        let mut sink = FileSink {
            cfg,
            job,
            params_json: &plan.points[job.point].params_json,
            started: prior
                .as_ref()
                .map_or_else(provenance::unix_now, |c| c.started),
            prior_wall: prior.as_ref().map_or(0.0, |c| c.wall_seconds),
            segment: prior.as_ref().map_or(1, |c| c.segment + 1),
            segment_start: Instant::now(),
            last: Instant::now(),
            seconds: 0.0,
            cpu_seconds: 0.0,
            written: 0,
            failed: false,
        };
        let cpu0 = provenance::thread_cpu_seconds();
        let result = run_job_inner(plan, job, counters, checkpoint, &mut sink);
        let cpu = provenance::thread_cpu_seconds() - cpu0;
        let wall = sink.segment_start.elapsed().as_secs_f64();
        let result = match result {
            Err(JobError::Checkpoint(why)) if prior.is_some() => {
                discard_checkpoint(cfg, job, &why);
                continue;
            }
            Err(JobError::Checkpoint(msg) | JobError::Failed(msg)) => Err(msg),
            Ok(mut rec) => {
                rec.started = sink.started;
                rec.wall_seconds = sink.prior_wall + wall;
                rec.segments = sink.segment;
                Ok(rec)
            }
        };
        return JobOutcome {
            result,
            engine_seconds: wall - sink.seconds,
            engine_cpu_seconds: cpu - sink.cpu_seconds,
            checkpoint_seconds: sink.seconds,
            checkpoints: sink.written,
            resumed: prior.is_some(),
        };
    }
}

fn run_job_inner(
    plan: &Plan,
    job: &Job,
    counters: &Counters,
    resume: Option<Checkpoint>,
    sink: &mut FileSink,
) -> Result<JobRecord, JobError> {
    let p = &plan.points[job.point];
    let result = catch_unwind(AssertUnwindSafe(|| {
        engine::run_resumable(
            &p.spec,
            job.engine_seed,
            &JobProgress(counters),
            resume,
            sink,
        )
    }));
    let real = match result {
        Ok(Ok(r)) => r,
        Ok(Err(EngineError::Checkpoint(why))) => return Err(JobError::Checkpoint(why)),
        Ok(Err(e)) => return Err(JobError::Failed(e.to_string())),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            return Err(JobError::Failed(format!("engine panicked: {msg}")));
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
        started: 0.0,      // set by run_job (the first segment's start)
        wall_seconds: 0.0, // set by run_job (all segments)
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
        finished: provenance::unix_now(),
        segments: 1, // set by run_job
    };
    rec.check_shapes()
        .map_err(|e| JobError::Failed(format!("engine output inconsistent: {e}")))?;
    Ok(rec)
}

enum Msg {
    Done {
        job: usize,
        outcome: Box<JobOutcome>,
    },
    /// A line for the user (checkpoint resumed or discarded).
    Log(String),
}

/// Records the writer keeps for the assembly (instead of reading the job
/// files back) up to this many bytes of series, histograms and snapshots.
const KEEP_FOR_ASSEMBLY_BYTES: usize = 256 << 20;

/// What the writer thread counted.
#[derive(Default)]
struct Tally {
    ran: usize,
    failed: Vec<(String, String)>,
    /// Records of this run by job index, for the assembly, and their size.
    kept: HashMap<usize, JobRecord>,
    kept_bytes: usize,
    engine_seconds: f64,
    engine_cpu_seconds: f64,
    checkpoint_seconds: f64,
    checkpoints: u64,
    resumed: usize,
    /// By point: realizations that ended early.
    stopped_early: BTreeMap<usize, EarlyStops>,
    /// The first job file that could not be written, and the ids of the
    /// jobs whose results were lost so (the run stops at the first).
    save_err: Option<DirError>,
    lost: Vec<String>,
}

/// The one thread that saves results and drives the progress display.
struct Writer<'a> {
    plan: &'a Plan,
    dir: &'a SweepDir,
    /// `DIR/jobs/`, open for writing job files.
    job_files: NewFiles,
    reporter: &'a mut Reporter,
    counters: &'a Counters,
    /// Jobs with a failure file from an earlier run (removed on success).
    failed_before: &'a BTreeMap<usize, String>,
    /// Keep records for the assembly.
    keep: bool,
    timing: bool,
    t: Tally,
}

/// The writer handles what arrived, then naps this long (or until woken at
/// the end): one wake-up per batch rather than one per job, so tiny jobs do
/// not cost a context switch each on a machine whose cores all run workers.
/// A kill loses at most this much of finished results beyond the running jobs.
const WRITER_NAP: Duration = Duration::from_millis(10);
/// Progress refresh when nothing finishes.
const TICK: Duration = Duration::from_millis(500);

impl Writer<'_> {
    fn run(mut self, rx: mpsc::Receiver<Msg>) -> Tally {
        let mut last_tick = Instant::now();
        'outer: loop {
            loop {
                match rx.try_recv() {
                    Ok(msg) => self.handle(msg),
                    Err(mpsc::TryRecvError::Empty) => break,
                    Err(mpsc::TryRecvError::Disconnected) => break 'outer,
                }
            }
            if last_tick.elapsed() >= TICK {
                self.reporter.tick(self.counters);
                last_tick = Instant::now();
            }
            std::thread::park_timeout(WRITER_NAP);
        }
        self.reporter.finish();
        if self.timing {
            errln!(
                "timing: writer thread CPU {:.4} s",
                provenance::thread_cpu_seconds()
            );
        }
        self.t
    }

    fn handle(&mut self, msg: Msg) {
        let Msg::Done { job, outcome } = msg else {
            if let Msg::Log(line) = msg {
                self.reporter.println(&line);
            }
            return;
        };
        if outcome.result.is_err() && self.counters.cancel.load(Ordering::Relaxed) {
            // Cancelled (or failing as the run stops): not run, rerun later.
            return;
        }
        let plan = self.plan;
        let j = &plan.jobs[job];
        let t = &mut self.t;
        t.engine_seconds += outcome.engine_seconds;
        t.engine_cpu_seconds += outcome.engine_cpu_seconds;
        t.checkpoint_seconds += outcome.checkpoint_seconds;
        t.checkpoints += outcome.checkpoints;
        t.resumed += usize::from(outcome.resumed);
        let ok = outcome.result.is_ok();
        match outcome.result {
            Ok(rec) => {
                let clear = JobLeftovers {
                    failure: self.failed_before.contains_key(&job),
                    checkpoint: outcome.resumed || outcome.checkpoints > 0,
                };
                if let Err(e) = self.dir.save_job_clearing(&self.job_files, &rec, clear) {
                    self.stop_after_failed_save(&rec.job_id, e);
                }
                let t = &mut self.t;
                t.ran += 1;
                t.stopped_early
                    .entry(j.point)
                    .or_default()
                    .add(&rec.stop, rec.time.len());
                let bytes = rec.data_bytes();
                if self.keep && t.kept_bytes + bytes <= KEEP_FOR_ASSEMBLY_BYTES {
                    t.kept_bytes += bytes;
                    t.kept.insert(job, rec);
                }
            }
            Err(msg) => {
                let p = &plan.points[j.point];
                let text = format!("job {} ({} seed {}): {msg}", j.id, p.params_json, j.seed);
                self.reporter.println(&format!("error: {text}"));
                let _ = self.dir.save_failure(j, &text);
                t.failed.push((j.id.clone(), msg));
            }
        }
        self.reporter
            .job_done(self.counters, j.point, outcome.engine_seconds, ok);
    }

    /// A job file could not be written (disk full, quota): the others
    /// would most likely be lost too, so the run stops at once, through
    /// the cancellation the workers and the engine watch.
    fn stop_after_failed_save(&mut self, job_id: &str, e: DirError) {
        if self.t.save_err.is_none() {
            self.counters.cancel.store(true, Ordering::Relaxed);
            self.reporter.println(&format!(
                "error: {}; stopping the run (the running jobs are cancelled)",
                with_causes(&e)
            ));
            self.t.save_err = Some(e);
        }
        self.t.lost.push(job_id.to_string());
    }
}

/// The error of a run stopped because a job file could not be written
/// (`e`): what was saved and lost, and that a rerun resumes.
fn saving_failed(
    dir: &SweepDir,
    e: &DirError,
    t: &Tally,
    already: usize,
    not_run: usize,
) -> RunError {
    let saved = t.ran - t.lost.len();
    let lost = match t.lost.as_slice() {
        [one] => format!("the result of job {one} was lost"),
        more => format!(
            "the results of {} jobs were lost ({})",
            more.len(),
            more.join(", ")
        ),
    };
    let already = match already {
        0 => String::new(),
        n => format!(" ({n} were already finished)"),
    };
    RunError::Saving(format!(
        "{}; the run stopped there: {saved} {} of this run finished and {} saved in {}{already}, {lost}, \
         and {not_run} {} not run. Fix the cause (a full disk, a quota, permissions) and rerun the same \
         command: it resumes from the saved job files",
        with_causes(e),
        if saved == 1 { "job" } else { "jobs" },
        if saved == 1 { "was" } else { "were" },
        dir.jobs().display(),
        if not_run == 1 { "was" } else { "were" },
    ))
}

/// The warning about files `--fresh` left in the sweep's subdirectories
/// (not written by a sweep, so not its to delete).
fn foreign_left(files: &[PathBuf]) -> String {
    let shown: Vec<String> = files
        .iter()
        .take(5)
        .map(|f| f.display().to_string())
        .collect();
    format!(
        "--fresh kept {} {} that no sweep writes: {}{}; move {} away if {} not belong there",
        files.len(),
        if files.len() == 1 { "file" } else { "files" },
        shown.join(", "),
        if files.len() > 5 { ", ..." } else { "" },
        if files.len() == 1 { "it" } else { "them" },
        if files.len() == 1 {
            "it does"
        } else {
            "they do"
        },
    )
}

/// `e` and its causes, as `Error: {:#}` prints them ("path: OS error").
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(&format!(": {c}"));
        cause = c.source();
    }
    text
}

/// Runs `plan` into `dir`. The manifest must already be validated.
pub fn run(
    plan: &Plan,
    manifest_text: &str,
    dir: &SweepDir,
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let t_start = opts.started.unwrap_or_else(Instant::now);
    let timing = std::env::var_os("SWEEP_TIMING").is_some();
    let phase = |what: &str| {
        if timing {
            errln!(
                "timing: {what} at {:.4} s (process CPU {:.4} s)",
                t_start.elapsed().as_secs_f64(),
                provenance::process_cpu_seconds()
            );
        }
    };
    phase("planned");
    // Read-only checks first: a refused run touches nothing.
    dir.check_manifest_copy(plan, manifest_text)?;
    if !opts.fresh {
        dir.check_compatible(plan, Lock::NotYet)?;
    }
    dir.create()?;
    dir.check_writable()?;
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
        let foreign = dir.discard(Some(&plan.name))?;
        if !foreign.is_empty() {
            errln!("warning: {}", foreign_left(&foreign));
        }
    } else {
        dir.check_compatible(plan, Lock::Held)?; // again, now that we hold the lock
    }
    phase("locked");
    // A shard may be an array task of an older submission (see ManifestCopy).
    let copy = match opts.shard {
        Some(_) => ManifestCopy::UnlessCovered,
        None => ManifestCopy::Replace,
    };
    dir.write_record(plan, manifest_text, copy)?;
    phase("record written");
    // Shards of one array run concurrently: only a full run may sweep away
    // temporary files, which may belong to another shard's job in flight.
    let scan = dir.scan(plan, opts.shard.is_none());
    phase("scanned");
    for w in &scan.warnings {
        errln!("warning: {w}");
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
    // expected work. Ties keep plan order (the sort is stable).
    let cost: Vec<f64> = plan.points.iter().map(|p| expected_work(&p.spec)).collect();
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
    let assembling = opts.assemble && opts.shard.is_none();
    let mut kept = HashMap::new();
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
        let failed_before = &scan.failed;
        let existing: HashSet<String> = scan
            .checkpointed
            .iter()
            .map(|&k| plan.jobs[k].id.clone())
            .collect();
        let keep = assembling;
        let job_files = dir.job_files()?;
        let mut tally = std::thread::scope(|scope| {
            let writer = Writer {
                plan,
                dir,
                job_files,
                reporter: &mut reporter,
                counters: counters_ref,
                failed_before,
                keep,
                timing,
                t: Tally::default(),
            };
            let writer = std::thread::Builder::new()
                .name("sweep-writer".into())
                .spawn_scoped(scope, move || writer.run(rx))
                .expect("writer thread starts");
            pool.scope(|s| {
                for _ in 0..workers {
                    let tx = tx.clone();
                    let (next, todo, counters, existing) = (&next, &todo, &counters, &existing);
                    s.spawn(move |_| {
                        let log = |line: String| {
                            let _ = tx.send(Msg::Log(line));
                        };
                        let cfg = Checkpointing {
                            dir,
                            every: opts.checkpoint_every,
                            existing,
                            log: &log,
                        };
                        let cpu0 = provenance::thread_cpu_seconds();
                        while !counters.cancel.load(Ordering::Relaxed) {
                            let i = next.fetch_add(1, Ordering::Relaxed);
                            let Some(&k) = todo.get(i) else { break };
                            let outcome = run_job(plan, &plan.jobs[k], counters, &cfg);
                            let outcome = Box::new(outcome);
                            if tx.send(Msg::Done { job: k, outcome }).is_err() {
                                break;
                            }
                        }
                        if timing {
                            errln!(
                                "timing: worker thread CPU {:.4} s",
                                provenance::thread_cpu_seconds() - cpu0
                            );
                        }
                    });
                }
            });
            drop(tx);
            writer.thread().unpark(); // it need not wait out its nap
            writer.join().expect("writer thread")
        });
        if let Some(e) = tally.save_err.take() {
            let not_run = todo.len() - tally.ran - tally.failed.len();
            return Err(saving_failed(dir, &e, &tally, scan.finished.len(), not_run));
        }
        summary.ran = tally.ran;
        summary.failed = tally.failed;
        summary.cpu_seconds = tally.engine_seconds;
        summary.engine_cpu_seconds = tally.engine_cpu_seconds;
        kept = std::mem::take(&mut tally.kept);
        summary.checkpoint_seconds = tally.checkpoint_seconds;
        summary.checkpoints = tally.checkpoints;
        summary.resumed = tally.resumed;
        summary.stopped_early = tally
            .stopped_early
            .into_iter()
            .flat_map(|(point, e)| e.reports(point, plan.points[point].spec.grid().times().len()))
            .collect();
    }
    summary.collisions = counters.collisions.load(Ordering::Relaxed);
    let finished_now = summary.already_finished + summary.ran;
    summary.unfinished = plan.jobs.len() - finished_now;

    phase("jobs done");
    if assembling && summary.unfinished == 0 {
        summary.ensemble = Some(assemble_locked(plan, manifest_text, dir, kept)?);
        phase("assembled");
    }
    summary.wall_seconds = t_start.elapsed().as_secs_f64();
    summary.process_cpu_seconds = provenance::process_cpu_seconds();
    summary.workers = workers;
    Ok(summary)
}

/// Assembles `DIR/<name>.h5` from the job files, or the records in `known`
/// (by job index) where given (caller holds the lock).
fn assemble_locked(
    plan: &Plan,
    manifest_text: &str,
    dir: &SweepDir,
    known: HashMap<usize, JobRecord>,
) -> Result<PathBuf, RunError> {
    let records = dir.load_all(plan, known).map_err(|missing| {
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
    if !dir.root.is_dir() {
        // Found: "/x/.lock: No such file or directory" was all it said.
        return Err(RunError::Assemble(format!(
            "{} does not exist: nothing of this sweep was run there (give the --out of `sweep run`, or run it first)",
            dir.root.display()
        )));
    }
    dir.check_manifest_copy(plan, manifest_text)?;
    dir.check_compatible(plan, Lock::NotYet)?;
    let _lock = dir.lock_exclusive("sweep assemble")?;
    // Again under the lock, like `run`: the ensemble file (or the record)
    // may have changed since, and before the lock one that cannot be read
    // was let pass.
    dir.check_compatible(plan, Lock::Held)?;
    dir.write_record(plan, manifest_text, ManifestCopy::UnlessCovered)?;
    assemble_locked(plan, manifest_text, dir, HashMap::new())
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

    #[test]
    fn wall_time_parses_and_prints_back() {
        for (text, secs) in [
            ("30s", 30.0),
            ("10m", 600.0),
            ("2h", 7200.0),
            ("1.5d", 129_600.0),
            ("0s", 0.0),
        ] {
            let w: WallTime = text.parse().unwrap();
            assert_eq!(w.0.as_secs_f64(), secs, "{text}");
            assert_eq!(w.to_string().parse::<WallTime>().unwrap(), w);
        }
        for bad in ["10", "m", "-1s", "5 weeks", "nans"] {
            let e = bad.parse::<WallTime>().unwrap_err();
            assert!(e.contains("30s, 10m, 2h"), "{bad}: {e}");
        }
    }

    #[test]
    fn overhead_shares() {
        let s = RunSummary {
            cpu_seconds: 1.8,
            engine_cpu_seconds: 1.9,
            process_cpu_seconds: 2.0,
            wall_seconds: 1.0,
            workers: 2,
            ..Default::default()
        };
        assert!((s.cpu_outside_engine() - 0.05).abs() < 1e-12);
        assert!((s.wall_outside_engine() - 0.1).abs() < 1e-12);
        assert_eq!(RunSummary::default().cpu_outside_engine(), 0.0);
    }
}

#[cfg(test)]
mod worker_tests {
    use super::default_workers_from;
    use std::ffi::OsString;

    fn with(vars: &[(&str, &str)]) -> Result<(usize, &'static str), String> {
        let vars: Vec<(String, OsString)> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), OsString::from(v)))
            .collect();
        default_workers_from(|name| vars.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone()))
    }

    #[test]
    fn rayon_then_slurm_then_cores() {
        let cores = super::cores();
        assert_eq!(with(&[]), Ok((cores, super::FROM_CORES)));
        assert_eq!(
            with(&[("RAYON_NUM_THREADS", " 3 ")]),
            Ok((3, "RAYON_NUM_THREADS"))
        );
        assert_eq!(
            with(&[("RAYON_NUM_THREADS", "2"), ("SLURM_CPUS_PER_TASK", "8")]),
            Ok((2, "RAYON_NUM_THREADS"))
        );
        assert_eq!(
            with(&[("RAYON_NUM_THREADS", "0"), ("SLURM_CPUS_PER_TASK", "8")]),
            Ok((8, "SLURM_CPUS_PER_TASK"))
        );
        assert_eq!(
            with(&[("RAYON_NUM_THREADS", "0")]),
            Ok((cores, super::FROM_CORES))
        );
        // An empty value is an unset one (rayon ignores it too).
        assert_eq!(
            with(&[("RAYON_NUM_THREADS", ""), ("SLURM_CPUS_PER_TASK", " ")]),
            Ok((cores, super::FROM_CORES))
        );
        let e = with(&[("RAYON_NUM_THREADS", "-2"), ("SLURM_CPUS_PER_TASK", "8")]).unwrap_err();
        assert!(e.starts_with("RAYON_NUM_THREADS = \"-2\": "), "{e}");
        let e = with(&[("SLURM_CPUS_PER_TASK", "0")]).unwrap_err();
        assert!(
            e.starts_with("SLURM_CPUS_PER_TASK = \"0\": ") && !e.contains("(0:"),
            "{e}"
        );
    }
}

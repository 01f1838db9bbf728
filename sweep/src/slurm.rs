//! `sweep slurm`: run a sweep on a Slurm cluster as job arrays, then assemble.
//!
//! One invocation is one **submission** (`001`, `002`, ...). It plans the
//! manifest, scans `DIR/jobs/` for the unfinished jobs, and groups them into
//! array tasks of at most `--pack` jobs each:
//!
//! ```text
//! DIR/slurm/submissions.json           every submission: shard count, arrays, job ids
//! DIR/slurm/array-<sub>-<c>.sbatch     array job c of a submission (split at --max-array-size)
//! DIR/slurm/assemble-<sub>.sbatch      `sweep assemble`, submitted with --dependency=afterany:<arrays>
//! DIR/slurm/tasks/<sub>/manifest.json  the manifest frozen at submission time
//! DIR/slurm/tasks/<sub>/<shard>.txt    the job ids shard <shard> owns (for status and audits)
//! DIR/slurm/logs/<A>_<a>.out           output of array task a of array job A
//! DIR/slurm/logs/assemble-<sub>-<j>.out output of the assembly job
//! ```
//!
//! It also writes the directory's record (`DIR/sweep.json`,
//! `DIR/manifest.json`) as `sweep run` does, so `sweep status DIR` works
//! while every task is still queued. Tasks and assemblies write the
//! manifest copy only if it does not already plan more than theirs, so a
//! task of an older submission starting late does not put its smaller plan
//! back.
//!
//! **How tasks know their jobs.** Array task `a` runs
//! `sweep run FROZEN_MANIFEST --out DIR --shard s/n --no-assemble` with the
//! shard `s` looked up in a table written into the script. The runner's
//! `--shard s/n` takes the jobs at positions `k` of the full, deterministic
//! job list with `k % n == s - 1` that are unfinished. At submission `n` is
//! chosen (see [`choose_shards`]) so that every shard holds at most `--pack`
//! of the jobs unfinished *now*; only non-empty shards become array tasks.
//! Because the task plans the **frozen copy** of the manifest, the job list,
//! and hence the assignment, is exactly the one computed at submission even
//! if the user edits the manifest afterwards; the jobs a task runs are its
//! listed jobs minus those finished since (never anything else). Shards of
//! one submission are disjoint by construction, and jobs owned by tasks of
//! earlier submissions that are still pending or running (per `squeue`) are
//! left out of a new submission, so two tasks never compute the same job.
//!
//! **Throttle.** `--array-limit K` becomes `%K` on every array job; when
//! the tasks are split over several array jobs (`--max-array-size`), array
//! job `c` is submitted with `--dependency=afterany:<array job c-1>`, so the
//! limit holds for the whole submission.
//!
//! **Assembly.** `afterany` rather than `afterok`: after a failed or
//! cancelled task the assembly job still runs (and, with jobs missing, says
//! so in its log) instead of pending forever with `DependencyNeverSatisfied`.
//! A resubmission (`sweep slurm ... --submit` again) covers only the missing
//! jobs and supersedes a still-pending assembly job of an earlier submission.
//!
//! **Files already there.** A submission writes no file that exists: its
//! number is the first after the recorded ones none of whose files exist
//! (see `new_submission_id`: a deleted `submissions.json` restarted the
//! numbering at 001 over the scripts and task lists of the first
//! submission, found by an audit), and each file is created with `O_EXCL`
//! (`write_new`), refusing with its name what appeared meanwhile. Of the
//! files under `DIR/slurm/` only `submissions.json` is replaced, after it
//! was read as a record of submissions (one that is not is refused), and
//! `.lock` is only flocked. The tasks' logs
//! (`logs/<A>_<a>.out`) are named by Slurm's job ids and written by Slurm,
//! which truncates an existing one: they are safe as long as the cluster
//! does not hand out a job id again (it does after its state is reset).
//!
//! **The cluster view** ([`status_lines`]) joins `submissions.json`, the
//! task job lists, `DIR/jobs/` and the task logs (plus `squeue` when
//! available): which task owns what, what finished, what failed and why.

use crate::errln;
use crate::manifest::Manifest;
use crate::plan::{shard_of, Plan};
use crate::store::dir::Lock;
use crate::store::SweepDir;
use anyhow::{bail, Context, Result};
use fs2::FileExt;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Format identifier of `DIR/slurm/submissions.json`.
pub const SUBMISSIONS_FORMAT: &str = "granular-sweep/slurm/1";

/// Slurm's default `MaxArraySize` (array indices 0..=1000).
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// `sweep slurm`: write (and with `--submit`, submit) Slurm array jobs for the unfinished jobs of a manifest.
#[derive(clap::Args, Debug, Clone)]
pub struct SlurmArgs {
    /// The sweep manifest (JSON).
    pub manifest: PathBuf,
    /// Output directory shared by the cluster nodes (default: results/<name>/).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Submit with `sbatch` (otherwise only write the scripts and print the commands).
    #[arg(long)]
    pub submit: bool,
    /// Slurm partition (`sbatch --partition`).
    #[arg(long)]
    pub partition: Option<String>,
    /// Wall-time limit per array task, e.g. 02:00:00 or 1-12:00:00 (`sbatch --time`).
    #[arg(long, value_name = "HH:MM:SS")]
    pub time: Option<String>,
    /// CPUs per array task; also the task's `sweep run --jobs` (>= 1).
    #[arg(long, default_value_t = 1, value_name = "C", allow_negative_numbers = true,
          value_parser = crate::args::at_least::<usize>(1, "CPUs per array task"))]
    pub cpus_per_task: usize,
    /// Memory per task node share, e.g. 4G (`sbatch --mem`).
    #[arg(long, value_name = "M")]
    pub mem: Option<String>,
    /// Run at most K array tasks at once (the `%K` throttle).
    #[arg(long, value_name = "K", allow_negative_numbers = true,
          value_parser = crate::args::at_least::<usize>(1, "array tasks at once"))]
    pub array_limit: Option<usize>,
    /// Split arrays with more than M tasks into several array jobs
    /// (default: the cluster's MaxArraySize from `scontrol show config`, else 1001).
    #[arg(long, value_name = "M", allow_negative_numbers = true,
          value_parser = crate::args::at_least::<usize>(1, "array tasks per array job"))]
    pub max_array_size: Option<usize>,
    /// Jobs (point, seed) per array task (>= 1).
    #[arg(long, default_value_t = 1, value_name = "S", allow_negative_numbers = true,
          value_parser = crate::args::at_least::<usize>(1, "jobs per array task"))]
    pub pack: usize,
    /// Passed to the tasks' `sweep run`: checkpoint running jobs at most this
    /// often (e.g. 30m), so a task cut off by `--time` loses little when resubmitted.
    #[arg(long, value_name = "TIME", allow_hyphen_values = true)]
    pub checkpoint_every: Option<crate::run::WallTime>,
    /// Extra sbatch option, written as an `#SBATCH` line in every script (repeatable),
    /// e.g. --sbatch-arg=--account=proj42.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// The `sweep` binary the tasks run (default: this executable).
    #[arg(long, value_name = "PATH", hide = true)]
    pub sweep_bin: Option<PathBuf>,
}

/// `DIR/slurm/submissions.json`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Submissions {
    pub format: String,
    pub submissions: Vec<Submission>,
    /// Ids of submissions whose files are under `DIR/slurm/` but which this
    /// file does not list (it was deleted or replaced), already warned about
    /// by a later submission: warned once, not at every submission after.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unlisted: Vec<String>,
}

/// One `sweep slurm` invocation.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Submission {
    /// `001`, `002`, ...
    pub id: String,
    /// RFC 3339 time of writing.
    pub created: String,
    /// The manifest as given (absolute) and its frozen copy the tasks run.
    pub manifest: String,
    pub frozen_manifest: String,
    /// `n` of the tasks' `--shard s/n`.
    pub shard_count: usize,
    pub pack: usize,
    /// Jobs this submission covers (unfinished and not owned by active tasks when written).
    pub jobs: usize,
    /// Whether sbatch was run (false: scripts only).
    pub submitted: bool,
    pub arrays: Vec<ArrayJob>,
    pub assemble: Option<AssembleJob>,
}

/// One array job of a submission: array task `a` runs shard `shards[a]`.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct ArrayJob {
    pub script: String,
    pub job_id: Option<String>,
    pub shards: Vec<usize>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct AssembleJob {
    pub script: String,
    pub job_id: Option<String>,
    /// Set when a later submission cancelled this (still pending) assembly job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub superseded_by: Option<String>,
}

/// Paths under `DIR/slurm/`.
struct SlurmDir {
    root: PathBuf,
}

impl SlurmDir {
    fn new(out: &Path) -> Self {
        Self {
            root: out.join("slurm"),
        }
    }
    fn submissions(&self) -> PathBuf {
        self.root.join("submissions.json")
    }
    fn logs(&self) -> PathBuf {
        self.root.join("logs")
    }
    fn tasks(&self, sub: &str) -> PathBuf {
        self.root.join("tasks").join(sub)
    }
    fn task_list(&self, sub: &str, shard: usize) -> PathBuf {
        self.tasks(sub).join(format!("{shard}.txt"))
    }
    fn task_log(&self, array_job: &str, task: usize) -> PathBuf {
        self.logs().join(format!("{array_job}_{task}.out"))
    }
}

/// Reads `submissions.json` (empty when absent).
pub fn read_submissions(out: &Path) -> Result<Submissions> {
    let p = SlurmDir::new(out).submissions();
    match fs::read_to_string(&p) {
        Ok(s) => serde_json::from_str(&s).with_context(|| {
            format!(
                "{} is not a record of `sweep slurm` submissions (format {SUBMISSIONS_FORMAT}); \
                 restore it, or move it away (a new submission then takes the first number \
                 whose files are not in {})",
                p.display(),
                p.parent().unwrap_or(Path::new(".")).display()
            )
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Submissions {
            format: SUBMISSIONS_FORMAT.into(),
            ..Default::default()
        }),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", p.display())),
    }
}

fn write_submissions(out: &Path, s: &Submissions) -> Result<()> {
    let p = SlurmDir::new(out).submissions();
    let tmp = p.with_extension(format!("json.tmp-{}", std::process::id()));
    fs::write(&tmp, serde_json::to_string_pretty(s)?)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    fs::rename(&tmp, &p).with_context(|| format!("cannot write {}", p.display()))
}

/// Submission ids that files under `DIR/slurm/` belong to, recorded in
/// `submissions.json` or not: `array-<sub>-<c>.sbatch`,
/// `assemble-<sub>.sbatch`, `tasks/<sub>` and `logs/assemble-<sub>-<j>.out`.
/// (The tasks' logs `logs/<A>_<a>.out` are named by Slurm's job ids.)
fn submissions_on_disk(sd: &SlurmDir) -> BTreeSet<String> {
    let names = crate::store::dir::listing;
    let mut ids = BTreeSet::new();
    for n in names(&sd.root) {
        if let Some(sub) = n.strip_prefix("array-").and_then(|r| r.split_once('-')) {
            ids.insert(sub.0.to_string());
        } else if let Some(sub) = n
            .strip_prefix("assemble-")
            .and_then(|r| r.strip_suffix(".sbatch"))
        {
            ids.insert(sub.to_string());
        }
    }
    ids.extend(names(&sd.root.join("tasks")));
    for n in names(&sd.logs()) {
        if let Some((sub, _)) = n.strip_prefix("assemble-").and_then(|r| r.rsplit_once('-')) {
            ids.insert(sub.to_string());
        }
    }
    // Submission ids are numbers; `array-notes.txt` is not a script.
    ids.retain(|id| !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()));
    ids
}

/// The id of a new submission: the first number after those recorded in
/// `subs` none of whose files exist under `DIR/slurm/` (see
/// [`submissions_on_disk`]), so that a submission never writes over the
/// scripts, task lists or logs of another, even when `submissions.json`
/// was deleted and numbering would start again at 001 (found by an
/// audit), or over a user's file at one of its names. Also returns the
/// ids of files on disk that `subs` neither records nor lists as
/// [`Submissions::unlisted`] (the ones not yet warned about).
fn new_submission_id(subs: &Submissions, sd: &SlurmDir) -> (String, Vec<String>) {
    let recorded: BTreeSet<&str> = subs
        .submissions
        .iter()
        .map(|s| s.id.as_str())
        .chain(subs.unlisted.iter().map(String::as_str))
        .collect();
    let on_disk = submissions_on_disk(sd);
    let mut next = subs
        .submissions
        .iter()
        .filter_map(|s| s.id.parse::<usize>().ok())
        .max()
        .unwrap_or(0)
        + 1;
    while on_disk.contains(&format!("{next:03}")) {
        next += 1;
    }
    let unrecorded = on_disk
        .into_iter()
        .filter(|id| !recorded.contains(id.as_str()))
        .collect();
    (format!("{next:03}"), unrecorded)
}

/// Writes a file of the new submission, which must not exist: it is
/// created with `O_EXCL`, so that `sweep slurm` never replaces a file it
/// did not decide to write just now ([`new_submission_id`] picks a number
/// whose files are absent; this catches what appears meanwhile).
fn write_new(path: &Path, contents: &str) -> Result<()> {
    use std::io::Write as _;
    let mut f = match fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
    {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => bail!(
            "{} already exists, and `sweep slurm` does not replace files it did not write just now; \
             nothing was submitted. Move it away and run `sweep slurm` again",
            path.display()
        ),
        Err(e) => return Err(e).with_context(|| format!("cannot write {}", path.display())),
    };
    f.write_all(contents.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Reads a job list file: one job id per line; blank lines and `#` comments ignored.
pub fn read_job_list(path: &Path) -> Result<Vec<String>> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(String::from)
        .collect())
}

/// Positions in `plan.jobs` of the listed job ids (for a `sweep run --job-list FILE`);
/// an id that is not in the plan is an error naming it.
pub fn select_jobs(plan: &Plan, ids: &[String]) -> Result<Vec<usize>> {
    let index: BTreeMap<&str, usize> = plan
        .jobs
        .iter()
        .enumerate()
        .map(|(k, j)| (j.id.as_str(), k))
        .collect();
    let mut out = vec![];
    let mut unknown = vec![];
    for id in ids {
        match index.get(id.as_str()) {
            Some(&k) => out.push(k),
            None => unknown.push(id.as_str()),
        }
    }
    if !unknown.is_empty() {
        bail!(
            "{} job id(s) of the list are not in the manifest's plan (e.g. {}); was the manifest changed?",
            unknown.len(),
            unknown[..unknown.len().min(3)].join(", ")
        );
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Groups unfinished job positions into shards of the runner's `--shard s/n`
/// (position `k` belongs to shard `k % n + 1`), choosing `n` so that no
/// shard holds more than `pack` of `todo` and as few shards as possible are
/// non-empty. `forbidden` are shard counts not to use (those of still-active
/// submissions, whose per-shard locks would collide). Returns `n` and the
/// non-empty shards (1-based index, positions ascending), in shard order.
///
/// `n = ceil(|todo| / pack)` is optimal and is what a fresh sweep gets; after
/// failures the missing jobs can cluster in few residues, so larger `n` are
/// tried (bounded work), and `n > max(todo)` always works (one job per shard).
pub fn choose_shards(
    todo: &[usize],
    pack: usize,
    forbidden: &BTreeSet<usize>,
) -> (usize, Vec<(usize, Vec<usize>)>) {
    let pack = pack.max(1);
    if todo.is_empty() {
        return (1, vec![]);
    }
    let max_pos = *todo.iter().max().expect("non-empty");
    let lower = todo.len().div_ceil(pack);
    let mut best: Option<(usize, usize)> = None; // (tasks, n)
    let mut work = 0usize;
    const BUDGET: usize = 20_000_000;
    let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
    for n in lower.. {
        if forbidden.contains(&n) {
            continue;
        }
        if n > max_pos {
            // Every shard holds at most one job: always valid, never better later.
            if best.is_none() {
                best = Some((todo.len(), n));
            }
            break;
        }
        counts.clear();
        for &k in todo {
            *counts.entry(shard_of(k, n)).or_default() += 1;
        }
        work += todo.len();
        if counts.values().all(|&c| c <= pack) {
            let tasks = counts.len();
            if best.is_none_or(|(t, _)| tasks < t) {
                best = Some((tasks, n));
            }
            if tasks == lower {
                break;
            }
        }
        if work > BUDGET && best.is_some() {
            break;
        }
    }
    let (_, n) = best.expect("a valid shard count exists");
    let mut shards: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &k in todo {
        shards.entry(shard_of(k, n) + 1).or_default().push(k);
    }
    let mut v: Vec<(usize, Vec<usize>)> = shards.into_iter().collect();
    for (_, ks) in &mut v {
        ks.sort_unstable();
    }
    (n, v)
}

/// Validates a Slurm time limit: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`.
fn check_time(t: &str) -> Result<()> {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let parts: Vec<&str> = rest.split(':').collect();
    let ok = days.is_none_or(digits)
        && parts.iter().all(|p| digits(p))
        && (1..=3).contains(&parts.len());
    if !ok {
        bail!("--time {t:?}: expected HH:MM:SS (or Slurm's MM, MM:SS, D-HH, D-HH:MM, D-HH:MM:SS), e.g. 02:00:00");
    }
    Ok(())
}

fn check_mem(m: &str) -> Result<()> {
    let num = m.trim_end_matches(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't']);
    if num.is_empty() || !num.bytes().all(|b| b.is_ascii_digit()) || m.len() - num.len() > 1 {
        bail!("--mem {m:?}: expected a size like 500M or 4G (sbatch --mem)");
    }
    Ok(())
}

/// Single-quotes `s` for bash.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn absolute(p: &Path) -> Result<PathBuf> {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()?.join(p)
    };
    // Normalise `.` and `..` lexically (the directory may not exist yet).
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    Ok(out)
}

/// The cluster's MaxArraySize, if `scontrol` answers.
fn cluster_max_array_size() -> Option<usize> {
    let out = Command::new("scontrol")
        .args(["show", "config"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    String::from_utf8_lossy(&out.stdout).lines().find_map(|l| {
        let (k, v) = l.split_once('=')?;
        (k.trim() == "MaxArraySize")
            .then(|| v.trim().parse().ok())
            .flatten()
    })
}

/// Live state of our jobs from `squeue`: `(job id, array task index or None)` -> state.
/// None when squeue is not available.
fn squeue_states() -> Option<BTreeMap<(String, Option<usize>), String>> {
    let out = Command::new("squeue")
        .args(["-h", "-r", "-o", "%F|%K|%A|%T"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let mut m = BTreeMap::new();
    for l in String::from_utf8_lossy(&out.stdout).lines() {
        let f: Vec<&str> = l.trim().split('|').collect();
        if f.len() != 4 {
            continue;
        }
        let state = f[3].to_string();
        match f[1].parse::<usize>() {
            Ok(task) => {
                m.insert((f[0].to_string(), Some(task)), state);
            }
            Err(_) => {
                m.insert((f[2].to_string(), None), state);
            }
        }
    }
    Some(m)
}

/// Options shared by every script of a submission.
struct Common<'a> {
    args: &'a SlurmArgs,
    name: &'a str,
    out: &'a Path,
    sweep: &'a Path,
    frozen: &'a Path,
}

fn header(c: &Common, job_name: &str, output: &Path, cpus: usize) -> String {
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(s, "#SBATCH --job-name={job_name}");
    let _ = writeln!(s, "#SBATCH --output={}", output.display());
    let _ = writeln!(s, "#SBATCH --chdir={}", c.out.display());
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={cpus}");
    if let Some(p) = &c.args.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    if let Some(t) = &c.args.time {
        let _ = writeln!(s, "#SBATCH --time={t}");
    }
    if let Some(m) = &c.args.mem {
        let _ = writeln!(s, "#SBATCH --mem={m}");
    }
    for a in &c.args.sbatch_args {
        let _ = writeln!(s, "#SBATCH {a}");
    }
    s
}

/// The script of array job `chunk` of submission `sub`: task `a` runs shard `shards[a]` of `n`.
fn array_script(c: &Common, sub: &str, chunk: usize, shards: &[usize], n: usize) -> String {
    let logs = SlurmDir::new(c.out).logs();
    let mut s = header(
        c,
        &format!("sweep-{}", c.name),
        &logs.join("%A_%a.out"),
        c.args.cpus_per_task,
    );
    let last = shards.len() - 1;
    let _ = match c.args.array_limit {
        Some(k) => writeln!(s, "#SBATCH --array=0-{last}%{k}"),
        None => writeln!(s, "#SBATCH --array=0-{last}"),
    };
    let _ = writeln!(
        s,
        "# granular-sweep: submission {sub}, array job {chunk}; written by `sweep slurm`.\n\
         # Array task a runs shard SHARDS[a] of {n} of the jobs unfinished at submission\n\
         # (the job ids are listed in {}/<shard>.txt).",
        SlurmDir::new(c.out).tasks(sub).display()
    );
    s.push_str("set -u\n");
    let _ = writeln!(
        s,
        "SHARDS=({})",
        shards
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    );
    let _ = writeln!(s, "SHARD=${{SHARDS[$SLURM_ARRAY_TASK_ID]}}");
    let _ = writeln!(
        s,
        "echo \"sweep-slurm: submission {sub} array {chunk} task $SLURM_ARRAY_TASK_ID \
         (job ${{SLURM_ARRAY_JOB_ID}}_$SLURM_ARRAY_TASK_ID) shard $SHARD/{n} on $(hostname) at $(date -u +%Y-%m-%dT%H:%M:%SZ)\""
    );
    let _ = writeln!(
        s,
        "{} run {} --out {} --shard \"$SHARD/{n}\" --no-assemble --jobs \"${{SLURM_CPUS_PER_TASK:-{}}}\" --plain{}",
        sh(&c.sweep.display().to_string()),
        sh(&c.frozen.display().to_string()),
        sh(&c.out.display().to_string()),
        c.args.cpus_per_task,
        c.args
            .checkpoint_every
            .map(|t| format!(" --checkpoint-every {t}"))
            .unwrap_or_default()
    );
    s.push_str("rc=$?\necho \"sweep-slurm: exit $rc\"\nexit $rc\n");
    s
}

fn assemble_script(c: &Common, sub: &str) -> String {
    let logs = SlurmDir::new(c.out).logs();
    let mut s = header(
        c,
        &format!("sweep-{}-assemble", c.name),
        &logs.join(format!("assemble-{sub}-%j.out")),
        1,
    );
    let _ = writeln!(
        s,
        "# granular-sweep: assembles {}/{}.h5 after submission {sub} (submitted with --dependency=afterany:<arrays>).",
        c.out.display(),
        c.name
    );
    s.push_str("set -u\n");
    let _ = writeln!(
        s,
        "echo \"sweep-slurm: assemble submission {sub} (job $SLURM_JOB_ID) on $(hostname) at $(date -u +%Y-%m-%dT%H:%M:%SZ)\""
    );
    let _ = writeln!(
        s,
        "{} assemble {} --out {}",
        sh(&c.sweep.display().to_string()),
        sh(&c.frozen.display().to_string()),
        sh(&c.out.display().to_string())
    );
    s.push_str("rc=$?\necho \"sweep-slurm: exit $rc\"\nexit $rc\n");
    s
}

/// Runs `sbatch --parsable [extra] SCRIPT` and returns the job id.
fn sbatch(script: &Path, extra: &[String]) -> Result<String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(extra)
        .arg(script)
        .output()
        .with_context(|| {
            "cannot run sbatch (is Slurm installed and SLURM_CONF set? without --submit, `sweep slurm` only writes the scripts)"
        })?;
    if !out.status.success() {
        bail!(
            "sbatch {} failed: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text
        .trim()
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        bail!(
            "sbatch {} printed {:?}, not a job id",
            script.display(),
            text.trim()
        );
    }
    Ok(id)
}

fn is_active(state: &str) -> bool {
    !matches!(
        state,
        "COMPLETED"
            | "CANCELLED"
            | "FAILED"
            | "TIMEOUT"
            | "NODE_FAIL"
            | "PREEMPTED"
            | "OUT_OF_MEMORY"
            | "BOOT_FAIL"
            | "DEADLINE"
    )
}

/// The sbatch options the scripts write themselves, or that have a flag of
/// their own, by long and short name, with what to use instead: given again
/// through `--sbatch-arg`, one of two `#SBATCH` lines would silently win.
/// (`--dependency` is not among them: the scripts never write it, and it
/// holds an array behind another job.)
const RESERVED_SBATCH: &[(&str, &str, &str)] = &[
    (
        "--array",
        "-a",
        "use --pack, --array-limit and --max-array-size",
    ),
    ("--job-name", "-J", "named sweep-<manifest name>"),
    ("--output", "-o", "logs go to DIR/slurm/logs"),
    ("--chdir", "-D", "tasks run in DIR"),
    ("--ntasks", "-n", "one task per array element"),
    ("--cpus-per-task", "-c", "use --cpus-per-task"),
    ("--partition", "-p", "use --partition"),
    ("--time", "-t", "use --time"),
    ("--mem", "", "use --mem"),
];

/// `(option, what to use instead)` when `arg` sets an option of
/// [`RESERVED_SBATCH`]: its long name, an abbreviation of it (sbatch, like
/// getopt_long, accepts unambiguous prefixes), or its short name, with the
/// value after `=`, a space or (short) nothing.
fn reserved_sbatch_option(arg: &str) -> Option<(&'static str, &'static str)> {
    let arg = arg.trim_start();
    let name = arg.split(['=', ' ', '\t']).next().unwrap_or(arg);
    RESERVED_SBATCH.iter().find_map(|&(long, short, instead)| {
        let hit = if name.starts_with("--") {
            // An exact name, or a prefix of one (at least "--" and 2 letters).
            name == long || (name.len() >= 4 && long.starts_with(name))
        } else {
            !short.is_empty() && name.starts_with(short)
        };
        hit.then_some((long, instead))
    })
}

/// `sweep slurm`: writes the scripts of a new submission for the unfinished
/// jobs of the manifest and, with `--submit`, submits them.
pub fn run(args: &SlurmArgs) -> Result<()> {
    if args.pack == 0 {
        bail!("--pack 0: give at least 1 job per array task");
    }
    if args.cpus_per_task == 0 {
        bail!("--cpus-per-task 0: give at least 1");
    }
    if args.array_limit == Some(0) {
        bail!("--array-limit 0: give at least 1 (the %K throttle)");
    }
    if args.max_array_size == Some(0) {
        bail!("--max-array-size 0: give at least 1");
    }
    for a in &args.sbatch_args {
        if let Some((opt, instead)) = reserved_sbatch_option(a) {
            bail!("--sbatch-arg {a:?}: `sweep slurm` writes {opt} itself ({instead})");
        }
    }
    if let Some(t) = &args.time {
        check_time(t)?;
    }
    if let Some(m) = &args.mem {
        check_mem(m)?;
    }
    let manifest = absolute(&args.manifest)?;
    let text = fs::read_to_string(&manifest)
        .with_context(|| format!("cannot read manifest {}", manifest.display()))?;
    let m =
        Manifest::from_json(&text).with_context(|| format!("manifest {}", manifest.display()))?;
    let plan = Plan::new(&m).with_context(|| format!("manifest {}", manifest.display()))?;
    for w in &plan.warnings {
        errln!("warning: {w}");
    }
    let out = absolute(
        &args
            .out
            .clone()
            .unwrap_or_else(|| Path::new("results").join(&plan.name)),
    )?;
    let out_text = out.display().to_string();
    if out_text.contains(|c: char| c.is_whitespace() || c == '%') {
        bail!("--out {out_text:?}: Slurm output paths cannot contain whitespace or '%'; choose another directory");
    }
    let sweep_bin = match &args.sweep_bin {
        Some(p) => absolute(p)?,
        None => std::env::current_exe().context("cannot find the path of the sweep binary")?,
    };
    let dir = SweepDir::new(&out);
    dir.check_manifest_copy(&plan, &text)?;
    dir.check_compatible(&plan, Lock::NotYet)?;

    let sd = SlurmDir::new(&out);
    fs::create_dir_all(sd.logs())
        .with_context(|| format!("cannot create {}", sd.logs().display()))?;
    // Held only with flock and never written or truncated (unlike
    // `DIR/.lock`), so a file of this name keeps what it holds.
    let lock_path = sd.root.join(".lock");
    let lock = fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .with_context(|| format!("cannot open {}", lock_path.display()))?;
    if FileExt::try_lock_exclusive(&lock).is_err() {
        bail!(
            "another `sweep slurm` is writing a submission in {}; wait for it",
            sd.root.display()
        );
    }

    let mut subs = read_submissions(&out)?;
    // Jobs owned by tasks of earlier submissions that are still queued or running.
    let live = squeue_states();
    let mut owned: BTreeSet<String> = BTreeSet::new();
    let mut forbidden: BTreeSet<usize> = BTreeSet::new();
    let mut active_arrays: Vec<String> = vec![];
    let mut pending_assembly: Vec<(usize, String)> = vec![];
    let mut running_assembly: Vec<String> = vec![];
    match &live {
        Some(live) => {
            for (si, s) in subs.submissions.iter().enumerate() {
                for a in &s.arrays {
                    let Some(id) = &a.job_id else { continue };
                    let mut any = false;
                    for (t, &shard) in a.shards.iter().enumerate() {
                        if live
                            .get(&(id.clone(), Some(t)))
                            .is_some_and(|st| is_active(st))
                        {
                            any = true;
                            if let Ok(ids) = read_job_list(&sd.task_list(&s.id, shard)) {
                                owned.extend(ids);
                            }
                        }
                    }
                    if any {
                        forbidden.insert(s.shard_count);
                        active_arrays.push(id.clone());
                    }
                }
                if let Some(AssembleJob {
                    job_id: Some(id), ..
                }) = &s.assemble
                {
                    match live.get(&(id.clone(), None)).map(String::as_str) {
                        Some("PENDING") => pending_assembly.push((si, id.clone())),
                        Some(st) if is_active(st) => running_assembly.push(id.clone()),
                        _ => {}
                    }
                }
            }
        }
        None => {
            if subs.submissions.iter().any(|s| s.submitted) {
                errln!(
                    "warning: squeue is not available, so tasks of earlier submissions that may still be \
                     queued or running cannot be excluded"
                );
            }
        }
    }

    let scan = dir.scan(&plan, false);
    for w in scan.warnings.iter().take(5) {
        errln!("warning: {w}");
    }
    let todo: Vec<usize> = scan
        .todo
        .iter()
        .copied()
        .filter(|&k| !owned.contains(&plan.jobs[k].id))
        .collect();
    let n_owned = scan.todo.len() - todo.len();
    if todo.is_empty() {
        if n_owned > 0 {
            errln!(
                "sweep slurm: nothing to submit: the {n_owned} unfinished jobs all belong to tasks still \
                 queued or running (array jobs {}); see `sweep status {}`",
                active_arrays.join(", "),
                out.display()
            );
        } else {
            errln!(
                "sweep slurm: all {} jobs are finished; nothing to submit. Assemble with: {} assemble {} --out {}",
                plan.jobs.len(),
                sweep_bin.display(),
                manifest.display(),
                out.display()
            );
        }
        return Ok(());
    }

    // The record `sweep run` writes (DIR/sweep.json, DIR/manifest.json), so
    // that `sweep status DIR` works while every task is still queued. Under
    // the directory's shared lock: beside running shards, never beside a
    // full run or an assembly. While one of those holds the directory the
    // record is left to the tasks (each writes it when it starts), and the
    // submission goes on: a running assembly is waited for below.
    dir.create()?;
    match dir.lock_shared() {
        Ok(_dir_lock) => {
            dir.check_compatible(&plan, Lock::Held)?; // again, now that we hold the lock
            dir.write_record(&plan, &text, crate::store::dir::ManifestCopy::Replace)?;
        }
        Err(crate::store::dir::DirError::Locked { dir, holder }) => errln!(
            "sweep slurm: {dir} is held by another sweep process ({holder}); the tasks will write its \
             record when they start, so `sweep status` shows this submission's plan from then on"
        ),
        Err(e) => return Err(e.into()),
    }

    let (n, shards) = choose_shards(&todo, args.pack, &forbidden);
    let max_array = args
        .max_array_size
        .or_else(cluster_max_array_size)
        .unwrap_or_else(|| {
            // Said when it matters: arrays that sbatch would refuse (an audit
            // found the fallback silent).
            if args.submit && shards.len() > DEFAULT_MAX_ARRAY_SIZE {
                errln!(
                    "sweep slurm: `scontrol show config` gave no MaxArraySize; arrays are split at \
                     Slurm's default {DEFAULT_MAX_ARRAY_SIZE} tasks (set --max-array-size N if your \
                     cluster differs)"
                );
            }
            DEFAULT_MAX_ARRAY_SIZE
        });
    let (sub_id, unrecorded) = new_submission_id(&subs, &sd);
    subs.unlisted.extend(unrecorded.iter().cloned());
    if !unrecorded.is_empty() {
        errln!(
            "warning: {} holds files of submission(s) {} that {} does not list (was it deleted or \
             replaced?); they are kept, this is submission {sub_id}, and tasks of those submissions \
             that may still be queued or running cannot be excluded",
            sd.root.display(),
            unrecorded.join(", "),
            sd.submissions().display()
        );
    }
    let tasks_dir = sd.tasks(&sub_id);
    let tasks_root = sd.root.join("tasks");
    fs::create_dir_all(&tasks_root)
        .with_context(|| format!("cannot create {}", tasks_root.display()))?;
    match fs::create_dir(&tasks_dir) {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => bail!(
            "{} already exists, and `sweep slurm` does not write into a submission's directory it did \
             not create just now; nothing was submitted. Move it away and run `sweep slurm` again",
            tasks_dir.display()
        ),
        r => r.with_context(|| format!("cannot create {}", tasks_dir.display()))?,
    }
    let frozen = tasks_dir.join("manifest.json");
    write_new(&frozen, &text)?;
    for (shard, ks) in &shards {
        let mut t = format!(
            "# submission {sub_id}, shard {shard}/{n}: jobs of `sweep run --shard {shard}/{n}` unfinished at submission\n"
        );
        for &k in ks {
            t.push_str(&plan.jobs[k].id);
            t.push('\n');
        }
        write_new(&sd.task_list(&sub_id, *shard), &t)?;
    }
    let common = Common {
        args,
        name: &plan.name,
        out: &out,
        sweep: &sweep_bin,
        frozen: &frozen,
    };
    let shard_ids: Vec<usize> = shards.iter().map(|(s, _)| *s).collect();
    let mut sub = Submission {
        id: sub_id.clone(),
        created: crate::provenance::rfc3339(crate::provenance::unix_now()),
        manifest: manifest.display().to_string(),
        frozen_manifest: frozen.display().to_string(),
        shard_count: n,
        pack: args.pack,
        jobs: todo.len(),
        submitted: false,
        arrays: vec![],
        assemble: None,
    };
    for (c, chunk) in shard_ids.chunks(max_array).enumerate() {
        let script = sd.root.join(format!("array-{sub_id}-{c}.sbatch"));
        write_new(&script, &array_script(&common, &sub_id, c, chunk, n))?;
        sub.arrays.push(ArrayJob {
            script: script.display().to_string(),
            job_id: None,
            shards: chunk.to_vec(),
        });
    }
    let asm = sd.root.join(format!("assemble-{sub_id}.sbatch"));
    write_new(&asm, &assemble_script(&common, &sub_id))?;
    sub.assemble = Some(AssembleJob {
        script: asm.display().to_string(),
        job_id: None,
        superseded_by: None,
    });
    errln!(
        "sweep slurm: submission {sub_id}: {} unfinished jobs{} in {} array tasks (at most {} each, shards of {n}) \
         in {} array job(s), then one assembly job",
        todo.len(),
        if n_owned > 0 {
            format!(" ({n_owned} more belong to tasks still queued or running)")
        } else {
            String::new()
        },
        shard_ids.len(),
        crate::text::counted(args.pack, "job"),
        sub.arrays.len()
    );

    if !args.submit {
        errln!(
            "sweep slurm: scripts written to {}; submit with:",
            sd.root.display()
        );
        let mut ids = vec![];
        for (c, a) in sub.arrays.iter().enumerate() {
            if c > 0 && args.array_limit.is_some() {
                errln!(
                    "  A{c}=$(sbatch --parsable --dependency=afterany:$A{} {})",
                    c - 1,
                    a.script
                );
            } else {
                errln!("  A{c}=$(sbatch --parsable {})", a.script);
            }
            ids.push(format!("$A{c}"));
        }
        errln!(
            "  sbatch --dependency=afterany:{} {}",
            ids.join(":"),
            asm.display()
        );
        errln!("  (or rerun with --submit, which also records the job ids for `sweep status`)");
        subs.format = SUBMISSIONS_FORMAT.into();
        subs.submissions.push(sub);
        write_submissions(&out, &subs)?;
        return Ok(());
    }

    // A still-pending assembly of an earlier submission is superseded by this
    // one's (which waits for every active array); a running one must finish
    // before our tasks take the directory's shard locks.
    // With a throttle and a split array, array job c waits for array job
    // c - 1, so at most K tasks of the submission run at any time.
    let chain = args.array_limit.is_some();
    sub.submitted = true;
    let mut result = Ok(());
    let mut previous: Option<String> = None;
    for a in &mut sub.arrays {
        let mut after = running_assembly.clone();
        if chain {
            after.extend(previous.clone());
        }
        let dep: Vec<String> = if after.is_empty() {
            vec![]
        } else {
            vec![format!("--dependency=afterany:{}", after.join(":"))]
        };
        match sbatch(Path::new(&a.script), &dep) {
            Ok(id) => {
                previous = Some(id.clone());
                a.job_id = Some(id)
            }
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    if result.is_ok() {
        let mut deps: Vec<String> = sub.arrays.iter().filter_map(|a| a.job_id.clone()).collect();
        deps.extend(active_arrays.iter().cloned());
        match sbatch(&asm, &[format!("--dependency=afterany:{}", deps.join(":"))]) {
            Ok(id) => {
                if let Some(a) = &mut sub.assemble {
                    a.job_id = Some(id);
                }
                for (si, old) in &pending_assembly {
                    let ok = Command::new("scancel")
                        .arg(old)
                        .status()
                        .is_ok_and(|s| s.success());
                    if ok {
                        if let Some(a) = &mut subs.submissions[*si].assemble {
                            a.superseded_by = Some(sub_id.clone());
                        }
                    }
                }
            }
            Err(e) => result = Err(e),
        }
    }
    let summary = format!(
        "sweep slurm: submitted {sub_id}: array job(s) {}; assembly job {}",
        sub.arrays
            .iter()
            .map(|a| a.job_id.clone().unwrap_or_else(|| "(not submitted)".into()))
            .collect::<Vec<_>>()
            .join(", "),
        sub.assemble
            .as_ref()
            .and_then(|a| a.job_id.clone())
            .unwrap_or_else(|| "(not submitted)".into())
    );
    subs.format = SUBMISSIONS_FORMAT.into();
    subs.submissions.push(sub);
    write_submissions(&out, &subs)?;
    errln!("{summary}");
    errln!(
        "sweep slurm: follow with `squeue` and `sweep status {}`; logs in {}",
        out.display(),
        sd.logs().display()
    );
    result
}

/// What a task's log says about how it ended.
#[derive(Debug, PartialEq)]
enum LogState {
    NoLog,
    Started,
    Exit(i32),
    Cancelled,
    TimedOut,
}

fn read_log(path: &Path) -> (LogState, Option<String>) {
    let Ok(text) = fs::read_to_string(path) else {
        return (LogState::NoLog, None);
    };
    let mut state = LogState::Started;
    let mut error = None;
    for l in text.lines() {
        if let Some(rc) = l.strip_prefix("sweep-slurm: exit ") {
            state = LogState::Exit(rc.trim().parse().unwrap_or(-1));
        } else if l.contains("CANCELLED") && l.contains("DUE TO TIME LIMIT") {
            state = LogState::TimedOut;
        } else if l.contains("CANCELLED") {
            state = LogState::Cancelled;
        } else if l.starts_with("Error: ") || l.contains("error: ") {
            error = Some(l.trim().to_string());
        }
    }
    (state, error)
}

/// The cluster view for `sweep status DIR`: one line per submission, array
/// task and assembly job (what it owns, what finished, how it ended), then
/// what a resubmission would cover. Empty when DIR has no Slurm submissions.
pub fn status_lines(dir: &Path) -> Vec<String> {
    let subs = match read_submissions(dir) {
        Ok(s) if !s.submissions.is_empty() => s,
        Ok(_) => return vec![],
        Err(e) => return vec![format!("slurm: {e:#}")],
    };
    let sd = SlurmDir::new(dir);
    let sweep_dir = SweepDir::new(dir);
    let live = squeue_states();
    let mut lines = vec![];
    // Missing jobs of ended tasks, and jobs owned by live tasks (which will run them).
    let mut ended_missing: BTreeSet<String> = BTreeSet::new();
    let mut live_owned: BTreeSet<String> = BTreeSet::new();
    for s in &subs.submissions {
        lines.push(format!(
            "slurm submission {} ({}): {} jobs in {} tasks of at most {} (shards of {}){}",
            s.id,
            s.created,
            s.jobs,
            s.arrays.iter().map(|a| a.shards.len()).sum::<usize>(),
            s.pack,
            s.shard_count,
            if s.submitted {
                String::new()
            } else {
                " - scripts only, not submitted".into()
            }
        ));
        for (c, a) in s.arrays.iter().enumerate() {
            let aid = a.job_id.clone().unwrap_or_else(|| format!("array-{c}"));
            for (t, &shard) in a.shards.iter().enumerate() {
                let ids = read_job_list(&sd.task_list(&s.id, shard)).unwrap_or_default();
                let missing: Vec<&String> = ids
                    .iter()
                    .filter(|id| !sweep_dir.job_file(id).exists())
                    .collect();
                let failed: Vec<String> = ids
                    .iter()
                    .filter_map(|id| {
                        fs::read_to_string(sweep_dir.failed_file(id))
                            .ok()
                            .map(|m| m.trim().to_string())
                    })
                    .collect();
                let live_state = a
                    .job_id
                    .as_ref()
                    .and_then(|id| live.as_ref()?.get(&(id.clone(), Some(t))).cloned());
                let (log_state, err) = match &a.job_id {
                    Some(id) => read_log(&sd.task_log(id, t)),
                    None => (LogState::NoLog, None),
                };
                let how = match (&live_state, &log_state) {
                    (Some(st), _) if is_active(st) => st.to_lowercase(),
                    (_, LogState::Exit(0)) => "completed".into(),
                    (_, LogState::Exit(rc)) => format!("failed (exit {rc})"),
                    (_, LogState::Cancelled) => "cancelled".into(),
                    (_, LogState::TimedOut) => "timed out".into(),
                    (_, LogState::Started) => "ended without a final log line (killed?)".into(),
                    (_, LogState::NoLog) if !s.submitted => "not submitted".into(),
                    (_, LogState::NoLog) => "no log (not started, or logs removed)".into(),
                };
                let active = live_state.as_deref().is_some_and(is_active);
                if active {
                    live_owned.extend(ids.iter().cloned());
                } else if s.submitted {
                    ended_missing.extend(missing.iter().map(|s| s.to_string()));
                }
                let mut line = format!(
                    "  task {aid}_{t} shard {shard}/{}: {}/{} jobs finished, {how}",
                    s.shard_count,
                    ids.len() - missing.len(),
                    ids.len()
                );
                if !missing.is_empty() {
                    let _ = write!(
                        line,
                        "; missing {}{}",
                        missing
                            .iter()
                            .take(3)
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join(", "),
                        if missing.len() > 3 { ", ..." } else { "" }
                    );
                }
                if let Some(f) = failed.first() {
                    let _ = write!(line, "; {} failed: {f}", failed.len());
                } else if let Some(e) = err {
                    if !matches!(log_state, LogState::Exit(0)) {
                        let _ = write!(line, "; log: {e}");
                    }
                }
                let _ = write!(
                    line,
                    " [{}]",
                    match &a.job_id {
                        Some(id) => sd.task_log(id, t).display().to_string(),
                        None => a.script.clone(),
                    }
                );
                lines.push(line);
            }
        }
        if let Some(asm) = &s.assemble {
            let line = match (&asm.job_id, &asm.superseded_by) {
                (Some(id), Some(by)) => {
                    format!("  assembly job {id}: cancelled, superseded by submission {by}")
                }
                (Some(id), None) => {
                    let live_state = live
                        .as_ref()
                        .and_then(|l| l.get(&(id.clone(), None)).cloned());
                    let log = sd.logs().join(format!("assemble-{}-{id}.out", s.id));
                    let (st, err) = read_log(&log);
                    let how = match (&live_state, &st) {
                        (Some(x), _) if is_active(x) => x.to_lowercase(),
                        (_, LogState::Exit(0)) => "completed".into(),
                        (_, LogState::Exit(rc)) => format!(
                            "failed (exit {rc}){}",
                            err.map(|e| format!(": {e}")).unwrap_or_default()
                        ),
                        (_, LogState::Cancelled) => "cancelled".into(),
                        (_, LogState::TimedOut) => "timed out".into(),
                        (_, LogState::Started) => "ended without a final log line".into(),
                        (_, LogState::NoLog) => "no log yet".into(),
                    };
                    format!("  assembly job {id}: {how} [{}]", log.display())
                }
                (None, _) => format!("  assembly: not submitted [{}]", asm.script),
            };
            lines.push(line);
        }
    }
    let orphaned = ended_missing.difference(&live_owned).count();
    if orphaned > 0 {
        let manifest = subs
            .submissions
            .last()
            .map(|s| s.manifest.clone())
            .unwrap_or_default();
        lines.push(format!(
            "slurm: {orphaned} jobs of ended tasks are unfinished and not queued again; \
             resubmit only those with: sweep slurm {} --out {} --submit",
            manifest,
            dir.display()
        ));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresh_sweep_packs_evenly() {
        let todo: Vec<usize> = (0..6).collect();
        let (n, shards) = choose_shards(&todo, 2, &BTreeSet::new());
        assert_eq!(n, 3);
        assert_eq!(
            shards,
            vec![(1, vec![0, 3]), (2, vec![1, 4]), (3, vec![2, 5])]
        );
        let (n, shards) = choose_shards(&(0..7).collect::<Vec<_>>(), 3, &BTreeSet::new());
        assert_eq!(n, 3);
        assert!(shards.iter().all(|(_, v)| v.len() <= 3));
    }

    #[test]
    fn clustered_leftovers_respect_pack() {
        // Missing jobs all even: n = 2 would put all four in one shard.
        let todo = vec![0, 2, 4, 6];
        let (n, shards) = choose_shards(&todo, 2, &BTreeSet::new());
        assert!(shards.iter().all(|(_, v)| v.len() <= 2), "{n} {shards:?}");
        assert_eq!(shards.len(), 2);
        let all: Vec<usize> = shards.iter().flat_map(|(_, v)| v.clone()).collect();
        let mut sorted = all.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, todo);
        for (s, v) in &shards {
            assert!(v.iter().all(|&k| shard_of(k, n) + 1 == *s));
        }
    }

    #[test]
    fn forbidden_counts_avoided() {
        let todo: Vec<usize> = (0..6).collect();
        let f: BTreeSet<usize> = [3].into();
        let (n, shards) = choose_shards(&todo, 2, &f);
        assert_ne!(n, 3);
        assert!(shards.iter().all(|(_, v)| v.len() <= 2));
        // One job left at a large position.
        let (n, shards) = choose_shards(&[41], 4, &[1].into());
        assert_eq!(shards.len(), 1);
        assert_eq!(shards[0].1, vec![41]);
        assert_eq!(shard_of(41, n) + 1, shards[0].0);
    }

    #[test]
    fn time_and_mem_validated() {
        for t in ["10", "10:00", "02:00:00", "1-12", "1-12:00", "1-12:00:00"] {
            check_time(t).unwrap();
        }
        for t in ["", "2h", "1:2:3:4", "a-1", "1-"] {
            assert!(check_time(t).is_err(), "{t}");
        }
        check_mem("4G").unwrap();
        check_mem("500").unwrap();
        assert!(check_mem("4GB").is_err());
        assert!(check_mem("G").is_err());
    }

    #[test]
    fn log_states() {
        let d = std::env::temp_dir().join(format!("sweep-slurm-log-{}", std::process::id()));
        fs::create_dir_all(&d).unwrap();
        let p = d.join("1_0.out");
        fs::write(&p, "sweep-slurm: ...\nsweep: wrote\nsweep-slurm: exit 0\n").unwrap();
        assert_eq!(read_log(&p).0, LogState::Exit(0));
        fs::write(
            &p,
            "x\nslurmstepd: error: *** JOB 5 ON localhost CANCELLED AT 2026-01-01T00:00:00 ***\n",
        )
        .unwrap();
        assert_eq!(read_log(&p).0, LogState::Cancelled);
        fs::write(
            &p,
            "slurmstepd: error: *** JOB 5 ON n1 CANCELLED AT 2026 DUE TO TIME LIMIT ***\n",
        )
        .unwrap();
        assert_eq!(read_log(&p).0, LogState::TimedOut);
        fs::write(&p, "Error: boom\nsweep-slurm: exit 1\n").unwrap();
        assert_eq!(
            read_log(&p),
            (LogState::Exit(1), Some("Error: boom".into()))
        );
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn job_lists_parse() {
        let d = std::env::temp_dir().join(format!("sweep-slurm-list-{}", std::process::id()));
        fs::create_dir_all(&d).unwrap();
        let p = d.join("1.txt");
        fs::write(&p, "# header\nabc-1\n\n  abc-2 \n").unwrap();
        assert_eq!(read_job_list(&p).unwrap(), vec!["abc-1", "abc-2"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn sbatch_args_that_the_scripts_set_are_named() {
        assert_eq!(
            reserved_sbatch_option("--array=0-9").map(|r| r.0),
            Some("--array")
        );
        assert_eq!(
            reserved_sbatch_option("-a0-9").map(|r| r.0),
            Some("--array")
        );
        assert_eq!(reserved_sbatch_option("-t").map(|r| r.0), Some("--time"));
        assert_eq!(reserved_sbatch_option("--mem").map(|r| r.0), Some("--mem"));
        assert_eq!(reserved_sbatch_option("--mem-per-cpu=2G"), None);
        assert_eq!(reserved_sbatch_option("--account=p42"), None);
        assert_eq!(reserved_sbatch_option("--qos=long"), None);
        assert_eq!(reserved_sbatch_option("--time-min=10"), None);
        // A value after a space, and abbreviations sbatch accepts.
        assert_eq!(
            reserved_sbatch_option("--time 02:00:00").map(|r| r.0),
            Some("--time")
        );
        assert_eq!(
            reserved_sbatch_option("--arr=0-99").map(|r| r.0),
            Some("--array")
        );
        assert_eq!(
            reserved_sbatch_option("--part=debug").map(|r| r.0),
            Some("--partition")
        );
        // Not written by the scripts: holds the array behind another job.
        assert_eq!(reserved_sbatch_option("--dependency=afterok:1"), None);
        assert_eq!(reserved_sbatch_option("-d afterok:1"), None);
        assert_eq!(reserved_sbatch_option("--comment=ci"), None);
        assert_eq!(reserved_sbatch_option("-A p42"), None);
    }

    #[test]
    fn sbatch_args_take_hyphen_values() {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            a: SlurmArgs,
        }
        let c = Cli::try_parse_from([
            "x",
            "m.json",
            "--sbatch-arg",
            "--qos=long",
            "--sbatch-arg=--account=p42",
            "--pack",
            "3",
        ])
        .unwrap();
        assert_eq!(c.a.sbatch_args, vec!["--qos=long", "--account=p42"]);
        assert_eq!(c.a.pack, 3);
        assert!(!c.a.submit);
    }

    /// A file of the new submission is never written over: one that
    /// exists is refused, naming it and what to do, and stays as it was.
    #[test]
    fn new_files_do_not_replace_existing_ones() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("array-001-0.sbatch");
        write_new(&p, "first\n").unwrap();
        let e = format!("{:#}", write_new(&p, "second\n").unwrap_err());
        assert!(e.contains(&p.display().to_string()), "{e}");
        assert!(e.contains("Move it away"), "{e}");
        assert_eq!(fs::read_to_string(&p).unwrap(), "first\n");
    }

    /// The new number skips every number with a file on disk, recorded or
    /// not, and reports the unrecorded ones not already warned about.
    #[test]
    fn submission_numbers_skip_files_on_disk() {
        let d = tempfile::tempdir().unwrap();
        let sd = SlurmDir::new(d.path());
        fs::create_dir_all(sd.tasks("002")).unwrap();
        fs::create_dir_all(sd.logs()).unwrap();
        fs::write(sd.root.join("array-001-3.sbatch"), "").unwrap();
        fs::write(sd.logs().join("assemble-003-77.out"), "").unwrap();
        fs::write(sd.root.join("assemble-004.sbatch"), "").unwrap();
        fs::write(sd.logs().join("12_0.out"), "").unwrap();
        fs::write(sd.root.join("notes.txt"), "").unwrap();
        fs::write(sd.root.join("array-my-notes.txt"), "").unwrap();
        fs::create_dir_all(sd.root.join("tasks/old")).unwrap();
        let none = Submissions::default();
        assert_eq!(
            new_submission_id(&none, &sd),
            (
                "005".into(),
                vec!["001".into(), "002".into(), "003".into(), "004".into()]
            )
        );
        let recorded = Submissions {
            format: SUBMISSIONS_FORMAT.into(),
            submissions: vec![Submission {
                id: "001".into(),
                ..Default::default()
            }],
            unlisted: vec![],
        };
        let (id, unrecorded) = new_submission_id(&recorded, &sd);
        assert_eq!(id, "005");
        assert_eq!(unrecorded, ["002", "003", "004"]);
        // Ids warned about once are not reported again.
        let warned = Submissions {
            unlisted: vec!["002".into(), "003".into()],
            ..recorded
        };
        assert_eq!(
            new_submission_id(&warned, &sd),
            ("005".into(), vec!["004".into()])
        );
        let empty = tempfile::tempdir().unwrap();
        assert_eq!(
            new_submission_id(&none, &SlurmDir::new(empty.path())),
            ("001".into(), vec![])
        );
    }

    #[test]
    fn shell_quoting() {
        assert_eq!(sh("/a/b"), "'/a/b'");
        assert_eq!(sh("it's"), r"'it'\''s'");
    }
}

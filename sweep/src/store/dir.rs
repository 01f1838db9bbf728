//! The sweep directory: paths, the lock, the record of what the directory
//! holds (`sweep.json`), and the check that a new manifest is compatible with
//! the results already there.
//!
//! **Compatibility.** A rerun may add points and seeds (the sweep is
//! extended). It may not drop a point or a seed that the directory already
//! holds: with content-derived ids that is exactly the case where the
//! manifest changed the meaning of existing jobs (e.g. `t_max` or `r` was
//! edited), and assembling would silently mix or orphan results. Such runs
//! are refused; `--fresh` discards the old results instead. Nor may a run
//! replace an ensemble file `DIR/<name>.h5` holding realizations that its
//! assembly from `DIR/jobs/` would lose for good.
//!
//! **Files it did not write.** A sweep deletes or replaces only the files
//! sweeps write: `--fresh` goes by their names (job, failure and checkpoint
//! files, their temporaries, the ensemble, the record and, with the record,
//! the manifest copy) and keeps the rest; a `manifest.json` in a directory
//! without `sweep.json` is a user's unless it is the manifest run, and a
//! run that would replace it is refused.
//!
//! **Locking.** `DIR/.lock` is held with `flock` for the whole run:
//! exclusively by `run`, `assemble` and `--fresh`, shared by `--shard` runs
//! (which also hold `DIR/.lock-shard-<i>-of-<n>` exclusively), so shards of
//! one Slurm array run side by side but never alongside a full run. flock
//! is reliable on local file systems; on NFS it depends on the mount. The
//! exclusive holder writes who it is into the lock file (for `sweep
//! status` and the refusal of a second run); a lock file holding anything
//! else than such a line (a user's own `DIR/.lock`) is refused, before any
//! work, instead of being overwritten.

use super::checkpoint::JobCheckpoint;
use super::job::{read_verified, temporary_name, temporary_of, write_atomic, JobRecord, NewFiles};
use crate::plan::{Job, Plan};
use fs2::FileExt;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Whether [`SweepDir::write_record`] replaces `DIR/manifest.json`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ManifestCopy {
    /// A full run or a submission: the manifest given is the plan now.
    Replace,
    /// A shard or an assembly, which may belong to an older submission:
    /// only if the copy does not plan more.
    UnlessCovered,
}

/// Whether the caller of [`SweepDir::check_compatible`] holds the directory
/// lock, which decides what an unreadable `DIR/<name>.h5` means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lock {
    /// Not yet (the check before the lock, so that a refused run touches
    /// nothing, and `sweep status`): the directory may be in use, which the
    /// lock reports first, so a file that cannot be read is left to the
    /// check under the lock.
    NotYet,
    /// Held: a file that cannot be read is refused (it may hold
    /// realizations the assembly would lose).
    Held,
}

/// Which realizations of an existing ensemble file an assembly keeps,
/// i.e. which may be in the file without a refusal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Keeps {
    /// Without `sweep.json`: jobs of the plan whose job file is here (the
    /// file may come from any sweep of that name).
    PlannedJobs,
    /// With `sweep.json`: those whose job file is here, planned or not, and
    /// the jobs of the plan (a missing or torn job file is computed again
    /// before the assembly: bitwise the same with the same build). Seeds
    /// the record holds but the plan drops are refused by the record check
    /// that follows; job files the record does not list (copied in) hold
    /// what the plan leaves out, and a later assembly writes it.
    PlannedOrJobFiles,
}

/// Record file format version.
const RECORD_FORMAT: &str = "granular-sweep/dir/1";

/// What a sweep directory holds: its name and, per point id, the canonical
/// parameters and the seeds planned so far.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DirRecord {
    pub format: String,
    pub name: String,
    pub scene: String,
    pub points: BTreeMap<String, RecordPoint>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordPoint {
    pub params_json: String,
    pub seeds: Vec<u64>,
}

/// `; the manifest's nearest point differs in r (0.9 here, 0.8 in the
/// manifest)`: what changed, for a finished point the plan lacks, when a
/// point of the plan differs from it in at most three parameters (the
/// refusal printed the parameters alone, leaving the user to find the edit;
/// found by a user audit). Empty otherwise.
fn nearest_difference(params_json: &str, plan: &Plan) -> String {
    type Map = serde_json::Map<String, serde_json::Value>;
    let parse = |s: &str| serde_json::from_str::<Map>(s).ok();
    let Some(old) = parse(params_json) else {
        return String::new();
    };
    let differing = |new: &Map| -> Vec<String> {
        let keys: std::collections::BTreeSet<&String> = old.keys().chain(new.keys()).collect();
        let shown =
            |v: Option<&serde_json::Value>| v.map_or("absent".to_string(), |v| v.to_string());
        keys.into_iter()
            .filter(|k| old.get(*k) != new.get(*k))
            .map(|k| {
                format!(
                    "{k} ({} here, {} in the manifest)",
                    shown(old.get(k)),
                    shown(new.get(k))
                )
            })
            .collect()
    };
    plan.points
        .iter()
        .filter_map(|p| parse(&p.params_json))
        .map(|new| differing(&new))
        .filter(|d| !d.is_empty() && d.len() <= 3)
        .min_by_key(Vec::len)
        .map_or(String::new(), |d| {
            format!("; the manifest's nearest point differs in {}", d.join(", "))
        })
}

/// Errors about the directory, worded for the user.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    /// The io::Error is the source: `{:#}` prints it after the path.
    #[error("{path}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "{dir} is in use by another sweep process ({holder}); wait for it to finish, or use another --out"
    )]
    Locked { dir: String, holder: String },
    #[error("{0}")]
    Incompatible(String),
    #[error("{path}: {message}")]
    Corrupt { path: String, message: String },
    /// A directory the run saves into refused a file before any work.
    #[error(
        "cannot write in {dir} ({cause}); the run saves its results there, so it did not start. \
         Make the directory writable (permissions, a read-only or full file system, a quota, \
         `chattr -i`) or use another --out"
    )]
    Unwritable { dir: String, cause: std::io::Error },
    /// `DIR/manifest.json` that the run would replace was not written by a sweep.
    #[error(
        "{path} is not the copy of this manifest that `sweep run` keeps there ({dir} has no sweep.json, \
         so no sweep wrote it), and the run would replace it. Move it away, or use another --out \
         (if it is a copy an earlier run left, delete it)"
    )]
    ForeignManifest { path: String, dir: String },
    /// A lock file (`DIR/.lock`, `DIR/.lock-shard-<i>-of-<n>`) holds what
    /// no sweep writes there; a sweep would replace it with its lock line.
    #[error(
        "{path} holds {content}, not a sweep's lock line (allowed there: an empty file, or one line \
         like \"`sweep run`, pid 4242 on HOST, since TIME\"); a sweep writes its lock line into this \
         file, which would replace what it holds, so nothing was run. Move it away, or use another --out"
    )]
    ForeignLock { path: String, content: String },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> DirError + '_ {
    move |source| DirError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// A held lock; released on drop.
#[derive(Debug)]
pub struct DirLock {
    _files: Vec<fs::File>,
}

/// Status of the planned jobs found on disk.
#[derive(Debug, Default)]
pub struct Scan {
    /// Verified finished jobs: index into `plan.jobs`.
    pub finished: Vec<usize>,
    /// Not finished (absent, or a corrupt file that was removed).
    pub todo: Vec<usize>,
    /// Messages about removed or suspicious files.
    pub warnings: Vec<String>,
    /// Previous failures: job index -> message.
    pub failed: BTreeMap<usize, String>,
    /// Unfinished jobs with a checkpoint file (verified when the job starts).
    pub checkpointed: Vec<usize>,
}

/// Files a finished job may have left behind that saving its result removes.
#[derive(Clone, Copy, Debug)]
pub struct JobLeftovers {
    /// `DIR/jobs/<id>.failed` (an earlier failure).
    pub failure: bool,
    /// `DIR/checkpoints/<id>.ckpt`.
    pub checkpoint: bool,
}

/// Paths of one sweep directory.
#[derive(Clone, Debug)]
pub struct SweepDir {
    pub root: PathBuf,
}

impl SweepDir {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    pub fn ensemble(&self, name: &str) -> PathBuf {
        self.root.join(format!("{name}.h5"))
    }
    pub fn jobs(&self) -> PathBuf {
        self.root.join("jobs")
    }
    pub fn job_file(&self, job_id: &str) -> PathBuf {
        self.jobs().join(format!("{job_id}.job"))
    }
    pub fn failed_file(&self, job_id: &str) -> PathBuf {
        self.jobs().join(format!("{job_id}.failed"))
    }
    pub fn checkpoints(&self) -> PathBuf {
        self.root.join("checkpoints")
    }
    pub fn checkpoint_file(&self, job_id: &str) -> PathBuf {
        self.checkpoints().join(format!("{job_id}.ckpt"))
    }
    pub fn record(&self) -> PathBuf {
        self.root.join("sweep.json")
    }
    pub fn manifest_copy(&self) -> PathBuf {
        self.root.join("manifest.json")
    }
    fn lock_path(&self) -> PathBuf {
        self.root.join(".lock")
    }

    /// Creates the directory tree (only after the manifest was accepted).
    pub fn create(&self) -> Result<(), DirError> {
        for d in [self.jobs(), self.checkpoints()] {
            fs::create_dir_all(&d).map_err(io(&d))?;
        }
        Ok(())
    }

    /// Opens (creating it if absent) the lock file `path`, refusing one
    /// that holds anything but what sweeps write there (see
    /// [`is_lock_text`]): the exclusive holder replaces the content with
    /// its lock line, so a user's own `DIR/.lock` would be lost (found by
    /// an audit). Shared holders refuse it too, so that shards of an array
    /// do not run for hours before the assembly refuses.
    fn open_lock(&self, path: &Path) -> Result<fs::File, DirError> {
        let mut f = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(io(path))?;
        // A lock line is short: more than this is not one.
        let mut head = Vec::new();
        (&mut f)
            .take(LOCK_TEXT_MAX as u64 + 1)
            .read_to_end(&mut head)
            .map_err(io(path))?;
        // A lock file held exclusively is a sweep's, whatever it holds now
        // (its holder may be writing its line): the caller's locking then
        // reports the directory in use. Only a file no sweep holds is
        // judged by what it holds.
        if !is_lock_text(&head) && FileExt::try_lock_shared(&f).is_ok() {
            let _ = FileExt::unlock(&f);
            let text = String::from_utf8_lossy(&head);
            let mut shown: String = text.chars().take(60).collect();
            if shown.len() < text.len() {
                shown.push_str("...");
            }
            return Err(DirError::ForeignLock {
                path: path.display().to_string(),
                content: format!("{shown:?}"),
            });
        }
        Ok(f)
    }

    fn holder(f: &mut fs::File) -> String {
        let mut s = String::new();
        let _ = f.rewind();
        let _ = f.read_to_string(&mut s);
        let s = s.trim();
        if s.is_empty() {
            "a process that has not written its id yet".into()
        } else {
            s.to_string()
        }
    }

    fn write_holder(f: &mut fs::File, what: &str) {
        let _ = f.set_len(0);
        let _ = f.rewind();
        let _ = write_lock_line(f, what);
        let _ = f.flush();
    }

    /// Who holds this directory's locks now (a run, an assembly, shards),
    /// as their lock files say, for `sweep status`. Each existing lock file
    /// is probed with a shared lock, which fails only against an exclusive
    /// holder and is let go at once (a run starting in that instant would
    /// be told the directory is in use; it can be started again).
    pub fn users(&self) -> Vec<String> {
        let mut files = vec![self.lock_path()];
        if let Ok(rd) = fs::read_dir(&self.root) {
            let mut shards: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with(SHARD_LOCK))
                })
                .collect();
            shards.sort();
            files.extend(shards);
        }
        files
            .iter()
            .filter_map(|p| {
                let mut f = fs::File::open(p).ok()?;
                if FileExt::try_lock_shared(&f).is_ok() {
                    let _ = FileExt::unlock(&f);
                    None
                } else {
                    Some(Self::holder(&mut f))
                }
            })
            .collect()
    }

    /// Exclusive lock for `run`, `assemble`, `--fresh`.
    pub fn lock_exclusive(&self, what: &str) -> Result<DirLock, DirError> {
        let p = self.lock_path();
        let mut f = self.open_lock(&p)?;
        if !lock_soon(&f, true) {
            return Err(DirError::Locked {
                dir: self.root.display().to_string(),
                holder: Self::holder(&mut f),
            });
        }
        Self::write_holder(&mut f, what);
        Ok(DirLock { _files: vec![f] })
    }

    /// Shared lock alone: for writers of the record that may run beside
    /// shards but not beside a full run or an assembly (`sweep slurm`).
    pub fn lock_shared(&self) -> Result<DirLock, DirError> {
        let p = self.lock_path();
        let mut f = self.open_lock(&p)?;
        if !lock_soon(&f, false) {
            return Err(DirError::Locked {
                dir: self.root.display().to_string(),
                holder: Self::holder(&mut f),
            });
        }
        Ok(DirLock { _files: vec![f] })
    }

    /// Shared lock plus an exclusive per-shard lock for `run --shard i/n`.
    pub fn lock_shard(&self, what: &str, i: usize, n: usize) -> Result<DirLock, DirError> {
        let p = self.lock_path();
        let mut main = self.open_lock(&p)?;
        if !lock_soon(&main, false) {
            return Err(DirError::Locked {
                dir: self.root.display().to_string(),
                holder: Self::holder(&mut main),
            });
        }
        let sp = self.root.join(format!("{SHARD_LOCK}{i}-of-{n}"));
        let mut shard = self.open_lock(&sp)?;
        if !lock_soon(&shard, true) {
            return Err(DirError::Locked {
                dir: format!("{} (shard {i}/{n})", self.root.display()),
                holder: Self::holder(&mut shard),
            });
        }
        Self::write_holder(&mut shard, what);
        Ok(DirLock {
            _files: vec![main, shard],
        })
    }

    /// Refuses, before any work, a directory the run cannot save into
    /// (found: with `DIR/jobs/` immutable every job ran, then nothing was
    /// saved): creates and removes a probe file in `DIR`, `DIR/jobs/` and
    /// `DIR/checkpoints/` (call after [`Self::create`]).
    /// The probe's name holds the host and the time besides the pid, so
    /// that processes on different hosts (shards over NFS, containers with
    /// the same pids) never share one; one gone before its removal (another
    /// run's clean-up) still proves the directory writable. A probe whose
    /// write failed (a full disk) is removed as far as possible.
    pub fn check_writable(&self) -> Result<(), DirError> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let host: String = crate::provenance::host()
            .chars()
            .filter(char::is_ascii_alphanumeric)
            .collect();
        let name = temporary_name(&format!("{PROBE}-{host}-{nanos}"));
        for d in [self.root.clone(), self.jobs(), self.checkpoints()] {
            let p = d.join(&name);
            let unwritable = |cause| DirError::Unwritable {
                dir: d.display().to_string(),
                cause,
            };
            if let Err(e) = fs::write(&p, b"probe") {
                let _ = fs::remove_file(&p);
                return Err(unwritable(e));
            }
            match fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(unwritable(e)),
                _ => {}
            }
        }
        Ok(())
    }

    /// Refuses a `DIR/manifest.json` that the run would replace and that no
    /// sweep wrote (found: a user's own manifest.json was silently
    /// replaced): one in a directory without `sweep.json` that is neither
    /// `manifest_text` nor a manifest planning the same jobs. Read-only:
    /// call before touching anything, with `--fresh` too.
    pub fn check_manifest_copy(&self, plan: &Plan, manifest_text: &str) -> Result<(), DirError> {
        let p = self.manifest_copy();
        if self.record().exists() {
            return Ok(());
        }
        let text = match fs::read(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(io(&p)(e)),
        };
        if text == manifest_text.as_bytes() || plans_the_same(&text, plan) {
            return Ok(());
        }
        Err(DirError::ForeignManifest {
            path: p.display().to_string(),
            dir: self.root.display().to_string(),
        })
    }

    pub fn read_record(&self) -> Result<Option<DirRecord>, DirError> {
        let p = self.record();
        match fs::read_to_string(&p) {
            Ok(s) => serde_json::from_str(&s)
                .map(Some)
                .map_err(|e| DirError::Corrupt {
                    path: p.display().to_string(),
                    message: e.to_string(),
                }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(io(&p)(e)),
        }
    }

    /// Refuses a plan that drops points or seeds the directory already holds,
    /// or whose assembly would lose realizations of `DIR/<name>.h5`.
    /// Read-only: call before touching anything, with [`Lock::NotYet`], and
    /// again with [`Lock::Held`] once the directory lock is taken.
    pub fn check_compatible(&self, plan: &Plan, lock: Lock) -> Result<(), DirError> {
        let dir = self.root.display();
        let Some(rec) = self.read_record()? else {
            // An ensemble file without the record of the sweep that wrote it
            // (copied back from a cluster alone, or its sweep.json deleted):
            // the run would replace it with what this plan and DIR/jobs/
            // make (found: a 16-point file became a 1-point one without a
            // word). Refused unless every realization it holds is a job of
            // this plan whose job file is here, so that nothing it holds is
            // lost (a copied directory without sweep.json still assembles).
            return self.check_ensemble(plan, Keeps::PlannedJobs, lock);
        };
        if rec.name != plan.name {
            return Err(DirError::Incompatible(format!(
                "{dir} holds the sweep `{}`, not `{}`; use another --out (or --fresh to discard `{}`)",
                rec.name, plan.name, rec.name
            )));
        }
        // With the record too: an ensemble file copied in that holds more
        // than DIR/jobs/ (merged from a cluster, its job files left there)
        // would be replaced by the smaller assembly (found: it was, without
        // a word). Checked before the points, whose remedy is --fresh.
        self.check_ensemble(plan, Keeps::PlannedOrJobFiles, lock)?;
        let mut lines = vec![];
        for (id, rp) in &rec.points {
            let done = |seeds: &[u64]| {
                seeds
                    .iter()
                    .filter(|s| self.job_file(&crate::plan::job_id(id, **s)).exists())
                    .count()
            };
            match plan.point_by_id(id) {
                None => {
                    let n = done(&rp.seeds);
                    if n > 0 {
                        lines.push(format!(
                            "point {id} {} ({n} finished realizations) is not in the manifest{}",
                            rp.params_json,
                            nearest_difference(&rp.params_json, plan)
                        ));
                    }
                }
                Some(p) => {
                    let dropped: Vec<u64> = rp
                        .seeds
                        .iter()
                        .copied()
                        .filter(|s| !p.seeds.contains(s))
                        .collect();
                    let n = done(&dropped);
                    if n > 0 {
                        lines.push(format!(
                            "point {id} {}: {n} finished seeds are not in the manifest's seeds any more ({:?}{})",
                            rp.params_json,
                            &dropped[..dropped.len().min(5)],
                            if dropped.len() > 5 { ", ..." } else { "" }
                        ));
                    }
                }
            }
        }
        if lines.is_empty() {
            return Ok(());
        }
        Err(DirError::Incompatible(format!(
            "the manifest changed in a way that changes existing results in {dir} (adding points or seeds is fine; \
             removing or editing them is not):\n  - {}\nRerun with --fresh to discard the existing results, \
             restore the manifest, or use another --out",
            lines.join("\n  - ")
        )))
    }

    /// Refuses when `DIR/<name>.h5` holds realizations that an assembly of
    /// `plan` from this directory would lose, those `keeps` does not keep
    /// (an unreadable file counts as lost under the lock only).
    fn check_ensemble(&self, plan: &Plan, keeps: Keeps, lock: Lock) -> Result<(), DirError> {
        let ensemble = self.ensemble(&plan.name);
        if !ensemble.exists() {
            return Ok(());
        }
        let jobs = self.jobs();
        let lost = match crate::store::h5::ensemble_seeds(&ensemble) {
            Ok(held) => {
                let mut lost = 0usize;
                for (id, seeds) in &held {
                    let point = plan.point_by_id(id);
                    for &seed in seeds {
                        let planned = point.is_some_and(|p| p.seeds.contains(&seed));
                        let has_file = || self.job_file(&crate::plan::job_id(id, seed)).exists();
                        let kept = match keeps {
                            Keeps::PlannedJobs => planned && has_file(),
                            Keeps::PlannedOrJobFiles => planned || has_file(),
                        };
                        lost += usize::from(!kept);
                    }
                }
                if lost == 0 {
                    return Ok(());
                }
                let total: usize = held.values().map(Vec::len).sum();
                let what: String = match (keeps, lost) {
                    (Keeps::PlannedJobs, 1) => {
                        "is not a job of this manifest with a job file here".into()
                    }
                    (Keeps::PlannedJobs, _) => {
                        "are not jobs of this manifest with a job file here".into()
                    }
                    (Keeps::PlannedOrJobFiles, n) => format!(
                        "{} no job file in {} and {} of this manifest",
                        if n == 1 { "has" } else { "have" },
                        jobs.display(),
                        if n == 1 {
                            "is not a job"
                        } else {
                            "are not jobs"
                        }
                    ),
                };
                format!("{lost} of the {total} realizations it holds {what}")
            }
            // The check under the lock decides: the directory may be in
            // use, which the user should hear first. (Assemblies write a
            // temporary file and rename it, so a reader never sees one
            // half written; this one is damaged or from another build.)
            Err(_) if lock == Lock::NotYet => return Ok(()),
            Err(e) => format!("realizations this build cannot read ({e})"),
        };
        let dir = self.root.display();
        let record = match keeps {
            Keeps::PlannedJobs => {
                format!(", but {dir} has no sweep.json (the record of the sweep that wrote it)")
            }
            Keeps::PlannedOrJobFiles => String::new(),
        };
        Err(DirError::Incompatible(format!(
            "{} exists{record} and {lost}: writing the ensemble from {} would lose them for good. \
             Move the file away or use another --out (`sweep run --fresh` discards it, and every job \
             file of {dir}, too)",
            ensemble.display(),
            jobs.display()
        )))
    }

    /// Records the plan's points and seeds (merged with what is there) and a
    /// copy of the manifest. With [`ManifestCopy::UnlessCovered`] the copy
    /// is left as it is when it plans every job of `plan` and more: an array
    /// task or assembly of an older submission, starting after a newer and
    /// larger `sweep slurm`, must not write its smaller plan back (`sweep
    /// status` reads the copy).
    pub fn write_record(
        &self,
        plan: &Plan,
        manifest_text: &str,
        copy: ManifestCopy,
    ) -> Result<(), DirError> {
        let mut rec = self.read_record()?.unwrap_or_default();
        rec.format = RECORD_FORMAT.into();
        rec.name = plan.name.clone();
        rec.scene = plan.scene.name().into();
        for p in &plan.points {
            let e = rec.points.entry(p.id.clone()).or_default();
            e.params_json = p.params_json.clone();
            for s in &p.seeds {
                if !e.seeds.contains(s) {
                    e.seeds.push(*s);
                }
            }
            e.seeds.sort_unstable();
        }
        let text = serde_json::to_string_pretty(&rec).expect("record serialises");
        write_atomic(&self.record(), text.as_bytes(), false).map_err(io(&self.record()))?;
        if copy == ManifestCopy::UnlessCovered && self.copy_plans_more_than(plan) {
            return Ok(());
        }
        write_atomic(&self.manifest_copy(), manifest_text.as_bytes(), false)
            .map_err(io(&self.manifest_copy()))
    }

    /// Whether `DIR/manifest.json` plans every job of `plan` and at least
    /// one more (an unreadable copy plans nothing).
    fn copy_plans_more_than(&self, plan: &Plan) -> bool {
        let Some(copy) = fs::read(self.manifest_copy())
            .ok()
            .and_then(|t| plan_of(&t))
        else {
            return false;
        };
        let (old, new) = (job_ids(&copy), job_ids(plan));
        old.len() > new.len() && new.is_subset(&old)
    }

    /// Each directory a sweep writes files into, with the test of which of
    /// its files are a sweep's: `--fresh` and the scan delete by these
    /// (in DIR itself only probes and ensemble temporaries; its other files
    /// are named one by one).
    fn own_files(&self) -> [(PathBuf, OwnFile); 3] {
        [
            (self.root.clone(), is_root_temporary),
            (self.jobs(), is_job_dir_file),
            (self.checkpoints(), is_checkpoint_dir_file),
        ]
    }

    /// Deletes what sweeps wrote here, for `--fresh`: job, failure and
    /// checkpoint files and their temporaries (by their names), the
    /// ensemble and the record, and the manifest copy where the record says
    /// a sweep wrote it. Anything else stays (found: `--fresh` deleted a
    /// user's `jobs/mydata.csv`); returns what stayed in `DIR/jobs/` and
    /// `DIR/checkpoints/`, for the user to hear about.
    pub fn discard(&self, name: Option<&str>) -> Result<Vec<PathBuf>, DirError> {
        let mut foreign = vec![];
        for (d, own) in self.own_files() {
            let kept = remove_own_files(&d, own)?;
            // DIR's other files are judged one by one below.
            if d != self.root {
                foreign.extend(kept);
            }
        }
        let mut files = vec![self.record()];
        if let Some(rec) = self.read_record().ok().flatten() {
            files.push(self.manifest_copy());
            files.push(self.ensemble(&rec.name));
        }
        if let Some(n) = name {
            files.push(self.ensemble(n));
        }
        // The record last: until it goes, a failed discard leaves the
        // manifest copy known as the sweep's.
        files.reverse();
        for f in files {
            if f.exists() {
                fs::remove_file(&f).map_err(io(&f))?;
            }
        }
        self.create()?;
        Ok(foreign)
    }

    /// The planned jobs whose job file is present, unverified (job files are
    /// written complete or not at all): what the analysis commands compare
    /// an ensemble file with, without reading every record as [`Self::scan`].
    pub fn jobs_present(&self, plan: &Plan) -> Vec<usize> {
        let in_jobs = listing(&self.jobs());
        (0..plan.jobs.len())
            .filter(|&k| in_jobs.contains(&format!("{}.job", plan.jobs[k].id)))
            .collect()
    }

    /// Finds which planned jobs are finished (verifying each file); with
    /// `remove_corrupt` (full runs), removes corrupt files, stray
    /// temporaries and the checkpoints of finished jobs.
    pub fn scan(&self, plan: &Plan, remove_corrupt: bool) -> Scan {
        let mut scan = Scan::default();
        if remove_corrupt {
            // Stray temporaries (and probes) of the files sweeps write.
            for (d, own) in self.own_files() {
                for e in fs::read_dir(d).into_iter().flatten().flatten() {
                    let name = e.file_name().to_string_lossy().to_string();
                    if temporary_of(&name).is_some() && own(&name) {
                        let _ = fs::remove_file(e.path());
                    }
                }
            }
        }
        // One listing per directory instead of lookups per job.
        let in_jobs = listing(&self.jobs());
        let checkpoints = listing(&self.checkpoints());
        for (k, job) in plan.jobs.iter().enumerate() {
            let p = &plan.points[job.point];
            let path = self.job_file(&job.id);
            if in_jobs.contains(&format!("{}.job", job.id)) {
                match read_verified(&path, &job.id, &p.params_json) {
                    Ok(rec) => {
                        if rec.git_commit != crate::provenance::GIT_COMMIT
                            && scan.warnings.len() < 20
                        {
                            scan.warnings.push(format!(
                                "job {} was computed by another build ({}); results from different builds may differ",
                                job.id, rec.tool
                            ));
                        }
                        scan.finished.push(k);
                        if remove_corrupt && checkpoints.contains(&format!("{}.ckpt", job.id)) {
                            self.remove_checkpoint(&job.id);
                        }
                        continue;
                    }
                    Err(e) => {
                        scan.warnings.push(format!(
                            "job file {} is not valid ({e}); it will be recomputed",
                            path.display()
                        ));
                        if remove_corrupt {
                            let _ = fs::remove_file(&path);
                        }
                    }
                }
            }
            if in_jobs.contains(&format!("{}.failed", job.id)) {
                if let Ok(msg) = fs::read_to_string(self.failed_file(&job.id)) {
                    scan.failed.insert(k, msg.trim().to_string());
                }
            }
            if checkpoints.contains(&format!("{}.ckpt", job.id)) {
                scan.checkpointed.push(k);
            }
            scan.todo.push(k);
        }
        scan
    }

    /// Persists one finished job atomically, then clears an earlier failure
    /// and the job's checkpoint.
    pub fn save_job(&self, rec: &JobRecord) -> Result<(), DirError> {
        let all = JobLeftovers {
            failure: true,
            checkpoint: true,
        };
        self.save_job_clearing(&self.job_files()?, rec, all)
    }

    /// A handle on `DIR/jobs/` for writing many job files (see [`NewFiles`]).
    pub fn job_files(&self) -> Result<NewFiles, DirError> {
        let d = self.jobs();
        NewFiles::open(&d).map_err(io(&d))
    }

    /// [`SweepDir::save_job`] through the handle `files` of
    /// [`SweepDir::job_files`], removing only the leftovers the caller knows
    /// may exist (saves system calls per job in a sweep of tiny jobs).
    pub fn save_job_clearing(
        &self,
        files: &NewFiles,
        rec: &JobRecord,
        clear: JobLeftovers,
    ) -> Result<(), DirError> {
        files
            .write(&format!("{}.job", rec.job_id), &[&rec.encode()])
            .map_err(|e| io(&self.job_file(&rec.job_id))(e))?;
        if clear.failure {
            let _ = fs::remove_file(self.failed_file(&rec.job_id));
        }
        if clear.checkpoint {
            self.remove_checkpoint(&rec.job_id);
        }
        Ok(())
    }

    /// Records a failure; the job's checkpoint goes (it restarts next time).
    pub fn save_failure(&self, job: &Job, message: &str) -> Result<(), DirError> {
        let p = self.failed_file(&job.id);
        self.remove_checkpoint(&job.id);
        write_atomic(&p, message.as_bytes(), false).map_err(io(&p))
    }

    /// The job's checkpoint: None without one, Err(why) if it does not verify.
    pub fn load_checkpoint(
        &self,
        job: &Job,
        params_json: &str,
    ) -> Option<Result<JobCheckpoint, String>> {
        let p = self.checkpoint_file(&job.id);
        match super::checkpoint::read_verified(&p, &job.id, params_json) {
            Err(_) if !p.exists() => None,
            r => Some(r),
        }
    }

    pub fn save_checkpoint(&self, c: &JobCheckpoint) -> Result<(), DirError> {
        let p = self.checkpoint_file(&c.job_id);
        c.write(&p).map_err(io(&p))
    }

    pub fn remove_checkpoint(&self, job_id: &str) {
        let _ = fs::remove_file(self.checkpoint_file(job_id));
    }

    /// Loads the finished records of every point, sorted by seed, taking
    /// those in `known` (by job index, e.g. just written) from memory; the
    /// error lists the missing jobs.
    pub fn load_all(
        &self,
        plan: &Plan,
        mut known: std::collections::HashMap<usize, JobRecord>,
    ) -> Result<Vec<Vec<JobRecord>>, Vec<String>> {
        let mut out: Vec<Vec<JobRecord>> = plan.points.iter().map(|_| vec![]).collect();
        let mut missing = vec![];
        for (k, job) in plan.jobs.iter().enumerate() {
            if let Some(r) = known.remove(&k) {
                out[job.point].push(r);
                continue;
            }
            let p = &plan.points[job.point];
            match read_verified(&self.job_file(&job.id), &job.id, &p.params_json) {
                Ok(r) => out[job.point].push(r),
                Err(e) => missing.push(format!("{} ({e})", job.id)),
            }
        }
        if !missing.is_empty() {
            return Err(missing);
        }
        for v in &mut out {
            v.sort_by_key(|r| r.seed);
        }
        Ok(out)
    }
}

/// The file names in directory `d` (none if it cannot be read).
pub(crate) fn listing(d: &Path) -> std::collections::HashSet<String> {
    fs::read_dir(d)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

/// The start of a shard's lock file's name (`.lock-shard-<i>-of-<n>`).
const SHARD_LOCK: &str = ".lock-shard-";

/// The longest content of a lock file that [`is_lock_text`] reads.
const LOCK_TEXT_MAX: usize = 1024;

/// Whether `text` is what a sweep leaves in a lock file: nothing (a shared
/// holder creates the file without writing; an exclusive one empties it
/// before writing), or the one line of `write_holder`, "`<what>`, pid
/// <pid> on <host>, since <time>" (`<what>`: `sweep run`, `sweep
/// assemble`, `sweep run --shard`, or a library caller's text). That line
/// is unchanged since the first version, so lock files of earlier versions
/// are taken as before.
fn is_lock_text(text: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(text) else {
        return false;
    };
    let line = text.trim();
    if line.is_empty() {
        return true;
    }
    let Some((what, rest)) = line.split_once("`, pid ") else {
        return false;
    };
    let Some((pid, rest)) = rest.split_once(" on ") else {
        return false;
    };
    text.len() <= LOCK_TEXT_MAX
        && !line.contains('\n')
        && what.len() > 1
        && what.starts_with('`')
        && !pid.is_empty()
        && pid.bytes().all(|b| b.is_ascii_digit())
        && rest.contains(", since ")
}

/// Writes the lock line of [`SweepDir::write_holder`] in one `write`:
/// `writeln!` into a `File` makes a system call per piece of the format
/// (nine), so a process killed -9 between them left a partial line that
/// [`is_lock_text`] refuses as a user's file ever after, and a run opening
/// the lock file meanwhile was told to move a live lock away.
fn write_lock_line(w: &mut impl Write, what: &str) -> std::io::Result<()> {
    let line = format!(
        "`{what}`, pid {} on {}, since {}\n",
        std::process::id(),
        crate::provenance::host(),
        crate::provenance::rfc3339(crate::provenance::unix_now())
    );
    w.write_all(line.as_bytes())
}

/// The name of [`SweepDir::check_writable`]'s probe files (as temporaries).
const PROBE: &str = "sweep-write-probe";

/// Whether `DIR/manifest.json` holds a manifest that plans exactly the jobs
/// of `plan` (the same copy, formatted otherwise).
fn plans_the_same(text: &[u8], plan: &Plan) -> bool {
    // As sets: listing the values of a key in another order plans the same
    // jobs (found by a review: `"r": [0.5, 0.9]` was refused against
    // `[0.9, 0.5]`).
    plan_of(text).is_some_and(|other| other.name == plan.name && job_ids(&other) == job_ids(plan))
}

/// The plan of a manifest's text (None if it is not a valid manifest).
fn plan_of(text: &[u8]) -> Option<Plan> {
    let m = crate::manifest::Manifest::from_json(std::str::from_utf8(text).ok()?).ok()?;
    Plan::new(&m).ok()
}

/// The ids of `plan`'s jobs (each names its point and seed).
fn job_ids(plan: &Plan) -> std::collections::BTreeSet<&str> {
    plan.jobs.iter().map(|j| j.id.as_str()).collect()
}

/// Whether `stem` is a job id: a point id (hex digits) and a seed.
fn is_job_id(stem: &str) -> bool {
    let Some((point, seed)) = stem.split_once('-') else {
        return false;
    };
    point.len() == crate::plan::POINT_ID_LEN
        && point.bytes().all(|b| b.is_ascii_hexdigit())
        && !seed.is_empty()
        && seed.bytes().all(|b| b.is_ascii_digit())
}

/// Whether `name` in `DIR/jobs/` is a file sweeps write there: a job or
/// failure file, a temporary of one, or a probe.
fn is_job_dir_file(name: &str) -> bool {
    let own = |n: &str| {
        [".job", ".failed"]
            .iter()
            .any(|ext| n.strip_suffix(ext).is_some_and(is_job_id))
    };
    own(name) || temporary_of(name).is_some_and(|of| is_probe(of) || own(of))
}

/// Takes the lock of `f` (exclusive or shared), trying for half a second:
/// `sweep status` probes the locks for an instant (see [`SweepDir::users`]),
/// and a run starting then must not be refused for it (found by a review:
/// a shard was, naming a process long gone).
fn lock_soon(f: &fs::File, exclusive: bool) -> bool {
    for attempt in 0..10 {
        let got = if exclusive {
            FileExt::try_lock_exclusive(f)
        } else {
            FileExt::try_lock_shared(f)
        };
        if got.is_ok() {
            return true;
        }
        if attempt < 9 {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }
    false
}

/// Tells by its name whether a file of one directory is a sweep's.
type OwnFile = fn(&str) -> bool;

/// Whether `name` in DIR itself is a temporary a sweep writes there and
/// that a killed or failed write may leave: a probe, or the temporary of
/// an ensemble file (`.<name>.h5.tmp-<pid>`, see
/// [`super::h5::ensemble_temporary`]). Earlier versions' ensemble
/// temporary `<name>.h5.tmp` is not among them: a user's file may have that
/// name.
fn is_root_temporary(name: &str) -> bool {
    temporary_of(name).is_some_and(|of| is_probe(of) || of.ends_with(".h5"))
}

/// Whether `of` (a temporary's stem) is a writability probe.
fn is_probe(of: &str) -> bool {
    of.starts_with(PROBE)
}

/// Whether `name` in `DIR/checkpoints/` is a file sweeps write there: a
/// checkpoint, a temporary of one, or a probe.
fn is_checkpoint_dir_file(name: &str) -> bool {
    let own = |n: &str| n.strip_suffix(".ckpt").is_some_and(is_job_id);
    own(name) || temporary_of(name).is_some_and(|of| is_probe(of) || own(of))
}

/// Removes the files of directory `d` that `own` names (none if `d` is
/// absent); returns the others (subdirectories included), which stay.
fn remove_own_files(d: &Path, own: OwnFile) -> Result<Vec<PathBuf>, DirError> {
    let entries = match fs::read_dir(d) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(io(d)(e)),
    };
    let mut foreign = vec![];
    for e in entries {
        let path = e.map_err(io(d))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if own(&name) && !path.is_dir() {
            fs::remove_file(&path).map_err(io(&path))?;
        } else {
            foreign.push(path);
        }
    }
    foreign.sort();
    Ok(foreign)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(seeds: u64) -> (String, Plan) {
        let text = format!(
            r#"{{"name": "m", "scene": "free_cooling", "dim": 2, "L": 10, "phi": 0.1, "r": 0.9, "t_max": 1, "seeds": {seeds}}}"#
        );
        let m = crate::manifest::Manifest::from_json(&text).unwrap();
        (text.clone(), Plan::new(&m).unwrap())
    }

    /// A manifest copy listing a key's values in another order plans the
    /// same jobs (found by a review: it was refused as foreign).
    #[test]
    fn a_manifest_in_another_order_plans_the_same_jobs() {
        let text = |r: &str| {
            format!(
                r#"{{"name": "m", "scene": "free_cooling", "dim": 2, "L": 10, "phi": 0.1, "r": {r}, "t_max": 1, "seeds": 2}}"#
            )
        };
        let plan =
            Plan::new(&crate::manifest::Manifest::from_json(&text("[0.9, 0.5]")).unwrap()).unwrap();
        assert!(plans_the_same(text("[0.5, 0.9]").as_bytes(), &plan));
        assert!(!plans_the_same(text("[0.5, 0.8]").as_bytes(), &plan));
    }

    /// An ensemble file that cannot be read is left to the check under the
    /// lock, which refuses it (found: a run into a directory in use said
    /// "realizations this build cannot read" instead of that it was in use).
    #[test]
    fn an_unreadable_ensemble_is_refused_only_under_the_lock() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = SweepDir::new(tmp.path());
        dir.create().unwrap();
        let (text, plan) = manifest(2);
        fs::write(dir.ensemble(&plan.name), b"half an HDF5 file").unwrap();
        for with_record in [false, true] {
            if with_record {
                dir.write_record(&plan, &text, ManifestCopy::Replace)
                    .unwrap();
            }
            dir.check_compatible(&plan, Lock::NotYet)
                .unwrap_or_else(|e| panic!("record {with_record}: {e}"));
            let e = dir.check_compatible(&plan, Lock::Held).unwrap_err();
            assert!(
                e.to_string().contains("m.h5 exists")
                    && e.to_string()
                        .contains("realizations this build cannot read"),
                "record {with_record}: {e}"
            );
        }
    }

    /// An array task of an older submission (2 seeds) starting after a
    /// newer one (4 seeds) was submitted leaves the newer manifest copy in
    /// place; a full run or a submission of the smaller plan replaces it,
    /// and a larger plan always does.
    #[test]
    fn an_older_smaller_plan_does_not_replace_the_manifest_copy() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = SweepDir::new(tmp.path());
        dir.create().unwrap();
        let copy = || fs::read_to_string(dir.manifest_copy()).unwrap();
        let (four, plan4) = manifest(4);
        let (two, plan2) = manifest(2);
        dir.write_record(&plan4, &four, ManifestCopy::Replace)
            .unwrap();
        dir.write_record(&plan2, &two, ManifestCopy::UnlessCovered)
            .unwrap();
        assert_eq!(copy(), four);
        let rec = dir.read_record().unwrap().unwrap();
        assert_eq!(rec.points.values().next().unwrap().seeds, vec![0, 1, 2, 3]);
        dir.write_record(&plan2, &two, ManifestCopy::Replace)
            .unwrap();
        assert_eq!(copy(), two);
        dir.write_record(&plan4, &four, ManifestCopy::UnlessCovered)
            .unwrap();
        assert_eq!(copy(), four);
        // The same plan (another shard of the same submission) writes it.
        dir.write_record(&plan4, &four, ManifestCopy::UnlessCovered)
            .unwrap();
        assert_eq!(copy(), four);
    }

    /// What `write_holder` writes, and an empty file, are lock text; a
    /// user's notes, a longer text or several lines are not.
    #[test]
    fn lock_text_is_told_from_a_users_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(".lock");
        let mut f = fs::File::create(&p).unwrap();
        SweepDir::write_holder(&mut f, "sweep run --shard");
        drop(f);
        assert!(is_lock_text(&fs::read(&p).unwrap()));
        for ok in [
            "",
            "\n",
            "`sweep assemble`, pid 17 on login1.example, since 2025-12-31T23:59:59Z\n",
            "`sweep run`, pid 1 on a host on b, since x",
        ] {
            assert!(is_lock_text(ok.as_bytes()), "{ok:?}");
        }
        for foreign in [
            "my notes\n",
            "make, pid 17 on h, since t",
            "`sweep run`, pid x17 on h, since t",
            "`sweep run`, pid 17 on h, since t\nmore notes\n",
            "`sweep run`, pid 17 on h",
        ] {
            assert!(!is_lock_text(foreign.as_bytes()), "{foreign:?}");
        }
        let long = format!("`sweep run`, pid 1 on {}, since t", "h".repeat(2000));
        assert!(!is_lock_text(long.as_bytes()));
        assert!(!is_lock_text(b"`sweep run`, pid 1 on \xff, since t"));
    }

    /// A lock file that a sweep holds is a lock, whatever it holds at the
    /// instant it is read (the holder may be writing its line): a second
    /// run is told the directory is in use, not to move a live lock away.
    #[test]
    fn a_held_lock_file_is_never_foreign() {
        let d = tempfile::tempdir().unwrap();
        let dir = SweepDir::new(d.path());
        fs::create_dir_all(d.path()).unwrap();
        let p = d.path().join(".lock");
        fs::write(&p, "`sweep run`, pid 42 on ").unwrap();
        let held = fs::File::open(&p).unwrap();
        FileExt::lock_exclusive(&held).unwrap();
        match dir.lock_exclusive("sweep run") {
            Err(DirError::Locked { .. }) => {}
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("locked twice"),
        }
        assert!(matches!(dir.lock_shared(), Err(DirError::Locked { .. })));
        drop(held);
        // Not held: the same text is refused as foreign, and kept.
        assert!(matches!(
            dir.lock_exclusive("sweep run"),
            Err(DirError::ForeignLock { .. })
        ));
        assert_eq!(fs::read_to_string(&p).unwrap(), "`sweep run`, pid 42 on ");
    }

    /// The lock line goes out in one write, so no kill or reader between
    /// system calls sees a part of it (a part is refused as a user's file).
    #[test]
    fn lock_line_is_one_write() {
        struct Writes(Vec<Vec<u8>>);
        impl Write for Writes {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                self.0.push(b.to_vec());
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut w = Writes(vec![]);
        write_lock_line(&mut w, "sweep run").unwrap();
        assert_eq!(w.0.len(), 1, "{:?}", w.0);
        assert!(is_lock_text(&w.0[0]));
    }

    /// `--fresh` and the scan delete by name: job, failure and checkpoint
    /// files and their temporaries, never a user's file that looks alike.
    #[test]
    fn own_files_are_told_by_their_names() {
        let id = "0123456789abcdef-17";
        for own in [
            format!("{id}.job"),
            format!("{id}.failed"),
            format!(".{id}.job.tmp-4242"),
            ".sweep-write-probe.tmp-1".into(),
        ] {
            assert!(is_job_dir_file(&own), "{own}");
        }
        for foreign in [
            "mydata.csv".to_string(),
            "notes.job".into(),
            "0123456789abcdef.job".into(),
            "0123456789abcdef-x.job".into(),
            "0123456789abcde-1.job".into(),
            ".mydata.csv.tmp-1".into(),
            format!(".{id}.job.tmp-"),
            format!("{id}.ckpt"),
        ] {
            assert!(!is_job_dir_file(&foreign), "{foreign}");
        }
        assert!(is_root_temporary(".sweep-write-probe-h-1.tmp-7"));
        assert!(is_root_temporary(".run.v2.h5.tmp-4242"));
        for foreign in ["run.h5.tmp", "run.h5", ".run.h5.tmp-", ".notes.txt.tmp-1"] {
            assert!(!is_root_temporary(foreign), "{foreign}");
        }
        assert!(is_checkpoint_dir_file(&format!("{id}.ckpt")));
        assert!(is_checkpoint_dir_file(&format!(".{id}.ckpt.tmp-9")));
        assert!(!is_checkpoint_dir_file("mine.txt"));
        assert!(!is_checkpoint_dir_file(&format!("{id}.job")));
    }
}
